"""The domain study's results: boundaries (docs/global_domain.json), the Markdown table, the
heat map and the (h, eps) trade-off, all computed from the rows of the runs (one per plant,
kind, size, h, eps, timing: :func:`gptc_studies.domain.study.run_study`).

Boundaries, per (plant, kind, h, eps, timing), over the sizes of the ladder
(:data:`gptc_studies.domain.grid.KINDS`): ``largest_ok``, the largest size that reconverged within T;
``smallest_failed``, the smallest that did not (null where none); ``domain``, the largest size up
to which every size of the ladder reconverged (what a guarantee may use: above it the outcome can
alternate with the size, ``monotone`` false).  The continuous-time reference has h = 0 (and
``"continuous": true``) and no timing (it is listed once, timing "none").
"""

from __future__ import annotations

import json
import math
from collections import defaultdict
from pathlib import Path
from typing import Dict, Iterable, List, Optional, Tuple

from . import grid

#: the boundaries file the tables of docs/global-domain.md are rendered from
DEFAULT_JSON = grid.ROOT / "docs" / "global_domain.json"
SHORT = {"envelope": "env.", "late": "late", "failed": "fail"}


def h_label(h) -> str:
    """The step h (s) as the table shows it ("1e-3", or "cont." for the continuous reference)."""
    if h == grid.CONTINUOUS or h == 0.0:
        return "cont."
    return f"{h:.0e}".replace("e-0", "e-")


def _key(row) -> Tuple:
    h = 0.0 if row["h"] == grid.CONTINUOUS else float(row["h"])
    timing = "none" if h == 0.0 else row["timing"]
    return row["plant"], row["kind"], h, float(row["eps"]), timing


def boundaries(rows: Iterable[dict]) -> List[dict]:
    """One entry per (plant, kind, h, eps, timing) of the run rows (module docstring), in the
    order of the grid.

    rows: result rows with plant, kind, size, h (float or "continuous"), eps, timing, outcome,
    reconvergence."""
    groups: Dict[Tuple, List[dict]] = defaultdict(list)
    for r in rows:
        if r.get("task", "run") == "run":
            groups[_key(r)].append(r)
    entries = []
    for (plant, name, h, eps, timing), group in groups.items():
        k = grid.kind(plant, name)
        group = sorted(group, key=lambda r: float(r["size"]))
        ok = [float(r["size"]) for r in group if r["outcome"] == "ok"]
        bad = [float(r["size"]) for r in group if r["outcome"] != "ok"]
        domain = None
        for r in group:
            if r["outcome"] != "ok":
                break
            domain = float(r["size"])
        first_bad = next((r for r in group if r["outcome"] != "ok"), None)
        times = [float(r["reconvergence"]) for r in group if r["outcome"] == "ok"]
        entries.append({
            "plant": plant, "perturbation": name, "h": h, "continuous": h == 0.0, "eps": eps,
            "timing": timing, "t0": grid.T0, "unit": k.unit,
            "largest_ok": max(ok) if ok else None,
            "smallest_failed": min(bad) if bad else None,
            "domain": domain,
            "monotone": not (ok and bad and min(bad) < max(ok)),
            "first_failure": None if first_bad is None else first_bad["outcome"],
            "max_reconvergence": max(times) if times else None,
            "sizes": [float(r["size"]) for r in group],
            "outcomes": [r["outcome"] for r in group],
        })
    order = {(k.plant, k.name): i for i, k in enumerate(grid.KINDS)}
    hs = {h: i for i, h in enumerate(list(grid.STEPS) + [0.0])}
    entries.sort(key=lambda e: (order[(e["plant"], e["perturbation"])], hs.get(e["h"], 99),
                                e["eps"], e["timing"] != "step"))
    return entries


def domain_json(entries: List[dict], prefixes: Iterable[dict] = ()) -> dict:
    """The content of docs/global_domain.json: the study's definitions and the entries.

    entries: from :func:`boundaries`; prefixes: the prefix rows (their residuals are listed)."""
    return {
        "description": ("Late perturbations at t0 after the first convergence; for each plant, "
                        "perturbation kind, step h (0: continuous-time reference, ideal "
                        "observer), regularisation eps and kick timing ('step': the plant FMU's, "
                        "just after the sample at t0; 'sample': just before it; 'none': "
                        "continuous time): the largest size that reconverged within T and the "
                        "smallest that did not, in the plant parameter's unit"),
        "t0": grid.T0, "T": grid.T, "window": grid.WINDOW,
        "threshold": (f"|Delta1| below max({grid.THRESHOLD:g}, 10 x the unperturbed residual "
                      f"after T) in every channel (chain units; aircraft: deg) from t_r <= t0 + "
                      f"T on, for {grid.WINDOW:g} s"),
        "pulse_width": grid.PULSE_WIDTH,
        "residuals": [{"plant": p["plant"], "h": 0.0 if p["h"] == grid.CONTINUOUS else p["h"],
                       "eps": p["eps"], "residual": p.get("residual")}
                      for p in prefixes if p.get("status") == "ok"],
        "entries": entries,
    }


def _cell(e: Optional[dict]) -> str:
    """A table cell: the size up to which every size reconverged, then the first failure."""
    if e is None:
        return ""
    k = grid.kind(e["plant"], e["perturbation"])
    if e["smallest_failed"] is None:
        return f"all (<= {k.show(max(e['sizes']))})"
    head = "none" if e["domain"] is None else f"<= {k.show(e['domain'])}"
    text = f"{head}; {k.show(e['smallest_failed'])} {SHORT[e['first_failure']]}"
    if not e["monotone"]:
        beyond = [s for s, o in zip(e["sizes"], e["outcomes"])
                  if o == "ok" and s > e["smallest_failed"]]
        text += f" (ok again at {', '.join(k.show(s) for s in beyond)})"
    return text


def markdown_table(entries: List[dict], plant: str) -> str:
    """The domain table of one plant (Markdown): a row per (kind, timing, eps), a column per h
    and the continuous reference; a cell gives the size up to which every size of the ladder
    reconverged within T, and the smallest that did not, with how it failed.

    entries: from :func:`boundaries`; plant: "chain" or "aircraft"."""
    index = {(e["perturbation"], e["timing"], e["h"], e["eps"]): e for e in entries
             if e["plant"] == plant}
    hs = list(grid.STEPS) + [0.0]
    lines = ["| perturbation (sizes) | timing | eps | " + " | ".join(
        f"h = {h_label(h)}" if h else "continuous" for h in hs) + " |",
             "|---|---|---|" + "---|" * len(hs)]
    for k in grid.KINDS:
        if k.plant != plant:
            continue
        sizes = ", ".join(k.show(s) for s in k.sizes)
        for timing in grid.timings(k):
            for eps in grid.EPSILONS:
                cells = [_cell(index.get((k.name, "none" if h == 0.0 else timing, h, eps)))
                         for h in hs]
                if not any(cells):
                    continue
                lines.append(f"| {k.name} ({sizes}) | {timing if k.timed else '-'} | {eps:g} | "
                             + " | ".join(c or "-" for c in cells) + " |")
    return "\n".join(lines) + "\n"


def tradeoff(entries: List[dict], residuals: List[dict]) -> List[dict]:
    """Per (h, eps): the unperturbed residual after T of each plant (the late accuracy), and
    how many of the perturbations of each plant reconverged within T (robustness), with the
    longest reconvergence time among them.

    entries: from :func:`boundaries`; residuals: [{"plant", "h", "eps", "residual"}] (the
    prefixes, as :func:`domain_json` lists them)."""
    out = []
    for h in list(grid.STEPS) + [0.0]:
        for eps in grid.EPSILONS:
            entry = {"h": h, "eps": eps}
            for plant in grid.PLANTS:
                mine = [e for e in entries if e["plant"] == plant and e["h"] == h
                        and e["eps"] == eps]
                res = [r["residual"] for r in residuals if r["plant"] == plant
                       and r["h"] == h and r["eps"] == eps]
                entry[f"{plant}:residual"] = res[0] if res else None
                entry[f"{plant}:ok"] = sum(o == "ok" for e in mine for o in e["outcomes"])
                entry[f"{plant}:runs"] = sum(len(e["outcomes"]) for e in mine)
                entry[f"{plant}:max_reconvergence"] = max(
                    (e["max_reconvergence"] for e in mine if e["max_reconvergence"] is not None),
                    default=None)
            out.append(entry)
    return out


def tradeoff_table(trade: List[dict]) -> str:
    """The (h, eps) trade-off as a Markdown table (see :func:`tradeoff`)."""
    lines = ["| h | eps | residual after T, chain | aircraft (deg) | reconverged within T, chain "
             "| aircraft | longest reconvergence, chain / aircraft (s) |",
             "|---|---|---|---|---|---|---|"]

    def num(v):
        return "-" if v is None else f"{v:.2g}"

    for e in trade:
        if not e["chain:runs"] and not e["aircraft:runs"]:
            continue
        share = [f"{e[f'{p}:ok']}/{e[f'{p}:runs']}" for p in ("chain", "aircraft")]
        lines.append(f"| {h_label(e['h'])} | {e['eps']:g} | {num(e['chain:residual'])} | "
                     f"{num(e['aircraft:residual'])} | {share[0]} | {share[1]} | "
                     f"{num(e['chain:max_reconvergence'])} / "
                     f"{num(e['aircraft:max_reconvergence'])} |")
    return "\n".join(lines) + "\n"


def docs_markdown(path: Path = DEFAULT_JSON, data: Optional[dict] = None) -> str:
    """The tables of docs/global-domain.md (the section "global_domain" of gptc report), from
    the boundaries file alone (so that a report command can render them without running the
    study): a table per plant, then the (h, eps) trade-off.

    path: docs/global_domain.json or another file with the content of :func:`domain_json`;
    data: that content instead of reading ``path``."""
    data = json.loads(Path(path).read_text()) if data is None else data
    entries = data["entries"]
    parts = [f"**{plant}**\n\n" + markdown_table(entries, plant) for plant in grid.PLANTS
             if any(e["plant"] == plant for e in entries)]
    parts.append("**Trade-off** (late residual: max \\|Delta1\\| of the unperturbed loop over "
                 "[T, t0]; robustness: perturbations of the grid that reconverged within T, "
                 "both timings counted)\n\n"
                 + tradeoff_table(tradeoff(entries, data.get("residuals", []))))
    return "\n".join(parts)


# -- the heat map ------------------------------------------------------------------------------

_FAIL_COLOURS = {"envelope": (0.75, 0.05, 0.1, 1.0), "failed": (0.0, 0.0, 0.0, 1.0),
                 "late": (0.55, 0.55, 0.55, 1.0)}


def heatmap(rows: List[dict], path: Path) -> Path:
    """The heat map: a panel per (plant, kind, timing); in each, a row per (h, eps) (the
    continuous reference last), a column per size; colour = reconvergence time / T where the
    perturbation reconverged within T, red where the error reached the envelope, grey where it
    was not back by t0 + T.

    rows: the run rows; path: the PNG to write."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import Normalize
    from matplotlib.patches import Patch

    panels = [(k, timing) for k in grid.KINDS for timing in grid.timings(k)]
    ncols = 4
    nrows = math.ceil((len(panels) + 1) / ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(4.6 * ncols, 4.4 * nrows))
    axes = axes.ravel()
    cmap, norm = plt.get_cmap("viridis"), Normalize(0.0, 1.0)
    hs = list(grid.STEPS) + [grid.CONTINUOUS]
    ylabels = [f"{h_label(h)}, {eps:g}" for h in hs for eps in grid.EPSILONS]
    index = {}
    for r in rows:
        if r.get("task", "run") == "run":
            index[(r["plant"], r["kind"], r["h"], float(r["eps"]), r["timing"],
                   float(r["size"]))] = r
    for ax, (k, timing) in zip(axes, panels):
        image = [[(1.0, 1.0, 1.0, 1.0)] * len(k.sizes) for _ in ylabels]
        marks = []
        for i, (h, eps) in enumerate((h, eps) for h in hs for eps in grid.EPSILONS):
            for j, size in enumerate(k.sizes):
                r = index.get((k.plant, k.name, h, eps, "none" if h == grid.CONTINUOUS
                               else timing, float(size)))
                if r is None:
                    continue
                if r["outcome"] == "ok":
                    image[i][j] = cmap(norm(float(r["reconvergence"]) / grid.T))
                else:
                    image[i][j] = _FAIL_COLOURS.get(r["outcome"], _FAIL_COLOURS["failed"])
                    marks.append((j, i, {"envelope": "E", "late": "L"}.get(r["outcome"], "F")))
        ax.imshow(image, aspect="auto", interpolation="nearest")
        for j, i, m in marks:
            ax.text(j, i, m, ha="center", va="center", color="white", fontsize=7)
        for y in range(len(grid.EPSILONS), len(ylabels), len(grid.EPSILONS)):
            ax.axhline(y - 0.5, color="white", linewidth=2)
        ax.set_xticks(range(len(k.sizes)), [k.show(s).replace(" ", "\n", 1) for s in k.sizes],
                      fontsize=7)
        ax.set_yticks(range(len(ylabels)), ylabels, fontsize=7)
        when = "at the step" if timing == "step" else "before the sample"
        title = f"{k.plant}: {k.name}" + (f" ({when})" if k.timed else "")
        ax.set_title(title, fontsize=9)
    for ax in axes[len(panels):]:
        ax.axis("off")
    legend = axes[len(panels)]
    legend.legend(handles=[Patch(color=cmap(norm(v)), label=f"reconverged in {v * grid.T:.1f} s")
                           for v in (0.1, 0.3, 0.5, 0.7, 1.0)]
                  + [Patch(color=_FAIL_COLOURS["envelope"], label="E: reached the envelope"),
                     Patch(color=_FAIL_COLOURS["late"], label="L: not back within T"),
                     Patch(color=_FAIL_COLOURS["failed"], label="F: failed (other error)")],
                  loc="center", fontsize=9, title="rows: h, eps (cont. = continuous time)")
    fig.suptitle(f"Late perturbations at t0 = {grid.T0:g} s: reconvergence within T = "
                 f"{grid.T:g} s by size (columns), step and eps (rows)", fontsize=12)
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
