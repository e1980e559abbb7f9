"""The cost of the FMU boundary's checks: a scenario co-simulated with the FMUs of fmus/ against
the same scenario with the FMUs of another build, side by side in one run:

    python benchmarks/bench_boundary.py --baseline DIR [SCENARIO] [--repeat 5]

DIR holds the other build's FMUs (e.g. ``gptc build --dest DIR`` in a checkout of an
earlier commit: issue 18 compared pythonfmu's own library behind the old front library with the
front library that checks every call).  Each measurement is a fresh process that runs the
scenario once to load everything, then times a second run; the two builds alternate, and the
fastest of ``--repeat`` counts.  Prints the seconds of each, the ratio fmus/ : baseline and the
difference per macro-step.  SCENARIO: scenarios/sec41_case_a.json (default; 10 000 steps)."""

import json
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from master import cli  # noqa: E402

RUN = """
import json, sys, time
sys.path.insert(0, {root!r})
from master import cosim, scenario
sc = scenario.load({path!r})
cosim.simulate(sc)
t0 = time.perf_counter()
cosim.simulate(sc)
print(json.dumps({{"seconds": time.perf_counter() - t0, "steps": sc.n_steps}}))
"""


def with_fmus(scenario: Path, folder: Path, out: Path) -> Path:
    """The scenario with its FMUs taken from ``folder`` (by file name)."""
    data = json.loads(scenario.read_text())
    for comp in data["components"].values():
        comp["fmu"] = str(Path(folder) / Path(comp["fmu"]).name)
    out.write_text(json.dumps(data))
    return out


def measure(path: Path) -> dict:
    proc = subprocess.run([sys.executable, "-c", RUN.format(root=str(ROOT), path=str(path))],
                          capture_output=True, text=True, timeout=900)
    if proc.returncode != 0:
        raise RuntimeError(proc.stderr.strip()[-2000:])
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = cli.parser(__doc__)
    parser.add_argument("scenario", nargs="?", type=Path,
                        default=ROOT / "scenarios" / "sec41_case_a.json",
                        help="the scenario (default: scenarios/sec41_case_a.json)")
    parser.add_argument("--baseline", type=Path, required=True, metavar="DIR",
                        help="folder of the other build's FMUs (required)")
    parser.add_argument("--repeat", type=int, default=5, metavar="N",
                        help="measurements of each, alternating; the fastest counts (default: 5)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="gptc_bench_boundary_") as tmp:
        paths = {"fmus/": with_fmus(args.scenario, ROOT / "fmus", Path(tmp) / "new.json"),
                 "baseline": with_fmus(args.scenario, args.baseline, Path(tmp) / "old.json")}
        best = {name: float("inf") for name in paths}
        for _ in range(args.repeat):
            for name, path in paths.items():
                r = measure(path)
                best[name] = min(best[name], r["seconds"])
                steps = r["steps"]
    print(f"{args.scenario.name}: {steps} steps, best of {args.repeat}")
    print(f"  fmus/      {best['fmus/']:.3f} s")
    print(f"  baseline   {best['baseline']:.3f} s  ({args.baseline})")
    print(f"  ratio fmus/ : baseline  {best['fmus/'] / best['baseline']:.3f}")
    print(f"  difference per macro-step  {(best['fmus/'] - best['baseline']) / steps * 1e6:+.1f} us")


if __name__ == "__main__":
    main()
