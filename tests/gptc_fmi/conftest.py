"""Fixtures of the FMI boundary tests (test_fmu_boundary.py, test_boundary_fuzz.py): every
project FMU extracted once per module into a folder whose name holds 'é', '#', '%20' and a
space (so every resource URI needs percent-encoding), and one child process per FMU that makes
the calls (tests/boundary_fuzz.py)."""

from pathlib import Path

import pytest
from fmpy import extract

import boundary_fuzz


@pytest.fixture(scope="module")
def models(built_fmus, tmp_path_factory):
    """{FMU name: boundary_fuzz.Model} of the extracted FMUs."""
    root = tmp_path_factory.mktemp("boundary") / "odd é#%20 name with space"
    root.mkdir()
    return {n: boundary_fuzz.Model.read(n, Path(extract(str(built_fmus / f"{n}.fmu"),
                                                        str(root / n))))
            for n in boundary_fuzz.NAMES}


@pytest.fixture(scope="module")
def children(models):
    """name -> the module's child process for that FMU (started on first use, closed after)."""
    kids = {}
    yield lambda name: kids.setdefault(name, boundary_fuzz.ChildProcess(models[name]))
    for kid in kids.values():
        kid.close()
