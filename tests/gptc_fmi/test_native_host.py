"""Our Python FMUs in host processes that are not Python, as they are: no LD_PRELOAD, no
PYTHONPATH (issue 10, items 4 and 5).

``native_fmu/native_host.c`` is a minimal FMI 2.0 co-simulation host in C, compiled here with the
system C compiler; it loads each FMU's binary with dlopen(RTLD_NOW | RTLD_LOCAL), as FMI Library,
the FMU Compliance Checker and OMSimulator do.  The binary is the FMU's front library
(fmu_front/): it loads the shared libpython the FMU was built with, runs the block's pythonfmu
slave, and returns fmi2Error when the block logged an error (so an invalid parameter fails
fmi2ExitInitializationMode, not OK then Discard at the first step).  Also here: what fmpy's
command line shows of such an error.
"""

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from fmpy import extract, read_model_description

from gptc_studies import build

ROOT = Path(__file__).resolve().parents[2]
NAMES = [b.name for b in build.BLOCKS]  # the Python FMUs
SCRUBBED = ("LD_PRELOAD", "PYTHONPATH", "PYTHONHOME", build.build_front.ENV_LIBPYTHON)

pytestmark = pytest.mark.skipif(sys.platform != "linux" or os.uname().machine != "x86_64",
                                reason="the front library is built for linux64 only")


def _env(**extra):
    """This environment without anything that would help a host load Python."""
    env = {k: v for k, v in os.environ.items() if k not in SCRUBBED}
    env.update(extra)
    return env


@pytest.fixture(scope="module")
def host(native_host):
    return native_host


class Unpacked:
    def __init__(self, fmu: Path, folder: Path):
        self.dir = Path(extract(str(fmu), str(folder)))
        md = read_model_description(str(fmu))
        self.id, self.guid = md.coSimulation.modelIdentifier, md.guid
        self.vars = {v.name: v for v in md.modelVariables}

    @property
    def spec(self):
        return f"{self.dir}:{self.id}:{self.guid}"

    def option(self, name, value):
        v = self.vars[name]
        return ["-i" if v.type == "Integer" else "-d", f"{v.valueReference}={value!r}"]


@pytest.fixture(scope="module")
def unpacked(built_fmus, tmp_path_factory):
    root = tmp_path_factory.mktemp("unpacked")
    return {n: Unpacked(built_fmus / f"{n}.fmu", root / n) for n in NAMES}


def _run(host, args, env=None):
    proc = subprocess.run([str(host), *args], capture_output=True, text=True, timeout=300,
                          env=_env() if env is None else env)
    return proc, proc.stderr.splitlines()


def _python_available(u):
    """The Python the FMUs were built with has a shared libpython here (else no test can pass:
    the FMUs then load in Python hosts only)."""
    record = (u.dir / build.build_front.RECORD).read_text()
    path = re.search(r"^libpython=(.*)$", record, re.M).group(1)
    return bool(path) and Path(path).is_file()


def test_every_python_fmu_runs_twice_in_a_process_that_is_not_python(host, unpacked):
    """All seven at once in each of two rounds (instantiate, set up, initialise, 20 steps of
    1 ms, terminate, free): one interpreter for all, started by the first fmi2Instantiate."""
    if not _python_available(unpacked["ChainPlant"]):
        pytest.skip("this Python has no shared libpython")
    proc, err = _run(host, ["-r", "2", "-s", "20", *[u.spec for u in unpacked.values()]])
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert proc.stdout.splitlines() == ["round 1 done", "round 2 done", "ok"]
    assert not [ln for ln in err if ln.startswith(("[ERROR]", "[FATAL]"))], proc.stderr


@pytest.mark.parametrize("fmu, name, value, words", [
    ("GPTController", "n", 6, "parameter n must lie in 1..5, got 6"),
    ("GPTController", "n", 0, "parameter n must lie in 1..5, got 0"),
    ("GPTController", "rho0", 0.1, "parameter rho0 must exceed rhoT"),  # rhoT = 0.1
    ("GPTController", "b", 0.0, "parameter b must be non-zero"),
    ("GPTController", "alpha", 1e-300, "parameter alpha = 1e-300 is out of range"),
    ("ChainPlant", "n", 6, "parameter n must lie in 1..5, got 6"),
    ("ChainPlant", "n", 0, "parameter n must lie in 1..5, got 0"),
    ("ChainPlant", "b", 0.0, "parameter b"),
    ("ChainPlant", "substeps", 0, "parameter substeps"),
    # the observer's law names its parameters alpha, T, ...: its alpha1 reads "alpha" here
    ("PTObserver", "alpha1", 1e-300, "parameter alpha1 = 1e-300 is out of range"),
])
def test_invalid_parameter_fails_initialisation_then_a_new_instance_works(host, unpacked, fmu,
                                                                          name, value, words):
    """Set before initialisation with fmi2SetInteger / fmi2SetReal: fmi2ExitInitializationMode
    returns fmi2Error, the message is logged (status Error, even with logging off), the
    instance is freed without fmi2Terminate, and a second instance in the same process
    initialises and steps normally."""
    u = unpacked[fmu]
    if not _python_available(u):
        pytest.skip("this Python has no shared libpython")
    proc, err = _run(host, ["-e", "init", *u.option(name, value), u.spec])
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert f"{fmu}: fmi2ExitInitializationMode returned ERROR" in proc.stdout
    assert "round 2 done" in proc.stdout and proc.stdout.rstrip().endswith("ok")
    errors = [ln for ln in err if ln.startswith("[ERROR]")]
    assert len(errors) == 1 and words in errors[0], proc.stderr
    assert errors[0].startswith(f"[ERROR] {fmu}: logStatusError: ValueError: ")


def test_failing_step_returns_error(host, unpacked):
    """x1 = 6 outside the envelope rho(0) = 5: the controller's first step logs the
    EnvelopeViolation with status Error, and fmi2DoStep returns fmi2Error (pythonfmu alone
    returns fmi2Discard)."""
    u = unpacked["GPTController"]
    if not _python_available(u):
        pytest.skip("this Python has no shared libpython")
    proc, err = _run(host, [*u.option("x1", 6.0), u.spec])
    assert proc.returncode == 6, proc.stdout + proc.stderr
    assert any("EnvelopeViolation" in ln and ln.startswith("[ERROR]") for ln in err), err
    assert "GPTController: fmi2DoStep returned ERROR at step 0 (round 1)" in err


def test_non_finite_input_is_refused_by_set_real(host, unpacked):
    u = unpacked["ChainPlant"]
    if not _python_available(u):
        pytest.skip("this Python has no shared libpython")
    proc, err = _run(host, [*u.option("u", float("inf")), u.spec])
    assert proc.returncode == 5, proc.stdout + proc.stderr
    assert "[ERROR] ChainPlant: logStatusError: input u is not finite: inf" in err
    assert "ChainPlant: fmi2SetReal returned ERROR (round 1)" in err


def _one_line_per_instantiate(err, rounds, *named):
    lines = [ln for ln in err if "cannot load libpython" in ln]
    assert len(lines) == rounds and len(err) == rounds, err
    for ln in lines:
        assert ln.startswith("[ERROR] ") and all(n in ln for n in named), ln
    return lines


def test_missing_libpython_makes_instantiate_return_null_with_one_line(host, unpacked, tmp_path):
    """An FMU whose recorded Python is nowhere (3.99: path, soname, python3.99 on PATH, pyenv,
    conda, uv): fmi2Instantiate logs one line naming them and what the loader said, and returns
    NULL; no crash, and the next fmi2Instantiate tries again (and says so again)."""
    u = unpacked["PTObserver"]
    copy = tmp_path / "fmu"
    shutil.copytree(u.dir, copy)
    record = copy / build.build_front.RECORD
    text = record.read_text()
    text = re.sub(r"^libpython=.*$", f"libpython={tmp_path}/gone/libpython3.99.so.1.0", text,
                  flags=re.M)
    text = re.sub(r"^soname=.*$", "soname=libpython3.99-nowhere.so.1.0", text, flags=re.M)
    text = re.sub(r"^version=.*$", "version=3.99", text, flags=re.M)
    record.write_text(text)
    proc, err = _run(host, ["-e", "instantiate", f"{copy}:{u.id}:{u.guid}"])
    assert proc.returncode == 0, proc.stdout + proc.stderr
    lines = _one_line_per_instantiate(err, 2, f"{tmp_path}/gone/libpython3.99.so.1.0",
                                      "libpython3.99-nowhere.so.1.0",
                                      "cannot open shared object file", "Python 3.99",
                                      "python3.99 on PATH", ".pyenv/versions/3.99.*/lib")
    assert "GPTC_LIBPYTHON" in lines[0]


def test_libpython_override_is_used(host, unpacked, tmp_path):
    """GPTC_LIBPYTHON replaces the recorded libpython: a wrong one is the only path tried."""
    u = unpacked["ChainPlant"]
    wrong = tmp_path / "libpython3.11.so.1.0"
    proc, err = _run(host, ["-e", "instantiate", u.spec],
                      env=_env(GPTC_LIBPYTHON=str(wrong)))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    lines = _one_line_per_instantiate(err, 2, f"'{wrong}' (from GPTC_LIBPYTHON)")
    recorded = re.search(r"^libpython=(.*)$", (u.dir / build.build_front.RECORD).read_text(),
                         re.M).group(1)
    assert recorded not in lines[0]
    if _python_available(u):  # and a right one works
        proc, _ = _run(host, [u.spec], env=_env(GPTC_LIBPYTHON=recorded))
        assert proc.returncode == 0, proc.stderr


@pytest.mark.parametrize("fmu, name, value, words", [
    ("GPTController", "n", "6", ["parameter n must lie in 1..5, got 6"]),
    ("PTObserver", "alpha1", "1e-300", ["parameter alpha1 = 1e-300", "out of range"]),
])
def test_fmpy_simulate_fails_and_shows_the_parameter(built_fmus, tmp_path, fmu, name, value,
                                                     words):
    """fmpy's command line prints every message the FMU logs ("[ERROR] ..."), and it logs
    status Error with logging off: the run stops at fmi2ExitInitializationMode, exit status 1."""
    proc = subprocess.run([sys.executable, "-m", "fmpy", "simulate", str(built_fmus / f"{fmu}.fmu"),
                           "--start-values", name, value, "--output-file",
                           str(tmp_path / "out.csv")],
                          capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert proc.returncode != 0
    shown = [ln for ln in proc.stdout.splitlines() if ln.startswith("[ERROR]")]
    assert len(shown) == 1 and all(w in shown[0] for w in words), proc.stdout
    assert "fmi2ExitInitializationMode failed with status 3 (error)" in proc.stderr


FMI2_CS = {  # the 34 functions of fmi2Functions.h a co-simulation FMU exports (FMI 2.0.4)
    "fmi2GetTypesPlatform", "fmi2GetVersion", "fmi2SetDebugLogging", "fmi2Instantiate",
    "fmi2FreeInstance", "fmi2SetupExperiment", "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode", "fmi2Terminate", "fmi2Reset", "fmi2GetReal", "fmi2GetInteger",
    "fmi2GetBoolean", "fmi2GetString", "fmi2SetReal", "fmi2SetInteger", "fmi2SetBoolean",
    "fmi2SetString", "fmi2GetFMUstate", "fmi2SetFMUstate", "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate", "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative", "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives", "fmi2DoStep", "fmi2CancelStep", "fmi2GetStatus",
    "fmi2GetRealStatus", "fmi2GetIntegerStatus", "fmi2GetBooleanStatus", "fmi2GetStringStatus"}


@pytest.mark.parametrize("name", NAMES)
def test_the_binary_is_the_front_library_alone(unpacked, name):
    """binaries/ holds one library, linux64/<id>.so, exporting every function of FMI 2.0
    co-simulation and no other (nm -D --defined-only): pythonfmu's binaries are gone."""
    u = unpacked[name]
    binaries = sorted(p.relative_to(u.dir).as_posix() for p in (u.dir / "binaries").rglob("*")
                      if p.is_file())
    assert binaries == [f"binaries/linux64/{u.id}.so"]
    assert build.build_front.exported_fmi2(u.dir / binaries[0]) == FMI2_CS


def test_front_library_sources_are_in_the_digest():
    for block in build.BLOCKS:
        files = build.source_files(block)
        for name in ("fmi2_front.c", "slave.c", "python_host.c", "uri.c", "record.c",
                     "state_blob.c", "front.h", "crc32.h", "bridge.py", "build_front.py"):
            assert ROOT / "fmu_front" / name in files
