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
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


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
    if title:
        fig.suptitle(textwrap.fill(title, 160), fontsize=8)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def lumped_disturbance(result: Result, channel: str, unit_scale: float = 180.0 / np.pi):
    """The true lumped disturbance of a channel, in chain units, from the plant's truth outputs:
    d = sigma''' - w, with sigma''' the plant's third derivative under the held command and w the
    demanded sigma''' (the controller's u_cmd) over the same step (eqs. 7-8)."""
    return unit_scale * (result.column(f"plant.{channel}_d3")
                         - result.column(f"ctl_{channel}.u_cmd"))
