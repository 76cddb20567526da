"""Supporting half-spaces of the obstacles near a point: the CBF filter's barrier rows.

For a convex obstacle O and a point p outside it, with q the point of O nearest
to p and n = (p - q)/||p - q||, the half-space {z : n . (z - q) >= 0} holds p and
not the interior of O (O lies in n . (z - q) <= 0). So h(z) = n . (z - q) - rho
>= 0 keeps a disk of radius rho around z out of O at this instant, and, with n
and q frozen, h is linear in z: each derivative of h is n . z^(i) and the
exponential CBF condition is linear in the input (drake_gov.baselines.cbf_qp).
The point-to-polygon distance itself is only C1 (its normal jumps from an edge to
a vertex), which is why the filter freezes the half-space for a step instead of
differentiating the distance n times.

The workspace walls are half-spaces already (h = x_k - lower_k - rho and
upper_k - x_k - rho): exact, nothing frozen.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from drake_gov._validation import InputError
from drake_gov.geometry.narrow_2d import EdgeTable

#: A point closer than this to an obstacle [m] has no direction to it; the nearest
#: edge's outward normal is used instead (the robot is touching it: h <= -rho).
CONTACT_DISTANCE = 1e-12


@dataclass
class HalfSpaces:
    """The barrier rows at a point: k half-spaces n_j . (z - q_j) >= 0.

    Attributes:
        normals: (k, d) unit normals n_j, pointing from the obstacle to the point.
        distances: (k,) n_j . (p - q_j) = dist(p, O_j) [m] (the walls: the gap to each).
        features: (k,) labels of what each row supports: an obstacle's edge row of the
            world's edge table (>= 0), or -1 - 2 k - s for workspace wall k (s = 0
            lower, 1 upper); a change of this set is a half-space switch.
    """

    normals: np.ndarray
    distances: np.ndarray
    features: np.ndarray


class NearbyObstacles:
    """The supporting half-spaces of every obstacle and wall within ``cutoff`` of a point (2-D).

    Args:
        world: a 2-D drake_gov.World.
        cutoff: obstacles and walls farther than this from the point [m] give no row.
    """

    def __init__(self, world, cutoff: float):
        if world.dim != 2:
            raise InputError(f"the CBF-QP baseline runs in 2-D worlds, got a {world.dim}-D world "
                             "(closest points of 3-D polytopes are not built)")
        self.world = world
        self.cutoff = float(cutoff)
        obstacles = world.convex_obstacles  # the broad phase's indices are into these
        # Our own copy of the edge table: World keeps its own private; this one is read only here.
        self._table = EdgeTable.build(obstacles) if obstacles else None
        self._walls = world.workspace

    def at(self, point: np.ndarray) -> HalfSpaces:
        """The rows at ``point`` (2,), nearest obstacles first, then the walls within the cutoff."""
        found = []
        if self._table is not None:
            # candidates(p, reach, 0): every obstacle with signed distance <= reach (p outside them all).
            found = [(d, i) for d, i, _ in self.world.broad_phase.candidates(point, self.cutoff, 0.0)
                     if d <= self.cutoff]
        if found:
            signed, ids = (np.array(column) for column in zip(*found, strict=True))
            normals, distances, features = _supports(float(point[0]), float(point[1]), *self._arrays(),
                                                     ids.astype(np.int64))
            inside = signed < 0.0
            if inside.any():  # inside an obstacle (a collision): its nearest edge's outward normal, h < 0
                normals[inside] = self._table.normal[features[inside]]
                distances[inside] = signed[inside]
        else:
            normals, distances, features = np.empty((0, 2)), np.empty(0), np.empty(0, dtype=np.int64)
        if self._walls is None:
            return HalfSpaces(normals, distances, features)
        lower, upper = self._walls
        rows_n, rows_d, rows_f = [normals], [distances], [features]
        for k in range(2):
            for side, gap in ((0, point[k] - lower[k]), (1, upper[k] - point[k])):
                if gap <= self.cutoff:
                    normal = np.zeros((1, 2))
                    normal[0, k] = 1.0 if side == 0 else -1.0
                    rows_n.append(normal)
                    rows_d.append(np.array([gap]))
                    rows_f.append(np.array([-1 - 2 * k - side]))
        return HalfSpaces(np.vstack(rows_n), np.concatenate(rows_d), np.concatenate(rows_f))

    def _arrays(self) -> tuple:
        t = self._table
        return t.start, t.vector, t.inverse_length2, t.normal, t.first, t.count


@njit(cache=True)
def _supports(px, py, start, vector, inverse_length2, edge_normal, first, count, ids):
    """Per obstacle of ``ids``: the unit direction from its nearest boundary point to p,
    the distance, and the edge row that point lies on."""
    k = ids.size
    normals = np.empty((k, 2))
    distances = np.empty(k)
    features = np.empty(k, dtype=np.int64)
    for n in range(k):
        lo = first[ids[n]]
        best, best_row, bx, by = math.inf, lo, 0.0, 0.0
        for j in range(lo, lo + count[ids[n]]):
            rx, ry = px - start[j, 0], py - start[j, 1]
            t = (rx * vector[j, 0] + ry * vector[j, 1]) * inverse_length2[j]
            t = min(1.0, max(0.0, t))
            gx, gy = rx - t * vector[j, 0], ry - t * vector[j, 1]
            d2 = gx * gx + gy * gy
            if d2 < best:
                best, best_row, bx, by = d2, j, gx, gy
        d = math.sqrt(best)
        features[n] = best_row
        if d > CONTACT_DISTANCE:
            normals[n, 0], normals[n, 1] = bx / d, by / d
        else:
            normals[n, 0], normals[n, 1] = edge_normal[best_row, 0], edge_normal[best_row, 1]
        distances[n] = d
    return normals, distances, features
