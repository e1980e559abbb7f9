"""Sensitivity of the achieved settling time to the predefined time T (Sec. 4.1 loop):

    python master/sensitivity.py [scenarios/sec41_case_a.json] [--out out/sensitivity]

For T in (1, 2, 3, 5) s and a grid of initial conditions x(0) = (x1, x2, 0), x1 in
(-4, -2, 2, 4), x2 in (-2, 0, 2) (all inside rho0 = 5), runs the loop (monolithic reference: the
same core code and sampling as the co-simulation, which it equals bit for bit) until T + 0.5 s
and measures the settling time: from when |x1| stays below 1e-6 (and below rhoT).  Writes a table
OUT/sensitivity.md / .csv and a plot OUT/sensitivity.png (settling time against T, one point per
initial condition, with the line t = T).
"""

from __future__ import annotations

import argparse
import copy
import csv
import json
import sys
from pathlib import Path

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from gptc.performance import EnvelopeViolation  # noqa: E402
from master import monolithic, scenario  # noqa: E402
from master.metrics import stays_below  # noqa: E402

T_VALUES = (1.0, 2.0, 3.0, 5.0)
GRID = [(x1, x2) for x1 in (-4.0, -2.0, 2.0, 4.0) for x2 in (-2.0, 0.0, 2.0)]


def sweep(path: Path) -> list:
    base = json.loads(path.read_text())
    rows = []
    for T in T_VALUES:
        for x1, x2 in GRID:
            data = copy.deepcopy(base)
            data["components"]["controller"]["parameters"]["T"] = T
            data["components"]["plant"]["parameters"].update(x1_0=x1, x2_0=x2, x3_0=0.0)
            data["experiment"]["stop"] = T + 0.5
            sc = scenario.from_dict(data, base=path.parent, path=path)
            rhoT = float(data["components"]["controller"]["parameters"]["rhoT"])
            row = {"T": T, "x1_0": x1, "x2_0": x2, "t_settle_1e-6": None, "t_in_rhoT": None,
                   "failure": ""}
            try:
                r = monolithic.run_chain_loop(sc)
            except EnvelopeViolation as exc:
                row["failure"] = str(exc)
            else:
                t, x = r.column("time"), r.column("plant.x1")
                row.update({"t_settle_1e-6": stays_below(t, x, 1e-6),
                            "t_in_rhoT": stays_below(t, x, rhoT)})
            rows.append(row)
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", type=Path, nargs="?",
                        default=Path(__file__).resolve().parent.parent / "scenarios" / "sec41_case_a.json")
    parser.add_argument("--out", type=Path, default=Path("out") / "sensitivity")
    args = parser.parse_args(argv)
    rows = sweep(args.scenario)
    args.out.mkdir(parents=True, exist_ok=True)
    fields = list(rows[0])
    with open(args.out / "sensitivity.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields)
        w.writeheader()
        w.writerows(rows)
    lines = ["| T | runs | envelope reached (run stopped) | max settling time (1e-6) "
             "| max time into rhoT | all settled below T |", "|---|---|---|---|---|---|"]
    for T in T_VALUES:
        sub = [r for r in rows if r["T"] == T]
        done = [r for r in sub if not r["failure"]]
        ts = [r["t_settle_1e-6"] for r in done]
        ok = len(done) == len(sub) and all(v is not None and v < T for v in ts)
        worst = max((v for v in ts if v is not None), default=float("nan"))
        into = max((r["t_in_rhoT"] for r in done if r["t_in_rhoT"] is not None),
                   default=float("nan"))
        failed = ", ".join(f"x(0) = ({r['x1_0']:g}, {r['x2_0']:g}, 0)"
                           for r in sub if r["failure"]) or "-"
        lines.append(f"| {T:g} | {len(sub)} | {failed} | {worst:.3f} | {into:.3f} | "
                     f"{'yes' if ok else 'no'} |")
    (args.out / "sensitivity.md").write_text("\n".join(lines) + "\n")
    from master.plotting import plot_sensitivity

    plot_sensitivity(rows, args.out / "sensitivity.png")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
