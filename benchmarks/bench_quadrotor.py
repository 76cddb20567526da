"""The quadrotor: real-time factor, sigma with its limit margin, and the price of the limits.

For forest3d and drone_warehouse: the n = 4 chain with the same roots, the quadrotor with its
default limits (thrust-to-weight 2, tilt 35 degrees, thrust at least 0.2 m g, every rotor
within [0, T/W m g / 4]) and with none (``limits=False``); travel time, max speed, max tilt, thrust range,
real-time factor (best of 3). Then microseconds per sigma (obstacles and margin) through the
safety assessment's port, 5 s into a forest3d run.

    python benchmarks/bench_quadrotor.py
"""

from __future__ import annotations

import logging
import os
import time

import numpy as np

from drake_gov import IntegratorChain, scenarios, simulate
from drake_gov.robots.quadrotor import Quadrotor

LOOSE = dict(limits=False)


def best_of(count, run):
    results = [run() for _ in range(count)]
    return min(results, key=lambda r: r.wall_time_s)


def main() -> None:
    logging.getLogger("drake_gov").setLevel(logging.ERROR)
    print(f"machine: {os.cpu_count()} cores\n")
    print("| world | robot | travel (s) | max speed (m/s) | max tilt (deg) | thrust (N) | rotor forces (N) | "
          "real-time factor |")
    print("|---|---|---|---|---|---|---|---|")
    for name in ("forest3d", "drone_warehouse"):
        scenario = scenarios.get_scenario(name)
        for label, robot in (("chain n=4", IntegratorChain(4, 3)), ("quadrotor, limits", Quadrotor()),
                             ("quadrotor, no limits", Quadrotor(**LOOSE))):
            result = best_of(3, lambda robot=robot, scenario=scenario: simulate(scenario, robot))
            figures = result.robot_figures or {}
            tilt = f"{figures['max_tilt_deg']:.1f}" if figures else "-"
            thrust = f"{figures['min_thrust_n']:.2f}-{figures['max_thrust_n']:.2f}" if figures else "-"
            rotors = f"{figures['min_rotor_force']:.2f}-{figures['max_rotor_force']:.2f}" if figures else "-"
            print(f"| {name} | {label} | {result.travel_time:.2f} | {result.max_speed:.2f} | {tilt} | {thrust} | "
                  f"{rotors} | {result.realtime_factor:.0f}x |", flush=True)
    from pydrake.systems.analysis import Simulator

    from drake_gov.navigation.diagram import build_navigation_diagram

    diagram, handles = build_navigation_diagram(scenarios.forest3d(), Quadrotor(), return_handles=True)
    simulator = Simulator(diagram)
    simulator.Initialize()
    simulator.AdvanceTo(5.0)
    context = handles.safety.GetMyContextFromRoot(simulator.get_context())
    value = handles.safety.safety_level_output.Allocate().get_mutable_value()
    times = []
    for _ in range(2000):
        began = time.perf_counter()
        handles.safety._calc_output(context, value)
        times.append(time.perf_counter() - began)
    times = np.array(times) * 1e6
    print(f"\nsigma (obstacles and limit margin) through the port, forest3d at 5 s: median {np.median(times):.0f} us, "
          f"p90 {np.percentile(times, 90):.0f} us")


if __name__ == "__main__":
    main()
