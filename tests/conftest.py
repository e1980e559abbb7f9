import os
import shutil
import subprocess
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


@pytest.fixture(scope="session")
def native_host(tmp_path_factory):
    """native_fmu/native_host.c (a minimal FMI 2.0 C host) compiled for this machine."""
    cc = os.environ.get("CC") or shutil.which("gcc") or shutil.which("cc")
    if not cc:
        pytest.fail("no C compiler (gcc or cc) found: it also builds the FMUs")
    exe = tmp_path_factory.mktemp("native_host") / "native_host"
    proc = subprocess.run([cc, "-O1", "-Wall", "-Wextra", "-o", str(exe),
                           str(ROOT / "native_fmu" / "native_host.c"), "-ldl"],
                          capture_output=True, text=True)
    assert proc.returncode == 0 and not proc.stderr.strip(), proc.stderr
    return exe
