import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from master import build  # noqa: E402


@pytest.fixture(autouse=True, scope="session")
def keep_fmu_libraries_loaded():
    """fmpy.simulate_fmu unloads the FMU's library after the run; for pythonfmu libraries that
    crashes the next garbage collection of the process (see master.cosim).  The tests run many
    FMUs in one process, so they keep libraries loaded, as the master does."""
    from fmpy.fmi1 import _FMU

    original = _FMU.freeLibrary
    _FMU.freeLibrary = lambda self: None
    yield
    _FMU.freeLibrary = original


@pytest.fixture(scope="session")
def built_fmus():
    """The FMUs in fmus/, which must be built from the current sources."""
    stale = build.stale_fmus()
    if stale:
        pytest.fail("FMUs not built from the current sources (run python master/build.py): "
                    + "; ".join(stale.values()))
    return ROOT / "fmus"


_EXIT_STATUS = []


def pytest_sessionfinish(session, exitstatus):
    _EXIT_STATUS.append(int(exitstatus))


@pytest.hookimpl(trylast=True)
def pytest_unconfigure(config):
    """Leave without interpreter finalisation once pytest has reported: a process that ran
    several pythonfmu co-simulations can abort in the FMU libraries' C++ static destructors at
    exit ("corrupted double-linked list", about one exit in six; see master/process.py)."""
    if _EXIT_STATUS:
        from master.process import hard_exit

        hard_exit(_EXIT_STATUS[-1])
