"""Plots of a run, of a comparison and of the sensitivity study, in the style of the paper's
Figs. 2-14, laid out for a report.

Conventions (checked by tests/gptc_studies/test_plotting.py): every axis carries its quantity and unit
("x2 [1/s]", "time [s]"; the chain of Sec. 4.1 is dimensionless: x_i in 1/s^(i-1), u and d in
1/s^3 for n = 3); legends sit outside the axes, to the right; time histories come in two columns,
the first seconds (the transient, shaded in the right column) beside the whole run, with the
predefined time T marked; the convergence to zero is shown by |error| on a log axis against
rho(t) (no insets); titles are wrapped to the figure width and nothing is cut off (the images are
saved with a tight bounding box).

Each ``*_figure`` function returns the matplotlib figure; the ``plot_*`` functions write it as a
PNG and return the path.
"""

from __future__ import annotations

import textwrap
from pathlib import Path
from typing import Dict, List, Optional, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from gptc.performance import PerformanceFunction  # noqa: E402

from master.results import Result  # noqa: E402

CHANNELS = ("alpha", "beta", "bank")
DEG = 180.0 / np.pi
TINY = 1e-300  # floor of |value| on log axes (an exact 0 has no logarithm)


def _save(fig, path: str | Path, title: str = "", dpi: int = 90) -> Path:
    """Write fig as a PNG (parent folders created) and close it; returns the path.

    fig: a matplotlib figure; path: the PNG file; title: a figure title, wrapped to the figure's
    width (default: none); dpi: resolution (default 90).  Figures without constrained layout
    get tight_layout; the image is cut to its content's bounding box, so that legends outside
    the axes and the title are kept whole."""
    if title:
        size = 9
        width = max(40, int(fig.get_figwidth() * 72 / (size * 0.55)))
        fig.suptitle(textwrap.fill(title, width), fontsize=size)
    if not fig.get_constrained_layout():
        fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi, bbox_inches="tight", pad_inches=0.1)
    plt.close(fig)
    return path


def _legend_outside(ax, **kwargs) -> None:
    """The axis' legend to the right of it, outside the data."""
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, fontsize=8,
              **kwargs)


def _fit_y(ax, t: np.ndarray, series: Sequence[np.ndarray], t1: float,
           log: bool = False) -> None:
    """Set the y-limits of ax to the values of series over [t[0], t1] (matplotlib scales to
    all the data, not to the x-range shown), with a margin."""
    mask = t <= t1
    values = np.concatenate([np.asarray(s)[mask] for s in series])
    values = values[np.isfinite(values)]
    if values.size == 0:
        return
    if log:
        positive = values[values > 0]
        if positive.size:
            ax.set_ylim(positive.min() / 3.0, positive.max() * 3.0)
        return
    lo, hi = float(values.min()), float(values.max())
    pad = 0.06 * (hi - lo) if hi > lo else max(abs(hi), 1.0) * 0.1
    ax.set_ylim(lo - pad, hi + pad)


def _two_columns(nrows: int, zoom: float, t_end: float, row_height: float = 1.9,
                 width: float = 12.0):
    """A figure with nrows x 2 axes: the first ``zoom`` seconds (left) and the whole run
    (right), x shared per column, constrained layout."""
    fig, axes = plt.subplots(nrows, 2, figsize=(width, row_height * nrows + 0.8),
                             sharex="col", squeeze=False, constrained_layout=True,
                             gridspec_kw={"width_ratios": [1.0, 1.6]})
    axes[0, 0].set_title(f"first {zoom:g} s", fontsize=9)
    axes[0, 1].set_title(f"whole run, 0-{t_end:g} s (first {zoom:g} s shaded)", fontsize=9)
    for ax in axes[:, 0]:
        ax.set_xlim(0.0, zoom)
    for ax in axes[:, 1]:
        ax.set_xlim(0.0, t_end)
        ax.axvspan(0.0, zoom, color="0.85", alpha=0.5, lw=0)
    for ax in axes.flat:
        ax.grid(True, alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    return fig, axes


def _mark_T(axes_row, T: Optional[float], label: bool = False, name: str = "T") -> None:
    """A dotted vertical line at the predefined time in every axis of the row."""
    if T is None:
        return
    for ax in axes_row:
        ax.axvline(T, color="0.4", ls=":", lw=1.0, label=f"{name} = {T:g} s" if label else None)


def _chain_units(n: int = 3) -> Dict[str, str]:
    """Units of the dimensionless chain of order n: x_i in 1/s^(i-1), u and d in 1/s^n."""
    def per_s(k: int) -> str:
        return "-" if k == 0 else "1/s" if k == 1 else f"1/s^{k}"

    units = {f"x{i}": per_s(i - 1) for i in range(1, 6)}
    units.update(u=per_s(n), d=per_s(n))
    return units


def chain_figure(result: Result, envelope: Optional[PerformanceFunction], title: str = "",
                 zoom: Optional[float] = None, n: int = 3, T1: Optional[float] = None):
    """The Sec. 4.1 loop: x1 inside +-rho(t), |x1| against rho(t) on a log axis, x2, x3, u, d
    against d_hat and |d - d_hat| on a log axis; rows whose columns the run did not record are
    left out.

    result: the run; envelope: the controller's rho(t) (None: no envelope drawn); title: the
    figure title (default: none); zoom: the length of the left column (default: T/2, or 1.5 s
    without an envelope); n: the chain order, for the units (default 3); T1: the observer's
    predefined time, marked in its rows (default: not marked)."""
    t = result.column("time")
    T = envelope.T if envelope is not None else None
    zoom = zoom if zoom is not None else (T / 2.0 if T else 1.5)
    units = _chain_units(n)
    rho = np.array([envelope(ti) for ti in t]) if envelope is not None else None
    has = set(result.names)
    rows = []
    if "plant.x1" in has:
        rows += ["x1", "|x1|"]
    rows += [c for c in ("x2", "x3") if f"plant.{c}" in has]
    if "controller.u" in has:
        rows.append("u")
    if "plant.d" in has:
        rows.append("d")
        if "observer.d_hat" in has:
            rows.append("|d - d_hat|")
    fig, axes = _two_columns(len(rows), zoom, float(t[-1]))
    for row, key in zip(axes, rows):
        log = key.startswith("|")
        series = []
        for ax in row:
            if key == "x1":
                x = result.column("plant.x1")
                ax.plot(t, x, lw=1.2, label="x1")
                series = [x]
                if rho is not None:
                    ax.plot(t, rho, "k--", lw=0.9, label="+-rho(t)")
                    ax.plot(t, -rho, "k--", lw=0.9)
                    series += [rho, -rho]
                ylabel = f"x1 [{units['x1']}]"
            elif key == "|x1|":
                x = np.abs(result.column("plant.x1"))
                ax.semilogy(t, np.maximum(x, TINY), lw=1.0, label="|x1|")
                series = [x]
                if rho is not None:
                    ax.semilogy(t, rho, "k--", lw=0.9, label="rho(t)")
                    series.append(rho)
                ylabel = f"|x1| [{units['x1']}]"
            elif key in ("x2", "x3"):
                x = result.column(f"plant.{key}")
                ax.plot(t, x, lw=1.2, label=key)
                series = [x]
                ylabel = f"{key} [{units[key]}]"
            elif key == "u":
                u = result.column("controller.u")
                ax.plot(t, u, lw=1.0, label="u (eq. 34)")
                series = [u]
                ylabel = f"u [{units['u']}]"
            elif key == "d":
                d = result.column("plant.d")
                ax.plot(t, d, lw=1.4, label="d (plant, truth)")
                series = [d]
                if "observer.d_hat" in has:
                    d_hat = result.column("observer.d_hat")
                    ax.plot(t, d_hat, "--", lw=1.2, label="d_hat (observer)")
                    series.append(d_hat)
                ylabel = f"d, d_hat [{units['d']}]"
            else:  # |d - d_hat|
                err = np.abs(result.column("plant.d") - result.column("observer.d_hat"))
                ax.semilogy(t, np.maximum(err, TINY), lw=1.0, label="|d - d_hat|")
                series = [err]
                ylabel = f"|d - d_hat| [{units['d']}]"
            ax.set_ylabel(ylabel)
        _finish_row(row, t, series, zoom, log, T, T1 if key in ("d", "|d - d_hat|") else None)
    if title:
        fig.suptitle(textwrap.fill(title, 110), fontsize=10)
    return fig


def _finish_row(row, t, series, zoom: float, log: bool, T: float, T1: Optional[float]) -> None:
    """Fit a row's two panels to its ``series`` (the left one to the first ``zoom`` s, the
    right one, on a ``log`` axis, to the whole run t), mark T (T1 instead for an observer row,
    when given) and put the legend beside the right panel."""
    _fit_y(row[0], t, series, zoom, log=log)
    if log:
        _fit_y(row[1], t, series, float(t[-1]), log=True)
    if T1 is not None:
        _mark_T(row, T1, label=True, name="T1")
    else:
        _mark_T(row, T, label=True)
    _legend_outside(row[1])


def plot_chain_loop(result: Result, path: str | Path, envelope: Optional[PerformanceFunction],
                    title: str = "", T1: Optional[float] = None, n: int = 3) -> Path:
    """Write :func:`chain_figure` as a PNG.

    result: the run; path: the PNG file; envelope: rho(t) or None; title: the figure title;
    T1: the observer's predefined time (default: not marked); n: the chain order, for the
    units (default 3)."""
    return _save(chain_figure(result, envelope, title, T1=T1, n=n), path, dpi=100)


def aircraft_figure(result: Result, envelope: Optional[PerformanceFunction], commands: dict,
                    title: str = "", zoom: float = 1.0, T1: Optional[float] = None):
    """Figs. 8-14 style, the three channels in each axis (in degrees): attitude angles against
    their commands, tracking errors inside +-rho(t), |error| against rho(t) on a log axis, body
    rates, deflections with their commands, and the observer error |d - d_hat| against the true
    lumped disturbance on a log axis.

    result: the run (sec42_aircraft's records); envelope: the controllers' rho(t) in degrees
    (None: not drawn); commands: {channel: command in rad}; title: the figure title; zoom: the
    length of the left column (default 1 s); T1: the observers' predefined time, marked in
    their row (default: not marked)."""
    t = result.column("time")
    T = envelope.T if envelope is not None else None
    rho = np.array([envelope(ti) for ti in t]) if envelope is not None else None
    rows = ("angle", "error", "|error|", "rate", "servo", "|d - d_hat|")
    fig, axes = _two_columns(len(rows), zoom, float(t[-1]), row_height=1.95)
    colours = {ch: f"C{i}" for i, ch in enumerate(CHANNELS)}
    rates, servos = dict(zip(CHANNELS, ("wx", "wy", "wz"))), dict(zip(CHANNELS, ("dx", "dy", "dz")))
    for row, key in zip(axes, rows):
        log = key.startswith("|")
        series = []
        for ax in row:
            series = []
            for ch in CHANNELS:
                c = colours[ch]
                if key == "angle":
                    y = result.column(f"plant.{ch}") * DEG
                    ax.plot(t, y, color=c, lw=1.2, label=ch)
                    ax.axhline(commands[ch] * DEG, color=c, ls="--", lw=0.8,
                               label=f"{ch} command")
                    series.append(y)
                elif key in ("error", "|error|"):
                    y = result.column(f"plant.{ch}") * DEG - commands[ch] * DEG
                    if key == "error":
                        ax.plot(t, y, color=c, lw=1.2, label=f"{ch} error")
                    else:
                        y = np.abs(y)
                        ax.semilogy(t, np.maximum(y, TINY), color=c, lw=1.0,
                                    label=f"|{ch} error|")
                    series.append(y)
                elif key == "rate":
                    y = result.column(f"plant.{rates[ch]}") * DEG
                    ax.plot(t, y, color=c, lw=1.2, label=rates[ch])
                    series.append(y)
                elif key == "servo":
                    s = servos[ch]
                    y = result.column(f"plant.{s}") * DEG
                    ax.plot(t, y, color=c, lw=1.2, label=s)
                    series.append(y)
                    if f"fl.{s}_c" in result.names:
                        yc = result.column(f"fl.{s}_c") * DEG
                        ax.plot(t, yc, color=c, ls=":", lw=1.0, label=f"{s}_c (command)")
                        series.append(yc)
                else:  # |d - d_hat|
                    y = np.abs(lumped_disturbance(result, ch) - result.column(f"obs_{ch}.d_hat"))
                    ax.semilogy(t, np.maximum(y, TINY), color=c, lw=1.0, label=ch)
                    series.append(y)
            if rho is not None and key == "error":
                ax.plot(t, rho, "k--", lw=0.9, label="+-rho(t)")
                ax.plot(t, -rho, "k--", lw=0.9)
                series += [rho, -rho]
            if rho is not None and key == "|error|":
                ax.semilogy(t, rho, "k--", lw=0.9, label="rho(t)")
                series.append(rho)
            ax.set_ylabel({"angle": "attitude [deg]", "error": "error [deg]",
                           "|error|": "|error| [deg]", "rate": "body rate [deg/s]",
                           "servo": "deflection [deg]",
                           "|d - d_hat|": "|d - d_hat| [deg/s^3]"}[key])
        _finish_row(row, t, series, zoom, log, T, T1 if key == "|d - d_hat|" else None)
        if key == "|d - d_hat|":  # the first steps (estimate not started) dominate
            row[1].set_ylim(None, max(np.nanmax(s[t >= 0.5]) for s in series) * 3.0)
    if title:
        fig.suptitle(textwrap.fill(title, 110), fontsize=10)
    return fig


def plot_aircraft_loop(result: Result, path: str | Path, envelope: Optional[PerformanceFunction],
                       commands: dict, title: str = "", T1: Optional[float] = None) -> Path:
    """Write :func:`aircraft_figure` as a PNG.

    result: the run; path: the PNG file; envelope: rho(t) in degrees or None; commands:
    {channel: command in rad}; title: the figure title; T1: the observers' predefined time
    (default: not marked)."""
    return _save(aircraft_figure(result, envelope, commands, title, T1=T1), path, dpi=90)


def lumped_disturbance(result: Result, channel: str, unit_scale: float = 180.0 / np.pi,
                       lag: int = 0):
    """The true lumped disturbance of a channel, in chain units, from the plant's truth outputs:
    d = sigma''' - w, with sigma''' the plant's third derivative under the held command and w the
    demanded sigma''' (the controller's u_cmd) that acted over the same step (eqs. 7-8): the
    u_cmd of the same row, or of ``lag`` rows earlier when it reached the plant later (the
    controller's ``delay_steps`` under Jacobi; the first rows then use the first u_cmd).

    result: the aircraft run; channel: alpha, beta or bank; unit_scale: chain units per plant
    unit (the controllers' unit_scale, 180/pi: degrees)."""
    w = result.column(f"ctl_{channel}.u_cmd")
    if lag:
        w = np.concatenate([np.full(lag, w[0]), w[:-lag]])
    return unit_scale * (result.column(f"plant.{channel}_d3") - w)


def comparison_figure(runs: dict, controllers: List[str], title: str = "",
                      units: Optional[Dict[str, tuple]] = None, zoom: Optional[float] = None,
                      T: Optional[Dict[str, float]] = None):
    """Figs. 2-7 / 8-13 style overlay, one line per controller variant: per channel, Delta1
    with +-rho(t), |Delta1| on a log axis and u, each as the first seconds beside the whole run.
    Values are plotted at their sample times t_k (row k + 1 of a result holds what the
    controller computed from the sample at t_k).

    runs: {label: Result or None (a failed run, left out)}; controllers: the controller
    component names (channels); title: the figure title; units: {channel: (unit of Delta1,
    unit of u)} (default: the dimensionless chain, "-" and "1/s^3"); zoom: the length of the
    zoomed columns (default: T/2, or 1.5 s); T: {channel: predefined time}, marked (default:
    not marked)."""
    units, T = units or {}, T or {}
    some = next(r for r in runs.values() if r is not None)
    t_end = float(some.column("time")[-1])
    t_all = some.column("time")[1:]
    t_all = t_all - (t_all[1] - t_all[0])
    nch = len(controllers)
    fig, axes = plt.subplots(3, 2 * nch, figsize=(7.5 * nch + 3.0, 7.5), sharex="col",
                             squeeze=False, constrained_layout=True,
                             gridspec_kw={"width_ratios": [1.0, 1.6] * nch})
    for j, name in enumerate(controllers):
        left, right = axes[:, 2 * j], axes[:, 2 * j + 1]
        rho = some.column(f"{name}.rho")[1:]
        T_ch = T.get(name)
        z = zoom if zoom is not None else (T_ch / 2.0 if T_ch else 1.5)
        du, uu = units.get(name, ("-", "1/s^3"))
        series = {0: [rho, -rho], 1: [rho], 2: []}
        for label, r in runs.items():
            if r is None:
                continue
            t = r.column("time")[1:]
            t = t - (t[1] - t[0])
            d = r.column(f"{name}.delta1")[1:]
            u = r.column(f"{name}.u")[1:]
            for col in (left, right):
                col[0].plot(t, d, lw=1.1, label=label)
                col[1].semilogy(t, np.maximum(np.abs(d), TINY), lw=1.0, label=label)
                col[2].plot(t, u, lw=1.0, label=label)
            series[0].append(d)
            series[1].append(np.abs(d))
            series[2].append(u)
        for col in (left, right):
            col[0].plot(t_all, rho, "k--", lw=0.8, label="+-rho(t)")
            col[0].plot(t_all, -rho, "k--", lw=0.8)
            col[1].semilogy(t_all, rho, "k--", lw=0.8, label="rho(t)")
            col[0].set_ylabel(f"Delta1 [{du}]")
            col[1].set_ylabel(f"|Delta1| [{du}]")
            col[2].set_ylabel(f"u [{uu}]")
            col[-1].set_xlabel("time [s]")
            for ax in col:
                ax.grid(True, alpha=0.3)
            _mark_T(col, T_ch, label=col is right)
        for ax in left:
            ax.set_xlim(0.0, z)
        for ax in right:
            ax.set_xlim(0.0, t_end)
            ax.axvspan(0.0, z, color="0.85", alpha=0.5, lw=0)
        for k in range(3):
            _fit_y(left[k], t_all, [s[:len(t_all)] for s in series[k]], z, log=(k == 1))
        _fit_y(right[1], t_all, [s[:len(t_all)] for s in series[1]], t_end, log=True)
        for ax in (left[1], right[1]):  # below 1e-13: rounding noise
            ax.set_ylim(max(ax.get_ylim()[0], 1e-13), None)
        left[0].set_title(f"{name}: first {z:g} s", fontsize=9)
        right[0].set_title(f"{name}: whole run (first {z:g} s shaded)", fontsize=9)
    for k in range(3):
        _legend_outside(axes[k, -1])
    if title:
        fig.suptitle(textwrap.fill(title, 110), fontsize=10)
    return fig


def plot_comparison(runs: dict, controllers: list, path: str | Path, title: str = "",
                    units: Optional[Dict[str, tuple]] = None,
                    T: Optional[Dict[str, float]] = None) -> Path:
    """Write :func:`comparison_figure` as a PNG.

    runs: {label: Result or None}; controllers: the channels; path: the PNG file; title: the
    figure title; units: {channel: (unit of Delta1, unit of u)} (default: chain units); T:
    {channel: predefined time} (default: not marked)."""
    return _save(comparison_figure(runs, controllers, title, units, T=T), path, dpi=90)


def sensitivity_figure(rows: list):
    """Achieved settling time against the predefined time T, one point per initial condition
    (slightly spread sideways so that equal values stay visible), with the line t = T.

    rows: the rows of gptc_studies.sensitivity.sweep."""
    fig, ax = plt.subplots(figsize=(7.5, 4.2), constrained_layout=True)
    Ts = sorted({r["T"] for r in rows})
    offsets = np.linspace(-0.12, 0.12, max(1, len({(r["x1_0"], r["x2_0"]) for r in rows})))
    index = {ic: i for i, ic in enumerate(sorted({(r["x1_0"], r["x2_0"]) for r in rows}))}
    for key, marker, label in (("t_settle_1e-6", "o", "|x1| < 1e-6 for good"),
                               ("t_in_rhoT", "x", "|x1| < rhoT for good")):
        done = [r for r in rows if r[key] is not None]
        ax.plot([r["T"] + offsets[index[(r["x1_0"], r["x2_0"])]] for r in done],
                [r[key] for r in done], marker, ms=4, ls="none", label=label)
    failed = [r for r in rows if r.get("failure")]
    if failed:
        ax.plot([r["T"] for r in failed], [r["T"] for r in failed], "rv", ms=7, ls="none",
                label="error reached the envelope\n(run stopped; drawn at t = T)")
    ax.plot([0, max(Ts) * 1.05], [0, max(Ts) * 1.05], "k--", lw=0.9, label="t = T")
    ax.set_xlabel("predefined time T [s]")
    ax.set_ylabel("achieved settling time [s]")
    ax.set_xlim(0, max(Ts) * 1.08)
    ax.set_ylim(0, max(Ts) * 1.08)
    ax.grid(True, alpha=0.3)
    _legend_outside(ax)
    return fig


def plot_sensitivity(rows: list, path: str | Path) -> Path:
    """Write :func:`sensitivity_figure` as a PNG.

    rows: the rows of gptc_studies.sensitivity.sweep; path: the PNG file."""
    return _save(sensitivity_figure(rows), path, dpi=100)
