"""The master: co-simulation equals the monolithic reference; the Gauss-Seidel and Jacobi
sweeps read exactly the values they are documented to read; results are fmpy-readable CSV."""

import numpy as np
import pytest
from fmpy.util import read_csv as fmpy_read_csv

from master import cosim, results

from runs import cosim_run, load, mono_run


@pytest.mark.parametrize("case", ["sec41_case_a", "sec41_case_b"])
def test_cosimulation_equals_monolithic_reference(built_fmus, case):
    co = cosim_run(case)
    mono = mono_run(case)
    assert co.names == mono.names
    for name in ("plant.x1", "plant.x2", "plant.x3", "controller.u", "observer.d_hat"):
        assert np.max(np.abs(co.column(name) - mono.column(name))) == 0.0, name
    assert np.max(np.abs(co.data - mono.data)) == 0.0  # bit-identical, time column included


IO = ("controller.u", "controller.u_cmd", "observer.d_hat", "plant.u", "observer.u",
      "controller.d_hat", "plant.x3", "observer.x_n")

_rows_equal = np.array_equal


def test_gauss_seidel_reads_fresh_values_in_order(built_fmus):
    """Order observer, controller, plant: the plant gets this sweep's u_cmd, the controller this
    sweep's d_hat, the observer the previous sweep's u and the x_n of the communication point."""
    r = cosim_run("sec41_case_a", record=IO)
    c = r.column
    assert _rows_equal(c("plant.u")[1:], c("controller.u_cmd")[1:])
    assert _rows_equal(c("controller.d_hat")[1:], c("observer.d_hat")[1:])
    assert _rows_equal(c("observer.u")[1:], c("controller.u")[:-1])
    assert _rows_equal(c("observer.x_n")[1:], c("plant.x3")[:-1])


def test_jacobi_reads_previous_communication_point(built_fmus):
    """Every connection is one communication step late (what the blocks' derived delays
    compensate, see tests/gptc/test_timing.py)."""
    r = cosim_run("sec41_case_a", algorithm="jacobi", record=IO, stop=0.05)
    c = r.column
    for dst, src in (("plant.u", "controller.u_cmd"), ("controller.d_hat", "observer.d_hat"),
                     ("observer.u", "controller.u"), ("observer.x_n", "plant.x3")):
        assert _rows_equal(c(dst)[1:], c(src)[:-1]), dst
    gs = cosim_run("sec41_case_a", record=IO, stop=0.05)
    assert not np.array_equal(gs.column("plant.x3"), c("plant.x3"))


def test_jacobi_without_the_delay_compensation_breaks_the_loop(built_fmus):
    """Why the blocks have timing parameters: under Jacobi with delay_steps = u_delay = 0 (the
    Gauss-Seidel values) the observer attributes every control increment to the disturbance
    and the high-gain loop leaves the envelope at t = 0.084 s (h = 1 ms)."""
    sc = load("sec41_case_a", algorithm="jacobi", stop=0.2)
    sc.components["controller"].parameters["delay_steps"] = 0
    sc.components["observer"].parameters["u_delay"] = 0
    with pytest.raises(cosim.SimulationError, match="controller.*envelope") as info:
        cosim.simulate(sc)
    assert info.value.partial.data[-1, 0] == pytest.approx(0.084)


def test_csv_is_readable_by_fmpy(built_fmus, tmp_path):
    r = cosim_run("sec41_case_a")
    path = results.write_csv(r, tmp_path / "a.csv")
    traj = fmpy_read_csv(path)
    assert list(traj.dtype.names) == r.names
    for i, name in enumerate(r.names):
        assert np.array_equal(traj[name], r.data[:, i])
