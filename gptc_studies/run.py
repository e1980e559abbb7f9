"""Run a co-simulation of the paper's blocks:  ``gptc run SCENARIO [--output FILE.csv] [--plot FILE.png] [--guarantee]``

The generic master's run (master/run.py: its options, files, exit statuses and summary, all as
described there) with the paper's additions:

- --plot draws the closed loop: for the chain (Sec. 4.1), the tracking error Delta1 with the
  performance function rho(t) of Eq. (16), the disturbance and its estimate, the control u; for
  the aircraft (Sec. 4.2), the three attitude angles against their commands, the errors with the
  envelope, the rudder deflections (an aircraft without its controllers ctl_alpha, ctl_beta,
  ctl_bank: master/run.py's plot of every recorded variable);
- --guarantee: after the run, the guarantee report (gptc guarantee), also written as
  <output stem>.guarantee.md/.json/.png next to the result (checked before the run with the
  other files; a scenario without a GPTController.fmu or PTObserver.fmu component is refused,
  exit 2: the report would have no channel; a report file that cannot be written gives exit 1).
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Dict, List

from master import cli
from master import run as master_run

AIRCRAFT_CONTROLLERS = ("ctl_alpha", "ctl_beta", "ctl_bank")

PARENTS = master_run.PARENTS


def envelope_of(sc, name: str = "controller"):
    """The performance function rho(t) (Eq. (16)) of the named controller component, if it has
    the parameters rho0, rhoT, T; else None.

    sc: the scenario; name: the controller component (default "controller")."""
    from gptc.performance import PerformanceFunction

    comp = sc.components.get(name)
    if comp is None or not {"rho0", "rhoT", "T"} <= set(comp.variables):
        return None
    return PerformanceFunction(*(float(comp.start(n)) for n in ("rho0", "rhoT", "T")))


class PaperRun(master_run.Extension):
    """The paper's additions to a run (module docstring)."""

    def files(self, args, output: Path) -> Dict[str, Path]:
        """The guarantee report's files with --guarantee.  args: the parsed arguments; output:
        the result file."""
        if not args.guarantee:
            return {}
        from gptc_studies.guarantee.cli import report_files

        return {f"--guarantee ({path.suffix[1:]})": path
                for path in report_files(output.parent, f"{output.stem}.guarantee")}

    def problems(self, args, sc) -> List[str]:
        """With --guarantee, a scenario without a channel to report on.  args: the parsed
        arguments; sc: the scenario."""
        if not args.guarantee:
            return []
        from gptc_studies.guarantee.runner import channel_problems

        return [f"--guarantee: {line}" for line in channel_problems(sc)]

    def after(self, args, sc, result, output: Path) -> int:
        """With --guarantee, the report of this run; returns 1 when a report file could not be
        written.  args: the parsed arguments; sc: the scenario; result: the run's Result;
        output: the result file."""
        if not args.guarantee:
            return 0
        from gptc_studies.guarantee.cli import report_after_run

        return report_after_run(args.scenario, result, output)

    def units(self, sc, result) -> Dict[str, str]:
        """The declared units and those of the chain quantities, derived from n and the
        connections (gptc_studies/units.py).  sc: the scenario; result: the Result."""
        from gptc_studies import units

        return units.units(sc, result)

    def plot(self, sc, result, path: Path, title: str) -> None:
        """The loop plot of the chain or the aircraft (module docstring).  sc: the scenario;
        result: the Result; path: the image file; title: the plot title."""
        from gptc_studies import plotting

        if "plant.alpha" not in result.names:
            comp = sc.components.get("controller")
            n = int(comp.start("n")) if comp is not None and "n" in comp.variables else 3
            plotting.plot_chain_loop(result, path, envelope_of(sc), title=title, n=n)
        elif set(AIRCRAFT_CONTROLLERS) <= set(sc.components):
            commands = {ch: float(sc.components[f"ctl_{ch}"].start("x1d"))
                        for ch in ("alpha", "beta", "bank")}
            plotting.plot_aircraft_loop(result, path, envelope_of(sc, "ctl_alpha"), commands,
                                        title=title)
        else:  # an aircraft without its controllers: no commands to draw against
            super().plot(sc, result, path, title)


def add_arguments(parser) -> None:
    """The command line's arguments (master/run.py's and --guarantee), added to ``parser``."""
    master_run.add_arguments(parser)
    parser.add_argument("--guarantee", action="store_true",
                        help="after the run, the guarantee report (gptc guarantee), also "
                             "written as <output stem>.guarantee.md/.json/.png (default: off)")


def execute(args) -> int:
    """Run the command (module docstring); returns the exit status.  args: the parsed
    arguments."""
    return master_run.execute(args, PaperRun())


def main(argv=None) -> int:
    """Command line: see the module docstring.  argv: the arguments (default: sys.argv[1:]).
    Returns the exit status."""
    return cli.command_main(sys.modules[__name__], argv)
