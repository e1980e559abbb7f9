"""The C functions traced from the core (native_fmu/traced.py, gptc/ccode.py) equal the Python
functions the Python blocks run, bit for bit, on random inputs; what cannot be traced is
refused."""

import math
import random

import pytest

from gptc import _backstepping_generated, ccode, observer, timing
from gptc.laws import PTLaw
from gptc.performance import PerformanceFunction
from gptc_fmi import chain_controller
from native_fmu import traced
from traced_c import caller, library

SAMPLES = 400


@pytest.fixture(scope="module")
def compiled(tmp_path_factory):
    """Every traced function of the observer and the controller (n = 1..4), compiled once."""
    fns = (traced.observer_functions() + traced.controller_common()
           + [f for n in range(1, 5) for f in traced.controller_functions(n)])
    texts = {f.name: (*f.c(), f) for f in fns}
    lib = library({name: (text, f.args, k) for name, (text, k, f) in texts.items()},
                  tmp_path_factory.mktemp("traced"))

    def get(name):
        text, k, f = texts[name]
        n_in = sum(1 if s is None else s for _, s in f.args)
        return caller(lib, name, n_in, k)
    return get


def law_parameters(rng, N):
    return PTLaw(rng.uniform(0.05, 0.95), rng.uniform(0.5, 5.0), rng.uniform(0.2, 3.0),
                 rng.uniform(0.2, 3.0), rng.uniform(0.3, 2.0), N=N,
                 eps=rng.choice([0.0, 1e-6, 1e-3]))


def flat(*values):
    out = []
    for v in values:
        out += list(v) if isinstance(v, (list, tuple)) else [v]
    return out


def test_observer_functions_equal_the_python_observer(compiled):
    rng = random.Random(1)
    coefficients, close = compiled("obs_coefficients"), compiled("obs_close")
    start, accumulate = compiled("obs_start"), compiled("obs_accumulate")
    for _ in range(SAMPLES):
        law = PTLaw(rng.uniform(0.05, 0.95), *(rng.uniform(0.2, 3.0) for _ in range(4)))
        params = [law.alpha, law.T, law.p, law.q, law.mu]
        assert coefficients(params) == [law.a, law.b, law.c, observer.MIN_INTERVAL * law.T]
        beta, h = rng.uniform(0.1, 10.0), rng.choice([1e-3, rng.uniform(1e-6, 0.1)])
        memory = [rng.uniform(-2, 2) for _ in range(4)]  # x_n, xhat, e, e_tilde
        drive = rng.uniform(-1, 1) * h
        assert close([law.a, law.b, law.c, law.alpha, beta, *memory, h, drive]) == list(
            observer.close_interval(law, beta, *memory, h, drive))
        assert start(memory[:2]) == list(observer.start(memory[0], None, memory[1]))
        args = [rng.uniform(0, 1e-3), rng.uniform(-1, 1), h, rng.uniform(-9, 9),
                rng.uniform(-9, 9)]
        assert accumulate(args) == list(observer.accumulate(*args))


@pytest.mark.parametrize("n", [1, 2, 3, 4])
def test_controller_functions_equal_the_python_controller(compiled, n):
    rng = random.Random(n)
    coefficients, control = compiled(f"gpt_coefficients_n{n}"), compiled(f"control_n{n}")
    envelope, step = compiled(f"envelope_n{n}"), compiled(f"chain_step_n{n}")
    shift, units = compiled(f"shift_reference_n{n}"), compiled(f"chain_units_n{n}")
    plant_input, acts_at = compiled("plant_input"), compiled("acts_at")
    for _ in range(SAMPLES):
        law = law_parameters(rng, n)
        law = PTLaw(law.alpha, law.T, law.p, law.q, law.mu, N=n, eps=max(law.eps, 1e-6))
        assert coefficients([law.alpha, law.T, law.p, law.q, law.mu]) == [law.a, law.b, law.c]
        rho_env = PerformanceFunction(rng.uniform(1.0, 6.0), rng.uniform(0.01, 0.5), law.T)
        t = rng.uniform(0.0, law.T * 0.99)
        mu0, *rho = envelope([rho_env.rho0, rho_env.rhoT, rho_env.T, t])
        assert rho == rho_env.jet(t, n) and mu0 == law.T * t / (law.T - t)
        x = [rng.uniform(-0.3, 0.3) for _ in range(n)]
        r = [rng.uniform(-0.1, 0.1) for _ in range(n + 1)]
        F, d_hat = rng.uniform(-1, 1), rng.uniform(-1, 1)
        u, errors, virtual = _backstepping_generated.FUNCTIONS[n](
            x, r, rho, F, d_hat, law.a, law.b, law.c, law.alpha, law.eps)
        assert control(flat(x, r, rho, F, d_hat, law.a, law.b, law.c, law.alpha,
                            law.eps)) == flat(u, errors, virtual)
        h, w = rng.uniform(1e-4, 1e-2), rng.uniform(-5, 5)
        assert step(flat(x, F, w, d_hat, h)) == timing.chain_step(x, F + w + d_hat, h)
        assert shift(flat(r, 3 * h)) == timing.shift_reference(r, 3 * h)
        k = rng.choice([1.0, 180.0 / math.pi])
        assert units(flat(k, x, r)) == chain_controller.chain_units(k, x + r)
        assert plant_input([u, 100.0, k]) == [chain_controller.plant_input(u, 100.0, k)]
        assert acts_at([t, 2.0, h]) == [t + 2 * h]


def test_a_branch_on_a_traced_value_is_refused():
    def branchy(x):
        return x if x > 0 else -x

    with pytest.raises(ccode.TraceError, match="branch"):
        ccode.function("branchy", branchy, [("x", None)], "refused")
    with pytest.raises(ccode.TraceError, match="cannot be traced"):
        ccode.function("floor", lambda x: [ccode.TracingMath().floor(x)], [("x", None)], "no")


def test_constants_print_as_the_same_doubles(tmp_path):
    values = [0.1, 1e-300, -0.0, 2.0 ** -1074, 1.7976931348623157e308, math.pi, -1 / 3]
    text, k = ccode.function("consts", lambda x: [x * v for v in values], [("x", None)],
                             "constants")
    lib = library({"consts": (text, [("x", None)], k)}, tmp_path)
    got = caller(lib, "consts", 1, k)([1.0])
    assert [math.copysign(1, g) for g in got] == [math.copysign(1, v) for v in values]
    assert got == values
