"""Sensing: one scan, the known-free-space update, sigma_K, and the price of not knowing the world.

Table 1: one scan (the exact visible region and 360 beams) in random worlds of 10 to 1,000
obstacles; the known-free-space update (union, then the World of K's boundary segments)
after 300 scans along a path; sigma_K through the safety assessment's port on cluttered and
office. Table 2: every built-in 2-D world and robot, known and sensed (range 4 m, 360
degrees; the unicycle also at 180): travel times, their ratio, replans, real-time factor
(the median of RUNS runs).

    python benchmarks/bench_sensing.py [--samples 300]
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_safety import random_polygon_world as random_world  # noqa: E402 (the same worlds)

from drake_gov import scenarios, simulate  # noqa: E402
from drake_gov.sensing import SensorParams  # noqa: E402
from drake_gov.sensing import known as known_space  # noqa: E402
from drake_gov.sensing.sensor import RangeSensorModel  # noqa: E402

#: Sensed runs per row of table 2; its real-time factor is their median.
RUNS = 3


def median_ms(times) -> str:
    return f"{1e3 * np.median(times):.3f} / {1e3 * np.percentile(times, 90):.3f}"


def scan_table(samples: int, rng) -> None:
    print("| step | world | ms, median / p90 |\n|---|---|---|")
    for count in (10, 100, 1000):
        world = random_world(count, rng)
        model = RangeSensorModel(world, SensorParams(range=4.0, beams=360))
        points = [p for p in rng.uniform(0, 3.0 * np.sqrt(count), (4 * samples, 2)) if world.clearance(p) > 0][:samples]
        _ = model.scan(points[0]).ranges  # compile
        times = []
        for p in points:
            began = time.perf_counter()
            _ = model.scan(p).ranges  # the beams are cast when first read
            times.append(time.perf_counter() - began)
        print(f"| one scan (visible region + 360 beams) | {count} random polygons | {median_ms(times)} |", flush=True)
    scenario = scenarios.cluttered()
    world, path = scenario.world, scenario.path
    model = RangeSensorModel(world, SensorParams(range=4.0))
    lengths = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))]
    previous, unions, worlds = None, [], []
    for s in np.linspace(0.0, lengths[-1], 300):
        j = min(int(np.searchsorted(lengths, s, side="right")) - 1, len(path) - 2)
        p = path[j] + (s - lengths[j]) / (lengths[j + 1] - lengths[j]) * (path[j + 1] - path[j])
        scan = model.scan(p)
        began = time.perf_counter()
        previous = known_space.update(previous, scan, world.robot_radius)
        middle = time.perf_counter()
        _ = previous.world
        unions.append(middle - began)
        worlds.append(time.perf_counter() - middle)
    print(f"| K update: union (scans 250-300) | cluttered | {median_ms(unions[250:])} |")
    print(f"| K update: the boundary's World (scans 250-300) | cluttered | {median_ms(worlds[250:])} |")
    for name in ("cluttered", "office"):
        scenario = scenarios.get_scenario(name)
        from pydrake.systems.analysis import Simulator

        from drake_gov.navigation.diagram import build_navigation_diagram

        diagram, handles = build_navigation_diagram(scenario, sensor=SensorParams(range=4.0), return_handles=True)
        simulator = Simulator(diagram)
        simulator.Initialize()
        simulator.AdvanceTo(5.0)
        context = handles.safety.GetMyContextFromRoot(simulator.get_context())
        times = []
        for _ in range(samples):
            handles.safety.safety_level_output.Eval(context)  # cached: invalidate by a fresh calc
            began = time.perf_counter()
            handles.safety._calc_output(context, handles.safety.safety_level_output.Allocate().get_mutable_value())
            times.append(time.perf_counter() - began)
        print(f"| sigma_K through the port (5 s into the run) | {name} | {median_ms(times)} |", flush=True)


def price_table() -> None:
    print("\n| world | robot | known travel (s) | sensed travel (s) | sensed / known | replans | "
          "explored (m^2) | real-time factor |\n|---|---|---|---|---|---|---|---|")
    runs = [("cluttered", None, 360.0), ("corridor", None, 360.0), ("office", None, 360.0),
            ("office", None, 180.0), ("cluttered", "unicycle", 360.0)]
    for name, kind, fov in runs:
        scenario = scenarios.get_scenario(name)
        robot = None
        if kind == "unicycle":
            from drake_gov.robots.kinds import UnicycleConfig

            robot = UnicycleConfig()
        known = simulate(scenario, robot, sensor=False)
        # The real-time factor: the median of RUNS runs (this machine's runs vary by about 10%).
        runs_of = [simulate(scenario, robot, sensor=SensorParams(range=4.0, fov=fov)) for _ in range(RUNS)]
        sensed = runs_of[0]
        factor = float(np.median([run.realtime_factor for run in runs_of]))
        label = f"{known.robot}{f' n={known.order}' if known.order else ''} {known.prediction}" + \
            (f", fov {fov:g}" if fov < 360 else "")
        ratio = (sensed.travel_time / known.travel_time) if sensed.reached and known.reached else float("nan")
        print(f"| {name} | {label} | {known.travel_time:.2f} | "
              f"{sensed.travel_time if sensed.reached else float('nan'):.2f} | {ratio:.2f} | "
              f"{sensed.sensing['replans']} | {sensed.sensing['explored_area']:.1f} | {factor:.0f}x |",
              flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=300)
    args = parser.parse_args()
    logging.getLogger("drake_gov").setLevel(logging.ERROR)
    print(f"machine: {os.cpu_count()} cores\n")
    scan_table(args.samples, np.random.default_rng(0))
    price_table()


if __name__ == "__main__":
    main()
