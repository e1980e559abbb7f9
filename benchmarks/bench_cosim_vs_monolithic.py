"""Co-simulation of a scenario (Sec. 4.1 chain or Sec. 4.2 aircraft) against the monolithic
reference loop over the same core code, same step, measured side by side in one run (best of
N, alternating):

    python benchmarks/bench_cosim_vs_monolithic.py [SCENARIO] [--repeat 3]

SCENARIO: scenarios/sec41_case_a.json (default; 3 FMUs, 10 000 steps, about 6 s for 3 repeats
here) or scenarios/sec42_aircraft.json (8 FMU instances, 20 000 steps, about 40 s).  Prints the
seconds of each and the ratio co-simulation / monolithic, and the per-step cost of the master
(the difference, divided by the number of macro-steps).  A progress bar (on a terminal) counts
the runs; it is updated between runs, never inside a timed one."""

import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from master import cli, cosim, progress, scenario  # noqa: E402

from gptc_studies import monolithic


def main() -> None:
    parser = cli.parser(__doc__)
    parser.add_argument("scenario", nargs="?", default=ROOT / "scenarios" / "sec41_case_a.json",
                        help="the scenario to run both ways (default: "
                             "scenarios/sec41_case_a.json)")
    parser.add_argument("--repeat", type=int, default=3, metavar="N",
                        help="runs of each, alternating; the fastest counts (default: 3)")
    args = parser.parse_args()
    sc = scenario.load(args.scenario)
    best = {"cosim": float("inf"), "monolithic": float("inf")}
    reference = monolithic.run_aircraft_loop if "plant.alpha" in \
        [f"{c}.{v}" for c, v in sc.record] else monolithic.run_chain_loop
    bar = progress.bar(2 * args.repeat, "benchmark", leave=False)
    for _ in range(args.repeat):
        for name, fn in (("cosim", cosim.simulate), ("monolithic", reference)):
            bar.set_description(f"benchmark: {name}")
            t0 = time.perf_counter()
            fn(sc)
            best[name] = min(best[name], time.perf_counter() - t0)
            bar.update()
    bar.close()
    overhead = (best["cosim"] - best["monolithic"]) / sc.n_steps * 1e6
    print(f"{Path(args.scenario).name}: {sc.n_steps} steps, best of {args.repeat}")
    print(f"  co-simulation  {best['cosim']:.3f} s")
    print(f"  monolithic     {best['monolithic']:.3f} s")
    print(f"  ratio          {best['cosim'] / best['monolithic']:.2f}")
    print(f"  master overhead per macro-step ({len(sc.components)} FMUs): {overhead:.1f} us")


if __name__ == "__main__":
    main()
