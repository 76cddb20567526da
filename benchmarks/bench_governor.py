"""The continuous and the sampled-data governor on the paper's 12-run table.

For corridor and cluttered, orders 2-4, both predictions: travel time and
real-time factor of the continuous-time governor (the paper's, fixed-step RK2)
and of the sampled-data governor at 20 Hz (and any other --periods), plus the
totals. The sampled-data governor evaluates sigma once per period (plus its
check of each update) instead of at every integrator stage, and steps an integrator chain
exactly (robots.exact_chain). Last, the floor of a sampled-data loop in Drake measured in the
same run: one Python discrete update per period driving the same exact discrete LinearSystem,
logged by one VectorLogSink, and how many times that floor the governed runs cost per period.

    python benchmarks/bench_governor.py [--periods 0.05 0.1] [--repeat 3]
"""

from __future__ import annotations

import argparse
import os

from drake_gov import scenarios, simulate

CASES = [(s, n, p) for s in ("corridor", "cluttered") for n in (2, 3, 4) for p in ("lyapunov", "vandermonde")]


def best_of(repeat: int, scenario, order, prediction, period):
    """The run with the shortest wall time of ``repeat`` (the machine's noise is one-sided)."""
    runs = [simulate(scenario, order, prediction, governor_period=period) for _ in range(repeat)]
    return min(runs, key=lambda r: r.wall_time_s)


def floor_per_period(period: float, repeat: int, horizon: float = 100.0) -> float:
    """Seconds per period of the floor loop (the module docstring), best of ``repeat``."""
    import time

    import numpy as np
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem
    from pydrake.systems.primitives import LogVectorOutput

    from drake_gov.robots import IntegratorChain

    class Update(LeafSystem):
        """y <- y + 0.001 (x - y) once per period: a Python update that reads the plant."""

        def __init__(self):
            super().__init__()
            self.state_input = self.DeclareVectorInputPort("robot_state", 6)
            index = self.DeclareDiscreteState(BasicVector(np.zeros(2)))
            self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self.update)
            self.DeclareStateOutputPort("y", index)

        def update(self, context, discrete):
            x = self.state_input.Eval(context)
            y = context.get_discrete_state(0).get_value()
            discrete.get_mutable_vector(0).SetFromVector(y + 0.001 * (x[:2] - y))

    loop = IntegratorChain(3, 2).exact_loop(period)
    best = float("inf")
    for _ in range(repeat):
        builder = DiagramBuilder()
        update = builder.AddSystem(Update())
        plant = builder.AddSystem(loop.discrete_system(np.zeros(2)))
        builder.Connect(plant.get_output_port(), update.get_input_port())
        builder.Connect(update.get_output_port(), plant.get_input_port())
        LogVectorOutput(plant.get_output_port(), builder, publish_period=period)
        simulator = Simulator(builder.Build())
        simulator.Initialize()
        began = time.perf_counter()
        simulator.AdvanceTo(horizon)
        best = min(best, (time.perf_counter() - began) / round(horizon / period))
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--periods", type=float, nargs="+", default=[0.05])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    worlds = {name: scenarios.get_scenario(name) for name in ("corridor", "cluttered")}
    simulate(worlds["cluttered"], 2, "vandermonde", t_final=1.0)  # numba compiles once, outside the timings
    governors = [None] + list(args.periods)
    header = "| scenario | order | prediction | " + " | ".join(
        "continuous: travel (s), RTF" if g is None else f"sampled {1 / g:g} Hz: travel (s), RTF" for g in governors)
    print(header + " |")
    print("|---|---|---|" + "---|" * len(governors))
    totals = {g: [0.0, 0.0] for g in governors}
    for name, order, prediction in CASES:
        cells = []
        for g in governors:
            result = best_of(args.repeat, worlds[name], order, prediction, g)
            totals[g][0] += result.sim_time
            totals[g][1] += result.wall_time_s
            travel = f"{result.travel_time:.2f}" if result.reached else "not reached"
            cells.append(f"{travel}, {result.realtime_factor:.0f}x")
        print(f"| {name} | {order} | {prediction} | " + " | ".join(cells) + " |")
    print("| all 12 | | | " + " | ".join(
        f"{sim / wall:.0f}x ({wall:.2f} s wall)" for sim, wall in totals.values()) + " |")
    print(f"\n{os.cpu_count()} cores; best of {args.repeat} per run\n")
    print("| governor | us per period, governed runs | us per period, floor loop | ratio |")
    print("|---|---|---|---|")
    for g in args.periods:
        sim, wall = totals[g]
        ours, floor = wall / (sim / g), floor_per_period(g, args.repeat)
        print(f"| sampled {1 / g:g} Hz | {ours * 1e6:.1f} | {floor * 1e6:.1f} | {ours / floor:.1f}x |")


if __name__ == "__main__":
    main()
