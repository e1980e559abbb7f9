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
out/guarantee/<scenario stem>), checked before the run (not the scenario, an FMU or the
--domain file, in a folder files can be created in) and each written atomically; one that
cannot be written (a full disk) goes to a fallback file, named.  --domain names a file that
must be a usable study (without it, a missing docs/global_domain.json makes that condition
"no domain study available").  The library is the package gptc_studies/guarantee/.

Exit status: 0 the report written; 1 some channel "applies and is violated" (a bug), "not
assessed" (the run gave no samples, or it ended before the time its outcome is judged at:
T, T1, t0 + T), each said on stderr, or a report file not written where asked; 2 invalid input
(scenario, a scenario without a controller or observer channel, --limits, --tol, --domain,
the output folder; one line per problem, nothing run).  Also the call behind
``gptc run SCENARIO --guarantee``.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import List, Tuple

from master import cli, outputs
from master.errors import ProblemsError, UsageError

from . import domain
from .analysis import DEFAULT_TOL, UNSETTLED, GuaranteeReport, checked_inputs
from .runner import analyse, load_data, needed_columns, prepare
from .render import figure, markdown, to_json


def report_files(out: Path, stem: str = "guarantee") -> List[Path]:
    """The report's files: OUT/<stem>.md, .json and .png.  Parameters: out, the folder; stem,
    the file names' stem."""
    return [out / f"{stem}.{ext}" for ext in ("md", "json", "png")]


def write_outputs(rep: GuaranteeReport, out: Path, stem: str = "guarantee"
                  ) -> Tuple[List[Path], List[str]]:
    """Write :func:`report_files`, each atomically, a fallback file for one that cannot be
    written; returns the files written and one line per other (master.outputs.write_all).

    Parameters: rep, the report; out, the folder; stem, the file names' stem."""
    md, js, png = report_files(out, stem)
    return outputs.write_all({
        md: (lambda f: f.write(markdown(rep)), False),
        js: (lambda f: f.write(to_json(rep) + "\n"), False),
        png: (lambda tmp: figure(rep, tmp), None)})


def report_after_run(path: Path, result, output: Path) -> int:
    """``gptc run --guarantee``: the report of the run just made, printed and written next to
    the result CSV (<output stem>.guarantee.md/.json/.png); returns 1 when a file could not be
    written where asked, else 0.  The run is used as it is when it recorded what the report
    needs, else the scenario is run again with those variables.

    Parameters: path, the scenario file; result, run.py's result; output, its result CSV."""
    needed = needed_columns(path)
    use = result if all(n in result.names for n in needed) else None
    if use is None:
        print("guarantee: running the scenario again, recording what the report needs",
              file=sys.stderr)
    rep = analyse(path, result=use)
    print(markdown(rep, heading=f"guarantee report: {path}"), end="")
    return cli.wrote(*write_outputs(rep, output.parent, f"{output.stem}.guarantee"), path)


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
    parser.add_argument("--domain", type=Path, metavar="FILE",
                        help="global-claim domain study, which must be usable (default "
                             "docs/global_domain.json, if present)")
    parser.add_argument("--output-dir", type=Path, metavar="DIR",
                        help="output folder (default out/guarantee/<scenario stem>)")
    parser.add_argument("--docs", action="store_true",
                        help="write the tables of docs/guarantee.md (Sec. 4.1 (a), (b), Sec. 4.2 "
                        "and the verdict cases) between its report:guarantee markers instead "
                        "of one report (default: off)")


def _domain(args) -> Path:
    """The domain study: --domain (absolute; ProblemsError unless usable) or the default."""
    if args.domain is None:
        return domain.DEFAULT_PATH
    problem = domain.problem(args.domain)
    if problem:
        raise ProblemsError([f"--domain: {problem}"])
    return outputs.absolute(args.domain)


def execute(args) -> int:
    """``gptc guarantee SCENARIO [--limits L] [--tol TOL] [--domain FILE]
    [--output-dir DIR] [--docs]``; the exit status of the module docstring.  args: the parsed
    arguments."""
    if args.docs:
        return _docs(args)
    if args.scenario is None:
        raise UsageError("the scenario is required (or --docs)")
    if not (math.isfinite(args.tol) and args.tol > 0):
        return cli.fail([f"--tol: expected a finite number > 0, got {args.tol:g}"])
    path = outputs.absolute(args.scenario)
    out = outputs.absolute(args.output_dir or Path("out") / "guarantee" / args.scenario.stem)
    try:
        domain_path = _domain(args)
        data, base = load_data(path)
        prepared = prepare(data, base, path)
        checked_inputs(data, prepared, args.limits, args.tol)
        outputs.check({f"--output-dir ({p.name})": p for p in report_files(out)},
                      outputs.inputs_of(path, prepared[0])
                      + [("the domain study (--domain)", domain_path)],
                      folders={"--output-dir": out}, suffixes={"--output-dir (guarantee.png)":
                                                               ".png"})
    except ProblemsError as exc:
        return cli.fail(exc.problems, args.scenario)
    rep = analyse(path, args.limits, args.tol, domain_path, data=data, base=base,
                  prepared=prepared)
    print(markdown(rep, heading=f"guarantee report: {args.scenario}"), end="")
    code = cli.wrote(*write_outputs(rep, out), args.scenario)
    unsettled = [f"{c.name}: {c.verdict}: {c.because}" for c in rep.channels
                 if c.verdict in UNSETTLED]
    return cli.fail(unsettled, args.scenario, code=1) if unsettled else code


def _docs(args) -> int:
    """--docs: the tables of docs/guarantee.md, checked (the page writable) before the runs."""
    from gptc_studies import markers

    from .paper_runs import docs_section

    try:
        domain_path = _domain(args)
        page = markers.page_of("guarantee")
        outputs.check({"--docs": page}, [("the domain study (--domain)", domain_path)])
    except ProblemsError as exc:
        return cli.fail(exc.problems)
    except KeyError as exc:
        return cli.fail([f"--docs: {exc.args[0]}"])
    pages, failed = markers.write({"guarantee": docs_section(domain_path=domain_path)})
    print(f"wrote the tables into {pages['guarantee']}")
    return cli.fail(failed, code=1) if failed else 0


def main(argv=None) -> int:
    """Command line: see the module docstring.  argv: the arguments (default:
    sys.argv[1:]).  Returns the exit status."""
    return cli.command_main(sys.modules[__name__], argv)


