"""The NATCC baseline (gptc/baselines.py) against its reference formula, ref. [35] as
docs/equations.md section 9 restates it:

    u1 = x1d^(n) - F1 - d_hat - sum_(i=1..n) C(n, i-1) (lam g(t))^(n-i+1) z_i,
    g(t) = min(T / (T - t), g_max) for t < T,  g_max from T on,

at hand-picked states (values worked out by hand), the closed-loop poles it places (all at -lam
g(t): numpy's roots of the characteristic polynomial built from the gains the law applies) and
the FMU's documented defaults (lam = 1/s, g_max = 50)."""

import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest

from gptc.baselines import NATCCController
from gptc.performance import PerformanceFunction

ENVELOPE = PerformanceFunction(5.0, 0.1, 3.0)


def test_control_at_hand_picked_states_is_the_reference_formula():
    """n = 3, lam = 2, T = 3 s, g_max = 50; x = (1, 0.3, 0.4), ref = (0.5, 0.1, -0.2, 0.7), F =
    0.25, d_hat = -0.05, so z = (0.5, 0.2, 0.6):
    t = 1 s: g = 3/2, lam g = 3, u = 0.7 - 0.25 + 0.05 - (27 x 0.5 + 3 x 9 x 0.2 + 3 x 3 x 0.6)
    = -23.8;  t = 2.9 s: g = 30, lam g = 60, u = 0.5 - (108000 + 2160 + 108) = -110267.5;
    t = 2.99 s (T/(T - t) = 300) and t = 4 s (after T): g = g_max = 50, lam g = 100,
    u = 0.5 - (500000 + 6000 + 180) = -506179.5."""
    law = NATCCController(3, 2.0, 3.0, 50.0, ENVELOPE)
    x, ref = [1.0, 0.3, 0.4], [0.5, 0.1, -0.2, 0.7]
    for t, expected in ((1.0, -23.8), (2.9, -110267.5), (2.99, -506179.5), (4.0, -506179.5)):
        r = law.control(t, x, ref, F=0.25, d_hat=-0.05)
        assert r.u == pytest.approx(expected, rel=1e-12), t
        assert r.delta1 == pytest.approx(0.5, rel=1e-15)


@pytest.mark.parametrize("n", [1, 2, 3, 4])
def test_every_closed_loop_pole_is_at_minus_lam_g(n):
    """The gains K_i = -du/dz_i (probed with unit errors, ref = 0) make s^n + K_n s^(n-1) + ...
    + K_1 = (s + lam g)^n: its roots (numpy) all at -lam g, at t = 0 (g = 1), t = 2 (g = 3)
    and after T (g = g_max)."""
    lam, T, g_max = 1.5, 3.0, 20.0
    law = NATCCController(n, lam, T, g_max, ENVELOPE)
    for t, g in ((0.0, 1.0), (2.0, 3.0), (3.5, g_max)):
        gains = [-law.control(t, list(np.eye(n)[i]), [0.0] * (n + 1)).u for i in range(n)]
        roots = np.roots([1.0] + gains[::-1])
        assert np.allclose(roots, -lam * g, rtol=0, atol=2e-2 * lam * g), (t, roots)
        assert np.polyval([1.0] + gains[::-1], -lam * g) == pytest.approx(
            0.0, abs=1e-9 * (lam * g) ** n)


def test_the_fmu_defaults_are_the_documented_gains(built_fmus):
    """NATCCController.fmu declares lam = 1 (1/s) and g_max = 50 (docs/equations.md section 9)."""
    with zipfile.ZipFile(built_fmus / "NATCCController.fmu") as z:
        md = ET.fromstring(z.read("modelDescription.xml"))
    starts = {v.get("name"): float(v.find("Real").get("start"))
              for v in md.iter("ScalarVariable") if v.get("name") in ("lam", "g_max")}
    assert starts == {"lam": 1.0, "g_max": 50.0}
