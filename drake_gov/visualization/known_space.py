"""A sensed run's known free space K in meshcat, growing with the playback.

A meshcat recording keeps only transforms and properties over time, not new geometry, so K is
drawn as snapshots: every SNAPSHOT_PERIOD of simulated time in which K changed, one flat mesh
(K's triangles, light blue, under the obstacles and their bands), shown from its time on and
hidden when the next one appears.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import Value
from pydrake.geometry import Rgba
from pydrake.systems.framework import LeafSystem

#: Seconds of simulated time between snapshots of K (a few dozen per run: small files).
SNAPSHOT_PERIOD = 1.0
#: K's colour, and its height under the inflated bands (-0.035) and the obstacles [m].
KNOWN = Rgba(0.62, 0.79, 0.88, 1.0)
KNOWN_Z = -0.05


def known_mesh(region, z: float = KNOWN_Z) -> tuple[np.ndarray, np.ndarray]:
    """(3, v) vertices and (3, f) faces of a shapely (multi)polygon's triangles at height z."""
    from drake_gov.sensing.known import _earcut

    triangles = _earcut(region)
    vertices = np.vstack([triangles.reshape(-1, 2).T, np.full(3 * len(triangles), z)])
    faces = np.arange(3 * len(triangles), dtype=np.int32).reshape(-1, 3).T
    return np.ascontiguousarray(vertices), np.ascontiguousarray(faces)


class MeshcatKnownSpaceVisualizer(LeafSystem):
    """Draws K's snapshots under ``path`` (see the module docstring).

    Input ports:
        known_map: the KnownMap (abstract, sensing.known).
    """

    def __init__(self, meshcat, path: str, period: float = SNAPSHOT_PERIOD):
        super().__init__()
        self.meshcat, self.path, self.period = meshcat, path, float(period)
        self.known_map_input = self.DeclareAbstractInputPort("known_map", Value[object](None))
        self.DeclarePeriodicPublishEvent(self.period, 0.0, self._publish)
        self._shown, self._area, self._count = None, -1.0, 0

    def _publish(self, context) -> None:
        known = self.known_map_input.Eval(context)
        if known is None or abs(known.explored_area - self._area) <= 1e-9:
            return
        t = context.get_time()
        if self._count == 0:
            self.meshcat.Delete(self.path)
        name = f"{self.path}/k{self._count}"
        vertices, faces = known_mesh(known.region)
        self.meshcat.SetTriangleMesh(name, vertices, faces, KNOWN)
        if t > 0.0:  # hidden until its time in the recording
            self.meshcat.SetProperty(name, "visible", False, time_in_recording=0.0)
        self.meshcat.SetProperty(name, "visible", True, time_in_recording=t)
        if self._shown is not None:
            self.meshcat.SetProperty(self._shown, "visible", False, time_in_recording=t)
        self._shown, self._area, self._count = name, known.explored_area, self._count + 1
