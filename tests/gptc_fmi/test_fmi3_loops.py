"""The Sec. 4.1 and Sec. 4.2 loops built from the FMI 3.0 blocks (fmus/fmi3/: n a structural
parameter, the chain states arrays), and mixed with FMI 2.0 blocks, equal the FMI 2.0 loops bit
for bit (issue 22, item 3): the same blocks, the master steps both standards alike.  The
columns of an array element ("plant.x[1]") are those of the FMI 2.0 scalar ("plant.x1")."""

import re

import numpy as np
import pytest

import runs


def _as_fmi2(name: str) -> str:
    """The FMI 2.0 column of an FMI 3.0 element column: x[k] -> xk, x1d_d[k] -> x1d_dk."""
    return re.sub(r"\.(x|x1d_d)\[(\d)\]$", r".\1\2", name)


def _max_difference(fmi2, other) -> float:
    names = [_as_fmi2(n) for n in other.names]
    assert sorted(names) == sorted(fmi2.names) and other.data.shape == fmi2.data.shape
    return float(np.max(np.abs(fmi2.data - other.data[:, [names.index(n) for n in fmi2.names]])))


@pytest.mark.parametrize("variant", ["sec41_case_a_fmi3", "sec41_case_a_mixed"])
@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_the_sec41_loop_of_fmi3_blocks_equals_the_fmi2_loop(built_fmus, variant, algorithm):
    """Over 4 s (past T = 3): every FMI 3.0 block, or the FMI 3.0 controller among FMI 2.0
    blocks (element connections plant.x1 -> controller.x[1])."""
    fmi2 = runs.cosim_run("sec41_case_a", stop=4.0, algorithm=algorithm)
    assert _max_difference(fmi2, runs.cosim_run(variant, stop=4.0, algorithm=algorithm)) == 0.0


def test_the_sec42_loop_of_fmi3_blocks_equals_the_fmi2_loop(built_fmus):
    """The aircraft over 1 s, all eight blocks FMI 3.0 (the controllers' inputs arrays)."""
    fmi2 = runs.cosim_run("sec42_aircraft", stop=1.0)
    assert _max_difference(fmi2, runs.cosim_run("sec42_aircraft_fmi3", stop=1.0)) == 0.0
