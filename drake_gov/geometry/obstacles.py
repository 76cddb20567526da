"""Obstacle parsing and types: convex obstacles as hull vertices and facets.

An obstacle is given as a (k, d) vertex array (its convex hull; every listed
vertex must be a hull vertex), a bounded Drake ``HPolyhedron`` or a
``VPolytope``, in 2-D or 3-D.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.geometry.optimization import HPolyhedron, VPolytope
from scipy.spatial import ConvexHull, QhullError

from drake_gov._validation import EntryError, as_finite_matrix


@dataclass
class Obstacle:
    """One convex obstacle: hull vertices and facets n . x <= offset (unit n).

    Attributes:
        vertices: (k, d) hull vertices; counter-clockwise in 2-D.
        normals: (m, d) outward unit facet normals.
        offsets: (m,) facet offsets.
        edges: 2-D only, (k, 2) edge vectors v[j+1] - v[j].
        edge_lengths2: 2-D only, (k,) squared edge lengths.
    """

    vertices: np.ndarray
    normals: np.ndarray
    offsets: np.ndarray
    edges: np.ndarray | None = None
    edge_lengths2: np.ndarray | None = None

    @property
    def dim(self) -> int:
        return int(self.vertices.shape[1])

    def hpolyhedron(self) -> HPolyhedron:
        """The obstacle as a Drake ``HPolyhedron``."""
        return HPolyhedron(self.normals, self.offsets)

    def signed_distance_lower(self, point: np.ndarray) -> float:
        """max over facets of n . p - offset: minus the depth inside, a lower bound outside."""
        return float(np.max(self.normals @ point - self.offsets))


def min_interior_angle(vertices: np.ndarray) -> float:
    """Smallest interior angle [rad] of a convex polygon (k, 2) given in order."""
    before = np.roll(vertices, 1, axis=0) - vertices
    after = np.roll(vertices, -1, axis=0) - vertices
    cosines = (before * after).sum(axis=1) / (np.linalg.norm(before, axis=1) * np.linalg.norm(after, axis=1))
    return float(np.arccos(np.clip(cosines, -1.0, 1.0)).min())


def box_pose(vertices: np.ndarray):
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


def box_vertices(lower, upper) -> np.ndarray:
    """(2^d, d) corners of the axis-aligned box [lower, upper]."""
    lower, upper = np.asarray(lower, float), np.asarray(upper, float)
    d = lower.size
    corners = np.array(np.meshgrid(*[(0.0, 1.0)] * d, indexing="ij")).reshape(d, -1).T
    return lower + corners * (upper - lower)


def polygon_facets(corners: np.ndarray) -> tuple[np.ndarray, ...]:
    """(corners, edges, squared edge lengths, outward unit normals, offsets) of n convex
    polygons given by their corners (n, k, 2), counter-clockwise, each (n, k, ...): the
    facets from the edges directly, without a convex hull (unchecked)."""
    corners = np.ascontiguousarray(corners, dtype=float)
    edges = np.roll(corners, -1, axis=1) - corners
    lengths2 = np.einsum("nkd,nkd->nk", edges, edges)
    normals = np.stack([edges[..., 1], -edges[..., 0]], axis=-1) / np.sqrt(lengths2)[..., None]
    offsets = np.einsum("nkd,nkd->nk", normals, corners)
    return corners, edges, lengths2, normals, offsets


def polygon_obstacles(corners: np.ndarray) -> list[Obstacle]:
    """Obstacles of n convex polygons given by their corners (n, k, 2), counter-clockwise.

    The fast path for occupancy-grid maps (tens of thousands of cells' rectangles) and the
    seen hulls a sensed run plans among: the facets come from the edges directly
    (polygon_facets), without a convex hull per obstacle, so the caller must pass convex
    polygons in order (maps.map_obstacles and sensing.replanning do).
    """
    corners, edges, lengths2, normals, offsets = polygon_facets(corners)
    return [Obstacle(corners[i], normals[i], offsets[i], edges[i], lengths2[i]) for i in range(len(corners))]


def parse_obstacle(raw, index: int, dim: int | None) -> Obstacle:
    """An Obstacle from a vertex array, HPolyhedron or VPolytope (checked), or an
    Obstacle made by this module (polygon_obstacles), taken as it is.

    Args:
        raw: the obstacle as given.
        index: its position in the obstacle list, for error messages.
        dim: the world's dimension if already known, else None.

    Raises:
        ValueError: naming ``obstacles[index]``: wrong shape, non-finite,
            degenerate (fewer than d+1 affinely independent points), non-convex
            (a listed vertex inside the hull), unbounded, or of the wrong dimension.
    """
    name = f"obstacles[{index}]"
    check_convex = False
    if isinstance(raw, Obstacle):
        if dim is not None and raw.dim != dim:
            raise EntryError(name, f"has dimension {raw.dim} but the world has dimension {dim}")
        return raw
    if isinstance(raw, HPolyhedron):
        if not raw.IsBounded():
            raise EntryError(name, "must be a bounded HPolyhedron")
        points = np.asarray(VPolytope(raw).vertices()).T
    elif isinstance(raw, VPolytope):
        points = np.asarray(raw.vertices()).T
    else:
        points = as_finite_matrix(raw, name)
        check_convex = True
    if points.ndim != 2 or points.shape[1] not in (2, 3):
        raise EntryError(name, f"must be a (k, 2) or (k, 3) vertex array, got shape {points.shape}")
    if not np.all(np.isfinite(points)):
        raise EntryError(name, "must have finite coordinates (no NaN or inf)")
    d = points.shape[1]
    if dim is not None and d != dim:
        raise EntryError(name, f"has dimension {d} but the world has dimension {dim}")
    centred = points - points.mean(axis=0)
    scale = max(1.0, float(np.abs(centred).max())) if points.size else 1.0
    if points.shape[0] < d + 1 or np.linalg.matrix_rank(centred, tol=1e-9 * scale) < d:
        raise EntryError(
            name, f"is degenerate: a {d}-D obstacle needs at least {d + 1} affinely "
            f"independent vertices, got {points.shape[0]} points spanning fewer dimensions")
    try:
        hull = ConvexHull(points)
    except QhullError as error:
        raise EntryError(name, f"is degenerate: {error}") from error
    normals = hull.equations[:, :d]
    offsets = -hull.equations[:, d]
    if check_convex:
        # A listed vertex strictly inside the hull means the polygon was non-convex.
        depth = (points @ normals.T - offsets).max(axis=1)
        inner = np.flatnonzero(depth < -1e-9 * scale)
        if inner.size:
            raise EntryError(
                name, f"is not convex: vertex {int(inner[0])} {points[inner[0]]} lies inside "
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
