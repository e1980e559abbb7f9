"""The front library of the project's Python FMUs (Linux x86-64), built into them by ``gptc build``.

pythonfmu's FmuBuilder packs a slave script with pythonfmu's own prebuilt binaries.  Those are
not fit for a host's process: they crash it on legal calls (a resource location with '%', a
state blob they did not write), return OK on illegal ones, and corrupt the heap at exit (their
library destructor resets a static ``std::shared_ptr`` the C++ runtime already destroyed).
:func:`wrap` post-processes an FMU built by FmuBuilder:

- ``binaries/linux64/<modelIdentifier>.so`` becomes the front library, compiled here from the C
  sources of this folder (see ``front.h``) with the system C compiler: the whole FMI 2.0
  co-simulation interface over the pythonfmu slave, with argument and state-machine checks,
  loading Python when the host process has none.  ``bridge.py``, its Python half, is compiled
  into the library as text (a generated header), so that it always matches its C half;
- pythonfmu's win64 binary is removed: it is pythonfmu's library alone, untested, with the
  faults above, so the FMU declares the one platform it is built and tested for;
- ``resources/fmu_front.txt`` (:data:`RECORD`) records what the library needs: the Python this
  build runs on (its version, the path of its shared libpython from sysconfig ``LIBDIR`` /
  ``INSTSONAME``, the soname as the fallback looked up through the library search path, its
  home ``sys.base_prefix``), the model's GUID, and the slave's module and class.

FMI 3.0: :func:`wrap3` post-processes an FMU built by pythonfmu3's FmuBuilder the same way:
``binaries/x86_64-linux/<modelIdentifier>.so`` (pythonfmu3's ``libpythonfmu-export.so``, which
needs libpython in the host process already and checks nothing) becomes the FMI 3.0 front
library (:func:`compile_library` with ``fmi=3``: ``fmi3_front.c`` over the same shared sources),
pythonfmu3's other platforms are removed, and the record is written with the model's
instantiation token as its ``guid``.  The other build calls, for each FMI 3.0 FMU::

    front3 = build_front.compile_library(tmp / "front3.so", fmi=3)   # once per build
    build_front.wrap3(fmu_path, front3)                              # in place

Compiler flags: ``-shared -fPIC -O2 -fvisibility=hidden`` (only the fmi2* (fmi3*) functions
are exported: checked with ``nm -D --defined-only`` against :data:`FMI2_FUNCTIONS`
(:func:`fmi3_functions`, every function fmi3Functions.h declares)) and
``-Wl,-Bsymbolic`` (the library's own references bind to itself); ``CC`` in the environment
overrides the compiler (default ``gcc``, else ``cc``), ``extra_flags`` of
:func:`compile_library` adds flags (the sanitizer build of the tests).  Running this file wraps
FMUs in place (they must come straight from FmuBuilder).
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
from typing import Dict, List, Optional, Sequence, Set

HERE = Path(__file__).resolve().parent
#: the version-neutral sources, in both libraries
SHARED_SOURCES = [HERE / name for name in ("slave.c", "core.c", "python_host.c",
                                           "find_libpython.c", "uri.c", "record.c",
                                           "state_blob.c")]
C_SOURCES = [HERE / "fmi2_front.c", *SHARED_SOURCES]   # the FMI 2.0 library
C_SOURCES3 = [HERE / "fmi3_front.c", *SHARED_SOURCES]  # the FMI 3.0 library
HEADERS = [HERE / "front.h", HERE / "crc32.h"]
BRIDGE = HERE / "bridge.py"
RECORD = "resources/fmu_front.txt"      # read by record.c (FRONT_RECORD)
PLATFORM3 = "x86_64-linux"              # FMI 3.0's platform tuple of the library
ENV_LIBPYTHON = "GPTC_LIBPYTHON"        # overrides the recorded libpython (FRONT_ENV_LIBPYTHON)
CFLAGS = ["-shared", "-fPIC", "-O2", "-fvisibility=hidden", "-Wl,-Bsymbolic", "-std=c99",
          "-Wall", "-Wextra", "-pthread"]

#: the functions of an FMI 2.0 co-simulation FMU (the standard's fmi2Functions.h)
FMI2_FUNCTIONS = frozenset(
    "fmi2" + name for name in (
        "GetTypesPlatform GetVersion SetDebugLogging Instantiate FreeInstance SetupExperiment "
        "EnterInitializationMode ExitInitializationMode Terminate Reset GetReal GetInteger "
        "GetBoolean GetString SetReal SetInteger SetBoolean SetString GetFMUstate SetFMUstate "
        "FreeFMUstate SerializedFMUstateSize SerializeFMUstate DeSerializeFMUstate "
        "GetDirectionalDerivative SetRealInputDerivatives GetRealOutputDerivatives DoStep "
        "CancelStep GetStatus GetRealStatus GetIntegerStatus GetBooleanStatus "
        "GetStringStatus").split())


class BuildError(RuntimeError):
    """A C library or FMU could not be built or attached (no compiler, a compiler error, an FMU
    that is not FmuBuilder's); also cplant_fmu/build_cplant.py's."""


def sources() -> List[Path]:
    """The files the front library is made from (they go into the FMUs' source digest)."""
    return [HERE / "fmi3_front.c", *C_SOURCES, *HEADERS, BRIDGE, Path(__file__).resolve()]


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


def bridge_header(text: str) -> str:
    """bridge_source.h: the Python source ``text`` as the C string BRIDGE_SOURCE."""
    lines = []
    for line in text.splitlines(keepends=True):
        escaped = line.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")
        lines.append(f'    "{escaped}"')
    return ("/* generated by fmu_front/build_front.py from fmu_front/bridge.py */\n"
            "static const char BRIDGE_SOURCE[] =\n" + "\n".join(lines) + ";\n")


def compile_library(out: Path, extra_flags: Sequence[str] = (), fmi: int = 2) -> Path:
    """Compile the front library of FMI version ``fmi`` (2 or 3) into the shared library
    ``out``; extra_flags: more compiler flags (e.g. ``-fsanitize=address,undefined``)."""
    if fmi not in (2, 3):
        raise BuildError(f"no front library for FMI version {fmi!r} (2 or 3)")
    with tempfile.TemporaryDirectory(prefix="fmu_front_") as tmp:
        (Path(tmp) / "bridge_source.h").write_text(bridge_header(BRIDGE.read_text()))
        return compile_shared(f"the FMI {fmi}.0 front library",
                              [*CFLAGS, *extra_flags, f"-I{HERE}", f"-I{tmp}",
                               *map(str, C_SOURCES if fmi == 2 else C_SOURCES3), "-ldl",
                               "-lm"], out)


def fmi3_functions() -> Set[str]:
    """Every function fmi3Functions.h (fmpy's copy of the standard's header) declares: what an
    FMI 3.0 binary exports (the interfaces it does not implement answer fmi3Error)."""
    text = (fmi2_headers() / "fmi3Functions.h").read_text()
    return set(re.findall(r"^FMI3_Export\s+\w+TYPE\s+(fmi3\w+);", text, re.M))


def exported_fmi2(library: Path, prefix: str = "fmi2") -> Set[str]:
    """The fmi2* (prefix: fmi3, the fmi3*) functions a shared library defines in its dynamic
    symbol table."""
    nm = shutil.which("nm")
    if not nm:
        raise BuildError("nm (binutils) not found: needed to compare the exported functions")
    proc = subprocess.run([nm, "-D", "--defined-only", str(library)], capture_output=True,
                          text=True)
    if proc.returncode != 0:
        raise BuildError(f"nm -D --defined-only {library} failed: {proc.stderr.strip()}")
    return {m.group(1) for m in re.finditer(rf"^\S+\s+[TtWi]\s+({prefix}\w+)$", proc.stdout,
                                            re.M)}


def python_record() -> Dict[str, str]:
    """The Python this build runs on, as python_host.c reads it from :data:`RECORD`."""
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


def record_text(record: Optional[Dict[str, str]] = None, model: Optional[Dict[str, str]] = None
                ) -> str:
    """The text of :data:`RECORD`: ``record`` (default: :func:`python_record`) and the model's
    entries ``model`` (guid, slave_module, slave_class)."""
    record = python_record() if record is None else record
    lines = ["# What the FMU's library (binaries/linux64, fmu_front/) needs: the Python this FMU",
             "# was built with (its shared libpython is loaded when the host process has no",
             f"# Python; {ENV_LIBPYTHON} overrides the path, the soname is the fallback; it runs",
             "# with this home), the model's GUID and the pythonfmu slave's module and class.",
             *(f"{k}={v}" for k, v in {**record, **(model or {})}.items())]
    return "\n".join(lines) + "\n"


def python_part(text: str) -> str:
    """The lines of a :data:`RECORD` text that describe the Python (what gptc build
    compares to decide whether an FMU is fresh)."""
    keys = set(python_record())
    return "".join(ln + "\n" for ln in text.splitlines() if ln.split("=", 1)[0] in keys)


def model_entries(fmu: Path) -> Dict[str, str]:
    """guid (FMI 3.0: the instantiationToken), modelIdentifier, slave_module and slave_class of
    an FMU built by pythonfmu's or pythonfmu3's FmuBuilder."""
    import xml.etree.ElementTree as ET

    with zipfile.ZipFile(fmu) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
        try:
            module = z.read("resources/slavemodule.txt").decode().strip()
        except KeyError:
            raise BuildError(f"{fmu} has no resources/slavemodule.txt (not built by pythonfmu's "
                             f"FmuBuilder)") from None
    cs = root.find("CoSimulation")
    guid = root.get("guid") or root.get("instantiationToken")
    if cs is None or not cs.get("modelIdentifier") or not guid:
        raise BuildError(f"{fmu} has no co-simulation model identifier or no GUID")
    return {"guid": guid, "modelIdentifier": cs.get("modelIdentifier"),
            "slave_module": module, "slave_class": root.get("modelName")}


def wrap(fmu: Path, front: Path, record: Optional[Dict[str, str]] = None) -> Path:
    """Make the front library ``front`` (from :func:`compile_library`) the binary of an FMU
    built by pythonfmu, in place (atomically replaced)."""
    return _wrap(Path(fmu), front, record, 2)


def wrap3(fmu: Path, front: Path, record: Optional[Dict[str, str]] = None) -> Path:
    """Make the FMI 3.0 front library ``front`` (from :func:`compile_library` with ``fmi=3``)
    the binary (``binaries/x86_64-linux/<modelIdentifier>.so``) of an FMU built by pythonfmu3,
    in place (atomically replaced); its other platforms' binaries are removed and
    :data:`RECORD` is written (``record``: the Python part, default :func:`python_record`)."""
    return _wrap(Path(fmu), front, record, 3)


def _wrap(fmu: Path, front: Path, record: Optional[Dict[str, str]], fmi: int) -> Path:
    model = model_entries(fmu)
    model_id = model.pop("modelIdentifier")
    binary = f"binaries/{'linux64' if fmi == 2 else PLATFORM3}/{model_id}.so"
    record = python_record() if record is None else record
    if not record["libpython"]:
        print(f"warning: {sys.executable} has no shared libpython ({record['soname']} not found):"
              f" {fmu.name} will load in Python hosts only", file=sys.stderr)
    ours = exported_fmi2(front, f"fmi{fmi}")
    wanted = FMI2_FUNCTIONS if fmi == 2 else fmi3_functions()
    if ours != wanted:
        raise BuildError(f"the front library {front} exports other functions than FMI {fmi}.0 "
                         f"co-simulation: missing {sorted(wanted - ours)}, extra "
                         f"{sorted(ours - wanted)}")
    with tempfile.TemporaryDirectory(prefix="fmu_front_") as tmp:
        with zipfile.ZipFile(fmu) as src:
            names = src.namelist()
            if RECORD in names:
                raise BuildError(f"{fmu} already has a front library ({RECORD})")
            if binary not in names:
                raise BuildError(f"{fmu} has no {binary}")
            partial = Path(tmp) / fmu.name
            with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as dst:
                for item in src.infolist():
                    if item.filename.startswith("binaries/") and item.filename != binary:
                        continue  # pythonfmu's other platforms (win64, x86_64-windows)
                    if item.filename == binary:
                        dst.writestr(_member(binary, item), front.read_bytes())
                    else:
                        dst.writestr(item, src.read(item))
                dst.writestr(_member(RECORD, None, 0o644), record_text(record, model))
        replace_atomically(partial, fmu)
    return fmu


def _member(name: str, like: Optional[zipfile.ZipInfo], mode: int = 0o755) -> zipfile.ZipInfo:
    info = zipfile.ZipInfo(name, date_time=like.date_time if like else (2020, 1, 1, 0, 0, 0))
    info.compress_type = zipfile.ZIP_DEFLATED
    info.external_attr = mode << 16
    return info
