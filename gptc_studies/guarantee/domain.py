"""The global-claim domain study (``docs/global_domain.json``, written by the study of late
perturbations) as a condition of the guarantee: for the run's plant, kind of late perturbation,
step h, regularisation eps, kick timing and t0, the study's largest size that reconverged within
T and its smallest size that did not -- provided the run is the loop the study measured
(:func:`assess`; the rule, what must be equal, what is ignored and what is tolerated with its
distance: :mod:`gptc_studies.guarantee.studied`).  Otherwise the condition reads "outside the
measured domain: not assessed" and names every difference (``controller.n = 2 vs 3``): the
study's boundaries are not carried over to another loop.

Matching (all of it, else "not assessed"): the plant ("chain" or "aircraft") and the kind; h and
eps equal (relative 1e-9) to an entry's (no interpolation between the studied values); the kick
timing the co-simulation has (``"step"``: the plant FMUs kick at the start of the plant step
from t0); every condition of :mod:`gptc_studies.guarantee.studied`; t0 >= T.  The entry of the t0
nearest the run's is used, and a t0 other than the study's is named with its distance
("extrapolated from the study's t0 = 5 s to 4 s (distance 1 s)").  The size is then "met" at
most the domain (the largest size below every failure), "violated" at least the smallest failure
and above every size that reconverged, "unknown" between (:func:`classify`).

The file is read tolerantly: a list of entries, or an object with one (``entries``, ``rows``,
``boundaries`` or ``results``); each entry an object with the plant (``plant``), the kind
(``perturbation`` or ``kind``), ``h``, ``eps``, the timing (``t0``, ``timing`` or ``time``) and
the two boundaries (the first key containing ``largest``: the largest size that reconverged
within T; the first containing ``smallest``: the smallest that did not; null where the study
found none), optionally ``domain`` (the largest size below every failure) and the kick
``timing`` ("step" or "sample").  Kinds as ``gptc_studies/domain/grid.py`` names them: "kick x1" ...
"kick x3", "unmatched pulse in x1'", "matched pulse" (chain), "kick alpha", "kick wz", "moment
pulse Mdz" (aircraft).  Sizes are in the plant parameter's unit (an entry may say ``"unit":
"deg"`` for an angle in degrees).  Missing file: the condition says "no domain study available"
(the default file); a file the user names (``--domain``) must be usable (:func:`problem`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import List, Optional

from master.scenario import Scenario, ScenarioError, read_json

from gptc_studies import units

from . import studied

DEFAULT_PATH = Path(__file__).resolve().parents[2] / "docs" / "global_domain.json"

_KIND_KEYS = ("perturbation", "kind")
_T0_KEYS = ("t0", "time")
RUN_TIMING = "step"  # the plant FMUs kick at the start of the plant step from t0
_ENTRY_LISTS = ("entries", "rows", "boundaries", "results")


@dataclass(frozen=True)
class Perturbation:
    """A late perturbation of the run: kind (as the study names it), size (plant units),
    time t0 (s), and the plant ``parameter`` that sets the size (not compared)."""

    kind: str
    size: float
    t0: float
    parameter: str = field(default="", compare=False)


def perturbation_of(plant_params: dict, plant_kind: str) -> Optional[Perturbation]:
    """The late perturbation a plant's parameters set, if any (kicks, an unmatched pulse, a
    matched pulse).  Parameters: plant_params, the scenario's parameters of the plant;
    plant_kind, "chain" or "aircraft"."""
    p = plant_params
    kicks = [(k[5:], float(v)) for k, v in p.items()
             if k.startswith("kick_") and k != "kick_time" and float(v) != 0.0]
    if kicks:
        kind = "kick " + "+".join(name for name, _ in kicks)
        largest = max(kicks, key=lambda k: abs(k[1]))
        return Perturbation(kind, abs(largest[1]), float(p.get("kick_time", 0.0)),
                            f"kick_{largest[0]}")
    if int(p.get("du_eq", 0) or 0) and float(p.get("du_pulse_amp", 0.0) or 0.0):
        return Perturbation(f"unmatched pulse in x{int(p['du_eq'])}'",
                            abs(float(p["du_pulse_amp"])), float(p.get("du_pulse_start", 0.0)),
                            "du_pulse_amp")
    if float(p.get("d_pulse_amp", 0.0) or 0.0):
        return Perturbation("matched pulse", abs(float(p["d_pulse_amp"])),
                            float(p.get("d_pulse_start", 0.0)), "d_pulse_amp")
    for axis in "xyz":
        if float(p.get(f"Md{axis}_pulse_amp", 0.0) or 0.0):
            return Perturbation(f"moment pulse Md{axis}", abs(float(p[f"Md{axis}_pulse_amp"])),
                                float(p.get(f"Md{axis}_pulse_start", 0.0)), f"Md{axis}_pulse_amp")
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


def _read(path: Path) -> tuple[Optional[List[dict]], str]:
    """(entries, why not): entries None when the file gives no usable study (a missing file,
    one that is no small regular file, not JSON, no list of entries)."""
    if not path.exists():
        return None, f"{path.name} not found"
    try:
        data = read_json(path, what=path.name)  # a bounded read of a regular file
    except ScenarioError as exc:
        return None, exc.problems[0]
    if isinstance(data, dict):
        data = next((data[k] for k in _ENTRY_LISTS if isinstance(data.get(k), list)), None)
    if not isinstance(data, list) or not all(isinstance(e, dict) for e in data):
        return None, f"{path.name}: no list of entries"
    return data, ""


def load(path: Path = DEFAULT_PATH) -> tuple[Optional[List[dict]], str]:
    """(entries, note): entries None when there is no usable study (note says why).

    Parameters: path, the study file."""
    path = Path(path)
    entries, why = _read(path)
    if entries is None:
        return None, (f"no domain study available ({why})" if not path.exists()
                      else f"domain study unreadable ({why})")
    return entries, f"domain study {path.name} ({len(entries)} entries)"


def problem(path: Path) -> Optional[str]:
    """Why the study file at ``path`` cannot be used, or None (``--domain`` names a file that
    must be usable).  Parameters: path, the study file."""
    return _read(Path(path))[1] or None


def _matching(entries: List[dict], plant_kind: str, pert: Perturbation, h: float,
              eps: float) -> tuple[List[dict], str]:
    """(the entries of the plant, kind, h, eps and the run's kick timing, why there are none)."""
    kind = [e for e in entries
            if plant_kind in _norm(e.get("plant", "")) and _norm(_get(e, _KIND_KEYS) or "")
            == _norm(pert.kind)]
    if not kind:
        return [], f"the study has no entry for the {plant_kind} / {pert.kind!r}"
    covered = [e for e in kind
               if studied.same(e.get("h"), h) and studied.same(e.get("eps"), eps)]
    if not covered:
        grid = sorted({(e.get("h"), e.get("eps")) for e in kind}, key=str)
        return [], (f"h = {h:g} s, eps = {eps:g} not studied for {pert.kind!r} (studied (h, "
                    f"eps): {grid})")
    timed = [e for e in covered if str(e.get("timing", RUN_TIMING)) == RUN_TIMING]
    if not timed:
        return [], (f"kick timing {RUN_TIMING!r} (the co-simulation's) not studied for "
                    f"{pert.kind!r} at h = {h:g} s, eps = {eps:g} (studied: "
                    f"{sorted({str(e.get('timing')) for e in covered})})")
    return timed, ""


def _t0(entry: dict) -> float:
    try:
        return float(_get(entry, _T0_KEYS))
    except (TypeError, ValueError):
        return math.nan


def _nearest(pool: List[dict], t0: float) -> dict:
    """The entry of the pool whose t0 is nearest ``t0``."""
    return min(pool, key=lambda e: abs(_t0(e) - t0) if math.isfinite(_t0(e)) else math.inf)


def classify(entry: dict, size: float) -> tuple[str, str]:
    """(status, text) of a size against one entry's boundaries: "met" when it is at most the
    domain (``domain``, else the largest size that reconverged) and below every size that did
    not; "violated" when it is at least the smallest that did not and above every size that
    did; "unknown" between (where the study's outcomes alternate with the size, too).

    Parameters: entry, a study entry; size, the run's size (plant units)."""
    scale = math.pi / 180.0 if str(entry.get("unit", "")).lower().startswith("deg") else 1.0

    def value(v):
        return None if v is None else float(v) * scale
    ok, bad = value(_boundary(entry, "largest")), value(_boundary(entry, "smallest"))
    dom = value(entry["domain"]) if "domain" in entry else ok
    if dom is not None and size <= dom * (1 + 1e-9) and (bad is None or size < bad):
        return "met", (f"<= {dom:g}, the largest studied size below every failure, which "
                       "reconverged within T")
    if bad is not None and size >= bad * (1 - 1e-9) and (ok is None or size > ok):
        return "violated", (f">= {bad:g}, the smallest studied size that did not reconverge "
                            f"within T (the largest that did: {ok if ok is not None else 'none'})")
    return "unknown", (f"between the measured boundaries (reconverged up to "
                       f"{dom if dom is not None else 'none'}, failed from "
                       f"{bad if bad is not None else 'none'}, largest reconverged "
                       f"{ok if ok is not None else 'none'})")


def check(entries: Optional[List[dict]], note: str, plant_kind: str, pert: Perturbation,
          h: float, eps: float) -> tuple[str, str, Optional[dict]]:
    """(status, text, entry): the size against the boundaries the study measured for the
    plant, kind, h, eps and the run's kick timing at the t0 nearest the run's (:func:`classify`),
    or "unknown" (not covered, or no study).  It takes the loop to be the study's: for a run,
    :func:`assess` checks that first.

    Parameters: entries, note, from :func:`load`; plant_kind, "chain" or "aircraft"; pert, the
    perturbation; h, eps, the step and regularisation width."""
    if entries is None:
        return "unknown", note, None
    pool, why = _matching(entries, plant_kind, pert, h, eps)
    if not pool:
        return "unknown", f"{note}: {why}", None
    entry = _nearest(pool, pert.t0)
    status, text = classify(entry, pert.size)
    return status, (f"size {pert.size:g} {text} (study at h = {h:g} s, eps = {eps:g}, t0 = "
                    f"{_t0(entry):g} s, timing {entry.get('timing', '-')})"), entry


@dataclass
class Assessment:
    """The domain condition of a run (:func:`assess`): ``status`` met / violated / unknown,
    ``short`` the line the tables show, ``detail`` everything (every difference), the study
    ``entry`` used (None: none)."""

    status: str
    short: str
    detail: str
    entry: Optional[dict] = None


def assess(entries: Optional[List[dict]], note: str, run: Scenario, plant: Optional[str],
           plant_kind: str, pert: Perturbation, eps: float, T: float) -> Assessment:
    """The late perturbation of a run against the study, by the rule of
    :mod:`gptc_studies.guarantee.studied`: "outside the measured domain: not assessed" (status
    unknown) when no entry has the run's plant, kind, h, eps and kick timing, when the run is
    another loop than the study's (every difference named, "controller.n = 2 vs 3"), or when t0
    < T; else the size against the boundaries (:func:`classify`), naming the study's t0 and the
    distance to the run's when they differ.

    Parameters: entries, note, from :func:`load`; run, the run's scenario; plant, its plant
    component; plant_kind, "chain" or "aircraft"; pert, its perturbation; eps, its controllers'
    regularisation width; T, their predefined time (the largest, s)."""
    var = run.components[plant].variables.get(pert.parameter) if plant else None
    unit = "" if var is None else units.unit_of(run, plant, pert.parameter)
    unit = f" {unit}" if unit else ""
    signed = float(run.components[plant].start(pert.parameter)) if var is not None else pert.size
    what = (f"{pert.kind} of {signed:g}{unit}"
            + (f" ({plant}.{pert.parameter})" if pert.parameter else "")
            + f" at t0 = {pert.t0:g} s")
    if entries is None:
        return Assessment("unknown", f"{what}: {note}", note)
    pool, why = _matching(entries, plant_kind, pert, run.step, eps)

    def outside(reasons: List[str], shown: int = 6) -> Assessment:
        head = f"{what}: outside the measured domain: not assessed"
        more = f", and {len(reasons) - shown} more" if len(reasons) > shown else ""
        return Assessment("unknown", f"{head} ({'; '.join(reasons[:shown])}{more})",
                          f"{head} ({note}; " + "; ".join(reasons) + ")")
    if not pool:
        return outside([why])
    try:
        study = studied.study_scenario(plant_kind, run.step, eps, pert.kind, pert.size, pert.t0)
    except KeyError as exc:
        return outside([f"the study's grid (gptc_studies/domain/grid.py) has no such loop: {exc}"])
    diffs = studied.differences(run, study)
    source = (f"the study's loop: {studied.study_file(plant_kind)} at h = {run.step:g} s, "
              f"eps = {eps:g}")
    if diffs:
        return outside([f"{source}, differs: " + diffs[0]] + diffs[1:])
    if pert.t0 < T:
        return outside([f"t0 = {pert.t0:g} s < T = {T:g} s: the study perturbed the loop after "
                        f"its first convergence, at t0 = {_t0(pool[0]):g} s"])
    entry = _nearest(pool, pert.t0)
    status, text = classify(entry, pert.size)
    t0 = _t0(entry)
    where = f"{source}, t0 = {t0:g} s, timing {entry.get('timing', RUN_TIMING)}"
    if not studied.same(t0, pert.t0):
        where += (f"; extrapolated from the study's t0 = {t0:g} s to {pert.t0:g} s (distance "
                  f"{abs(pert.t0 - t0):g} s; t0 >= T = {T:g} s in both)")
    word = {"met": "inside the measured domain", "violated": "beyond the measured domain"}.get(
        status, "not decided by the measured domain")
    line = f"{what}: {word}, size {text} ({where})"
    return Assessment(status, line, f"{line}; {note}", entry)
