"""How one co-simulation run's cost grows with the number of steps and with the chain order,
and whether memory stays flat (RSS before and after, from /proc/self/status):

    python benchmarks/bench_scaling.py [--max-steps 100000]

Steps: Sec. 4.1 case (a) with h = 1 ms and stop = steps * h (1e3 ... max-steps; 1e6 steps take
~3 min per run here, pass --max-steps 1000000 for it).  Order: a pure chain x1(0) = 1 of order
n = 1..5 (b = 1, no disturbance), 2000 steps.  Time per step should be flat in both.  About
15 s with the default --max-steps here; a progress bar (on a terminal) shows the runs.
"""

import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from bench_long_run import rss_bytes  # noqa: E402  (benchmarks/ is the script's folder)
from master import cli, cosim, progress, scenario  # noqa: E402


def rss_mb() -> float:
    return rss_bytes() / 2**20


def chain(n: int, steps: int) -> dict:
    data = json.loads((ROOT / "scenarios" / "sec41_case_a.json").read_text())
    data["components"]["plant"]["parameters"].update(
        {"n": n, "b": 1.0, "x1_0": 1.0, "x2_0": 0.0, "x3_0": 0.0, "d_sin_amp": 0.0})
    data["components"]["controller"]["parameters"].update({"n": n, "b": 1.0})
    data["connections"] = [[f"plant.x{i}", f"controller.x{i}"] for i in range(1, n + 1)] + [
        [f"plant.x{n}", "observer.x_n"], ["controller.u", "observer.u"],
        ["observer.d_hat", "controller.d_hat"], ["controller.u_cmd", "plant.u"]]
    data["record"] = ["plant.x1", "controller.u"]
    data["experiment"]["stop"] = steps * 1e-3
    return data


def main() -> None:
    parser = cli.parser(__doc__)
    parser.add_argument("--max-steps", type=int, default=100000, metavar="N",
                        help="the longest run of the steps series 1e3, 1e4, ... (default: "
                             "100000)")
    args = parser.parse_args()
    base = json.loads((ROOT / "scenarios" / "sec41_case_a.json").read_text())
    print("steps     seconds   us/step   RSS before -> after (MB)")
    steps = 1000
    while steps <= args.max_steps:
        data = json.loads(json.dumps(base))
        data["experiment"]["stop"] = steps * 1e-3
        data["record"] = ["plant.x1", "controller.u"]
        sc = scenario.from_dict(data, base=ROOT / "scenarios")
        before = rss_mb()
        with progress.simulation(sc, desc=f"{steps} steps", leave=False) as report:
            t0 = time.perf_counter()
            cosim.simulate(sc, progress=report)
            dt = time.perf_counter() - t0
        print(f"{steps:<9} {dt:8.2f}  {dt / steps * 1e6:8.1f}   {before:7.1f} -> {rss_mb():7.1f}")
        steps *= 10
    print("order  seconds  us/step (2000 steps)")
    for n in range(1, 6):
        sc = scenario.from_dict(chain(n, 2000), base=ROOT / "scenarios")
        t0 = time.perf_counter()
        cosim.simulate(sc)
        dt = time.perf_counter() - t0
        print(f"{n:<6} {dt:7.2f}  {dt / 2000 * 1e6:8.1f}")


if __name__ == "__main__":
    main()
