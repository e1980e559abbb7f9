"""The isolated mode (each FMU in a worker process of its own, master/isolate) against the
in-process master on the same scenario, measured side by side in one run (best of N,
alternating):

    python benchmarks/bench_isolation.py [scenarios/sec41_case_a.json] [--repeat 3]
                                         [--algorithm jacobi] [--cases 0]

Each mode runs the scenario twice, once for one macro-step and once in full: the difference,
divided by the number of extra macro-steps, is the cost per macro-step without the start-up
(extracting, starting the workers, instantiating), which is printed apart.  Prints the cost per
macro-step of each mode, their ratio (target for the Sec. 4.1 loop: < 2), and checks that both
modes give bit-identical results.

--cases N also runs N cases of a sweep of the scenario (x1(0) varied, 1 s each) the way a sweep
worker does (gptc_studies.sweep.worker.run_case), in-process and isolated (the default of sweeps)
alternately, and prints the mean time per case of each and their ratio: the isolated cases
reuse the worker processes of the earlier ones (master/isolate/proxy.py), so this is the
steady-state cost of a sweep."""

import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from master import cli, cosim, scenario  # noqa: E402


def load(path: Path, stop=None, algorithm=None) -> scenario.Scenario:
    data = json.loads(path.read_text())
    if stop is not None:
        data["experiment"]["stop"] = data["experiment"].get("start", 0.0) + stop
    if algorithm:
        data["algorithm"] = algorithm
    return scenario.from_dict(data, base=path.parent, path=path)


def main(argv=None) -> None:
    parser = cli.parser(__doc__)
    parser.add_argument("scenario", nargs="?", type=Path,
                        default=ROOT / "scenarios" / "sec41_case_a.json",
                        help="scenario to run (default: scenarios/sec41_case_a.json)")
    parser.add_argument("--repeat", type=int, default=3, help="runs per mode (default 3)")
    parser.add_argument("--algorithm", choices=("gauss-seidel", "jacobi"),
                        help="override the scenario's algorithm (default: the scenario's)")
    parser.add_argument("--cases", type=int, default=0,
                        help="also time this many sweep cases per mode (default 0: none)")
    args = parser.parse_args(argv)
    full = load(args.scenario, algorithm=args.algorithm)
    one = load(args.scenario, stop=full.step, algorithm=args.algorithm)
    modes = {"in-process": None, "isolated": True}
    best = {(m, n): float("inf") for m in modes for n in ("one", "full")}
    results = {}
    for _ in range(args.repeat):
        for mode, isolate in modes.items():
            for label, sc in (("one", one), ("full", full)):
                t0 = time.perf_counter()
                r = cosim.simulate(sc, isolate=isolate)
                best[mode, label] = min(best[mode, label], time.perf_counter() - t0)
                if label == "full":
                    results[mode] = r.data
    steps = full.n_steps - one.n_steps
    per = {m: (best[m, "full"] - best[m, "one"]) / steps * 1e6 for m in modes}
    print(f"{args.scenario.name}: {full.n_steps} macro-steps, {len(full.components)} FMUs, "
          f"{full.algorithm}, best of {args.repeat}")
    for m in modes:
        print(f"  {m:<11} {per[m]:8.1f} us per macro-step   (start-up and one step "
              f"{best[m, 'one']:.3f} s, full run {best[m, 'full']:.3f} s)")
    print(f"  ratio isolated / in-process per macro-step: {per['isolated'] / per['in-process']:.2f}"
          f"  (+{per['isolated'] - per['in-process']:.1f} us, "
          f"{(per['isolated'] - per['in-process']) / len(full.components):.1f} us per FMU)")
    same = np.array_equal(results["in-process"], results["isolated"])
    print(f"  results bit-identical: {'yes' if same else 'NO'}")
    if args.cases:
        sweep_cases(args.scenario, args.cases)


def sweep_cases(path: Path, n: int) -> None:
    """Mean time per case of a sweep, in-process and isolated, alternating."""
    from gptc_studies import sweep as sweep_mod

    grid = [round(-2.0 + 4.0 * k / max(n - 1, 1), 6) for k in range(n)]
    sw = sweep_mod.sweep_from_dict({"scenario": str(path.resolve()), "experiment": {"stop": 1.0},
                                    "parameters": {"plant.x1_0": {"grid": grid}}})
    total = {"in-process": 0.0, "isolated": 0.0}
    warm = {}
    for case, values in enumerate(sw.cases()):
        for mode, isolate in (("in-process", False), ("isolated", True)):
            if mode not in warm:  # the first case of each mode starts processes, loads FMUs
                warm[mode] = sweep_mod.run_case(sweep_mod.payload_of(sw, case, values,
                                                                     isolate=isolate))
            t0 = time.perf_counter()
            row = sweep_mod.run_case(sweep_mod.payload_of(sw, case, values, isolate=isolate))
            total[mode] += time.perf_counter() - t0
            assert row["status"] == "ok", row["error"]
    per = {m: t / n for m, t in total.items()}
    print(f"sweep cases (1 s of Sec. 4.1 each, {n} per mode, workers reused): in-process "
          f"{per['in-process']:.3f} s, isolated {per['isolated']:.3f} s per case, ratio "
          f"{per['isolated'] / per['in-process']:.2f}")


if __name__ == "__main__":
    main()
