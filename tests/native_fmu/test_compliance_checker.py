"""The FMU Compliance Checker (modelica-tools' FMUChecker, ``fmuCheck.linux64``; issue 21) on
every native FMU: ``fmuCheck.linux64 -l 3 -h 0.001`` (log level warnings, 1 ms communication
steps over the FMU's default experiment), with neither LD_PRELOAD nor PYTHONPATH, reports 0
warnings and 0 errors, from the checker and from the FMU, and its result CSV is byte for byte
the one it writes for the Python FMU of the same name (ChainPlant for CChainPlant).

Skipped when ``fmuCheck.linux64`` is not on PATH (it is not a PyPI package: docs/interop.md
says how it was built here, FMUChecker's master with FMI Library 2.0.3).  Measured: about 2 s
of CPU in all, most of it the Python ChainPlant's 10 000 steps.
"""

import os
import re
import shutil
import subprocess

import pytest

from native_fmu import catalog

CHECKER = shutil.which("fmuCheck.linux64")
pytestmark = pytest.mark.skipif(CHECKER is None, reason="fmuCheck.linux64 (the FMU Compliance "
                                "Checker) is not on PATH; see docs/interop.md")
#: (native FMU, the Python FMU it replaces), relative to fmus/
PAIRS = [(f"native/{b.name}.fmu", f"{b.name}.fmu") for b in catalog.BLOCKS] \
    + [("CChainPlant.fmu", "ChainPlant.fmu")]
#: the checker's summary: what the FMU logged at warning level and above, then its own counts
SUMMARY = re.compile(r"FMU reported:\s+(\d+) warning\(s\) and error\(s\)\s+Checker reported:"
                     r"\s+(\d+) Warning\(s\)\s+(\d+) Error\(s\)")


def check(fmu, folder):
    """fmuCheck.linux64 -l 3 -h 0.001 on ``fmu`` in ``folder`` (its CSV and unpacked FMU go
    there), without LD_PRELOAD and PYTHONPATH: (FMU-reported, checker warnings, checker errors),
    the result CSV's bytes and the checker's output."""
    folder.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", "PYTHONPATH")}
    proc = subprocess.run([CHECKER, "-l", "3", "-h", "0.001", "-t", str(folder), "-o",
                           str(folder / "out.csv"), str(fmu)], cwd=folder, env=env,
                          capture_output=True, text=True, timeout=120)
    log = proc.stdout + proc.stderr
    found = SUMMARY.search(log)
    assert proc.returncode == 0 and found, log
    return tuple(int(n) for n in found.groups()), (folder / "out.csv").read_bytes(), log


@pytest.mark.parametrize("native, python", PAIRS, ids=[n for n, _ in PAIRS])
def test_the_checker_is_clean_on_every_native_fmu_and_gives_the_python_fmus_result(
        built_fmus, tmp_path, native, python):
    counts, csv, log = check(built_fmus / native, tmp_path / "native")
    assert counts == (0, 0, 0), log
    assert csv.count(b"\n") == 502  # the header, t = 0 and its default 500 output points
    assert check(built_fmus / python, tmp_path / "python")[1] == csv
