"""What a test session computes once and shares between its processes (pytest-xdist workers):
co-simulation runs, faulty FMUs, builds.

Each thing is a folder under the session's shared directory (set by tests/conftest.py: the
folder of the run that holds every worker's basetemp, or the basetemp itself without xdist),
made by the first process that asks for it, under a file lock, while the others wait for it;
a folder is complete when its ``.done`` marker is there (a process that failed half-way leaves
none, and the next one starts again).  Nothing survives the session: a new run recomputes
everything from the current sources.

Outside a pytest session (a helper imported by a script) each process has a private folder.
"""

from __future__ import annotations

import hashlib
import re
import shutil
import tempfile
from pathlib import Path
from typing import Callable, Optional

from filelock import FileLock

#: the session's shared folder (tests/conftest.py sets it at the session's start)
BASE: Optional[Path] = None


def base() -> Path:
    global BASE
    if BASE is None:
        BASE = Path(tempfile.mkdtemp(prefix="gptc_tests_shared_"))
    return BASE


def _name(key: str) -> str:
    """A folder name for the key: readable, and unique by its digest."""
    digest = hashlib.sha256(key.encode()).hexdigest()[:16]
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", key)[:60] + "-" + digest


def folder(key: str, make: Callable[[Path], None]) -> Path:
    """The shared folder of ``key``, filled by ``make(folder)`` once per session (by whichever
    process asks first; the others wait on the lock and then read it)."""
    root = base() / "shared"
    root.mkdir(parents=True, exist_ok=True)
    name = _name(key)
    target = root / name
    done = target / ".done"
    if done.exists():
        return target
    with FileLock(str(root / f"{name}.lock")):
        if not done.exists():
            if target.exists():  # left half-made by a process that failed
                shutil.rmtree(target)
            target.mkdir()
            make(target)
            done.touch()
    return target
