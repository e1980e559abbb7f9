"""The plots follow the report conventions of gptc_studies/plotting.py: every axis is labelled with its
unit, legends lie outside the axes, the first seconds are shown beside the whole run, there are no
insets hiding data, and titles fit the figure.  Checked on synthetic results (the plot code does
not care where the numbers come from), drawn but not written."""

import math
import re

import numpy as np
import pytest

from gptc.performance import PerformanceFunction
from gptc_studies import plotting
from master.results import Result

UNIT = re.compile(r"\[[^\]]+\]$")
T_END = 10.0


def _result(names):
    t = np.linspace(0.0, T_END, 2001)
    cols = [t] + [np.exp(-t) * np.sin((i + 1) * t) + 1e-3 * (i + 1) for i in range(len(names))]
    return Result(["time"] + names, np.column_stack(cols))


def chain():
    r = _result(["plant.x1", "plant.x2", "plant.x3", "plant.d", "observer.d_hat",
                 "controller.u"])
    return plotting.chain_figure(r, PerformanceFunction(5.0, 0.1, 3.0), title="chain " * 40,
                                 T1=1.0)


def aircraft():
    names = [f"plant.{v}" for ch in plotting.CHANNELS for v in (ch, f"{ch}_d3")]
    names += [f"plant.{v}" for v in ("wx", "wy", "wz", "dx", "dy", "dz")]
    names += [f"fl.{v}_c" for v in ("dx", "dy", "dz")]
    names += [f"{p}_{ch}.{v}" for ch in plotting.CHANNELS
              for p, v in (("ctl", "u_cmd"), ("obs", "d_hat"))]
    commands = {"alpha": math.radians(15.0), "beta": 0.0, "bank": math.radians(45.0)}
    return plotting.aircraft_figure(_result(names), PerformanceFunction(5.0, 0.3, 3.0),
                                    commands, title="aircraft " * 40, T1=1.0)


def comparison():
    names = [f"controller.{v}" for v in ("delta1", "rho", "u")]
    runs = {"GPT": _result(names), "FAPTC": _result(names), "NATCC": None}
    return plotting.comparison_figure(runs, ["controller"], title="comparison " * 30,
                                      T={"controller": 3.0})


def sensitivity():
    rows = [{"T": T, "x1_0": x1, "x2_0": 0.0, "t_settle_1e-6": T / 2, "t_in_rhoT": T / 3,
             "failure": ""} for T in (1.0, 2.0) for x1 in (-2.0, 2.0)]
    rows.append({"T": 5.0, "x1_0": 2.0, "x2_0": 2.0, "t_settle_1e-6": None, "t_in_rhoT": None,
                 "failure": "EnvelopeViolation"})
    return plotting.sensitivity_figure(rows)


FIGURES = {"chain": chain, "aircraft": aircraft, "comparison": comparison,
           "sensitivity": sensitivity}


@pytest.fixture(scope="module", params=list(FIGURES))
def figure(request):
    """Each figure drawn once for the module's tests (they only read it)."""
    import matplotlib.pyplot as plt

    fig = FIGURES[request.param]()
    fig.canvas.draw()
    yield request.param, fig
    plt.close(fig)


def _plots(fig):
    return [ax for ax in fig.axes if ax.lines]


def test_every_axis_names_its_unit(figure):
    name, fig = figure
    for ax in _plots(fig):
        assert UNIT.search(ax.get_ylabel()), (name, ax.get_ylabel())
    for ax in _plots(fig):
        if ax.get_xlabel():
            assert UNIT.search(ax.get_xlabel()), (name, ax.get_xlabel())
    bottom = {ax.get_subplotspec().colspan.start: ax for ax in _plots(fig)}  # last row wins
    assert all(ax.get_xlabel() for ax in bottom.values()), name


def test_legends_lie_outside_the_data(figure):
    name, fig = figure
    legends = [(ax, ax.get_legend()) for ax in fig.axes if ax.get_legend() is not None]
    assert legends, name
    for ax, legend in legends:
        box, area = legend.get_window_extent(), ax.get_window_extent()
        assert box.x0 >= area.x1 or box.x1 <= area.x0 or box.y0 >= area.y1 or \
            box.y1 <= area.y0, (name, ax.get_ylabel())


def test_no_insets(figure):
    name, fig = figure
    assert all(not ax.child_axes for ax in fig.axes), name


def test_titles_fit_the_figure(figure):
    name, fig = figure
    width = fig.bbox.width
    for text in [fig._suptitle] + [ax.title for ax in fig.axes]:
        if text is not None and text.get_text():
            box = text.get_window_extent()
            assert box.x0 >= 0 and box.x1 <= width, (name, text.get_text()[:40])


@pytest.mark.parametrize("name", ["chain", "aircraft", "comparison"])
def test_the_first_seconds_are_shown_beside_the_whole_run(name):
    import matplotlib.pyplot as plt

    fig = FIGURES[name]()
    right_ends = sorted({ax.get_xlim()[1] for ax in _plots(fig)})
    plt.close(fig)
    assert right_ends[0] <= T_END / 5 and right_ends[-1] == pytest.approx(T_END)
