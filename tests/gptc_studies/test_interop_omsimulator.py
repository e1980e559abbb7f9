"""OMSimulator as a test host (issue 18, item 6): our SSP export of both loops run by
OMSimulator 3.0 through gptc hosts (a Lua script: import, result file, stop time, the
master, simulate).  Skipped when ``OMSimulator`` is not on PATH (it is not a PyPI package;
../shared/tools/build_omsimulator.sh builds it in about 10-30 minutes).

- its fixed-step master (Jacobi) equals our master's Jacobi run to 1e-9 (chain; measured
  5.0e-12 to 5.0e-10 from run to run, in the transient of x3, about 27) and 1e-8 (aircraft;
  5.0e-9, the bank controller's u of about 1e3 at 0.24 s) at every communication point but the
  last (OMSimulator accumulates t + h, so d(t) differs in the last bits): it lands on the stop
  time with a step of about 1e-13 s, after which the blocks report the estimate and control of
  one more step (both within the claims).  It keeps
  the paper's claims, also over 10.0005 s (a last step of 0.5 ms), and the observer's estimate
  has no spike at the end;
- its variable-step master (``oms_solver_wc_mav``: steps from 1e-6 s to h, each tried and, when a
  connection's value changes by more than its tolerance over it, undone with fmi2SetFMUstate and
  tried shorter) runs the chain over the full horizon and keeps the claims.  (OMSimulator 3.0
  reads an uninitialised member, ``SystemWC::mav_doDoubleStep``, shadowed by a local in
  ``SystemWC::initialize``: valgrind, "Conditional jump or move depends on uninitialised value(s)
  at oms::SystemWC::doStep"; about one run in five then does double steps and takes some
  400 000 steps instead of 10 000.  The claims hold either way.)
- the native blocks (scenarios/*_native.json) give the Python blocks' results bit for bit in its
  fixed-step master (the chain; the aircraft is slow: the Python aircraft takes some 40 s)."""

from pathlib import Path

import numpy as np
import pytest

import claims
from runs import _shared_result, cosim_run

ROOT = Path(__file__).resolve().parents[2]
from gptc_studies.interop import hosts

pytestmark = pytest.mark.skipif(hosts.omsimulator() is None,
                                reason="OMSimulator is not on PATH (see "
                                       "../shared/tools/build_omsimulator.sh)")
SCENARIOS = ROOT / "scenarios"


def run(name, variable=False, stop=None):
    sc = hosts.load(SCENARIOS / f"{name}.json", algorithm="jacobi")
    return hosts.run_omsimulator(sc, variable=variable, stop=stop)


def fixed_step_run(name):
    """run(name), once per test session (shared by the test processes)."""
    return _shared_result(f"omsimulator:{name}", lambda: run(name))


@pytest.mark.parametrize("name, bound", [("sec41_case_a", 1e-9), ("sec42_aircraft", 1e-8)])
def test_the_fixed_step_master_equals_our_jacobi_run_and_keeps_the_claims(name, bound,
                                                                          built_fmus):
    r = fixed_step_run(name)
    ref = cosim_run(name, algorithm="jacobi")
    assert r.names == ref.names and r.data.shape == ref.data.shape
    assert np.max(np.abs(r.data[:, 0] - ref.data[:, 0])) < 1e-9
    diff = np.abs(r.data[:-1, 1:] - ref.data[:-1, 1:])
    worst = np.unravel_index(diff.argmax(), diff.shape)
    assert diff.max() < bound, (diff.max(), r.names[worst[1] + 1], r.data[worst[0], 0])
    (claims.chain_claims if name == "sec41_case_a" else claims.aircraft_claims)(r, "jacobi")


@pytest.mark.parametrize("name", ["sec41_case_a",
                                  pytest.param("sec42_aircraft", marks=pytest.mark.slow)])
def test_the_native_blocks_give_the_python_blocks_results(name, built_fmus):
    python, native = fixed_step_run(name), fixed_step_run(f"{name}_native")
    assert native.names == python.names and np.array_equal(native.data, python.data)


def test_a_stop_time_that_is_not_a_multiple_of_the_step(built_fmus):
    r = run("sec41_case_a", stop=10.0005)
    t = r.column("time")
    assert t[-1] == 10.0005 and abs(t[-1] - t[-2] - 0.0005) < 1e-12
    claims.chain_claims(r, "jacobi")


def test_its_last_step_of_a_few_ulp_leaves_no_spike(built_fmus):
    """d_hat at 10 s was 424 (against d = -0.54) before the observer closed each interval
    with its own length."""
    r = fixed_step_run("sec41_case_a")
    err = np.abs(r.column("plant.d") - r.column("observer.d_hat"))
    assert err[-1] < 1.6e-3 and np.max(err[r.column("time") >= claims.T1]) < 1.6e-3


def test_the_variable_step_master_runs_the_full_horizon_and_keeps_the_claims(built_fmus):
    r = run("sec41_case_a", variable=True)
    t = r.column("time")
    steps = np.diff(t)
    assert t[-1] == 10.0 and steps.min() >= 1e-6 * (1 - 1e-9) and steps.max() <= 1e-3 * (1 + 1e-9)
    claims.chain_claims(r, "jacobi")
