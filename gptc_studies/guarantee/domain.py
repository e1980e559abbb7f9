"""The global-claim domain study (``docs/global_domain.json``, written by the study of late
perturbations) as a condition of the guarantee: for the run's plant, kind of late perturbation,
step h, regularisation eps and timing t0, the study's largest size that reconverged within T
and its smallest size that did not.

The file is read tolerantly: a list of entries, or an object with one (``entries``, ``rows``,
``boundaries`` or ``results``); each entry an object with the plant (``plant``), the kind
(``perturbation`` or ``kind``), ``h``, ``eps``, the timing (``t0``, ``timing`` or ``time``) and
the two boundaries (the first key containing ``largest``: the largest size that reconverged
within T; the first containing ``smallest``: the smallest that did not; null where the study
found none), and optionally the kick ``timing`` ("step", the plant FMUs' kick at the start of the
plant step, which is what a co-simulation run does, or "sample").  Kinds as
``gptc_studies/domain/grid.py`` names them: "kick x1" ... "kick x3", "unmatched pulse in x1'",
"matched pulse" (chain), "kick alpha", "kick wz", "matched pulse Mdz" (aircraft).  Sizes are in
the plant parameter's unit (an entry may say ``"unit":
"deg"`` for an angle in degrees).  Missing file: the condition says "no domain study available".
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import List, Optional

DEFAULT_PATH = Path(__file__).resolve().parents[2] / "docs" / "global_domain.json"

_KIND_KEYS = ("perturbation", "kind")
_T0_KEYS = ("t0", "time")
RUN_TIMING = "step"  # the plant FMUs kick at the start of the plant step from t0
_ENTRY_LISTS = ("entries", "rows", "boundaries", "results")


@dataclass(frozen=True)
class Perturbation:
    """A late perturbation of the run: kind (as the study names it), size (plant units),
    time t0 (s)."""

    kind: str
    size: float
    t0: float


def perturbation_of(plant_params: dict, plant_kind: str) -> Optional[Perturbation]:
    """The late perturbation a plant's parameters set, if any (kicks, an unmatched pulse, a
    matched pulse).  Parameters: plant_params, the scenario's parameters of the plant;
    plant_kind, "chain" or "aircraft"."""
    p = plant_params
    kicks = [(k[5:], float(v)) for k, v in p.items()
             if k.startswith("kick_") and k != "kick_time" and float(v) != 0.0]
    if kicks:
        kind = "kick " + "+".join(name for name, _ in kicks)
        size = max(abs(v) for _, v in kicks)
        return Perturbation(kind, size, float(p.get("kick_time", 0.0)))
    if int(p.get("du_eq", 0) or 0) and float(p.get("du_pulse_amp", 0.0) or 0.0):
        return Perturbation(f"unmatched pulse in x{int(p['du_eq'])}'",
                            abs(float(p["du_pulse_amp"])), float(p.get("du_pulse_start", 0.0)))
    if float(p.get("d_pulse_amp", 0.0) or 0.0):
        return Perturbation("matched pulse", abs(float(p["d_pulse_amp"])),
                            float(p.get("d_pulse_start", 0.0)))
    for axis in "xyz":
        if float(p.get(f"Md{axis}_pulse_amp", 0.0) or 0.0):
            return Perturbation(f"moment pulse Md{axis}", abs(float(p[f"Md{axis}_pulse_amp"])),
                                float(p.get(f"Md{axis}_pulse_start", 0.0)))
    return None


def _norm(text: str) -> str:
    return "".join(ch for ch in str(text).lower() if ch.isalnum() or ch in "+")


def _get(entry: dict, keys):
    for k in keys:
        if k in entry:
            return entry[k]
    return None


def _boundary(entry: dict, word: str):
    """The value of the first key containing ``word`` ("largest" / "smallest")."""
    for k, v in entry.items():
        if word in k.lower():
            return v
    return None


def load(path: Path = DEFAULT_PATH) -> tuple[Optional[List[dict]], str]:
    """(entries, note): entries None when there is no usable study (note says why).

    Parameters: path, the study file."""
    path = Path(path)
    if not path.is_file():
        return None, f"no domain study available ({path.name} not found)"
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        return None, f"domain study unreadable ({path.name}: {exc})"
    if isinstance(data, dict):
        data = next((data[k] for k in _ENTRY_LISTS if isinstance(data.get(k), list)), None)
    if not isinstance(data, list) or not all(isinstance(e, dict) for e in data):
        return None, f"domain study unreadable ({path.name}: no list of entries)"
    return data, f"domain study {path.name} ({len(data)} entries)"


def _close(a, b, rel=1e-6) -> bool:
    try:
        a, b = float(a), float(b)
    except (TypeError, ValueError):
        return False
    return abs(a - b) <= rel * max(abs(a), abs(b), 1e-300)


def check(entries: Optional[List[dict]], note: str, plant_kind: str, pert: Perturbation,
          h: float, eps: float) -> tuple[str, str, Optional[dict]]:
    """(status, text, entry): status "met" (size <= the largest that reconverged), "violated"
    (size >= the smallest that did not), "unknown" (between, or not covered, or no study).

    Parameters: entries, note, from :func:`load`; plant_kind, "chain" or "aircraft"; pert, the
    run's perturbation; h, eps, the run's step and regularisation width."""
    if entries is None:
        return "unknown", note, None
    same = [e for e in entries
            if plant_kind in _norm(e.get("plant", "")) and _norm(_get(e, _KIND_KEYS) or "")
            == _norm(pert.kind)]
    if not same:
        return "unknown", (f"{note}: no entry for {plant_kind} / {pert.kind!r}"), None
    covered = [e for e in same if _close(e.get("h"), h) and _close(e.get("eps"), eps)]
    if not covered:
        grid = sorted({(e.get("h"), e.get("eps")) for e in same}, key=str)
        return "unknown", (f"{note}: h = {h:g} s, eps = {eps:g} not studied for {pert.kind!r} "
                           f"(studied (h, eps): {grid})"), None
    same_timing = [e for e in covered if str(e.get("timing", RUN_TIMING)) == RUN_TIMING]
    pool = same_timing or covered

    def dt(e):
        try:
            return abs(float(_get(e, _T0_KEYS)) - pert.t0)
        except (TypeError, ValueError):
            return math.inf
    entry = min(pool, key=dt)
    t0 = _get(entry, _T0_KEYS)
    scale = math.pi / 180.0 if str(entry.get("unit", "")).lower().startswith("deg") else 1.0
    ok, bad = _boundary(entry, "largest"), _boundary(entry, "smallest")
    ok = None if ok is None else float(ok) * scale
    bad = None if bad is None else float(bad) * scale
    where = (f"study at h = {h:g} s, eps = {eps:g}, t0 = {t0} s, timing "
             f"{entry.get('timing', '-')}: largest that reconverged "
             f"within T {ok if ok is not None else 'none'}, smallest that did not "
             f"{bad if bad is not None else 'none'}")
    if ok is not None and pert.size <= ok * (1 + 1e-9):
        return "met", f"size {pert.size:g} inside the measured domain ({where})", entry
    if bad is not None and pert.size >= bad * (1 - 1e-9):
        return "violated", f"size {pert.size:g} beyond the measured domain ({where})", entry
    return "unknown", f"size {pert.size:g} between the measured boundaries ({where})", entry
