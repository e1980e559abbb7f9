"""The C functions traced for the native AircraftPlant and FeedbackLinearization
(native_fmu/traced.py aircraft_functions, linearization_functions) equal the Python functions
the Python blocks run, bit for bit (==), on random states, commands, moments and vehicles."""

import math
import random

import pytest

from gptc import aircraft, aircraft_symbolic, linearization
from gptc.aircraft import Aircraft, AircraftParameters
from gptc.disturbance import Disturbance, harmonic
from gptc.events import Kick, ServoLimits
from native_fmu import traced
from traced_c import caller, library

SAMPLES = 200


@pytest.fixture(scope="module")
def compiled(tmp_path_factory):
    """Every traced function of the two blocks, compiled once."""
    fns = {f.name: f for f in traced.aircraft_functions() + traced.linearization_functions()}
    texts = {name: f.c() for name, f in fns.items()}
    lib = library({name: (text, fns[name].args, k) for name, (text, k) in texts.items()},
                  tmp_path_factory.mktemp("traced_aircraft"))

    def get(name):
        n_in = sum(1 if s is None else s for _, s in fns[name].args)
        return caller(lib, name, n_in, texts[name][1])
    return get


def vehicle(rng):
    return AircraftParameters().scaled(rng.uniform(0.7, 1.3), rng.uniform(0.7, 1.3),
                                       rng.uniform(0.7, 1.3))


def params(p):
    return [getattr(p, name) for name in aircraft_symbolic.PARAMS]


def state(rng):
    return ([rng.uniform(-1, 1), rng.uniform(-1.3, 1.3), rng.uniform(-3, 3)]
            + [rng.uniform(-2, 2) for _ in range(3)] + [rng.uniform(-0.3, 0.3) for _ in range(3)])


def moment(rng):
    return Disturbance(rng.uniform(-99, 99), rng.uniform(-9e3, 9e3), rng.uniform(0.1, 30),
                       rng.uniform(-3, 3), rng.uniform(-9e3, 9e3), rng.uniform(0.1, 30),
                       rng.uniform(-3, 3), rng.uniform(-9e3, 9e3), rng.uniform(0, 1),
                       rng.uniform(0, 1))


def test_the_plant_step_and_outputs_equal_the_python_plant(compiled):
    """RK4 sub-step times and states (gptc.aircraft.substep_times, rk4_substep), the published
    angles and derivatives (angle_derivatives of angle_jets) and the inertia check."""
    rng = random.Random(21)
    times, rk4, outputs = (compiled(n) for n in ("substep_times", "rk4_substep", "angle_outputs"))
    det, step_end = compiled("inertia_determinant"), compiled("step_end")
    code = aircraft_symbolic.load()
    for _ in range(SAMPLES):
        p, x, dc = vehicle(rng), state(rng), [rng.uniform(-0.3, 0.3) for _ in range(3)]
        t, h, n = rng.uniform(0, 9), rng.choice([1e-3, rng.uniform(1e-5, 0.1)]), rng.randint(1, 7)
        k = rng.randrange(n)
        assert times([t, h, n, k]) == aircraft.substep_times(t, h, n, k)
        md = [[rng.uniform(-5e3, 5e3) for _ in range(3)] for _ in range(3)]
        dt = h / n
        assert rk4([*params(p), dt, *x, *dc, *md[0], *md[1], *md[2]]) == aircraft.rk4_substep(
            code.vector_field, p, dt, x, dc, *md)
        moments = [moment(rng) for _ in range(3)]
        model = Aircraft(p, moments)
        mdj = [v for m in moments for v in m.jet(t, 2)]
        assert outputs([*x, *dc, *mdj, *params(p)]) == [
            v for row in aircraft.angle_derivatives(model.angle_jets(t, x, dc)) for v in row]
        assert det([p.Jxx, p.Jxy, p.Jyy]) == [p.Jxx * p.Jyy - p.Jxy ** 2]
        assert step_end([t, h]) == [t + h]
    # the whole Aircraft.step, sub-step by sub-step, with the moments the glue evaluates
    model = Aircraft(p, moments)
    x1 = list(x)
    for k in range(n):
        dt, *ts = times([t, h, n, k])
        x1 = rk4([*params(p), dt, *x1, *dc, *(m(tk) for tk in ts for m in moments)])
    assert x1 == model.step(t, h, x, dc, n)


def test_the_moments_equal_gptc_disturbance(compiled):
    """Each harmonic term of Disturbance.__call__ (k = 0) and .jet (k = 1, 2) and the pulse."""
    rng = random.Random(5)
    end, add = compiled("md_pulse_end"), compiled("md_add_pulse")
    for _ in range(SAMPLES):
        d, amp, freq, phase, t = (rng.uniform(-9e3, 9e3), rng.uniform(-9e3, 9e3),
                                  rng.uniform(0.01, 40), rng.uniform(-4, 4), rng.uniform(0, 20))
        for wave in ("sin", "cos"):
            for k in range(3):
                assert compiled(f"md_{wave}_k{k}")([d, amp, freq, phase, t]) == [
                    harmonic(d, wave, amp, freq, phase, t, k)]
        m = moment(rng)
        tp = m.pulse_start + rng.uniform(0, 1.1) * m.pulse_width
        window = m.pulse_start <= tp < end([m.pulse_start, m.pulse_width])[0]
        glue = Disturbance(m.const, pulse_amp=m.pulse_amp, pulse_start=m.pulse_start,
                           pulse_width=m.pulse_width)
        assert (add([m.const, m.pulse_amp])[0] if window else m.const) == glue(tp)


def test_the_events_equal_gptc_events(compiled):
    """Kick.due's threshold and Kick.apply; ServoLimits' rate step and rate limit."""
    rng = random.Random(8)
    threshold, jump = compiled("kick_threshold"), compiled("kick_apply")
    step_max, offset, limited = (compiled(n) for n in ("servo_step_max", "servo_offset",
                                                       "servo_rate_limited"))
    for _ in range(SAMPLES):
        time, h = rng.uniform(0, 5), rng.uniform(1e-4, 0.1)
        t = time - h / 2 + rng.choice([-1e-16, 0.0, 1e-16, -0.3])
        kick = Kick(time, [rng.uniform(-1, 1) for _ in range(6)] + [0.0] * 3)
        assert (t >= threshold([time, h])[0]) == kick.due(t, h)
        x = state(rng)
        x[7] = -0.0
        assert [math.copysign(1, v) for v in jump(x + kick.dx)] == [
            math.copysign(1, v) for v in Kick(time, kick.dx).apply(x)]
        assert jump(x + kick.dx) == Kick(time, kick.dx).apply(x)
        rate, tau = rng.uniform(0.1, 9), rng.uniform(0.01, 0.2)
        limits = ServoLimits(0.0, rate, tau)
        assert step_max([rate, tau]) == [limits.step_max]
        cmd, delta = rng.uniform(-1, 1), rng.uniform(-1, 1)
        off = offset([cmd, delta])[0]
        clamped = max(-limits.step_max, min(limits.step_max, off))
        assert limited([delta, clamped]) == limits.apply([cmd], [delta], 0.0)[0]


def test_the_linearisation_equals_gptc_linearization(compiled):
    """F and B (eq. 7), the singularity test of solve3 and delta_c = B^-1 (w - F) (eq. 8)."""
    rng = random.Random(13)
    fb, det3, command = compiled("f_and_b"), compiled("determinant3"), compiled("servo_commands")
    for _ in range(SAMPLES):
        p, x, w = vehicle(rng), state(rng), [rng.uniform(-50, 50) for _ in range(3)]
        model = linearization.FeedbackLinearization(p)
        F, B = model.f_and_b(x)
        out = fb([*x, *params(p)])
        assert out == F + [v for row in B for v in row]
        Bf = out[3:]
        det, bound = det3(Bf)
        assert (det, bound) == linearization.determinant3(B)
        assert abs(det) > bound
        assert command([*Bf, *w, *F, det]) + F == [v for part in model.delta_c(x, w)
                                                  for v in part]
    singular = [[1.0, 2.0, 3.0], [2.0, 4.0, 6.0], [1.0, 1.0, 1.0]]
    det, bound = det3([v for row in singular for v in row])
    assert not abs(det) > bound
    with pytest.raises(linearization.SingularLinearization):
        linearization.solve3(singular, [1.0, 2.0, 3.0])
