"""Result files: CSV with ``time`` first, then ``component.variable`` columns, in the layout of
fmpy's ``write_csv`` (quoted names, one row per communication point), readable with
``fmpy.util.read_csv``.  Files are written atomically: a failed run never leaves a half-written
or overwritten result behind."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

from .cosim import Result


def write_csv(result: Result, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    header = ",".join(f'"{n}"' for n in result.names)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w") as f:
            np.savetxt(f, result.data, delimiter=",", fmt="%.17g", header=header, comments="")
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def read_csv(path: str | Path) -> Result:
    """Read a result CSV back (names and data)."""
    with open(path) as f:
        names = [n.strip('"') for n in f.readline().strip().split(",")]
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return Result(names, data)
