"""The known free space K_t and the sensed safety level sigma_K that trusts only what was seen.

K_t is the union of the visible regions V(x_s) of the scans s up to t (memory on) or the
last one (memory off), with the robot's footprint (its disk, by an inscribed polygon) at
every scan position: each V(x_s) lies in the true free workspace (its polygon is inscribed,
scan.py), and so does the robot's disk wherever it has been, so K_t lies in the free space.
Unions are shapely's (GEOS).

The sensed safety level is sigma_K(X, y) = max(0, dist(M, complement of K_t) - rho), with M
the robot's motion range prediction, computed exactly as sigma is: the complement (within
a frame around the robot) is cut into triangles (ear clipping, vertices exactly K's)
and measured by a World of those triangles.

Why sigma_K <= sigma, so the paper's safety argument holds unchanged: sigma_K > 0 means
M does not meet the closed complement of K, and M is connected and holds the robot's
position, which is in K; so M lies in the interior of K, at distance d = dist(M, R^2 \\ K)
from its complement, and M + B(d) lies in K, inside the free space. Every obstacle point is
therefore at least d from M: dist(M, obstacles) >= d and sigma >= sigma_K. This holds
whatever K_t is, so with memory off a shrinking K can only stop the governor, never let
the robot leave a set that was seen free. Near the frame's edge the complement holds the
frame's outside too, walled off as the World's workspace (more obstacle, a smaller sigma_K:
the safe side), so a robot position outside K gives sigma_K = 0 wherever it is. K is snapped to a
grid of GRID (1 um) in its unions and simplified within GRID, which moves its boundary by at
most 2 GRID: that, and rounding, is covered by ROUNDING_MARGIN (10 um), added to rho.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import shapely
from pydrake.common.value import Value
from pydrake.systems.framework import LeafSystem
from shapely.geometry import Point, Polygon, box

from drake_gov.geometry import World
from drake_gov.geometry.obstacles import polygon_obstacles

#: The grid K is snapped to and simplified within [m] (GEOS snap rounding in the unions,
#: Douglas-Peucker after them): each moves K's boundary by at most GRID.
GRID = 1e-6
#: Added to the robot radius in sigma_K [m]: above the snapping and simplification (2 GRID)
#: and rounding (far less).
ROUNDING_MARGIN = 1e-5
#: Segments of the inscribed polygon of the robot's footprint disk per quarter circle.
FOOTPRINT_QUAD_SEGMENTS = 8
#: The frame around the robot in which the complement of K is triangulated: this many sensor
#: ranges on each side, and a ring of this width [m] around it that counts as obstacle.
FRAME_RANGES = 1.25
FRAME_RING = 1.0
#: Relative difference of the triangles' area from the polygon's that sends it to GEOS.
AREA_CHECK = 1e-9


def footprint(position: np.ndarray, radius: float) -> Polygon:
    """The polygon inscribed in the disk B(position, radius) (inside it: the safe side)."""
    return Point(float(position[0]), float(position[1])).buffer(radius, quad_segs=FOOTPRINT_QUAD_SEGMENTS)


def _earcut(region) -> np.ndarray:
    """(n, 3, 2) triangles of a polygon or multipolygon with holes by ear clipping (mapbox_earcut:
    GEOS's constrained Delaunay took 8 ms for 800 vertices, ear clipping 0.6 ms)."""
    import mapbox_earcut

    found = []
    for polygon in getattr(region, "geoms", [region]):
        if polygon.geom_type != "Polygon" or polygon.is_empty:
            continue
        rings = [np.asarray(polygon.exterior.coords)[:-1]] + [np.asarray(r.coords)[:-1] for r in polygon.interiors]
        vertices = np.vstack(rings)
        ends = np.cumsum([len(r) for r in rings]).astype(np.uint32)
        found.append(vertices[mapbox_earcut.triangulate_float64(vertices, ends).reshape(-1, 3)])
    return np.vstack(found) if found else np.zeros((0, 3, 2))


def _signed_areas(corners: np.ndarray) -> np.ndarray:
    """(n,) signed areas of triangles (n, 3, 2) (positive counter-clockwise)."""
    e1, e2 = corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]
    return 0.5 * (e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])


def complement_triangles(region, frame_centre: np.ndarray, half_width: float) -> np.ndarray:
    """(n, 3, 2) counter-clockwise triangles covering the frame's outer box minus region
    clipped to the inner box (the frame of FRAME_RING around it counts as obstacle).

    Ear clipping, checked: where the triangles' area differs from the polygon's (a ring
    ear clipping cannot cut), GEOS's constrained Delaunay triangulation is used instead.
    """
    x, y = float(frame_centre[0]), float(frame_centre[1])
    inner = box(x - half_width, y - half_width, x + half_width, y + half_width)
    outer = box(x - half_width - FRAME_RING, y - half_width - FRAME_RING,
                x + half_width + FRAME_RING, y + half_width + FRAME_RING)
    rest = outer.difference(region.intersection(inner))
    corners = _earcut(rest)
    area = _signed_areas(corners)
    if abs(np.abs(area).sum() - rest.area) > AREA_CHECK * max(1.0, rest.area):
        triangles = shapely.constrained_delaunay_triangles(rest)
        corners = shapely.get_coordinates(triangles.geoms).reshape(-1, 4, 2)[:, :3]
        area = _signed_areas(corners)
    # Only triangles of no area at all are dropped (three points on a line: no point of the
    # plane is in them but on their sides); a thin one is kept, as dropping it would count
    # its unseen sliver as known free.
    keep = area != 0.0
    corners, flip = corners[keep], area[keep] < 0.0
    corners[flip] = corners[flip][:, ::-1]
    return np.ascontiguousarray(corners)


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
        sensor_range: R [m] (sets the frame of the triangulation).
    """

    region: object
    position: np.ndarray
    seen: dict
    robot_radius: float
    sensor_range: float
    seen_version: int = 0
    _world: World | None = field(default=None, repr=False)

    def __deepcopy__(self, memo):
        return self  # immutable: Drake's copies of a context share it

    @property
    def world(self) -> World:
        """The World whose obstacles are the complement of K (triangles): its set_clearance
        is dist(M, complement) - rho - ROUNDING_MARGIN, that is sigma_K before the max."""
        if self._world is None:
            half = FRAME_RANGES * self.sensor_range
            corners = complement_triangles(self.region, self.position, half)
            # Beyond the outer box is unknown too: the World's workspace walls it off.
            reach = half + FRAME_RING
            self._world = World(polygon_obstacles(corners), self.robot_radius + ROUNDING_MARGIN,
                                (self.position - reach, self.position + reach), merge=False)
        return self._world

    @property
    def explored_area(self) -> float:
        """The area of K [m^2]."""
        return float(self.region.area)

    def contains(self, point) -> bool:
        """True when the point is in K."""
        return bool(self.region.covers(Point(float(point[0]), float(point[1]))))


def update(previous: KnownMap | None, visible: np.ndarray, owners: np.ndarray, position: np.ndarray,
           robot_radius: float, sensor_range: float, memory: bool = True) -> KnownMap:
    """The KnownMap after one scan: its visible polygon (k, 2) and vertex owners (k,)
    (scan.visible_polygon), the robot's footprint at ``position``, and with ``memory``
    everything known before."""
    pieces = [footprint(position, robot_radius)]
    if len(visible) >= 3:
        polygon = Polygon(visible)
        if not polygon.is_valid:  # a star polygon with touching spikes: its valid form, same points
            polygon = shapely.make_valid(polygon)
        pieces.append(polygon)
    keep = memory and previous is not None
    seen = dict(previous.seen) if keep else {}
    version = previous.seen_version if keep else 0
    for index in np.unique(owners[owners >= 0]).tolist():
        points = visible[owners == index]
        old = seen.get(index)
        if old is not None:
            points = np.vstack([shapely.get_coordinates(old), points])
        hull = shapely.MultiPoint(points).convex_hull
        if old is None or hull.area > old.area or hull.length > old.length + GRID:
            seen[index] = hull
            version += 1
    if keep:
        pieces.append(previous.region)
    # Each scan leaves vertices along the obstacle edges it met (where its shadows began);
    # once other scans fill the shadows they are collinear and only slow the union and the
    # triangulation: simplify within GRID drops them (13,000 vertices after 180 scans: 1,500).
    region = shapely.simplify(shapely.union_all(pieces, grid_size=GRID), GRID)
    return KnownMap(region, np.asarray(position, float).copy(), seen, float(robot_radius), float(sensor_range),
                    version)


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

    def __init__(self, robot_radius: float, params, name: str = ""):
        super().__init__()
        self.robot_radius, self.params = float(robot_radius), params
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
        return update(previous if self.params.memory else None, scan.visible, scan.owners, scan.position,
                      self.robot_radius, self.params.range, self.params.memory)

    def _update(self, context, state) -> None:
        state.get_mutable_abstract_state(self._index).set_value(self.known_map_output.Eval(context))

    def _calc(self, context, output) -> None:
        output.set_value(self._current(context))
