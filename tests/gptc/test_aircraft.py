"""The aircraft of Sec. 2.2 / 4.2: the symbolic feedback linearisation against the model's exact
derivatives, singularity handling, and the three-channel closed loop of scenarios/sec42_aircraft.json
(envelope, convergence, observer, co-simulation = monolithic reference, servo limits)."""

import math
import random

import numpy as np
import pytest

from gptc import aircraft_symbolic
from gptc.aircraft import Aircraft, AircraftParameters
from gptc.disturbance import Disturbance
from gptc.linearization import FeedbackLinearization, SingularLinearization, solve3
from master import cosim
from gptc_studies.plotting import lumped_disturbance
from runs import cosim_run, load, mono_run

DEG = 180.0 / math.pi
NOMINAL = AircraftParameters()
CHANNELS = ("alpha", "beta", "bank")
COMMANDS = {"alpha": 15.0, "beta": 0.0, "bank": 45.0}  # deg, as in the scenario
T, T1, RHOT = 3.0, 1.0, 0.3


def random_state(rng):
    return [rng.uniform(-0.6, 0.6), rng.uniform(-0.5, 0.5), rng.uniform(-1, 1)] + \
        [rng.uniform(-0.5, 0.5) for _ in range(3)] + [rng.uniform(-0.3, 0.3) for _ in range(3)]


def test_generated_code_is_derived_from_the_current_model():
    assert aircraft_symbolic.load().SOURCE_DIGEST == aircraft_symbolic.source_digest()


def test_symbolic_F_and_B_equal_the_models_exact_third_derivative():
    """sigma''' from the Taylor-series method on the model (jets) = F + B delta_c (sympy)."""
    rng = random.Random(7)
    model = Aircraft(NOMINAL, [Disturbance()] * 3)
    fl = FeedbackLinearization(NOMINAL)
    for _ in range(20):
        x, dc = random_state(rng), [rng.uniform(-0.3, 0.3) for _ in range(3)]
        truth = [6 * j[3] for j in model.taylor(0.0, x, dc, 3)[:3]]
        F, B = fl.f_and_b(x)
        pred = [F[i] + sum(B[i][j] * dc[j] for j in range(3)) for i in range(3)]
        assert pred == pytest.approx(truth, rel=1e-10, abs=1e-10)


def test_generated_vector_field_equals_the_model():
    rng = random.Random(3)
    params = NOMINAL.scaled(inertia=1.2, aero=1.3, control=0.7)
    md = Disturbance(sin_amp=500.0)
    model = Aircraft(params, [md, md, md])
    field = aircraft_symbolic.load().vector_field
    for _ in range(10):
        x, dc, t = random_state(rng), [rng.uniform(-0.3, 0.3) for _ in range(3)], rng.random()
        rhs = [d[0] for d in model.rhs(t, [[v] for v in x], dc)]
        assert field(x, dc, [md(t)] * 3, params) == pytest.approx(rhs, rel=1e-13, abs=1e-13)


def test_generated_angle_jets_equal_the_models_taylor_series():
    """The plant's outputs (sigma to sigma''', the generated angle_jets) equal the Taylor-series
    method on the model, with moments whose derivatives are not zero (sine, cosine, a pulse)."""
    rng = random.Random(5)
    params = NOMINAL.scaled(inertia=0.9, aero=1.2, control=1.1)
    moments = [Disturbance(sin_amp=800.0, sin_freq=2.0), Disturbance(cos_amp=300.0, cos_freq=3.0),
               Disturbance(const=100.0, pulse_amp=500.0, pulse_start=0.1, pulse_width=0.5)]
    model = Aircraft(params, moments)
    for _ in range(20):
        x, dc, t = random_state(rng), [rng.uniform(-0.3, 0.3) for _ in range(3)], rng.random()
        truth = model.taylor(t, x, dc, 3)[:3]
        for got, want in zip(model.angle_jets(t, x, dc), truth):
            assert got == pytest.approx(want, rel=1e-12, abs=1e-12)
    # the moments' derivatives matter: with the moments held constant sigma''' differs
    held = Aircraft(params, [Disturbance(const=m(0.3)) for m in moments])
    assert abs(held.angle_jets(0.3, x, dc)[0][3] - model.angle_jets(0.3, x, dc)[0][3]) > 1e-3


def _trajectory_mismatch(h):
    """Open loop, true = nominal, Md = 0, delta_c piecewise constant: the largest relative
    difference between the central difference of the plant's sigma'' and F + B delta_c."""
    rng = random.Random(11)
    model = Aircraft(NOMINAL, [Disturbance()] * 3)
    fl = FeedbackLinearization(NOMINAL)
    x, worst = [0.28, 0.05, 0.8, 0.0, 0.0, 0.0, -0.02, 0.01, -0.2], 0.0
    steps = int(round(0.04 / h))
    for block in range(10):
        dc = [rng.uniform(-0.3, 0.3) for _ in range(3)]
        xs = [x]
        for k in range(steps):
            xs.append(model.step(0.0, h, xs[-1], dc, 2))
        s2 = [[2 * j[2] for j in model.taylor(0.0, xk, dc, 2)[:3]] for xk in xs]
        for k in range(1, steps):
            F, B = fl.f_and_b(xs[k])
            pred = [F[i] + sum(B[i][j] * dc[j] for j in range(3)) for i in range(3)]
            fd = [(s2[k + 1][i] - s2[k - 1][i]) / (2 * h) for i in range(3)]
            worst = max(worst, max(abs(a - b) / (1 + abs(b)) for a, b in zip(fd, pred)))
        x = xs[-1]
    return worst


def test_sigma3_equals_F_plus_B_delta_c_on_a_simulated_trajectory():
    """The mismatch is the O(h^2) error of the central difference: measured 6.6e-5 at h = 1 ms,
    a quarter of that at 0.5 ms."""
    coarse, fine = _trajectory_mismatch(1e-3), _trajectory_mismatch(5e-4)
    assert coarse < 1e-4
    assert 3.5 < coarse / fine < 4.5


def test_near_90_deg_sideslip_is_a_clear_error():
    fl = FeedbackLinearization(NOMINAL)
    with pytest.raises(SingularLinearization, match=r"\|beta\| = 86.000 deg"):
        fl.f_and_b([0.2, math.radians(86.0), 0.0] + [0.0] * 6)
    with pytest.raises(SingularLinearization, match="singular"):
        solve3([[1, 2, 3], [2, 4, 6], [0, 1, 1]], [1, 2, 3])


def test_near_90_deg_sideslip_stops_the_cosimulation(built_fmus):
    sc = load("sec42_aircraft", stop=0.01)
    sc.components["plant"].parameters["beta_0"] = math.radians(88.0)
    for ch in CHANNELS:
        sc.components[f"ctl_{ch}"].parameters["x1d"] = \
            sc.components["plant"].parameters[f"{ch}_0"]
    with pytest.raises(cosim.SimulationError, match=r"'fl'.*beta.*88.000 deg.*singular"):
        cosim.simulate(sc)


@pytest.fixture(scope="module", params=["gauss-seidel", "jacobi"])
def run(request, built_fmus):
    return request.param, cosim_run("sec42_aircraft", algorithm=request.param)


def test_cosimulation_equals_monolithic_reference(run):
    algorithm, r = run
    mono = mono_run("sec42_aircraft", algorithm=algorithm)
    assert mono.names == r.names
    assert np.max(np.abs(mono.data - r.data)) == 0.0  # bit-identical


# measured max |error| over [T, 20 s], deg: Gauss-Seidel 2.1e-7 / 1.9e-7 / 1.8e-8; Jacobi (two
# steps of computation delay through the linearisation) 2.2e-6 / 2.0e-6 / 1.5e-7
RESIDUAL = {"gauss-seidel": 1e-6, "jacobi": 5e-6}


def test_errors_stay_inside_the_envelope_and_converge(run):
    """At every step |Delta1| < rho (both as the controllers saw them, in degrees); from T on
    inside rhoT = 0.3 deg; then towards zero."""
    algorithm, r = run
    t = r.column("time")
    for ch in CHANNELS:
        assert np.all(np.abs(r.column(f"ctl_{ch}.delta1")) < r.column(f"ctl_{ch}.rho"))
        err = r.column(f"plant.{ch}") * DEG - COMMANDS[ch]
        assert np.all(np.abs(err[t >= T]) < RHOT)
        assert np.max(np.abs(err[t >= T])) < RESIDUAL[algorithm], ch


# max |d - d_hat| over [T1, 20 s], deg/s^3, measured: Gauss-Seidel 0.048 / 0.039 / 0.013;
# Jacobi 0.098 / 0.039 / 1.87, the bank figure during a ~10 ms ringing of the control at
# t = 1.05 s as the bank error crosses zero (the lumped d contains the -30 % control
# effectiveness times u, which the observer, 2.5 steps behind, cannot follow); from 1.5 s on
# Jacobi equals Gauss-Seidel to 1e-4 (0.048 / 0.039 / 0.012).
OBSERVER = {"gauss-seidel": {"alpha": 0.06, "beta": 0.05, "bank": 0.02},
            "jacobi": {"alpha": 0.12, "beta": 0.05, "bank": 2.5}}
OBSERVER_LATE = {"alpha": 0.06, "beta": 0.05, "bank": 0.02}  # from 1.5 s, both algorithms


def test_observer_matches_the_true_lumped_disturbance_after_T1(run):
    """d_i = sigma_i''' - w_i from the plant's truth outputs, w_i the demand that acted over the
    step (delay_steps rows earlier under Jacobi): the sampling lag ~1.5 h |d'| (Gauss-Seidel)
    of a disturbance that varies up to ~30 deg/s^4 (mismatch x transient)."""
    algorithm, r = run
    t = r.column("time")
    sc = load("sec42_aircraft", algorithm=algorithm)
    for ch in CHANNELS:
        d = lumped_disturbance(r, ch, lag=sc.components[f"ctl_{ch}"].start("delay_steps"))
        err = np.abs(d - r.column(f"obs_{ch}.d_hat"))
        assert np.max(err[t >= T1]) < OBSERVER[algorithm][ch], ch
        assert np.max(err[t >= 1.5]) < OBSERVER_LATE[ch], ch
        assert np.max(np.abs(d[t >= T1])) > 10 * OBSERVER_LATE[ch]  # not a trivial disturbance


def test_rates_and_deflections_are_reported_and_bounded(run):
    """Measured: |wx|, |wy|, |wz| <= 10.5, 3.0, 4.8 deg/s; |dx|, |dy|, |dz| <= 29.6, 15.2, 25.0
    deg (Gauss-Seidel; Jacobi 10.6, 3.0, 4.8 and 30.0, 15.4, 25.5): the initial transient, with
    commands up to 47 deg."""
    _, r = run
    rates = [np.max(np.abs(r.column(f"plant.{w}"))) * DEG for w in ("wx", "wy", "wz")]
    servos = [np.max(np.abs(r.column(f"plant.{d}"))) * DEG for d in ("dx", "dy", "dz")]
    assert max(rates) < 12.0 and max(servos) < 32.0


def test_with_a_30_deg_deflection_limit_the_loop_still_converges(built_fmus):
    sc = load("sec42_aircraft", stop=4.0)
    sc.components["plant"].parameters["delta_max"] = math.radians(30.0)
    r = cosim.simulate(sc)
    t = r.column("time")
    assert np.max(np.abs(r.column("plant.dx"))) <= math.radians(30.0) + 1e-12
    for ch in CHANNELS:
        err = r.column(f"plant.{ch}") * DEG - COMMANDS[ch]
        assert np.all(np.abs(err[t >= T]) < RHOT)


def test_with_a_20_deg_limit_the_run_says_which_limit_broke_the_envelope(built_fmus):
    sc = load("sec42_aircraft", stop=4.0)
    sc.components["plant"].parameters["delta_max"] = math.radians(20.0)
    with pytest.raises(cosim.SimulationError) as info:
        cosim.simulate(sc)
    msg = str(info.value)
    assert "envelope" in msg and "t = 0.631" in msg
    assert "dx: servo limit active from t = 0 s" in msg
