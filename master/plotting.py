"""Plots in the style of the paper's Figs. 2-7: x1 inside the +-rho envelope, x2, x3, u, and the
disturbance d against its estimate d_hat."""

from __future__ import annotations

import textwrap
from pathlib import Path
from typing import Optional

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from gptc.performance import PerformanceFunction  # noqa: E402

from .cosim import Result  # noqa: E402


def _save(fig, path: str | Path, title: str = "", dpi: int = 90) -> Path:
    if title:
        fig.suptitle(textwrap.fill(title, 160), fontsize=8)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def plot_chain_loop(result: Result, path: str | Path, envelope: Optional[PerformanceFunction],
                    title: str = "") -> Path:
    """Write a PNG with one panel per quantity; columns that the run did not record are skipped."""
    t = result.column("time")
    panels = [("plant.x1", "x1"), ("plant.x2", "x2"), ("plant.x3", "x3"),
              ("controller.u", "u (eq. 34)"), ("plant.d", "d and d_hat")]
    panels = [(c, label) for c, label in panels if c in result.names]
    fig, axes = plt.subplots(len(panels), 1, figsize=(8, 2.2 * len(panels)), sharex=True)
    axes = np.atleast_1d(axes)
    for ax, (col, label) in zip(axes, panels):
        ax.plot(t, result.column(col), lw=1.2, label=col)
        if col == "plant.x1" and envelope is not None:
            rho = np.array([envelope(ti) for ti in t])
            ax.plot(t, rho, "k--", lw=0.9, label="+-rho(t)")
            ax.plot(t, -rho, "k--", lw=0.9)
            inset = ax.inset_axes([0.55, 0.45, 0.42, 0.5])
            late = t >= envelope.T
            inset.semilogy(t[late], np.abs(result.column(col)[late]) + 1e-300, lw=0.9)
            inset.set_title("|x1| after T", fontsize=8)
            inset.tick_params(labelsize=7)
        if col == "plant.d" and "observer.d_hat" in result.names:
            ax.plot(t, result.column("observer.d_hat"), "--", lw=1.2, label="observer.d_hat")
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper left", fontsize=8)
    axes[-1].set_xlabel("time / s")
    if title:
        axes[0].set_title(title)
    return _save(fig, path, dpi=110)


def plot_aircraft_loop(result: Result, path: str | Path, envelope: Optional[PerformanceFunction],
                       commands: dict, title: str = "") -> Path:
    """Figs. 8-14 style: attitude angles against commands, tracking errors with the envelope,
    body rates, rudder deflections, observer error d_tilde per channel (all in degrees)."""
    deg = 180.0 / np.pi
    t = result.column("time")
    channels = ("alpha", "beta", "bank")
    fig, axes = plt.subplots(5, 3, figsize=(13, 14), sharex=True)
    for j, ch in enumerate(channels):
        angle = result.column(f"plant.{ch}") * deg
        ax = axes[0, j]
        ax.plot(t, angle, lw=1.2, label=ch)
        ax.plot(t, np.full_like(t, commands[ch] * deg), "k--", lw=0.9, label="command")
        ax.set_ylabel(f"{ch} / deg")
        ax = axes[1, j]
        err = angle - commands[ch] * deg
        ax.plot(t, err, lw=1.2, label=f"{ch} error")
        if envelope is not None:
            rho = np.array([envelope(ti) for ti in t])
            ax.plot(t, rho, "k--", lw=0.9, label="+-rho")
            ax.plot(t, -rho, "k--", lw=0.9)
            inset = ax.inset_axes([0.45, 0.5, 0.52, 0.45])
            late = t >= envelope.T
            inset.semilogy(t[late], np.abs(err[late]) + 1e-300, lw=0.9)
            inset.set_title("|error| after T / deg", fontsize=7)
            inset.tick_params(labelsize=6)
        ax.set_ylabel("error / deg")
        ax = axes[2, j]
        rate = ("wx", "wy", "wz")[j]
        ax.plot(t, result.column(f"plant.{rate}") * deg, lw=1.2, label=rate)
        ax.set_ylabel(f"{rate} / (deg/s)")
        ax = axes[3, j]
        servo = ("dx", "dy", "dz")[j]
        ax.plot(t, result.column(f"plant.{servo}") * deg, lw=1.2, label=servo)
        if f"fl.{servo}_c" in result.names:
            ax.plot(t, result.column(f"fl.{servo}_c") * deg, ":", lw=0.9, label=f"{servo}_c")
        ax.set_ylabel(f"{servo} / deg")
        ax = axes[4, j]
        ax.plot(t, lumped_disturbance(result, ch) - result.column(f"obs_{ch}.d_hat"), lw=1.0,
                label=f"d - d_hat ({ch})")
        ax.set_ylabel("d_tilde / (deg/s3)")
        ax.set_yscale("symlog", linthresh=1e-3)
        for row in range(5):
            axes[row, j].grid(True, alpha=0.3)
            axes[row, j].legend(loc="upper left", fontsize=7)
    for j in range(3):
        axes[-1, j].set_xlabel("time / s")
    return _save(fig, path, title)


def lumped_disturbance(result: Result, channel: str, unit_scale: float = 180.0 / np.pi,
                       lag: int = 0):
    """The true lumped disturbance of a channel, in chain units, from the plant's truth outputs:
    d = sigma''' - w, with sigma''' the plant's third derivative under the held command and w the
    demanded sigma''' (the controller's u_cmd) that acted over the same step (eqs. 7-8): the
    u_cmd of the same row, or of ``lag`` rows earlier when it reached the plant later (the
    controller's ``delay_steps`` under Jacobi; the first rows then use the first u_cmd)."""
    w = result.column(f"ctl_{channel}.u_cmd")
    if lag:
        w = np.concatenate([np.full(lag, w[0]), w[:-lag]])
    return unit_scale * (result.column(f"plant.{channel}_d3") - w)


def plot_comparison(runs: dict, controllers: list, path: str | Path, title: str = "") -> Path:
    """Figs. 2-7 / 8-13 style overlay: per channel, Delta1 with the envelope, |Delta1| on a log
    scale, and u, one line per controller."""
    fig, axes = plt.subplots(3, len(controllers), figsize=(5.5 * len(controllers), 9),
                             sharex=True, squeeze=False)
    for j, name in enumerate(controllers):
        for label, r in runs.items():
            if r is None:
                continue
            t = r.column("time")[1:]
            t = t - (t[1] - t[0])
            d = r.column(f"{name}.delta1")[1:]
            axes[0, j].plot(t, d, lw=1.1, label=label)
            axes[1, j].semilogy(t, np.abs(d) + 1e-300, lw=1.0, label=label)
            axes[2, j].plot(t, r.column(f"{name}.u")[1:], lw=1.0, label=label)
        some = next(r for r in runs.values() if r is not None)
        t = some.column("time")[1:]
        t = t - (t[1] - t[0])
        rho = some.column(f"{name}.rho")[1:]
        axes[0, j].plot(t, rho, "k--", lw=0.8, label="+-rho")
        axes[0, j].plot(t, -rho, "k--", lw=0.8)
        axes[1, j].set_ylim(1e-13, None)
        axes[0, j].set_title(name)
        axes[0, j].set_ylabel("Delta1")
        axes[1, j].set_ylabel("|Delta1|")
        axes[2, j].set_ylabel("u")
        axes[2, j].set_xlabel("time / s")
        for ax in axes[:, j]:
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize=7, loc="upper right")
    return _save(fig, path, title)


def plot_sensitivity(rows: list, path: str | Path) -> Path:
    """Achieved settling time against the predefined time T, one point per initial condition."""
    fig, ax = plt.subplots(figsize=(6, 4))
    Ts = sorted({r["T"] for r in rows})
    for key, marker, label in (("t_settle_1e-6", "o", "|x1| < 1e-6"),
                               ("t_in_rhoT", "x", "|x1| < rhoT")):
        done = [r for r in rows if r[key] is not None]
        ax.plot([r["T"] for r in done], [r[key] for r in done], marker, ms=4, label=label)
    failed = [r for r in rows if r.get("failure")]
    if failed:
        ax.plot([r["T"] for r in failed], [r["T"] for r in failed], "rv", ms=7,
                label="envelope reached (run stopped)")
    ax.plot([0, max(Ts)], [0, max(Ts)], "k--", lw=0.9, label="t = T")
    ax.set_xlabel("predefined time T / s")
    ax.set_ylabel("achieved settling time / s")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, path, dpi=100)
