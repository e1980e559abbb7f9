"""Processes that ran our FMUs end by normal interpreter finalisation (issue 18, item 2).

pythonfmu 0.7's library corrupted the heap at every exit of a process that had instantiated one
of its FMUs: its ``__attribute__((destructor))`` reset a static ``std::shared_ptr`` that the C++
runtime had already destroyed (valgrind: "Invalid read of size 4 at finalizePythonInterpreter
... by _dl_fini; Address is 8 bytes inside a block of size 128 free'd"), and some exits aborted
with "corrupted double-linked list" (SIGABRT).  The FMUs now run on the front library alone
(fmu_front/), which registers no destructor, and nothing in the project leaves with
``os._exit`` any more.

Twenty-four processes: with pythonfmu's library 2 of 40 idle processes aborted and 13 of 24 on a
loaded machine (the suite's other worker keeps it loaded), so 24 processes would have caught it
with probability 1 - (1 - 13/24)^24 > 0.9999 (and 0.71 at the idle rate).  Marked slow (a soak
of 24 processes, about 15 s of CPU): CI runs it (``pytest -m slow``), the README's test command
does not."""

import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PROCESSES = 24

SCRIPT = """
import sys
sys.path[:0] = [{root!r}, {root!r} + "/tests"]
from fmpy import simulate_fmu
from master import cosim
from runs import load

for stop in (0.1, 0.05):
    cosim.simulate(load("sec41_case_a", stop=stop))
for name in ("PTObserver", "ChainPlant", "PTObserver"):  # one FMU twice
    simulate_fmu({fmus!r} + "/" + name + ".fmu", stop_time=0.05)
print("ran")
"""


def _one(script):
    return subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=300, cwd=ROOT)


@pytest.mark.slow
def test_processes_that_ran_cosimulations_and_simulate_fmu_exit_normally(built_fmus):
    script = SCRIPT.format(root=str(ROOT), fmus=str(built_fmus))
    with ThreadPoolExecutor(max_workers=2) as pool:
        runs = list(pool.map(_one, [script] * PROCESSES))
    failed = [(p.returncode, p.stderr[-500:]) for p in runs
              if p.returncode != 0 or p.stdout.strip() != "ran"]
    assert failed == [], f"{len(failed)} of {PROCESSES} processes failed: {failed[:3]}"


def test_nothing_leaves_without_interpreter_finalisation():
    """No os._exit in the project's code: every process ends normally (the signal exits of
    master/run.py included)."""
    users = [str(p.relative_to(ROOT)) for folder in ("master", "gptc_studies", "tests", "benchmarks",
                                                     "gptc", "gptc_fmi", "fmu_front", "native_fmu",
                                                     "cplant_fmu")
             for p in (ROOT / folder).rglob("*.py")
             if "os." + "_exit(" in p.read_text()]
    assert users == []
