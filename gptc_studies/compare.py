"""Compare the proposed controller with the FAPTC and NATCC baselines on a scenario:

    gptc compare scenarios/sec41_case_a.json [--output-dir DIR]

The scenario is run once per controller: every component whose FMU is GPTController.fmu gets
FAPTCController.fmu or NATCCController.fmu from the same folder instead (the interface is the
same; parameters the baseline does not have are dropped and listed).  Writes DIR/metrics.csv,
DIR/metrics.md (per controller and channel, see :mod:`gptc_studies.metrics`) and DIR/overlay.png
(errors with the envelope, |error| on a log scale, u).  For a scenario with a late perturbation
(a plant ``kick_*`` or an unmatched pulse ``du_pulse_start``), the reconvergence time after it.

Three co-simulations: about 6 s for Sec. 4.1 (10 s, 3 FMUs) and 25 s for the aircraft (20 s, 8
FMU instances) on an idle core here.  On a terminal a progress bar shows the controller and the
simulated time; one line per controller (on stderr) says how its run went and how long it took.

Files: the three are checked before the runs (not the scenario or an FMU of the runs, in a
folder files can be created in) and written atomically; one that cannot be written (a full
disk) goes to a fallback file, named.  Exit status: 0 written; 1 a file not written where
asked; 2 invalid input (the scenario, one without a GPTController.fmu or without the baseline
FMUs next to it, the output folder; one line per problem, nothing run).
"""

from __future__ import annotations

import copy
import csv
import math
import sys
import time
from pathlib import Path
from typing import Dict, List


from master import cli, cosim, outputs, progress, scenario
from master.errors import ProblemsError
from gptc_studies.metrics import TrackingMetrics, perturbation_time, tracking_metrics

VARIANTS = {"GPT (proposed)": "GPTController.fmu", "FAPTC": "FAPTCController.fmu",
            "NATCC": "NATCCController.fmu"}
METRIC_VARS = ("delta1", "rho", "u", "u_cmd")
FILES = ("metrics.csv", "metrics.md", "overlay.png")


def controllers_of(data: dict) -> List[str]:
    """The components of the scenario dict ``data`` that run GPTController.fmu."""
    return [name for name, c in data["components"].items()
            if Path(c["fmu"]).name == VARIANTS["GPT (proposed)"]]


def variant(data: dict, fmu_name: str, base: Path) -> tuple[dict, Dict[str, List[str]]]:
    """The scenario dict ``data`` with the controllers' FMU swapped for ``fmu_name`` in the same
    folder (``base``: the folder relative paths start from), the parameters it lacks dropped
    and its metric variables recorded; and the parameters dropped per component."""
    new = copy.deepcopy(data)
    dropped = {}
    record = list(new.get("record", []))
    for name in controllers_of(data):
        comp = new["components"][name]
        comp["fmu"] = str(Path(comp["fmu"]).with_name(fmu_name))
        from fmpy import read_model_description

        fmu_path = (base / comp["fmu"]).resolve()
        if not fmu_path.is_file():
            raise scenario.ScenarioError([f"components.{name}.fmu: the baseline FMU "
                                          f"{fmu_path} does not exist"])
        md = read_model_description(str(fmu_path), validate=False)
        known = {v.name for v in md.modelVariables}
        params = comp.get("parameters", {})
        dropped[name] = sorted(set(params) - known)
        comp["parameters"] = {k: v for k, v in params.items() if k in known}
        record += [f"{name}.{v}" for v in METRIC_VARS if f"{name}.{v}" not in record]
    new["record"] = record
    return new, dropped


def variants(data: dict, base: Path, path: Path) -> Dict[str, tuple]:
    """{label: (scenario, dropped parameters)} of every controller of VARIANTS, all built (and
    so checked) before anything runs; ScenarioError when the scenario is invalid, has no
    GPTController.fmu or lacks a baseline FMU next to it.

    data: the scenario dict; base: the folder its relative paths start from; path: its file."""
    scenario.from_dict(data, base=base, path=path)  # every problem of the scenario, one per line
    if not controllers_of(data):
        raise scenario.ScenarioError([f"components: no component uses "
                                      f"{VARIANTS['GPT (proposed)']}"])
    out = {}
    for label, fmu in VARIANTS.items():
        vdata, dropped = variant(data, fmu, base)
        out[label] = (scenario.from_dict(vdata, base=base, path=path), dropped)
    return out


def inputs(path: Path, scenarios) -> List[tuple]:
    """(what, path) of every file the runs read: the scenario and the FMUs of each variant's
    scenario (master.outputs.problems).  path: the scenario file; scenarios: the variants'."""
    seen = {}
    for sc in scenarios:
        for what, file in outputs.inputs_of(path, sc):
            seen.setdefault(file, what)
    return [(what, file) for file, what in seen.items()]


def compare(path: Path, out_dir: Path) -> tuple[List[dict], List[Path], List[str]]:
    """Run the scenario at ``path`` once per controller of VARIANTS and write metrics.csv,
    metrics.md and overlay.png into ``out_dir``; returns the rows (one per controller and
    channel), the files written and one line per file not written where asked
    (master.outputs.write_all).  ProblemsError before any run: ScenarioError when the
    scenario is invalid (see :func:`variants`), else an output that cannot be written.

    path: the scenario file; out_dir: the output folder (both absolute: an FMU may change
    the current folder)."""
    data = scenario.read_json(path)  # ScenarioError for a missing or malformed file
    base = path.parent
    built = variants(data, base, path)
    outputs.check({f"--output-dir ({name})": out_dir / name for name in FILES},
                  inputs(path, [sc for sc, _ in built.values()]),
                  folders={"--output-dir": out_dir}, suffixes={"--output-dir (overlay.png)":
                                                               ".png"})
    names = controllers_of(data)
    t0 = perturbation_time(data)
    rows, runs = [], {}
    outer = progress.bar(len(VARIANTS), "compare", unit="controller", leave=False)
    for label, (sc, dropped) in built.items():
        outer.set_description(f"compare: {label}")
        failure = None
        started = time.perf_counter()
        try:
            with progress.simulation(sc, desc=label, leave=False) as report:
                result = cosim.simulate(sc, progress=report)
        except cosim.SimulationError as exc:
            failure, result = str(exc), None  # reported by its message, not plotted
        outer.update()
        progress.write(f"{label}: {'failed: ' + failure if failure else 'ran'} "
                       f"({time.perf_counter() - started:.1f} s)", file=sys.stderr)
        runs[label] = result
        for name in names:
            comp = sc.components[name]
            row = {"controller": label, "channel": name, "failure": failure or "",
                   "dropped_parameters": " ".join(dropped[name])}
            if result is not None:
                m = tracking_metrics(result, name, float(comp.start("T")),
                                     float(comp.start("rhoT")), t0)
                row.update(m.as_dict())
            rows.append(row)
    outer.close()
    from gptc_studies.plotting import plot_comparison

    files = tables(rows, out_dir)
    files[out_dir / "overlay.png"] = (lambda tmp: plot_comparison(
        runs, names, tmp, title=data.get("description", ""), units=plot_units(sc, names),
        T={name: float(sc.components[name].start("T")) for name in names}), None)
    return (rows, *outputs.write_all(files))


def plot_units(sc: scenario.Scenario, names: List[str]) -> Dict[str, tuple]:
    """{controller: (unit of Delta1, unit of u)} for the plot: degrees when the controller
    converts radians to degrees (unit_scale = 180/pi, the aircraft), else the dimensionless
    chain ("-" and 1/s^n).

    sc: the scenario; names: the controller components."""
    out = {}
    for name in names:
        comp = sc.components[name]
        n = int(comp.start("n"))
        per_s = "/s" if n == 1 else f"/s^{n}"
        degrees = abs(float(comp.start("unit_scale")) - 180.0 / math.pi) < 1e-9
        out[name] = ("deg", "deg" + per_s) if degrees else ("-", "1" + per_s)
    return out


FIELDS = ["controller", "channel"] + list(TrackingMetrics.__dataclass_fields__) + \
    ["failure", "dropped_parameters"]


def _fmt(v) -> str:
    if v is None or v == "":
        return "-"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else f"{v:.4g}"
    return str(v)


def markdown(rows: List[dict]) -> str:
    """metrics.md: the table of the ``rows`` :func:`compare` made, the failures as notes below
    it."""
    cols = [c for c in FIELDS if c not in ("failure", "dropped_parameters")]
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    lines += ["| " + " | ".join(_fmt(r.get(c)) for c in cols) + " |" for r in rows]
    notes = [f"- {r['controller']} / {r['channel']}: {r['failure']}" for r in rows if r["failure"]]
    return "\n".join(lines + ([""] + notes if notes else [])) + "\n"


def tables(rows: List[dict], out_dir: Path) -> dict:
    """{path: (write, binary)} of metrics.csv and metrics.md in ``out_dir``, for
    master.outputs.write_all.  rows: those :func:`compare` made."""
    def write_csv(f):
        w = csv.DictWriter(f, fieldnames=FIELDS)
        w.writeheader()
        for r in rows:
            w.writerow({k: r.get(k, "") for k in FIELDS})
    return {out_dir / "metrics.csv": (write_csv, False),
            out_dir / "metrics.md": (lambda f: f.write(markdown(rows)), False)}


def add_arguments(parser) -> None:
    """The command line's arguments (see the module docstring), added to ``parser``."""
    parser.add_argument("scenario", type=Path,
                        help="scenario JSON file with at least one GPTController.fmu component")
    parser.add_argument("--output-dir", type=Path, metavar="DIR",
                        help="folder for metrics.csv, metrics.md and overlay.png (default: "
                             "out/compare/<scenario stem>, relative to the current folder)")


def execute(args) -> int:
    """Command line: see the module docstring.  args: the parsed arguments."""
    out = outputs.absolute(args.output_dir or Path("out") / "compare" / args.scenario.stem)
    try:
        rows, written, failed = compare(outputs.absolute(args.scenario), out)
    except ProblemsError as exc:
        return cli.fail(exc.problems, args.scenario)
    print(markdown(rows), end="")
    return cli.wrote(written, failed, args.scenario)


def main(argv=None) -> int:
    """Command line: see the module docstring.  argv: the arguments (default:
    sys.argv[1:]).  Returns the exit status."""
    return cli.command_main(sys.modules[__name__], argv)

