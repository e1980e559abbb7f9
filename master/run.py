"""Run a co-simulation:  python master/run.py SCENARIO [--output results.csv] [--plot out.png]

SCENARIO is a scenario JSON file, an SSP 1.0 package (.ssp) or a SystemStructure.ssd next to its
FMUs (see master/ssp.py).

Logging: every FMU log message goes to the master's log with the component name and the
simulation time ("[WARNING] plant t=0.25: ..."): warnings and errors on stderr, every message
with -v, and all of them into --log FILE.  --fmi-logging traces every FMI call (function,
arguments, status) to the same log.

Exit status: 0 on success, 2 for an invalid scenario (one line per problem, nothing written),
1 when the simulation fails (the message names the component, the call or variable and the
time).  A failed run never writes the result file (an existing one stays as it was): the rows
computed before the failure go to <output stem>.partial.csv, every value finite; a successful
run removes a stale partial file of the same output.  130 when interrupted (Ctrl-C), with the
rows so far in the partial file too.
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path
from typing import List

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


def load(path: Path) -> scenario.Scenario:
    """A scenario from a JSON file, an .ssp package or an .ssd; raises ScenarioError."""
    if path.suffix in (".ssp", ".ssd"):
        from master import ssp

        data, base = ssp.load(path)
        return scenario.from_dict(data, base=base, path=path)
    return scenario.load(path)


def partial_path(output: Path) -> Path:
    return output.with_name(output.stem + ".partial.csv")


def _setup_logging(args) -> List[logging.Handler]:
    console = logging.StreamHandler(sys.stderr)
    console.setFormatter(logging.Formatter("%(message)s"))
    console.setLevel(logging.DEBUG if args.verbose else
                     logging.INFO if args.fmi_logging else logging.WARNING)
    handlers: List[logging.Handler] = [console]
    if args.log:
        to_file = logging.FileHandler(args.log, mode="w")
        to_file.setFormatter(logging.Formatter("%(relativeCreated)9.0f ms %(name)s %(message)s"))
        handlers.append(to_file)
    for name in ("gptc.master", "gptc.fmi"):
        logger = logging.getLogger(name)
        logger.setLevel(logging.DEBUG if args.verbose or args.log else
                        logging.INFO if args.fmi_logging else logging.WARNING)
        logger.propagate = False
        for h in handlers:
            logger.addHandler(h)
    return handlers


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description="Run a co-simulation scenario with fmpy.")
    parser.add_argument("scenario", type=Path, help="scenario JSON file, .ssp package or .ssd")
    parser.add_argument("--output", type=Path, help="result CSV (default: <scenario>.csv here)")
    parser.add_argument("--plot", type=Path, help="write a PNG of the run")
    parser.add_argument("-v", "--verbose", action="store_true", help="show every FMU log message")
    parser.add_argument("--log", type=Path, metavar="FILE",
                        help="write every FMU log message (and the FMI trace) to FILE")
    parser.add_argument("--fmi-logging", action="store_true",
                        help="trace every FMI call (function, arguments, status)")
    args = parser.parse_args(argv)
    try:
        handlers = _setup_logging(args)
    except OSError as exc:
        print(f"error: --log: cannot write {args.log}: {exc.strerror}", file=sys.stderr)
        return 2
    try:
        return _run(args)
    finally:
        for name in ("gptc.master", "gptc.fmi"):
            for h in handlers:
                logging.getLogger(name).removeHandler(h)
        for h in handlers[1:]:
            h.close()


def _run(args) -> int:
    try:
        sc = load(args.scenario)
    except scenario.ScenarioError as exc:
        for line in exc.problems:
            print(f"error: {args.scenario}: {line}", file=sys.stderr)
        return 2
    output = args.output or Path(args.scenario.stem + ".csv")
    partial = partial_path(output)
    try:
        result = cosim.simulate(sc, progress=_progress, fmi_logging=args.fmi_logging)
    except (cosim.SimulationError, KeyboardInterrupt) as exc:
        kept = getattr(exc, "partial", None)
        print(f"error: {args.scenario}: {str(exc) or 'interrupted'}", file=sys.stderr)
        if kept is not None:
            results.write_csv(kept, partial)
            print(f"error: {args.scenario}: kept the {kept.data.shape[0]} row(s) up to t = "
                  f"{kept.data[-1, 0]:.6g} in {partial} (partial; {output} not written)",
                  file=sys.stderr)
        return 1 if isinstance(exc, cosim.SimulationError) else 130
    results.write_csv(result, output)
    partial.unlink(missing_ok=True)  # a stale partial file of an earlier failed run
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
    return float(sc.components[component].start(variable))


def print_summary(result) -> None:
    """Max |value| of every recorded variable, and when it occurred."""
    print(f"{'variable':<28} {'max |value|':>14} {'at t':>9}")
    for i, name in enumerate(result.names[1:], start=1):
        col = result.data[:, i]
        k = int(abs(col).argmax())
        print(f"{name:<28} {abs(col[k]):14.6g} {result.data[k, 0]:9.4g}")


if __name__ == "__main__":
    from master.process import hard_exit

    hard_exit(main())
