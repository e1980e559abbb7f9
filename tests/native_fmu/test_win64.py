"""The C chain plant cross-built for win64 (native_fmu/cross.py, issue 21 item 3).

``build_cplant.build`` (what ``gptc build`` calls) adds ``binaries/win64/CChainPlant.dll`` when a
win64 C compiler is there (``ziglang`` from the project's dependencies, else mingw-w64); these
tests skip, saying so, when there is none.  The DLL's PE tables (pefile): it exports exactly the
functions of FMI 2.0 co-simulation and imports only DLLs every Windows has, so it loads on a
plain Windows 10 or later.  When Wine is installed (CI cannot install it: skipped with the
reason), native_fmu/native_host.c cross-built into a win64 .exe loads the DLL under Wine and steps
the Sec. 4.1 loop (n = 3, h = 1 ms, 10 s, u = -(8 x1 + 12 x2 + 6 x3) / 100, poles at -2, with
the default disturbance sin t) and the same host built for linux64 steps the linux64 binary;
measured: the final x1, x2, x3 and d agree bit for bit (max difference 0.0, with zig's and with
mingw-gcc's DLL), which is asserted.  Under Wine the run takes 3-4 s here (a started Wine
prefix, kept in the temporary folder; its first start adds ~5 s).
"""

import os
import shutil
import subprocess
import tempfile
import zipfile
from pathlib import Path

import pytest

from cplant_fmu import build_cplant
from fmu_front.build_front import FMI2_FUNCTIONS
from native_fmu import cross

ROOT = Path(__file__).resolve().parents[2]
HOST = ROOT / "native_fmu" / "native_host.c"
GUID = "{f853f844-aad1-4c7d-8882-356d5f3c7c7d}"
#: the C runtime and kernel DLLs of Windows (UCRT's api-ms-win-crt-* forwarders: Windows 10+)
SYSTEM_DLLS = ("kernel32.dll", "msvcrt.dll", "ucrtbase.dll")
#: the Sec. 4.1 loop: 10 s of 1 ms steps, the feedback gains on x1..x3 into u, print x1..x3, d
LOOP = ["-r", "1", "-s", "10000", "-k", "32=0.08", "-k", "33=0.12", "-k", "34=0.06", "-u", "31",
        "-o", "32", "-o", "33", "-o", "34", "-o", "37"]

pytestmark = pytest.mark.skipif(
    cross.win64_compiler() is None,
    reason=f"no win64 C compiler (pip install ziglang, or {cross.MINGW_GCC} on PATH)")


@pytest.fixture(scope="module")
def unpacked(tmp_path_factory):
    """CChainPlant.fmu as build_cplant.build makes it, extracted."""
    fmu = build_cplant.build(tmp_path_factory.mktemp("cplant"))
    folder = tmp_path_factory.mktemp("unpacked")
    with zipfile.ZipFile(fmu) as z:
        z.extractall(folder)
    return folder


def _pe(path):
    pefile = pytest.importorskip("pefile", reason="pefile (the test extra) reads PE tables")
    return pefile.PE(str(path))


def test_the_fmu_has_the_win64_dll_exporting_fmi2_cosimulation(unpacked):
    pe = _pe(unpacked / "binaries" / "win64" / "CChainPlant.dll")
    assert pe.FILE_HEADER.Machine == 0x8664  # IMAGE_FILE_MACHINE_AMD64
    assert pe.FILE_HEADER.Characteristics & 0x2000  # IMAGE_FILE_DLL
    exported = {s.name.decode() for s in pe.DIRECTORY_ENTRY_EXPORT.symbols}
    assert exported == FMI2_FUNCTIONS


def test_the_dll_imports_only_system_dlls(unpacked):
    """No libwinpthread-1.dll, libgcc_s_seh-1.dll or vcruntime140.dll: the C runtime support
    and the pthread mutex of the state registry are linked in."""
    pe = _pe(unpacked / "binaries" / "win64" / "CChainPlant.dll")
    imported = {e.dll.decode().lower() for e in pe.DIRECTORY_ENTRY_IMPORT}
    assert "kernel32.dll" in imported
    assert all(d in SYSTEM_DLLS or d.startswith("api-ms-win-crt-") for d in imported), imported


def _wine():
    """Wine's win64 loader: wine64 or wine on PATH, else Debian's wine64 package's."""
    found = shutil.which("wine64") or shutil.which("wine")
    if found:
        return found
    debian = Path("/usr/lib/wine/wine64")
    return str(debian) if debian.is_file() else None


def _final(proc):
    """{value reference: value} of the host's "CChainPlant VR VALUE" lines."""
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return {int(vr): float(v) for ident, vr, v in
            (ln.split() for ln in proc.stdout.splitlines() if ln.startswith("CChainPlant "))}


@pytest.mark.skipif(_wine() is None, reason="Wine is not installed (apt-get install wine64): "
                                            "the win64 DLL is built and checked, not run")
def test_the_win64_dll_steps_the_sec41_loop_under_wine_as_linux64_does(unpacked, tmp_path):
    exe = cross.compile_win64([HOST], [], tmp_path / "native_host.exe", ["-Wall", "-Wextra"])
    cc = build_cplant.compiler()
    linux_host = tmp_path / "native_host"
    subprocess.run([cc, "-O1", "-o", str(linux_host), str(HOST), "-ldl"], check=True)
    linux = _final(subprocess.run([str(linux_host), *LOOP, f"{unpacked}:CChainPlant:{GUID}"],
                                  capture_output=True, text=True, timeout=60))
    # Z: is / in a Wine prefix; one prefix per user, kept for the next run
    prefix = Path(tempfile.gettempdir()) / f"gptc-wine-{os.getuid()}"
    env = {**os.environ, "WINEPREFIX": str(prefix), "WINEDEBUG": "-all"}
    windows_dir = "Z:" + str(unpacked).replace("/", "\\")
    win = _final(subprocess.run([_wine(), str(exe), *LOOP, f"{windows_dir}:CChainPlant:{GUID}"],
                                capture_output=True, text=True, timeout=120, env=env))
    assert sorted(linux) == [32, 33, 34, 37] and abs(linux[32]) < 0.1  # x1 converged
    assert win == linux  # bit for bit
