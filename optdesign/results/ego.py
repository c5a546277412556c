"""The outcome of efficient global optimisation (:func:`optdesign.ego`)."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..history import History
from .base import HasBest, jsonable, write_rows
from .result import Result
from .surrogate import evaluations_csv


@dataclass
class EGOResult(HasBest):
    """Outcome of :func:`optdesign.ego`.

    ``success`` means that a simulator run is feasible (every constraint within
    ``constraint_tolerance`` on the simulator): the answer is that run, never a model prediction.
    The fixed Result fields (``x``, ``f``, ``constraints``, ``feasible``, ``success``,
    ``message``, ...) read through to ``best``.

    Attributes
    ----------
    best : Result
        The best verified feasible run (status ``"verified on the simulator"``; ``nfev`` counts
        the simulator calls, ``nit`` the infill rounds), or the least violated run when none is
        feasible (then ``success`` is False and the message says why).
    best_index : int or None
        Index of that run in ``evaluations`` (None when every call failed).
    evaluations : list of Evaluation
        Every simulator call in order, failed ones included (``ok=False`` with a message).
    rounds : list of dict
        One record per infill round: the points proposed, the criterion (log EI + log PoF), the
        largest expected improvement, the incumbent, the fitted models' statistics, times.
    models : dict
        Response name -> KrigingModel fitted to every successful run at the end.
    stop : str
        Why the loop ended: the budget, the expected-improvement tolerance, or a fit failure.
    history : History
        One row per simulator call: ``call``, ``round``, ``status``, the objective, ``feasible``
        and ``best`` (the best verified feasible objective after this call).
    resumed : int
        Evaluations read back from the study store instead of run.
    """

    spec: Any
    best: Result
    best_index: int | None
    evaluations: list
    rounds: list
    models: dict
    stop: str
    budget: int
    initial: int
    seed: int
    wall_time: float
    history: History = field(default_factory=History)
    resumed: int = 0
    options: dict = field(default_factory=dict)

    @property
    def failures(self) -> list:
        return [e for e in self.evaluations if not e.ok]

    @property
    def infill_rounds(self) -> int:
        """Rounds whose points were evaluated (the round that stops the loop evaluates none)."""
        return len({e.round for e in self.evaluations if e.round > 0})

    @property
    def calls(self) -> int:
        """Simulator calls made (failed ones included)."""
        return len(self.evaluations)

    def best_after(self, calls: int) -> float:
        """The best verified feasible objective after ``calls`` simulator calls (NaN before the first)."""
        rows = self.history.rows[:calls]
        return rows[-1]["best"] if rows else float("nan")

    def calls_to(self, target: float, rtol: float = 0.01) -> int | None:
        """Simulator calls until a feasible run is within ``rtol |target|`` of ``target`` (or better)."""
        sign = -1.0 if self.spec.sense == "max" else 1.0
        for row in self.history.rows:
            b = row["best"]
            if b is not None and math.isfinite(b) and (abs(b - target) <= rtol * abs(target) or sign * b <= sign * target):
                return int(row["call"])
        return None

    def to_dict(self) -> dict:
        failed = self.failures
        return jsonable({
            "driver": "ego", "spec": self.spec.to_dict(), "best": self.best.to_dict(), "best_index": self.best_index,
            "success": self.success, "message": self.message, "stop": self.stop, "calls": self.calls,
            "budget": self.budget, "initial": self.initial, "seed": self.seed, "infill_rounds": self.infill_rounds,
            "round_records": self.rounds, "failed_evaluations": [e.to_dict() for e in failed],
            "history": self.history.to_dict(), "models": {k: m.fit_summary() for k, m in self.models.items()},
            "options": self.options, "wall_time": self.wall_time, "resumed": self.resumed,
        })

    def evaluations_csv(self, path) -> Path:
        return evaluations_csv(path, self.spec, self.evaluations)

    def rounds_csv(self, path) -> Path:
        rows = []
        for r in self.rounds:
            row = {"round": r["round"], "fit_runs": r["fit_runs"], "points": len(r["points"]),
                   "max_ei": r.get("max_ei"), "log_criterion": (r.get("criterion") or [None])[0],
                   "incumbent": r.get("incumbent"), "fit_time": r.get("fit_time"), "infill_time": r.get("infill_time")}
            row.update({f"q2.{k}": v.get("q2") for k, v in (r.get("fits") or {}).items()})
            row.update({f"x.{k}": v for k, v in (r["points"][0] if r["points"] else {}).items()})
            rows.append(row)
        return write_rows(path, rows, None if rows else ["round"])

    def plot_history(self, path=None):
        """Best verified objective against simulator calls, every evaluation as a dot."""
        from ..plotting import new_figure, save_figure

        fig, ax = new_figure()
        rows = self.history.rows
        obj = self.spec.objective
        calls = [r["call"] for r in rows]
        ax.step(calls, [r["best"] if r["best"] is not None else float("nan") for r in rows], where="post",
                color="C0", lw=2, label="best verified feasible")
        for feasible, style, label in ((True, dict(color="C1"), "feasible run"),
                                       (False, dict(facecolors="none", edgecolors="C1"), "infeasible run")):
            pts = [(r["call"], r[obj]) for r in rows if r["status"] == "ok" and bool(r["feasible"]) == feasible]
            if pts:
                ax.scatter(*zip(*pts), s=14, label=label, zorder=3, **style)
        failed = [r["call"] for r in rows if r["status"] != "ok"]
        if failed:
            lo = ax.get_ylim()[0]
            ax.scatter(failed, [lo] * len(failed), marker="x", color="C3", label="failed call", zorder=3)
        ax.axvline(self.initial + 0.5, color="0.5", ls="--", lw=1)
        ax.set_xlabel("simulator calls")
        ax.set_ylabel(obj)
        ax.set_title(f"EGO on {self.spec.name}: {self.calls} calls, {self.infill_rounds} infill rounds", fontsize=10)
        ax.xaxis.get_major_locator().set_params(integer=True)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        return save_figure(fig, path) if path is not None else fig

    def save(self, directory) -> list[Path]:
        """Write ``ego_history.csv`` / ``.png``, ``evaluations.csv``, ``ego_rounds.csv`` and each final
        model's leave-one-out parity plot."""
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        paths = [self.history.to_csv(directory / "ego_history.csv"), self.plot_history(directory / "ego_history.png"),
                 self.evaluations_csv(directory / "evaluations.csv"), self.rounds_csv(directory / "ego_rounds.csv")]
        for name, model in self.models.items():
            paths.append(model.plot_predicted(directory / f"kriging_parity_{_stem(name)}.png", actual="simulator"))
        return paths

    def summary_text(self) -> str:
        obj = self.spec.objective
        xs = ", ".join(f"{k}={v:.6g}" for k, v in self.best.x.items())
        q2 = ", ".join(f"{k} {m.q2:.4f}" for k, m in self.models.items())
        lines = [f"EGO of {self.spec.name!r}: {self.calls} simulator calls ({self.initial} initial, "
                 f"{len(self.failures)} failed" + (f", {self.resumed} read from the store" if self.resumed else "")
                 + f"), {self.infill_rounds} infill rounds, "
                 + ("verified feasible point found" if self.success else "NO verified feasible point"),
                 f"  x* = ({xs})", f"  {obj} = {self.best.f:.6g} (simulator, run {self.best_index})"]
        if self.best.constraints:
            lines.append("  constraints: " + ", ".join(f"{k} = {v:.6g}" for k, v in self.best.constraints.items()))
        if q2:
            lines.append(f"  final kriging models, leave-one-out Q²: {q2}")
        lines.append(f"  {self.message}")
        return "\n".join(lines)

    def __repr__(self) -> str:
        return f"EGOResult(f={self.best.f:.6g}, success={self.success}, calls={self.calls}, rounds={self.infill_rounds})"


def verified_run(spec, evaluation, feasible: bool, rounds: int, calls: int, message: str) -> Result:
    """A simulator run as the answer (status ``"verified on the simulator"``), or the placeholder of a
    study whose every call failed (``evaluation`` None)."""
    nan = float("nan")
    if evaluation is None:
        return Result(x={k: nan for k in spec.names}, f=nan, objectives={spec.objective: nan},
                      constraints={c: nan for c in spec.constraints}, outputs={o: nan for o in spec.outputs},
                      max_violation=math.inf, feasible=False, success=False, status="no successful simulator call",
                      message=message, nit=rounds, nfev=calls, method="ego", problem=spec.name)
    r = evaluation.responses
    cons = {c: float(r[c]) for c in spec.constraints}
    viol = [max(lo - v, v - hi, 0.0) for (lo, hi), v in zip(spec.constraints.values(), cons.values())]
    return Result(x=dict(evaluation.x), f=float(r[spec.objective]), objectives={spec.objective: float(r[spec.objective])},
                  constraints=cons, outputs={o: float(r[o]) for o in spec.outputs},
                  max_violation=float(max(viol, default=0.0)), feasible=bool(feasible), success=bool(feasible),
                  status="verified on the simulator", message=message, nit=rounds, nfev=calls, method="ego",
                  problem=spec.name)


def call_history(spec, evaluations, feasible) -> History:
    """One row per simulator call: the objective, whether the call is feasible, the best so far."""
    sign = -1.0 if spec.sense == "max" else 1.0
    rows, best = [], None
    for i, (e, ok) in enumerate(zip(evaluations, feasible)):
        f = e.responses.get(spec.objective, float("nan"))
        if ok and (best is None or sign * f < sign * best):
            best = f
        row = {"call": i + 1, "round": e.round, "status": e.status, spec.objective: f, "feasible": bool(ok),
               "best": best if best is not None else float("nan")}
        row.update({f"x.{k}": v for k, v in e.x.items()})
        rows.append(row)
    return History(rows, kind="evaluation")


def _stem(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in name)
