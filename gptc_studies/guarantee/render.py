"""The guarantee report as Markdown (channels side by side), JSON and one figure per run
(achieved against the bounds)."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import List, Optional

import numpy as np

from .analysis import MET, NA, UNKNOWN, VIOLATED, ChannelReport, GuaranteeReport

_MARK = {MET: "met", VIOLATED: "**violated**", UNKNOWN: "unknown", NA: "n/a"}
CONDITIONS = ("initial error inside rho0", "sampling near zero", "sampling near the envelope",
              "regularisation width", "observer faster than the controller",
              "actuators within their limits", "late perturbation inside the measured domain",
              "sampling (observer)", "observer sampling floor below tol")


def _t(v: Optional[float]) -> str:
    if v is None:
        return "never"
    if isinstance(v, float) and math.isinf(v):
        return "inf"
    return f"{v:.3g} s"


def _g(v: Optional[float]) -> str:
    return "-" if v is None else f"{v:.3g}"


def _cell_theory(c: ChannelReport) -> str:
    th = c.theory
    lem = "-" if th.get("lemma1") is None else f"{th['lemma1']:.3g}"
    return f"{lem} / {th['2T/pi']:.3g} / {th['T']:g} s"


def _cell_achieved(c: ChannelReport) -> str:
    a = c.achieved
    if c.kind == "observer":
        return f"{_t(a.get('t_tol'))} / floor {_t(a.get('t_floor'))}"
    return f"{_t(a.get('t_in_rhoT'))} / {_t(a.get('t_tol'))}"


def _cell_condition(c: ChannelReport, name: str) -> str:
    cond = next((x for x in c.conditions if x.name == name), None)
    if cond is None:
        return "-"
    if cond.status == NA:
        return "n/a"
    return f"{_MARK[cond.status]}: {cond.short or cond.value}"


def _esc(cell: str) -> str:
    return cell.replace("\\|", "|").replace("|", "\\|")


def markdown(rep: GuaranteeReport, heading: Optional[str] = None) -> str:
    """The report as Markdown: one table with the channels side by side, the actuators table,
    and one verdict line per channel: the conditions it was established under (its law, the
    plant, h, tol), the verdict and the conditions that explain it.

    Parameters: rep, the report; heading, an optional first line (e.g. "#### Sec. 4.1 (a)")."""
    chans = rep.channels
    lines: List[str] = [heading, ""] if heading else []
    head = "| | " + " | ".join(c.name for c in chans) + " |"
    lines += [head, "|---|" + "---|" * len(chans)]

    def row(label, cells):
        lines.append(f"| {label} | " + " | ".join(_esc(x) for x in cells) + " |")

    row("Lemma 1 time t_s(V0) / 2T/pi / T (T1)", [_cell_theory(c) for c in chans])
    row(f"achieved: inside rhoT / below {rep.tol:g} (observer: beta\\|e_tilde\\| below "
        f"{rep.tol:g} / at its floor)", [_cell_achieved(c) for c in chans])
    row("envelope margin min(1 - \\|Delta1\\|/rho), at", [
        "-" if c.kind == "observer" or c.achieved.get("margin") is None else
        f"{c.achieved['margin']:.3g} at {_t(c.achieved.get('margin_at'))}" for c in chans])
    row("peak \\|u\\|, at", ["-" if c.kind == "observer" or c.achieved.get("peak_u") is None
                             else f"{c.achieved['peak_u']:.3g} at {_t(c.achieved['peak_u_at'])}"
                             for c in chans])
    if rep.perturbation:
        row(f"reconvergence after t0 = {rep.perturbation['t0']:g} s (Lemma 1 from max V)", [
            "-" if c.kind == "observer" else
            f"{_t(c.achieved.get('reconvergence'))} ({_t(c.theory.get('lemma1_after_t0'))})"
            for c in chans])
    for name in CONDITIONS:
        cells = [_cell_condition(c, name) for c in chans]
        if all(x in ("-", "n/a") for x in cells):
            continue
        row(f"condition: {name}", cells)
    row("**verdict**", [f"**{c.verdict}**" for c in chans])
    if rep.actuators:
        lines += ["", "| actuator / control | peak | at | limit | within |",
                  "|---|---|---|---|---|"]
        for a in rep.actuators:
            lines.append(f"| {a.name} | {a.display} | {_t(a.at)} | {a.limit or '-'} | "
                         f"{'-' if a.within is None else ('yes' if a.within else '**no**')} |")
    lines += [""]
    for c in rep.channels:
        lines.append(f"- {c.name} ({c.under}): {c.verdict}: {c.because}")
    if rep.failure:
        lines.append(f"- run stopped: {rep.failure.splitlines()[0][:300]}")
    if rep.perturbation:
        lines.append(f"- late perturbation judged against the {rep.domain_note}")
    return "\n".join(lines) + "\n"


def to_json(rep: GuaranteeReport) -> str:
    """The report as JSON (every number, condition and verdict).  Parameters: rep."""
    def clean(v):
        if isinstance(v, float) and not math.isfinite(v):
            return str(v)
        if isinstance(v, dict):
            return {k: clean(x) for k, x in v.items()}
        if isinstance(v, list):
            return [clean(x) for x in v]
        return v
    return json.dumps(clean(rep.as_dict()), indent=1)


def figure(rep: GuaranteeReport, path: Path) -> Path:
    """One figure per run: left, per channel, the achieved times against Lemma 1's t_s(V0), 2T/pi
    and T (T1); right, |Delta1|/rho(t) of every controller (1 = the envelope).

    Parameters: rep, the report (with its result); path, the PNG to write."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from gptc_studies.plotting import _save

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 0.55 * len(rep.channels) + 3.0))
    names = [c.name for c in rep.channels]
    y = np.arange(len(names))
    for i, c in enumerate(rep.channels):
        th, a = c.theory, c.achieved
        ax.barh(i, th["T"], color="0.88", height=0.7, label="T (T1)" if i == 0 else None)
        ax.barh(i, th["2T/pi"], color="0.7", height=0.7, label="2T/pi" if i == 0 else None)
        if th.get("lemma1") is not None:
            ax.barh(i, th["lemma1"], color="tab:blue", height=0.35,
                    label="Lemma 1 t_s(V0)" if i == 0 else None)
        got = a.get("t_tol")
        colour = "tab:green" if c.verdict == "applies and is met" else (
            "tab:orange" if c.verdict == "does not apply" else "tab:red")
        ax.plot([th["T"] * 1.02 if got is None else got], [i], marker="x" if got is None
                else "o", color=colour, ms=9, ls="none",
                label=f"achieved (below {rep.tol:g})" if i == 0 else None)
        ax.text(th["T"] * 1.08, i, c.verdict, va="center", fontsize=7, color=colour)
    ax.set_yticks(y, names)
    ax.invert_yaxis()
    ax.set_xlabel("time (s)")
    ax.set_xlim(0, max(c.theory["T"] for c in rep.channels) * 1.6)
    ax.legend(fontsize=7, loc="lower right")
    ax.set_title("settling: bounds against the run", fontsize=9)
    r = rep.result
    if r is not None:
        t = r.column("time")[1:]
        for c in rep.channels:
            if c.kind != "controller" or f"{c.name}.delta1" not in r.names:
                continue
            ratio = np.abs(r.column(f"{c.name}.delta1")[1:]) / r.column(f"{c.name}.rho")[1:]
            bx.plot(t, ratio, lw=1.0, label=c.name)
        bx.axhline(1.0, color="k", lw=0.8, ls="--", label="envelope")
        if rep.failure_time is not None:
            bx.axvline(rep.failure_time, color="tab:red", lw=0.8, ls=":", label="run stopped")
        bx.set_ylim(0, 1.1)
        T = max(c.theory["T"] for c in rep.channels)
        end = 1.5 * T
        if rep.perturbation:
            end = max(end, rep.perturbation["t0"] + T)
        if rep.failure_time is not None:
            end = max(end, rep.failure_time + 0.2)
        bx.set_xlim(0, min(end, rep.reached))
        bx.set_xlabel("time (s)")
        bx.set_ylabel("|Delta1| / rho")
        bx.legend(fontsize=7)
        bx.set_title("margin to the envelope", fontsize=9)
    return _save(fig, path, title=f"guarantee report: {Path(rep.scenario).name} "
                 f"(h = {rep.h:g} s)")
