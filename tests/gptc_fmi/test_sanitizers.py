"""The FMU boundary under gcc's sanitizers (issue 18, item 5): the front library and the C plant
built with ``-fsanitize=address,undefined``, then the C host loop (native_fmu/native_host.c, itself
instrumented) and the boundary fuzzer (tests/boundary_fuzz.py, its child process with the
AddressSanitizer runtime preloaded) against that build.  Any invalid read or write, double free,
leak of the C code (in the C host) or undefined behaviour stops the process with a report and a
non-zero status, which fails the test.

Skipped with the reason when the compiler cannot build with the sanitizers (no libasan).  Marked
slow (the instrumented build and runs take about 20 s of CPU): CI runs it (``pytest -m slow``),
the README's test command does not."""

import os
import subprocess
import sys
from pathlib import Path

import pytest
from fmpy import extract

import boundary_fuzz as bf  # noqa: E402
import shared

from fuzz_budget import budget  # noqa: E402
from gptc_studies import build  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
from cplant_fmu import build_cplant

SANITIZE = ["-fsanitize=address,undefined", "-fno-omit-frame-pointer", "-g"]
EXAMPLES = budget("sanitized")
REPORTS = ("ERROR: AddressSanitizer", "ERROR: LeakSanitizer", "runtime error:")


def _runtime(name: str):
    cc = build_cplant.compiler()
    path = subprocess.run([cc, f"-print-file-name={name}"], capture_output=True,
                          text=True).stdout.strip()
    return path if path and os.path.isabs(path) and os.path.exists(path) else None


pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(sys.platform != "linux" or os.uname().machine != "x86_64",
                       reason="the FMUs' binaries are built for linux64 only"),
    pytest.mark.skipif(_runtime("libasan.so") is None,
                       reason="the C compiler has no AddressSanitizer runtime (libasan)"),
]


def _env(**extra):
    env = {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", "PYTHONPATH")}
    env.update(UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1", **extra)
    return env


def build_sanitized(folder: Path) -> Path:
    """folder/fmus: every FMU of the project, its binary built with the sanitizers (the front
    library and the C plant)."""
    front = build.build_front.compile_library(folder / "front.so", SANITIZE)
    fmus = folder / "fmus"
    fmus.mkdir()
    for block in build.BLOCKS:
        build.build(block, fmus, front)
    build_cplant.build(fmus, SANITIZE)
    return fmus


def child_env() -> dict:
    """The environment of a Python process that loads the sanitized FMUs: the sanitizer
    runtimes preloaded, leak detection off (Python itself is not instrumented)."""
    preload = ":".join(p for p in (_runtime("libasan.so"), _runtime("libubsan.so")) if p)
    return _env(LD_PRELOAD=preload, ASAN_OPTIONS="detect_leaks=0:halt_on_error=1")


@pytest.fixture(scope="module")
def sanitized(tmp_path_factory, built_fmus):
    """Every FMU with its binary built with the sanitizers (once per session, shared by the test
    processes: tests/shared.py), extracted: {name: Model}."""
    root = tmp_path_factory.mktemp("sanitized")
    fmus = shared.folder("sanitized_fmus", build_sanitized) / "fmus"
    return {p.stem: bf.Model.read(p.stem, Path(extract(str(p), str(root / "x" / p.stem))))
            for p in sorted(fmus.glob("*.fmu"))}


def test_the_c_host_loop_runs_clean_under_the_sanitizers(sanitized, tmp_path):
    """Every FMU, twice in one process (instantiate, set up, initialise, 20 steps, terminate,
    free), leak detection on (the interpreter the Python FMUs start lives until the exit: its
    allocations, and OpenSSL's for its hashlib, are suppressed by library)."""
    cc = build_cplant.compiler()
    host = tmp_path / "native_host"
    proc = subprocess.run([cc, *SANITIZE, "-o", str(host), str(ROOT / "native_fmu" / "native_host.c"),
                           "-ldl"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    suppressions = tmp_path / "lsan.supp"
    suppressions.write_text("leak:libpython\nleak:libcrypto\n")  # (the interpreter's own)
    specs = [f"{m.folder}:{m.model_identifier}:{m.guid}" for m in sanitized.values()]
    proc = subprocess.run([str(host), "-r", "2", "-s", "20", *specs], capture_output=True,
                          text=True, timeout=600,
                          env=_env(ASAN_OPTIONS="detect_leaks=1:halt_on_error=1",
                                   LSAN_OPTIONS=f"suppressions={suppressions}"))
    report = [ln for ln in proc.stderr.splitlines() if any(r in ln for r in REPORTS)]
    assert proc.returncode == 0 and report == [], proc.stderr[-3000:]
    assert proc.stdout.splitlines()[-1] == "ok"


@pytest.mark.parametrize("name", [b.name for b in build.BLOCKS] + ["CChainPlant"])
def test_the_fuzzer_finds_nothing_under_the_sanitizers(name, sanitized):
    """The fuzzer's sequences on the sanitized build, its child with libasan preloaded (leak
    detection off: the Python process itself is not instrumented)."""
    child = bf.ChildProcess(sanitized[name], env=child_env())
    try:
        tally = bf.fuzz(sanitized[name], child, EXAMPLES)
    finally:
        child.close()
    assert tally.sequences >= EXAMPLES
