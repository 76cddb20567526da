"""Campaign throughput: serial against a LocalCluster, and the per-task overhead.

200 runs (random 2-D worlds x orders 1-2 x both predictions) serial, then on
a LocalCluster of --workers processes. The overhead per task is the cluster's
wall time times its workers, less the time spent inside the runs, per run.

    python benchmarks/bench_campaign.py [--runs 200] [--workers 2]
"""

from __future__ import annotations

import argparse
import os
import time

from drake_gov.campaign import CampaignSpec
from drake_gov.campaign.run import local_client, run_campaign, run_one
from drake_gov.campaign.spec import RandomWorlds, RobotEntry, expand


def _nothing(_):
    return None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--runs", type=int, default=200)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    worlds = max(1, args.runs // 4)
    spec = CampaignSpec(name="bench", scenarios=[RandomWorlds(count=worlds, obstacles=[10, 15])],
                        robots=[RobotEntry(orders=[1, 2], predictions=["lyapunov", "vandermonde"])])
    runs = expand(spec)
    for run in runs[:4]:
        run_one(run)  # warm this process's imports
    began = time.perf_counter()
    serial = run_campaign(spec, serial=True)
    serial_wall = time.perf_counter() - began
    client, cluster = local_client(args.workers)
    try:
        # Warm each worker as the serial run was warmed: imports, solvers, the first world.
        for run in runs[:4]:
            client.run(run_one, run)
        began = time.perf_counter()
        parallel = run_campaign(spec, client)
        parallel_wall = time.perf_counter() - began
        # Dask's own cost per task: tasks that do nothing, timed end to end.
        began = time.perf_counter()
        client.gather(client.map(_nothing, range(args.runs), pure=False))
        dask_overhead = (time.perf_counter() - began) * args.workers / args.runs
    finally:
        client.close()
        cluster.close()
    inside = parallel["wall_time_s"].sum()
    overhead = (parallel_wall * args.workers - inside) / len(parallel)
    same = serial.drop(columns="wall_time_s").equals(parallel.drop(columns="wall_time_s"))
    print(f"| runs | serial (s) | {args.workers} workers (s) | speed-up | wall x workers - simulation, per run (ms) "
          "| Dask per empty task (ms) | identical rows |")
    print("|---|---|---|---|---|---|---|")
    print(f"| {len(runs)} | {serial_wall:.1f} | {parallel_wall:.1f} | {serial_wall / parallel_wall:.2f}x | "
          f"{1e3 * overhead:.0f} | {1e3 * dask_overhead:.1f} | {same} |")
    print(f"({os.cpu_count()} cores)")


if __name__ == "__main__":
    main()
