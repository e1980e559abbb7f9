"""The aircraft's moment equations on their own (eqs. 3-5 with Table 2), against values worked
out by hand from the paper's Table 2 (/work/shared/paper, Sec. 2.2): the vehicle's parameters,
the aerodynamic and control moment Mc = Q [Cmx_alpha alpha + Cmx_delta dx + Cmx0, Cmy_beta beta +
Cmy_delta dy + Cmy0, Cmz_alpha alpha + Cmz_delta dz + Cmz0] (Q = qbar S L), the gyroscopic term
-omega x (J omega) and the servo lag, each term at a state where it is the only one acting or
where its sign matters."""

import numpy as np
import pytest

from gptc.aircraft import Aircraft, AircraftParameters
from gptc.disturbance import Disturbance

P = AircraftParameters()
J = np.array([[10000.0, -3000.0, 0.0], [-3000.0, 13000.0, 0.0], [0.0, 0.0, 8000.0]])  # Table 2


def _derivatives(x, dc, params=P, md=(0.0, 0.0, 0.0)):
    model = Aircraft(params, [Disturbance(const=m) for m in md])
    return [d[0] for d in model.rhs(0.0, [[v] for v in x], dc)]


def test_the_default_vehicle_is_table_2():
    """S, L, the inertia and the nine moment coefficients as printed in Table 2."""
    table2 = dict(S=2.0, L=6.0, Jxx=10000.0, Jxy=3000.0, Jyy=13000.0, Jzz=8000.0,
                  Cmx_alpha=0.0033, Cmy_beta=0.036, Cmz_alpha=0.045, Cmx0=0.004, Cmy0=0.0032,
                  Cmz0=0.036, Cmx_delta=0.4, Cmy_delta=0.41, Cmz_delta=0.45)
    assert {k: getattr(P, k) for k in table2} == table2


def test_control_moment_at_rest_is_table_2_by_hand():
    """omega = 0 (no gyroscopic term), Md = 0, alpha = 0.1, beta = 0.05, delta = (0.01, 0.02,
    -0.03) rad, Q = 1e4 Pa x 2 m^2 x 6 m = 1.2e5 N m:
    Mcx = Q (0.0033 x 0.1 + 0.4 x 0.01 + 0.004) = 999.6,
    Mcy = Q (0.036 x 0.05 + 0.41 x 0.02 + 0.0032) = 1584,
    Mcz = Q (0.045 x 0.1 - 0.45 x 0.03 + 0.036) = 3240 N m; so J omega' = Mc."""
    x = [0.1, 0.05, 0.3, 0.0, 0.0, 0.0, 0.01, 0.02, -0.03]
    w_dot = np.array(_derivatives(x, [0.0] * 3)[3:6])
    assert J @ w_dot == pytest.approx([999.6, 1584.0, 3240.0], rel=1e-12)


def test_each_moment_term_has_the_sign_of_table_2():
    """From the state with every term zero except the constant ones (J omega' = Q Cm0 =
    (480, 384, 4320) N m), one term at a time: alpha = 0.2 adds Q 0.0033 x 0.2 = 79.2 to Mcx
    and Q 0.045 x 0.2 = 1080 to Mcz; beta = -0.1 adds -Q 0.036 x 0.1 = -432 to Mcy; dx = -0.05
    adds -2400 to Mcx, dy = 0.05 adds 2460 to Mcy, dz = 0.05 adds 2700 to Mcz."""
    base = np.array([480.0, 384.0, 4320.0])
    cases = [({0: 0.2}, [79.2, 0.0, 1080.0]), ({1: -0.1}, [0.0, -432.0, 0.0]),
             ({6: -0.05}, [-2400.0, 0.0, 0.0]), ({7: 0.05}, [0.0, 2460.0, 0.0]),
             ({8: 0.05}, [0.0, 0.0, 2700.0])]
    for change, added in cases:
        x = [0.0] * 9
        for i, v in change.items():
            x[i] = v
        w_dot = np.array(_derivatives(x, [0.0] * 3)[3:6])
        assert J @ w_dot == pytest.approx(base + np.array(added), rel=1e-12, abs=1e-9), change


def test_gyroscopic_term_and_disturbance_moment():
    """omega = (0.2, -0.1, 0.3) rad/s, Md = (100, -50, 25) N m: J omega' = -omega x (J omega) +
    Mc + Md, the cross product by numpy (J omega = (2300, -1900, 2400): -omega x (J omega) =
    (-330, -210, 150) N m by hand)."""
    w = np.array([0.2, -0.1, 0.3])
    assert -np.cross(w, J @ w) == pytest.approx([-330.0, -210.0, 150.0], rel=1e-12)
    x = [0.1, 0.05, 0.3, *w, 0.01, 0.02, -0.03]
    w_dot = np.array(_derivatives(x, [0.0] * 3, md=(100.0, -50.0, 25.0))[3:6])
    mc = np.array([999.6, 1584.0, 3240.0])
    assert J @ w_dot == pytest.approx(-np.cross(w, J @ w) + mc + [100.0, -50.0, 25.0], rel=1e-12)


def test_servo_lag_is_first_order_with_tau():
    """delta' = (delta_c - delta) / tau, tau = 0.05 s: delta = (0.01, 0.02, -0.03), delta_c =
    (0.11, -0.08, 0.02) -> delta' = (2, -2, 1) rad/s."""
    x = [0.1, 0.05, 0.3, 0.0, 0.0, 0.0, 0.01, 0.02, -0.03]
    assert _derivatives(x, [0.11, -0.08, 0.02])[6:9] == pytest.approx([2.0, -2.0, 1.0], rel=1e-12)
