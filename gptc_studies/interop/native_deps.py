"""Native libraries that the third-party hosts' binaries need, taken from PyPI wheels.

ecospy 0.7.2's ``libecosc.so`` (loaded by ``import ecospy``) and its ``ecos`` command-line
executable are linked against Intel TBB (``NEEDED libtbb.so.12``, no RUNPATH; 12 unversioned
``tbb::detail::r1`` entry points, all exported by the libtbb.so.12 of the tbb 2021.8.0 and
2023.2.0 wheels, checked with nm); its ``proxyfmu`` executable is not.  ecospy does not depend
on the ``tbb`` wheel, and that wheel installs ``libtbb.so.12`` into ``<prefix>/lib`` of the
environment (a ``.data`` file), which is on no loader path.  So, with ``tbb`` in this
project's ``test`` extra:

- ``preload_tbb()`` loads the wheel's ``libtbb.so.12`` into this process (``RTLD_GLOBAL``)
  before ``import ecospy``: the loader then satisfies libecosc.so's NEEDED entry with the
  library already loaded under that soname (``import_ecospy()`` does both);
- ``native_env(env)`` adds the wheel's library folder to ``LD_LIBRARY_PATH`` for a child
  process that needs TBB (the ``ecos`` executable).

Without the wheel, the system's ``libtbb.so.12`` is used if the loader finds one; if neither
exists, the error says which package to install.
"""

from __future__ import annotations

import ctypes
import importlib
import os
import sys
from importlib import metadata
from pathlib import Path
from typing import Dict, Mapping, Optional

TBB_SONAME = "libtbb.so.12"
TBB_REQUIREMENT = "tbb>=2021.8,<2024"  # as in pyproject.toml's test extra

_preloaded: Optional[str] = None


def tbb_library() -> Optional[Path]:
    """``libtbb.so.12`` of the installed ``tbb`` distribution (found through its RECORD, so
    wherever pip put its data files), or None when that distribution is not installed."""
    try:
        dist = metadata.distribution("tbb")
    except metadata.PackageNotFoundError:
        return None
    for f in dist.files or ():
        if f.name == TBB_SONAME:
            path = Path(dist.locate_file(f)).resolve()
            if path.is_file():
                return path
    return None


def preload_tbb() -> Optional[str]:
    """Load libtbb.so.12 into this process (the wheel's, else the system's), once; returns what
    was loaded (None off Linux, where nothing is needed)."""
    global _preloaded
    if not sys.platform.startswith("linux"):
        return None
    if _preloaded is None:
        lib = tbb_library()
        try:
            ctypes.CDLL(str(lib) if lib else TBB_SONAME, mode=ctypes.RTLD_GLOBAL)
        except OSError as exc:
            where = f"cannot be loaded from {lib}" if lib else "is not installed"
            raise OSError(f"{TBB_SONAME} (Intel TBB, needed by ecospy's native library) "
                          f"{where}: {exc}; install it with pip install '{TBB_REQUIREMENT}' "
                          f"(part of this project's test extra: pip install -e '.[test]')"
                          ) from None
        _preloaded = str(lib) if lib else TBB_SONAME
    return _preloaded


def import_ecospy():
    """``import ecospy`` after preload_tbb(); returns the module."""
    preload_tbb()
    return importlib.import_module("ecospy")


def native_env(env: Optional[Mapping[str, str]] = None) -> Dict[str, str]:
    """A copy of env (default: os.environ) whose LD_LIBRARY_PATH starts with the folder of the
    tbb wheel's libtbb.so.12, for a child process linked against it (ecos' executable).
    Unchanged when the wheel is not installed (a system TBB is then found as usual)."""
    out = dict(os.environ if env is None else env)
    lib = tbb_library()
    if lib is not None:
        dirs = [str(lib.parent)] + [d for d in out.get("LD_LIBRARY_PATH", "").split(os.pathsep)
                                    if d]
        out["LD_LIBRARY_PATH"] = os.pathsep.join(dict.fromkeys(dirs))
    return out
