"""Sensor-based navigation in worlds the robot has not been told (2-D).

- ``scan``: the exact visible region of a planar range sensor and its beam ranges (compiled).
- ``params``: SensorParams (the scenario file's ``sensor:`` entry).
- ``sensor``: the sensor's model against a World, the RangeSensor LeafSystem.
- ``known``: the known free space K_t (KnownMap, KnownFreeSpace) and why sigma_K <= sigma.
- ``safety``: SensedSafetyAssessment, the safety level measured against K_t.
- ``replanning``: ReplanningPlanner, path pursuit along a path replanned on what is known.
- ``look_around``: LookAround, a unicycle turning in place to look (a field of view below 360).

``simulate(scenario, sensor=SensorParams(range=4.0))`` runs a scenario with its world unknown.
"""

from drake_gov.sensing.params import SensorParams

__all__ = ["SensorParams"]
