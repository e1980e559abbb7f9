"""The paper's claims as assertions on a result, shared by the tests of our master and of the
third-party hosts.  The envelope and the settling bound are written here from the paper's
equations (eq. 16, Lemma 1), not taken from the code under test; the bounds are those measured
in our own runs (tests/gptc_studies/test_paper_claims.py, tests/gptc/test_aircraft.py), per stepping."""

import math

import numpy as np

RHO0, RHOT, T = 5.0, 0.1, 3.0                                      # Table 1
T1, ALPHA1, P1, Q1, MU1, E_HAT0 = 1.0, 0.2, 2.0, 1.0, 1.0, 1.0     # the observer, e_hat0
DEG = 180.0 / math.pi


def envelope(t, rho0=RHO0, rhoT=RHOT, T_=T):
    """Eq. 16: rho(t) = (rho0 - rhoT) exp(-T t / (T - t)) + rhoT for t < T, rhoT after."""
    t = np.asarray(t, dtype=float)
    inside = t < T_
    mu = np.where(inside, T_ * t / np.where(inside, T_ - t, 1.0), np.inf)
    return (rho0 - rhoT) * np.exp(-mu) + rhoT


def lemma1_settling_time(e0, alpha, T_, p, q, mu):
    """The settling time of e' = u_pt(e) from e0 (N = 1): Lemma 1 with equality, solved in closed
    form for z = V^(alpha/2), V = e^2/2: t_s = (2T/pi) (1 - sqrt(p) / (sqrt(p) + mu sqrt(q)
    V0^(alpha/2))) < T."""
    v0 = e0 * e0 / 2.0
    return 2 * T_ / math.pi * (1 - math.sqrt(p) / (math.sqrt(p)
                                                   + mu * math.sqrt(q) * v0 ** (alpha / 2)))


# Sec. 4.1: max |x1| after T, measured 6.8e-11 (Gauss-Seidel), 7.6e-10 (Jacobi: the estimate
# it cancels d with is one step older)
CHAIN_RESIDUAL = {"gauss-seidel": 1e-9, "jacobi": 2e-9}


def chain_claims(r, algorithm, observer_bound=1.6e-3):
    """Sec. 4.1 case (a)/(b) (Table 1): inside rho at every step (max ratio < 0.75), inside rhoT
    from T, |x1| < 1e-6 for good before T, the residual after T, |d - d_hat| < observer_bound
    after T1 (1.6e-3 for h = 1 ms)."""
    t, x1 = r.column("time"), r.column("plant.x1")
    rho = envelope(t)
    assert np.all(np.abs(x1) < rho)
    assert np.max(np.abs(x1) / rho) < 0.75
    assert np.all(np.abs(x1[t >= T]) < RHOT)
    assert t[np.nonzero(np.abs(x1) >= 1e-6)[0][-1] + 1] < T
    assert np.max(np.abs(x1[t >= T])) < CHAIN_RESIDUAL[algorithm]
    d, d_hat = r.column("plant.d"), r.column("observer.d_hat")
    assert np.max(np.abs(d - d_hat)[t >= T1]) < observer_bound


COMMANDS = {"alpha": 15.0, "beta": 0.0, "bank": 45.0}  # deg (scenarios/sec42_aircraft.json)
AIRCRAFT_RHO0, AIRCRAFT_RHOT = 5.0, 0.3                 # Table 3, deg
# max |error| over [T, 20 s], deg: Gauss-Seidel 2.1e-7 / 1.9e-7 / 1.8e-8; Jacobi (two steps of
# computation delay through the linearisation) 2.2e-6 / 2.0e-6 / 1.5e-7
AIRCRAFT_RESIDUAL = {"gauss-seidel": 1e-6, "jacobi": 5e-6}


def aircraft_claims(r, algorithm):
    """Sec. 4.2: every channel's attitude error (from the plant, in degrees) inside the
    envelope of eq. 16 (Table 3) at every step, inside rhoT from T, and the residual after T."""
    t = r.column("time")
    rho = envelope(t, AIRCRAFT_RHO0, AIRCRAFT_RHOT)
    for ch, command in COMMANDS.items():
        err = r.column(f"plant.{ch}") * DEG - command
        assert np.all(np.abs(err) < rho), ch
        assert np.all(np.abs(err[t >= T]) < AIRCRAFT_RHOT), ch
        assert np.max(np.abs(err[t >= T])) < AIRCRAFT_RESIDUAL[algorithm], ch
