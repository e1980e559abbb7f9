"""Any step a host chooses (issue 18, item 3): FMI 2.0 lets a host pick every
communicationStepSize > 0, and third-party hosts do (OMSimulator ends on a step of a few ulp to
land on the stop time, its variable-step master and error-controlled masters retry rejected
steps after fmi2SetFMUstate).  The Sec. 4.1 loop under a Jacobi master (tests/variable_steps.py)
with such patterns keeps the paper's claims (tests/claims.py), and the observer's estimate has
no spike at a short last step: the observer closes each sample interval with its own length
(gptc/observer.py, observer_fmu/), the delay compensation predicts over the step being taken
(gptc/timing.py)."""

import numpy as np
import pytest

import claims
import variable_steps
from runs import load

H = 1e-3


@pytest.fixture(scope="module")
def jacobi(built_fmus):
    return load("sec41_case_a", algorithm="jacobi")


def observer_error(r, after=claims.T1):
    t = r.column("time")
    return np.abs(r.column("plant.d") - r.column("observer.d_hat"))[t >= after]


def test_random_steps_between_half_and_one_and_a_half_h_keep_the_claims(jacobi):
    """Steps drawn from [0.5 h, 1.5 h]: inside rho at every point, inside rhoT from T, converged
    (the Jacobi residual bound), the observer within the bound of fixed steps scaled by the
    longest step (its lag is h |d'| / 2 plus a step of Jacobi delay)."""
    steps = variable_steps.random_steps(H, 10.0, seed=1)
    assert min(steps[:-1]) >= 0.5 * H and max(steps) <= 1.5 * H
    r = variable_steps.run(jacobi, steps)
    assert abs(r.column("time")[-1] - 10.0) < 1e-12
    claims.chain_claims(r, "jacobi", observer_bound=1.6e-3 * 1.5)


def test_a_stop_time_that_is_not_a_multiple_of_h(jacobi):
    """10.0005 s with h = 1 ms: a last step of 0.5 ms; the claims hold and the last estimate is
    as good as the ones before it."""
    steps = [H] * 10000 + [0.0005]
    r = variable_steps.run(jacobi, steps)
    claims.chain_claims(r, "jacobi")
    err = observer_error(r)
    assert err[-1] <= 1.1 * np.max(err[-1000:-1])


def test_a_last_step_of_a_few_ulp_leaves_the_estimate_alone(jacobi):
    """OMSimulator's way to land on 10 s: steps of h accumulated as t + h, then 10 - t (about
    1e-13 s).  The estimate reported at the end is the one that closed the last full interval,
    held over the tiny step: it moves from the one before by what any step moves it, and stays
    within the fixed-step bound (it jumped from -0.54 to 424 when the observer took the tiny
    step for the elapsed interval)."""
    steps, t = [], 0.0
    while t + H <= 10.0:
        steps.append(H)
        t += H
    steps.append(10.0 - t)
    assert 0 < steps[-1] < 1e-12
    r = variable_steps.run(jacobi, steps)
    d_hat = r.column("observer.d_hat")
    claims.chain_claims(r, "jacobi")
    assert abs(d_hat[-1] - d_hat[-2]) < 1e-3 and np.max(observer_error(r)) < 1.6e-3


def test_a_step_retried_after_set_fmu_state_gives_the_result_of_that_step_alone(jacobi):
    """An error-controlled master tries a step, puts every FMU back with fmi2SetFMUstate and
    takes a shorter one: the result is the run without the tries, bit for bit."""
    steps = variable_steps.random_steps(H, 0.5, seed=2)
    retries = {k: 2 * h for k, h in enumerate(steps) if k % 7 == 3 or k < 3}  # (the first
    # steps too: a state from before the blocks' delay lines fill, restored after they did)
    plain = variable_steps.run(jacobi, steps)
    tried = variable_steps.run(jacobi, steps, retries)
    assert len(retries) > 50 and np.array_equal(plain.data, tried.data)
