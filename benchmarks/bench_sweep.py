"""Sweep throughput on a LocalCluster: the same N-run Monte-Carlo sweep of Sec. 4.1 case (a)
(short runs) with 1 and with 2 worker processes, side by side:

    python benchmarks/bench_sweep.py [--runs 200] [--stop 1.0] [--workers 1 2] [--repeat 1]
                                     [--in-process]

Each case's FMUs run isolated, each in a process of its own, as gptc sweep does by
default (``--in-process``: in the Dask worker itself).  Each configuration gets a fresh
cluster (started and connected before the clock starts); the clock covers submitting every
case, the co-simulations (the first case on each worker includes the extraction of the FMUs)
and gathering the rows.  Prints the wall time of each, the sum of the run times measured in
the workers, and the speed-up of each configuration over the first.  The sweep's own progress
(gptc sweep) counts the cases.  About 2 min isolated, 1 min in process with the defaults
here (both cores idle: the 2-worker figure needs them).
"""

import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from master import cli  # noqa: E402

from gptc_studies import sweep


def bench_sweep(runs: int, stop: float) -> sweep.Sweep:
    return sweep.sweep_from_dict({
        "description": f"benchmark: {runs} runs of Sec. 4.1 (a), {stop:g} s",
        "scenario": str(ROOT / "scenarios" / "sec41_case_a.json"),
        "experiment": {"stop": stop},
        "parameters": {"plant.x1_0": {"uniform": [-4.0, 4.0]},
                       "plant.x2_0": {"uniform": [-1.0, 1.0]},
                       "plant.d_sin_amp": {"uniform": [0.0, 2.0]}},
        "samples": runs, "seed": 1})


def run(sw: sweep.Sweep, n_workers: int, isolate: bool = True):
    payloads = [sweep.payload_of(sw, i, v, isolate=isolate) for i, v in enumerate(sw.cases())]
    t0 = time.perf_counter()
    with sweep.local_cluster(n_workers) as client:
        client.wait_for_workers(n_workers, timeout=120)
        started = time.perf_counter() - t0
        t1 = time.perf_counter()
        rows = sweep.execute(client, payloads, progress=sweep.Progress(len(payloads)))
        wall = time.perf_counter() - t1
    failed = [r for r in rows if r["status"] != "ok"]
    busy = sum(r["run_time_s"] or 0.0 for r in rows)
    return {"workers": n_workers, "wall": wall, "start": started, "busy": busy,
            "failed": len(failed), "pids": len({r["pid"] for r in rows})}


def main() -> None:
    parser = cli.parser(__doc__)
    parser.add_argument("--runs", type=int, default=200, metavar="N",
                        help="cases of the sweep (default: 200)")
    parser.add_argument("--stop", type=float, default=1.0, metavar="SECONDS",
                        help="simulated time of each case, h = 1 ms (default: 1.0)")
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2], metavar="N",
                        help="worker processes of each configuration (default: 1 2)")
    parser.add_argument("--repeat", type=int, default=1, metavar="N",
                        help="runs of each configuration; the fastest counts (default: 1)")
    parser.add_argument("--in-process", action="store_true",
                        help="run each case's FMUs in the Dask worker itself, as gptc sweep "
                        "--in-process does (default: isolated, each FMU in a process of its own, "
                        "as the sweep's default)")
    args = parser.parse_args()
    sw = bench_sweep(args.runs, args.stop)
    best = {}
    for _ in range(args.repeat):
        for n in args.workers:
            r = run(sw, n, isolate=not args.in_process)
            print(f"  {n} worker(s): {r['wall']:.2f} s wall ({r['busy']:.2f} s of runs in the "
                  f"workers, {r['failed']} failed, {r['pids']} processes; cluster start "
                  f"{r['start']:.1f} s)", flush=True)
            if n not in best or r["wall"] < best[n]["wall"]:
                best[n] = r
    first = best[args.workers[0]]
    print(f"{args.runs} runs of {args.stop:g} s (Sec. 4.1 case (a), h = 1 ms, FMUs "
          f"{'in the worker' if args.in_process else 'isolated'}), best of {args.repeat}:")
    for n in args.workers:
        r = best[n]
        print(f"  {n} worker(s)  {r['wall']:7.2f} s  {args.runs / r['wall']:6.2f} runs/s  "
              f"speed-up {first['wall'] / r['wall']:.2f}x")


if __name__ == "__main__":
    main()
