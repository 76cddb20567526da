"""The run loop every governed run and every comparison baseline shares: Drake's Simulator
with a monitor that stops a run that went non-finite, times its arrival, ends it after it
settled or when the caller's stop rule says so, and fails with one SimulationError."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import EventStatus

from drake_gov.compile_clock import compile_seconds
from drake_gov.navigation.run_config import DEFAULT_GOAL_TOLERANCE

#: The robot has arrived when ||x - x*|| <= this [m] (unless the run's config says otherwise:
#: NavigationConfig.goal_tolerance).
ARRIVAL_TOLERANCE = DEFAULT_GOAL_TOLERANCE
#: Simulated seconds to keep running after arrival.
SETTLE_TIME = 1.0
class ArrivalClock:
    """When the robot first came within ``tolerance`` of the goal, from a monitor's samples.

    Args:
        initial_distance: ||x(0) - x*|| [m].
        tolerance: the arrival distance [m] (ARRIVAL_TOLERANCE by default).
    """

    def __init__(self, initial_distance: float, tolerance: float = ARRIVAL_TOLERANCE):
        self.time = None
        self.tolerance = float(tolerance)
        self._previous = (0.0, float(initial_distance))

    def update(self, t: float, distance: float) -> None:
        """Takes the distance [m] to the goal at time t [s] (once arrived, nothing changes)."""
        if self.time is not None:
            return
        if distance <= self.tolerance:
            t0, d0 = self._previous
            # Linear interpolation of the crossing inside the last step.
            fraction = (d0 - self.tolerance) / (d0 - distance) if d0 > distance else 1.0
            self.time = t0 + fraction * (t - t0)
        else:
            self._previous = (t, distance)


class SimulationError(RuntimeError):
    """A run that cannot go on: a non-finite robot state, or an integrator step
    that collapsed below MIN_STEP_FRACTION of its maximum. Says when and why."""


#: An error-controlled step shorter than this fraction of the maximum step ends
#: the run (SimulationError) instead of creeping on for hours.
MIN_STEP_FRACTION = 1e-7


@dataclass
class LoopResult:
    """What run_loop did.

    Attributes:
        simulator: the Simulator (its context holds the logs).
        travel_time: the first time the robot came within ARRIVAL_TOLERANCE of the goal [s], or None.
        wall_time_s: the simulation's own wall time [s] (numba's kernel compiles left out).
        compile_time_s: seconds numba spent compiling kernels during the run.
    """

    simulator: object
    travel_time: float | None
    wall_time_s: float
    compile_time_s: float


def run_loop(diagram, config, position_port, start, goal, t_final: float, *, label: str, stop=None,
             settle_time: float = SETTLE_TIME, stop_at_arrival: bool = True, before=None,
             goal_tolerance: float = ARRIVAL_TOLERANCE) -> LoopResult:
    """Runs ``diagram`` to ``t_final`` under ``config`` (a Drake SimulatorConfig).

    Args:
        position_port: the (d,) robot position output port the monitor reads.
        start, goal: (d,) [m]: the arrival clock's first distance and its target.
        label: the run's name in a SimulationError ("cluttered", "cluttered (cbf_qp)").
        stop: ``stop(root_context)`` is called once, when the run starts, and returns the
            step's check ``check(arrived) -> str | None``: a reason to end the run now (a sensed
            planner's "no path", a baseline's deadlock), asked at every step after the arrival
            and settle checks (the subsystem contexts it reads are found once, not per step);
            None for none.
        settle_time, stop_at_arrival: the run ends settle_time after arrival unless
            stop_at_arrival is False.
        before: called just before the simulation starts (a meshcat recording), or None.
        goal_tolerance: the arrival distance [m].

    Raises:
        SimulationError: a non-finite state, or an error-controlled step that collapsed.
    """
    simulator = Simulator(diagram)
    ApplySimulatorConfig(config, simulator)
    if config.use_error_control:
        integrator = simulator.get_mutable_integrator()
        integrator.set_requested_minimum_step_size(MIN_STEP_FRACTION * config.max_step_size)
        integrator.set_throw_on_minimum_step_size_violation(True)
    root = simulator.get_mutable_context()
    position_context = position_port.get_system().GetMyContextFromRoot(root)
    goal = np.asarray(goal, float)
    arrival = ArrivalClock(float(np.linalg.norm(np.asarray(start, float) - goal)), goal_tolerance)
    goal_list = goal.tolist()  # math.dist on lists: the monitor runs every step, numpy's call cost dominated
    failure = []
    check = None if stop is None else stop(root)

    def monitor(context):
        t = context.get_time()
        distance = math.dist(position_port.Eval(position_context).tolist(), goal_list)
        if not math.isfinite(distance):  # a NaN anywhere in the state reaches the position
            failure.append(f"the robot state became non-finite at t = {t:.4g} s")
            return EventStatus.Failed(diagram, failure[-1])
        if arrival.time is None:
            arrival.update(t, distance)
        elif stop_at_arrival and t >= arrival.time + settle_time:
            return EventStatus.ReachedTermination(diagram, "arrived")
        reason = None if check is None else check(arrival.time is not None)
        if reason is not None:
            return EventStatus.ReachedTermination(diagram, reason)
        return EventStatus.DidNothing()

    simulator.set_monitor(monitor)
    if before is not None:
        before()
    compiled_before = compile_seconds()
    began = time.perf_counter()
    try:
        simulator.Initialize()
        simulator.AdvanceTo(t_final)
    except RuntimeError as error:
        if failure:
            raise SimulationError(f"{label}: {failure[0]}; the run stops") from None
        if "minimum" in str(error) and "step" in str(error):
            raise SimulationError(
                f"{label}: the integrator's step fell below {MIN_STEP_FRACTION * config.max_step_size:.2g} s "
                f"at t = {simulator.get_context().get_time():.4g} s (accuracy {config.accuracy:g} cannot be "
                "met); the run stops") from None
        raise
    # The simulation's own wall time: a first run on a machine compiles the kernels on the way.
    compiling = compile_seconds() - compiled_before
    return LoopResult(simulator, arrival.time, max(time.perf_counter() - began - compiling, 1e-9), compiling)
