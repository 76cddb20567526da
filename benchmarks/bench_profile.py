"""Where a step's time goes, per robot kind: microseconds per step in each block's Python.

Each block's Python entry points are wrapped with a timer that keeps exclusive time (a block
called from inside another is counted once, as itself): the safety level (sigma, and the
sampled-data governor's checks), the planner's reference (and a replanner's updates), the
governor's own arithmetic, the robot's Python blocks (a unicycle's plant and controller, the
quadrotor's feedback linearization), sensing (the scan and the known free space K) and the
arrival monitor. The rest of the run's wall time is Drake: stepping (integrator or discrete
update), event dispatch, port evaluation in C++ and the loggers. A "step" is one simulator step
(an integrator step, or a sampled-data period).

    python benchmarks/bench_profile.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import logging
import os
import time
from collections import defaultdict

from drake_gov import NavigationConfig, scenarios, simulate
from drake_gov.navigation import run_loop

TOTALS: dict = defaultdict(float)
_STACK: list = []


def _wrap(cls, name: str, label: str) -> None:
    original = getattr(cls, name)

    def timed(*args, **kwargs):
        began = time.perf_counter()
        _STACK.append(0.0)
        try:
            return original(*args, **kwargs)
        finally:
            elapsed = time.perf_counter() - began
            inner = _STACK.pop()
            TOTALS[label] += elapsed - inner
            if _STACK:
                _STACK[-1] += elapsed

    setattr(cls, name, timed)


def _instrument() -> None:
    from drake_gov.governor import ReferenceGovernor, SampledDataGovernor
    from drake_gov.planners.path_pursuit import PathPursuitPlanner
    from drake_gov.robots.quadrotor import FeedbackLinearization
    from drake_gov.robots.unicycle import UnicycleController, UnicyclePlant
    from drake_gov.safety import SafetyAssessment
    from drake_gov.sensing.known import KnownFreeSpace
    from drake_gov.sensing.replanning import ReplanningPlanner
    from drake_gov.sensing.safety import SensedSafetyAssessment
    from drake_gov.sensing.sensor import RangeSensor

    for cls, name, label in [
            (SafetyAssessment, "_calc_output", "sigma"), (SafetyAssessment, "clearance", "sigma"),
            (SensedSafetyAssessment, "_calc_output", "sigma"),
            (PathPursuitPlanner, "_calc_reference", "planner"), (ReplanningPlanner, "_calc_reference", "planner"),
            (ReplanningPlanner, "_update", "planner"),
            (ReferenceGovernor, "DoCalcTimeDerivatives", "governor"), (SampledDataGovernor, "_update", "governor"),
            (UnicyclePlant, "DoCalcTimeDerivatives", "robot"), (UnicycleController, "_calc_u", "robot"),
            (FeedbackLinearization, "DoCalcTimeDerivatives", "robot"),
            (FeedbackLinearization, "_calc_command", "robot"), (FeedbackLinearization, "_calc_chain", "robot"),
            (RangeSensor, "_update", "sensing"), (RangeSensor, "_calc_scan", "sensing"),
            (KnownFreeSpace, "_update", "sensing"), (KnownFreeSpace, "_calc", "sensing")]:
        if name in vars(cls):
            _wrap(cls, name, label)
    original = run_loop.Simulator.set_monitor

    def set_monitor(simulator, monitor):  # the arrival monitor, timed like the blocks
        def timed(context):
            began = time.perf_counter()
            try:
                return monitor(context)
            finally:
                TOTALS["monitor"] += time.perf_counter() - began
        return original(simulator, timed)

    run_loop.Simulator.set_monitor = set_monitor


CASES = [
    ("chain n=3 vandermonde, continuous", "cluttered", dict(robot=None, order=3, prediction="vandermonde")),
    ("chain n=3 vandermonde, sampled 20 Hz (exact)", "cluttered",
     dict(robot=None, order=3, prediction="vandermonde", governor_period=0.05)),
    ("chain n=3 lyapunov, sampled 20 Hz (exact)", "cluttered",
     dict(robot=None, order=3, prediction="lyapunov", governor_period=0.05)),
    ("unicycle icecream, continuous", "office", dict(robot="unicycle")),
    ("quadrotor, continuous", "forest3d", dict(robot="quadrotor")),
    ("chain n=2, sensed 4 m", "cluttered", dict(robot=None, order=2, sensor=4.0)),
    ("unicycle (Jackal), sensed BARN-like 4.5 m 270 deg", "barn_like", dict(robot="jackal", sensor=4.5)),
]
LABELS = ("governor", "sigma", "planner", "robot", "sensing", "monitor")


def _run(world: str, options: dict):
    from drake_gov.robots.kinds import QuadrotorConfig, UnicycleConfig
    from drake_gov.scenarios import barn
    from drake_gov.sensing import SensorParams

    options = dict(options)
    robots = {None: None, "unicycle": UnicycleConfig(), "quadrotor": QuadrotorConfig(), "jackal": barn.jackal()}
    robot = robots[options.pop("robot")]
    sensor = options.pop("sensor", None)
    if world == "barn_like":
        scenario, gain, t_final = barn.barn_like(0), barn.GOVERNOR_GAIN, barn.TIME_LIMIT
        sensor = SensorParams(range=sensor, fov=270.0)
    else:
        scenario, gain, t_final = scenarios.get_scenario(world), None, None
        sensor = None if sensor is None else SensorParams(range=sensor)
    config = NavigationConfig(governor_period=options.pop("governor_period", None))
    return simulate(scenario, robot, config=config, governor_gain=gain, t_final=t_final, sensor=sensor, **options)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    logging.getLogger("drake_gov").setLevel(logging.ERROR)
    _instrument()
    print("| run | steps | us per step | " + " | ".join(LABELS) + " | Drake (stepping, dispatch, logging) |")
    print("|---|---|---|" + "---|" * (len(LABELS) + 1))
    for label, world, options in CASES:
        _run(world, options)  # compiles and warms
        best = None
        for _ in range(args.repeat):
            TOTALS.clear()
            result = _run(world, options)
            steps = result.steps or round(result.sim_time / options.get("governor_period", 1.0))
            if best is None or result.wall_time_s < best[0].wall_time_s:
                best = (result, dict(TOTALS), steps)
        result, totals, steps = best
        python = sum(totals.get(k, 0.0) for k in LABELS)
        cells = [f"{1e6 * totals.get(k, 0.0) / steps:.1f}" for k in LABELS]
        print(f"| {label} | {steps} | {1e6 * result.wall_time_s / steps:.1f} | " + " | ".join(cells)
              + f" | {1e6 * (result.wall_time_s - python) / steps:.1f} |", flush=True)
    print(f"\n{os.cpu_count()} cores; best of {args.repeat} wall times per run (timers on)")


if __name__ == "__main__":
    main()
