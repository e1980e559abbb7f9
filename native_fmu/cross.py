"""Cross-build C sources for win64 (x86_64 Windows) and put the DLL into an FMU.

The compiler (:func:`win64_compiler`) is one a user gets without a system package: zig's C
compiler from the ``ziglang`` wheel (a dependency of the project) as ``python -m ziglang cc
-target x86_64-windows-gnu``; without it ``x86_64-w64-mingw32-gcc`` on PATH (mingw-w64).  Both
link their C runtime support and winpthreads statically (mingw-gcc with ``-static``), so a DLL
imports only DLLs every Windows has (KERNEL32 and the C runtime, ``api-ms-win-crt-*`` / UCRT with
zig, msvcrt with mingw-gcc): it loads on a plain Windows 10 or later, with nothing installed.
The DLL exports what its sources declare ``__declspec(dllexport)``, which the standard FMI 2.0
header ``fmi2Functions.h`` does for every fmi2* function on ``_WIN32``.

Floating point as on linux64: ``-O2 -ffp-contract=off`` (no fused multiply-add; x86_64 does its
double arithmetic in SSE2, so + - * / and sqrt give the same bits as the linux64 build).  The
math library is not glibc's but zig's or mingw-w64's, linked into the DLL (so Wine runs the
same sin as Windows): sin, cos, exp, ... may differ from glibc's in the last bit (for the C
plant's Sec. 4.1 loop: no difference, measured).

What a win64 binary in an FMU means ("the FMU declares only tested platforms"): the build adds
``binaries/win64/<id>.dll`` only when a win64 compiler is there, and the test suite
(tests/native_fmu/test_win64.py) checks its PE exports and imports and, when Wine is installed,
runs it in a win64 C host (native_fmu/native_host.c cross-built by :func:`compile_win64`) against the
linux64 binary.  Without Wine the DLL is built and checked but not run; nothing in the FMU says
otherwise.
"""

from __future__ import annotations

import importlib.util
import shutil
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path
from typing import List, Optional, Sequence

from fmu_front.build_front import BuildError, fmi2_headers, replace_atomically

#: every build's flags: the floating-point discipline of linux64's, and no symbol table (-s:
#: 96 kB instead of 245 kB for the C plant; the export table, a DLL's interface, stays)
FLAGS = ["-O2", "-ffp-contract=off", "-s"]
MINGW_GCC = "x86_64-w64-mingw32-gcc"


def win64_compiler() -> Optional[List[str]]:
    """The command (a list to which flags and sources are appended) that runs a C compiler for
    x86_64 Windows: zig's from the ``ziglang`` package of this Python, else mingw-w64's gcc on
    PATH with ``-static``; None when there is neither."""
    if importlib.util.find_spec("ziglang") is not None:
        return [sys.executable, "-m", "ziglang", "cc", "-target", "x86_64-windows-gnu"]
    gcc = shutil.which(MINGW_GCC)
    return [gcc, "-static"] if gcc else None


def compile_win64(sources: Sequence[Path], include_dirs: Sequence[Path], out: Path,
                  extra_flags: Sequence[str] = ()) -> Path:
    """Compile the C ``sources`` (with ``-I`` each of ``include_dirs``, :data:`FLAGS` and then
    ``extra_flags``) into ``out``: a DLL when its name ends in ``.dll``, a console program when
    it ends in ``.exe``.  ``out`` is replaced by a rename (the compiler's other outputs, zig's .pdb
    and .lib, are dropped).  Returns ``out``; BuildError without a compiler or with the
    compiler's output when it fails (its warnings go to stderr)."""
    out = Path(out)
    kinds = {".dll": ["-shared"], ".exe": []}
    if out.suffix not in kinds:
        raise BuildError(f"{out.name}: a win64 build makes a .dll or an .exe")
    cc = win64_compiler()
    if cc is None:
        raise BuildError(f"no win64 C compiler: pip install ziglang, or put {MINGW_GCC} "
                         "(mingw-w64) on PATH")
    with tempfile.TemporaryDirectory(prefix="gptc_win64_") as tmp:
        built = Path(tmp) / out.name
        cmd = [*cc, *kinds[out.suffix], *FLAGS, *[f"-I{d}" for d in include_dirs],
               *extra_flags, *map(str, sources), "-o", str(built)]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            raise BuildError(f"{' '.join(cmd)} failed ({proc.returncode}):\n{proc.stderr}")
        if proc.stderr.strip():
            print(proc.stderr, file=sys.stderr)
        replace_atomically(built, out)
    return out


def add_win64(fmu: Path, extra_flags: Sequence[str] = ()) -> Path:
    """Build the FMU's win64 binary from its own sources and put it into the FMU: the C files
    its modelDescription.xml lists under ``CoSimulation/SourceFiles``, taken from its
    ``sources/`` folder (also the include folder, with the FMI 2.0 headers), compiled by
    :func:`compile_win64` (with ``extra_flags``) into ``binaries/win64/<modelIdentifier>.dll``,
    which replaces one already there.  The FMU is rewritten into a sibling file and renamed
    over the old one.  Returns ``fmu``; BuildError as :func:`compile_win64`, or when the FMU
    lists no sources."""
    fmu = Path(fmu)
    with tempfile.TemporaryDirectory(prefix="gptc_win64_fmu_") as tmp:
        partial = Path(tmp) / fmu.name
        with zipfile.ZipFile(fmu) as z, zipfile.ZipFile(partial, "w") as new:
            cs = ET.fromstring(z.read("modelDescription.xml")).find("CoSimulation")
            files = [] if cs is None else [f.get("name") for f in cs.iterfind("SourceFiles/File")]
            if not files:
                raise BuildError(f"{fmu}: its modelDescription.xml lists no co-simulation sources")
            member = f"binaries/win64/{cs.get('modelIdentifier')}.dll"
            z.extractall(tmp, [n for n in z.namelist() if n.startswith("sources/")])
            sources = Path(tmp) / "sources"
            dll = compile_win64([sources / f for f in files], [sources, fmi2_headers()],
                                Path(tmp) / Path(member).name, extra_flags)
            for info in z.infolist():
                if info.filename != member:
                    new.writestr(info, z.read(info))
            info = zipfile.ZipInfo(member, date_time=(2020, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o755 << 16
            new.writestr(info, dll.read_bytes())
        replace_atomically(partial, fmu)
    return fmu
