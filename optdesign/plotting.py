"""Matplotlib figures (Agg backend: files, no screen)."""
from __future__ import annotations

from pathlib import Path

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def new_figure(nrows: int = 1, ncols: int = 1, size=(6.4, 4.2), **kw):
    """A figure and axes with the house style."""
    fig, ax = plt.subplots(nrows, ncols, figsize=size, constrained_layout=True, **kw)
    return fig, ax


def save_figure(fig, path) -> Path | None:
    """Save and close a figure; returns the path (None when path is None: figure left open)."""
    if path is None:
        return None
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def parity_plot(actual, predicted, xlabel: str, ylabel: str, title: str, path=None, yerr=None):
    """Predicted against actual values with the 1:1 line (``yerr``: error bars on the predictions)."""
    actual, predicted = np.asarray(actual, float), np.asarray(predicted, float)
    fig, ax = new_figure(size=(4.6, 4.2))
    if yerr is None:
        ax.plot(actual, predicted, "o", color="C0", ms=4)
    else:
        ax.errorbar(actual, predicted, yerr=yerr, fmt="o", color="C0", ms=4, ecolor="0.6", elinewidth=1, capsize=0)
    lo, hi = float(min(actual.min(), predicted.min())), float(max(actual.max(), predicted.max()))
    ax.plot([lo, hi], [lo, hi], "k--", lw=1)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=9)
    ax.grid(True, alpha=0.3)
    return save_figure(fig, path) if path is not None else fig


def plot_history(history, path=None, title=None, objective_label="objective"):
    """Objective and max constraint violation against iteration (thesis Fig. 3.2)."""
    fig, ax = new_figure()
    it = history.column("iteration")
    ax.plot(it, history.column("objective"), "o-", color="C0", label=objective_label)
    ax.set_xlabel("iteration")
    ax.set_ylabel(objective_label, color="C0")
    viol = history.column("max_violation")
    if any(v is not None for v in viol):
        ax2 = ax.twinx()
        ax2.semilogy(it, [max(v, 1e-16) if v is not None else float("nan") for v in viol], "s--",
                     color="C3", label="max violation")
        ax2.set_ylabel("max constraint violation", color="C3")
    ax.grid(True, alpha=0.3)
    if title:
        ax.set_title(title)
    return save_figure(fig, path) if path is not None else fig
