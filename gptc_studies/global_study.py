"""The "global" claim of Remarks 5-6 (errors arising later inside the envelope reconverge
within T) under late perturbations:

    gptc global [SCENARIO] [--t0 5] [--output-dir out/global]
    gptc global --domain [--workers 2] [--output-dir out/domain] [--docs]
    gptc global --domain --report-only out/domain/rows.json [--docs]

Comparison (default).  After the first convergence, at t0 > T, the plant of SCENARIO (a Sec. 4.1
chain scenario, default scenarios/sec41_case_a.json) is perturbed by a state kick in x1, x2 or
x3, or by an unmatched disturbance pulse in x1' (0.1 s long) that the observer, which sees only
x3', cannot cancel.  Every perturbation is run through the FMUs with each controller (the
proposed one, FAPTC, NATCC) at the scenario's step and eps; the table gives the reconvergence
time (until |Delta1| stays below 1e-6 to the end, t0 + T + 1 s) or why there was none, and
whether it is within T.  Writes OUT/global.md and OUT/global.csv and prints the table.

Domain (--domain).  Where the claim holds for the proposed controller, measured (see
gptc_studies/domain): the Sec. 4.1 chain and the Sec. 4.2 aircraft, late perturbations of growing size
(chain: x1, x2, x3 kicks, an unmatched pulse in x1', a matched pulse in x3'; aircraft: alpha and
pitch-rate kicks, a pitch moment pulse), over h in {1e-3, 1e-4, 1e-5} s, eps in {1e-6, 1e-4,
1e-3, 1e-2}, both kick timings (at the start of the plant step, as the plant FMUs do, or just
before a sample), plus the continuous-time loop (scipy, ideal observer) as h -> 0.  About 1100
runs of the monolithic reference (bit-identical to the co-simulation) on a local Dask cluster
(gptc_studies.sweep), each continued from a state saved just before t0 = 5 s; a few hours of CPU.
Writes OUT/rows.json (every run), OUT/table.md (a table per plant and the (h, eps) trade-off,
printed), OUT/global_domain.json (the boundaries) and OUT/global_domain.png (the heat map);
--docs also copies the last two to docs/ and writes the tables into docs/global-domain.md
between its markers <!-- report:global_domain --> and <!-- /report:global_domain --> (gptc
report's section "global_domain", rendered from docs/global_domain.json).

Files: every file either writes (with --docs, the two copies and the page too) is checked
before anything runs (not an input: the scenario, an FMU, the FMUs the study copies, the
--report-only rows; in a folder files can be created in) and written atomically; one that
cannot be written (a full disk) goes to a fallback file, named.  The comparison's scenario must
be the chain loop (a GPTController.fmu component "controller", a "plant") and t0 later than
its T; every run's scenario is built (and so checked) before the first run; --report-only
rows are checked row by row (each problem names the row and the field).

Exit status: 0 done, 1 some run of the domain study failed (not: a perturbation that did not
reconverge, which is a result) or a file was not written where asked, 2 invalid input (one
line per problem, nothing run).
"""

from __future__ import annotations

import copy
import csv
import math
import sys
from pathlib import Path
from typing import List

from master import cli, cosim, outputs, scenario
from master.errors import ProblemsError, UsageError
from gptc_studies import compare
from gptc_studies.compare import VARIANTS
from gptc_studies.metrics import tracking_metrics

ROOT = Path(__file__).resolve().parent.parent
PERTURBATIONS = (
    [("kick x1", {"kick_x1": a}) for a in (0.01, 0.05, 0.09)]
    + [("kick x2", {"kick_x2": a}) for a in (0.1, 0.5, 2.0)]
    + [("kick x3", {"kick_x3": a}) for a in (1.0, 10.0, 50.0)]
    + [("unmatched pulse in x1'", {"du_eq": 1, "du_pulse_amp": a, "du_pulse_width": 0.1})
       for a in (0.1, 0.5, 2.0)]
)
FIELDS = ["perturbation", "size", "controller", "reconvergence", "within_T", "note"]


FILES = ("global.csv", "global.md")


def runs(path: Path, t0: float) -> list:
    """(perturbation, size, controller label, scenario) of every run of the comparison, built
    (and so checked) before any run; ScenarioError when the scenario is not the chain loop
    (a GPTController.fmu component "controller", a "plant"), t0 is not after its T, or a
    run's scenario is invalid.

    path: the chain scenario (absolute); t0: the perturbation time (s)."""
    base_data = scenario.read_json(path)
    sc = scenario.from_dict(base_data, base=path.parent, path=path)
    problems = [f"components: no component {name!r} (gptc global perturbs the Sec. 4.1 chain "
                f"loop: its GPTController.fmu 'controller' and its 'plant')"
                for name in ("controller", "plant") if name not in sc.components]
    if not problems and "controller" not in compare.controllers_of(base_data):
        problems.append(f"components.controller.fmu: expected {VARIANTS['GPT (proposed)']} "
                        f"(the controller the baselines replace), got "
                        f"{sc.components['controller'].fmu.name}")
    if problems:
        raise scenario.ScenarioError(problems)
    T = float(sc.components["controller"].start("T"))
    if not (math.isfinite(t0) and t0 > T):
        raise scenario.ScenarioError([f"--t0: expected a time after the first convergence, "
                                      f"t0 > T = {T:g} s, got {t0:g}"])
    out = []
    for kind, params in PERTURBATIONS:
        data = copy.deepcopy(base_data)
        p = data["components"]["plant"].setdefault("parameters", {})
        p.update(params)
        p["kick_time"] = t0
        p["du_pulse_start"] = t0
        data["experiment"]["stop"] = t0 + T + 1.0
        size = next(v for k, v in params.items() if k.startswith(("kick_x", "du_pulse_amp")))
        for label, (vsc, _) in compare.variants(data, path.parent, path).items():
            out.append((kind, size, label, vsc))
    return out


def study(path: Path, t0: float, out: Path) -> tuple[list, List[Path], List[str]]:
    """Run every perturbation of PERTURBATIONS with each controller through the FMUs and write
    OUT/global.csv and OUT/global.md (checked before the runs, written atomically); returns
    the rows, the files written and one line per file not written where asked.
    ProblemsError before any run (see :func:`runs`, master.outputs.check).

    path: the chain scenario; t0: the perturbation time (s, > T); out: output folder (both
    absolute: an FMU may change the current folder)."""
    from master.progress import bar

    planned = runs(path, t0)
    outputs.check({f"--output-dir ({name})": out / name for name in FILES},
                  compare.inputs(path, [sc for *_, sc in planned]),
                  folders={"--output-dir": out})
    rows = []
    with bar(len(planned), "late perturbations") as progress:
        for kind, size, label, sc in planned:
            T = float(sc.components["controller"].start("T"))
            rhoT = float(sc.components["controller"].start("rhoT"))
            row = {"perturbation": kind, "size": size, "controller": label}
            try:
                r = cosim.simulate(sc)
            except cosim.SimulationError as exc:
                row.update(reconvergence="", within_T="no", note=str(exc).split(": ", 1)[-1])
            else:
                m = tracking_metrics(r, "controller", T, rhoT, t0)
                t = r.column("time")
                peak = float(abs(r.column("controller.delta1")[t > t0]).max())
                row.update(reconvergence="" if m.reconvergence is None
                           else f"{m.reconvergence:.3f}",
                           within_T="yes" if m.reconvergence is not None
                           and m.reconvergence <= T else "no",
                           note=f"peak |Delta1| after t0 = {peak:.3g}")
            rows.append(row)
            progress.update(1)

    def write_csv(f):
        w = csv.DictWriter(f, fieldnames=FIELDS)
        w.writeheader()
        w.writerows(rows)
    return (rows, *outputs.write_all({out / FILES[0]: (write_csv, False),
                                      out / FILES[1]: (lambda f: f.write(markdown(rows)),
                                                       False)}))


def markdown(rows: list) -> str:
    """The comparison rows as one Markdown table."""
    lines = ["| " + " | ".join(FIELDS) + " |", "|" + "---|" * len(FIELDS)]
    lines += ["| " + " | ".join(str(r[k]) or "-" for k in FIELDS) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def domain(args) -> int:
    """The --domain study (or its report from --report-only rows); prints the tables.  args:
    the parsed command line; returns the exit status (1 when a run failed or a file was not
    written where asked, 2 invalid input)."""
    from gptc_studies import markers
    from gptc_studies.domain import tables as domain_tables
    from gptc_studies.domain import study as domain_study

    out = outputs.absolute(args.output_dir or Path("out") / "domain")
    rows_file = outputs.absolute(args.report_only)
    docs = {"--docs (global_domain.json)": ROOT / "docs" / "global_domain.json",
            "--docs (global_domain.png)": ROOT / "docs" / "global_domain.png"}
    try:
        if rows_file is not None:
            rows, meta = domain_study.load_rows(rows_file, f"--report-only: {args.report_only}")
        if args.docs:
            docs["--docs (page)"] = markers.page_of("global_domain")
        files = {**domain_study.files(out, run=rows_file is None), **(docs if args.docs else {})}
        inputs = [(f"the FMU {fmu.name} the study copies", fmu)
                  for fmu in domain_study.source_fmus()]
        outputs.check(files, inputs + ([("the rows (--report-only)", rows_file)]
                                       if rows_file is not None else []),
                      folders={"--output-dir": out},
                      suffixes={label: ".png" for label in files if label.endswith(".png)")})
    except ProblemsError as exc:
        return cli.fail(exc.problems)
    except KeyError as exc:  # the page's markers
        return cli.fail([f"--docs: {exc.args[0]}"])
    failed = []
    if rows_file is None:
        rows, meta, failed = domain_study.run_study(out, workers=args.workers)
    broken = [r for r in rows if r.get("status") != "ok"]
    for r in broken[:10]:
        first = (str(r.get("error") or "no message").splitlines() or [""])[0]
        print(f"error: {r['task']} {r['plant']} h={r['h']} eps={r['eps']} "
              f"{r.get('kind', '')} {r.get('size', '')}: {first}", file=sys.stderr)
    data, paths, not_written = domain_study.write_report(rows, out)
    failed += not_written
    print(domain_tables.docs_markdown(data=data))
    if meta:
        print(f"\n{meta.get('prefixes')} prefixes + {meta.get('runs')} runs, wall "
              f"{meta.get('wall_time_s', 0):.0f} s, CPU {meta.get('cpu_time_s', 0):.0f} s, "
              f"{meta.get('workers')} worker(s)")
    if args.docs:  # copies of the two files just written
        written, lost = outputs.write_all({
            docs[f"--docs ({path.name})"]: (lambda f, path=path: f.write(path.read_bytes()), True)
            for path in (paths["json"], paths["heatmap"])})
        failed += lost
        if written:
            print("wrote " + ", ".join(str(p) for p in written))
        pages, lost = markers.write({"global_domain": domain_tables.docs_markdown(data=data)})
        failed += lost
        print(f"wrote the tables into {pages['global_domain']}")
    cli.fail(failed, code=1)
    return 1 if broken or failed else 0


def add_arguments(parser) -> None:
    """The command line's arguments (see the module docstring), added to ``parser``."""
    parser.add_argument("scenario", type=Path, nargs="?",
                        default=ROOT / "scenarios" / "sec41_case_a.json",
                        help="chain scenario of the comparison (default: "
                        "scenarios/sec41_case_a.json)")
    parser.add_argument("--t0", type=float, default=5.0,
                        help="time of the perturbation in the comparison, s (default: 5)")
    parser.add_argument("--output-dir", type=Path, default=None, metavar="DIR",
                        help="output folder (default: out/global, with --domain out/domain)")
    parser.add_argument("--domain", action="store_true",
                        help="run the domain study instead of the comparison (default: off)")
    parser.add_argument("--workers", type=int, default=2,
                        help="--domain: Dask worker processes of the local cluster, 0 = run in "
                        "this process (default: 2)")
    parser.add_argument("--report-only", type=Path, metavar="ROWS",
                        help="--domain: write the report from the rows.json of an earlier run "
                        "instead of running (default: run)")
    parser.add_argument("--docs", action="store_true",
                        help="--domain: copy global_domain.json and global_domain.png to docs/ "
                        "and write the tables into docs/global-domain.md (default: off)")


def execute(args) -> int:
    """Command line: see the module docstring.  args: the parsed arguments.
    Returns the exit status."""
    if args.workers < 0:
        raise UsageError(f"--workers: expected 0 or more, got {args.workers}")
    if not args.domain and (args.report_only or args.docs):
        raise UsageError("--report-only and --docs go with --domain")
    if args.domain:
        return domain(args)
    out = outputs.absolute(args.output_dir or Path("out") / "global")
    try:
        rows, written, failed = study(outputs.absolute(args.scenario), args.t0, out)
    except ProblemsError as exc:
        return cli.fail(exc.problems, args.scenario)
    print(markdown(rows), end="")
    return cli.wrote(written, failed, args.scenario)


def main(argv=None) -> int:
    """Command line: see the module docstring.  argv: the arguments (default:
    sys.argv[1:]).  Returns the exit status."""
    return cli.command_main(sys.modules[__name__], argv)

