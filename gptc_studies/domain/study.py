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
OUT/table.md (the tables and the trade-off), OUT/global_domain.json, OUT/global_domain.png,
each written atomically (a fallback file, named, for one that cannot be written: the lines
returned); OUT/rows.partial.jsonl holds the rows as they come until rows.json is written (a
write that fails there is said once, and the study goes on).  :func:`files` lists them all,
for the command's check before anything runs; :func:`load_rows` reads a rows.json back,
checking every row the report reads.
"""

from __future__ import annotations

import json
import math
import os
import sys
import time
import traceback
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

from master import outputs, scenario

from . import continuous, discrete, grid, tables

REPORT = ("table.md", "global_domain.json", "global_domain.png")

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


def source_fmus() -> List[Path]:
    """The FMUs of fmus/ the study copies (:func:`snapshot_fmus`)."""
    return sorted((grid.ROOT / "fmus").glob("*.fmu"))


def files(out: Path, run: bool = True) -> Dict[str, Path]:
    """{label: path} of every file the study (``run``; else its report alone) writes into
    ``out``: for master.outputs.check."""
    names = list(REPORT) + (["rows.json", "rows.partial.jsonl"] + [
        f"fmus/{fmu.name}" for fmu in source_fmus()] if run else [])
    return {f"--output-dir ({name})": Path(out) / name for name in names}


def snapshot_fmus(dest: Path) -> str:
    """Copy the FMUs of fmus/ into dest, each atomically (the study reads their
    modelDescription only); OSError when one cannot be written."""
    dest = Path(dest).resolve()
    for fmu in source_fmus():
        outputs.atomic_write(dest / fmu.name, lambda f, fmu=fmu: f.write(fmu.read_bytes()),
                             binary=True)
    return str(dest)


def run_study(out: Path, workers: int = 2, plants: Sequence[str] = tuple(grid.PLANTS),
              steps: Sequence = tuple(grid.STEPS) + (grid.CONTINUOUS,),
              epsilons: Sequence[float] = grid.EPSILONS, kinds: Optional[Sequence[str]] = None,
              sizes: Optional[Dict[str, Sequence[float]]] = None, client=None
              ) -> Tuple[List[dict], dict, List[str]]:
    """Run the grid and write OUT/rows.json; returns every row (prefixes first), the run's
    meta data (times, counts) and the line saying rows.json was not written where asked (if
    so: master.outputs.write_all).

    out: output folder; workers: Dask worker processes of a local cluster (0: in this process);
    plants, steps, epsilons, kinds, sizes: the grid (defaults: gptc_studies.domain.grid's); client: an
    existing Dask client instead of a local cluster."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    fmus = snapshot_fmus(out / "fmus")
    partial = open(out / "rows.partial.jsonl", "w")
    lost: List[OSError] = []

    def keep(row):
        if lost:
            return
        slim = {k: v for k, v in row.items() if k != "saved"}
        try:
            partial.write(json.dumps(slim) + "\n")
            partial.flush()
        except OSError as exc:  # a full disk: said once, the study goes on
            lost.append(exc)
            print(f"error: cannot write {out / 'rows.partial.jsonl'}: {exc.strerror or exc}; "
                  f"the rows so far are kept in memory only", file=sys.stderr)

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
        try:
            partial.close()
        except OSError:  # its last bytes, on a full disk: said above
            pass
    rows = [{k: v for k, v in r.items() if k != "saved"} for r in pre + runs]
    meta = {"wall_time_s": time.perf_counter() - t0, "workers": workers,
            "runs": len(runs), "prefixes": len(pre),
            "cpu_time_s": sum(r.get("run_time_s", 0.0) for r in rows)}
    text = json.dumps({"meta": meta, "rows": rows}, indent=0) + "\n"
    written, failed = outputs.write_all({out / "rows.json": (lambda f: f.write(text), False)})
    if written:
        (out / "rows.partial.jsonl").unlink(missing_ok=True)
    return rows, meta, failed


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def row_problems(data) -> List[str]:
    """What keeps the content of a rows.json (:func:`run_study`) from giving a report, one
    line per problem naming the row and the field (at most 20, then a count).

    data: the file's JSON value."""
    if not isinstance(data, dict) or not isinstance(data.get("rows"), list):
        return ["expected an object with a list 'rows' (the rows.json of gptc global --domain)"]
    problems = [] if isinstance(data.get("meta", {}), dict) else ["meta: expected an object"]
    for i, r in enumerate(data["rows"]):
        where = f"rows.{i}"
        if not isinstance(r, dict):
            problems.append(f"{where}: expected an object, got {str(r)[:40]!r}")
            continue
        bad = []
        if r.get("task") not in ("prefix", "run"):
            bad.append(f"task: expected 'prefix' or 'run', got {r.get('task')!r}")
        if r.get("plant") not in grid.PLANTS:
            bad.append(f"plant: expected one of {', '.join(grid.PLANTS)}, got "
                       f"{r.get('plant')!r}")
        if not (_number(r.get("h")) or r.get("h") == grid.CONTINUOUS):
            bad.append(f"h: expected a step in s or {grid.CONTINUOUS!r}, got {r.get('h')!r}")
        if not _number(r.get("eps")):
            bad.append(f"eps: expected a number, got {r.get('eps')!r}")
        if not bad and r["task"] == "run" and r.get("status") == "ok":
            try:
                grid.kind(r["plant"], r.get("kind"))
            except KeyError as exc:
                bad.append(f"kind: {exc.args[0]}")
            if not _number(r.get("size")):
                bad.append(f"size: expected a number, got {r.get('size')!r}")
            if not isinstance(r.get("timing"), str) or not isinstance(r.get("outcome"), str):
                bad.append(f"timing, outcome: expected text, got {r.get('timing')!r}, "
                           f"{r.get('outcome')!r}")
            elif r["outcome"] == "ok" and not _number(r.get("reconvergence")):
                bad.append(f"reconvergence: expected a number (outcome 'ok'), got "
                           f"{r.get('reconvergence')!r}")
        problems += [f"{where}.{line}" for line in bad]
    if len(problems) > 20:
        problems = problems[:20] + [f"... and {len(problems) - 20} more problems"]
    return problems


def load_rows(path: Path, what: str = "--report-only") -> Tuple[List[dict], dict]:
    """(rows, meta) of the rows.json at ``path`` written by :func:`run_study`; ScenarioError
    (lines starting with ``what``) for a file that cannot be read or a row the report cannot
    use (:func:`row_problems`)."""
    data = scenario.read_json(Path(path), what=what)
    problems = row_problems(data)
    if problems:
        raise scenario.ScenarioError([f"{what}: {line}" for line in problems])
    return data["rows"], data.get("meta", {})


def write_report(rows: List[dict], out: Path) -> Tuple[dict, Dict[str, Path], List[str]]:
    """Write the table, the trade-off, the JSON and the heat map of the rows into OUT, each
    atomically (master.outputs.write_all); returns the boundaries (the JSON's content), the
    paths (keys table, json, heatmap) and one line per file not written where asked.

    rows: from :func:`run_study` or :func:`load_rows`; out: output folder."""
    out = Path(out)
    runs = [r for r in rows if r.get("task") == "run"]
    prefixes = [r for r in rows if r.get("task") == "prefix"]
    data = tables.domain_json(tables.boundaries(runs), prefixes)
    paths = {key: out / name for key, name in zip(("table", "json", "heatmap"), REPORT)}
    _, failed = outputs.write_all({
        paths["table"]: (lambda f: f.write(tables.docs_markdown(data=data) + "\n"), False),
        paths["json"]: (lambda f: f.write(json.dumps(data, indent=1) + "\n"), False),
        paths["heatmap"]: (lambda tmp: tables.heatmap(runs, tmp), None)})
    return data, paths, failed
