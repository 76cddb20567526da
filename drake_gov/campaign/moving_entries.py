"""Campaign entries of worlds with moving obstacles (``scenarios: [!MovingWorlds {...}]``)."""

from dataclasses import dataclass, field

import numpy as np

from drake_gov._validation import InputError


@dataclass
class MovingWorlds:
    """random_moving worlds (scenarios.moving.random_moving_world): by ``seeds`` or ``count``
    from ``first_seed``; each draws its obstacle and mover counts in the [min, max] ranges;
    ``speed`` [min, max] m/s; ``known``: the robot knows the movers' paths."""

    seeds: list[int] = field(default_factory=list)
    count: int = 0
    first_seed: int = 0
    obstacles: list[int] = field(default_factory=lambda: [8, 8])
    movers: list[int] = field(default_factory=lambda: [3, 3])
    speed: list[float] = field(default_factory=lambda: [0.5, 1.5])
    known: bool = True


def moving_scenarios(entry: MovingWorlds, index: int, seeds: list[int]) -> list[dict]:
    """The plain entries of a MovingWorlds item (each seed draws its counts from its own stream)."""
    where = f"scenarios[{index}]"
    for name, pair, low in (("obstacles", entry.obstacles, 0), ("movers", entry.movers, 1)):
        if len(pair) != 2 or not (low <= pair[0] <= pair[1] <= 1000):
            raise InputError(f"{where}: {name} must be [min, max] with {low} <= min <= max, got {pair}")
    if len(entry.speed) != 2 or not (0.0 < entry.speed[0] <= entry.speed[1] < 100.0):
        raise InputError(f"{where}: speed must be [min, max] m/s with 0 < min <= max, got {entry.speed}")
    out = []
    for seed in seeds:
        rng = np.random.default_rng([seed, 6007])
        out.append({"kind": "random_moving", "seed": int(seed),
                    "obstacles": int(rng.integers(entry.obstacles[0], entry.obstacles[1] + 1)),
                    "movers": int(rng.integers(entry.movers[0], entry.movers[1] + 1)),
                    "speed": [float(v) for v in entry.speed], "known": bool(entry.known)})
    return out
