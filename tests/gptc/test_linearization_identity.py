"""The feedback linearisation's defining identity (eqs. 7-8): the nominal model driven by the
servo command delta_c = B^-1 (w - F) realises the demanded third derivatives sigma''' = w
exactly (to rounding).  The judge is the Taylor-series method on the model itself
(:meth:`gptc.aircraft.Aircraft.taylor`, jets of the equations of motion), not F and B: a
linearisation whose B or F is off (the observer would absorb the error as a disturbance, so the
closed loop does not show it) realises another sigma'''."""

import random

import pytest

from gptc.aircraft import Aircraft, AircraftParameters
from gptc.disturbance import Disturbance
from gptc.linearization import FeedbackLinearization

NOMINAL = AircraftParameters()


def _state(rng):
    return [rng.uniform(-0.6, 0.6), rng.uniform(-0.5, 0.5), rng.uniform(-1.0, 1.0)] + \
        [rng.uniform(-0.5, 0.5) for _ in range(3)] + [rng.uniform(-0.3, 0.3) for _ in range(3)]


@pytest.mark.parametrize("params", [NOMINAL, NOMINAL.scaled(inertia=1.3, aero=0.7, control=1.2)],
                         ids=["table2", "scaled"])
def test_delta_c_realises_the_demanded_third_derivatives(params):
    """For 30 random states and demands w (|w| <= 20 rad/s^3), sigma''' = 6 x (the third
    Taylor coefficient of sigma along the model with delta_c held, Md = 0) equals w to 1e-9
    (relative to max(1, |w|)); the F returned is sigma''' at delta_c = 0 of the same judge."""
    rng = random.Random(11)
    model = Aircraft(params, [Disturbance()] * 3)
    fl = FeedbackLinearization(params)
    for _ in range(30):
        x, w = _state(rng), [rng.uniform(-20.0, 20.0) for _ in range(3)]
        dc, F = fl.delta_c(x, w)
        realised = [6.0 * jet[3] for jet in model.taylor(0.0, x, dc, 3)[:3]]
        assert realised == pytest.approx(w, rel=1e-9, abs=1e-9)
        free = [6.0 * jet[3] for jet in model.taylor(0.0, x, [0.0] * 3, 3)[:3]]
        assert F == pytest.approx(free, rel=1e-9, abs=1e-9)
