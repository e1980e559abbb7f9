"""The reports' degree conversions: 1 rad = 180/pi deg = 57.29577951308232 deg (to the last
digit of a double), pi/180 = 0.017453292519943295 rad/deg; and the guarantee report's actuator
table showing a body rate of 21.545... rad/s (1234.45 deg/s, rounded to 4 digits: 1234; 57.3
deg/rad would show 1235) without running anything (a made-up result of Sec. 4.2's columns)."""

import numpy as np
import pytest

from gptc_studies import plotting, report
from gptc_studies.domain import grid
from gptc_studies.guarantee import analysis, limits, runner
from master.results import Result

from runs import SCENARIOS

DEG_PER_RAD = 57.29577951308232
RAD_PER_DEG = 0.017453292519943295


def test_degree_constants():
    assert report.DEG == pytest.approx(DEG_PER_RAD, rel=1e-15)
    assert plotting.DEG == pytest.approx(DEG_PER_RAD, rel=1e-15)
    assert limits.DEG == pytest.approx(RAD_PER_DEG, rel=1e-15)
    assert grid.DEG == pytest.approx(RAD_PER_DEG, rel=1e-15)


def test_the_guarantee_actuator_table_is_in_degrees(built_fmus):
    path = SCENARIOS / "sec42_aircraft.json"
    data, base = runner.load_data(path)
    prepared = runner.prepare(data, base, path)
    names = ["time"] + [f"{c}.{v}" for c, v in prepared[0].record]
    cols = np.zeros((3, len(names)))
    cols[:, 0] = [0.0, 1e-3, 2e-3]
    cols[:, [i for i, n in enumerate(names) if n.endswith(".rho")]] = 1.0
    cols[1, names.index("plant.wy")] = -1234.45 * RAD_PER_DEG
    cols[2, names.index("plant.dz")] = 0.1  # 5.729577951 deg
    rep = analysis.report_of(path, data, prepared, Result(names, cols),
                             domain_path=SCENARIOS / "no_such_domain_study.json")
    shown = {a.name: a.display for a in rep.actuators}
    assert shown["plant.wy"] == "1234 deg/s"
    assert shown["plant.dz"] == "5.73 deg"
    assert shown["plant.dz rate"] == "5730 deg/s"  # 0.1 rad in a 1 ms step: 5729.6 deg/s
