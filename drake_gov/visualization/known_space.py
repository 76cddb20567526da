"""A sensed run's known free space K in meshcat, growing with the playback, and its obstacles
faint until first seen.

A meshcat recording keeps only transforms and properties over time, not new geometry, so K is
drawn in pieces, checked at every scan (``period``, the sensor's): with memory, K only grows, and
each scan that grows it by more than MIN_GROWTH adds one flat mesh of what is new (K minus what
is drawn: light blue, under the obstacles and their bands), shown from that scan's time on, so
the drawing never lags the beams by more than a scan; without memory K also shrinks, and each
change is a snapshot of all of K that hides the one before. Colours do not animate in a recording either, so each
obstacle is drawn twice: a faint copy, always shown, and a dark one shown from the first scan
that met it (checked every SEEN_PERIOD); the world's own obstacle drawing is hidden for the
recording (it is shared by every navigation on the meshcat: one sensed run per meshcat).
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import Value
from pydrake.geometry import Box, Rgba
from pydrake.systems.framework import LeafSystem

from drake_gov.visualization.outlines import key_segment, prism_mesh
from drake_gov.visualization.scene import OBSTACLE

#: Seconds between checks of K when no sensor period is given (the sensor's default, 10 Hz).
SNAPSHOT_PERIOD = 0.1
#: K's growth [m^2] below which a scan adds no piece (it is drawn with the next one's): slivers
#: along walls that a scan's rounding adds would make a piece each.
MIN_GROWTH = 1e-3
#: Seconds between checks for newly seen obstacles (a visibility keyframe each: cheap).
SEEN_PERIOD = 0.1
#: An obstacle not seen yet: lighter than the seen ones (black) and darker than the bands.
UNSEEN = Rgba(0.5, 0.5, 0.5, 1.0)
#: The current scan: this many of its beams, drawn every BEAM_PERIOD (a transform and a scale
#: keyframe per beam each time: about 0.25 MB per 10 s of playback).
BEAMS = 24
BEAM_PERIOD = 0.2
BEAM = Rgba(0.95, 0.45, 0.75, 1.0)
#: A beam's width [m] and height (above K, under the obstacles' tops).
BEAM_WIDTH, BEAM_Z = 0.015, -0.01
#: K's colour, and its height under the inflated bands (-0.035) and the obstacles [m].
KNOWN = Rgba(0.62, 0.79, 0.88, 1.0)
KNOWN_Z = -0.05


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


def known_mesh(region, z: float = KNOWN_Z) -> tuple[np.ndarray, np.ndarray]:
    """(3, v) vertices and (3, f) faces of a shapely (multi)polygon's triangles at height z."""
    triangles = _earcut(region)
    vertices = np.vstack([triangles.reshape(-1, 2).T, np.full(3 * len(triangles), z)])
    faces = np.arange(3 * len(triangles), dtype=np.int32).reshape(-1, 3).T
    return np.ascontiguousarray(vertices), np.ascontiguousarray(faces)


class MeshcatKnownSpaceVisualizer(LeafSystem):
    """Draws K's snapshots under ``path`` (see the module docstring).

    Input ports:
        known_map: the KnownMap (abstract, sensing.known).

    Args:
        meshcat, path: where to draw.
        period: seconds between checks of K (the sensor's period).
        memory: the sensor keeps what it saw (K only grows: drawn in new pieces), or not
            (K also shrinks: drawn in whole snapshots).
        obstacles: the world's convex obstacles (``World.convex_obstacles``: KnownMap.seen's
            indices), to draw faint until seen; None to leave the world's drawing alone.
        world_path: the meshcat path of the world's own obstacle drawing (hidden when
            ``obstacles`` are given).
    """

    def __init__(self, meshcat, path: str, period: float = SNAPSHOT_PERIOD, *, memory: bool = True,
                 obstacles=None, world_path: str | None = None):
        super().__init__()
        self.meshcat, self.path, self.period, self.memory = meshcat, path, float(period), bool(memory)
        #: (time [s], shapely region) of every piece drawn, in order (a snapshot without memory).
        self.pieces: list = []
        self._drawn = None
        self.known_map_input = self.DeclareAbstractInputPort("known_map", Value[object](None))
        self.DeclarePeriodicPublishEvent(self.period, 0.0, self._publish)
        self._shown, self._area, self._count = None, -1.0, 0
        self._obstacles = None if obstacles is None else [o.vertices for o in obstacles]
        self._world_path, self._seen = world_path, set()
        if self._obstacles is not None:
            self.DeclarePeriodicPublishEvent(SEEN_PERIOD, 0.0, self._publish_seen)
        #: The sensor's Scan (abstract, sensing.sensor): its beams are drawn when connected.
        self.scan_input = self.DeclareAbstractInputPort("scan", Value[object](None))
        self.DeclarePeriodicPublishEvent(BEAM_PERIOD, 0.0, self._publish_beams)
        self._beams_drawn = False

    def _publish_beams(self, context) -> None:
        """BEAMS of the current scan's beams, each a unit box stretched by its "scale" (a
        recording animates transforms and properties, not shapes)."""
        if not self.scan_input.HasValue(context):
            return
        scan = self.scan_input.Eval(context)
        if scan is None:
            return

        m, t = self.meshcat, context.get_time()
        count = min(BEAMS, scan.ranges.size)
        picked = np.linspace(0, scan.ranges.size, count, endpoint=False).astype(int)
        if not self._beams_drawn:
            for k in range(count):
                m.SetObject(f"{self.path}/beams/{k}", Box(1.0, BEAM_WIDTH, 0.002), BEAM)
            self._beams_drawn = True
        for k, index in enumerate(picked):
            # A beam's end at least 1 mm out: it keeps its direction even against an obstacle.
            length = max(float(scan.ranges[index]), 1e-3)
            angle = float(scan.angles[index])
            end = scan.position + length * np.array([np.cos(angle), np.sin(angle)])
            key_segment(m, f"{self.path}/beams/{k}", scan.position, end, BEAM_Z, t)

    def _publish_seen(self, context) -> None:
        """The faint and dark copies at t = 0; each obstacle's dark copy from its first sighting."""

        t = context.get_time()
        m = self.meshcat
        if t == 0.0 and not self._seen:
            if self._world_path is not None:
                m.SetProperty(f"{self._world_path}/obstacles", "visible", False, time_in_recording=0.0)
            for i, vertices in enumerate(self._obstacles):
                # The world's own prism spans [-0.02, 0]; these just above it, the dark one on top.
                m.SetTriangleMesh(f"{self.path}/unseen/{i}", *prism_mesh(vertices, -0.02, 0.001), UNSEEN)
                m.SetTriangleMesh(f"{self.path}/seen/{i}", *prism_mesh(vertices, -0.02, 0.002), OBSTACLE)
                m.SetProperty(f"{self.path}/seen/{i}", "visible", False, time_in_recording=0.0)
        known = self.known_map_input.Eval(context)
        if known is None:
            return
        for i in sorted(set(known.seen) - self._seen):
            m.SetProperty(f"{self.path}/seen/{i}", "visible", True, time_in_recording=t)
            self._seen.add(i)

    def _publish(self, context) -> None:
        known = self.known_map_input.Eval(context)
        if known is None or abs(known.explored_area - self._area) <= 1e-9:
            return
        t = context.get_time()
        if self._count == 0:
            self.meshcat.Delete(self.path)
        if self.memory and self._drawn is not None:
            piece = known.region.difference(self._drawn)
            if piece.area <= MIN_GROWTH:
                return
        else:
            piece = known.region
        name = f"{self.path}/k{self._count}"
        vertices, faces = known_mesh(piece)
        self.meshcat.SetTriangleMesh(name, vertices, faces, KNOWN)
        if t > 0.0:  # hidden until its time in the recording
            self.meshcat.SetProperty(name, "visible", False, time_in_recording=0.0)
        self.meshcat.SetProperty(name, "visible", True, time_in_recording=t)
        if self._shown is not None and not self.memory:  # a snapshot replaces the one before
            self.meshcat.SetProperty(self._shown, "visible", False, time_in_recording=t)
        self.pieces.append((t, piece))
        self._drawn = known.region
        self._shown, self._area, self._count = name, known.explored_area, self._count + 1
