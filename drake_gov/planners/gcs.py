"""Paths through free-space regions: Drake's Iris and GraphOfConvexSets.

Iris grows convex regions of the free box that avoid the inflated obstacles
(the circumscribed polytopes of ``visibility``, which hold the true inflated
obstacles: every region is certified free), seeded at the start and the goal
first and then at uncovered free samples until they cover the free space;
if those regions do not join start and goal, again with seeds along the exact
visibility path, which puts regions into the narrow passages samples miss.
The shortest path through the regions is the classic GCS program: a pair of
points (in, out) per region, cost ||out - in||, an edge where two regions meet
with out_u = in_v. No mixed-integer solver is available here (no commercial
licence), so the program is solved by its convex relaxation and rounding with
Clarabel; the relaxation's optimum is a lower bound on the length of any
path through those regions.
"""

from __future__ import annotations

import logging

import numpy as np
from pydrake.geometry.optimization import (
    CartesianProduct,
    GraphOfConvexSets,
    GraphOfConvexSetsOptions,
    HPolyhedron,
    Iris,
    IrisOptions,
    Point,
)
from pydrake.solvers import Binding, ClarabelSolver, Cost, L2NormCost
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from drake_gov._validation import InputError
from drake_gov.planners.free_space import free_box, inflated_obstacles, visibility_path

#: Random free samples that measure how much of the free box the regions cover.
COVERAGE_SAMPLES = 200
#: Regions are added until this fraction of the coverage samples is covered.
COVERAGE = 0.95
#: Paths tried by the rounding step.
ROUNDED_PATHS = 10
#: Consecutive waypoints closer than this [m] are merged.
MERGE_DISTANCE = 1e-9
#: Regions avoid the obstacles inflated by this much more [m]: the solver's
#: points may lie outside their region by its tolerance (about 1e-8 m), and
#: the path must keep its margin.
SOLVER_PAD = 1e-6
#: The relaxation's optimum is exact only to the solver's tolerance: the bound
#: reported is lowered by this (relative) so that it stays a lower bound.
BOUND_TOLERANCE = 1e-6


class _QuietDrake:
    """Lowers Drake's INFO chatter from SolveShortestPath for the duration (and restores it)."""

    def __enter__(self):
        self.logger = logging.getLogger("drake")
        self.level = self.logger.level
        self.logger.setLevel(max(self.level, logging.WARNING))

    def __exit__(self, *exc):
        self.logger.setLevel(self.level)


def _domain(world, start, goal, inflation):
    box = free_box(world, inflation)
    if box is None:  # unbounded: the scene's box with room to go around everything
        points = np.vstack([start, goal] + [o.vertices for o in world.convex_obstacles])
        room = 2.0 * inflation + 1.0
        box = points.min(axis=0) - room, points.max(axis=0) + room
    return box


#: Seeds per segment of the visibility path (at these fractions of its length):
#: regions grown there cover narrow passages that random samples rarely hit.
PATH_SEED_FRACTIONS = (0.25, 0.5, 0.75)


def _path_seeds(world, start, goal, inflation) -> list:
    """Points along the exact visibility path (if there is one) to seed regions in its passages."""
    path = visibility_path(world, start, goal, inflation)
    if path is None:
        return []
    return [a + t * (b - a) for a, b in zip(path[:-1], path[1:], strict=True) for t in PATH_SEED_FRACTIONS]


def iris_regions(world, start, goal, inflation, *, seed: int = 0, max_regions: int = 30,
                 path_seeds: bool = False):
    """Iris regions of the free box avoiding the inflated obstacles (seeds at the start,
    the goal and, with ``path_seeds``, along the visibility path first, then at
    uncovered samples until COVERAGE of them is covered and the regions join start and goal).

    Returns:
        (regions, obstacles): lists of ``HPolyhedron``.
    """

    obstacles = [HPolyhedron(A, b) for A, b, _ in inflated_obstacles(world, inflation, keep_outside=(start, goal))]
    lower, upper = _domain(world, start, goal, inflation)
    domain = HPolyhedron.MakeBox(lower, upper)
    options = IrisOptions()
    options.require_sample_point_is_contained = True
    options.random_seed = int(seed)
    rng = np.random.default_rng(seed)

    def free(p):
        return not any(o.PointInSet(p) for o in obstacles)

    samples = [p for p in rng.uniform(lower, upper, (4 * COVERAGE_SAMPLES, lower.size)) if free(p)]
    samples = np.array(samples[:COVERAGE_SAMPLES]).reshape(-1, lower.size)
    regions, adjacent = [], []
    seeds = [start, goal]
    if path_seeds:
        seeds += [p for p in _path_seeds(world, start, goal, inflation) if free(p)]

    def joined() -> bool:
        """Whether some chain of overlapping regions joins the start's region to the goal's."""

        n = len(regions)
        rows = [i for i, j in adjacent] + [j for i, j in adjacent]
        cols = [j for i, j in adjacent] + [i for i, j in adjacent]
        _, label = connected_components(csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n)))
        starts = {label[k] for k, r in enumerate(regions) if r.PointInSet(start)}
        goals = {label[k] for k, r in enumerate(regions) if r.PointInSet(goal)}
        return bool(starts & goals)

    while len(regions) < max_regions:
        if seeds:
            sample = seeds.pop(0)
            if any(r.PointInSet(sample) for r in regions):
                continue
        else:
            uncovered = [p for p in samples if not any(r.PointInSet(p) for r in regions)]
            if len(uncovered) <= (1.0 - COVERAGE) * len(samples) and joined():
                break
            if not uncovered:
                break
            sample = uncovered[int(rng.integers(len(uncovered)))]
        region = Iris(obstacles, sample, domain, options)
        adjacent += [(k, len(regions)) for k, other in enumerate(regions) if region.IntersectsWith(other)]
        regions.append(region)
    return regions, obstacles


def gcs_path(world, start, goal, inflation, *, seed: int = 0, max_regions: int = 30):
    """The shortest path through Iris regions by GraphOfConvexSets.

    Returns:
        (waypoints (m, d) or None when the regions do not join start and goal,
        the convex relaxation's optimal cost: a lower bound on the path length).
    """
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise InputError(f"seed must be an integer, got {seed!r}")
    if isinstance(max_regions, bool) or not isinstance(max_regions, (int, np.integer)) or max_regions < 2:
        raise InputError(f"max_regions must be an integer >= 2, got {max_regions!r}")
    waypoints, bound = _solve(world, start, goal, inflation, seed, max_regions, path_seeds=False)
    if waypoints is None:
        # Random samples rarely land in a narrow passage: seed regions along the
        # exact visibility path and try again (only then: on open worlds the
        # sampled regions give shorter paths).
        waypoints, bound = _solve(world, start, goal, inflation, seed, max_regions, path_seeds=True)
    return waypoints, bound


def _solve(world, start, goal, inflation, seed, max_regions, path_seeds: bool):
    regions, _ = iris_regions(world, start, goal, inflation + SOLVER_PAD, seed=seed, max_regions=max_regions,
                              path_seeds=path_seeds)
    d = start.size
    graph = GraphOfConvexSets()
    source = graph.AddVertex(Point(start), "start")
    target = graph.AddVertex(Point(goal), "goal")
    length = L2NormCost(np.hstack([-np.eye(d), np.eye(d)]), np.zeros(d))
    vertices = []
    for k, region in enumerate(regions):
        v = graph.AddVertex(CartesianProduct(region, region), f"region{k}")
        v.AddCost(Binding[Cost](length, v.x()))
        vertices.append(v)
    for k, (region, v) in enumerate(zip(regions, vertices, strict=False)):
        if region.PointInSet(start):
            e = graph.AddEdge(source, v)
            for i in range(d):
                e.AddConstraint(e.xu()[i] == e.xv()[i])
        if region.PointInSet(goal):
            e = graph.AddEdge(v, target)
            for i in range(d):
                e.AddConstraint(e.xu()[d + i] == e.xv()[i])
        for j, (other, w) in enumerate(zip(regions, vertices, strict=False)):
            if j != k and region.IntersectsWith(other):
                e = graph.AddEdge(v, w)
                for i in range(d):
                    e.AddConstraint(e.xu()[d + i] == e.xv()[i])
    options = GraphOfConvexSetsOptions()
    options.convex_relaxation = True
    options.solver = ClarabelSolver()
    options.preprocessing = True
    options.max_rounded_paths = 0
    with _QuietDrake():
        relaxed = graph.SolveShortestPath(source, target, options)
        if not relaxed.is_success():
            return None, None
        cost = float(relaxed.get_optimal_cost())
        lower_bound = cost - BOUND_TOLERANCE * (1.0 + abs(cost))
        options.max_rounded_paths = ROUNDED_PATHS
        options.rounding_seed = int(seed)
        result = graph.SolveShortestPath(source, target, options)
    if not result.is_success():
        return None, lower_bound
    points = [start]
    for edge in graph.GetSolutionPath(source, target, result):
        v = edge.v()
        if v.id() == target.id():
            break
        x = result.GetSolution(v.x())
        points += [x[:d], x[d:]]
    points.append(goal)
    waypoints = [points[0]]
    for p in points[1:]:
        if np.linalg.norm(p - waypoints[-1]) > MERGE_DISTANCE:
            waypoints.append(p)
    if len(waypoints) == 1:
        waypoints.append(goal)
    return np.array(waypoints), lower_bound
