"""The tracking metrics (gptc_studies/metrics.py) at their boundaries, on hand-made results
whose every expected value is worked out by hand: strict "below" (a value equal to the bound is
not below), the time of the row after the last bad one (not the bad row's), the rows' own
times (row k's time, one step h after the sample it describes; row 0 left out), "t >= T"
including the row at T, the envelope left on touching, the trapezoidal IAE from the first row
kept, the reconvergence counted from t0."""

import math

import numpy as np
import pytest

from gptc_studies.metrics import stays_below, tracking_metrics
from master.results import Result

H = 0.1
T = 0.6
RHO_T = 0.1
#: |Delta1| at rows 1..10 (t = 0.1 .. 1.0); row 0 holds 99 (left out)
DELTA = [0.5, -1.0, 0.05, 0.1, -0.01, 1e-3, 5e-4, -1e-6, 1e-7, -1e-8]
U = [1.0, -2.0, 3.0, 0.0, 0.0, 0.5, -0.5, 0.25, 0.25, 0.0]


def _result(delta=DELTA, u=U, rho=1.0, start=0.0):
    t = start + H * np.arange(len(delta) + 1)
    d = np.array([99.0] + list(delta))
    uu = np.array([1000.0] + list(u))
    cols = [t, d, np.full(t.shape, rho), uu, np.concatenate([[-5000.0], 2.0 * uu[1:]])]
    return Result(["time", "c.delta1", "c.rho", "c.u", "c.u_cmd"], np.column_stack(cols))


def test_every_metric_of_a_hand_made_result():
    """Row times 0.1 k.  Last row not below rhoT = 0.1 is t = 0.4 (|Delta1| = 0.1, equal) ->
    t_in_rhoT = 0.5; not below 1e-3: t = 0.6 (equal) -> 0.7; not below 1e-6: t = 0.8 (equal)
    -> 0.9; |Delta1| = rho = 1 at t = 0.2 -> envelope left at 0.2 (row 0's 99 at t = 0 is left
    out); residual for t >= T = 0.6: 1e-3 (the row at T); tv of u over t = 0.6..1.0: 1 + 0.75
    + 0 + 0.25 = 2; peaks |u| = 3, |u_cmd| = 6 (row 0's 1000, -5000 left out); IAE = 0.1 x
    (sum |Delta1| - (0.5 + 1e-8) / 2) = 0.1411501105; t0 = 0.45: below 1e-6 from 0.9 -> 0.45."""
    m = tracking_metrics(_result(), "c", T, RHO_T, t0=0.45)
    assert m.t_in_rhoT == pytest.approx(0.5, abs=1e-12)
    assert m.t_below_1e3 == pytest.approx(0.7, abs=1e-12)
    assert m.t_below_1e6 == pytest.approx(0.9, abs=1e-12)
    assert m.envelope_left_at == pytest.approx(0.2, abs=1e-12)
    assert m.residual_after_T == 1e-3
    assert m.tv_u_after_T == pytest.approx(2.0, abs=1e-12)
    assert (m.max_abs_u, m.max_abs_u_cmd) == (3.0, 6.0)
    assert m.iae == pytest.approx(0.1411501105, rel=1e-12)
    assert m.reconvergence == pytest.approx(0.45, abs=1e-12)


def test_times_are_the_rows_own_times_whatever_the_start():
    """The same signals from start = 2 s (T = 2.6 s): every time moves by exactly 2 s."""
    m = tracking_metrics(_result(start=2.0), "c", 2.0 + T, RHO_T, t0=2.45)
    assert (m.t_in_rhoT, m.t_below_1e3, m.t_below_1e6, m.envelope_left_at) == pytest.approx(
        (2.5, 2.7, 2.9, 2.2), abs=1e-12)
    assert m.reconvergence == pytest.approx(0.45, abs=1e-12)
    assert m.residual_after_T == 1e-3


def test_stays_below_at_its_boundaries():
    """All below: the first time given; the last value equal to the bound, or NaN: None; one
    bad value in the middle: the next time."""
    t = np.array([0.1, 0.2, 0.3, 0.4])
    assert stays_below(t, np.array([0.5, -0.5, 0.0, 0.9]), 1.0) == 0.1
    assert stays_below(t, np.array([0.5, 0.5, 0.5, 1.0]), 1.0) is None
    assert stays_below(t, np.array([0.5, 0.5, 0.5, math.nan]), 1.0) is None
    assert stays_below(t, np.array([0.5, -1.0, 0.5, 0.5]), 1.0) == 0.3


def test_no_envelope_violation_and_nothing_after_T():
    """|Delta1| < rho everywhere: envelope_left_at None; T beyond the last row: residual NaN,
    tv 0; a last row at 1e-6: never below 1e-6 (None)."""
    delta = [0.5, 0.4, 1e-6]
    m = tracking_metrics(_result(delta, [0.0] * 3, rho=0.9), "c", 10.0, RHO_T)
    assert m.envelope_left_at is None
    assert math.isnan(m.residual_after_T) and m.tv_u_after_T == 0.0
    assert m.t_below_1e6 is None and m.t_below_1e3 == pytest.approx(0.3, abs=1e-12)
