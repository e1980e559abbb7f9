"""The C FMUs cross-built for win64 (native_fmu/cross.py, issue 21).

The win64 DLLs of every native FMU (copies of fmus/native/<name>.fmu for each block of
native_fmu.catalog.BLOCKS) and of a fresh CChainPlant are built into a temporary folder by
``cross.add_win64`` (skipped, saying so, without a win64 C compiler: ``ziglang`` from the
project's dependencies, else mingw-w64).  Each DLL's PE tables (pefile): it exports exactly the
functions of FMI 2.0 co-simulation and imports only DLLs every Windows has, so it loads on a
plain Windows 10 or later.

When Wine is installed (CI has none: skipped with the reason), native_fmu/loop_host.c
cross-built into a win64 .exe runs the Sec. 4.1 loop of scenarios/sec41_case_a.json (its
parameters and connections, the native observer and controller and CChainPlant in place of the
Python FMUs; Jacobi, as the host does; 10 s, h = 1 ms) on the DLLs under Wine, and the same host
built for linux64 runs it on the linux64 binaries.  Measured (zig's DLLs): the observer's
outputs and d agree bit for bit, the controller's u by 3.5e-14 (u_cmd 3.5e-16, x1..x3 at most
5e-17): zig's libm (exp, pow, tan) differs from glibc's in the last bit and the loop carries
it.  Asserted: the same outputs, finite, each within ``cross.TOLERANCE`` (1e-9 relative to
max(1, |linux64|), the bound of ``gptc build --win64``).  The
build's own check (``cross.add_tested_win64``, what ``gptc build --win64`` runs) passes on
CChainPlant with a difference of 0.0.  With Wine the module takes 8 s here on 2 workers (the
DLLs built once per session, tests/shared.py; a started Wine prefix, whose first start adds
5-20 s).
"""

import json
import shutil
import subprocess
import zipfile
from pathlib import Path

import pytest
from fmpy import read_model_description

import shared
from cplant_fmu import build_cplant
from fmu_front.build_front import FMI2_FUNCTIONS
from gptc_studies import build
from native_fmu import catalog, cross, hosts

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "scenarios" / "sec41_case_a.json"
#: the C runtime and kernel DLLs of Windows (UCRT's api-ms-win-crt-* forwarders: Windows 10+)
SYSTEM_DLLS = ("kernel32.dll", "msvcrt.dll", "ucrtbase.dll")
#: the C FMUs: CChainPlant and the native blocks
NAMES = [build_cplant.MODEL_IDENTIFIER, *(b.name for b in catalog.BLOCKS)]
#: the Python FMU a C FMU stands in for in a scenario (the others have the same name)
STANDS_IN_FOR = {"ChainPlant": build_cplant.MODEL_IDENTIFIER}

needs_compiler = pytest.mark.skipif(
    cross.win64_compiler() is None,
    reason=f"no win64 C compiler (pip install ziglang, or {cross.MINGW_GCC} on PATH)")
needs_wine = pytest.mark.skipif(
    cross.wine() is None, reason="Wine is not installed (apt-get install wine64): the win64 "
                                 "DLLs are built and checked, not run")


def _make_win64_fmus(folder: Path) -> None:
    """Every :data:`NAMES` FMU with its win64 DLL added, each extracted into folder/<name>/."""
    fmus = [build_cplant.build(folder)]
    for block in catalog.BLOCKS:
        fmus.append(Path(shutil.copyfile(ROOT / "fmus" / "native" / f"{block.name}.fmu",
                                         folder / f"{block.name}.fmu")))
    for fmu in fmus:
        with zipfile.ZipFile(cross.add_win64(fmu)) as z:
            z.extractall(folder / fmu.stem)


@pytest.fixture(scope="module")
def unpacked():
    """{name: the folder} of every :data:`NAMES` FMU with its win64 DLL, extracted (built once
    per session, tests/shared.py)."""
    stale = catalog.stale(ROOT / "fmus", ROOT / "fmus" / "native")
    if stale:
        pytest.fail("native FMUs not built from the current sources (run gptc build): "
                    + "; ".join(stale.values()))
    folder = shared.folder("win64 DLLs", _make_win64_fmus)
    return {name: folder / name for name in NAMES}


def _pe(folder, name):
    pefile = pytest.importorskip("pefile", reason="pefile (the test extra) reads PE tables")
    return pefile.PE(str(folder / "binaries" / "win64" / f"{name}.dll"))


@needs_compiler
@pytest.mark.slow  # (the win64 build of every C FMU: CI runs it)
@pytest.mark.parametrize("name", NAMES)
def test_the_dll_exports_fmi2_cosimulation(unpacked, name):
    pe = _pe(unpacked[name], name)
    assert pe.FILE_HEADER.Machine == 0x8664  # IMAGE_FILE_MACHINE_AMD64
    assert pe.FILE_HEADER.Characteristics & 0x2000  # IMAGE_FILE_DLL
    exported = {s.name.decode() for s in pe.DIRECTORY_ENTRY_EXPORT.symbols}
    assert exported == FMI2_FUNCTIONS


@needs_compiler
@pytest.mark.slow  # (the win64 build of every C FMU: CI runs it)
@pytest.mark.parametrize("name", NAMES)
def test_the_dll_imports_only_system_dlls(unpacked, name):
    """No libwinpthread-1.dll, libgcc_s_seh-1.dll or vcruntime140.dll: the C runtime support
    and the pthread mutex of the state registry are linked in."""
    pe = _pe(unpacked[name], name)
    imported = {e.dll.decode().lower() for e in pe.DIRECTORY_ENTRY_IMPORT}
    assert "kernel32.dll" in imported
    assert all(d in SYSTEM_DLLS or d.startswith("api-ms-win-crt-") for d in imported), imported


@pytest.mark.slow  # (Wine: a third-party host, CI runs it)
@needs_compiler
@needs_wine
def test_the_sec41_loop_under_wine_ends_where_linux64_does(unpacked, tmp_path):
    data = json.loads(SCENARIO.read_text())
    folders = {}
    for component, spec in data["components"].items():
        stem = Path(spec["fmu"]).stem
        folders[component] = unpacked[STANDS_IN_FOR.get(stem, stem)]
    exp = data["experiment"]
    run = [str(round((exp["stop"] - exp["start"]) / exp["step"])), repr(exp["step"])]
    linux_host, win_host = cross.compile_hosts(hosts.LOOP_HOST, tmp_path)
    linux = hosts.outputs(subprocess.run(
        [str(linux_host), *run, *hosts.loop_args(data, folders)], capture_output=True,
        text=True, timeout=60))
    win = hosts.outputs(cross.run_wine(
        [win_host, *run, *hosts.loop_args(data, folders, cross.windows_path)]))
    x1 = next(v.valueReference for v in read_model_description(
        str(folders["plant"] / "modelDescription.xml")).modelVariables if v.name == "x1")
    assert abs(linux[f"{list(data['components']).index('plant')}:{x1}"]) < 1e-2  # converged
    cross.compare(win, linux, "the Sec. 4.1 loop")  # BuildError beyond cross.TOLERANCE


@pytest.mark.slow  # (Wine: a third-party host, CI runs it)
@needs_compiler
@needs_wine
def test_the_builds_check_adds_the_dll_tested(tmp_path):
    fmu = build_cplant.build(tmp_path)
    assert cross.add_tested_win64(fmu, cross.compile_hosts(hosts.NATIVE_HOST, tmp_path)) == 0.0
    with zipfile.ZipFile(fmu) as z:
        assert "binaries/win64/CChainPlant.dll" in z.namelist()


@pytest.mark.parametrize("argv, words", [(["--win64"], "Wine is not installed"),
                                          (["--win64", "--python"], "--python does not build")])
def test_win64_without_wine_or_with_python_is_a_usage_error_changing_nothing(
        argv, words, tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(cross, "win64_compiler", lambda: ["cc"])
    monkeypatch.setattr(cross, "wine", lambda: None)
    dest = tmp_path / "fmus"
    with pytest.raises(SystemExit) as exit_:
        raise SystemExit(build.main([*argv, "--dest", str(dest)]))
    assert exit_.value.code == 2
    assert words in capsys.readouterr().err
    assert not dest.exists()
