"""Per-step cost of the controller and observer mathematics, chain orders 1..5: the generated
straight-line code (gptc.backstepping_codegen) against the jet path, side by side:

    python benchmarks/bench_laws.py [--steps 20000]

Prints the observer's update time, then per order n: the controller with its envelope on the
generated code (n <= 4; n = 5 has no generated code and runs on the jets), on the jet path, their
ratio, and controller + observer on the generated code: the per-step cost of the mathematics
inside the FMUs.  Pure Python, no FMU; about 1 min for 20 000 steps here (a progress bar on a
terminal counts the orders).
"""

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from gptc.backstepping import GPTController, control_jets  # noqa: E402
from gptc.laws import PTLaw  # noqa: E402
from gptc.observer import PTObserver  # noqa: E402
from gptc.performance import PerformanceFunction, check_envelope  # noqa: E402
from master import cli, progress  # noqa: E402


def main() -> None:
    parser = cli.parser(__doc__)
    parser.add_argument("--steps", type=int, default=20000, metavar="N",
                        help="calls timed per measurement (default: 20000)")
    args = parser.parse_args()
    N = args.steps
    env = PerformanceFunction(5.0, 0.1, 3.0)
    obs = PTObserver(PTLaw(0.2, 1.0, 2.0, 1.0, 1.0), 1.0, e_hat0=1.0)
    t0 = time.perf_counter()
    for k in range(N):
        obs.update(0.3 + 1e-6 * k, 0.0, 0.1, 1e-3)
    t_obs = (time.perf_counter() - t0) / N * 1e6
    print(f"observer update: {t_obs:.1f} us per step")
    print("n  generated+envelope  jets+envelope  ratio  controller+observer (generated)")
    bar = progress.bar(5, "orders", unit="order", leave=False)
    for n in range(1, 6):
        bar.update()
        law = PTLaw(0.38, 3.0, 1.0, 1.0, 1.0, N=n, eps=1e-6)
        c = GPTController(n, law, env)
        x = [0.1, 0.2, 0.3, -0.1, 0.05][:n]
        ref = [0.0] * (n + 1)
        t0 = time.perf_counter()
        for k in range(N):
            c.control(1.0 + 1e-6 * k, x, ref, 0.0, 0.1)
        t_ctl = (time.perf_counter() - t0) / N * 1e6
        t0 = time.perf_counter()
        for k in range(N):
            rho = env.jet(1.0 + 1e-6 * k, n)
            check_envelope(x[0] - ref[0], rho[0])
            control_jets(n, x, ref, rho, 0.0, 0.1, law.jet)
        t_jet = (time.perf_counter() - t0) / N * 1e6
        gen = "generated" if c._compiled is not None else "jets (n > 4)"
        print(f"{n}  {t_ctl:8.1f} us ({gen})  {t_jet:8.1f} us  {t_jet / t_ctl:5.2f}  "
              f"{t_ctl + t_obs:8.1f} us")


if __name__ == "__main__":
    main()
