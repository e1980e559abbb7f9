"""The "global" claim of Remarks 5-6 under late perturbations of several kinds and sizes:

    python master/global_study.py [scenarios/sec41_case_a.json] [--t0 5] [--out out/global]

After the first convergence, at t0 > T, the plant is perturbed by a state kick in x1, x2 or x3, or
by an unmatched disturbance pulse in x1' (0.1 s long) that the observer, which sees only x3',
cannot cancel.  Every perturbation is run with each controller (the proposed one, FAPTC, NATCC);
the table gives the reconvergence time (until |Delta1| stays below 1e-6) or why there was none,
and whether it is within T.  Writes OUT/global.md and OUT/global.csv.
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

from master import cosim, scenario  # noqa: E402
from master.compare import VARIANTS, variant  # noqa: E402
from master.metrics import tracking_metrics  # noqa: E402

PERTURBATIONS = (
    [("kick x1", {"kick_x1": a}) for a in (0.01, 0.05, 0.09)]
    + [("kick x2", {"kick_x2": a}) for a in (0.1, 0.5, 2.0)]
    + [("kick x3", {"kick_x3": a}) for a in (1.0, 10.0, 50.0)]
    + [("unmatched pulse in x1'", {"du_eq": 1, "du_pulse_amp": a, "du_pulse_width": 0.1})
       for a in (0.1, 0.5, 2.0)]
)


def study(path: Path, t0: float, out: Path) -> list:
    base_data = json.loads(path.read_text())
    ctl = base_data["components"]["controller"]["parameters"]
    T, rhoT = float(ctl.get("T", 3.0)), float(ctl.get("rhoT", 0.1))
    rows = []
    for kind, params in PERTURBATIONS:
        data = copy.deepcopy(base_data)
        p = data["components"]["plant"]["parameters"]
        p.update(params)
        p["kick_time"] = t0
        p["du_pulse_start"] = t0
        data["experiment"]["stop"] = t0 + T + 1.0
        size = next(v for k, v in params.items() if k.startswith(("kick_x", "du_pulse_amp")))
        for label, fmu in VARIANTS.items():
            vdata, _ = variant(data, fmu, path.parent)
            sc = scenario.from_dict(vdata, base=path.parent, path=path)
            row = {"perturbation": kind, "size": size, "controller": label}
            try:
                r = cosim.simulate(sc)
            except cosim.SimulationError as exc:
                row.update(reconvergence="", within_T="no", note=str(exc).split(": ", 1)[-1])
            else:
                m = tracking_metrics(r, "controller", T, rhoT, t0)
                t = r.column("time")
                peak = float(abs(r.column("controller.delta1")[t > t0]).max())
                row.update(reconvergence="" if m.reconvergence is None else f"{m.reconvergence:.3f}",
                           within_T="yes" if m.reconvergence is not None and m.reconvergence <= T
                           else "no", note=f"peak |Delta1| after t0 = {peak:.3g}")
            rows.append(row)
            print(row, flush=True)
    out.mkdir(parents=True, exist_ok=True)
    fields = ["perturbation", "size", "controller", "reconvergence", "within_T", "note"]
    with open(out / "global.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields)
        w.writeheader()
        w.writerows(rows)
    lines = ["| " + " | ".join(fields) + " |", "|" + "---|" * len(fields)]
    lines += ["| " + " | ".join(str(r[k]) or "-" for k in fields) + " |" for r in rows]
    (out / "global.md").write_text("\n".join(lines) + "\n")
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", type=Path, nargs="?",
                        default=Path(__file__).resolve().parent.parent / "scenarios" / "sec41_case_a.json")
    parser.add_argument("--t0", type=float, default=5.0)
    parser.add_argument("--out", type=Path, default=Path("out") / "global")
    args = parser.parse_args(argv)
    study(args.scenario, args.t0, args.out)
    print((args.out / "global.md").read_text(), end="")
    return 0


if __name__ == "__main__":
    from master.process import hard_exit

    hard_exit(main())
