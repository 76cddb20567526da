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
    dated at its first.

    Each obstacle is its shape O^0 moved by p(t), so the distance from x to it is the distance from
    x - p(t) to O^0: one shape per obstacle, the samples moved instead. The distance to O^0's box
    is a lower bound of it, within the box's diagonal D (a point of the box is at most D from the
    shape); the distance itself is computed where that bound is below max(0, the least bound + D):
    every contact (bound below 0) and the least clearance are among those samples, and elsewhere
    the bound stands in (it is at least 0 there, and above the least clearance)."""
    rho = scenario.world.robot_radius
    positions = np.asarray(positions, float)
    framed = []  # per obstacle: the samples in its shape's frame, its shape, the box bound per sample
    for obstacle in scenario.moving:
        shape = np.asarray(obstacle.path.vertices, float)
        relative = positions - obstacle.path.positions(times)  # x - p(t)
        low, high = shape.min(axis=0), shape.max(axis=0)
        bound = np.linalg.norm(np.maximum(0.0, np.maximum(low - relative, relative - high)), axis=1) - rho
        framed.append((relative, shape, bound, float(np.linalg.norm(high - low))))
    least = min((float(np.min(bound)) + diagonal for _, _, bound, diagonal in framed if bound.size), default=np.inf)
    clearances = np.full((len(scenario.moving), len(times)), np.inf)
    for j, (relative, shape, bound, _) in enumerate(framed):
        near = bound < max(0.0, least)
        clearances[j] = bound
        if not near.any():
            continue
        if scenario.dim == 2:
            import shapely  # the planners' and sensing's library: already loaded with the world

            hull = shapely.convex_hull(shapely.multipoints(shape))
            clearances[j, near] = shapely.distance(shapely.points(relative[near]), hull) - rho
        else:
            clearances[j, near] = [hull_distance(p[None, :], shape) - rho for p in relative[near]]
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
