"""A run stepped exactly at a sampled-data governor's period, read between its updates.

A robot stepped exactly (robots.exact_chain) is logged at the updates t_k only; its state at
any time inside a period is X(t_k + s) = E y + e^{A s}(X_k - E y) with y the reference held
over that period, so everything a run reports between updates is computed from the same
exponentials after the run, in numpy:

- ``dense_logs``: the logs at the navigation's log period (e.g. 0.05 s for a 10 Hz governor),
  as if logged during the run;
- ``exact_clearance``: the run's minimum clearance and first collision over SAMPLES_PER_PERIOD
  exact positions per period (the governor's certificate already covers the whole held
  interval; this is the independent check);
- ``exact_arrival``: the first time the exact trajectory comes within the arrival tolerance.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

#: Exact positions per period at which a run's clearance is measured (the issue's "at least
#: 50": 1 ms apart at 20 Hz, where a robot at 2 m/s moves 2 mm).
SAMPLES_PER_PERIOD = 50


def held_references(governor: np.ndarray) -> np.ndarray:
    """(K, d): the y held over [t_k, t_(k+1)] from a governor log (K + 1, d) at the updates.

    A log at t_(k+1) is taken before that time's update, so it shows the y held over the
    period that ends there."""
    return np.asarray(governor)[1:]


def dense_logs(loop, times, states, governor, sigma, log_period: float) -> tuple:
    """The logs at ``log_period`` from logs at the updates (exact states in between).

    A period T = m log_period (m an integer, else m = 1: the updates only) gets m samples
    t_k + j T/m; the governor and the safety level inside a period are the held ones (the
    sample at t_k, before its update, shows the previous period's, as a logger would).

    Args:
        loop: the ExactChainLoop.
        times: (K + 1,) update times [s]; states: (K + 1, n*d); governor: (K + 1, d);
            sigma: (K + 1,).

    Returns:
        (times, states, governor, sigma) at the log period.
    """
    ratio = loop.period / log_period
    m = int(round(ratio)) if abs(ratio - round(ratio)) < 1e-9 and ratio >= 1.0 else 1
    if m == 1 or len(times) < 2:
        return times, states, governor, sigma
    offsets = np.arange(m) * (loop.period / m)
    held = held_references(governor)
    inner = loop.states_between(states[:-1], held, offsets)  # (K, m, n*d)
    k = len(times) - 1
    dense_times = (times[:-1, None] + offsets[None, :]).reshape(-1)
    later = np.concatenate([governor[:-1, None, :], np.repeat(held[:, None, :], m - 1, axis=1)], axis=1)
    levels = np.concatenate([sigma[:-1, None], np.repeat(sigma[1:, None], m - 1, axis=1)], axis=1)
    return (np.append(dense_times, times[-1]),
            np.vstack([inner.reshape(k * m, -1), states[-1:]]),
            np.vstack([later.reshape(k * m, -1), governor[-1:]]),
            np.append(levels.reshape(-1), sigma[-1]))


def exact_clearance(loop, world, times, states, governor, samples: int = SAMPLES_PER_PERIOD) -> dict:
    """min_clearance [m], collision_time [s] and collision_position (d,) over ``samples`` exact
    positions per period (the NavigationResult fields; None where nothing collided).

    Exact over those samples and cheap: the clearance is 1-Lipschitz in position and a
    position inside period k is within rho_k = beta ||X_k - E y|| of x_k
    (ExactChainLoop.displacement_bound), so a period with c(x_k) - rho_k >= max(c_min, 0), c_min
    the least clearance at the updates, can hold neither a lower sample nor a collision, and is
    not sampled; the others are measured in one batch (World.point_clearances).
    """
    times, states = np.asarray(times, float), np.asarray(states, float)
    positions = states[:, :loop.dim]
    ends = world.point_clearances(positions)
    best = float(np.min(ends))
    hits = [(float(times[i]), positions[i]) for i in np.flatnonzero(ends < 0.0)[:1]]
    if len(times) >= 2:
        held = held_references(governor)
        reach = loop.displacement_bound() * np.linalg.norm(states[:-1] - held @ loop.embedding.T, axis=1)
        periods = np.flatnonzero(ends[:-1] - reach < max(best, 0.0))
        if periods.size:
            offsets = np.arange(1, samples) * (loop.period / samples)  # s = 0 is the update's own sample
            inner = loop.states_between(states[periods], held[periods], offsets)[:, :, :loop.dim]
            values = world.point_clearances(inner.reshape(-1, loop.dim)).reshape(periods.size, -1)
            best = min(best, float(np.min(values)))
            negative = np.argwhere(values < 0.0)  # row-major: the first is the earliest
            if negative.size:
                k, j = negative[0]
                hits.append((float(times[periods[k]] + offsets[j]), inner[k, j]))
    first_hit = min(hits, key=lambda hit: hit[0]) if hits else None
    if first_hit is not None:
        first_hit = (first_hit[0], np.array(first_hit[1], dtype=float))
    return _clearance_fields(best, first_hit)


def _clearance_fields(best: float, first_hit) -> dict:
    return {"min_clearance": best, "collision_time": None if first_hit is None else first_hit[0],
            "collision_position": None if first_hit is None else first_hit[1]}


def exact_arrival(loop, times, states, governor, goal, tolerance: float, approximate: float | None) -> float | None:
    """The first time [s] the exact trajectory comes within ``tolerance`` of ``goal``.

    The run's monitor saw the updates only and dated the arrival between two of them
    (``approximate``); the crossing is found in the periods up to that one on
    SAMPLES_PER_PERIOD exact positions each and then solved to 1e-12 s (Brent's method on
    the exact distance). None if the run never arrived.
    """
    if approximate is None:
        return None
    times, states = np.asarray(times, float), np.asarray(states, float)
    goal = np.asarray(goal, float)
    held = held_references(governor)
    last = min(int(np.searchsorted(times, approximate, side="right")), len(held))
    offsets = np.arange(SAMPLES_PER_PERIOD + 1) * (loop.period / SAMPLES_PER_PERIOD)
    for k in range(max(0, last - 2), last):
        inner = loop.states_between(states[k:k + 1], held[k:k + 1], offsets)[0, :, :loop.dim]
        distances = np.linalg.norm(inner - goal, axis=1)
        inside = np.flatnonzero(distances <= tolerance)
        if not inside.size:
            continue
        j = int(inside[0])
        if j == 0:
            return float(times[k])

        def gap(s: float, k=k) -> float:
            x = loop.state_at(states[k], held[k], s)[:loop.dim]
            return float(np.linalg.norm(x - goal)) - tolerance

        crossing = brentq(gap, offsets[j - 1], offsets[j], xtol=1e-13, rtol=4 * np.finfo(float).eps)
        return float(times[k] + crossing)
    return approximate  # (not reached: the period ending at the first update inside is sampled to its end)
