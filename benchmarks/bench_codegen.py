"""The build's code generation: gptc.cse (sympy's cse with a memoised factor_terms) against
sympy's own cse(optimizations="basic"), side by side on the same expressions:

    python benchmarks/bench_codegen.py [--orders 1 2 3 4] [--repeat 2]

For each chain order n the controller's jet arithmetic is traced on sympy symbols once
(gptc.backstepping_codegen), then both eliminations run on the same expressions, alternating
(which one goes first alternates too: sympy keeps a cache of results); also the aircraft's
vector field and F, B (gptc.aircraft_symbolic).  Prints the seconds of each (the fastest run),
the ratio, and whether the two results are equal (they must be: the generated code is the
same).  About 30 s with the defaults here, most of it sympy's own cse at n = 4.
"""

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from master import cli, progress  # noqa: E402


def controller_exprs(n: int) -> list:
    """u1, e_1..e_n and x_2d..x_nd of order n on symbols: the build's own expressions
    (gptc.backstepping_codegen.expressions)."""
    from gptc.backstepping_codegen import expressions

    return expressions(n)[1]


def main() -> None:
    parser = cli.parser(__doc__)
    parser.add_argument("--orders", type=int, nargs="+", default=[1, 2, 3, 4], metavar="N",
                        help="chain orders of the controller code (default: 1 2 3 4)")
    parser.add_argument("--repeat", type=int, default=2, metavar="N",
                        help="runs of each, alternating; the fastest counts (default: 2)")
    args = parser.parse_args()
    import sympy as sp

    from gptc import aircraft_symbolic
    from gptc import cse as fast

    if not fast.memoisable():
        print(f"sympy {sp.__version__}: factor_terms differs from the copy in gptc/cse.py, "
              f"so gptc.cse uses sympy's own: nothing to compare")
        return
    cases = [(f"controller n = {n}", lambda n=n: controller_exprs(n)) for n in args.orders]
    _, _, _, _, f, F, B = aircraft_symbolic.derive()
    cases += [("aircraft vector field", lambda: list(f)),
              ("aircraft F, B", lambda: list(F) + list(B))]
    print(f"sympy {sp.__version__}, fastest of {args.repeat}")
    print(f"{'expressions':<24} {'sympy cse':>10} {'gptc.cse':>10} {'ratio':>7}  equal")
    bar = progress.bar(len(cases) * args.repeat * 2, "codegen", leave=False)
    for name, make in cases:
        exprs = make()
        best = {"sympy": float("inf"), "gptc": float("inf")}
        results = {}
        runs = [("sympy", lambda: sp.cse(exprs, symbols=sp.numbered_symbols("w"),
                                         optimizations="basic")),
                ("gptc", lambda: fast.cse(exprs, "w"))]
        for i in range(args.repeat):
            for key, run in (runs if i % 2 == 0 else runs[::-1]):
                bar.set_description(f"codegen: {name}, {key}")
                t0 = time.perf_counter()
                results[key] = run()
                best[key] = min(best[key], time.perf_counter() - t0)
                bar.update()
        bar.write(f"{name:<24} {best['sympy']:9.2f}s {best['gptc']:9.2f}s "
                  f"{best['sympy'] / best['gptc']:7.1f}  {results['sympy'] == results['gptc']}",
                  file=sys.stdout)
    bar.close()


if __name__ == "__main__":
    main()
