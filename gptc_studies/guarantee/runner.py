"""Running a scenario for its guarantee report: the scenario read (JSON, .ssp, .ssd), the
variables the report needs recorded, the co-simulation run with the FMUs' warnings collected,
and the report built from the Result by :func:`gptc_studies.guarantee.analysis.report_of` (which
runs nothing).  ``gptc guarantee`` and ``gptc run --guarantee`` come here.
"""

from __future__ import annotations

import copy
import logging
from pathlib import Path
from typing import List, Optional

from master import cosim, scenario

from . import domain
from .analysis import DEFAULT_TOL, GuaranteeReport, checked_inputs, report_of
from .channels import (CONTROLLER_FMU, OBSERVER_FMU, actuators, controllers, observers,
                       plant_of, record_list, unfed)

class _Warnings(logging.Handler):
    """Collects the master's WARNING lines (FMU warnings: '[WARNING] plant t=0: dx: ...')."""

    def __init__(self):
        super().__init__(logging.WARNING)
        self.lines: List[str] = []

    def emit(self, record):
        self.lines.append(record.getMessage())


def load_data(path: Path) -> tuple[dict, Path]:
    """(scenario dict, base folder) of a scenario JSON file, an .ssp or an .ssd; raises
    ScenarioError.  Parameters: path, the scenario file."""
    path = Path(path)
    if path.suffix in (".ssp", ".ssd"):
        from master import ssp

        return ssp.load(path)
    return copy.deepcopy(scenario.read_json(path)), path.parent


def channel_problems(sc) -> List[str]:
    """What keeps the report from judging the scenario ``sc``: no controller or observer
    channel, a controller input x_i that no component feeds.  Parameters: sc, the Scenario."""
    chans, obs = controllers(sc), observers(sc)
    if not chans and not obs:
        return [f"components: no component uses {CONTROLLER_FMU} or {OBSERVER_FMU}: the report "
                f"has no channel to judge"]
    return unfed(chans)


def prepare(data: dict, base: Path, path: Optional[Path] = None):
    """(scenario with the report's variables recorded, controller channels, observers,
    actuators); ScenarioError for a scenario that is invalid or gives the report nothing to
    judge (:func:`channel_problems`).  Parameters: data, base, path: the scenario dict, its FMU
    base folder and file."""
    sc0 = scenario.from_dict(data, base=base, path=path)
    problems = channel_problems(sc0)
    if problems:
        raise scenario.ScenarioError(problems)
    chans, obs = controllers(sc0), observers(sc0)
    act = actuators(sc0, plant_of(sc0, chans))
    data2 = copy.deepcopy(data)
    data2["record"] = record_list(sc0, chans, obs, act)
    return scenario.from_dict(data2, base=base, path=path), chans, obs, act


def simulate(sc) -> tuple[object, Optional[str], List[str]]:
    """(result or partial result, failure message or None, FMU warnings) of one run.

    Parameters: sc, the Scenario to run."""
    logger = logging.getLogger("gptc.master")
    handler, level = _Warnings(), logger.level
    logger.addHandler(handler)
    if logger.getEffectiveLevel() > logging.WARNING:
        logger.setLevel(logging.WARNING)
    try:
        try:
            return cosim.simulate(sc), None, handler.lines
        except cosim.SimulationError as exc:
            return exc.partial, str(exc), handler.lines
    finally:
        logger.removeHandler(handler)
        logger.setLevel(level)


def analyse(path: Path, limits_text: Optional[str] = None, tol: float = DEFAULT_TOL,
            domain_path: Path = domain.DEFAULT_PATH, data: Optional[dict] = None,
            base: Optional[Path] = None, result=None, prepared=None) -> GuaranteeReport:
    """Run the scenario (with what the report needs recorded) and build its report.

    Parameters: path, the scenario file (JSON, .ssp, .ssd); limits_text, a ``--limits``
    value (see :mod:`gptc_studies.guarantee.limits`), added to the scenario's own limits; tol, the
    settling tolerance on |Delta1| (chain units) and on beta |e_tilde|; domain_path, the
    global-claim domain study; data, base: the scenario dict and FMU folder instead of reading
    ``path``; result: an existing run of the scenario to analyse instead of running it (it
    must have recorded the report's variables, see :func:`needed_columns`); prepared: what
    :func:`prepare` gave for ``data`` (its inputs already checked), not to prepare it again.
    Raises ScenarioError (invalid scenario), LimitsError (invalid limits), ValueError (tol)."""
    path = Path(path)
    if data is None:
        data, base = load_data(path)
    if prepared is None:
        prepared = prepare(data, base, path)
        checked_inputs(data, prepared, limits_text, tol)  # bad input is refused before the run
    failure, warnings = None, []
    if result is None:
        result, failure, warnings = simulate(prepared[0])
    return report_of(path, data, prepared, result, failure, warnings, limits_text, tol,
                     domain_path)


def needed_columns(path: Path) -> List[str]:
    """The columns :func:`analyse` needs in a given result (gptc run --guarantee checks them).

    Parameters: path, the scenario file."""
    data, base = load_data(path)
    sc, *_ = prepare(data, base, path)
    return ["time"] + [f"{c}.{v}" for c, v in sc.record]
