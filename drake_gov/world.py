"""The world: a workspace box, convex obstacles and the robot radius.

Free space F = {x : B(x, rho) inside the workspace and disjoint from every
obstacle}. Distances are exact: SceneGraph's signed-distance queries (FCL with
its AABB-tree broad phase) give point-to-obstacle distances and find the few
obstacles that can matter; set-to-obstacle distances are closed forms where
they exist (balls; polygons in 2-D) and Drake QPs (Clarabel, built once per
obstacle and re-solved) where they do not.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.geometry import Box, Convex, GeometryInstance, ProximityProperties, SceneGraph
from pydrake.geometry.optimization import HPolyhedron, Hyperellipsoid, Point, VPolytope
from pydrake.math import RigidTransform, RotationMatrix
from scipy.spatial import ConvexHull, QhullError

from drake_gov._validation import as_finite_matrix, as_finite_vector, check_positive_float


#: 2-D polygons with an interior angle below this [rad] are not meshed for
#: SceneGraph (its mesh distance refuses very sharp edges); see World._shape.
MIN_MESH_ANGLE = np.deg2rad(5.0)


def _min_interior_angle(vertices: np.ndarray) -> float:
    """Smallest interior angle [rad] of a convex polygon given in order."""
    before = np.roll(vertices, 1, axis=0) - vertices
    after = np.roll(vertices, -1, axis=0) - vertices
    cosines = (before * after).sum(axis=1) / (np.linalg.norm(before, axis=1) * np.linalg.norm(after, axis=1))
    return float(np.arccos(np.clip(cosines, -1.0, 1.0)).min())


class SolverFailure(RuntimeError):
    """A distance QP did not return an optimal solution."""


@dataclass
class Obstacle:
    """One convex obstacle: hull vertices and facets n . x <= offset (unit n)."""

    vertices: np.ndarray  # (k, d) hull vertices; counter-clockwise in 2-D
    normals: np.ndarray  # (m, d) outward unit facet normals
    offsets: np.ndarray  # (m,)
    edges: np.ndarray | None = None  # 2-D only: (k, 2) edge vectors v[j+1] - v[j]
    edge_lengths2: np.ndarray | None = None
    programs: dict = field(default_factory=dict)  # 3-D: prebuilt distance QPs by vertex count

    def hpolyhedron(self) -> HPolyhedron:
        """The obstacle as a Drake ``HPolyhedron``."""
        return HPolyhedron(self.normals, self.offsets)


def _point_segment_sq(points, starts, vectors, inverse_lengths2) -> np.ndarray:
    """(p, s) squared point-segment distances; zero-length segments act as points."""
    rel = points[:, None, :] - starts[None, :, :]
    t = (rel * vectors).sum(axis=2) * inverse_lengths2
    np.clip(t, 0.0, 1.0, out=t)
    gaps = rel - t[:, :, None] * vectors
    return (gaps * gaps).sum(axis=2)


_PAIRS: dict[int, tuple[np.ndarray, np.ndarray]] = {}
_PERP = np.array([-1.0, 1.0])  # (a, b)[::-1] * _PERP = (-b, a), a quarter turn


def _pairs(count: int):
    if count not in _PAIRS:
        _PAIRS[count] = np.triu_indices(count, 1)
    return _PAIRS[count]


@dataclass
class _EdgeGroup:
    """The stacked edges of a few polygons; group g owns rows groups[g]:groups[g+1]."""

    start: np.ndarray  # (e, 2), also the polygons' vertices
    vector: np.ndarray  # (e, 2)
    inverse_length2: np.ndarray  # (e,)
    normal: np.ndarray  # (e, 2) outward unit normals
    offset: np.ndarray  # (e,)
    groups: np.ndarray  # (c,) first row of each polygon


@dataclass
class _EdgeTable:
    """All 2-D polygon edges stacked; obstacle i owns rows first[i]:first[i] + count[i]."""

    start: np.ndarray
    vector: np.ndarray
    inverse_length2: np.ndarray
    normal: np.ndarray
    offset: np.ndarray
    first: np.ndarray
    count: np.ndarray
    cache: dict = field(default_factory=dict)

    @classmethod
    def build(cls, obstacles: list[Obstacle]) -> "_EdgeTable":
        count = np.array([o.vertices.shape[0] for o in obstacles], dtype=int)
        return cls(start=np.vstack([o.vertices for o in obstacles]),
                   vector=np.vstack([o.edges for o in obstacles]),
                   inverse_length2=1.0 / np.concatenate([o.edge_lengths2 for o in obstacles]),
                   normal=np.vstack([o.normals for o in obstacles]),
                   offset=np.concatenate([o.offsets for o in obstacles]),
                   first=np.cumsum(count) - count, count=count)

    def group(self, ids: tuple) -> _EdgeGroup:
        """The edges of obstacles ``ids``, memoised: consecutive queries of a
        moving robot keep meeting the same few obstacles."""
        found = self.cache.get(ids)
        if found is None:
            index = np.asarray(ids, dtype=int)
            counts = self.count[index]
            groups = np.cumsum(counts) - counts
            rows = np.arange(int(counts.sum())) + np.repeat(self.first[index] - groups, counts)
            found = _EdgeGroup(self.start[rows], self.vector[rows], self.inverse_length2[rows],
                               self.normal[rows], self.offset[rows], groups)
            if len(self.cache) > 4096:
                self.cache.clear()
            self.cache[ids] = found
        return found


def _polygon_point_distances(point: np.ndarray, group: _EdgeGroup) -> np.ndarray:
    """Exact signed distances from a 2-D point to each polygon of a group (negative inside)."""
    facet = np.maximum.reduceat(group.normal @ point - group.offset, group.groups)
    nearest = np.minimum.reduceat(
        _point_segment_sq(point[None, :], group.start, group.vector, group.inverse_length2)[0],
        group.groups)
    return np.where(facet > 0.0, np.sqrt(nearest), facet)


def _polygon_distances(vertices: np.ndarray, group: _EdgeGroup) -> np.ndarray:
    """Exact distances between conv(vertices) and each polygon of a group, in 2-D.

    A separating-axis test finds overlaps; for disjoint convex polygons the
    distance is attained between a vertex of one and an edge of the other, so
    the minimum over those finitely many point-segment distances is exact.
    Every pair of ``vertices`` is used as a segment (a superset of the hull
    edges, all inside the set), which avoids a hull per call. All polygons of
    the group are done in one vectorised pass.

    Args:
        vertices: (p, 2) points spanning M.
        group: the candidate polygons' stacked edges.

    Returns:
        (c,) distances, 0 where M meets the polygon.
    """
    groups = group.groups
    # Facet axes of the polygons: gap = min over M of n.x - offset.
    facet_gap = (vertices @ group.normal.T).min(axis=0) - group.offset
    separated = np.maximum.reduceat(facet_gap, groups) > 0.0
    one = np.minimum.reduceat(
        _point_segment_sq(vertices, group.start, group.vector, group.inverse_length2).min(axis=0), groups)
    count = vertices.shape[0]
    if count == 1:
        return np.where(separated, np.sqrt(one), 0.0)
    first, second = _pairs(count)
    seg_start = vertices[first]
    seg_vector = vertices[second] - seg_start
    if not separated.all():
        # Axes of M: normals of every vertex pair (its hull edges among them).
        axes = seg_vector[:, ::-1] * _PERP
        mine = vertices @ axes.T
        theirs = group.start @ axes.T
        low = np.minimum.reduceat(theirs, groups, axis=0)
        high = np.maximum.reduceat(theirs, groups, axis=0)
        separated |= ((low > mine.max(axis=0)) | (high < mine.min(axis=0))).any(axis=1)
    inverse = 1.0 / np.maximum((seg_vector * seg_vector).sum(axis=1), 1e-300)
    two = np.minimum.reduceat(
        _point_segment_sq(group.start, seg_start, seg_vector, inverse).min(axis=1), groups)
    return np.where(separated, np.sqrt(np.minimum(one, two)), 0.0)


def _box_pose(vertices: np.ndarray):
    """(size, rotation, centre) if the hull is a (possibly rotated) box, else None.

    A box's vertices are centre +- half-extents along d orthogonal axes. The
    axes tried: the world axes, the first hull edge (2-D, where hull vertices
    are in order) and the principal axes of the vertices.
    """
    d = vertices.shape[1]
    if vertices.shape[0] != 2 ** d:
        return None
    centre = vertices.mean(axis=0)
    centred = vertices - centre
    trials = [np.eye(d)]
    if d == 2:
        edge = (vertices[1] - vertices[0]) / np.linalg.norm(vertices[1] - vertices[0])
        trials.append(np.array([edge, [-edge[1], edge[0]]]))
    trials.append(np.linalg.svd(centred)[2])
    for axes in trials:
        local = centred @ axes.T
        half = np.abs(local).max(axis=0)
        scale = max(1.0, float(half.max()))
        if np.allclose(np.abs(local), half, atol=1e-9 * scale, rtol=0.0):
            if np.linalg.det(axes) < 0:
                axes = axes.copy()
                axes[-1] *= -1.0
            return 2.0 * half, axes.T, centre
    return None


def _solver():
    from pydrake.solvers import ClarabelSolver

    return ClarabelSolver()


def _solver_options(solver):
    """Tight tolerances: the distance certificate below is only as sharp as the
    solver's separating direction, and the answer must be exact to 1e-6."""
    from pydrake.solvers import ClarabelSolver, SolverOptions

    options = SolverOptions()
    if solver.solver_id() == ClarabelSolver.id():
        for name in ("tol_gap_abs", "tol_gap_rel", "tol_feas", "tol_ktratio"):
            options.SetOption(ClarabelSolver.id(), name, 1e-11)
    return options


class _PolytopeDistanceQP:
    """min ||e||^2 with e = V^T s - b, s in the unit simplex, b in the obstacle.

    Built once per (obstacle, vertex count); each solve only rewrites the
    equality constraint's coefficients with the new vertices V, so the cost
    stays a constant, evidently convex Hessian.
    """

    def __init__(self, obstacle: Obstacle, count: int, solver, options):
        from pydrake.solvers import MathematicalProgram

        dim = obstacle.vertices.shape[1]
        self.count, self.dim, self.solver, self.options = count, dim, solver, options
        prog = MathematicalProgram()
        self.s = prog.NewContinuousVariables(count, "s")
        self.b = prog.NewContinuousVariables(dim, "b")
        self.e = prog.NewContinuousVariables(dim, "e")
        prog.AddBoundingBoxConstraint(0.0, 1.0, self.s)
        prog.AddLinearEqualityConstraint(np.ones((1, count)), [1.0], self.s)
        prog.AddLinearConstraint(obstacle.normals, np.full(obstacle.offsets.size, -np.inf),
                                 obstacle.offsets, self.b)
        self.variables = np.concatenate([self.s, self.b, self.e])
        self._fixed = np.hstack([-np.eye(dim), -np.eye(dim)])
        self.link = prog.AddLinearEqualityConstraint(
            np.hstack([np.zeros((dim, count)), self._fixed]), np.zeros(dim), self.variables)
        prog.AddQuadraticCost(2.0 * np.eye(dim), np.zeros(dim), self.e, is_convex=True)
        self.prog = prog

    def closest_points(self, vertices: np.ndarray):
        self.link.evaluator().UpdateCoefficients(np.hstack([vertices.T, self._fixed]),
                                                 np.zeros(self.dim))
        result = self.solver.Solve(self.prog, None, self.options)
        if not result.is_success():
            raise SolverFailure(f"distance QP failed: {result.get_solution_result()}")
        return vertices.T @ result.GetSolution(self.s), result.GetSolution(self.b)


def _certified_distance(a, b, support_min, obstacle: Obstacle) -> float:
    """A lower bound on dist(M, O) from the solver's closest points a in M, b in O.

    The separating direction w = (a - b)/|a - b| gives min_M w.x - max_O w.x,
    a true lower bound whatever the solver's tolerance; at the optimum it equals
    the distance. ``support_min(w)`` is min over M of w.x, in closed form.
    """
    gap = a - b
    norm = float(np.linalg.norm(gap))
    if norm < 1e-12:
        return 0.0
    w = gap / norm
    return max(0.0, float(support_min(w) - np.max(obstacle.vertices @ w)))


def _point_ellipsoid_offset(q: np.ndarray, gram: np.ndarray) -> np.ndarray | None:
    """z - q for the point c + z of {c + z : z^T gram^-1 z <= 1} nearest to c + q.

    The closest point is z = gram (gram + mu I)^-1 q with mu >= 0 the root of
    sum g_i q_i^2 / (g_i + mu)^2 = 1 (eigenbasis of gram), a convex decreasing
    function: Newton from mu = 0 approaches the root from the left, monotonically.
    Returns None when c + q is inside.
    """
    g, vectors = np.linalg.eigh(gram)
    qq = vectors.T @ q
    if np.sum(qq * qq / g) <= 1.0:
        return None
    mu = 0.0
    for _ in range(100):
        ratio = g * qq * qq / (g + mu) ** 2
        value = ratio.sum() - 1.0
        if value <= 1e-15:
            break
        mu += value / (2.0 * np.sum(ratio / (g + mu)))
    return vectors @ (g * qq / (g + mu)) - q


def _face_polished_gap(center, axes, obstacle: Obstacle, b: np.ndarray, support_min) -> float:
    """A sharper certified lower bound of dist(ellipsoid, obstacle) than the solver's.

    The facets active at the solver's point b span the normal space of the
    face that holds the true closest point; projected onto that space the face
    is a single point and the ellipsoid an ellipsoid, and their exact distance
    (closed form for a facet, the secular equation otherwise) gives the
    separating direction to machine precision. The returned value is still the
    separating-direction gap, a valid lower bound even if the face was wrong.
    """
    slack = obstacle.offsets - obstacle.normals @ b
    scale = 1.0 + float(np.abs(obstacle.vertices).max())
    active = obstacle.normals[slack <= 1e-6 * scale]
    if active.shape[0] == 0:
        return 0.0
    _, singular, rows = np.linalg.svd(active, full_matrices=False)
    basis = rows[:int(np.sum(singular > 1e-9 * singular[0]))].T  # (d, m) normal space of the face
    projected_axes = basis.T @ axes
    offset = _point_ellipsoid_offset(basis.T @ (b - center), projected_axes @ projected_axes.T)
    if offset is None:
        return 0.0
    w = basis @ offset
    norm = float(np.linalg.norm(w))
    if norm < 1e-15:
        return 0.0
    w /= norm
    return max(0.0, support_min(w) - float(np.max(obstacle.vertices @ w)))


def _mesh_distance_works(convex: Convex, points: np.ndarray) -> bool:
    """Whether Drake's point distance accepts this Convex (it refuses slivers).

    Drake builds the mesh's feature normals on the first distance query and
    raises for very sharp edges or pointy needles, so one query against the
    shape alone, in a scratch SceneGraph, tells.
    """
    scene_graph = SceneGraph()
    source = scene_graph.RegisterSource("probe")
    instance = GeometryInstance(RigidTransform(), convex, "probe")
    instance.set_proximity_properties(ProximityProperties())
    scene_graph.RegisterAnchoredGeometry(source, instance)
    context = scene_graph.CreateDefaultContext()
    query = scene_graph.get_query_output_port().Eval(context)
    extent = float(np.ptp(points, axis=0).max())
    probe = points.mean(axis=0) + np.r_[2.0 * extent + 1.0, 0.0, 0.0]
    try:
        query.ComputeSignedDistanceToPoint(probe, np.inf)
    except RuntimeError:
        return False
    return True


def _nearest_first(candidates, reach: float, best: float, distance) -> float:
    """min(best, distance(i)) over candidates (sorted by distance from the set's anchor),
    stopping at the first whose lower bound (its anchor distance - reach) cannot win."""
    for anchor_distance, index in candidates:
        if best <= 0.0 or anchor_distance - reach >= best:
            break
        best = min(best, distance(index))
    return best


def _make_obstacle(raw, index: int, dim: int | None) -> Obstacle:
    name = f"obstacles[{index}]"
    check_convex = False
    if isinstance(raw, HPolyhedron):
        if not raw.IsBounded():
            raise ValueError(f"{name} must be a bounded HPolyhedron")
        points = np.asarray(VPolytope(raw).vertices()).T
    elif isinstance(raw, VPolytope):
        points = np.asarray(raw.vertices()).T
    else:
        points = as_finite_matrix(raw, name)
        check_convex = True
    if points.ndim != 2 or points.shape[1] not in (2, 3):
        raise ValueError(f"{name} must be a (k, 2) or (k, 3) vertex array, got shape {points.shape}")
    if not np.all(np.isfinite(points)):
        raise ValueError(f"{name} must have finite coordinates (no NaN or inf)")
    d = points.shape[1]
    if dim is not None and d != dim:
        raise ValueError(f"{name} has dimension {d} but the world has dimension {dim}")
    centred = points - points.mean(axis=0)
    scale = max(1.0, float(np.abs(centred).max())) if points.size else 1.0
    if points.shape[0] < d + 1 or np.linalg.matrix_rank(centred, tol=1e-9 * scale) < d:
        raise ValueError(
            f"{name} is degenerate: a {d}-D obstacle needs at least {d + 1} affinely "
            f"independent vertices, got {points.shape[0]} points spanning fewer dimensions")
    try:
        hull = ConvexHull(points)
    except QhullError as error:
        raise ValueError(f"{name} is degenerate: {error}") from error
    normals = hull.equations[:, :d]
    offsets = -hull.equations[:, d]
    if check_convex:
        # A listed vertex strictly inside the hull means the polygon was non-convex.
        depth = (points @ normals.T - offsets).max(axis=1)
        inner = np.flatnonzero(depth < -1e-9 * scale)
        if inner.size:
            raise ValueError(
                f"{name} is not convex: vertex {int(inner[0])} {points[inner[0]]} lies inside "
                "the convex hull of the others; split the shape into convex pieces and pass "
                "each piece as its own obstacle")
    vertices = points[hull.vertices]
    if d == 2:
        # Qhull lists 2-D hull vertices counter-clockwise; merge facets to one per edge.
        edges = np.roll(vertices, -1, axis=0) - vertices
        normals = np.column_stack((edges[:, 1], -edges[:, 0]))
        normals /= np.linalg.norm(normals, axis=1)[:, None]
        offsets = np.einsum("kd,kd->k", normals, vertices)
        return Obstacle(vertices, normals, offsets, edges, np.einsum("kd,kd->k", edges, edges))
    return Obstacle(vertices, normals, offsets)


class World:
    """Workspace, convex obstacles and robot radius, with exact clearances.

    Args:
        obstacles: list of convex obstacles, each a (k, d) vertex array (the
            obstacle is its convex hull; every listed vertex must be a hull
            vertex, otherwise split the shape into convex pieces), a bounded
            ``HPolyhedron`` or a ``VPolytope``.
        robot_radius: rho > 0 [m].
        workspace: None (unbounded) or an axis-aligned box (lower, upper),
            each (d,); its outside counts as obstacle.
        dim: d, needed only when there are neither obstacles nor a workspace.
        solver: a Drake solver for the distance QPs (default Clarabel).
    """

    def __init__(self, obstacles, robot_radius, workspace=None, *, dim: int | None = None,
                 solver=None):
        self.robot_radius = check_positive_float(robot_radius, "robot_radius")
        if obstacles is None:
            obstacles = []
        if isinstance(obstacles, np.ndarray) and obstacles.ndim == 2:
            raise ValueError("obstacles must be a list of obstacles; wrap a single vertex array in a list")
        if dim is not None and dim not in (2, 3):
            raise ValueError(f"dim must be 2 or 3, got {dim!r}")
        self.workspace = None
        if workspace is not None:
            try:
                lower, upper = workspace
            except (TypeError, ValueError) as error:
                raise ValueError("workspace must be None or a pair (lower, upper) of corner vectors") from error
            lower = as_finite_vector(lower, "workspace lower corner")
            upper = as_finite_vector(upper, "workspace upper corner", lower.size)
            if lower.size not in (2, 3):
                raise ValueError(f"workspace corners must have 2 or 3 entries, got {lower.size}")
            if np.any(upper - lower <= 2.0 * self.robot_radius):
                raise ValueError(
                    f"workspace upper corner {upper} must exceed the lower corner {lower} by more "
                    f"than the robot diameter {2 * self.robot_radius} on every axis")
            if dim is not None and lower.size != dim:
                raise ValueError(f"workspace has dimension {lower.size} but dim is {dim}")
            dim = lower.size
            self.workspace = (lower, upper)
        parsed = []
        for index, raw in enumerate(obstacles):
            parsed.append(_make_obstacle(raw, index, dim))
            dim = parsed[-1].vertices.shape[1]
        if dim is None:
            raise ValueError("World needs obstacles, a workspace, or dim= to know its dimension")
        self.dim = int(dim)
        self._obstacles = parsed
        self._solver = solver if solver is not None else _solver()
        self._options = _solver_options(self._solver)
        self._hint = {False: 1.0, True: 1.0}  # query radius hints: point, set
        self._build_scene_graph()

    # ----------------------------------------------------------------- setup
    def _build_scene_graph(self) -> None:
        self._index = {}
        self._culled_only = set()  # geometry ids whose SceneGraph distance is only a lower bound
        if not self._obstacles:
            return
        points = np.vstack([o.vertices for o in self._obstacles])
        self._centre = points.mean(axis=0)
        self._radius = float(np.linalg.norm(points - self._centre, axis=1).max())
        height = 10.0 * (1.0 + self._radius + float(np.abs(self._centre).max()))
        self._scene_graph = SceneGraph()
        source = self._scene_graph.RegisterSource("world")
        for i, obstacle in enumerate(self._obstacles):
            pose, shape, exact = self._shape(obstacle, height)
            instance = GeometryInstance(pose, shape, f"obstacle{i}")
            instance.set_proximity_properties(ProximityProperties())
            gid = self._scene_graph.RegisterAnchoredGeometry(source, instance)
            self._index[gid] = i
            if not exact:
                self._culled_only.add(gid)
        self._sg_context = self._scene_graph.CreateDefaultContext()
        self._query_object = self._scene_graph.get_query_output_port().Eval(self._sg_context)
        self._point3 = np.zeros(3)
        self._edges = _EdgeTable.build(self._obstacles) if self.dim == 2 else None

    def _shape(self, obstacle: Obstacle, height: float):
        """(pose, shape, exact) of an obstacle for SceneGraph.

        A Box when the obstacle is one (Drake's analytic point distance is
        several times cheaper than the general convex one), else a Convex. In
        2-D the shape is extruded over z in [-height, height]; at z = 0 its 3-D
        distance is the 2-D distance. Drake's mesh distance refuses slivers
        (very sharp edges or pointy needles): a 2-D polygon with an interior
        angle under MIN_MESH_ANGLE, or any Convex that fails a probe query,
        gets its bounding box instead, so that SceneGraph only culls it
        (``exact`` False) and its distance comes from the closed form (2-D)
        or the distance QP (3-D).
        """
        v = obstacle.vertices
        box = _box_pose(v)
        if box is None:
            if self.dim == 2 and _min_interior_angle(v) < MIN_MESH_ANGLE:
                return self._bounding_box(v, height)
            if self.dim == 2:
                k = v.shape[0]
                v = np.vstack([np.column_stack([v, np.full(k, -height)]),
                               np.column_stack([v, np.full(k, height)])])
            convex = Convex(v.T, "obstacle")
            if not _mesh_distance_works(convex, v):
                return self._bounding_box(obstacle.vertices, height)
            return RigidTransform(), convex, True
        size, rotation, centre = box
        if self.dim == 2:
            return self._extruded_box(size, rotation, centre, height, True)
        return RigidTransform(RotationMatrix(rotation), centre), Box(*size), True

    def _bounding_box(self, vertices: np.ndarray, height: float):
        low, high = vertices.min(axis=0), vertices.max(axis=0)
        size, centre = np.maximum(high - low, 1e-9), 0.5 * (low + high)
        if self.dim == 2:
            return self._extruded_box(size, np.eye(2), centre, height, False)
        return RigidTransform(centre), Box(*size), False

    @staticmethod
    def _extruded_box(size, rotation, centre, height, exact):
        rotation = np.block([[rotation, np.zeros((2, 1))], [np.zeros((1, 2)), np.ones((1, 1))]])
        return (RigidTransform(RotationMatrix(rotation), np.r_[centre, 0.0]),
                Box(size[0], size[1], 2.0 * height), exact)

    # ------------------------------------------------------------ properties
    @property
    def obstacles(self) -> list[np.ndarray]:
        """Hull vertices (k, d) of each obstacle."""
        return [o.vertices.copy() for o in self._obstacles]

    @property
    def obstacle_sets(self) -> list[HPolyhedron]:
        """Each obstacle as a Drake ``HPolyhedron``."""
        return [o.hpolyhedron() for o in self._obstacles]

    def __repr__(self) -> str:
        return (f"World(dim={self.dim}, obstacles={len(self._obstacles)}, "
                f"robot_radius={self.robot_radius}, workspace={self.workspace})")

    # --------------------------------------------------------------- queries
    def _check_point(self, p, name: str = "p") -> np.ndarray:
        return as_finite_vector(p, name, self.dim)

    def _near(self, point: np.ndarray, threshold: float) -> list[tuple[float, int]]:
        """(signed distance, obstacle index) for every obstacle within threshold of point.

        May list a few farther ones too (2-D: every polygon whose broad-phase
        box is within threshold); every distance listed is exact.
        """
        self._point3[:self.dim] = point
        results = self._query_object.ComputeSignedDistanceToPoint(self._point3, threshold)
        index = self._index
        if self._culled_only:
            found, boxed = [], []
            for r in results:
                if r.id_G in self._culled_only:
                    boxed.append(index[r.id_G])
                else:
                    found.append((r.distance, index[r.id_G]))
            if boxed and self.dim == 2:
                ids = tuple(sorted(boxed))
                exact = _polygon_point_distances(point, self._edges.group(ids))
                found.extend(zip(exact.tolist(), ids))
            for i in (boxed if self.dim == 3 else ()):
                found.append((self._polytope_point_distance(point, i), i))
            return found
        return [(r.distance, index[r.id_G]) for r in results]

    def _candidates(self, point: np.ndarray, reach: float, upper: float):
        """Obstacles that can be nearer than ``upper`` to a set inside B(point, reach).

        Returns (distance from point, index) sorted by distance, for every
        obstacle with distance - reach <= min(upper, nearest distance): any
        farther obstacle is farther from the set than the nearest one is from
        ``point`` (which lies in the set). The query radius starts at a hint
        (the last radius needed) and grows, because SceneGraph's cost grows
        with the number of geometries inside it.
        """
        if not self._obstacles:
            return []
        key = reach > 0.0
        cap = upper + reach
        threshold = min(self._hint[key], cap)
        far = float(np.linalg.norm(point - self._centre)) + self._radius
        while True:
            found = self._near(point, threshold)
            if found:
                nearest = min(d for d, _ in found)
                need = min(upper, max(nearest, 0.0)) + reach
                if threshold >= need:
                    self._hint[key] = 1.5 * need + 1e-3
                    found = [item for item in found if item[0] <= need]
                    found.sort()
                    return found
                threshold = need
            else:
                if threshold >= cap or threshold > far:
                    return []
                threshold = min(4.0 * threshold, cap, far + 1.0)

    def _wall_gap(self, lowest: np.ndarray, highest: np.ndarray) -> float:
        """Signed distance from a box [lowest, highest] to the workspace's outside."""
        if self.workspace is None:
            return math.inf
        lower, upper = self.workspace
        return float(min((lowest - lower).min(), (upper - highest).min()))

    def clearance(self, p) -> float:
        """Signed distance [m] of point p to the boundary of free space (positive in F).

        The distance to the nearest obstacle or workspace wall minus rho;
        negative inside an (inflated) obstacle or outside the workspace.
        """
        p = self._check_point(p)
        return self._point_clearance(p)

    def _point_clearance(self, p: np.ndarray) -> float:
        walls = self._wall_gap(p, p)
        candidates = self._candidates(p, 0.0, max(walls, 0.0))
        nearest = candidates[0][0] if candidates else math.inf
        return min(walls, nearest) - self.robot_radius

    def contains(self, p) -> bool:
        """True when p is in the free space F."""
        return self.clearance(p) >= 0.0

    def ball_clearance(self, center: np.ndarray, radius: float) -> float:
        """set_clearance of the ball B(center, radius), in closed form (unchecked)."""
        walls = max(0.0, self._wall_gap(center - radius, center + radius))
        # dist(B(c, R), O) = max(0, dist(c, O) - R) grows with dist(c, O): only the
        # nearest obstacle matters, so search as for a point, out to walls + R.
        candidates = self._candidates(center, 0.0, walls + radius)
        if candidates:
            walls = min(walls, max(0.0, candidates[0][0] - radius))
        return walls - self.robot_radius

    def polytope_clearance(self, vertices: np.ndarray) -> float:
        """set_clearance of conv(vertices), (p, d) (unchecked)."""
        # The vertex mean lies in the set and, unlike y, near its middle: the
        # ball about it that holds the set is small, so few obstacles are fetched.
        anchor = vertices.sum(axis=0) * (1.0 / vertices.shape[0])
        best = max(0.0, self._wall_gap(vertices.min(axis=0), vertices.max(axis=0)))
        offsets = vertices - anchor
        reach = float(np.sqrt((offsets * offsets).sum(axis=1).max()))
        candidates = self._candidates(anchor, reach, best)
        if not candidates:
            return best - self.robot_radius
        best = min(best, max(0.0, candidates[0][0]))
        if self.dim == 2:
            # The nearest obstacle first: its exact distance usually culls the
            # rest, which then go in one vectorised batch.
            first_distance, first = candidates[0]
            if first_distance - reach < best:
                best = min(best, float(_polygon_distances(vertices, self._edges.group((first,)))[0]))
            ids = tuple(sorted(i for d, i in candidates[1:] if d - reach < best))
            if ids and best > 0.0:
                best = min(best, float(_polygon_distances(vertices, self._edges.group(ids)).min()))
            return best - self.robot_radius
        best = _nearest_first(candidates, reach, best,
                              lambda index: self._qp_polytope_distance(vertices, index))
        return best - self.robot_radius

    def ellipsoid_clearance(self, center: np.ndarray, axes: np.ndarray) -> float:
        """set_clearance of {center + axes u : ||u|| <= 1}, axes (d, d) (unchecked)."""
        extent = np.linalg.norm(axes, axis=1)
        best = max(0.0, self._wall_gap(center - extent, center + extent))
        reach = float(np.linalg.norm(axes, 2))
        candidates = self._candidates(center, reach, best)
        if candidates:
            best = min(best, max(0.0, candidates[0][0]))
        best = _nearest_first(candidates, reach, best,
                              lambda index: self._ellipsoid_distance(center, axes, index))
        return best - self.robot_radius

    def set_clearance(self, convex_set) -> float:
        """dist(M, boundary of F) for a convex set M: min over obstacles and walls of dist - rho.

        Args:
            convex_set: a Drake ``Point``, ``Hyperellipsoid``, ``VPolytope`` or
                bounded ``HPolyhedron`` of dimension d.

        Returns:
            Clearance [m]; <= 0 when M touches or crosses an inflated obstacle.
        """
        if not hasattr(convex_set, "ambient_dimension"):
            raise ValueError(
                f"convex_set must be a Drake Point, Hyperellipsoid, VPolytope or HPolyhedron, got {convex_set!r}")
        if convex_set.ambient_dimension() != self.dim:
            raise ValueError(
                f"convex_set has dimension {convex_set.ambient_dimension()} but the world has dimension {self.dim}")
        if isinstance(convex_set, Point):
            return self.polytope_clearance(np.asarray(convex_set.x(), float).reshape(1, -1))
        if isinstance(convex_set, Hyperellipsoid):
            axes = np.linalg.inv(np.asarray(convex_set.A()))
            center = np.asarray(convex_set.center(), float)
            gram = axes @ axes.T
            if np.allclose(gram, gram[0, 0] * np.eye(self.dim), rtol=1e-12, atol=0.0):
                return self.ball_clearance(center, float(np.sqrt(gram[0, 0])))
            return self.ellipsoid_clearance(center, axes)
        if isinstance(convex_set, HPolyhedron):
            if not convex_set.IsBounded():
                raise ValueError("convex_set must be bounded")
            convex_set = VPolytope(convex_set)
        if isinstance(convex_set, VPolytope):
            return self.polytope_clearance(np.asarray(convex_set.vertices(), float).T)
        raise ValueError(
            f"convex_set must be a Drake Point, Hyperellipsoid, VPolytope or HPolyhedron, got {type(convex_set).__name__}")

    # -------------------------------------------------------- narrow phase
    def _polytope_point_distance(self, point: np.ndarray, index: int) -> float:
        """Signed distance from a point to obstacle ``index`` without SceneGraph (3-D)."""
        obstacle = self._obstacles[index]
        inside = float(np.max(obstacle.normals @ point - obstacle.offsets))
        if inside <= 0.0:
            return inside  # minus the depth: the nearest facet plane
        return self._qp_polytope_distance(point[None, :], index)

    def _qp_polytope_distance(self, vertices: np.ndarray, index: int) -> float:
        """dist(conv(vertices), obstacle) by the obstacle's prebuilt QP, certified."""
        obstacle = self._obstacles[index]
        count = vertices.shape[0]
        program = obstacle.programs.get(count)
        if program is None:
            program = obstacle.programs[count] = _PolytopeDistanceQP(obstacle, count, self._solver,
                                                                          self._options)
        a, b = program.closest_points(vertices)
        return _certified_distance(a, b, lambda w: float(np.min(vertices @ w)), obstacle)

    def _ellipsoid_distance(self, center: np.ndarray, axes: np.ndarray, index: int) -> float:
        from pydrake.solvers import MathematicalProgram

        obstacle = self._obstacles[index]
        prog = MathematicalProgram()
        u = prog.NewContinuousVariables(self.dim, "u")
        b = prog.NewContinuousVariables(self.dim, "b")
        t = prog.NewContinuousVariables(1, "t")
        # ||u|| <= 1
        prog.AddLorentzConeConstraint(np.vstack([np.zeros(self.dim), np.eye(self.dim)]),
                                      np.r_[1.0, np.zeros(self.dim)], u)
        prog.AddLinearConstraint(obstacle.normals, np.full(obstacle.offsets.size, -np.inf),
                                 obstacle.offsets, b)
        # ||center + axes u - b|| <= t, minimise t (a second-order cone program).
        prog.AddLorentzConeConstraint(
            np.vstack([np.r_[np.zeros(2 * self.dim), 1.0],
                       np.hstack([axes, -np.eye(self.dim), np.zeros((self.dim, 1))])]),
            np.r_[0.0, center], np.concatenate([u, b, t]))
        prog.AddLinearCost([1.0], t)
        result = self._solver.Solve(prog, None, self._options)
        if not result.is_success():
            raise SolverFailure(f"ellipsoid distance program failed: {result.get_solution_result()}")
        a = center + axes @ result.GetSolution(u)
        b = result.GetSolution(b)
        support_min = lambda w: float(center @ w - np.linalg.norm(axes.T @ w))  # noqa: E731
        return max(_certified_distance(a, b, support_min, obstacle),
                   _face_polished_gap(center, axes, obstacle, b, support_min))

