"""Command line of the guarantee report (``python master/guarantee.py``) and the call behind
``python master/run.py SCENARIO --guarantee``."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from master import scenario

from . import domain
from .analysis import APPLIES_VIOLATED, DEFAULT_TOL, GuaranteeReport, analyse, needed_columns
from .limits import LimitsError
from .render import figure, markdown, to_json


def write_outputs(rep: GuaranteeReport, out: Path, stem: str = "guarantee") -> list:
    """Write OUT/<stem>.md, .json and .png; returns the paths.

    Parameters: rep, the report; out, the folder; stem, the file names' stem."""
    out.mkdir(parents=True, exist_ok=True)
    md, js, png = out / f"{stem}.md", out / f"{stem}.json", out / f"{stem}.png"
    md.write_text(markdown(rep))
    js.write_text(to_json(rep) + "\n")
    figure(rep, png)
    return [md, js, png]


def report_after_run(path: Path, result, output: Path) -> GuaranteeReport:
    """``run.py --guarantee``: the report of the run just made, printed and written next to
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


def main(argv=None) -> int:
    """``python master/guarantee.py SCENARIO [--limits L] [--tol TOL] [--domain FILE]
    [--out-dir DIR] [--readme]``.  Exit 0 report written, 1 some channel "applies and is
    violated" (a bug), 2 invalid input (scenario, --limits, --tol; one line per problem)."""
    parser = argparse.ArgumentParser(
        description="The predefined-time guarantee of a run: theory against the run, the "
                    "conditions, a verdict per channel.")
    parser.add_argument("scenario", type=Path, nargs="?", help="scenario JSON, .ssp or .ssd")
    parser.add_argument("--limits", help="actuator limits NAME=VALUE[,...] (e.g. delta=20deg,"
                        "delta_rate=300deg/s,wx=60deg/s,u:ctl_bank=5000), added to the "
                        "scenario's delta_max / delta_rate_max")
    parser.add_argument("--tol", type=float, default=DEFAULT_TOL,
                        help="settling tolerance on |Delta1| (chain units) and on beta "
                        "|e_tilde| (default %(default)g)")
    parser.add_argument("--domain", type=Path, default=domain.DEFAULT_PATH,
                        help="global-claim domain study (default docs/global_domain.json)")
    parser.add_argument("--out-dir", type=Path, help="default out/guarantee/<scenario stem>")
    parser.add_argument("--readme", action="store_true",
                        help="print the README section (Sec. 4.1 (a), (b), Sec. 4.2 and the "
                        "verdict cases) instead of one report")
    args = parser.parse_args(argv)
    if args.readme:
        from .readme import readme_section

        print(readme_section(domain_path=args.domain), end="")
        return 0
    if args.scenario is None:
        parser.error("the scenario is required (or --readme)")
    if not (math.isfinite(args.tol) and args.tol > 0):
        print(f"error: --tol: expected a finite number > 0, got {args.tol:g}", file=sys.stderr)
        return 2
    try:
        rep = analyse(args.scenario, args.limits, args.tol, args.domain)
    except scenario.ScenarioError as exc:
        for line in exc.problems:
            print(f"error: {args.scenario}: {line}", file=sys.stderr)
        return 2
    except LimitsError as exc:
        for line in exc.problems:
            print(f"error: {args.scenario}: {line}", file=sys.stderr)
        return 2
    out = args.out_dir or Path("out") / "guarantee" / args.scenario.stem
    print(markdown(rep, heading=f"guarantee report: {args.scenario}"), end="")
    paths = write_outputs(rep, out)
    print("wrote " + ", ".join(str(p) for p in paths))
    return 1 if any(c.verdict == APPLIES_VIOLATED for c in rep.channels) else 0
