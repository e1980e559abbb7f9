"""Plots in the style of the paper's Figs. 2-7: x1 inside the +-rho envelope, x2, x3, u, and the
disturbance d against its estimate d_hat."""

from __future__ import annotations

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
