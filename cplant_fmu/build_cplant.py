"""Build the native C chain plant FMU (``gptc build`` calls :func:`build`).

``cplant_fmu/cchainplant.c`` is the plant's glue on the shared native runtime
(``native_fmu/runtime.h``); native_fmu/build_native.py generates its variables header from the
committed ``modelDescription.xml`` (whose GUID it compiles in), makes the one translation unit
(:func:`source_text`), compiles it against the standard FMI 2.0 headers that fmpy ships
(``fmpy/c-code``) with the system C compiler into ``binaries/linux64/CChainPlant.so`` and zips it
with ``modelDescription.xml`` and the sources (``sources/cchainplant.c``, that translation unit,
and ``sources/crc32.h``) into ``DEST/CChainPlant.fmu`` (default DEST: ``fmus/``).  The binary is
a build output, not committed.

Compiler flags: those of native_fmu/build_native.py (``-ffp-contract=off``: no fused
multiply-add, so the RK4 arithmetic is the same IEEE sequence as the Python plant's and the two
agree bit for bit on any processor; ``-fvisibility=hidden``: only the fmi2* functions are
exported).  ``CC`` in the environment overrides the compiler (default ``gcc``, else ``cc``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

HERE = Path(__file__).resolve().parent

# the project's C build helpers (compiler and fmi2_headers are used by tests/faulty_fmus.py too)
from fmu_front.build_front import BuildError, compiler, fmi2_headers  # noqa: E402,F401
from native_fmu import build_native  # noqa: E402

SOURCE = HERE / "cchainplant.c"
CRC32 = build_native.CRC32
MODEL_DESCRIPTION = HERE / "modelDescription.xml"
MODEL_IDENTIFIER = "CChainPlant"
CFLAGS = build_native.CFLAGS


def source_text() -> str:
    """The plant's one translation unit (the glue with its variables header and the runtime
    inlined): what the FMU ships as sources/cchainplant.c and is compiled."""
    return build_native.sources(MODEL_IDENTIFIER, SOURCE,
                                model_description=MODEL_DESCRIPTION.read_text())[SOURCE.name]


def build(dest: Path, extra_flags: Sequence[str] = ()) -> Path:
    """Compile (with ``extra_flags``) and zip ``dest/CChainPlant.fmu``; returns its path."""
    return build_native.build(MODEL_IDENTIFIER, SOURCE, dest,
                              model_description=MODEL_DESCRIPTION.read_text(),
                              extra_flags=extra_flags)
