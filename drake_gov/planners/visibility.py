"""Exact visibility graphs among inflated convex obstacles (2-D and 3-D).

An obstacle O inflated by a ball of radius r is not a polytope. It is replaced
by the circumscribed polytope {x : u . x <= h_O(u) + r for u in U}, with h_O the
support function of O and U the facet normals of O plus a uniform set of
directions: it contains O + B(r) (the safe side), and each of its vertices lies
within r (1/cos(delta/2) - 1) of O + B(r), delta the largest angle between
neighbouring directions. Adding directions only shrinks it, so more directions
never make a path longer. The shortest path among these polytopes runs through
their vertices (2-D) or along their edges (3-D), so a graph over those points,
joined where the segment enters no polytope's interior, holds it;
``scipy.sparse.csgraph.dijkstra`` finds it.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linprog
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import ConvexHull, HalfspaceIntersection

from drake_gov.planners.visibility_kernel import free_points, leaves_own, stack, valid_pairs

#: Segments may graze a polytope by this much (relative to the scene's size)
#: without counting as entering it: tangent segments touch by construction.
GRAZE = 1e-9
#: Support directions closer than this [rad] count as one (outer_polytope).
SAME_DIRECTION = 1e-9


def circle_directions(count: int) -> np.ndarray:
    """(count, 2) unit vectors at angles 2 pi k / count."""
    angles = 2.0 * np.pi * np.arange(count) / count
    return np.column_stack([np.cos(angles), np.sin(angles)])


def sphere_directions(level: int) -> np.ndarray:
    """Unit vectors of an icosahedron subdivided ``level`` times (12, 42, 162, ...),
    each level a superset of the one before."""
    t = (1.0 + 5.0 ** 0.5) / 2.0
    points = np.array([[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t],
                       [0, -1, -t], [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]], float)
    points /= np.linalg.norm(points, axis=1)[:, None]
    faces = ConvexHull(points).simplices
    for _ in range(level):
        index = {tuple(np.round(p, 12)): i for i, p in enumerate(points)}
        new_points, new_faces = list(points), []

        # The current level's tables bound as defaults: each level's midpoints are its own.
        def middle(a, b, points=points, index=index, new_points=new_points):
            m = points[a] + points[b]
            m /= np.linalg.norm(m)
            key = tuple(np.round(m, 12))
            if key not in index:
                index[key] = len(new_points)
                new_points.append(m)
            return index[key]

        for a, b, c in faces:
            ab, bc, ca = middle(a, b), middle(b, c), middle(c, a)
            new_faces += [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]
        points, faces = np.array(new_points), np.array(new_faces)
    return points


def outer_polytope(vertices: np.ndarray, normals: np.ndarray, radius: float, directions: np.ndarray,
                   box=None):
    """The circumscribed polytope of conv(vertices) + B(radius).

    Args:
        vertices: (k, d) the obstacle's vertices.
        normals: (m, d) its facet normals (kept exactly: flat sides stay flat).
        radius: the inflation r [m].
        directions: (q, d) extra unit directions.
        box: 3-D only, (lower, upper) of the free region: the corners returned
            are those of the polytope clipped to it, so that an obstacle that
            spans the room (a pillar) still has corners where its edges meet
            the floor and ceiling.

    Returns:
        (A, b, corners): the polytope {x : A x <= b} (unclipped) and the (p, d)
        corners that path nodes start from.
    """
    d = vertices.shape[1]
    units = np.vstack([normals, directions])
    if d == 2:
        angles = np.arctan2(units[:, 1], units[:, 0])
        # Directions within SAME_DIRECTION of an earlier one (the facet normals come first, so
        # they are kept) are dropped, measured around the circle: two nearly parallel
        # neighbours would meet at a corner far off or anywhere along their lines (an angle of
        # pi and one of -pi are the same direction, but far apart in the sorted order).
        apart = np.abs((angles[:, None] - angles[None, :] + np.pi) % (2.0 * np.pi) - np.pi)
        kept = ~np.triu(apart < SAME_DIRECTION, 1).any(axis=0)
        units = units[kept][np.argsort(angles[kept])]
    b = (vertices @ units.T).max(axis=0) + radius
    if d == 2:
        # Neighbouring support lines in angular order meet at the vertices.
        nxt = np.roll(np.arange(len(units)), -1)
        det = units[:, 0] * units[nxt, 1] - units[:, 1] * units[nxt, 0]
        corners = np.column_stack([(b * units[nxt, 1] - b[nxt] * units[:, 1]) / det,
                                   (units[:, 0] * b[nxt] - units[nxt, 0] * b) / det])
        return units, b, corners
    halfspaces = np.column_stack([units, -b])
    inside = vertices.mean(axis=0)
    if box is not None:
        lower, upper = box
        eye = np.eye(d)
        halfspaces = np.vstack([halfspaces, np.column_stack([eye, -upper]), np.column_stack([-eye, lower])])
        inside = np.clip(inside, lower + 1e-6 * (upper - lower), upper - 1e-6 * (upper - lower))
        if np.any(halfspaces[:, :d] @ inside + halfspaces[:, d] >= 0.0):
            # The obstacle's centre is not strictly inside the clipped polytope: find a point that is.
            inside = _interior_point(halfspaces)
            if inside is None:  # the obstacle does not reach into the free box
                return units, b, np.empty((0, d))
    corners = HalfspaceIntersection(halfspaces, inside).intersections
    hull = ConvexHull(corners)
    return units, b, corners[hull.vertices]


def _interior_point(halfspaces: np.ndarray):
    """A point strictly inside {x : A x + c <= 0} (Chebyshev centre by linear programming), or None."""

    A, c = halfspaces[:, :-1], halfspaces[:, -1]
    norms = np.linalg.norm(A, axis=1)
    d = A.shape[1]
    # max s subject to A x + s |a| <= -c
    result = linprog(np.r_[np.zeros(d), -1.0], A_ub=np.column_stack([A, norms]), b_ub=-c,
                     bounds=[(None, None)] * d + [(0, None)])
    if not result.success or result.x[-1] <= 1e-9:
        return None
    return result.x[:d]


def polytope_edges(corners: np.ndarray) -> list[tuple[int, int]]:
    """The true edges (not face diagonals) of a 3-D convex polytope's vertex list."""
    hull = ConvexHull(corners)
    planes = np.round(hull.equations, 9)
    edges = set()
    for f, simplex in enumerate(hull.simplices):
        for j in range(3):
            a, b = simplex[j], simplex[(j + 1) % 3]
            other = hull.neighbors[f][(j + 2) % 3]  # the facet across edge (a, b)
            if not np.array_equal(planes[f], planes[other]):
                edges.add((min(a, b), max(a, b)))
    return sorted(edges)


def blocked(starts: np.ndarray, ends: np.ndarray, A: np.ndarray, b: np.ndarray, graze: float) -> np.ndarray:
    """(s,) True where the segment start->end enters the interior of {x : A x <= b}.

    Cyrus-Beck clipping against the polytope shrunk by ``graze``: the segment
    meets the open interior iff the clipped parameter interval is non-empty.
    """
    direction = ends - starts
    rate = direction @ A.T  # (s, m)
    slack = (b - graze)[None, :] - starts @ A.T
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = slack / rate
    low = np.where(rate < 0.0, ratio, -np.inf).max(axis=1)
    high = np.where(rate > 0.0, ratio, np.inf).min(axis=1)
    parallel_out = ((rate == 0.0) & (slack < 0.0)).any(axis=1)
    return (np.maximum(low, 0.0) < np.minimum(high, 1.0)) & ~parallel_out


class VisibilityGraph:
    """Shortest paths among circumscribed inflated obstacles inside a box.

    Args:
        polytopes: list of (A, b, corners) from outer_polytope.
        box: (lower, upper) of the region the path must stay in, or None.
        extra_nodes: (k, d) points that are always nodes (start and goal first).
        edges_per_polytope: 3-D only, the edges along which points are added.
        edge_spacing: 3-D only, points are added inside each edge at most this
            far apart [m] (None: corners only).
        scale: the scene's size [m], for the grazing tolerance.
    """

    def __init__(self, polytopes, box, extra_nodes: np.ndarray, *, edges_per_polytope=None,
                 edge_spacing: float | None = None, scale: float = 1.0):
        self.polytopes = polytopes
        self.graze = GRAZE * max(1.0, scale)
        dim = extra_nodes.shape[1]
        self.edges = edges_per_polytope
        extra = len(extra_nodes)
        if dim == 2 or edge_spacing is None:
            # Corners only: every polytope's at once (a numpy pass per polytope was a fifth of a
            # sensed corridor's replan).
            counts = np.array([len(c) for _, _, c in polytopes], dtype=np.int64)
            ends = np.cumsum(counts)
            nodes = np.vstack([extra_nodes] + [c for _, _, c in polytopes])
            owner = np.concatenate([np.full(extra, -1), np.repeat(np.arange(len(polytopes)), counts)])
            corner = np.concatenate([np.full(extra, -1), np.arange(int(counts.sum())) - np.repeat(ends - counts,
                                                                                                 counts)])
            edge_of = np.full((len(nodes), 2), -1)
        else:
            nodes, owner = [extra_nodes], [np.full(extra, -1)]
            corner, edge_of = [np.full(extra, -1)], [np.full((extra, 2), -1)]
            for i, (_, _, corners) in enumerate(polytopes):
                points = [corners]
                corner_ids = [np.arange(len(corners))]
                edge_ids = [np.full((len(corners), 2), -1)]
                for a, c in edges_per_polytope[i]:
                    count = int(np.ceil(np.linalg.norm(corners[c] - corners[a]) / edge_spacing)) - 1
                    if count <= 0:
                        continue
                    t = np.arange(1, count + 1) / (count + 1)
                    points.append(corners[a] + t[:, None] * (corners[c] - corners[a]))
                    corner_ids.append(np.full(count, -1))
                    edge_ids.append(np.tile([a, c], (count, 1)))
                points = np.vstack(points)
                nodes.append(points)
                owner.append(np.full(len(points), i))
                corner.append(np.concatenate(corner_ids))
                edge_of.append(np.vstack(edge_ids))
            nodes, owner, corner = np.vstack(nodes), np.concatenate(owner), np.concatenate(corner)
            edge_of = np.vstack(edge_of)
        if dim == 2 and polytopes and all(len(c) for _, _, c in polytopes):
            # outer_polytope's corners are the vertices _box_of would compute again.
            firsts = np.cumsum([0] + [len(c) for _, _, c in polytopes[:-1]])
            corners = nodes[extra:]
            self._lows = np.minimum.reduceat(corners, firsts, axis=0)
            self._highs = np.maximum.reduceat(corners, firsts, axis=0)
        else:
            boxes = [self._box_of(A, b) for A, b, _ in polytopes]
            self._lows = np.array([low for low, _ in boxes]).reshape(-1, dim)
            self._highs = np.array([high for _, high in boxes]).reshape(-1, dim)
        self.boxes = list(zip(self._lows, self._highs, strict=True))
        self._stacked = stack(polytopes) if polytopes else None
        keep = np.ones(len(nodes), bool)
        keep[len(extra_nodes):] = self._free(nodes[len(extra_nodes):], box)
        #: (n, d) graph nodes; the polytope each belongs to (-1: extra) and its corner index.
        self.nodes, self.owner, self.corner = nodes[keep], owner[keep], corner[keep]
        self.edge_of = edge_of[keep]
        self.active = self._active_normals()
        # Broad phase: bit k of side[i][node] says the node is beyond polytope i's
        # bounding box on side k (above or below an axis); a segment can meet the
        # box only if its two ends share no such side.
        self.sides = np.zeros((len(self.boxes), len(self.nodes)), np.uint8)
        if self.boxes:
            lows, highs = self._lows, self._highs
            for k in range(dim):  # all boxes at once
                self.sides |= (self.nodes[None, :, k] >= highs[:, None, k]).astype(np.uint8) << k
                self.sides |= (self.nodes[None, :, k] <= lows[:, None, k]).astype(np.uint8) << (k + dim)

    @staticmethod
    def _box_of(A, b):
        """The bounding box of {x : A x <= b}, from its vertices."""
        dim = A.shape[1]
        if dim == 2:
            nxt = np.roll(np.arange(len(A)), -1)
            det = A[:, 0] * A[nxt, 1] - A[:, 1] * A[nxt, 0]
            corners = np.column_stack([(b * A[nxt, 1] - b[nxt] * A[:, 1]) / det,
                                       (A[:, 0] * b[nxt] - A[nxt, 0] * b) / det])
        else:
            halfspaces = np.column_stack([A, -b])
            corners = HalfspaceIntersection(halfspaces, _interior_point(halfspaces)).intersections
        return corners.min(axis=0), corners.max(axis=0)

    def _active_normals(self) -> np.ndarray:
        """(n, k, d): the facet normals active at each node (repeated to a common k).

        A segment leaving a boundary point p of a convex polytope enters its
        interior iff it points inwards across every facet active at p, so
        ``max_k a_k . (q - p) >= 0`` is an exact test against the node's own polytope.
        """
        n, dim = self.nodes.shape
        active = np.zeros((n, 1, dim))
        owned = np.flatnonzero(self.owner >= 0)
        if not owned.size:
            return active
        # Every owned node against its polytope's facets at once, padded to the most facets
        # (was a numpy call per node: a sixth of a corridor replan).
        A, b, first, count = self._stacked
        slots = np.arange(int(count.max()))
        owner = self.owner[owned]
        rows = first[owner][:, None] + np.minimum(slots[None, :], count[owner][:, None] - 1)
        residual = np.abs(np.einsum("nkd,nd->nk", A[rows], self.nodes[owned]) - b[rows])
        mask = (residual <= 1e3 * self.graze) & (slots[None, :] < count[owner][:, None])
        found = mask.sum(axis=1)
        width = max(1, int(found.max()))
        # Each node's active rows in order, repeated cyclically to the common width.
        order = np.argsort(~mask, axis=1, kind="stable")
        picks = order[np.arange(len(owned))[:, None], np.arange(width)[None, :] % np.maximum(found, 1)[:, None]]
        active = np.zeros((n, width, dim))
        has = found > 0
        active[owned[has]] = A[np.take_along_axis(rows, picks, axis=1)[has]]
        return active

    def _leaves_own(self) -> np.ndarray:
        """(n, n) True where the line from node i through node j is tangent to i's own polytope.

        The segment i -> j leaves without entering i's polytope iff
        max_k a_k . (q - p) >= 0 over the facets a_k active at p. A shortest
        path bends around a polytope at p, and in the plane of its two segments
        both lines support the polytope's cross-section, so the line may not
        enter backwards either: min_k a_k . (q - p) <= 0. One compiled pass over
        all pairs; extra nodes (start, goal) have zero rows and always pass.
        """
        offsets = np.einsum("nkd,nd->nk", self.active, self.nodes)
        return leaves_own(np.ascontiguousarray(self.active), np.ascontiguousarray(offsets),
                          np.ascontiguousarray(self.nodes, dtype=float), self.graze)  # compiled: visibility_kernel

    def _free(self, points: np.ndarray, box) -> np.ndarray:
        keep = np.ones(len(points), bool)
        if box is not None:
            keep &= np.all((points >= box[0] - self.graze) & (points <= box[1] + self.graze), axis=1)
        if self._stacked is None or not len(points):
            return keep
        # Only points inside a polytope's bounding box can be inside it (compiled: visibility_kernel).
        low, high = np.ascontiguousarray(self._lows), np.ascontiguousarray(self._highs)
        return free_points(np.ascontiguousarray(points, dtype=float), keep, low, high, *self._stacked, self.graze)

    def _candidate_pairs(self) -> tuple[np.ndarray, np.ndarray]:
        leaves = self._leaves_own()
        first, second = np.nonzero(np.triu(leaves & leaves.T, 1))
        if self.nodes.shape[1] != 2:
            return first, second
        # 2-D: a shortest path leaves and enters a polygon's vertex tangentially, so
        # keep a pair only if each end's neighbours on its polygon lie on one side.
        # Each node's neighbours on its polygon, for all pairs at once (a numpy pass per
        # polygon cost more than the tests).
        owned = self.owner >= 0
        before, after = np.zeros_like(self.nodes), np.zeros_like(self.nodes)
        if owned.any():
            corners = np.vstack([c for _, _, c in self.polytopes])
            counts = np.array([len(c) for _, _, c in self.polytopes])
            starts = np.cumsum(counts) - counts
            polygon, index = self.owner[owned], self.corner[owned]
            before[owned] = corners[starts[polygon] + (index - 1) % counts[polygon]]
            after[owned] = corners[starts[polygon] + (index + 1) % counts[polygon]]
        keep = np.ones(first.size, bool)
        for ends, others in ((first, second), (second, first)):
            mine = owned[ends]
            if not mine.any():
                continue
            p, q = self.nodes[ends[mine]], self.nodes[others[mine]]
            line = q - p
            back, ahead = before[ends[mine]] - p, after[ends[mine]] - p
            cross_b = line[:, 0] * back[:, 1] - line[:, 1] * back[:, 0]
            cross_a = line[:, 0] * ahead[:, 1] - line[:, 1] * ahead[:, 0]
            tol = self.graze * np.linalg.norm(line, axis=1)
            tangent = (cross_b * cross_a >= 0.0) | (np.abs(cross_b) <= tol) | (np.abs(cross_a) <= tol)
            keep[np.flatnonzero(mine)[~tangent]] = False
        return first[keep], second[keep]

    def shortest_path(self, source: int = 0, target: int = 1) -> np.ndarray | None:
        """The (m, d) waypoints of the shortest path between two of the extra nodes, or None."""
        found = self.shortest_node_path(source, target)
        return None if found is None else self.nodes[found]

    def shortest_node_path(self, source: int = 0, target: int = 1) -> np.ndarray | None:
        """The node indices of the shortest path between two of the extra nodes, or None."""
        first, second = self._candidate_pairs()
        if self._stacked is not None and first.size:
            # (The ends' own polytopes were tested exactly in _candidate_pairs.)
            valid = valid_pairs(np.ascontiguousarray(self.nodes, dtype=float), first.astype(np.int64),
                                second.astype(np.int64), self.owner.astype(np.int64), self.sides,
                                *self._stacked, self.graze)
            first, second = first[valid], second[valid]
        lengths = np.linalg.norm(self.nodes[first] - self.nodes[second], axis=1)
        n = len(self.nodes)
        graph = csr_matrix((np.r_[lengths, lengths], (np.r_[first, second], np.r_[second, first])), shape=(n, n))
        distances, predecessors = dijkstra(graph, directed=False, indices=source, return_predecessors=True)
        if not np.isfinite(distances[target]):
            return None
        path = [target]
        while path[-1] != source:
            path.append(predecessors[path[-1]])
        return np.array(path[::-1])

    def is_clear(self, waypoints: np.ndarray) -> bool:
        """True when no segment of the polyline enters a polytope's interior (or leaves the box)."""
        for A, b, _ in self.polytopes:
            if blocked(waypoints[:-1], waypoints[1:], A, b, self.graze).any():
                return False
        return True
