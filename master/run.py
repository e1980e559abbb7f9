"""Run a co-simulation:  ``python master/run.py SCENARIO [--output FILE.csv] [--plot FILE.png]``

The generic FMI 2.0 master's command (anyone's FMUs; ``gptc run`` is this command with the
paper's additions: the loop plots and ``--guarantee``, gptc_studies/run.py).

SCENARIO is a scenario JSON file, an SSP 1.0 package (.ssp) or a SystemStructure.ssd next to its
FMUs (see gptc ssp).  The result goes to --output, by default out/<scenario stem>.csv under
the current folder (the line "wrote ..." at the end says where).  Every run prints a summary:
the max |value| of each recorded variable, its unit (from the FMU's modelDescription; "-" when
the FMU declares none) and when it occurred: the time of the result row it is in, i.e. the
communication point at which the master read it (the first such row if the peak repeats).  Row
0 holds the outputs after fmi2ExitInitializationMode, row k + 1 those after the step that ended
at t_(k+1) (a sampled block's output there is what it held over that step).

--plot draws every recorded variable against time, one panel per component, labelled with its
unit.

Isolation: --isolate runs every component (--isolate plant,controller: those) in a worker process
of its own that answers the master's FMI calls (master/isolate), as does "isolate" in the
scenario; a crash of an FMU (a signal, exit(), abort()) or a call that takes longer than
--step-timeout then ends only that process, and the run stops with one line naming the
component, the call and the time, keeping the rows so far.  Without it the FMUs run in this
process (faster; a crash of an FMU then ends the master).  Loading an isolated FMU has a bound
of its own (master.isolate.proxy.LOAD_TIMEOUT, 120 s), not --step-timeout's; --isolate= with an
empty name is a usage error.

End of a run: the result file (or the partial file) is written, and the summary printed, as
soon as the step loop ends, before the FMUs are terminated and freed: an FMU that fails there
(a warning; one in this process that crashes ends the master) loses nothing.

Logging: every FMU log message goes to the master's log with the component name and the
simulation time ("[WARNING] plant t=0.25: ..."): warnings and errors on stderr, every message
with -v, and all of them into --log FILE.  --fmi-logging traces every FMI call (function,
arguments, status) to the same log.

Files: the output, its partial file (<output stem>.partial.csv), --log and --plot are checked
before the run (writable, not a folder, not the scenario, an FMU or each other, a name short
enough for the temporary file); each is written atomically with the permissions of the user's
umask.  A failed run never writes the result file (an existing one stays as it was): the rows
computed before the failure go to the partial file, every value finite; a successful run removes
a stale partial file of the same output.  If the result cannot be written after the run (a full
disk), it is written to a fallback file whose name is printed.  A --log that cannot be written
says so in one line and ends there (the run goes on, exit 1).  The files are written where they
were checked, against the folder the command started in, even if an FMU in this process
changes the current folder.

Archives are untrusted input: an FMU or SSP package that unpacks to more than
--max-unpacked-size, or whose modelDescription.xml / SystemStructure.ssd is larger than
--max-xml-size, is refused; an SSD component's source must lie inside the package (or next to
the .ssd) unless --allow-external-sources is given.

Exit status: 0 on success; 2 for an invalid command line or scenario (one line per problem,
nothing run, nothing written); 1 when the simulation fails (the message names the component,
the call or variable, the FMI status and the time) or the result could not be written where
asked; 128 + the signal when stopped by SIGINT (Ctrl-C, 130), SIGTERM (143) or SIGHUP (129), at
the next communication point, with the rows so far in the partial file too (a signal that
arrives while the result is being written waits until it is complete).
"""

from __future__ import annotations

import contextlib
import logging
import math
import sys
from pathlib import Path
from typing import Dict, List, Optional, Tuple

if __package__ in (None, ""):  # run as a script: make the project importable
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from master import archive, cli, cosim, outputs, results, scenario, signals  # noqa: E402
from master.errors import signal_name  # noqa: E402

PARENTS = (cli.step_timeout_options,)

TITLE_CHARS = 200  # of the scenario's description in a plot title
PLOT_TYPES = ("png", "pdf", "svg", "svgz", "eps", "ps", "jpg", "jpeg", "tif", "tiff", "webp",
              "pgf", "raw", "rgba")


def load(path: Path, isolate=None, allow_external: bool = False) -> scenario.Scenario:
    """A scenario from a JSON file, an .ssp package or an .ssd; raises ScenarioError.

    path: the file; isolate: components to isolate besides the scenario's (see
    scenario.from_dict); allow_external: let an SSD's component sources lie outside the
    package or the .ssd's folder."""
    path = Path(path)
    if path.suffix in (".ssp", ".ssd"):
        from master import ssp

        data, base = ssp.load(path, allow_external=allow_external)
        return scenario.from_dict(data, base=base, path=path, isolate=isolate)
    return scenario.load(path, isolate=isolate)


def partial_path(output: Path) -> Path:
    """Where a failed run keeps its rows: <output stem>.partial.csv next to the output."""
    return output.with_name(output.stem + ".partial.csv")


def default_output(scenario_path: Path) -> Path:
    """The default output of the scenario file ``scenario_path``: out/<its stem>.csv under the
    current folder."""
    return Path("out") / f"{scenario_path.stem or 'result'}.csv"


def _setup_logging(args, log: Optional[Path], say) -> List[logging.Handler]:
    console = logging.StreamHandler(sys.stderr)
    console.setFormatter(logging.Formatter("%(message)s"))
    console.setLevel(logging.DEBUG if args.verbose else
                     logging.INFO if args.fmi_logging else logging.WARNING)
    handlers: List[logging.Handler] = [console]
    if log:
        log.parent.mkdir(parents=True, exist_ok=True)
        to_file = outputs.LogFile(log, say)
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


def add_arguments(parser) -> None:
    """The command line's arguments (see the module docstring), added to ``parser`` (which has
    the PARENTS' options already)."""
    parser.add_argument("scenario", type=Path, help="scenario JSON file, .ssp package or .ssd")
    parser.add_argument("--output", metavar="FILE",
                        help="result CSV (default: out/<scenario stem>.csv under the current "
                             "folder)")
    parser.add_argument("--plot", metavar="FILE",
                        help="write a plot of the run (.png, .pdf, .svg, ...; default: none)")
    parser.add_argument("-v", "--verbose", action="store_true",
                        help="show every FMU log message (default: warnings and errors only)")
    parser.add_argument("--log", metavar="FILE",
                        help="write every FMU log message (and the FMI trace) to FILE "
                             "(default: none)")
    parser.add_argument("--fmi-logging", action="store_true",
                        help="trace every FMI call: function, arguments, status (default: off)")
    parser.add_argument("--isolate", nargs="?", const="all", metavar="COMPONENTS",
                        help="run every component (or the comma-separated COMPONENTS) in a "
                             "worker process of its own (default: those the scenario's "
                             "\"isolate\" names, else none)")
    parser.add_argument("--max-unpacked-size", metavar="SIZE", default="1G",
                        help="largest size an FMU or SSP archive may unpack to, e.g. 4G "
                             "(default: %(default)s)")
    parser.add_argument("--max-xml-size", metavar="SIZE", default="64M",
                        help="largest modelDescription.xml or SystemStructure.ssd (default: "
                             "%(default)s)")
    parser.add_argument("--allow-external-sources", action="store_true",
                        help="let an SSD's component sources point outside the package "
                             "(absolute or ../ paths; default: refused)")


def _option_problems(args) -> List[str]:
    """What is wrong with the options (and the paths made Path objects)."""
    problems = []
    for option in ("output", "log", "plot"):
        value = getattr(args, option)
        if value == "":
            problems.append(f"--{option}: an empty file name")
        setattr(args, option, Path(value) if value else None)
    if args.isolate is not None and args.isolate != "all" and \
            not all(c.strip() for c in args.isolate.split(",")):
        problems.append(f"--isolate: expected all or comma-separated component names, got "
                        f"{args.isolate!r}")
    if args.step_timeout is not None and not (args.step_timeout > 0 and
                                              math.isfinite(args.step_timeout)):
        problems.append(f"--step-timeout: expected a positive number of seconds, got "
                        f"{args.step_timeout:g}")
    for option, attr in (("--max-unpacked-size", "unpacked"), ("--max-xml-size", "xml")):
        try:
            setattr(archive.LIMITS, attr, archive.parse_size(
                getattr(args, option[2:].replace("-", "_"))))
        except ValueError as exc:
            problems.append(f"{option}: {exc}")
    if args.plot is not None and args.plot.suffix.lower().lstrip(".") not in PLOT_TYPES:
        problems.append(f"--plot: {str(args.plot)!r} has no plot file extension (one of "
                        f"{', '.join('.' + t for t in PLOT_TYPES[:6])}, ...)")
    return problems


class Extension:
    """What a command built on this one adds to a run (gptc_studies/run.py): files written
    next to the result, work after the run, its own plot.  This default adds nothing and
    plots every recorded variable (:func:`plot_result`)."""

    def files(self, args, output: Path) -> Dict[str, Path]:
        """{label: path} of the files written besides the result, checked before the run.

        args: the parsed arguments; output: the result file."""
        return {}

    def problems(self, args, sc) -> List[str]:
        """What is wrong with the command's own options for the scenario ``sc``, one line
        each, checked before the run (exit 2).  args: the parsed arguments."""
        return []

    def after(self, args, sc, result, output: Path) -> int:
        """Called after the result is written; returns 0, or 1 when its own files could not
        be written (said on stderr).  args: the parsed arguments (the scenario's path
        absolute); sc: the scenario; result: the run's Result; output: the result file
        (absolute)."""
        return 0

    def units(self, sc, result) -> Dict[str, str]:
        """{column: unit} of the summary and the plot ("" where unknown).  sc: the scenario;
        result: the Result.  This default: the units the FMUs declare (:func:`units_of`)."""
        return units_of(result, sc)

    def plot(self, sc, result, path: Path, title: str) -> None:
        """Draw the run into ``path``.  sc: the scenario; result: the Result; title: the plot
        title (the scenario's description, shortened)."""
        plot_result(result, path, self.units(sc, result), title)


def execute(args, extension: Optional[Extension] = None) -> int:
    """Run the command (see the module docstring); returns the exit status.

    args: the parsed arguments; extension: what a command built on this one adds (default:
    nothing, :class:`Extension`)."""
    problems = _option_problems(args)
    if problems:
        for line in problems:
            print(f"error: {line}", file=sys.stderr)
        return 2
    run = _Run(args, extension or Extension())
    with signals.stop_on_signals(run.stop, on_hang=run.abandon):
        return run.main()


def main(argv=None) -> int:
    """Command line: see the module docstring.  argv: the arguments (default: sys.argv[1:]).
    Returns the exit status."""
    return cli.command_main(sys.modules[__name__], argv)


class _Run:
    """One invocation of the command line: the scenario, the paths, the stop request."""

    def __init__(self, args, extension: Extension):
        self.args, self.extension = args, extension
        self.stop = signals.Stop()
        self.name = args.scenario
        self.cwd = Path.cwd()  # the files are written here, wherever an FMU moves the process
        self.output: Optional[Path] = None
        self.partial: Optional[Path] = None
        self.ended: Optional[int] = None  # the exit status once the run's files are written

    def say(self, line: str) -> None:
        """An error line on stderr (a closed terminal, SIGHUP, must not raise here)."""
        try:
            print(f"error: {self.name}: {line}", file=sys.stderr, flush=True)
        except (OSError, ValueError):
            pass

    def at(self, path: Path) -> Path:
        """``path`` (as given, and as the messages name it) absolute against the folder the
        command started in: the file it is written to."""
        return outputs.absolute(path, self.cwd)

    def main(self) -> int:
        args = self.args
        isolate = None
        if args.isolate is not None:
            isolate = True if args.isolate == "all" else \
                [c.strip() for c in args.isolate.split(",")]
        try:
            sc = load(args.scenario, isolate=isolate, allow_external=args.allow_external_sources)
        except scenario.ScenarioError as exc:
            for line in exc.problems:
                self.say(line)
            return 2
        if args.step_timeout is not None and not sc.isolated:
            self.say("--step-timeout: applies to isolated components (--isolate), and none is "
                     "isolated (a call in the master's own process cannot be stopped)")
            return 2
        self.output = args.output if args.output is not None else default_output(args.scenario)
        self.partial = partial_path(self.output) if self.output.name not in ("", ".", "..") \
            else self.output
        problems = self.check_outputs(sc) + self.extension.problems(args, sc)
        if problems:
            for line in problems:
                self.say(line)
            return 2
        if self.stop.signum:
            return self.stopped_before()
        try:
            handlers = _setup_logging(args, self.at(args.log) if args.log else None, self.say)
        except OSError as exc:
            self.say(f"--log: cannot write {args.log}: {exc.strerror}")
            return 2
        try:
            code = self.simulate(sc)
        finally:
            for name in ("gptc.master", "gptc.fmi"):
                for h in handlers:
                    logging.getLogger(name).removeHandler(h)
            for h in handlers[1:]:
                h.close()
        lost_log = any(getattr(h, "error", None) is not None for h in handlers)
        return 1 if code == 0 and lost_log else code

    def check_outputs(self, sc) -> List[str]:
        args = self.args
        files: Dict[str, Path] = {"--output": self.output, "partial file": self.partial}
        suffixes = {}
        if args.log is not None:
            files["--log"] = args.log
        if args.plot is not None:
            files["--plot"] = args.plot
            suffixes["--plot"] = args.plot.suffix
        files.update(self.extension.files(args, self.output))
        found = outputs.problems(files, outputs.inputs_of(args.scenario, sc), suffixes)
        if any(line.startswith("--output:") for line in found):  # the same cause, said once
            found = [line for line in found if not line.startswith("partial file:")]
        return found

    def simulate(self, sc) -> int:
        from master import progress

        args = self.args
        with contextlib.ExitStack() as bar:
            def on_end(result, error):
                """The run has ended, its FMUs not yet freed: write its files now."""
                bar.close()  # the progress bar ends with the run, before the lines below
                self.ended = self.failed(error) if error is not None else \
                    self.write_result(result)
                if self.ended == 0:
                    print_summary(result, sc, self.extension.units(sc, result))

            try:
                result = cosim.simulate(sc, progress=bar.enter_context(progress.simulation(sc)),
                                        fmi_logging=args.fmi_logging,
                                        step_timeout=args.step_timeout, stop=self.stop,
                                        on_end=on_end)
            except (cosim.SimulationError, KeyboardInterrupt) as exc:
                bar.close()
                return self.ended if self.ended is not None else self.failed(exc)
        code = self.ended
        if code == 0:
            args.scenario = self.at(args.scenario)
            code = self.extension.after(args, sc, result, self.at(self.output))
            code = self.plot(sc, result) or code
        if self.stop.signum:  # a signal while the files were written: they are complete
            self.say(f"stopped by {signal_name(self.stop.signum)} after the run had ended "
                     f"(the files above are complete)")
            return 128 + self.stop.signum
        return code

    def failed(self, exc) -> int:
        """Report the failed or interrupted run ``exc``, keep its rows; the exit status."""
        self.say(str(exc) or "interrupted")
        self.keep_partial(getattr(exc, "partial", None))
        if isinstance(exc, cosim.SimulationError):
            return 1
        return 128 + getattr(exc, "signum", 2)

    def write_result(self, result) -> int:
        written, error = outputs.write_with_fallback(self.at(self.output),
                                                     results.csv_writer(result))
        if error is None:
            self.at(self.partial).unlink(missing_ok=True)  # a stale one of an earlier failed run
            default = "" if self.args.output is not None else \
                " (the default output; --output FILE to choose)"
            print(f"wrote {self.output} ({result.data.shape[0]} rows, "
                  f"{len(result.names) - 1} variables){default}")
            return 0
        self.say(outputs.unwritten(self.output, error, written,
                                   f"the result ({result.data.shape[0]} rows)"))
        return 1

    def keep_partial(self, kept) -> None:
        if kept is None or not kept.data.shape[0]:
            return
        written, error = outputs.write_with_fallback(self.at(self.partial),
                                                     results.csv_writer(kept))
        where = self.partial if error is None else written
        if where is None:
            self.say(f"cannot write the {kept.data.shape[0]} row(s) computed to {self.partial}: "
                     f"{error.strerror or error}")
            return
        note = "" if error is None else f" (cannot write {self.partial}: {error.strerror})"
        self.say(f"kept the {kept.data.shape[0]} row(s) up to t = {kept.data[-1, 0]:.6g} in "
                 f"{where}{note} (partial; {self.output} not written)")

    def plot(self, sc, result) -> int:
        args = self.args
        if not args.plot:
            return 0
        title = sc.description if len(sc.description) <= TITLE_CHARS else \
            sc.description[:TITLE_CHARS - 4] + " ..."

        def draw(path):
            self.extension.plot(sc, result, path, title)
        try:
            outputs.atomic_write(self.at(args.plot), draw, binary=None, suffix=args.plot.suffix)
        except (OSError, ValueError, RuntimeError) as exc:
            self.say(f"--plot: cannot write {args.plot}: {type(exc).__name__}: "
                     f"{getattr(exc, 'strerror', None) or exc} (the result is in "
                     f"{self.output})")
            return 1
        print(f"wrote {args.plot}")
        return 0

    def stopped_before(self) -> int:
        self.say(f"interrupted by {signal_name(self.stop.signum)} before the run: nothing "
                 f"written")
        return 128 + self.stop.signum

    def abandon(self, stop: signals.Stop) -> None:
        """Called by the signal watcher with the ``stop`` request when an FMU call in this
        process does not return: keep the rows so far and end the process by the signal,
        without freeing the FMUs (master.signals.end_by_signal)."""
        if self.ended is not None:  # the files are written: the FMUs were being freed
            self.say(f"interrupted by {signal_name(stop.signum)} after the run had ended: an "
                     f"FMU call in the master's process (fmi2Terminate or fmi2FreeInstance) "
                     f"did not return within {signals.GRACE:g} s, so the master stops without "
                     f"freeing the FMUs (the files above are complete)")
            signals.end_by_signal(stop.signum)
        rows = stop.rows() if stop.rows is not None else None
        t = f" at t = {rows.data[-1, 0]:.6g}" if rows is not None and rows.data.shape[0] else ""
        self.say(f"interrupted by {signal_name(stop.signum)}{t}: an FMU call in the master's "
                 f"process did not return within {signals.GRACE:g} s, so the master stops "
                 f"without freeing the FMUs (--isolate runs them in processes that can be "
                 f"stopped)")
        if self.partial is not None:
            self.keep_partial(rows)
        signals.end_by_signal(stop.signum)


def units_of(result, sc) -> Dict[str, str]:
    """The unit of every recorded column of ``result``, from the modelDescriptions of the
    scenario ``sc``'s FMUs ("" if none)."""
    units = {}
    for name in result.names[1:]:
        comp, _, var = name.partition(".")
        v = sc.components[comp].variables.get(var) if comp in sc.components else None
        unit = getattr(v, "unit", None) or getattr(getattr(v, "declaredType", None), "unit",
                                                   None)
        units[name] = unit or ""
    return units


SUMMARY_TIME = ("at t: the time of the result row (the communication point at which the "
                "master read the value)")


def peak(result, column: str) -> Tuple[float, float]:
    """(max |value|, time) of a recorded ``column`` of ``result``: the time of the result row
    the peak is in, the first such row if it repeats (the summary's convention,
    :data:`SUMMARY_TIME`)."""
    col = result.column(column)
    k = int(abs(col).argmax())
    return float(abs(col[k])), float(result.data[k, 0])


def print_summary(result, sc=None, units: Optional[Dict[str, str]] = None) -> None:
    """Max |value| of every recorded variable, its unit and when it occurred (:func:`peak`).

    result: the run's Result; sc: its scenario (for the units the FMUs declare; None: no
    units); units: {column: unit} to print instead (default: :func:`units_of`); a column
    without a unit shows "-"."""
    if units is None:
        units = units_of(result, sc) if sc is not None else {}
    print(f"# {SUMMARY_TIME}; unit \"-\": none declared")
    print(f"{'variable':<28} {'max |value|':>14} {'unit':<8} {'at t / s':>9}")
    for name in result.names[1:]:
        value, t = peak(result, name)
        print(f"{name:<28} {value:14.6g} {units.get(name) or '-':<8} {t:9.4g}")


def plot_result(result, path: Path, units: Dict[str, str], title: str = "") -> None:
    """Every recorded variable of ``result`` against time, one panel per component, each line
    labelled with its unit; written to ``path`` (the format from its extension).

    result: the Result; path: the image file; units: {column: unit} (:func:`units_of`);
    title: the figure title."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups: Dict[str, List[int]] = {}
    for i, name in enumerate(result.names[1:], start=1):
        groups.setdefault(name.partition(".")[0], []).append(i)
    fig, axes = plt.subplots(len(groups) or 1, 1, sharex=True, squeeze=False,
                             figsize=(8, 2.2 * max(1, len(groups))))
    t = result.data[:, 0]
    for ax, (comp, cols) in zip(axes[:, 0], groups.items()):
        for i in cols:
            name = result.names[i]
            unit = units.get(name, "")
            ax.plot(t, result.data[:, i], label=name.partition(".")[2] + (f" [{unit}]" if unit
                                                                             else ""))
        ax.set_ylabel(comp)
        ax.legend(fontsize="small", loc="upper right")
        ax.grid(True, alpha=0.3)
    axes[-1, 0].set_xlabel("t [s]")
    if title:
        fig.suptitle(title, fontsize="small")
    fig.tight_layout()
    fig.savefig(path, format=Path(path).suffix.lstrip(".").lower() or None)
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
