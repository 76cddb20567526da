"""A run among moving obstacles, measured after it: the clearance from the true obstacles and
every contact, with the robot's speed when it happened."""

from __future__ import annotations

import numpy as np

from drake_gov.geometry.moving import hull_distance
from drake_gov.sliced_safety import DEFAULT_REST_SPEED

#: A contact with the robot slower than this [m/s] is "struck at rest" (an obstacle drove into
#: a robot that had all but stopped), reported apart from a collision of a moving robot: the
#: speed below which the sliced safety level certifies the robot from each horizon's end on.
REST_SPEED = DEFAULT_REST_SPEED


def moving_figures(scenario, times: np.ndarray, positions: np.ndarray, speeds: np.ndarray) -> dict:
    """{"min_clearance_moving" [m], "collisions", "struck_at_rest", "contacts": [{"time_s",
    "speed_m_s", "obstacle", "at_rest"}]} from the logged samples: the robot's distance to each obstacle's
    true shape at the sample's time, minus its radius (shapely in 2-D, the certified
    least-distance solve in 3-D); a contact is a run of samples below 0 against one obstacle,
    dated at its first."""
    rho = scenario.world.robot_radius
    clearances = np.full((len(scenario.moving), len(times)), np.inf)
    for j, obstacle in enumerate(scenario.moving):
        shapes = np.stack([obstacle.shape_at(t) for t in times])
        if scenario.dim == 2:
            import shapely  # the planners' and sensing's library: already loaded with the world

            hulls = shapely.convex_hull(shapely.multipoints(shapes))
            clearances[j] = shapely.distance(shapely.points(positions), hulls) - rho
        else:
            clearances[j] = [hull_distance(p[None, :], shape) - rho for p, shape in zip(positions, shapes, strict=True)]
    contacts = []
    for j, obstacle in enumerate(scenario.moving):
        touching = clearances[j] < 0.0
        firsts = np.flatnonzero(touching & ~np.r_[False, touching[:-1]])
        contacts += [{"time_s": float(times[i]), "speed_m_s": float(speeds[i]), "obstacle": obstacle.name or str(j),
                      "at_rest": bool(speeds[i] <= REST_SPEED)} for i in firsts]
    contacts.sort(key=lambda c: c["time_s"])
    at_rest = sum(c["at_rest"] for c in contacts)
    return {"min_clearance_moving": float(np.min(clearances)) if clearances.size else float("inf"),
            "collisions": len(contacts) - at_rest, "struck_at_rest": at_rest, "contacts": contacts}
