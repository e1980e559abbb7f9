"""Result files: CSV with ``time`` first, then ``component.variable`` columns, in the layout of
fmpy's ``write_csv`` (quoted names, one row per communication point, 17 significant digits),
readable with ``fmpy.util.read_csv``.  Files are written atomically, with the user's umask
(master.outputs): a failed run never leaves a half-written or overwritten result behind."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import List

import numpy as np

from .outputs import atomic_write


@dataclass
class Result:
    """Recorded trajectories: the master's (master.cosim), the monolithic reference's, a host's
    (no FMI here, so that the reference can use it without importing the master)."""

    names: List[str]        # "time", then "component.variable"
    data: np.ndarray        # one row per communication point

    def column(self, name: str) -> np.ndarray:
        """The column of ``name`` ("time" or "component.variable")."""
        return self.data[:, self.names.index(name)]


def _writer(result: Result):
    header = ",".join(f'"{n}"' for n in result.names)

    def write(f) -> None:
        np.savetxt(f, result.data, delimiter=",", fmt="%.17g", header=header, comments="")
    return write


def write_csv(result: Result, path: str | Path) -> Path:
    """Write the result to path atomically; returns the path.  OSError when it cannot be
    written (nothing is left behind then)."""
    return atomic_write(Path(path), _writer(result))


def csv_writer(result: Result):
    """The function that writes the result into an open text file (for
    master.outputs.write_with_fallback)."""
    return _writer(result)


def read_csv(path: str | Path) -> Result:
    """Read the result CSV at ``path`` back (names and data)."""
    with open(path) as f:
        names = [n.strip('"') for n in f.readline().strip().split(",")]
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return Result(names, data)
