"""Build a native FMI 2.0 co-simulation FMU of a block: its C glue on the shared runtime
(``native_fmu/runtime.h``, ``runtime.c``).

:func:`build` makes the block's one translation unit (:func:`amalgamate`: the glue with the
includes of its variables header, of the other generated headers, of ``runtime.h`` and of
``runtime.c`` inlined), compiles it (:func:`compile`) into ``binaries/linux64/<id>.so`` and zips
it with modelDescription.xml and the sources (that file and ``crc32.h``: all a rebuild needs,
e.g. fmpy's CMake build of the FMU's ``<SourceFiles>``) into ``DEST/<block>.fmu``, atomically.

The model description is either derived from the block's Python FMU (``python_fmu``: the same
variables, the GUID :func:`native_guid` of the sources, see :mod:`native_fmu.variables`) or
given (``model_description``: used as it is, its GUID compiled in; CChainPlant's).

Compiler flags: ``-shared -fPIC -O2 -ffp-contract=off -fno-builtin-pow -fvisibility=hidden
-std=c99 -Wall -Wextra -pthread ... -lm`` (:data:`gptc.ccode.CFLAGS`: no fused multiply-add and
libm's pow, so the arithmetic is the IEEE sequence of the Python core's; only the fmi2*
functions exported); ``extra_flags`` adds flags (the sanitizer
build of the tests); ``CC`` in the environment overrides the compiler.
"""

from __future__ import annotations

import hashlib
import re
import tempfile
import zipfile
from pathlib import Path
from typing import Dict, Mapping, Optional, Sequence

from fmu_front.build_front import BuildError, compile_shared, replace_atomically
from gptc import ccode
from native_fmu import variables

HERE = Path(__file__).resolve().parent
RUNTIME_H = HERE / "runtime.h"
RUNTIME_C = HERE / "runtime.c"
CRC32 = HERE.parent / "fmu_front" / "crc32.h"
CFLAGS = ["-shared", "-fPIC", "-O2", *ccode.CFLAGS, "-fvisibility=hidden", "-std=c99",
          "-Wall", "-Wextra", "-pthread"]
LINUX64 = "linux64"
_INCLUDE = re.compile(r'^#include "([^"]+)"[^\n]*\n', re.M)


def variables_header_name(block_name: str) -> str:
    """The file name of the generated variables header of the block ``block_name``, as its glue
    includes it."""
    return f"{block_name.lower()}_variables.h"


def amalgamate(glue: str, headers: Mapping[str, str]) -> str:
    """The glue text with each ``#include "NAME"`` of ``headers`` (name: text; runtime.h and
    runtime.c are added) replaced by that text, recursively, the first time only (later ones
    are dropped); other includes (crc32.h, the FMI headers, the system's) are kept."""
    files = {RUNTIME_H.name: RUNTIME_H.read_text(), RUNTIME_C.name: RUNTIME_C.read_text(),
             **headers}
    done = set()

    def inline(m: re.Match) -> str:
        name = m.group(1)
        if name not in files:
            return m.group(0)
        if name in done:
            return ""
        done.add(name)
        return (f"/* ---- {name} (inlined by native_fmu/build_native.py) ---- */\n"
                + _INCLUDE.sub(inline, files[name]) + f"/* ---- end of {name} ---- */\n")

    return _INCLUDE.sub(inline, glue)


def compile(sources: Sequence[Path], out: Path, target: Optional[str] = None,
            extra_flags: Sequence[str] = ()) -> Path:
    """Compile the C ``sources`` (with the FMI 2.0 headers, crc32.h and the sources' folders
    on the include path) into the shared library ``out`` for ``target`` (None: this machine,
    linux64; other platforms are not built here), with ``extra_flags`` after the project's;
    BuildError with the compiler's output."""
    if target not in (None, LINUX64):
        raise BuildError(f"native FMUs are built for {LINUX64} here, not {target}")
    dirs = sorted({str(Path(s).resolve().parent) for s in sources} | {str(CRC32.parent)})
    return compile_shared(f"the native library {Path(out).name}",
                          [*CFLAGS, *extra_flags, *(f"-I{d}" for d in dirs),
                           *map(str, sources), "-lm"], Path(out))


def native_guid(block_name: str, glue: str, headers: Mapping[str, str], unsigned_md: str) -> str:
    """The GUID of a native FMU derived from a Python FMU: uuid5 of the block name
    ``block_name`` and the SHA-256 of the ``glue``, the generated ``headers``, the runtime,
    crc32.h and the native model description with an empty GUID ``unsigned_md`` (so the same
    sources give the same GUID)."""
    digest = hashlib.sha256()
    texts = [glue, *(f"{k}\n{v}" for k, v in sorted(headers.items())), RUNTIME_H.read_text(),
             RUNTIME_C.read_text(), CRC32.read_text(), unsigned_md]
    for text in texts:
        digest.update(text.encode())
        digest.update(b"\0")
    return variables.native_guid(block_name, digest.hexdigest())


def python_model_description(python_fmu: Path) -> str:
    """The modelDescription.xml text of the FMU at ``python_fmu``."""
    with zipfile.ZipFile(python_fmu) as z:
        return z.read("modelDescription.xml").decode()


def sources(block_name: str, glue_c: Path, generated_headers: Mapping[str, str] = {},
            python_fmu: Optional[Path] = None, model_description: Optional[str] = None
            ) -> Dict[str, str]:
    """The modelDescription.xml and the source file of the FMU of block ``block_name`` whose
    glue is the file ``glue_c`` and generated headers ``generated_headers`` (file name: text):
    {"modelDescription.xml": text, "<glue file name>": the amalgamated translation unit}.  Exactly one of python_fmu (derive
    the description and GUID) and model_description (use it and its GUID) is given."""
    if (python_fmu is None) == (model_description is None):
        raise BuildError("give either python_fmu or model_description")
    glue = Path(glue_c).read_text()
    if model_description is None:
        python_md = python_model_description(python_fmu)
        unsigned = variables.model_description(python_md, "", Path(glue_c).name)
        guid = native_guid(block_name, glue, generated_headers, unsigned)
        model_description = variables.model_description(python_md, guid, Path(glue_c).name)
    headers = {**generated_headers,
               variables_header_name(block_name): variables.header(model_description)}
    return {"modelDescription.xml": model_description,
            Path(glue_c).name: amalgamate(glue, headers)}


def build(block_name: str, glue_c: Path, dest: Path, generated_headers: Mapping[str, str] = {},
          python_fmu: Optional[Path] = None, model_description: Optional[str] = None,
          extra_flags: Sequence[str] = ()) -> Path:
    """Compile (with ``extra_flags``) and zip ``dest/<block_name>.fmu`` (see :func:`sources`
    for glue_c, generated_headers, python_fmu and model_description); returns its path."""
    files = sources(block_name, glue_c, generated_headers, python_fmu, model_description)
    model_id = variables.model_identifier_of(files["modelDescription.xml"])
    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    fmu = dest / f"{block_name}.fmu"
    with tempfile.TemporaryDirectory(prefix="native_build_") as tmp:
        source = Path(tmp) / Path(glue_c).name
        source.write_text(files[source.name])
        lib = compile([source], Path(tmp) / f"{model_id}.so", extra_flags=extra_flags)
        members = [("modelDescription.xml", files["modelDescription.xml"].encode()),
                   (f"binaries/{LINUX64}/{model_id}.so", lib.read_bytes()),
                   (f"sources/{source.name}", source.read_bytes()),
                   (f"sources/{CRC32.name}", CRC32.read_bytes())]
        partial = Path(tmp) / fmu.name
        with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as z:
            for arcname, data in members:
                info = zipfile.ZipInfo(arcname, date_time=(2020, 1, 1, 0, 0, 0))
                info.compress_type = zipfile.ZIP_DEFLATED
                info.external_attr = 0o755 << 16 if arcname.endswith(".so") else 0o644 << 16
                z.writestr(info, data)
        replace_atomically(partial, fmu)
    return fmu
