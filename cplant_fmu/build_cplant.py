"""Build the native C chain plant FMU (``gptc build`` calls :func:`build`).

Compiles ``cplant_fmu/cchainplant.c`` (with ``fmu_front/crc32.h``, the checksum of serialised
states it shares with the front library) against the standard FMI 2.0 headers that fmpy ships
(``fmpy/c-code``) with the system C compiler into ``binaries/linux64/CChainPlant.so`` and zips it
with ``modelDescription.xml`` and the sources (``sources/cchainplant.c``, ``sources/crc32.h``)
into ``DEST/CChainPlant.fmu`` (default DEST: ``fmus/``).  The binary is a build output, not
committed.

Compiler flags: ``-shared -fPIC -O2`` plus ``-ffp-contract=off`` (no fused multiply-add, so the
RK4 arithmetic is the same IEEE sequence as the Python plant's and the two agree bit for bit on
any processor) and ``-fvisibility=hidden`` (only the fmi2* functions are exported).  ``CC`` in
the environment overrides the compiler (default ``gcc``, else ``cc``).

win64: when a win64 C compiler is there (``ziglang``, a dependency, else mingw-w64's gcc;
native_fmu/cross.py), :func:`build` also cross-builds ``binaries/win64/CChainPlant.dll`` from
the FMU's sources and adds it (0.3 s more; the first zig build on a machine also compiles its
Windows C runtime once, ~100 s).  Tested means: tests/native_fmu/test_win64.py checks its
exports and imports and, when Wine is installed, runs it in a win64 C host against the linux64
binary; the FMU records nothing more (no file in it claims a test).  Without such a compiler
the FMU is linux64 only.
"""

from __future__ import annotations

import re
import tempfile
import zipfile
from pathlib import Path
from typing import Sequence

HERE = Path(__file__).resolve().parent

# the project's C build helpers (compiler and fmi2_headers are used by tests/faulty_fmus.py too)
from fmu_front.build_front import (BuildError, compile_shared, compiler,  # noqa: E402,F401
                                   fmi2_headers, replace_atomically)
from native_fmu import cross  # noqa: E402  (the win64 cross-build)

ROOT = HERE.parent
SOURCE = HERE / "cchainplant.c"
CRC32 = ROOT / "fmu_front" / "crc32.h"
MODEL_DESCRIPTION = HERE / "modelDescription.xml"
MODEL_IDENTIFIER = "CChainPlant"
CFLAGS = ["-shared", "-fPIC", "-O2", "-ffp-contract=off", "-fvisibility=hidden",
          "-std=c99", "-Wall", "-Wextra", "-pthread"]
WIN64_FLAGS = ["-std=c99", "-Wall", "-Wextra"]  # after cross.FLAGS


def _check_guid() -> str:
    xml = MODEL_DESCRIPTION.read_text()
    m = re.search(r'\bguid="([^"]+)"', xml)
    c = re.search(r'#define MODEL_GUID "([^"]+)"', SOURCE.read_text())
    if not m or not c or m.group(1) != c.group(1):
        raise BuildError(f"GUID of {MODEL_DESCRIPTION.name} ({m and m.group(1)}) differs from "
                         f"MODEL_GUID in {SOURCE.name} ({c and c.group(1)})")
    if f'modelIdentifier="{MODEL_IDENTIFIER}"' not in xml:
        raise BuildError(f"{MODEL_DESCRIPTION.name} does not declare modelIdentifier "
                         f"{MODEL_IDENTIFIER!r}")
    return m.group(1)


def compile_library(out: Path, extra_flags: Sequence[str] = ()) -> Path:
    """Compile the shared library to ``out`` (extra_flags: more compiler flags, e.g. the
    sanitizers of the tests); raises BuildError with the compiler's output."""
    return compile_shared("the C chain plant", [*CFLAGS, *extra_flags, f"-I{CRC32.parent}",
                                                str(SOURCE), "-lm"], out)


def build(dest: Path, extra_flags: Sequence[str] = ()) -> Path:
    """Compile (with ``extra_flags``) and zip ``dest/CChainPlant.fmu``, with a win64 DLL when
    a win64 compiler is there (built without ``extra_flags``); returns its path."""
    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    _check_guid()
    fmu = dest / f"{MODEL_IDENTIFIER}.fmu"
    with tempfile.TemporaryDirectory(prefix="cplant_build_") as tmp:
        lib = compile_library(Path(tmp) / f"{MODEL_IDENTIFIER}.so", extra_flags)
        partial = Path(tmp) / fmu.name
        members = [("modelDescription.xml", MODEL_DESCRIPTION),
                   (f"binaries/linux64/{MODEL_IDENTIFIER}.so", lib),
                   (f"sources/{SOURCE.name}", SOURCE), (f"sources/{CRC32.name}", CRC32)]
        with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as z:
            for arcname, path in members:
                info = zipfile.ZipInfo(arcname, date_time=(2020, 1, 1, 0, 0, 0))
                info.compress_type = zipfile.ZIP_DEFLATED
                info.external_attr = 0o755 << 16 if arcname.endswith(".so") else 0o644 << 16
                z.writestr(info, path.read_bytes())
        replace_atomically(partial, fmu)
    if cross.win64_compiler():
        cross.add_win64(fmu, WIN64_FLAGS)
    return fmu
