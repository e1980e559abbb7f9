import os
from pathlib import Path

import pytest

import shared

ROOT = Path(__file__).resolve().parent.parent
from gptc_studies import build
from native_fmu import catalog


@pytest.fixture(scope="session", autouse=True)
def shared_folder(tmp_path_factory):
    """The folder where this session's processes share what they compute once (tests/shared.py):
    under pytest-xdist the run's folder that holds every worker's basetemp, else the basetemp."""
    base = tmp_path_factory.getbasetemp()
    shared.BASE = base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base
    return shared.BASE


@pytest.fixture(scope="session")
def built_fmus():
    """The FMUs in fmus/ and fmus/native/, which must be built from the current sources."""
    stale = {**build.stale_fmus(), **catalog.stale(ROOT / "fmus", ROOT / "fmus" / "native")}
    if stale:
        pytest.fail("FMUs not built from the current sources (run gptc build): "
                    + "; ".join(stale.values()))
    return ROOT / "fmus"
