"""The tables of the guarantee report's page (docs/guarantee.md, ``gptc guarantee --docs``):
the reports of Sec. 4.1 (a), (b) and Sec. 4.2, and the verdicts of the runs that leave the
guarantee's conditions (h = 10 ms, a 20 deg servo limit, a late kick of x1 to 0.9 rhoT).  A
function so that gptc report can register it as the section "guarantee"."""

from __future__ import annotations

import copy
import math
from pathlib import Path
from typing import Callable, List, Optional, Tuple

from . import domain
from .analysis import GuaranteeReport
from .runner import analyse, load_data
from .render import markdown

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"

PAPER_RUNS = (("Sec. 4.1 case (a)", "sec41_case_a"), ("Sec. 4.1 case (b)", "sec41_case_b"),
              ("Sec. 4.2 aircraft", "sec42_aircraft"))


def _step(h: float) -> Callable[[dict], None]:
    def edit(d):
        d["experiment"]["step"] = h
    return edit


def _servo_limit(deg: float, stop: float) -> Callable[[dict], None]:
    def edit(d):
        d["components"]["plant"]["parameters"]["delta_max"] = math.radians(deg)
        d["experiment"]["stop"] = stop
    return edit


def _kick_x1(size: float) -> Callable[[dict], None]:
    def edit(d):
        d["components"]["plant"]["parameters"]["kick_x1"] = size
    return edit


#: (label, scenario stem, edit of its dict): the runs outside the guarantee's conditions
VERDICT_RUNS: Tuple[Tuple[str, str, Callable[[dict], None]], ...] = (
    ("Sec. 4.1 (a) at h = 10 ms", "sec41_case_a", _step(0.01)),
    ("Sec. 4.2 with a 20 deg servo limit (4 s)", "sec42_aircraft", _servo_limit(20.0, 4.0)),
    ("Sec. 4.1 (a), x1 kicked by 0.09 = 0.9 rhoT at t0 = 5 s", "global_pulse_chain_kick",
     _kick_x1(0.09)),
    ("Sec. 4.1 (a), x1 kicked by 0.05 = 0.5 rhoT at t0 = 5 s", "global_pulse_chain_kick",
     _kick_x1(0.05)),
)


def run_variant(stem: str, edit: Optional[Callable[[dict], None]] = None,
                domain_path: Path = domain.DEFAULT_PATH, **kwargs) -> GuaranteeReport:
    """The report of scenarios/<stem>.json after ``edit`` of its dict.

    Parameters: stem, the scenario's file stem; edit, a function changing the dict in place;
    domain_path, the domain study; kwargs, more arguments of :func:`analyse`."""
    path = SCENARIOS / f"{stem}.json"
    data, base = load_data(path)
    data = copy.deepcopy(data)
    if edit is not None:
        edit(data)
    return analyse(path, data=data, base=base, domain_path=domain_path, **kwargs)


def verdict_table(reports: List[Tuple[str, GuaranteeReport]]) -> str:
    """One row per (run, controller channel): verdict and the condition that explains it.

    Parameters: reports, (label, report) pairs."""
    lines = ["| run | channel | verdict | condition that explains it (earliest first) |",
             "|---|---|---|---|"]
    for label, rep in reports:
        for c in rep.channels:
            if c.kind != "controller":
                continue
            bad = [x for x in c.conditions if x.status == "violated"]
            bad.sort(key=lambda x: math.inf if x.onset is None else x.onset)
            why = "; ".join(f"{x.name}: {x.short}" for x in bad) or c.because
            lines.append(f"| {label} | {c.name} | {c.verdict} | "
                         + why.replace("|", "\\|") + " |")
    return "\n".join(lines) + "\n"


def docs_section(domain_path: Path = domain.DEFAULT_PATH) -> str:
    """The Markdown of the page's generated block (about 20 s of runs).

    Parameters: domain_path, the global-claim domain study (docs/global_domain.json)."""
    parts = []
    for label, stem in PAPER_RUNS:
        rep = run_variant(stem, domain_path=domain_path)
        parts.append(markdown(rep, heading=f"**{label}** (`gptc guarantee "
                                           f"scenarios/{stem}.json`)"))
    reports = [(label, run_variant(stem, edit, domain_path)) for label, stem, edit in
               VERDICT_RUNS]
    parts.append("**Runs outside the conditions** (the controller channels; "
                 "`tests/gptc_studies/test_guarantee.py`):\n\n" + verdict_table(reports))
    return "\n".join(parts)
