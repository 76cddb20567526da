"""Many robots: perturbed antipodal swaps of N robots, certified together (drake_gov.coordination).

For each N, ``--cases`` swaps with starts perturbed by up to 0.2 m (seeds 0..cases-1), second-order
chains on a 4 m circle through the roundabout, 20 Hz: collisions (from 50 exact positions per
period), runs where every robot arrived, deadlocks, the makespan and its ratio to the makespan of
the same robots run one at a time along the same paths, the coordination's cost per round and the
run's speed against real time.

With ``--method orca`` the same cases run with ORCA (RVO2, the ``crowd`` extra) driving each robot's
reference (drake_gov.baselines.orca_team): runs with a contact, pairs that touched, arrivals, makespan.

    python benchmarks/bench_team.py [--counts 2 4 8 16] [--cases 20] [--order 2] [--method governor|orca]
"""

from __future__ import annotations

import argparse

import numpy as np

from drake_gov import config as schemas
from drake_gov.campaign.team_bench import alone_makespan
from drake_gov.coordination import simulate_team
from drake_gov.coordination.swaps import swap_team


def orca_table(args, robot) -> None:
    """The ORCA rows: the same perturbed swaps (ORCA goes straight; it needs no roundabout)."""
    from drake_gov.baselines.orca_team import orca_team_run

    print("| N | cases | runs with contact | pairs that touched (mean) | least robot gap [m] | ORCA agents' least gap "
          "[m] | all arrived | makespan median [s] |")
    print("|---|---|---|---|---|---|---|---|")
    for count in args.counts:
        rows = [orca_team_run(swap_team(count, perturbation=0.2, seed=seed, robot=robot, roundabout=False))
                for seed in range(args.cases)]
        spans = [r["makespan"] for r in rows if r["reached"]]
        print(f"| {count} | {args.cases} | {sum(r['collision'] for r in rows)} | "
              f"{np.mean([r['touching_pairs'] for r in rows]):.1f} | {min(r['min_gap'] for r in rows):.3f} | "
              f"{min(r['agents_min_gap'] for r in rows):.3f} | {100 * len(spans) / args.cases:.0f}% | "
              f"{np.median(spans) if spans else float('nan'):.2f} |", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--counts", type=int, nargs="+", default=[2, 4, 8, 16])
    parser.add_argument("--cases", type=int, default=20)
    parser.add_argument("--order", type=int, default=2)
    parser.add_argument("--method", choices=("governor", "orca"), default="governor")
    args = parser.parse_args()
    robot = schemas.IntegratorChainConfig(order=args.order)
    if args.method == "orca":
        orca_table(args, robot)
        return
    print("| N | cases | collisions | all arrived | deadlocks | makespan median [s] | vs alone | "
          "round [ms] | x real time |")
    print("|---|---|---|---|---|---|---|---|---|")
    for count in args.counts:
        collisions = arrived = deadlocks = 0
        makespans, ratios, rounds, speeds = [], [], [], []
        for seed in range(args.cases):
            team = swap_team(count, perturbation=0.2, seed=seed, robot=robot)
            result = simulate_team(team)
            collisions += int(result.collision)
            deadlocks += int(result.deadlock)
            rounds.append(result.coordination_us / 1000)
            speeds.append(result.sim_time / result.wall_time_s)
            if result.reached.all():
                arrived += 1
                makespans.append(result.makespan)
                if seed < 5:  # the robots alone: five cases per N
                    ratios.append(result.makespan / alone_makespan(team))
        median = f"{np.median(makespans):.2f}" if makespans else "-"
        ratio = f"{np.median(ratios):.2f}x" if ratios else "-"
        print(f"| {count} | {args.cases} | {collisions} | {100 * arrived / args.cases:.0f}% | {deadlocks} | {median} | "
              f"{ratio} | {np.median(rounds):.2f} | {np.median(speeds):.1f} |", flush=True)


if __name__ == "__main__":
    main()
