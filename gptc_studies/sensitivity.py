"""Sensitivity of the achieved settling time to the predefined time T (Sec. 4.1 loop):

    gptc sensitivity [scenarios/sec41_case_a.json] [--output-dir out/sensitivity]

For T in (1, 2, 3, 5) s and a grid of initial conditions x(0) = (x1, x2, 0), x1 in
(-4, -2, 2, 4), x2 in (-2, 0, 2) (all inside rho0 = 5), runs the loop (monolithic reference: the
same core code and sampling as the co-simulation, which it equals bit for bit) until T + 0.5 s
and measures the settling time: from when |x1| stays below 1e-6 (and below rhoT).  Writes a table
OUT/sensitivity.md / .csv and a plot OUT/sensitivity.png (settling time against T, one point per
initial condition, with the line t = T), and prints the table.  A run whose error reaches the
envelope (or diverges) stops there and counts as not settled, its message in the table's
failure column.

48 runs; about 15 s on an idle core here (a progress bar on a terminal counts them).

The scenario must be the Sec. 4.1 chain loop of the monolithic reference (components
observer, controller, plant, wired as in scenarios/sec41_case_a.json); every variant is built
(and so checked) before the first run.  The three files are checked before the runs too (not
the scenario or an FMU, in a folder files can be created in) and written atomically; one that
cannot be written (a full disk) goes to a fallback file, named.  Exit status: 0 written, 1 a
file not written where asked, 2 invalid input (one line per problem, nothing run).
"""

from __future__ import annotations

import copy
import csv
import sys
from pathlib import Path


from gptc.performance import EnvelopeViolation
from master import cli, outputs, progress, scenario
from master.errors import ProblemsError
from gptc_studies import monolithic
from gptc_studies.metrics import stays_below

T_VALUES = (1.0, 2.0, 3.0, 5.0)
GRID = [(x1, x2) for x1 in (-4.0, -2.0, 2.0, 4.0) for x2 in (-2.0, 0.0, 2.0)]
DEFAULT_SCENARIO = Path(__file__).resolve().parent.parent / "scenarios" / "sec41_case_a.json"
LOOP = ("observer", "controller", "plant")
FILES = ("sensitivity.csv", "sensitivity.md", "sensitivity.png")


def variants(path: Path) -> list:
    """((T, x1, x2), scenario) of every run of the grid, built from the chain scenario at
    ``path`` before any run; ScenarioError (one line per problem) when the scenario is
    invalid, is not the chain loop of the monolithic reference or gives an invalid variant.

    path: the chain scenario whose controller T, plant x(0) and stop are varied."""
    base = scenario.read_json(path)
    scenario.from_dict(base, base=path.parent, path=path)  # every problem, one per line
    missing = [name for name in LOOP if name not in base["components"]]
    if missing:
        raise scenario.ScenarioError([
            f"components: no component {name!r} (gptc sensitivity varies the Sec. 4.1 chain "
            f"loop: components {', '.join(LOOP)})" for name in missing])
    out = []
    for T in T_VALUES:
        for x1, x2 in GRID:
            data = copy.deepcopy(base)
            data["components"]["controller"].setdefault("parameters", {})["T"] = T
            data["components"]["plant"].setdefault("parameters", {}).update(
                x1_0=x1, x2_0=x2, x3_0=0.0)
            data["experiment"]["stop"] = T + 0.5
            out.append(((T, x1, x2), scenario.from_dict(data, base=path.parent, path=path)))
    try:
        monolithic.ChainLoop(out[0][1])  # the loop it covers, valid parameters
    except (ValueError, ArithmeticError) as exc:
        raise scenario.ScenarioError([f"scenario: {exc}"]) from None
    return out


def sweep(path: Path = DEFAULT_SCENARIO, runs: list = None) -> list:
    """Run the grid: one row per (T, x(0)) with the settling times (None when not reached) and
    the failure message of a run that stopped at the envelope or diverged ("" otherwise).

    path: the chain scenario whose controller T, plant x(0) and stop are varied; runs: its
    :func:`variants`, if built already."""
    rows = []
    runs = variants(path) if runs is None else runs
    bar = progress.bar(len(runs), "sensitivity", unit="run", leave=False)
    for (T, x1, x2), sc in runs:
        bar.set_description(f"sensitivity: T = {T:g} s, x(0) = ({x1:g}, {x2:g}, 0)")
        rhoT = float(sc.components["controller"].start("rhoT"))
        row = {"T": T, "x1_0": x1, "x2_0": x2, "t_settle_1e-6": None, "t_in_rhoT": None,
               "failure": ""}
        try:
            r = monolithic.run_chain_loop(sc)
        except EnvelopeViolation as exc:
            row["failure"] = str(exc)
        except (ArithmeticError, ValueError) as exc:  # diverged: a message, never NaN
            row["failure"] = f"{type(exc).__name__}: {exc}"
        else:
            t, x = r.column("time"), r.column("plant.x1")
            row.update({"t_settle_1e-6": stays_below(t, x, 1e-6),
                        "t_in_rhoT": stays_below(t, x, rhoT)})
        rows.append(row)
        bar.update()
    bar.close()
    return rows


def table(rows: list) -> str:
    """The Markdown table of a sweep: per T, the runs, the largest settling time (|x1| < 1e-6 for
    good) and time into rhoT over the runs that reached the end, and whether every run settled
    before T.

    rows: the rows of :func:`sweep`."""
    lines = ["| T | runs | max settling time (\\|x1\\| < 1e-6 for good) | max time into rhoT "
             "| all settled before T |", "|---|---|---|---|---|"]
    for T in sorted({r["T"] for r in rows}):
        sub = [r for r in rows if r["T"] == T]
        done = [r for r in sub if not r["failure"]]
        ts = [r["t_settle_1e-6"] for r in done]
        ok = len(done) == len(sub) and all(v is not None and v < T for v in ts)
        worst = max((v for v in ts if v is not None), default=float("nan"))
        into = max((r["t_in_rhoT"] for r in done if r["t_in_rhoT"] is not None),
                   default=float("nan"))
        failed = [f"x(0) = ({r['x1_0']:g}, {r['x2_0']:g}, 0)" for r in sub if r["failure"]]
        over = len(done) if len(done) < len(sub) else None
        settle = f"{worst:.3f} s" + (f" ({over} runs)" if over is not None else "")
        verdict = "yes" if ok else "no" + (f": {', '.join(failed)} reached the envelope"
                                           if failed else "")
        lines.append(f"| {T:g} s | {len(sub)} | {settle} | {into:.3f} s | {verdict} |")
    return "\n".join(lines)


def write(rows: list, out: Path) -> tuple[list, list]:
    """Write OUT/sensitivity.csv, .md and .png, each atomically (master.outputs.write_all);
    returns the files written and one line per file not written where asked.

    rows: the rows of :func:`sweep`; out: the folder (created if missing)."""
    from gptc_studies.plotting import plot_sensitivity

    def write_csv(f):
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    csv_path, md, png = (out / name for name in FILES)
    return outputs.write_all({csv_path: (write_csv, False),
                              md: (lambda f: f.write(table(rows) + "\n"), False),
                              png: (lambda tmp: plot_sensitivity(rows, tmp), None)})


def add_arguments(parser) -> None:
    """The command line's arguments (see the module docstring), added to ``parser``."""
    parser.add_argument("scenario", type=Path, nargs="?", default=DEFAULT_SCENARIO,
                        help="the Sec. 4.1 chain scenario to vary (default: "
                             "scenarios/sec41_case_a.json)")
    parser.add_argument("--output-dir", type=Path, default=Path("out") / "sensitivity",
                        metavar="DIR",
                        help="folder for sensitivity.csv, .md and .png (default: "
                             "out/sensitivity, relative to the current folder)")


def execute(args) -> int:
    """Command line: see the module docstring.  args: the parsed arguments."""
    path, out = outputs.absolute(args.scenario), outputs.absolute(args.output_dir)
    try:
        runs = variants(path)
        outputs.check({f"--output-dir ({name})": out / name for name in FILES},
                      outputs.inputs_of(path, runs[0][1]), folders={"--output-dir": out},
                      suffixes={"--output-dir (sensitivity.png)": ".png"})
    except ProblemsError as exc:
        return cli.fail(exc.problems, args.scenario)
    rows = sweep(path, runs)
    print(table(rows) + "\n", end="")
    return cli.wrote(*write(rows, out), args.scenario)


def main(argv=None) -> int:
    """Command line: see the module docstring.  argv: the arguments (default:
    sys.argv[1:]).  Returns the exit status."""
    return cli.command_main(sys.modules[__name__], argv)

