"""The driver of the domain study: every run of the grid on the Dask cluster of gptc_studies.sweep
(:func:`gptc_studies.sweep.local_cluster`, :func:`gptc_studies.sweep.execute`), in two phases.

1. **Prefixes**: per (plant, h, eps), and per (plant, eps) in continuous time, the unperturbed
   loop up to t0 (:func:`gptc_studies.domain.discrete.prefix`, :func:`gptc_studies.domain.continuous.prefix`),
   its saved state and its late residual.
2. **Runs**: every (kind, size, timing) from the saved state of its (plant, h, eps)
   (:func:`gptc_studies.domain.discrete.perturbed`, :func:`gptc_studies.domain.continuous.perturbed`), the
   longest first (an h = 1e-5 run of the aircraft costs ~800x an h = 1e-3 run of the chain).

A task never raises: a run's error is its outcome, an error of the study itself a row with
status "failed".  :func:`task` is the worker-side function (importable, so that Dask pickles it
by reference).  The FMUs whose modelDescription gives the blocks' defaults are copied first, so
that a rebuild during the study cannot mix two builds.  Results: OUT/rows.json (every row),
OUT/table.md (the tables and the trade-off), OUT/global_domain.json, OUT/global_domain.png.
"""

from __future__ import annotations

import json
import os
import shutil
import time
import traceback
from pathlib import Path
from typing import Dict, List, Optional, Sequence

from . import continuous, discrete, grid, tables

#: relative cost of one step of the aircraft loop against the chain's (measured: 234 / 28 us)
AIRCRAFT_COST = 8.0


def task(payload: dict) -> dict:
    """Run one prefix or one perturbation (payload from :func:`prefix_payloads` /
    :func:`run_payloads`) and return its row; never raises."""
    t_start = time.perf_counter()
    row = {k: payload[k] for k in ("case", "task", "plant", "h", "eps") if k in payload}
    row.update({k: payload[k] for k in ("kind", "size", "timing") if k in payload})
    row["status"] = "ok"
    try:
        plant, h, eps, fmus = payload["plant"], payload["h"], payload["eps"], payload.get("fmus")
        if payload["task"] == "prefix":
            saved = (continuous.prefix(plant, eps, fmus=fmus) if h == grid.CONTINUOUS
                     else discrete.prefix(plant, h, eps, fmus=fmus))
            row.update(saved=saved, residual=saved["residual"], u_cmd=saved["u_cmd"])
        else:
            k = grid.kind(plant, payload["kind"])
            if h == grid.CONTINUOUS:
                out = continuous.perturbed(plant, eps, k, payload["size"], payload["saved"],
                                           fmus=fmus)
            else:
                out = discrete.perturbed(plant, h, eps, k, payload["size"], payload["timing"],
                                         payload["saved"], fmus=fmus)
            row.update(out)
            row["residual"] = payload["saved"]["residual"]
    except Exception as exc:  # a failure of the study itself, reported as a row
        row.update(status="failed", outcome="failed",
                   error=f"{type(exc).__name__}: {exc} | {traceback.format_exc(limit=3)}")
    row["run_time_s"] = time.perf_counter() - t_start
    row["pid"] = os.getpid()
    return row


def prefix_payloads(plants: Sequence[str], steps: Sequence, epsilons: Sequence[float],
                    fmus: Optional[str]) -> List[dict]:
    """The phase-1 payloads: one per (plant, h, eps), h in steps (grid.CONTINUOUS included if
    given).

    plants, steps, epsilons: the grid; fmus: the folder of the FMUs giving the defaults."""
    out = []
    for plant in plants:
        for h in steps:
            for eps in epsilons:
                out.append({"case": len(out), "task": "prefix", "plant": plant, "h": h,
                            "eps": eps, "fmus": fmus})
    return sorted(out, key=_cost, reverse=True)


def run_payloads(prefixes: List[dict], kinds: Optional[Sequence[str]] = None,
                 sizes: Optional[Dict[str, Sequence[float]]] = None,
                 fmus: Optional[str] = None, first_case: int = 0) -> List[dict]:
    """The phase-2 payloads from the prefix rows: every kind of the plant (or those named in
    ``kinds``), every size of its ladder (or ``sizes[kind]``), every timing (continuous: one).

    prefixes: the phase-1 rows; kinds: kind names to run (default all); sizes: ladders to use
    instead of the grid's; fmus: as for :func:`prefix_payloads`; first_case: the first case
    number."""
    out = []
    for p in prefixes:
        if p["status"] != "ok":
            continue
        for k in grid.KINDS:
            if k.plant != p["plant"] or (kinds is not None and k.name not in kinds):
                continue
            ladder = (sizes or {}).get(k.name, k.sizes)
            timing_list = ("none",) if p["h"] == grid.CONTINUOUS else grid.timings(k)
            for timing in timing_list:
                for size in ladder:
                    out.append({"case": first_case + len(out), "task": "run",
                                "plant": p["plant"], "h": p["h"], "eps": p["eps"],
                                "kind": k.name, "size": size, "timing": timing,
                                "saved": p["saved"], "fmus": fmus})
    return sorted(out, key=_cost, reverse=True)


def _cost(p: dict) -> float:
    steps = 2e4 if p["h"] == grid.CONTINUOUS else 1.0 / p["h"]
    return steps * (AIRCRAFT_COST if p["plant"] == "aircraft" else 1.0)


class _Bar:
    """The progress interface gptc_studies.sweep.execute expects (start, update), on a tqdm bar."""

    def __init__(self, total: int, desc: str):
        from master.progress import bar

        self.bar = bar(total, desc)
        self.failed = 0

    def start(self) -> None:
        pass

    def update(self, status: str) -> None:
        self.failed += status != "ok"
        self.bar.set_postfix(failed=self.failed, refresh=False)
        self.bar.update(1)

    def close(self) -> None:
        self.bar.close()


def _execute(client, payloads: List[dict], desc: str, on_row=None) -> List[dict]:
    bar = _Bar(len(payloads), desc)
    try:
        if client is None:  # in this process (tests, --workers 0)
            rows = []
            for p in payloads:
                row = task(p)
                rows.append(row)
                if on_row:
                    on_row(row)
                bar.update(row["status"])
            return rows
        from gptc_studies.sweep import execute

        return execute(client, payloads, task, on_row, bar)
    finally:
        bar.close()


def snapshot_fmus(dest: Path) -> str:
    """Copy the FMUs of fmus/ into dest (the study reads their modelDescription only)."""
    dest = Path(dest).resolve()
    dest.mkdir(parents=True, exist_ok=True)
    for fmu in (grid.ROOT / "fmus").glob("*.fmu"):
        shutil.copy2(fmu, dest / fmu.name)
    return str(dest)


def run_study(out: Path, workers: int = 2, plants: Sequence[str] = tuple(grid.PLANTS),
              steps: Sequence = tuple(grid.STEPS) + (grid.CONTINUOUS,),
              epsilons: Sequence[float] = grid.EPSILONS, kinds: Optional[Sequence[str]] = None,
              sizes: Optional[Dict[str, Sequence[float]]] = None, client=None) -> List[dict]:
    """Run the grid and write OUT/rows.json; returns every row (prefixes first).

    out: output folder; workers: Dask worker processes of a local cluster (0: in this process);
    plants, steps, epsilons, kinds, sizes: the grid (defaults: gptc_studies.domain.grid's); client: an
    existing Dask client instead of a local cluster."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    fmus = snapshot_fmus(out / "fmus")
    partial = open(out / "rows.partial.jsonl", "w")

    def keep(row):
        slim = {k: v for k, v in row.items() if k != "saved"}
        partial.write(json.dumps(slim) + "\n")
        partial.flush()

    def phases(cl):
        pre = _execute(cl, prefix_payloads(plants, steps, epsilons, fmus), "prefixes", keep)
        payloads = run_payloads(pre, kinds, sizes, fmus, first_case=len(pre))
        runs = _execute(cl, payloads, "runs", keep)
        return pre, runs

    t0 = time.perf_counter()
    try:
        if client is not None or workers == 0:
            pre, runs = phases(client)
        else:
            from gptc_studies.sweep import local_cluster

            with local_cluster(workers, timeout=600.0) as cl:
                pre, runs = phases(cl)
    finally:
        partial.close()
    rows = [{k: v for k, v in r.items() if k != "saved"} for r in pre + runs]
    meta = {"wall_time_s": time.perf_counter() - t0, "workers": workers,
            "runs": len(runs), "prefixes": len(pre),
            "cpu_time_s": sum(r.get("run_time_s", 0.0) for r in rows)}
    (out / "rows.json").write_text(json.dumps({"meta": meta, "rows": rows}, indent=0) + "\n")
    (out / "rows.partial.jsonl").unlink(missing_ok=True)
    return rows


def load_rows(path: Path) -> tuple[List[dict], dict]:
    """(rows, meta) of the rows.json at ``path`` written by :func:`run_study`."""
    data = json.loads(Path(path).read_text())
    return data["rows"], data.get("meta", {})


def write_report(rows: List[dict], out: Path) -> Dict[str, Path]:
    """Write the table, the trade-off, the JSON and the heat map of the rows into OUT; returns
    their paths.

    rows: from :func:`run_study` or :func:`load_rows`; out: output folder."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    runs = [r for r in rows if r.get("task") == "run"]
    prefixes = [r for r in rows if r.get("task") == "prefix"]
    entries = tables.boundaries(runs)
    paths = {"json": tables.write_json(entries, prefixes, out / "global_domain.json"),
             "heatmap": tables.heatmap(runs, out / "global_domain.png")}
    paths["table"] = out / "table.md"
    paths["table"].write_text(tables.docs_markdown(paths["json"]) + "\n")
    return paths
