"""A longer run of the FMI boundary fuzzer (tests/boundary_fuzz.py) than the test suite's:

    python benchmarks/fuzz_boundary.py [--sequences 500] [--seed 1] [--sanitized] [FMU ...]

For every FMU (default: all of fmus/), SEQUENCES random sequences of FMI calls (seeded, so a
run can be repeated) through ctypes in a child process, each checked against the FMI 2.0
oracle; the FMUs are extracted into a folder named with 'é', '#', '%20' and a space.
``--sanitized`` builds the front library and the C plant with ``-fsanitize=address,undefined``
first and preloads the sanitizer runtimes into the child.  Prints per FMU the sequences, calls
and illegal calls tried, and the failures: crashes, hangs, illegal calls answered otherwise than
with fmi2Error (or a legal fmi2Instantiate refused), buffer overruns; the first failures in
full.  Exit status 1 if there was any."""

import random
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path[:0] = [str(ROOT), str(ROOT / "tests")]

import boundary_fuzz as bf  # noqa: E402
from fmpy import extract  # noqa: E402

from master import cli  # noqa: E402


def fuzz(model, child, n: int, seed: int):
    """(tally, failures) of n sequences of seed ``seed``."""
    tally, failures = bf.Tally(), []
    rng = random.Random(seed)
    for _ in range(n):
        sequence = bf.draw_sequence(model, rng)
        try:
            bf.check_calls(model, child, sequence, tally)
        except bf.ChildDied as exc:
            failures.append(("crash" if "crash" in str(exc) else "hang", str(exc)))
        except AssertionError as exc:
            failures.append(("wrong answer", str(exc)))
    return tally, failures


def main() -> int:
    parser = cli.parser(__doc__)
    parser.add_argument("fmus", nargs="*", help="FMU names (default: every FMU in fmus/)")
    parser.add_argument("--sequences", type=int, default=500, metavar="N",
                        help="sequences per FMU (default: 500)")
    parser.add_argument("--seed", type=int, default=1, help="random seed (default: 1)")
    parser.add_argument("--sanitized", action="store_true",
                        help="fuzz the sanitizer build (default: off, the FMUs of fmus/)")
    args = parser.parse_args()
    env, bad = None, 0
    with tempfile.TemporaryDirectory(prefix="gptc_fuzz_") as tmp:
        folder = Path(tmp)
        fmus = ROOT / "fmus"
        if args.sanitized:
            import test_sanitizers

            fmus = test_sanitizers.build_sanitized(folder)
            env = test_sanitizers.child_env()
        odd = folder / "odd é#%20 name"
        odd.mkdir()
        names = args.fmus or sorted(p.stem for p in fmus.glob("*.fmu"))
        print(f"{'FMU':<24} {'sequences':>9} {'calls':>7} {'illegal':>7} {'crashes':>7} "
              f"{'hangs':>5} {'wrong':>5} {'s':>6}")
        for k, name in enumerate(names):
            model = bf.Model.read(name, Path(extract(str(fmus / f"{name}.fmu"), str(odd / name))))
            child = bf.ChildProcess(model, env=env)
            t0 = time.perf_counter()
            tally, failures = fuzz(model, child, args.sequences, args.seed + k)
            try:
                child.close()
            except bf.ChildDied as exc:
                failures.append(("crash", f"at exit: {exc}"))
            kinds = [f for f, _ in failures]
            print(f"{name:<24} {tally.sequences:>9} {tally.calls:>7} {tally.illegal:>7} "
                  f"{kinds.count('crash'):>7} {kinds.count('hang'):>5} "
                  f"{kinds.count('wrong answer'):>5} {time.perf_counter() - t0:>6.1f}")
            for kind, text in failures[:2]:
                print(f"  {kind}: {text[:3000]}")
            bad += len(failures)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
