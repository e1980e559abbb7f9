"""Progress feedback on the terminal for the long steps (runs, comparisons, sweeps of runs).

Bars are tqdm bars on stderr, shown only when stderr is a terminal (``disable=None``): a
redirected or captured stderr (CI logs, tests, pipes) gets nothing from them, so results on
stdout stay clean.  Lines that must always appear go through :func:`write`, which prints them
above any open bar.
"""

from __future__ import annotations

import contextlib
import sys

from tqdm import tqdm

#: the bar of a run: simulated time against the horizon, elapsed and remaining wall time
SIMULATION_FORMAT = ("{desc}: {percentage:3.0f}%|{bar}| t = {n:.4g} / {total:.4g} s "
                     "[{elapsed}<{remaining}]")


def bar(total: float, desc: str, unit: str = "run", **kwargs) -> tqdm:
    """A tqdm bar on stderr, shown only on a terminal.

    total: the number of units (or seconds of simulated time); desc: the text before the bar;
    unit: what one step counts (default: "run"); kwargs: passed on to tqdm (e.g. ``leave``)."""
    return tqdm(total=total, desc=desc, unit=unit, disable=None, dynamic_ncols=True,
                file=sys.stderr, **kwargs)


@contextlib.contextmanager
def simulation(sc, desc: str = "simulating", leave: bool = True):
    """A bar of the simulated time of one run, for ``cosim.simulate(sc, progress=...)``.

    sc: the scenario (its start and stop give the horizon); desc: the text before the bar
    (default: "simulating"); leave: keep the finished bar on the terminal (default: True; False
    for a run inside an outer bar).  Yields the callback (fraction of the horizon done).  The bar
    appears after 1 s (cosim.simulate reports once a second) and is closed when the block is
    left, also on an error, so that an error message starts on a line of its own."""
    span = float(sc.stop - sc.start)
    with bar(span, desc, unit="s", leave=leave, delay=1.0,
             bar_format=SIMULATION_FORMAT) as b:
        yield lambda fraction: b.update(fraction * span - b.n)


def write(line: str, file=None) -> None:
    """Print a line above the open bars (tqdm.write).

    line: the text; file: the stream (default: sys.stdout)."""
    tqdm.write(line, file=file or sys.stdout)
