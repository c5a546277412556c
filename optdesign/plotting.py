"""Matplotlib figures (Agg backend: files, no screen)."""
from __future__ import annotations

from pathlib import Path

import matplotlib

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
