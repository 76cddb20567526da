"""What a planar range sensor sees: the exact visible region and exact beam ranges, compiled.

The sensor at x with range R and field of view Phi sees
V(x) = {z : |z - x| <= R, z in the field of view, [x, z] meets no obstacle}
(obstacles not inflated). Between consecutive *critical angles* (the angles of
the edges' ends, of the points where an edge crosses the range circle, of the
points where two edges cross, and the field of view's ends) the same edge is the
nearest along every ray, or none is within R: the boundary of V there is that
edge's piece between the two rays (exact), or the range arc, replaced by chords
at most ARC_STEP apart. A chord lies inside the disk sector, which holds no
obstacle, so the polygon is inscribed in V: it misses at most
R (1 - cos(ARC_STEP / 2)) of V's depth along a ray (6.1e-4 R for 4 degrees).

A beam lidar is the same sensor sampled: ``cast_rays`` gives each beam's exact
free length, min(R, the nearest hit).

Why compiled (numba): a scan meets tens to hundreds of edges; each critical
interval needs the nearest edge along one ray. In numpy that is thousands of
small calls per scan; compiled it is well under a millisecond.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from drake_gov.geometry.sort_kernels import sorted_values, stable_argsort

#: Largest angle between the chords' ends on a range arc [rad] (see the docstring's bound).
ARC_STEP = math.radians(4.0)
#: Critical angles closer than this are one [rad].
ANGLE_TOLERANCE = 1e-13
#: Slack [rad] of the angular-span tests that choose which pieces are tested exactly: a piece
#: that misses a ray by more than this is missed along it by more than the ray-hit test's
#: 1e-12 of its length unless it is a million times longer than its distance (so the spans
#: only skip tests that would miss).
SPAN_SLACK = 1e-6
#: Consecutive boundary vertices closer than this [m] on both axes are one (rounding).
MERGE_DISTANCE = 1e-12
_TWO_PI = 2.0 * math.pi


@njit(cache=True)
def _ray_hit(px, py, c, s, sx, sy, vx, vy):
    """Distance along the ray p + u (c, s), u >= 0, to the segment s + t v, t in [0, 1]; inf if none."""
    den = c * vy - s * vx
    if den == 0.0:
        return math.inf
    wx, wy = sx - px, sy - py
    u = (wx * vy - wy * vx) / den
    t = (wx * s - wy * c) / den
    if u < 0.0 or t < -1e-12 or t > 1.0 + 1e-12:
        return math.inf
    return u


@njit(cache=True)
def _line_hit(px, py, c, s, sx, sy, vx, vy):
    """Distance along the ray to the line through the segment (its piece spans the ray)."""
    den = c * vy - s * vx
    if den == 0.0:
        return math.inf
    return ((sx - px) * vy - (sy - py) * vx) / den


@njit(cache=True)
def _local_edges(px, py, radius, starts, vectors, owners):
    """Indices and [t0, t1] of the edges' pieces inside the closed disk B(p, R), but for the
    obstacle edges that face away from p.

    An obstacle's edges run counter-clockwise (sensor_edges), so p strictly on an edge's
    inner side means the edge faces away: a ray from p (outside the obstacle) that meets
    it inside the disk has entered the obstacle before, through an edge facing p, nearer
    and also inside the disk. Such an edge is never the nearest, and its ends' angles fall
    where a nearer edge is the boundary. Dropping them halves the edges the quadratic loops
    see. The workspace walls (owner -2), seen from inside, are all kept.
    """
    count = starts.shape[0]
    keep = np.empty(count, np.int64)
    t0s = np.empty(count)
    t1s = np.empty(count)
    k = 0
    r2 = radius * radius
    for e in range(count):
        wx, wy = starts[e, 0] - px, starts[e, 1] - py
        vx, vy = vectors[e, 0], vectors[e, 1]
        if owners[e] >= 0 and vy * wx - vx * wy > 0.0:  # v x (p - s) > 0: p on the inner side
            continue
        a = vx * vx + vy * vy
        b = 2.0 * (wx * vx + wy * vy)
        cc = wx * wx + wy * wy - r2
        disc = b * b - 4.0 * a * cc
        if a == 0.0 or disc < 0.0:
            continue
        root = math.sqrt(disc)
        lo = max(0.0, (-b - root) / (2.0 * a))
        hi = min(1.0, (-b + root) / (2.0 * a))
        if lo > hi:
            continue
        keep[k] = e
        t0s[k] = lo
        t1s[k] = hi
        k += 1
    return keep[:k], t0s[:k], t1s[:k]


@njit(cache=True)
def _relative(angle, base):
    a = (angle - base) % _TWO_PI
    return a


@njit(cache=True)
def _spans(px, py, base, ax, ay, bx, by):
    """(lows, highs, piece) of the pieces' angular spans seen from p, relative to ``base`` and
    sorted by their start: a piece not through p subtends less than pi, one interval, or two
    where it wraps past the angle 0; a piece through p spans everything."""
    m = ax.shape[0]
    lows = np.empty(2 * m)
    highs = np.empty(2 * m)
    piece = np.empty(2 * m, np.int64)
    n = 0
    for k in range(m):
        if (ax[k] == px and ay[k] == py) or (bx[k] == px and by[k] == py):
            lo, hi = -1.0, _TWO_PI + 1.0
        else:
            alpha = _relative(math.atan2(ay[k] - py, ax[k] - px), base)
            beta = _relative(math.atan2(by[k] - py, bx[k] - px), base)
            lo, hi = min(alpha, beta), max(alpha, beta)
            if abs(hi - lo - math.pi) <= SPAN_SLACK:  # p on the piece
                lo, hi = -1.0, _TWO_PI + 1.0
            elif hi - lo > math.pi:  # through the angle 0: [hi, 2 pi) and [0, lo]
                lows[n], highs[n], piece[n] = hi, _TWO_PI + 1.0, k
                n += 1
                lo, hi = -1.0, lo
        lows[n], highs[n], piece[n] = lo, hi, k
        n += 1
    order = stable_argsort(lows[:n])
    return lows[:n][order], highs[:n][order], piece[:n][order]


@njit(cache=True)
def visible_polygon(px, py, radius, base, fov, starts, vectors, owners, arc_step):
    """The visible region's polygon (k, 2), each vertex's owner (k,), and the junctions (j, 2)
    with their second owners (j,).

    Angles are measured from ``base`` (the field of view's first edge) over
    [0, fov]; fov = 2 pi for all around. An owner is the obstacle index of the
    edge the vertex lies on, -1 for the range arc and the apex. Where the boundary
    passes from one obstacle's edge to another's at a point they share (overlapping
    or touching obstacles), the polygon has one vertex, owned by the first; the
    junctions list it again for the second, so each obstacle is credited with both
    ends of what was seen of it (the seen hulls).
    """
    ids, t0s, t1s = _local_edges(px, py, radius, starts, vectors, owners)
    m = ids.shape[0]
    # Clipped pieces' ends.
    ax = np.empty(m)
    ay = np.empty(m)
    bx = np.empty(m)
    by = np.empty(m)
    for k in range(m):
        e = ids[k]
        ax[k] = starts[e, 0] + t0s[k] * vectors[e, 0]
        ay[k] = starts[e, 1] + t0s[k] * vectors[e, 1]
        bx[k] = starts[e, 0] + t1s[k] * vectors[e, 0]
        by[k] = starts[e, 1] + t1s[k] * vectors[e, 1]
    full = fov >= _TWO_PI - 1e-12
    angles = [0.0]
    if not full:
        angles.append(fov)
    for k in range(m):
        for qx, qy in ((ax[k], ay[k]), (bx[k], by[k])):
            if qx != px or qy != py:
                a = _relative(math.atan2(qy - py, qx - px), base)
                if full or a <= fov:
                    angles.append(a)
    lows, highs, span_of = _spans(px, py, base, ax, ay, bx, by)
    # Where two pieces cross (overlapping obstacles): the nearest edge changes there. Only
    # pieces whose angular spans overlap can cross (spans sorted by their start).
    for first in range(lows.shape[0]):
        for second in range(first + 1, lows.shape[0]):
            if lows[second] > highs[first] + SPAN_SLACK:
                break
            i, j = min(span_of[first], span_of[second]), max(span_of[first], span_of[second])
            if i == j:
                continue
            dx1, dy1 = bx[i] - ax[i], by[i] - ay[i]
            dx2, dy2 = bx[j] - ax[j], by[j] - ay[j]
            den = dx1 * dy2 - dy1 * dx2
            if den == 0.0:
                continue
            wx, wy = ax[j] - ax[i], ay[j] - ay[i]
            t = (wx * dy2 - wy * dx2) / den
            u = (wx * dy1 - wy * dx1) / den
            if 0.0 < t < 1.0 and 0.0 < u < 1.0:
                qx, qy = ax[i] + t * dx1, ay[i] + t * dy1
                a = _relative(math.atan2(qy - py, qx - px), base)
                if full or a <= fov:
                    angles.append(a)
    critical = sorted_values(np.array(angles))
    stop = _TWO_PI if full else fov
    points = []
    owner = []
    if not full:
        points.append((px, py))
        owner.append(-1)
    n = critical.shape[0]
    # A sweep over the intervals in angular order: only the pieces whose span holds the
    # interval's middle ray (within SPAN_SLACK) are tested against it.
    active = np.empty(lows.shape[0], np.int64)
    count = 0
    added = 0
    for k in range(n):
        a = critical[k]
        b = critical[k + 1] if k + 1 < n else stop
        if b - a <= ANGLE_TOLERANCE:
            continue
        middle = 0.5 * (a + b)
        while added < lows.shape[0] and lows[added] - SPAN_SLACK <= middle:
            active[count] = added
            count += 1
            added += 1
        kept = 0
        for slot in range(count):
            if highs[active[slot]] + SPAN_SLACK >= middle:
                active[kept] = active[slot]
                kept += 1
        count = kept
        mid = base + middle
        c, s = math.cos(mid), math.sin(mid)
        best, nearest = radius, -1
        for slot in range(count):
            q = span_of[active[slot]]
            hit = _ray_hit(px, py, c, s, ax[q], ay[q], bx[q] - ax[q], by[q] - ay[q])
            # The lowest index on a tie, as a loop over all pieces in order would pick.
            if hit < best or (hit == best and nearest >= 0 and q < nearest):
                best, nearest = hit, q
        if nearest >= 0:
            e = ids[nearest]
            for end in (a, b):
                ce, se = math.cos(base + end), math.sin(base + end)
                u = _line_hit(px, py, ce, se, ax[nearest], ay[nearest], bx[nearest] - ax[nearest],
                              by[nearest] - ay[nearest])
                u = min(max(u, 0.0), radius)
                points.append((px + u * ce, py + u * se))
                owner.append(owners[e])
        else:
            steps = max(1, int(math.ceil((b - a) / arc_step)))
            for j in range(steps + 1):
                end = a + (b - a) * j / steps
                points.append((px + radius * math.cos(base + end), py + radius * math.sin(base + end)))
                owner.append(-1)
    out = np.empty((len(points), 2))
    ids_out = np.empty(len(points), np.int64)
    junctions = np.empty((len(points), 2))
    junction_ids = np.empty(len(points), np.int64)
    k = 0
    g = 0
    for j in range(len(points)):
        x, y = points[j]
        # One vertex where two edges meet at a critical angle: their two roundings of the
        # same point (1e-15 m apart) would otherwise fold the ring back on itself.
        if k > 0 and abs(x - out[k - 1, 0]) <= MERGE_DISTANCE and abs(y - out[k - 1, 1]) <= MERGE_DISTANCE:
            if owner[j] >= 0 and owner[j] != ids_out[k - 1]:
                junctions[g, 0], junctions[g, 1] = x, y
                junction_ids[g] = owner[j]
                g += 1
            continue
        out[k, 0], out[k, 1] = x, y
        ids_out[k] = owner[j]
        k += 1
    if k > 1 and abs(out[0, 0] - out[k - 1, 0]) <= MERGE_DISTANCE and abs(out[0, 1] - out[k - 1, 1]) <= MERGE_DISTANCE:
        k -= 1
        if ids_out[k] >= 0 and ids_out[k] != ids_out[0]:
            junctions[g, 0], junctions[g, 1] = out[k, 0], out[k, 1]
            junction_ids[g] = ids_out[k]
            g += 1
    return out[:k], ids_out[:k], junctions[:g], junction_ids[:g]


@njit(cache=True)
def cast_rays(px, py, radius, angles, starts, vectors, owners):
    """(N,) free length of each ray p + u (cos a, sin a): min(R, the nearest edge hit)."""
    ids, t0s, t1s = _local_edges(px, py, radius, starts, vectors, owners)
    out = np.full(angles.shape[0], radius)
    for k in range(angles.shape[0]):
        c, s = math.cos(angles[k]), math.sin(angles[k])
        for q in range(ids.shape[0]):
            e = ids[q]
            hit = _ray_hit(px, py, c, s, starts[e, 0], starts[e, 1], vectors[e, 0], vectors[e, 1])
            if hit < out[k]:
                out[k] = hit
    return out


def sensor_edges(world) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(starts (e, 2), vectors (e, 2), owners (e,)) of every obstacle edge of a 2-D World and of
    its workspace walls (owner -2), the true obstacles, not inflated."""
    starts, vectors, owners = [], [], []
    for i, obstacle in enumerate(world.convex_obstacles):
        v = obstacle.vertices
        edges = np.roll(v, -1, axis=0) - v
        if (v[:, 0] * edges[:, 1] - v[:, 1] * edges[:, 0]).sum() < 0.0:  # clockwise: _local_edges needs ccw
            v = v[::-1]
        starts.append(v)
        vectors.append(np.roll(v, -1, axis=0) - v)
        owners.append(np.full(len(v), i))
    if world.workspace is not None:
        (x0, y0), (x1, y1) = world.workspace
        corners = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], float)
        starts.append(corners)
        vectors.append(np.roll(corners, -1, axis=0) - corners)
        owners.append(np.full(4, -2))
    if not starts:
        return np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0, np.int64)
    return (np.ascontiguousarray(np.vstack(starts), float), np.ascontiguousarray(np.vstack(vectors), float),
            np.concatenate(owners).astype(np.int64))
