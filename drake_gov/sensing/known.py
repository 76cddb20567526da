"""The known free space K_t and the sensed safety level sigma_K that trusts only what was seen.

K_t is the union of the visible regions V(x_s) of the scans s up to t (memory on) or the
last one (memory off), with the robot's footprint (its disk, by an inscribed polygon) at
every scan position: each V(x_s) lies in the true free workspace (its polygon is inscribed,
scan.py), and so does the robot's disk wherever it has been, so K_t lies in the free space.
Unions are shapely's (GEOS's OverlayNG, in floating point with its own snapping fallbacks).

The sensed safety level is sigma_K(X, y) = max(0, dist(M, boundary of K_t) - rho) while the
robot's position x is inside K_t, else 0, with M the robot's motion range prediction,
computed exactly as sigma is: K's boundary rings, cut into segments (each a rectangle 2 nm
wide about it: more obstacle, the safe side), are the obstacles of a World
(``World.from_convex_polygons``), whose set_clearance is dist(M, boundary) - rho.

Why sigma_K <= sigma, so the paper's safety argument holds unchanged: sigma_K > 0 means x is
inside K and M does not meet K's boundary; M is connected and holds x, so M lies in the
interior of K, at distance d = dist(M, boundary of K) = dist(M, R^2 \\ K) from its complement,
and M + B(d) lies in K, inside the free space. Every obstacle point is therefore at least d
from M: dist(M, obstacles) >= d and sigma >= sigma_K. This holds whatever K_t is, so with
memory off a shrinking K can only stop the governor, never let the robot leave a set that
was seen free.

With a noisy sensor (robust.RobustBounds: ranges within delta_r of the truth along every ray, a
scan placed in the map by a rigid motion that moves each point it saw by at most delta_p), each
scan is eroded by delta_r + delta_p before the union, and the footprint shrunk by delta_p: still
K_t lies in the free space. Proof: let V be the true visible region (star-shaped from the
sensor), V_r the one the ranges describe (r_hat(theta) <= r(theta) + delta_r along each ray) and
T the placement (|T(u) - u| <= delta_p). A point z of the erosion of T(V_r) by delta_r + delta_p
has the ball B(z, delta_r + delta_p) inside T(V_r), so T^-1 of it, the ball of the same radius
about T^-1(z), lies in V_r; |T^-1(z) - z| <= delta_p, so B(z, delta_r) lies in V_r too, and the
point z + delta_r u_theta on z's ray is in V_r: |z| + delta_r <= r_hat(theta) <= r(theta) + delta_r,
so z is in V (grazing rays included: the argument uses only the ray through z, whatever the
boundary's slope there). The erosion is shapely's inward buffer, whose round joins are chords of
arcs about V's reflex vertices; it is taken at delta / cos(pi / (4 QUAD_SEGMENTS)), so that the
chords stay delta from the vertices (the safe side). The footprint at the placed position, shrunk
by delta_p, lies inside the disk at the true one.

K as computed differs from the exact union of what was seen by rounding only, and by a bound
kept with it (``KnownMap.drift``) that sigma_K adds to rho with ROUNDING_MARGIN: each update
is GEOS's floating-point union (intersection points rounded; where its noding fails it snaps
vertices by at most its tolerance, 1e-12 of the coordinates' magnitude) and, once K has grown
by RESIMPLIFY since the last one, a simplification within SIMPLIFY (1 nm: Douglas-Peucker moves
the boundary by at most that, dropping the collinear vertices that shadows leave on obstacle
edges). So an update moves K by at most SIMPLIFY + OVERLAY_ERROR |coordinates| beyond the exact
union of its pieces, and drift, the sum of these over the run, bounds how far K reaches beyond
everything seen: at most about 1 nm a scan, 10 um after ten thousand scans (17 minutes at 10
Hz). The pieces are the scans' polygons drawn in by SHRINK and the footprints (left out where
the polygon holds the footprint's disk already), so their union lies inside the exact one.
(Snap-rounding the unions to a 1 um grid, as sessions 6 and 7 did, or rounding K's vertices to
it kept GEOS's noding fast, but could in principle move a boundary further at every update,
with no bound over a run; drawing each polygon in by SHRINK keeps it fast with a bound.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import shapely
from numba import njit
from pydrake.common.value import Value
from pydrake.systems.framework import LeafSystem
from shapely.geometry import Polygon

from drake_gov.geometry import World

#: Segments per quarter circle of the erosion's round joins (its radius is grown to keep them safe).
QUAD_SEGMENTS = 4
#: K is simplified within this [m] (Douglas-Peucker, topology kept; see RESIMPLIFY): a
#: simplification moves K's boundary by at most this.
SIMPLIFY = 1e-9
#: Each visible polygon is scaled about its scan position by 1 - SHRINK / (its farthest
#: vertex's distance) [m] before the union: V is star-shaped from there, so the scaled one
#: lies inside it (K only smaller: the safe side, by at most SHRINK). Unscaled, every scan's
#: edges on a wall lie on the wall's line up to 1e-16 m of rounding and cross each other at
#: random, GEOS's noding fails and falls back to snapping (0.8 ms a union on the corridor);
#: scaled, two scans' edges on a wall are parallel, SHRINK d / R apart for scans whose
#: distances to it differ by d, and the union stays on its fast path (0.05-0.15 ms).
SHRINK = 1e-7
#: K is simplified again once its vertex count exceeds this many times its count after the last
#: simplification (the collinear vertices a few scans leave slow the union less than a
#: simplification per scan costs).
RESIMPLIFY = 1.2
#: What GEOS's floating-point union may move a vertex by, relative to the coordinates'
#: magnitude: its snapping fallback's tolerance is 1e-12 of it; twice that, for the rounding
#: of intersection points too.
OVERLAY_ERROR = 2e-12
#: Added to the robot radius in sigma_K [m], with ``KnownMap.drift``: the footprint polygon's
#: rounding and the distance kernels' (far less).
ROUNDING_MARGIN = 1e-5
#: The seen hulls (planning only): a point farther than this [m] outside its hull grows it,
#: and hulls are simplified within it (one corner seen from two places, 1e-15 m apart, would
#: leave an edge whose normal is noise).
HULL_TOLERANCE = 1e-6
#: No points (an obstacle not seen before).
NO_POINTS = np.zeros((0, 2))
#: Segments of the inscribed polygon of the robot's footprint disk per quarter circle.
FOOTPRINT_QUAD_SEGMENTS = 8


#: The unit circle's inscribed polygon (4 FOOTPRINT_QUAD_SEGMENTS corners, counter-clockwise),
#: scaled and moved for each footprint (a buffered point costs four times as much).
_ANGLES = np.arange(4 * FOOTPRINT_QUAD_SEGMENTS) * (0.5 * np.pi / FOOTPRINT_QUAD_SEGMENTS)
_UNIT_FOOTPRINT = np.column_stack([np.cos(_ANGLES), np.sin(_ANGLES)])


def footprint(position: np.ndarray, radius: float) -> Polygon:
    """The polygon inscribed in the disk B(position, radius) (inside it, up to a rounding of a
    few 1e-16 m, which ROUNDING_MARGIN covers: the safe side)."""
    return Polygon(np.asarray(position, float)[:2] + radius * _UNIT_FOOTPRINT)


def boundary_segments(region) -> np.ndarray:
    """(n, 2, 2) the segments of a shapely (multi)polygon's boundary rings, none of length 0.

    Every part's rings: ``get_rings`` of a MultiPolygon (K in pieces: two scans that did not
    overlap, or a scan made valid in pieces) is empty, which would leave sigma_K no boundary.
    """
    coordinates, ring = shapely.get_coordinates(shapely.get_rings(shapely.get_parts(region)), return_index=True)
    return _ring_segments(coordinates, ring)


@njit(cache=True)
def _ring_segments(coordinates, ring):
    """The segments between consecutive points of one ring (each ring repeats its first point),
    but those of length 0 (compiled: a dozen numpy passes cost 25 us a scan)."""
    n = coordinates.shape[0]
    segments = np.empty((max(n - 1, 0), 2, 2))
    k = 0
    for i in range(n - 1):
        if ring[i] != ring[i + 1]:
            continue
        ax, ay, bx, by = coordinates[i, 0], coordinates[i, 1], coordinates[i + 1, 0], coordinates[i + 1, 1]
        if ax == bx and ay == by:
            continue
        segments[k, 0, 0], segments[k, 0, 1], segments[k, 1, 0], segments[k, 1, 1] = ax, ay, bx, by
        k += 1
    return segments[:k]


@dataclass
class KnownMap:
    """One scan's knowledge, immutable once made (so sharing it is copying it).

    Attributes:
        region: K_t (shapely geometry).
        position: (2,) the robot's position at the scan [m].
        seen: {obstacle index: the convex hull (shapely) of the points seen on its boundary}
            (for planning: it lies inside the true convex obstacle).
        seen_version: counts the hulls' growth (the planner rechecks its path when it changes).
        robot_radius: rho [m].
        hull_vertices: {obstacle index: (m, 2) the hull's vertices in order} (``seen``'s).
        drift: how far [m] K may reach beyond the exact union of everything seen (the module
            docstring), added to rho in sigma_K.
    """

    region: object
    position: np.ndarray
    seen: dict
    robot_radius: float
    seen_version: int = 0
    hull_vertices: dict = field(default_factory=dict, repr=False)
    drift: float = 0.0
    _world: World | None = field(default=None, repr=False)
    #: K's vertex count after its last simplification (the next comes once it has grown by RESIMPLIFY).
    simplified_size: int = 0

    def __deepcopy__(self, memo):
        return self  # immutable: Drake's copies of a context share it

    @property
    def world(self) -> World:
        """The World whose obstacles are K's boundary segments: its set_clearance is
        dist(M, boundary of K) - rho - ROUNDING_MARGIN - drift, that is sigma_K before the max
        while the robot's position is inside K (``holds``)."""
        if self._world is None:
            self._world = World.from_convex_polygons(boundary_segments(self.region),
                                                     self.robot_radius + ROUNDING_MARGIN + self.drift)
        return self._world

    def holds(self, x: float, y: float) -> bool:
        """True when the point (x, y) is in K's interior (GEOS's point-in-polygon test)."""
        return bool(shapely.contains_xy(self.region, x, y))

    def safety_level(self, prediction, state: np.ndarray, y: np.ndarray, position: np.ndarray) -> float:
        """sigma_K [m] of a prediction for the robot state, governor position y (2,) and robot
        position (2,) (the SensedSafetyAssessment's value, without its failure handling)."""
        if not self.holds(float(position[0]), float(position[1])):
            return 0.0
        return max(0.0, float(prediction.set_clearance(self.world, state, y)))

    @property
    def explored_area(self) -> float:
        """The area of K [m^2]."""
        return float(self.region.area)


def update(previous: KnownMap | None, scan, robot_radius: float, memory: bool = True, erosion: float = 0.0,
           placement: float = 0.0) -> KnownMap:
    """The KnownMap after one scan (sensing.sensor.Scan): its visible polygon, the robot's
    footprint at the scan position, and with ``memory`` everything known before; the seen
    hulls take in every point the scan met on an obstacle (the polygon's vertices and its
    junctions, so each obstacle gets both ends of what was seen of it). A noisy sensor's scan
    is eroded by ``erosion`` = delta_r + delta_p [m] and its footprint shrunk by ``placement`` =
    delta_p [m] (the module docstring proves that K stays inside the free space)."""
    visible = scan.visible
    pieces = []
    centre = np.asarray(scan.position, float)[:2]
    if len(visible) >= 3:
        reach = float(np.sqrt(((visible - centre) ** 2).sum(axis=1).max()))
        # Drawn in towards the scan position (V is star-shaped from it, so this is inside V).
        polygon = shapely.polygons(centre + (1.0 - SHRINK / max(reach, SHRINK)) * (visible - centre))
        if not polygon.is_valid:  # a star polygon with touching spikes: its valid form, same points
            polygon = shapely.make_valid(polygon)
        if erosion > 0.0:  # its chords stay erosion away from the reflex vertices (module docstring)
            polygon = polygon.buffer(-erosion / math.cos(math.pi / (4 * QUAD_SEGMENTS)), quad_segs=QUAD_SEGMENTS)
        if not polygon.is_empty:
            pieces.append(polygon)  # first: the one K is least likely to cover already
    # The footprint, unless the polygon holds the whole disk about the position already (a
    # 360-degree scan nearly always: then K is the same set without it, and unions are faster).
    radius = robot_radius - placement
    if radius > 0.0 and (not pieces or not (
            pieces[0].geom_type == "Polygon" and shapely.contains_xy(pieces[0], *centre)
            and shapely.distance(shapely.Point(centre), pieces[0].boundary) > radius)):
        pieces.append(footprint(centre, radius))
    keep = memory and previous is not None
    points, point_owners = visible, scan.owners
    if len(scan.junctions):
        points, point_owners = np.vstack([visible, scan.junctions]), np.concatenate([scan.owners, scan.junction_owners])
    seen, vertices, grown = _grow_hulls(previous.seen if keep else {}, previous.hull_vertices if keep else {},
                                        points, point_owners)
    version = (previous.seen_version if keep else 0) + grown
    position = centre.copy()
    if keep and all(previous.region.covers(piece) for piece in pieces):
        # Nothing new (a robot standing or looking where it has looked): the same K and its World.
        return KnownMap(previous.region, position, seen, float(robot_radius), version, vertices, previous.drift,
                        previous._world, previous.simplified_size)
    if keep:
        pieces.append(previous.region)
    # Each scan leaves vertices along the obstacle edges it met (where its shadows began);
    # once other scans fill the shadows they are collinear and only slow the union and the
    # segments' World: simplifying drops them (13,000 vertices after 180 scans: 1,500), once
    # they have added up (a simplification costs about what a union does).
    region = shapely.union_all(pieces)
    drift = (previous.drift if keep else 0.0) + OVERLAY_ERROR * float(np.abs(region.bounds).max())
    size = shapely.get_num_coordinates(region)
    simplified = previous.simplified_size if keep else 0
    if size > RESIMPLIFY * simplified:
        region = shapely.simplify(region, SIMPLIFY)
        drift += SIMPLIFY
        simplified = shapely.get_num_coordinates(region)
    return KnownMap(region, position, seen, float(robot_radius), version, vertices, drift, simplified_size=simplified)


def _grow_hulls(seen: dict, vertices: dict, visible: np.ndarray, owners: np.ndarray) -> tuple[dict, dict, int]:
    """The seen hulls {obstacle index: hull (shapely)} and their vertices {index: (m, 2) in
    order} grown by one scan's vertices on obstacles, and how many grew (had a point farther
    than HULL_TOLERANCE from the hull: a new hull, or one that reaches farther)."""
    mine = owners >= 0
    if not mine.any():
        return seen, vertices, 0
    order = np.argsort(owners[mine], kind="stable")
    points = np.ascontiguousarray(visible[mine][order])
    ids, first = np.unique(owners[mine][order], return_index=True)
    ends = np.append(first, len(points)).astype(np.int64)
    ids = ids.tolist()
    olds = [vertices.get(index, NO_POINTS) for index in ids]
    sizes = np.array([len(old) for old in olds], dtype=np.int64)
    grows = _beyond_hulls(points, ends, np.vstack(olds), np.append(0, np.cumsum(sizes)), HULL_TOLERANCE)
    if not grows.any():
        return seen, vertices, 0
    seen, vertices = dict(seen), dict(vertices)
    for j in np.flatnonzero(grows).tolist():
        hull = shapely.simplify(shapely.MultiPoint(np.vstack([olds[j], points[ends[j]:ends[j + 1]]])).convex_hull,
                                HULL_TOLERANCE)
        coordinates = shapely.get_coordinates(hull)
        seen[ids[j]] = hull
        vertices[ids[j]] = coordinates[:-1] if hull.geom_type == "Polygon" else coordinates
    return seen, vertices, int(grows.sum())


@njit(cache=True)
def _beyond_hulls(points, ends, hulls, hull_ends, tolerance):
    """(g,) True for each group of points (rows ends[j]:ends[j + 1]) with a point farther than
    ``tolerance`` from its convex hull (rows hull_ends[j]:hull_ends[j + 1], in order; none: True)."""
    groups = len(ends) - 1
    result = np.zeros(groups, dtype=np.bool_)
    for j in range(groups):
        h0, h1 = hull_ends[j], hull_ends[j + 1]
        m = h1 - h0
        if m == 0:
            result[j] = True
            continue
        area = perimeter = 0.0  # twice the signed area (the hull's orientation), the perimeter
        for i in range(m):
            a, b = hulls[h0 + i], hulls[h0 + (i + 1) % m]
            area += a[0] * b[1] - a[1] * b[0]
            perimeter += np.hypot(b[0] - a[0], b[1] - a[1])
        # A hull thinner than about the tolerance (collinear points, rounded) is measured by its
        # edges only: the sign test would take every point on its line as inside.
        solid = m >= 3 and abs(area) > tolerance * perimeter
        for p in range(ends[j], ends[j + 1]):
            px, py = points[p, 0], points[p, 1]
            inside = solid
            nearest = np.inf
            for i in range(m):
                ax, ay = hulls[h0 + i, 0], hulls[h0 + i, 1]
                bx, by = hulls[h0 + (i + 1) % m, 0], hulls[h0 + (i + 1) % m, 1]
                ex, ey = bx - ax, by - ay
                if (ex * (py - ay) - ey * (px - ax)) * area < 0.0:
                    inside = False
                length2 = ex * ex + ey * ey
                t = 0.0 if length2 == 0.0 else min(1.0, max(0.0, ((px - ax) * ex + (py - ay) * ey) / length2))
                nearest = min(nearest, np.hypot(px - ax - t * ex, py - ay - t * ey))
            if not inside and nearest > tolerance:
                result[j] = True
                break
    return result


def is_inside(known: KnownMap, points: np.ndarray) -> np.ndarray:
    """(p,) True for the points (p, 2) that K covers."""
    return shapely.covers(known.region, shapely.points(points))


class KnownFreeSpace(LeafSystem):
    """K_t from the sensor's scans: the KnownMap of everything seen (memory) or of the last scan.

    Input ports:
        scan: the sensor's last Scan (abstract).
    Output ports:
        known_map: the KnownMap K_t (abstract), recomputed only when a scan arrives.

    Its state is K before the last scan; each period it takes in that scan (the sensor's
    update at the same instant brings the next one), so known_map always holds every scan.
    """

    def __init__(self, robot_radius: float, params, name: str = "", erosion: float = 0.0, placement: float = 0.0):
        super().__init__()
        self.robot_radius, self.params = float(robot_radius), params
        #: A noisy sensor's delta_r + delta_p and delta_p [m] (update).
        self.erosion, self.placement = float(erosion), float(placement)
        self.scan_input = self.DeclareAbstractInputPort("scan", Value[object](None))
        self._index = self.DeclareAbstractState(Value[object](None))
        if params.memory:
            self.DeclarePeriodicUnrestrictedUpdateEvent(params.period, 0.0, self._update)
        self.known_map_output = self.DeclareAbstractOutputPort(
            "known_map", lambda: Value[object](None), self._calc,
            prerequisites_of_calc={self.scan_input.ticket(), self.abstract_state_ticket(self._index)})

    def _current(self, context) -> KnownMap | None:
        scan = self.scan_input.Eval(context)
        previous = context.get_abstract_state(self._index).get_value()
        if scan is None:
            return previous
        return update(previous if self.params.memory else None, scan, self.robot_radius, self.params.memory,
                      self.erosion, self.placement)

    def _update(self, context, state) -> None:
        state.get_mutable_abstract_state(self._index).set_value(self.known_map_output.Eval(context))

    def _calc(self, context, output) -> None:
        output.set_value(self._current(context))
