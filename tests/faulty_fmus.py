"""FMUs that misbehave, for the tests: the project's C chain plant (cplant_fmu/cchainplant.c)
compiled from a patched copy with one fault in one FMI function, from a time on.

The shipped plant is not changed: the copy gets, as the first statement of the chosen function,
``if (<time> >= AT) { FAULT }`` (fmi2DoStep compares its currentCommunicationPoint; the other
functions fault at every call).  Faults: ``segv`` (a NULL dereference), ``abort``, ``exit0``
(``exit(0)``), ``hang`` (``pause()`` forever: no CPU used), ``spin`` (an endless busy loop),
``fork_segv`` (forks a child that sleeps in pause() forever, holding the worker's pipes, then
dereferences NULL),
``error`` / ``discard`` / ``fatal`` (the status returned without logging anything), ``null``
(fmi2Instantiate returns NULL without a message), ``logged_error`` (logs an Error, returns
fmi2Error).  ``guid`` builds the plant unchanged with another GUID in its modelDescription.xml
(fmi2Instantiate then logs a GUID mismatch and returns NULL).

:func:`build_spin` builds a Python FMU (tests/data/gptc_spin_plant.py, with the project's front
library) whose step never ends in Python code.

:func:`shared` and :func:`shared_spin` are those FMUs built once per test session and shared by
its processes (tests/shared.py); the tests only read them.
"""

from __future__ import annotations

import re
import subprocess
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
from cplant_fmu import build_cplant
import shared as _shared

FAULTS = {
    "segv": "*(volatile int *)0 = 1;",
    "abort": "abort();",
    "exit0": "exit(0);",
    "hang": "for (;;) pause();",
    "spin": "for (volatile unsigned long i = 0;; i++) { }",
    "fork_segv": "if (fork() == 0) { for (;;) pause(); } *(volatile int *)0 = 1;",
    "error": "return fmi2Error;",
    "discard": "return fmi2Discard;",
    "fatal": "return fmi2Fatal;",
    "logged_error": 'log_error(c, "InjectedFault: the test plant refuses this call"); '
                    "return fmi2Error;",
}
# the first line of each function's body, after which the fault goes
_ANCHORS = {
    "fmi2DoStep": '    ENTER(comp, "fmi2DoStep", MODE_STEPPING);\n',
    "fmi2ExitInitializationMode": None,
    "fmi2GetReal": None,
    "fmi2SetReal": None,
    "fmi2Instantiate": None,
}


def _patched_source(function: str, fault: str, at: float) -> str:
    src = build_cplant.source_text()
    src = src.replace('#include <string.h>\n', '#include <string.h>\n#include <unistd.h>\n', 1)
    if fault == "null":
        body = "return NULL;"
    else:
        body = FAULTS[fault]
    if function == "fmi2DoStep":
        anchor = _ANCHORS[function]
        assert src.count(anchor) == 1
        return src.replace(anchor, anchor + f"    if (currentCommunicationPoint >= {at!r}) "
                                            f"{{ {body} }}\n", 1)
    m = re.search(rf"^\S.*\b{function}\([^)]*\)\s*\{{\n", src, flags=re.M | re.S)
    assert m, function
    head_end = m.end()
    # after the instance pointer: the ENTER line of the function, or its declaration
    d = re.compile(rf'(?:    [^\n]*\n)*?    (?:ENTER\(comp, "{function}"[^\n]*|Instance \*c;)\n')\
        .match(src, head_end)
    insert = d.end() if d else head_end
    return src[:insert] + f"    {{ {body} }}\n" + src[insert:]


def rewritten(src: Path, dst: Path, member: str, edit) -> Path:
    """dst: a copy of the FMU src with ``member`` replaced by ``edit(its bytes)`` (another build
    of the same FMU: the same names, other code); returns dst."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zout:
        for info in zin.infolist():
            data = zin.read(info)
            zout.writestr(info, edit(data) if info.filename == member else data)
    return dst


def build_spin(dest: Path) -> Path:
    """dest/SpinPlant.fmu: tests/data/gptc_spin_plant.py built as the project's FMUs are."""
    from gptc_studies import build as project_build

    block = project_build.Block("SpinPlant", "tests/data/gptc_spin_plant.py")
    Path(dest).mkdir(parents=True, exist_ok=True)
    return project_build.build(block, Path(dest))


def build(dest: Path, fault: str, function: str = "fmi2DoStep", at: float = 0.5,
          name: str = None) -> Path:
    """dest/<name>.fmu: the C plant with the fault in the function (from t >= at for
    fmi2DoStep); fault ``guid``: unchanged code, another GUID in the modelDescription."""
    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    name = name or f"cplant_{fault}_{function}"
    work = dest / f"{name}.build"
    work.mkdir(exist_ok=True)
    source = work / "cchainplant.c"
    source.write_text(build_cplant.source_text() if fault == "guid" else
                      _patched_source(function, fault, at))
    lib = work / "CChainPlant.so"
    cmd = [build_cplant.compiler(), *build_cplant.CFLAGS, "-Wno-unused-parameter",
           "-Wno-unreachable-code", f"-I{build_cplant.fmi2_headers()}",
           f"-I{build_cplant.CRC32.parent}", str(source), "-o", str(lib), "-lm"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)}: {proc.stderr}")
    xml = build_cplant.MODEL_DESCRIPTION.read_text()
    if fault == "guid":
        xml = re.sub(r'guid="[^"]+"', 'guid="{00000000-0000-0000-0000-000000000000}"', xml)
    fmu = dest / f"{name}.fmu"
    with zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("modelDescription.xml", xml)
        info = zipfile.ZipInfo("binaries/linux64/CChainPlant.so", date_time=(2020, 1, 1, 0, 0, 0))
        info.external_attr = 0o755 << 16
        z.writestr(info, lib.read_bytes())
    return fmu


def shared(fault: str, function: str = "fmi2DoStep", at: float = 0.5, name: str = None) -> Path:
    """:func:`build` once per test session, in the session's shared folder (read-only for the
    tests)."""
    key = f"faulty_fmu:{fault}:{function}:{at!r}:{name}"
    return _shared.folder(key, lambda dest: build(dest, fault, function, at, name)) / \
        f"{name or f'cplant_{fault}_{function}'}.fmu"


def shared_spin() -> Path:
    """:func:`build_spin` once per test session, in the session's shared folder."""
    return _shared.folder("spin_plant", build_spin) / "SpinPlant.fmu"
