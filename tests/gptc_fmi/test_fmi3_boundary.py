"""The FMI 3.0 front library (fmu_front/fmi3_front.c) at the boundary with its host.

A small pythonfmu3 FMU (tests/data/gptc_front3_probe.py: a structural parameter n sizing
Float64 arrays, a scalar input and output, parameters of every type the slaves have, a step
that raises from a time on) is built here and wrapped with the FMI 3.0 front library
(build_front.wrap3).  A child process (tests/fmi3_child.py) loads its binary with ctypes as a C
host does and makes every kind of misuse: each is fmi3Error with one logged Error message
naming the function, and the child survives them all (NULL and foreign instances, wrong
tokens, wrong array counts, calls in the wrong state, foreign state pointers, garbage blobs).
A C host (tests/data/fmi3_host.c) runs the FMU without Python in its environment and exits 0;
one run of it under AddressSanitizer and UBSan."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import pytest

from fmu_front import build_front

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "tests" / "data"
CHILD = ROOT / "tests" / "fmi3_child.py"
SANITIZE = ["-fsanitize=address,undefined", "-fno-omit-frame-pointer", "-g"]
#: the calls of each scenario that succeed (index in the scenario's list of calls); all the
#: others that return fmi3Error are misuse
ERROR = 3


def _extract(fmu: Path, dest: Path) -> Path:
    shutil.rmtree(dest, ignore_errors=True)
    with zipfile.ZipFile(fmu) as z:
        z.extractall(dest)
    return dest


@pytest.fixture(scope="module")
def probe(tmp_path_factory):
    """(the wrapped FMU, its extracted folder, its instantiation token, the front library)."""
    from pythonfmu3 import FmuBuilder

    tmp = tmp_path_factory.mktemp("fmi3_front")
    fmu = Path(FmuBuilder.build_FMU(DATA / "gptc_front3_probe.py", dest=tmp))
    front = build_front.compile_library(tmp / "front3.so", fmi=3)
    build_front.wrap3(fmu, front)
    token = build_front.model_entries(fmu)["guid"]
    return fmu, _extract(fmu, tmp / "probe"), token, front


@pytest.fixture(scope="module")
def scenarios(probe):
    """Every scenario of tests/fmi3_child.py run once in one child: {name: calls}."""
    _, folder, token, _ = probe
    proc = subprocess.run([sys.executable, str(CHILD), str(folder), "Front3Probe", token],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, f"the child died ({proc.returncode}): {proc.stderr[-3000:]}"
    return json.loads(proc.stdout)


def _errors(messages):
    return [m for m in messages if m[0] >= ERROR]


def test_wrap3_makes_the_front_library_the_only_binary(probe):
    fmu, folder, token, front = probe
    binaries = sorted(p.relative_to(folder).as_posix() for p in (folder / "binaries").rglob("*")
                      if p.is_file())
    assert binaries == ["binaries/x86_64-linux/Front3Probe.so"]
    assert build_front.exported_fmi2(folder / binaries[0], "fmi3") == \
        build_front.fmi3_functions()
    assert len(build_front.fmi3_functions()) == 75
    record = (folder / "resources" / "fmu_front.txt").read_text()
    assert f"guid={token}" in record and "slave_module=gptc_front3_probe" in record
    with pytest.raises(build_front.BuildError, match="already has a front library"):
        build_front.wrap3(fmu, front)


def test_every_misuse_is_fmi3Error_with_one_message_naming_the_function(scenarios):
    misuses = 0
    for name, calls in scenarios.items():
        for function, status, messages, *_ in calls:
            if name == "null":  # no instance: nowhere to log, nothing logged
                assert function == "FreeInstance" or status == ERROR
                assert messages == []
                continue
            failed = status == ERROR or (function.startswith("Instantiate") and status is None)
            if failed:
                misuses += 1
                errors = _errors(messages)
                assert len(errors) == 1, (name, function, messages)
                assert errors[0][1] == "logStatusError"
                assert errors[0][2].startswith("fmi3" + function), (name, function, errors)
            else:
                assert status in (0, 1, None) and not _errors(messages), (name, function, messages)
    assert misuses >= 35


def test_instantiation_checks_its_arguments(scenarios):
    calls = scenarios["instantiate"]
    texts = [c[2][0][2] if c[2] else "" for c in calls]
    assert [c[1] for c in calls[:9]] == [None] * 9
    for i, part in enumerate(["instanceName is NULL", "instanceName is blank",
                              "wrong instantiationToken {wrong}",
                              "wrong instantiationToken (NULL)", "eventModeUsed is true",
                              "earlyReturnAllowed is true", "/nonexistent/resources does not exist",
                              "not an absolute path", "co-simulation only"]):
        assert part in texts[i], (i, texts[i])
    # NULL (the folder next to the library), no trailing slash, several: all instantiate
    assert [c[1] for c in calls[9:] if c[0] == "InstantiateCoSimulation"] == [1, 1, 1]


def test_the_state_machine(scenarios):
    calls = {(i, c[0]): c for i, c in enumerate(scenarios["state_machine"])}
    texts = [c[2][0][2] for c in calls.values() if c[1] == ERROR]
    assert "fmi3DoStep is not allowed in the Instantiated state" in texts[0]
    assert "cannot be set in the Instantiated state" in texts[2] and "Configuration Mode only" \
        in texts[2]
    assert "fmi3GetFloat64 is not allowed in Configuration Mode" in texts[3]
    assert "no tunable structural parameter" in texts[5]
    assert "fmi3Terminate is not allowed after an error" in texts[6]
    assert "fmi3EnterEventMode: not provided" in texts[7]


def test_arrays_sized_by_the_structural_parameter(scenarios):
    got = {}
    for function, status, messages, *rest in scenarios["values"]:
        if function.startswith("Get"):
            got.setdefault(function, []).append((status, rest[0] if rest else None,
                                                 messages[0][2] if messages else ""))
    f64 = got["GetFloat64"]
    assert f64[0][:2] == (0, [1.0, 2.0, 3.0, 4.0])             # n = 4 set in configuration
    assert f64[1][:2] == (0, [1.0, 2.0, 3.0, 4.0, 10.0])       # x and y
    assert "nValues = 2, but the 1 variables have 4 values" in f64[2][2]
    assert "nValues = 2, but the 2 variables have 5 values" in f64[3][2]
    assert "no variable has value reference 99" in f64[4][2]
    assert "vr is NULL with nvr = 1" in f64[5][2]
    assert "is of type Float64, not Int32" in got["GetInt32"][0][2]
    assert got["GetInt32"][1][:2] == (0, [3])
    assert got["GetInt64"][0][:2] == (0, [2**40])
    assert got["GetUInt64"][0][:2] == (0, [4])
    assert got["GetBoolean"][0][:2] == (0, [True])
    assert got["GetString"][0][:2] == (0, ["probe"])
    assert "not Float32" in got["GetFloat32"][0][2]


def test_a_python_exception_in_a_step_is_fmi3Error_with_its_message(scenarios):
    steps = [c for c in scenarios["step"] if c[0] == "DoStep"]
    assert [c[1] for c in steps] == [ERROR, ERROR, ERROR, ERROR, 0, ERROR, ERROR]
    assert "output argument eventHandlingNeeded is NULL" in steps[0][2][0][2]
    assert "is not the point the FMU reached" in steps[1][2][0][2]
    assert "RuntimeError: probe failure at t = 0.1" in steps[5][2][0][2]
    assert "gptc_front3_probe.py" in steps[5][2][0][2]
    assert "past the stop time 1" in steps[6][2][0][2]
    gets = [c for c in scenarios["step"] if c[0] == "GetFloat64"]
    assert gets[0][3] == pytest.approx([1.2, 2.2, 3.4])


def test_fmu_states_round_trip_and_refuse_what_is_not_theirs(scenarios):
    calls = scenarios["states"]
    texts = [c[2][0][2] for c in calls if c[1] == ERROR]
    assert "the buffer has" in texts[0]
    assert "is not an FMU state of this FMU" in texts[1]
    assert "checksum does not match" in texts[2]
    assert "not a serialised state of this FMU" in texts[3] and \
        "not a serialised state of this FMU" in texts[4]
    assert "is not an FMU state of this FMU" in texts[5]  # freed
    restored = [c for c in calls if c[0] == "GetFloat64"]
    assert restored[0][1] == 0 and restored[0][3] == [1.5, 2.5, 3.5]  # n = 3 back in n = 1


def _host(folder: Path, out: Path, flags=()) -> Path:
    cc = build_front.compiler()
    proc = subprocess.run([cc, *flags, f"-I{build_front.fmi2_headers()}", "-O1", "-Wall",
                           "-Wextra", "-Werror", str(DATA / "fmi3_host.c"), "-o", str(out),
                           "-ldl", "-lm"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    return out


def _run_host(host: Path, folder: Path, token: str, env: dict):
    start = time.monotonic()
    proc = subprocess.run([str(host), str(folder / "binaries/x86_64-linux/Front3Probe.so"),
                           f"{folder}/resources/", token, "3"], capture_output=True, text=True,
                          timeout=120, env=env)
    return proc, time.monotonic() - start


def test_a_c_host_without_python_in_its_environment(probe, tmp_path):
    """dlopen, instantiate, n = 3 in configuration mode, initialise, 100 steps, terminate,
    free: exit 0 (the front library started Python itself), promptly (a clean exit)."""
    _, folder, token, _ = probe
    host = _host(folder, tmp_path / "fmi3_host")
    proc, seconds = _run_host(host, folder, token, {"PATH": "/usr/bin:/bin"})
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["3.0", "t=1.000000", "x1=1.500000", "y=7.500000"]
    assert seconds < 30


def test_a_python_host_exits_cleanly_after_freeing(probe):
    """The child (ctypes, the interpreter already in the process) instantiates, frees and
    exits 0 without hanging."""
    _, folder, token, _ = probe
    proc = subprocess.run([sys.executable, str(CHILD), str(folder), "Front3Probe", token,
                           "instantiate"], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr


def _runtime(name: str):
    path = subprocess.run([build_front.compiler(), f"-print-file-name={name}"],
                          capture_output=True, text=True).stdout.strip()
    return path if path and os.path.isabs(path) and os.path.exists(path) else None


@pytest.mark.slow  # (the sanitizer build, as FMI 2.0's: CI runs it)
@pytest.mark.skipif(_runtime("libasan.so") is None,
                    reason="the C compiler has no AddressSanitizer runtime (libasan)")
def test_the_c_host_runs_clean_under_the_sanitizers(probe, tmp_path):
    """The front library and the C host built with -fsanitize=address,undefined: the run exits
    0 with no report (leak detection off: the interpreter the library starts is never
    finalised, by design)."""
    fmu, _, token, _ = probe
    folder = _extract(fmu, tmp_path / "sanitized")
    build_front.compile_library(folder / "binaries/x86_64-linux/Front3Probe.so", SANITIZE, fmi=3)
    host = _host(folder, tmp_path / "fmi3_host_asan", SANITIZE)
    env = {"PATH": "/usr/bin:/bin", "ASAN_OPTIONS": "detect_leaks=0:halt_on_error=1",
           "UBSAN_OPTIONS": "halt_on_error=1:print_stacktrace=1"}
    proc, _ = _run_host(host, folder, token, env)
    assert proc.returncode == 0, proc.stderr
    for report in ("ERROR: AddressSanitizer", "runtime error:"):
        assert report not in proc.stderr
