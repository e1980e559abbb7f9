"""Python modules that pythonfmu FMUs bring, and the clash of two versions in one process.

All pythonfmu FMUs in one process share one interpreter and one ``sys.modules``: the first
module of a name wins.  Two FMUs whose resources hold a module of the same name in different
versions (two builds of ``ChainPlant.fmu``, one edited; FMUs built from two checkouts of
``gptc``) would silently run the first one's code for both.  So before FMUs run in a process,
their modules are fingerprinted (file names and CRCs from the archive directory: nothing is
decompressed) and compared with each other and with what this process has imported already
(:func:`clashes`); the master refuses a clash with one line naming both FMUs and the module.
Components run in worker processes of their own (``--isolate``) cannot clash.
"""

from __future__ import annotations

import hashlib
import zipfile
from pathlib import Path
from typing import Dict, Iterable, List, Tuple

_FMU_MODULES: Dict[tuple, Dict[str, str]] = {}        # (path, mtime, size) -> {module: digest}
#: module -> (digest, FMU it came from) for every module FMUs imported into this process
IMPORTED: Dict[str, Tuple[str, str]] = {}


def module_digests(fmu: Path) -> Dict[str, str]:
    """Top-level Python modules and packages in the ``resources`` folder of the FMU file
    ``fmu``, each with a digest of its files (names and CRCs from the archive directory)."""
    fmu = Path(fmu)
    st = fmu.stat()
    key = (str(fmu), st.st_mtime_ns, st.st_size)
    if key not in _FMU_MODULES:
        groups: Dict[str, List[str]] = {}
        with zipfile.ZipFile(fmu) as z:
            for info in z.infolist():
                parts = info.filename.split("/")
                if len(parts) < 2 or parts[0] != "resources" or info.is_dir() \
                        or "__pycache__" in parts:
                    continue
                if len(parts) == 2:
                    if not parts[1].endswith(".py"):
                        continue
                    name = parts[1][:-3]
                else:
                    name = parts[1]
                groups.setdefault(name, []).append(f"{info.filename}:{info.CRC:08x}")
        _FMU_MODULES[key] = {n: hashlib.sha1("\n".join(sorted(v)).encode()).hexdigest()[:16]
                             for n, v in groups.items()}
    return _FMU_MODULES[key]


def clashes(components: Iterable, imported: Dict[str, Tuple[str, str]] = None
            ) -> List[Tuple[str, str]]:
    """(component name, one-line problem) for every component whose FMU brings a Python module
    in another version than one of the components before it or a module this process imported
    (``imported``, default :data:`IMPORTED`).  components: objects with ``name`` and ``fmu``."""
    seen: Dict[str, Tuple[str, str, str]] = {m: (d, f, "") for m, (d, f) in
                                             (IMPORTED if imported is None else imported).items()}
    problems = []
    for comp in components:
        for module, digest in module_digests(comp.fmu).items():
            first = seen.setdefault(module, (digest, str(comp.fmu), comp.name))
            if first[0] != digest:
                owner = f"component {first[2]!r} ({first[1]})" if first[2] else \
                    f"{first[1]}, which this process imported first"
                problems.append((comp.name, (
                    f"{comp.fmu.name} ({comp.fmu}) brings Python module {module!r} in another "
                    f"version than {owner}: in one process the first one's code would run for "
                    f"both (pythonfmu FMUs share sys.modules); run the components isolated "
                    f"(--isolate) or rebuild the FMUs from one source tree")))
                break
    return problems


def remember(components: Iterable) -> None:
    """Record the modules of these components as imported into this process."""
    for comp in components:
        for module, digest in module_digests(comp.fmu).items():
            IMPORTED.setdefault(module, (digest, str(comp.fmu)))
