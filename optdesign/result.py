"""Result objects with fixed fields, like SciPy's ``OptimizeResult``."""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, fields
from pathlib import Path
import numpy as np

from .history import History


def jsonable(value):
    """Convert numpy scalars/arrays and non-finite floats to JSON-safe values."""
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, (np.bool_, bool)):
        return bool(value)
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return v if math.isfinite(v) else None
    if isinstance(value, History):
        return value.to_dict()
    if hasattr(value, "to_dict"):
        return value.to_dict()
    return value


def value_line(label: str, values: dict) -> str:
    """``  label: a = 1.5, b = 2`` for summaries."""
    return f"  {label}: " + ", ".join(f"{k} = {v:.6g}" for k, v in values.items())


def write_json(data: dict, path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(jsonable(data), indent=2) + "\n")
    return path


@dataclass
class Result:
    """The answer of one solve, in user units.

    Attributes
    ----------
    x : dict
        Variable name -> value.
    f : float
        The (first) objective as declared: a maximum is reported as a maximum.
    objectives, constraints, outputs : dict
        Name -> value at ``x``.
    max_violation : float
        Largest constraint or bound violation, in the constraint's own units.
    feasible : bool
        Whether every constraint holds within the (scaled) tolerance.
    success : bool
        The solver converged *and* the answer is feasible.
    """

    x: dict
    f: float
    objectives: dict
    constraints: dict
    outputs: dict
    max_violation: float
    feasible: bool
    success: bool
    status: str
    message: str
    nit: int
    nfev: int
    history: History = field(default_factory=History)
    wall_time: float = 0.0
    params: dict = field(default_factory=dict)
    method: str = ""
    problem: str = ""
    x0: dict | None = None
    sensitivities: dict | None = None

    def to_dict(self, history: bool = False) -> dict:
        """JSON-ready dict of the fixed fields (history rows only if asked)."""
        out = {}
        for f in fields(self):
            if f.name == "history":
                if history:
                    out["history"] = self.history.to_dict()
                continue
            out[f.name] = jsonable(getattr(self, f.name))
        return out

    def to_json(self, path) -> Path:
        return write_json(self.to_dict(history=True), path)

    def save(self, directory) -> list[Path]:
        """Write ``history.csv`` and ``history.png`` (objective and violation per iteration)."""
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        if not len(self.history):
            return []
        paths = [self.history.to_csv(directory / "history.csv")]
        paths.append(self.history.plot(directory / "history.png", title=f"{self.problem}: {self.method}",
                                       objective_label=next(iter(self.objectives), "objective")))
        return paths

    def summary_text(self) -> str:
        """A few human lines: status, objective, variables, constraints."""
        state = "converged" if self.success else ("FEASIBLE, solver did not converge" if self.feasible else "INFEASIBLE")
        lines = [f"{self.problem} [{self.method}]: {state} in {self.nit} iterations, {1e3 * self.wall_time:.1f} ms"]
        lines.append(value_line("objectives", self.objectives))
        lines.append(value_line("x", self.x))
        if self.constraints:
            lines.append(value_line("constraints", self.constraints))
        if self.outputs:
            lines.append(value_line("outputs", self.outputs))
        if not self.success:
            lines.append(f"  message: {self.message}")
        return "\n".join(lines)

    def __repr__(self) -> str:
        xs = ", ".join(f"{k}={v:.6g}" for k, v in self.x.items())
        return (f"Result(f={self.f:.6g}, success={self.success}, feasible={self.feasible}, "
                f"nit={self.nit}, x=({xs}))")


@dataclass
class Optimum:
    """A distinct local optimum found by a multistart, with how many starts reached it."""

    x: dict
    f: float
    feasible: bool
    count: int
    starts: list[int]

    def to_dict(self) -> dict:
        return jsonable({"x": self.x, "f": self.f, "feasible": self.feasible, "count": self.count,
                         "starts": self.starts})


@dataclass
class MultistartResult:
    """All runs of a multistart, the distinct optima and the best answer."""

    best: Result
    runs: list[Result]
    optima: list[Optimum]
    converged_to_best: int
    starts: int
    seed: int | None
    sampler: str
    wall_time: float
    failures: list[dict] = field(default_factory=list)
    resumed: int = 0

    # Fixed Result fields forward to the best run, so a MultistartResult reads like a Result.
    def __getattr__(self, name):
        if name in ("x", "f", "objectives", "constraints", "outputs", "max_violation", "feasible",
                    "success", "status", "message", "nit", "nfev", "history"):
            return getattr(self.best, name)
        raise AttributeError(name)

    @property
    def convergence_rate(self) -> float:
        return self.converged_to_best / self.starts if self.starts else 0.0

    def to_dict(self) -> dict:
        return {
            "best": self.best.to_dict(),
            "starts": self.starts,
            "seed": self.seed,
            "sampler": self.sampler,
            "converged_to_best": self.converged_to_best,
            "convergence_rate": self.convergence_rate,
            "optima": [o.to_dict() for o in self.optima],
            "failures": jsonable(self.failures),
            "resumed": self.resumed,
            "wall_time": self.wall_time,
        }

    def to_json(self, path) -> Path:
        data = self.to_dict()
        data["runs"] = [r.to_dict() for r in self.runs]
        return write_json(data, path)

    def optimum_index(self, run_index: int) -> int | None:
        """Which entry of ``optima`` a run converged to (None if it reached none)."""
        return next((k for k, o in enumerate(self.optima) if run_index in o.starts), None)

    def starts_table(self) -> list[dict]:
        """One row per start: x0, answer, f, feasibility, iterations and optimum index."""
        rows = []
        for i, r in enumerate(self.runs):
            row = {"start": i}
            row.update({f"x0.{k}": v for k, v in (r.x0 or {}).items()})
            row.update({f"x.{k}": v for k, v in r.x.items()})
            row.update({"f": r.f, "feasible": r.feasible, "success": r.success, "nit": r.nit,
                        "optimum": self.optimum_index(i)})
            rows.append(row)
        return rows

    def save(self, directory) -> list[Path]:
        """Write ``starts.csv``, ``optima.csv``, the best run's history and ``multistart.png``."""
        import csv

        from .plotting import new_figure, save_figure

        directory = Path(directory)
        paths = self.best.save(directory)
        rows = self.starts_table()
        with (directory / "starts.csv").open("w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
        paths.append(directory / "starts.csv")
        with (directory / "optima.csv").open("w", newline="") as fh:
            names = list(self.best.x)
            w = csv.writer(fh)
            w.writerow(["optimum", "f", "feasible", "count", *names])
            for k, o in enumerate(self.optima):
                w.writerow([k, o.f, o.feasible, o.count, *[o.x[n] for n in names]])
        paths.append(directory / "optima.csv")
        fig, ax = new_figure()
        fs = [r.f for r in self.runs]
        colors = ["C0" if r.success else "C3" for r in self.runs]
        ax.scatter(range(len(fs)), fs, c=colors, s=12)
        ax.axhline(self.best.f, color="k", lw=0.8, ls="--", label=f"best {self.best.f:.6g}")
        ax.set_xlabel("start")
        ax.set_ylabel(next(iter(self.best.objectives), "objective"))
        ax.set_title(f"{self.best.problem}: {self.converged_to_best}/{self.starts} starts reach the best "
                     f"({len(self.optima)} distinct optima)")
        ax.legend()
        paths.append(save_figure(fig, directory / "multistart.png"))
        return paths

    def summary_text(self) -> str:
        lines = [self.best.summary_text(),
                 f"  multistart: {self.starts} starts ({self.sampler}, seed {self.seed}), {self.converged_to_best} "
                 f"reached the best, {len(self.optima)} distinct optima, {self.wall_time:.2f} s"]
        if self.resumed:
            lines.append(f"  resumed: {self.resumed} starts were already in the store")
        for k, o in enumerate(self.optima[:5]):
            lines.append(f"  optimum {k}: f = {o.f:.6g}, {o.count} starts, feasible={o.feasible}")
        return "\n".join(lines)

    def __repr__(self) -> str:
        return (f"MultistartResult(best f={self.best.f:.6g}, {self.converged_to_best}/{self.starts} starts to best, "
                f"{len(self.optima)} optima)")
