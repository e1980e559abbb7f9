"""What the tuning aid writes: the result table (CSV of every candidate, Markdown of the
interesting ones), the Pareto plot (settling time against peak deflection command), the
scenario with the chosen parameters, and the diagnosis when no candidate is feasible (which
constraint, by how much, and whether any gains could meet it)."""

from __future__ import annotations

import copy
import csv
import json
import math
import os
from pathlib import Path
from typing import Dict, List, Optional, Sequence

from gptc_studies.guarantee.limits import DEG, Limit, enforce_in_plant

from . import space as space_mod
from .objective import Evaluation, pareto

PARAMS = space_mod.NAMES


def effort_unit(has_servos: bool) -> tuple[float, str]:
    """(factor, label) to show the effort: deg for deflection commands, else |u|.

    Parameters: has_servos, whether the effort is a deflection command."""
    return (1.0 / DEG, "peak deflection command (deg)") if has_servos else (1.0, "peak |u|")


def write_csv(evals: Sequence[Evaluation], f) -> None:
    """Every candidate: parameters, objectives, worst-case numbers, constraints, feasible.

    Parameters: evals, the candidates; f, the open text file (trials.csv)."""
    cons = sorted({k for e in evals for k in e.constraints})
    worst = sorted({k for e in evals for k in e.worst})
    fields = ["trial"] + list(PARAMS) + ["settle_s", "effort", "peak_deflection", "feasible",
                                         "violation"] + [f"c:{k}" for k in cons] + worst + \
        ["runs", "run_time_s", "failures"]
    w = csv.DictWriter(f, fieldnames=fields)
    w.writeheader()
    for e in evals:
        row = {"trial": e.number, "settle_s": e.settle, "effort": e.effort,
               "peak_deflection": e.peak_deflection, "feasible": e.feasible,
               "violation": e.violation, "runs": e.runs, "run_time_s": e.run_time_s,
               "failures": " | ".join(e.failures)[:500]}
        row.update({k: e.params.get(k) for k in PARAMS})
        row.update({f"c:{k}": v for k, v in e.constraints.items()})
        row.update(e.worst)
        w.writerow(row)


def _g(v, fmt=".3g") -> str:
    if v is None:
        return "-"
    if isinstance(v, float) and not math.isfinite(v):
        return "inf"
    return format(v, fmt)


def worst_constraint(e: Evaluation, limits: Sequence[Limit]) -> str:
    """The violated constraint of a candidate that is farthest off, in words.

    Parameters: e, the candidate; limits, the actuator limits."""
    if e.feasible:
        return "-"
    k, v = max(e.constraints.items(), key=lambda kv: kv[1])
    return describe(k, v, e, limits)


def describe(key: str, value: float, e: Evaluation, limits: Sequence[Limit]) -> str:
    """A constraint's amount in physical units.  Parameters: key, value: the constraint;
    e, the candidate; limits, the actuator limits."""
    if key == "envelope":
        return "the error reached the envelope" if value >= 1.0 else \
            f"max |Delta1|/rho beyond 1 - margin by {value:.3f}"
    if key == "settle":
        return f"settles at {e.settle:.3g} s > T = {e.params['T']:g} s"
    if key.startswith("limit:"):
        lim = next(x for x in limits if x.name == key[6:])
        if value >= 1e11:
            return f"{lim.name}: unknown (a run stopped before the limit could be measured)"
        peak = (value + 1.0) * lim.value
        return (f"{lim.name} peak {lim.display(peak)} > {lim.display()} (+{100 * value:.1f} %, "
                f"{lim.display(peak - lim.value)} over)")
    if key == "sampling":
        return f"h w / c_n = {value + 1:.3g} > 1 (sampling criterion)"
    if key == "observer":
        return f"T1 = {e.params['T1']:g} s >= T = {e.params['T']:g} s"
    return f"{key} {value:+.3g}"


def markdown(evals: Sequence[Evaluation], chosen: Optional[Evaluation], limits: Sequence[Limit],
             has_servos: bool, baseline: Optional[int] = 0, top: int = 8) -> str:
    """The result table: the scenario's own parameters (first candidate), the Pareto front, the
    chosen candidate and the best others by settling time.

    Parameters: evals; chosen; limits; has_servos (effort in deg); baseline, the scenario's own
    candidate; top, how many more rows."""
    fac, label = effort_unit(has_servos)
    front = {e.number for e in pareto(evals)}
    shown: List[Evaluation] = []
    for e in ([x for x in evals if x.number == baseline] + [x for x in evals if x.number in front]
              + ([chosen] if chosen else [])
              + sorted(evals, key=lambda x: (not x.feasible, x.violation, x.settle))[:top]):
        if e not in shown:
            shown.append(e)
    head = ["#", *PARAMS, "settling (s)", label, "max \\|Delta1\\|/rho", "h w / c_n", "feasible",
            "note"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for e in shown:
        notes = []
        if e.number == baseline:
            notes.append("scenario's parameters")
        if chosen is not None and e.number == chosen.number:
            notes.append("**chosen**")
        if e.number in front:
            notes.append("Pareto")
        if not e.feasible:
            notes.append(worst_constraint(e, limits))
        ratio = e.worst.get("ratio_max")
        cells = [str(e.number)] + [_g(e.params.get(k), ".4g") for k in PARAMS] + [
            _g(e.settle, ".4g"), _g(e.effort * fac, ".4g"), _g(ratio, ".3f") if ratio else "hit",
            _g(max(e.worst.get("sampling_zero") or 0, e.worst.get("sampling_envelope") or 0),
               ".3f"), "yes" if e.feasible else "no", "; ".join(notes)]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def diagnosis(evals: Sequence[Evaluation], limits: Sequence[Limit]) -> List[str]:
    """Why no candidate is feasible: the least-violating one's violated constraints, and for
    every deflection limit whether the part of the command after T (trim and disturbance,
    gain-independent once the error is zero) already exceeds it.

    Parameters: evals, the candidates; limits, the actuator limits."""
    lines = []
    best = min(evals, key=lambda e: e.violation)
    lines.append(f"no candidate met every constraint; the closest (#{best.number}) violates: "
                 + "; ".join(describe(k, v, best, limits)
                             for k, v in sorted(best.constraints.items(), key=lambda kv: -kv[1])
                             if v > 0))
    by_kind: Dict[str, List[float]] = {}
    for lim in limits:
        if lim.kind not in ("deflection", "deflection_rate"):
            continue
        vals = [e.worst.get(f"steady:{lim.name}") for e in evals
                if e.worst.get(f"steady:{lim.name}") is not None and e.constraints["envelope"]
                <= 0 and e.constraints["settle"] <= 0]
        by_kind[lim.name] = vals
        if not vals:
            lines.append(f"{lim.name}: no candidate settled, so the steady demand after T is "
                         "unknown")
            continue
        need = min(vals)
        if need > lim.value:
            lines.append(f"impossible for any gains: after settling (t >= T) every converged "
                         f"candidate still needs {lim.name} = {lim.display(need)} (trim and "
                         f"disturbance: gain-independent once the error is zero), above the "
                         f"limit {lim.display()} by {lim.display(need - lim.value)}")
        else:
            lines.append(f"{lim.name}: the steady demand after T is {lim.display(need)} "
                         f"(margin {lim.display(lim.value - need)} below the limit "
                         f"{lim.display()}): the transient is what breaks the limit; a wider "
                         "search (--space, --budget) may still find gains")
    return lines


def plot_pareto(evals: Sequence[Evaluation], chosen: Optional[Evaluation], limits, path: Path,
                has_servos: bool, title: str = "", baseline: Optional[int] = 0) -> Path:
    """Settling time against peak deflection command (or |u|) of every candidate; the axis is
    cut at 3x the limit (or 3x the feasible range): candidates beyond it sit on the top edge.

    Parameters: evals; chosen; limits; path, the PNG; has_servos, whether the effort is a
    deflection; title; baseline, the number of the scenario's own candidate."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from gptc_studies.plotting import _save

    fac, label = effort_unit(has_servos)
    fig, ax = plt.subplots(figsize=(7, 5))
    feas = [e for e in evals if e.feasible]
    defl = [lim.value * fac for lim in limits if lim.kind == "deflection" and has_servos]
    top = 3.0 * max(defl + [e.effort * fac for e in feas] + [1e-12])
    shown = [e for e in evals if e.settle < 1e11]

    def y(e):
        return min(e.effort * fac, top)
    infe = [e for e in shown if not e.feasible]
    if infe:
        ax.scatter([e.settle for e in infe], [y(e) for e in infe], marker="x", color="0.6",
                   label=f"infeasible (at the top: effort > {top:.3g})")
    if feas:
        ax.scatter([e.settle for e in feas], [y(e) for e in feas], color="tab:blue",
                   label="feasible")
    front = pareto(evals)
    if front:
        ax.plot([e.settle for e in front], [y(e) for e in front], color="tab:blue", lw=1.0,
                label="Pareto front")
    base = [e for e in shown if e.number == baseline]
    if base:
        ax.scatter([base[0].settle], [y(base[0])], marker="s", facecolors="none",
                   edgecolors="k", s=90, label="scenario's parameters")
    if chosen:
        ax.scatter([chosen.settle], [y(chosen)], marker="*", color="tab:red", s=220,
                   label="chosen", zorder=5)
    for lim in limits:
        if lim.kind == "deflection" and has_servos:
            ax.axhline(lim.value * fac, color="tab:red", ls="--", lw=0.8,
                       label=f"limit {lim.name} {lim.display()}")
    ax.set_ylim(0, top * 1.05)
    ax.set_xlabel("settling time below tol, worst case over the sample (s)")
    ax.set_ylabel(label + ", worst case")
    ax.legend(fontsize=7)
    return _save(fig, path, title=title)


def read_csv(path: Path) -> List[Evaluation]:
    """The candidates of a trials.csv (to redraw the plot or the table).  Parameters: path."""
    out = []
    with open(path) as f:
        for r in csv.DictReader(f):
            def num(v):
                return None if v in ("", "None") else float(v)
            params = {k: float(r[k]) for k in PARAMS if r.get(k) not in (None, "", "None")}
            cons = {k[2:]: float(v) for k, v in r.items() if k.startswith("c:") and v != ""}
            worst = {k: num(v) for k, v in r.items() if k.startswith(("peak:", "steady:"))
                     or k in ("ratio_max", "sampling_zero", "sampling_envelope")}
            out.append(Evaluation(int(r["trial"]), params, float(r["settle_s"]),
                                  float(r["effort"]), num(r["peak_deflection"]), cons, worst,
                                  [x for x in r["failures"].split(" | ") if x],
                                  int(r["runs"]), float(r["run_time_s"])))
    return out


def tuned_scenario(data: dict, base: Path, values: Dict[str, float], controllers, observers,
                   plant: Optional[str], limits: Sequence[Limit], note: str) -> dict:
    """The scenario with the chosen parameters (and the plant enforcing the deflection and rate
    limits on every servo), FMU paths absolute (:func:`scenario_text` writes it).

    Parameters: data, base: the original scenario dict and its FMU folder; values, the chosen
    candidate; controllers, observers, plant: component names; limits; note, appended to the
    description."""
    out = space_mod.apply(copy.deepcopy(data), controllers, observers, values)
    for comp in out["components"].values():
        fmu = Path(comp["fmu"])
        comp["fmu"] = str(fmu if fmu.is_absolute() else (Path(base) / fmu).resolve())
    enforce_in_plant(out, plant, limits)
    out["description"] = (out.get("description", "") + "; " + note).strip("; ")
    return out


def scenario_text(tuned: dict, folder: Path) -> str:
    """The JSON text of a :func:`tuned_scenario` written into ``folder``: its FMU paths
    relative to that folder (wherever the file lands, a fallback folder too).

    Parameters: tuned, the scenario; folder, the folder of the file."""
    out = copy.deepcopy(tuned)
    for comp in out["components"].values():
        comp["fmu"] = os.path.relpath(comp["fmu"], Path(folder).resolve())
    return json.dumps(out, indent=2) + "\n"
