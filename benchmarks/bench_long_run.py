"""A long run of the Sec. 4.1 loop: time per step, memory, and bitwise reproducibility.

    python benchmarks/bench_long_run.py [--steps 1000000]

Scenario: scenarios/sec41_case_a.json with h = 1 ms and stop = steps * h, recording only
plant.x1 and controller.u (the result array, preallocated by the master, is
(steps + 1) x 3 doubles).  Printed:

- resident memory (VmRSS from /proc/self/status) at start, after a short run of 1e4 steps
  (which also loads the FMUs) and after the long run, and the RSS growth over the long run minus
  the result buffer, per step (a leak of one small object per step would show as tens of bytes
  per step); a second short run under tracemalloc gives the peak of traced Python allocations
  and what is still allocated after it;
- wall time and us/step of the long run;
- a second long run in the same process and a third in a fresh subprocess, each compared with the
  first bitwise (np.array_equal and identical bytes, with their SHA-256).

Exit status 0 when all three runs agree bit for bit, 1 otherwise.  1e6 steps take about 100 s
per run here (three runs: about 5 min).  On a terminal, a progress bar shows the simulated time
of each long run in this process (its callback, once a second, adds one clock read per step:
~0.1 us of ~100).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from master import cli, cosim, progress, scenario  # noqa: E402

H = 1e-3
SHORT = 10_000


def rss_bytes() -> int:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) * 1024
    raise RuntimeError("no VmRSS in /proc/self/status")


def mb(n: float) -> str:
    return f"{n / 2**20:8.1f} MB"


def chain_scenario(steps: int) -> scenario.Scenario:
    data = json.loads((ROOT / "scenarios" / "sec41_case_a.json").read_text())
    data["experiment"].update({"start": 0.0, "stop": steps * H, "step": H})
    data["record"] = ["plant.x1", "controller.u"]
    sc = scenario.from_dict(data, base=ROOT / "scenarios")
    assert sc.n_steps == steps, (sc.n_steps, steps)
    return sc


def run(steps: int, desc: str = ""):
    """(result, wall time) of a run of ``steps`` steps; desc: the progress bar's text (default:
    no bar)."""
    sc = chain_scenario(steps)
    if not desc:
        t0 = time.perf_counter()
        result = cosim.simulate(sc)
        return result, time.perf_counter() - t0
    with progress.simulation(sc, desc=desc, leave=False) as report:
        t0 = time.perf_counter()
        result = cosim.simulate(sc, progress=report)
        return result, time.perf_counter() - t0


def digest(a: np.ndarray) -> str:
    return hashlib.sha256(np.ascontiguousarray(a).tobytes()).hexdigest()[:16]


def identical(a: np.ndarray, b: np.ndarray) -> bool:
    return (a.shape == b.shape and a.dtype == b.dtype and np.array_equal(a, b)
            and a.tobytes() == b.tobytes())


def child(steps: int, out: str) -> int:
    result, _ = run(steps)
    np.save(out, result.data)
    return 0


def main() -> int:
    parser = cli.parser(__doc__)
    parser.add_argument("--steps", type=int, default=1_000_000, metavar="N",
                        help="steps of each long run, h = 1 ms (default: 1000000)")
    parser.add_argument("--child", metavar="NPY", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        return child(args.steps, args.child)

    print(f"Sec. 4.1 case (a), h = {H:g} s, {args.steps} steps (stop = {args.steps * H:g} s), "
          f"recording plant.x1, controller.u; pid {os.getpid()}")
    rss0 = rss_bytes()
    print(f"RSS at start (imports done)          {mb(rss0)}")

    short = min(SHORT, args.steps)
    r_short, dt_short = run(short)  # loads the FMU libraries, which stay loaded
    del r_short
    rss1 = rss_bytes()
    print(f"RSS after a {short}-step run           {mb(rss1)}  ({dt_short:.2f} s, includes "
          f"extracting and loading the FMUs)")
    tracemalloc.start()
    base_traced = tracemalloc.get_traced_memory()[0]
    r_short, dt_traced = run(short)
    peak = tracemalloc.get_traced_memory()[1]
    buf_short = r_short.data.nbytes
    del r_short
    left = tracemalloc.get_traced_memory()[0] - base_traced
    tracemalloc.stop()
    print(f"the same run again under tracemalloc ({dt_traced:.2f} s): traced peak "
          f"{mb(peak - base_traced).strip()} (result buffer {mb(buf_short).strip()}); "
          f"still allocated once the run and its result are gone: {left / 1024:.1f} kB "
          f"(a per-run cost when it does not grow with --steps)")
    rss1 = rss_bytes()

    r1, dt1 = run(args.steps, "long run 1")
    rss2 = rss_bytes()
    nbytes = r1.data.nbytes
    growth = rss2 - rss1 - nbytes
    print(f"long run 1: {dt1:8.2f} s wall, {dt1 / args.steps * 1e6:7.1f} us/step")
    print(f"RSS after the long run               {mb(rss2)}")
    print(f"result buffer (preallocated)         {mb(nbytes)}  shape {r1.data.shape}")
    print(f"RSS growth minus the result buffer   {mb(growth)}  = "
          f"{growth / args.steps:+.2f} bytes/step")

    r2, dt2 = run(args.steps, "long run 2")
    rss3 = rss_bytes()
    same2 = identical(r1.data, r2.data)
    growth2 = rss3 - rss2 - r2.data.nbytes
    print(f"long run 2 (same process): {dt2:8.2f} s wall, {dt2 / args.steps * 1e6:7.1f} us/step;"
          f" RSS {mb(rss3).strip()}, growth minus its buffer {growth2 / args.steps:+.2f} "
          f"bytes/step")
    print(f"  bitwise identical to run 1: {same2} (sha256 {digest(r1.data)} / {digest(r2.data)})")
    del r2

    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "run3.npy")
        t0 = time.perf_counter()
        proc = subprocess.run([sys.executable, __file__, "--steps", str(args.steps),
                               "--child", out], capture_output=True, text=True)
        dt3 = time.perf_counter() - t0
        if proc.returncode != 0 or not os.path.exists(out):
            print(f"long run 3 (subprocess) failed with status {proc.returncode}:\n"
                  f"{proc.stderr}")
            return 1
        d3 = np.load(out)
    same3 = identical(r1.data, d3)
    print(f"long run 3 (fresh subprocess): {dt3:8.2f} s wall including start-up")
    print(f"  bitwise identical to run 1: {same3} (sha256 {digest(r1.data)} / {digest(d3)})")
    print(f"final x1 = {float(r1.data[-1, 1])!r}, u = {float(r1.data[-1, 2])!r} "
          f"at t = {float(r1.data[-1, 0])!r}")
    return 0 if same2 and same3 else 1


if __name__ == "__main__":
    sys.exit(main())
