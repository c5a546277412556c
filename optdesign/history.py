"""Iteration histories: a table of rows with CSV export and a plot."""
from __future__ import annotations

import csv
import math
from pathlib import Path


class History:
    """Rows of per-iteration (or per-generation) records.

    Each row is a dict with the same keys, e.g. ``iteration``, ``objective``,
    ``max_violation``, ``step`` and ``x.<name>`` for a local solve.
    """

    def __init__(self, rows=None, kind: str = "iteration"):
        self.rows: list[dict] = list(rows or [])
        self.kind = kind

    def __len__(self) -> int:
        return len(self.rows)

    def __iter__(self):
        return iter(self.rows)

    def __getitem__(self, i):
        return self.rows[i]

    @property
    def columns(self) -> list[str]:
        cols: list[str] = []
        for row in self.rows:
            cols += [k for k in row if k not in cols]
        return cols

    def column(self, name: str) -> list:
        return [row.get(name) for row in self.rows]

    def to_dict(self) -> list[dict]:
        return [{k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in r.items()}
                for r in self.rows]

    def to_csv(self, path) -> Path:
        """Write the history as CSV and return the path."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        with path.open("w", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=self.columns)
            writer.writeheader()
            writer.writerows(self.rows)
        return path

    def plot(self, path=None, title: str | None = None, objective_label: str = "objective"):
        """Objective and max constraint violation against iteration (like thesis Fig. 3.2)."""
        from .plotting import plot_history

        return plot_history(self, path, title=title, objective_label=objective_label)

    def __repr__(self) -> str:
        return f"History({len(self.rows)} {self.kind}s)"
