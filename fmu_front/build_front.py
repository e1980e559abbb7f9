"""The front library of the project's Python FMUs (linux64):  python fmu_front/build_front.py FMU...

pythonfmu's binary (``binaries/linux64/<modelIdentifier>.so``, a copy of its prebuilt
``libpythonfmu-export.so``) leaves the ``Py*`` symbols unresolved, so a host process that is not
Python cannot load it.  :func:`wrap` post-processes an FMU built by pythonfmu's FmuBuilder:

- pythonfmu's library moves to ``binaries/linux64/libpythonfmu-export.so`` (:data:`INNER`);
- ``fmu_front.c``, compiled here with the system C compiler, becomes
  ``binaries/linux64/<modelIdentifier>.so``: it exports the same fmi2* functions (checked with
  ``nm -D --defined-only``), loads the shared libpython when the process has no Python, then
  pythonfmu's library, and forwards every call (see the comment at the top of fmu_front.c);
- ``resources/libpython.txt`` (:data:`RECORD`) records the Python this build runs on: its
  version, the path of its shared libpython (sysconfig ``LIBDIR`` / ``INSTSONAME``), the soname
  (the fallback, looked up through the library search path) and its home (``sys.base_prefix``).

The win64 binary pythonfmu ships is left as it is.  Compiler flags: ``-shared -fPIC -O2
-fvisibility=hidden`` (only the fmi2* functions are exported) and ``-Wl,-Bsymbolic`` (the
library's own references bind to itself); ``CC`` in the environment overrides the compiler
(default ``gcc``, else ``cc``).  Running this file wraps FMUs in place (they must come straight
from FmuBuilder).
"""

from __future__ import annotations

import os
import platform
import re
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import zipfile
from pathlib import Path
from typing import Dict, List, Optional, Set

HERE = Path(__file__).resolve().parent
SOURCE = HERE / "fmu_front.c"
INNER = "libpythonfmu-export.so"       # pythonfmu's library, next to the front library
RECORD = "resources/libpython.txt"      # read by fmu_front.c (FRONT_RECORD)
ENV_LIBPYTHON = "GPTC_LIBPYTHON"        # overrides the recorded libpython (FRONT_ENV_LIBPYTHON)
CFLAGS = ["-shared", "-fPIC", "-O2", "-fvisibility=hidden", "-Wl,-Bsymbolic", "-std=c99",
          "-Wall", "-Wextra", "-pthread"]


class BuildError(RuntimeError):
    """A C library or FMU could not be built or attached (no compiler, a compiler error, an FMU
    whose pythonfmu library exports other functions); also cplant_fmu/build_cplant.py's."""


def sources() -> List[Path]:
    """The files the front library is made from (they go into the FMUs' source digest)."""
    return [SOURCE, Path(__file__).resolve()]


def compiler() -> str:
    """The system C compiler: ``CC`` from the environment, else gcc, else cc."""
    cc = os.environ.get("CC") or shutil.which("gcc") or shutil.which("cc")
    if not cc:
        raise BuildError("no C compiler found (install gcc or set CC)")
    return cc


def fmi2_headers() -> Path:
    """The folder holding fmi2Functions.h, fmi2FunctionTypes.h and fmi2TypesPlatform.h (the
    FMI 2.0 headers fmpy ships)."""
    import fmpy

    folder = Path(fmpy.__file__).resolve().parent / "c-code"
    if not (folder / "fmi2Functions.h").is_file():
        raise BuildError(f"FMI 2.0 headers not found in {folder} (fmpy installation)")
    return folder


def compile_shared(what: str, args: List[str], out: Path) -> Path:
    """Compile the shared library ``out`` (linux64 only) with the compiler, the FMI 2.0 headers
    and the flags and sources ``args``; BuildError with the compiler's output if it fails (its
    warnings go to stderr: the sources are meant to compile cleanly).  what: the library's name
    in the messages."""
    if platform.system() != "Linux" or sys.maxsize <= 2**32:
        raise BuildError(f"{what} is built for linux64 only, this is {platform.system()} "
                         f"{platform.machine()}")
    cmd = [compiler(), f"-I{fmi2_headers()}", *args, "-o", str(out)]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise BuildError(f"{' '.join(cmd)} failed ({proc.returncode}):\n{proc.stderr}")
    if proc.stderr.strip():
        print(proc.stderr, file=sys.stderr)
    return out


def replace_atomically(partial: Path, dest: Path) -> None:
    """Put the file ``partial`` at ``dest`` by a rename of a sibling copy: a process reading
    the old ``dest`` (e.g. an extracted FMU's archive) is not disturbed."""
    part = dest.with_suffix(dest.suffix + ".part")
    shutil.copyfile(partial, part)
    os.replace(part, dest)


def compile_library(out: Path) -> Path:
    """Compile fmu_front.c into the shared library ``out``."""
    return compile_shared("the front library", [*CFLAGS, f"-DFRONT_INNER_LIBRARY=\"{INNER}\"",
                                                str(SOURCE), "-ldl"], out)


def exported_fmi2(library: Path) -> Set[str]:
    """The fmi2* functions a shared library defines in its dynamic symbol table."""
    nm = shutil.which("nm")
    if not nm:
        raise BuildError("nm (binutils) not found: needed to compare the exported functions")
    proc = subprocess.run([nm, "-D", "--defined-only", str(library)], capture_output=True,
                          text=True)
    if proc.returncode != 0:
        raise BuildError(f"nm -D --defined-only {library} failed: {proc.stderr.strip()}")
    return {m.group(1) for m in re.finditer(r"^\S+\s+[TtWi]\s+(fmi2\w+)$", proc.stdout, re.M)}


def python_record() -> Dict[str, str]:
    """The Python this build runs on, as fmu_front.c reads it from :data:`RECORD`."""
    version = f"{sys.version_info.major}.{sys.version_info.minor}"
    soname = sysconfig.get_config_var("INSTSONAME") or ""
    if ".so" not in soname:  # a static build names its .a here: the conventional soname
        soname = f"libpython{version}{sys.abiflags}.so.1.0"
    path = ""
    for d in filter(None, [sysconfig.get_config_var("LIBDIR"), str(Path(sys.base_prefix) / "lib")]):
        if (Path(d) / soname).is_file():
            path = str(Path(d) / soname)
            break
    return {"version": version, "libpython": path, "soname": soname, "home": sys.base_prefix}


def record_text(record: Optional[Dict[str, str]] = None) -> str:
    record = python_record() if record is None else record
    lines = ["# The Python this FMU was built with: binaries/linux64's front library loads its",
             f"# shared libpython when the host process has no Python ({ENV_LIBPYTHON} overrides",
             "# the path; the soname is the fallback) and runs it with this home.",
             *(f"{k}={v}" for k, v in record.items())]
    return "\n".join(lines) + "\n"


def model_identifier(fmu: Path) -> str:
    """The co-simulation model identifier in the FMU's modelDescription.xml."""
    import xml.etree.ElementTree as ET

    with zipfile.ZipFile(fmu) as z:
        cs = ET.fromstring(z.read("modelDescription.xml")).find("CoSimulation")
    if cs is None or not cs.get("modelIdentifier"):
        raise BuildError(f"{fmu} has no co-simulation model identifier")
    return cs.get("modelIdentifier")


def wrap(fmu: Path, front: Path, record: Optional[Dict[str, str]] = None) -> Path:
    """Attach the front library ``front`` (from :func:`compile_library`) to an FMU built by
    pythonfmu, in place (atomically replaced)."""
    fmu = Path(fmu)
    model_id = model_identifier(fmu)
    binary = f"binaries/linux64/{model_id}.so"
    inner = f"binaries/linux64/{INNER}"
    record = python_record() if record is None else record
    if not record["libpython"]:
        print(f"warning: {sys.executable} has no shared libpython ({record['soname']} not found):"
              f" {fmu.name} will load in Python hosts only", file=sys.stderr)
    with tempfile.TemporaryDirectory(prefix="fmu_front_") as tmp:
        with zipfile.ZipFile(fmu) as src:
            names = src.namelist()
            if inner in names or RECORD in names:
                raise BuildError(f"{fmu} already has a front library ({inner})")
            if binary not in names:
                raise BuildError(f"{fmu} has no {binary}")
            original = Path(tmp) / INNER
            original.write_bytes(src.read(binary))
            theirs, ours = exported_fmi2(original), exported_fmi2(front)
            missing, extra = theirs - ours, ours - theirs
            if missing or extra:
                raise BuildError(f"the front library and pythonfmu's {binary} differ in the fmi2 "
                                 f"functions they export: missing {sorted(missing)}, "
                                 f"extra {sorted(extra)}")
            partial = Path(tmp) / fmu.name
            with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as dst:
                for item in src.infolist():
                    data = src.read(item)
                    if item.filename == binary:
                        dst.writestr(_member(inner, item), data)
                        dst.writestr(_member(binary, item), front.read_bytes())
                    else:
                        dst.writestr(item, data)
                dst.writestr(_member(RECORD, None, 0o644), record_text(record))
        replace_atomically(partial, fmu)
    return fmu


def _member(name: str, like: Optional[zipfile.ZipInfo], mode: int = 0o755) -> zipfile.ZipInfo:
    info = zipfile.ZipInfo(name, date_time=like.date_time if like else (2020, 1, 1, 0, 0, 0))
    info.compress_type = zipfile.ZIP_DEFLATED
    info.external_attr = mode << 16
    return info


def main(argv: Optional[List[str]] = None) -> int:
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("fmus", nargs="+", type=Path, help="FMUs built by pythonfmu")
    args = parser.parse_args(argv)
    try:
        with tempfile.TemporaryDirectory(prefix="fmu_front_") as tmp:
            front = compile_library(Path(tmp) / "front.so")
            for fmu in args.fmus:
                print(f"wrapped {wrap(fmu, front)}")
    except BuildError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
