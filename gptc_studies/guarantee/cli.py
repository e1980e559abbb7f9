"""The predefined-time guarantee report of a run (beyond the paper):

    gptc guarantee SCENARIO [--limits NAME=VALUE,...] [--tol 1e-6]
                               [--domain docs/global_domain.json] [--output-dir DIR]
    gptc guarantee --docs          # the tables of docs/guarantee.md (Sec. 4.1 (a), (b), 4.2)

For every controller and observer channel: the Lemma 1 time t_s(V0), 2T/pi and T (T1) against
the achieved settling, the envelope margin, the peaks of u and of every actuator against the
limits, the conditions of the guarantee checked on the run (initial error, sampling near zero
and near the envelope, regularisation width, saturation, observer speed, late perturbations
against the domain study, which is "not assessed" for another loop than the one it measured),
each line naming its channel or actuator, unit and source, and a verdict stating the conditions
it was established under.  Writes DIR/guarantee.md, .json, .png (default
out/guarantee/<scenario stem>).  The library is the package gptc_studies/guarantee/.

Exit status: 0 the report written; 1 some channel "applies and is violated" (a bug) or "not
assessed" (the run gave no samples); 2 invalid input (scenario, --limits, --tol; one line per
problem).  Also the call behind ``gptc run SCENARIO --guarantee``.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

from master import cli, outputs, scenario
from master.errors import UsageError

from . import domain
from .analysis import APPLIES_VIOLATED, DEFAULT_TOL, NOT_ASSESSED, GuaranteeReport
from .runner import analyse, needed_columns
from .limits import LimitsError
from .render import figure, markdown, to_json


def write_outputs(rep: GuaranteeReport, out: Path, stem: str = "guarantee") -> list:
    """Write OUT/<stem>.md, .json and .png, each atomically (master/outputs.py); returns the
    paths.

    Parameters: rep, the report; out, the folder; stem, the file names' stem."""
    md, js, png = out / f"{stem}.md", out / f"{stem}.json", out / f"{stem}.png"
    outputs.atomic_write(md, lambda f: f.write(markdown(rep)))
    outputs.atomic_write(js, lambda f: f.write(to_json(rep) + "\n"))
    outputs.atomic_write(png, lambda tmp: figure(rep, tmp), binary=None, suffix=".png")
    return [md, js, png]


def report_after_run(path: Path, result, output: Path) -> GuaranteeReport:
    """``gptc run --guarantee``: the report of the run just made, printed and written next to
    the result CSV (<output stem>.guarantee.md/.json/.png).  The run is used as it is when it
    recorded what the report needs, else the scenario is run again with those variables.

    Parameters: path, the scenario file; result, run.py's result; output, its result CSV."""
    needed = needed_columns(path)
    use = result if all(n in result.names for n in needed) else None
    if use is None:
        print("guarantee: running the scenario again, recording what the report needs",
              file=sys.stderr)
    rep = analyse(path, result=use)
    print(markdown(rep, heading=f"guarantee report: {path}"), end="")
    paths = write_outputs(rep, output.parent, f"{output.stem}.guarantee")
    print("wrote " + ", ".join(str(p) for p in paths))
    return rep


def add_arguments(parser) -> None:
    """The command line's arguments (see the module docstring), added to ``parser``."""
    parser.add_argument("scenario", type=Path, nargs="?",
                        help="scenario JSON, .ssp or .ssd (default: none; required unless "
                             "--docs)")
    parser.add_argument("--limits", help="actuator limits NAME=VALUE[,...] (e.g. delta=20deg,"
                        "delta_rate=300deg/s,wx=60deg/s,u:ctl_bank=5000), added to the "
                        "scenario's delta_max / delta_rate_max (default: those alone)")
    parser.add_argument("--tol", type=float, default=DEFAULT_TOL,
                        help="settling tolerance on |Delta1| (chain units) and on beta "
                        "|e_tilde| (default %(default)g)")
    parser.add_argument("--domain", type=Path, default=domain.DEFAULT_PATH,
                        help="global-claim domain study (default docs/global_domain.json)")
    parser.add_argument("--output-dir", type=Path, metavar="DIR",
                        help="output folder (default out/guarantee/<scenario stem>)")
    parser.add_argument("--docs", action="store_true",
                        help="write the tables of docs/guarantee.md (Sec. 4.1 (a), (b), Sec. 4.2 "
                        "and the verdict cases) between its report:guarantee markers instead "
                        "of one report (default: off)")


def execute(args) -> int:
    """``gptc guarantee SCENARIO [--limits L] [--tol TOL] [--domain FILE]
    [--output-dir DIR] [--docs]``.  Exit 0 report written, 1 some channel "applies and is
    violated" (a bug), 2 invalid input (scenario, --limits, --tol; one line per problem).
    args: the parsed arguments."""
    if args.docs:
        from gptc_studies import markers

        from .paper_runs import docs_section

        pages = markers.write({"guarantee": docs_section(domain_path=args.domain)})
        print(f"wrote the tables into {pages['guarantee']}")
        return 0
    if args.scenario is None:
        raise UsageError("the scenario is required (or --docs)")
    if not (math.isfinite(args.tol) and args.tol > 0):
        print(f"error: --tol: expected a finite number > 0, got {args.tol:g}", file=sys.stderr)
        return 2
    try:
        rep = analyse(args.scenario, args.limits, args.tol, args.domain)
    except (scenario.ScenarioError, LimitsError) as exc:
        for line in exc.problems:
            print(f"error: {args.scenario}: {line}", file=sys.stderr)
        return 2
    out = args.output_dir or Path("out") / "guarantee" / args.scenario.stem
    print(markdown(rep, heading=f"guarantee report: {args.scenario}"), end="")
    paths = write_outputs(rep, out)
    print("wrote " + ", ".join(str(p) for p in paths))
    return 1 if any(c.verdict in (APPLIES_VIOLATED, NOT_ASSESSED) for c in rep.channels) else 0


def main(argv=None) -> int:
    """Command line: see the module docstring.  argv: the arguments (default:
    sys.argv[1:]).  Returns the exit status."""
    return cli.command_main(sys.modules[__name__], argv)


