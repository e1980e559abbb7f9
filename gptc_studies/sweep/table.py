"""Sweep outputs: the table (CSV, one row per case; Parquet when pyarrow is installed), the
re-run of failed cases from a table, the summary (Markdown and JSON) and the settling-time plot.

Every row of a table records the sweep it belongs to (``sweep_sha256``, ``scenario_sha256``:
:attr:`Sweep.digest`, :attr:`Sweep.scenario_digest`); a re-run against the table of another
sweep is refused.  Every file is written atomically (master.outputs): a full disk leaves no
half-written file, the table then goes to a fallback file (:class:`UnwrittenError`)."""

from __future__ import annotations

import csv
import json
import re
from pathlib import Path
from typing import Dict, Iterable, List, Optional, Tuple

from master import archive, outputs
from master.errors import MasterError
from gptc_studies.metrics import TrackingMetrics
from .spec import Sweep, SweepError

METRICS = tuple(TrackingMetrics.__dataclass_fields__)
BASE_COLUMNS = ("case", "status", "success", "attempt", "error", "run_time_s", "worker", "pid",
                "sweep_sha256", "scenario_sha256")
TEXT_COLUMNS = ("status", "error", "worker", "sweep_sha256", "scenario_sha256")
CHANNEL_COLUMNS = ("T", "rhoT", "settling_time", "envelope_kept", "converged_by_T") + METRICS
PARAM_COLUMN = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*\.")  # metric columns are "channel:metric"


def columns(sweep: Sweep) -> List[str]:
    """The table's columns for the ``sweep``: the base columns, the parameter keys, then
    "channel:column" per controller channel."""
    return list(BASE_COLUMNS) + sweep.keys + [f"{ch}:{c}" for ch in sweep.channels
                                              for c in CHANNEL_COLUMNS]


def _cell(column: str, value, keys) -> str:
    if column in keys:
        return json.dumps(value)  # exact round trip, types kept (2 vs 2.0, "s", true)
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def _parse(column: str, text: str, keys):
    if column in keys:
        return json.loads(text)
    if column in TEXT_COLUMNS:
        return text
    if text == "":
        return None
    if text in ("true", "false"):
        return text == "true"
    if column in ("case", "attempt", "pid"):
        return int(text)
    return float(text)


class UnwrittenError(MasterError):
    """The sweep's outputs could not be written (a full disk); the message (one line) says
    which and where the table is kept instead; ``rows``: the sweep's rows."""

    def __init__(self, message: str, rows: List[dict]):
        super().__init__(message)
        self.rows = rows


def _cells(sweep: Sweep, row: dict) -> List[str]:
    """The cells of one row of the ``sweep``'s table (the digests of the sweep filled in)."""
    keys = set(sweep.keys)
    row = {**row, "sweep_sha256": sweep.digest, "scenario_sha256": sweep.scenario_digest}
    return [_cell(c, row.get(c), keys) for c in columns(sweep)]


def table_writer(sweep: Sweep, rows: List[dict]):
    """The writer (called with an open text file) of the table of the ``sweep``'s ``rows``,
    one per case, sorted by case."""
    def write(f):
        w = csv.writer(f)
        w.writerow(columns(sweep))
        for r in sorted(rows, key=lambda r: r["case"]):
            w.writerow(_cells(sweep, r))
    return write


def write_table(sweep: Sweep, rows: List[dict], path: Path) -> None:
    """The table of the ``sweep``'s ``rows`` (:func:`table_writer`) at ``path``, written
    atomically (master.outputs)."""
    outputs.atomic_write(path, table_writer(sweep, rows))


def read_table(path: str | Path, keys: Optional[Iterable[str]] = None) -> List[dict]:
    """Rows of the sweep table at ``path``; parameter columns (keys, default: every
    "component.parameter" column) are JSON values, metrics ("channel:metric") floats, bools or
    None."""
    path = Path(path)
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader)
        if keys is None:  # "component.parameter" (metrics are "channel:metric")
            keys = [c for c in header if PARAM_COLUMN.match(c)]
        keys = set(keys)
        return [{c: _parse(c, v, keys) for c, v in zip(header, line)} for line in reader]


def _partial_writer(sweep: Sweep, path: Path):
    """Rows appended to PATH as they arrive (a table too): an interrupted sweep keeps them.
    Returns (close, add); once a write fails (a full disk) the file is given up, removed at
    the end by the driver, and the rows stay in memory."""
    state = {"f": None}

    def close():
        f, state["f"] = state["f"], None
        if f is not None:
            try:
                f.close()
            except OSError:
                pass

    def add(row):
        if state["f"] is not None:
            try:
                csv.writer(state["f"]).writerow(_cells(sweep, row))
                state["f"].flush()
            except OSError:
                close()
    try:
        state["f"] = open(path, "w", newline="")
        csv.writer(state["f"]).writerow(columns(sweep))
        state["f"].flush()
    except OSError:
        close()
    return close, add


def _table_lines(table: Path) -> List[List[str]]:
    """The cells of a table file, as written by write_table; SweepError (one line naming the
    file and the problem) for anything that is not such a file."""
    where = f"--rerun-failed: {table}"
    problem = archive.regular_file_problem(table)
    if problem:
        raise SweepError([f"--rerun-failed: {problem}"])
    try:
        with open(table, newline="", encoding="utf-8") as f:
            return list(csv.reader(f))
    except OSError as exc:
        raise SweepError([f"--rerun-failed: cannot read {table}: {exc.strerror}"]) from None
    except UnicodeDecodeError as exc:
        raise SweepError([f"{where}: not UTF-8 text (byte {exc.object[exc.start]:#04x} at "
                          f"offset {exc.start})"]) from None
    except csv.Error as exc:  # a field beyond csv's limit, a NUL byte, ...
        raise SweepError([f"{where}: not a readable CSV table: {exc}"]) from None


def load_rerun(sweep: Sweep, table: Path) -> Tuple[List[dict], List[int], Dict[int, int]]:
    """The rows of TABLE to keep (status ok), the case ids to run again (failed or missing ones)
    and the attempts so far per case; SweepError naming the row and column of every problem
    (a table of another sweep, a cell that is not what write_table writes, a short row)."""
    problems = []
    lines = _table_lines(table)
    header = lines[0] if lines else []
    missing = [c for c in ("case", "status", "sweep_sha256", "scenario_sha256") +
               tuple(sweep.keys) if c not in header]
    if missing:
        raise SweepError([f"--rerun-failed: {table}: no column(s) {', '.join(missing)} "
                          f"(not a table of this sweep?)"])
    keys = set(sweep.keys)
    rows = []
    for i, line in enumerate(lines[1:], start=1):
        if len(line) != len(header):
            problems.append(f"--rerun-failed: {table}: row {i}: {len(line)} cells, the header "
                            f"has {len(header)}")
            continue
        try:
            row = {}
            for c, v in zip(header, line):
                try:
                    row[c] = _parse(c, v, keys)
                except (ValueError, json.JSONDecodeError):
                    raise ValueError(f"column {c!r}: unreadable cell {v[:40]!r}") from None
            if not isinstance(row["case"], int) or isinstance(row["case"], bool):
                raise ValueError(f"column 'case': expected a case number, got "
                                 f"{line[header.index('case')][:40]!r}")
        except ValueError as exc:
            problems.append(f"--rerun-failed: {table}: row {i}: {exc}")
            continue
        rows.append(row)
    if problems:
        raise SweepError(problems[:10])
    cases = sweep.cases()
    keep, seen = [], set()
    for i, r in enumerate(rows):
        cid = r["case"]
        if not 0 <= cid < len(cases) or cid in seen:
            problems.append(f"--rerun-failed: {table}: row {i + 1}: case {cid} is not a case "
                            f"of this sweep (0..{len(cases) - 1}) or repeated")
            continue
        seen.add(cid)
        for k in sweep.keys:
            if r[k] != cases[cid][k] or type(r[k]) is not type(cases[cid][k]):
                problems.append(f"--rerun-failed: {table}: row {i + 1}: case {cid}: {k} = "
                                f"{r[k]!r} in the table, {cases[cid][k]!r} from the sweep file "
                                f"(the table is of another sweep)")
                break
        if r["status"] == "ok":
            keep.append(r)
    if problems:
        raise SweepError(problems[:10])
    other = _belongs_elsewhere(sweep, table, rows)
    if other:  # the same cases, another sweep (another stop time, base scenario, ...)
        raise SweepError([other])
    kept = {r["case"] for r in keep}
    attempts = {r["case"]: r.get("attempt") or 1 for r in rows}
    rerun = [c for c in range(len(cases)) if c not in kept]
    return keep, rerun, attempts


def _belongs_elsewhere(sweep: Sweep, table: Path, rows: List[dict]) -> Optional[str]:
    """Why the ``rows`` of ``table`` are not of the ``sweep`` (their digests), naming both
    sweeps; None when they are."""
    mine = (sweep.digest, sweep.scenario_digest)
    for i, r in enumerate(rows, start=1):
        theirs = (r["sweep_sha256"], r["scenario_sha256"])
        if theirs != mine:
            what = [w for w, a, b in zip(("the sweep file", "the base scenario"), theirs, mine)
                    if a != b]
            return (f"--rerun-failed: {table}: row {i} is of another sweep (sweep "
                    f"{theirs[0][:12]}, scenario {theirs[1][:12]}{_named_in(table)}) than "
                    f"{sweep.path or 'this sweep'} (sweep {mine[0][:12]}, scenario "
                    f"{mine[1][:12]}): {' and '.join(what)} "
                    f"{'differ' if len(what) > 1 else 'differs'}")
    return None


def _named_in(table: Path) -> str:
    """``, <sweep file>`` as the summary.json next to ``table`` names it, or ""."""
    try:
        name = json.loads((table.parent / "summary.json").read_text())["sweep"]
    except (OSError, ValueError, KeyError, TypeError):
        return ""
    return f", {name}" if isinstance(name, str) else ""


def _error_kind(message: str) -> str:
    if "worker process died" in message:
        return "worker process died"
    if message.startswith("invalid scenario"):
        return "invalid scenario"
    m = re.search(r"the FMU (crashed|ended) its worker process \((SIG[A-Z]+|exit status -?\d+)",
                  message)
    if m:
        return f"FMU {m.group(1)} its process ({m.group(2)})"
    if "no answer within" in message:
        return "FMU call timed out"
    m = re.search(r"failed(?: \(fmi2\w+\))?: ([A-Za-z_][A-Za-z0-9_]*):", message)
    if m:
        return m.group(1)
    if "diverged" in message:
        return "diverged"
    m = re.match(r"([A-Za-z_][A-Za-z0-9_]*):", message)
    return m.group(1) if m else message[:60]


def summarize(sweep: Sweep, rows: List[dict]) -> dict:
    """The summary (summary.json) of the ``rows`` of the ``sweep``: the counts of cases (in
    the table, missing, ok, failed, successful) and the success rate, per channel the
    statistics of the settling time over the runs that ran to the end, the failures by kind
    (their cases) and the run time."""
    import numpy as np

    n = len(sweep.cases())
    ok = [r for r in rows if r["status"] == "ok"]
    failed = [r for r in rows if r["status"] != "ok"]
    success = [r for r in rows if r.get("success")]
    kinds: Dict[str, List[int]] = {}
    for r in failed:
        kinds.setdefault(_error_kind(r.get("error") or ""), []).append(r["case"])
    settling = {}
    for ch in sweep.channels:
        ts = np.array([r[f"{ch}:settling_time"] for r in ok
                       if r.get(f"{ch}:settling_time") is not None], dtype=float)
        settling[ch] = {
            "settled": int(ts.size), "not_settled": len(ok) - int(ts.size),
            "min": float(ts.min()) if ts.size else None,
            "median": float(np.median(ts)) if ts.size else None,
            "p90": float(np.percentile(ts, 90)) if ts.size else None,
            "max": float(ts.max()) if ts.size else None,
            "T": sorted({r[f"{ch}:T"] for r in ok if r.get(f"{ch}:T") is not None}),
            "envelope_left": sum(1 for r in ok if r.get(f"{ch}:envelope_kept") is False),
            "not_converged_by_T": sum(1 for r in ok if not r.get(f"{ch}:converged_by_T")),
        }
    times = [r["run_time_s"] for r in rows if r.get("run_time_s") is not None]
    return {"description": sweep.description,
            "sweep": str(sweep.path) if sweep.path else None,
            "scenario": str(sweep.scenario_path), "cases": n, "in_table": len(rows),
            "missing": n - len(rows), "ok": len(ok), "failed": len(failed),
            "success": len(success), "success_rate": len(success) / n if n else float("nan"),
            "settling_metric": sweep.settling, "settling": settling,
            "failures": {k: sorted(v) for k, v in sorted(kinds.items(),
                                                         key=lambda kv: -len(kv[1]))},
            "run_time_s": {"total": float(sum(times)),
                           "mean": float(sum(times) / len(times)) if times else None},
            "samples": sweep.samples, "seed": sweep.seed}


SETTLING_TEXT = {"t_below_1e6": "|Delta1| < 1e-6 for good",
                 "t_below_1e3": "|Delta1| < 1e-3 for good",
                 "t_in_rhoT": "|Delta1| < rhoT for good"}


def summary_markdown(s: dict) -> str:
    """summary.md: the summary ``s`` (of :func:`summarize`) as Markdown."""
    def pct(k):
        return f"{100 * k / s['cases']:.1f} %" if s["cases"] else "-"

    def num(v):
        return "-" if v is None else f"{v:.4g}"

    lines = [f"# Sweep: {s['description'] or s['sweep']}", "",
             f"base scenario `{s['scenario']}`; {s['cases']} cases (seed {s['seed']}, "
             f"{s['samples']} random draw(s) per grid point)", "",
             "| | runs | share |", "|---|---|---|",
             f"| ran to the end | {s['ok']} | {pct(s['ok'])} |",
             f"| failed | {s['failed']} | {pct(s['failed'])} |"]
    if s["missing"]:
        lines.append(f"| not run (missing) | {s['missing']} | {pct(s['missing'])} |")
    lines += [f"| **success**: envelope kept and settled "
              f"({SETTLING_TEXT[s['settling_metric']].replace('|', chr(92) + '|')}) "
              f"by T | {s['success']} | {pct(s['success'])} |", "",
              f"Settling time ({SETTLING_TEXT[s['settling_metric']]}), s, over the runs that "
              f"ran to the end:", "",
              "| channel | settled | not settled | min | median | p90 | max | T | "
              "not settled by T | left the envelope |", "|---|---|---|---|---|---|---|---|---|---|"]
    for ch, d in s["settling"].items():
        lines.append(f"| {ch} | {d['settled']} | {d['not_settled']} | {num(d['min'])} | "
                     f"{num(d['median'])} | {num(d['p90'])} | {num(d['max'])} | "
                     f"{', '.join(f'{t:g}' for t in d['T']) or '-'} | "
                     f"{d['not_converged_by_T']} | {d['envelope_left']} |")
    if s["failures"]:
        lines += ["", "Failures:", ""]
        for kind, ids in s["failures"].items():
            shown = ", ".join(map(str, ids[:12])) + (", ..." if len(ids) > 12 else "")
            lines.append(f"- {kind}: {len(ids)} (cases {shown})")
    rt = s["run_time_s"]
    if rt["mean"] is not None:
        lines += ["", f"Run time per case (in the worker): mean {rt['mean']:.3g} s, total "
                      f"{rt['total']:.4g} s."]
    return "\n".join(lines) + "\n"


def plot_settling(sweep: Sweep, rows: List[dict], s: dict, path: Path) -> Path:
    """settling.png at ``path`` (returned): histograms of the settling times (the ``sweep``'s
    settling metric) of the ``rows`` that ran to the end, per channel and T, T dashed; the
    title's counts from the summary ``s``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig, ax = plt.subplots(figsize=(7, 4))
    groups: Dict[Tuple[str, float], List[float]] = {}
    for ch in sweep.channels:
        for r in rows:
            if r["status"] == "ok" and r.get(f"{ch}:settling_time") is not None:
                groups.setdefault((ch, r[f"{ch}:T"]), []).append(r[f"{ch}:settling_time"])
    several_T = len({T for _, T in groups}) > 1
    all_ts = [t for ts in groups.values() for t in ts]
    edges = np.histogram_bin_edges(all_ts, bins=min(40, max(8, 2 * int(np.sqrt(len(all_ts))))))\
        if all_ts else 10
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    lines_at = {}
    for i, ((ch, T), ts) in enumerate(sorted(groups.items())):
        color = colors[i % len(colors)]
        label = (ch if len(sweep.channels) > 1 else "") + \
            (f"{', ' if len(sweep.channels) > 1 else ''}T = {T:g} s" if several_T else "")
        ax.hist(ts, bins=edges, alpha=0.6, color=color,
                label=f"{label or ch} ({len(ts)} runs)")
        lines_at.setdefault(T, color if several_T else "k")
    for T, color in lines_at.items():
        ax.axvline(T, color=color, ls="--", lw=1.2)
    drawn = bool(groups)
    if not drawn:
        ax.text(0.5, 0.5, "no run settled", ha="center", va="center", transform=ax.transAxes)
    ax.set_xlabel(f"settling time ({SETTLING_TEXT[sweep.settling]}) / s")
    ax.set_ylabel("runs")
    ax.set_title(f"{s['cases']} cases: {s['ok']} ran, {s['failed']} failed, success "
                 f"{100 * s['success_rate']:.1f} %", fontsize=10)
    if drawn:
        ax.legend(fontsize=8, title="dashed: T", title_fontsize=8)
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    try:
        outputs.atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=110, format="png"),
                             binary=None, suffix=".png")
    finally:
        plt.close(fig)
    return path


def write_parquet(sweep: Sweep, rows: List[dict], path: Path) -> Optional[Path]:
    """table.parquet of the ``sweep``'s ``rows`` at ``path`` when pyarrow is installed (None
    otherwise)."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return None
    cols = columns(sweep)
    ordered = sorted(rows, key=lambda r: r["case"])
    fixed = {"case": pa.int64(), "status": pa.string(), "success": pa.bool_(),
             "attempt": pa.int64(), "error": pa.string(), "run_time_s": pa.float64(),
             "worker": pa.string(), "pid": pa.int64(), "sweep_sha256": pa.string(),
             "scenario_sha256": pa.string()}
    arrays = []
    for c in cols:
        values = [r.get(c) for r in ordered] if c not in ("sweep_sha256", "scenario_sha256") \
            else [getattr(sweep, c.replace("_sha256", "_digest").replace("sweep_", ""))] * \
            len(ordered)
        kind = fixed.get(c)
        if kind is None and c not in sweep.parameters:
            kind = pa.bool_() if c.endswith((":envelope_kept", ":converged_by_T")) \
                else pa.float64()
        try:
            arrays.append(pa.array(values, type=kind))
        except (pa.ArrowInvalid, pa.ArrowTypeError):  # mixed types: the JSON text
            arrays.append(pa.array([None if v is None else json.dumps(v) for v in values]))
    table = pa.table(arrays, names=cols)
    outputs.atomic_write(path, lambda tmp: pq.write_table(table, tmp), binary=None,
                         suffix=".parquet")
    return path


def write_outputs(sweep: Sweep, rows: List[dict], out: Path) -> dict:
    """table.csv, table.parquet (with pyarrow; else a stale one removed), summary.json,
    summary.md and settling.png of the ``sweep``'s ``rows`` in the folder ``out``; returns the
    summary, with the files written under "files".  UnwrittenError when a file cannot be
    written (a full disk): the table is then kept in a fallback file (master.outputs), the
    files not yet written are not tried, nothing is left half-written."""
    s = summarize(sweep, rows)
    table = out / "table.csv"
    kept, error = outputs.write_with_fallback(table, table_writer(sweep, rows))
    if error is not None:
        raise UnwrittenError(outputs.unwritten(table, error, kept,
                                               f"the table ({len(rows)} rows)"), rows)
    parquet, name = None, "table.parquet"
    try:
        parquet = write_parquet(sweep, rows, out / name)
        if parquet is None:
            (out / name).unlink(missing_ok=True)  # never leave a stale one beside
        for name, text in (("summary.json", json.dumps(s, indent=2) + "\n"),
                           ("summary.md", summary_markdown(s))):
            outputs.atomic_write(out / name, lambda f, t=text: f.write(t))
        name = "settling.png"
        plot_settling(sweep, rows, s, out / name)
    except OSError as exc:
        raise UnwrittenError(f"cannot write {out / name}: {exc.strerror or exc} (the table is "
                             f"complete in {table})", rows) from None
    s["files"] = [str(out / n) for n in ("table.csv", "summary.md", "summary.json",
                                         "settling.png")] + ([str(parquet)] if parquet else [])
    return s
