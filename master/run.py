"""Run a co-simulation scenario:  python master/run.py SCENARIO.json [--output results.csv] [--plot out.png]

Exit status: 0 on success, 2 for an invalid scenario (one line per problem, nothing written),
1 when the simulation fails (the message names the component, the call or variable and the
time; nothing written).
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

if __package__ in (None, ""):  # run as a script: make the project importable
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from master import cosim, results, scenario  # noqa: E402


def _progress(fraction: float) -> None:
    if sys.stderr.isatty():
        end = "\n" if fraction >= 1.0 else ""
        print(f"\r  {100 * fraction:5.1f} %", end=end, file=sys.stderr, flush=True)


def envelope_of(sc: scenario.Scenario, name: str = "controller"):
    """The performance function of the named controller component, if it has one."""
    from gptc.performance import PerformanceFunction

    comp = sc.components.get(name)
    if comp is None or not {"rho0", "rhoT", "T"} <= set(comp.variables):
        return None
    return PerformanceFunction(*(_start(sc, name, n) for n in ("rho0", "rhoT", "T")))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description="Run a co-simulation scenario with fmpy.")
    parser.add_argument("scenario", type=Path, help="scenario JSON file")
    parser.add_argument("--output", type=Path, help="result CSV (default: <scenario>.csv here)")
    parser.add_argument("--plot", type=Path, help="write a PNG of the run")
    parser.add_argument("-v", "--verbose", action="store_true", help="show every FMU log message")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.WARNING,
                        format="%(message)s")
    try:
        sc = scenario.load(args.scenario)
    except scenario.ScenarioError as exc:
        for line in exc.problems:
            print(f"error: {args.scenario}: {line}", file=sys.stderr)
        return 2
    try:
        result = cosim.simulate(sc, progress=_progress)
    except cosim.SimulationError as exc:
        print(f"error: {args.scenario}: {exc}", file=sys.stderr)
        return 1
    output = args.output or Path(args.scenario.stem + ".csv")
    results.write_csv(result, output)
    print(f"wrote {output} ({result.data.shape[0]} rows, {len(result.names) - 1} variables)")
    print_summary(result)
    if args.plot:
        from master import plotting

        if "plant.alpha" in result.names:
            commands = {ch: _start(sc, f"ctl_{ch}", "x1d") for ch in ("alpha", "beta", "bank")}
            plotting.plot_aircraft_loop(result, args.plot, envelope_of(sc, "ctl_alpha"),
                                        commands, title=sc.description)
        else:
            plotting.plot_chain_loop(result, args.plot, envelope_of(sc), title=sc.description)
        print(f"wrote {args.plot}")
    return 0


def _start(sc, component, variable):
    comp = sc.components[component]
    return float(comp.parameters.get(variable, comp.variables[variable].start))


def print_summary(result) -> None:
    """Max |value| of every recorded variable, and when it occurred."""
    print(f"{'variable':<28} {'max |value|':>14} {'at t':>9}")
    for i, name in enumerate(result.names[1:], start=1):
        col = result.data[:, i]
        k = int(abs(col).argmax())
        print(f"{name:<28} {abs(col[k]):14.6g} {result.data[k, 0]:9.4g}")


if __name__ == "__main__":
    sys.exit(main())
