"""The backstepping controller of Sec. 3.3 for chains of order n = 1 ... 5.

- the total time derivatives d/dt x_id inside the laws equal finite differences of the virtual
  laws along a chain trajectory (and, for n <= 3, an independent sympy derivation);
- on the closed pure chain the Lyapunov identity of eq. 35, V_n' = sum e_i u_pt(e_i), holds and
  every error reaches zero before T.
"""

import math

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp

from gptc.backstepping import GPTController
from gptc.laws import PTLaw
from gptc.performance import EnvelopeViolation, PerformanceFunction

ENV = PerformanceFunction(rho0=5.0, rhoT=0.1, T=3.0)
WIDE = PerformanceFunction(rho0=5.0, rhoT=1.0, T=3.0)  # holds the test trajectory below


def controller(n, eps=1e-6, env=ENV):
    return GPTController(n, PTLaw(0.38, 3.0, 1.0, 1.0, 1.0, N=n, eps=eps), env)


def trajectory(t, n):
    """A smooth chain trajectory x1(t) and its derivatives x1..xn; reference r(t), r..r^(n)."""
    w, W = 1.3, 0.7
    x = [0.3 * w ** k * math.sin(w * t + k * math.pi / 2) + (0.2 * t if k == 0 else
                                                             0.2 if k == 1 else 0.0)
         for k in range(n)]
    r = [0.1 * W ** k * math.cos(W * t + k * math.pi / 2) for k in range(n + 1)]
    return x, r


def implied_derivatives(c, res, F=0.0, d_hat=0.0):
    """d/dt x_id for i = 2..n, read back from the laws (eqs. 26, 31, 34) and the returned values."""
    U = c.law
    e, xd, n = res.errors, res.virtual, c.n
    out = []
    for i in range(2, n + 1):  # x_(i+1)d = U(e_i) - cross_i + d/dt x_id; x_(n+1)d := u + F + d_hat
        nxt = xd[i - 1] if i < n else res.u + F + d_hat
        if i == 2:
            k1 = math.pi / (2 * res.rho * math.cos(math.pi * res.delta1 / (2 * res.rho)) ** 2)
            cross = k1 * e[0]
        else:
            cross = e[i - 2]
        out.append(nxt - U(e[i - 1]) + cross)
    return out


@pytest.mark.parametrize("n", [2, 3, 4, 5])
def test_total_derivatives_equal_finite_differences(n):
    c = controller(n, env=WIDE)
    h = 1e-4
    for t0 in (0.5, 1.4, 2.2):
        res = c.control(t0, *trajectory(t0, n))
        plus = c.control(t0 + h, *trajectory(t0 + h, n)).virtual
        minus = c.control(t0 - h, *trajectory(t0 - h, n)).virtual
        fd = [(p - m) / (2 * h) for p, m in zip(plus, minus)]
        exact = implied_derivatives(c, res)
        assert exact == pytest.approx(fd, rel=2e-6, abs=1e-6 * max(map(abs, fd)))


def test_derivatives_equal_independent_sympy_derivation_n3():
    """x2d, x3d and u for n = 3 built symbolically (eqs. 22, 26, 34) and evaluated."""
    n = 3
    c = controller(n, eps=1e-3, env=WIDE)
    a, b, cc = c.law.a, c.law.b, c.law.c
    eps = c.law.eps
    tt = sp.Symbol("t")
    X1 = 0.3 * sp.sin(1.3 * tt) + 0.2 * tt
    R = 0.1 * sp.cos(0.7 * tt)
    RHO = 4 * sp.exp(-3 * tt / (3 - tt)) + 1

    def U(e):
        sg = lambda k: e * (e ** 2 + eps ** 2) ** ((k - 1) / 2)  # noqa: E731
        return -a * e - b * sg(1 - 0.38) - cc * sg(1 + 0.38)

    D1 = X1 - R
    e1 = sp.tan(sp.pi * D1 / (2 * RHO))
    k1 = sp.pi / (2 * RHO * sp.cos(sp.pi * D1 / (2 * RHO)) ** 2)
    k2 = sp.pi * D1 * sp.diff(RHO, tt) / (2 * RHO ** 2 * sp.cos(sp.pi * D1 / (2 * RHO)) ** 2)
    x2d = (U(e1) + k2) / k1 + sp.diff(R, tt)
    e2 = sp.diff(X1, tt) - x2d
    x3d = U(e2) - k1 * e1 + sp.diff(x2d, tt)
    e3 = sp.diff(X1, tt, 2) - x3d
    u = U(e3) - e2 + sp.diff(x3d, tt)
    for t0 in (0.7, 2.0):
        res = c.control(t0, *trajectory(t0, n))
        want = [float(v.subs(tt, t0).evalf(30)) for v in (x2d, x3d, u)]
        assert res.virtual + [res.u] == pytest.approx(want, rel=1e-9)


def closed_loop(n, x0, t_end):
    c = controller(n)
    ref = [0.0] * (n + 1)

    calls = [0]

    def rhs(t, x):
        calls[0] += 1
        if calls[0] > 200_000:  # a wrong law makes the loop stiff: fail instead of hanging
            raise RuntimeError(f"closed loop n = {n} needs > 200000 evaluations near t = {t}")
        return list(x[1:]) + [c.control(t, list(x), ref).u]

    sol = solve_ivp(rhs, (0.0, t_end), x0, method="LSODA", rtol=1e-10, atol=1e-12,
                    dense_output=True)
    assert sol.success, sol.message
    return c, sol


@pytest.mark.parametrize("n,x0", [(1, [2.0]), (2, [2.0, 1.0]), (3, [2.0, 1.0, 0.0]),
                                  (4, [1.0, 0.5, 0.0, 0.0]), (5, [0.5, 0.0, 0.0, 0.0, 0.0])])
def test_closed_pure_chain_obeys_eq35_and_converges_before_T(n, x0):
    c, sol = closed_loop(n, x0, 4.0)
    ref = [0.0] * (n + 1)

    def V_and_rate(t):
        res = c.control(t, list(sol.sol(t)), ref)
        return 0.5 * sum(e * e for e in res.errors), sum(e * c.law(e) for e in res.errors)

    for t0 in (0.05, 0.3, 0.8):
        h = 1e-5
        V0, rate = V_and_rate(t0)
        fd = (V_and_rate(t0 + h)[0] - V_and_rate(t0 - h)[0]) / (2 * h)
        if V0 > 1e-8:
            assert fd == pytest.approx(rate, rel=1e-3), f"eq. 35 fails at t = {t0}"
    for t0 in np.linspace(0.0, 4.0, 81):
        x1 = sol.sol(t0)[0]
        assert abs(x1) < ENV(t0)
    final = c.control(3.0, list(sol.sol(3.0)), ref)
    assert max(abs(e) for e in final.errors) < 1e-6


def test_error_on_envelope_raises():
    with pytest.raises(EnvelopeViolation):
        controller(3).control(0.0, [5.0, 0.0, 0.0], [0.0] * 4)


def test_generated_code_equals_the_jet_path():
    """The straight-line code traced from control_jets (gptc.backstepping_codegen) gives the same
    u, errors and virtual laws as the jet arithmetic, to rounding, for n = 1..4; it is fresh."""
    import random

    from gptc import backstepping_codegen
    from gptc.backstepping import control_jets

    assert backstepping_codegen._module() is not None, "run gptc build"
    rng = random.Random(5)
    for n in range(1, backstepping_codegen.N_MAX + 1):
        c = controller(n, env=WIDE)
        assert c._compiled is not None
        law = c.law
        for _ in range(20):
            t = rng.uniform(0.0, 4.0)
            x = [rng.uniform(-0.5, 0.5) for _ in range(n)]
            ref = [rng.uniform(-0.2, 0.2) for _ in range(n + 1)]
            rho = WIDE.jet(t, n)
            F, d_hat = rng.uniform(-1, 1), rng.uniform(-1, 1)
            got = c._compiled(x, ref, rho, F, d_hat, law.a, law.b, law.c, law.alpha, law.eps)
            want = control_jets(n, x, ref, rho, F, d_hat, law.jet)
            assert got[0] == pytest.approx(want[0], rel=1e-11, abs=1e-11)
            assert got[1] == pytest.approx(want[1], rel=1e-11, abs=1e-11)
            assert got[2] == pytest.approx(want[2], rel=1e-11, abs=1e-11)
