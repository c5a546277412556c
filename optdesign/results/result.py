"""The answer of one solve (:class:`Result`) and the converters that make one."""
from __future__ import annotations

from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np

from ..compiled import FEAS_TOL
from ..history import History
from .base import ResultContract, jsonable, value_line, write_json


@dataclass
class Result(ResultContract):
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

    def summary(self) -> dict:
        """``summary.json`` of a single solve: the fixed fields under ``best``."""
        return {"best": self.to_dict()}

    def payload(self) -> dict:
        """The fixed fields as stored in a study (values as they are: NaN and inf kept, no history)."""
        # the instance dict of a plain dataclass holds its fields: dataclasses.fields() and a getattr
        # per field made this a third of the cost of a stored start's record
        out = self.__dict__.copy()
        out.pop("history", None)
        return out

    @classmethod
    def from_dict(cls, data: dict) -> "Result":
        """The inverse of :meth:`payload` and :meth:`to_dict` (a JSON null objective is NaN, a null
        violation infinite); keys that are not fixed fields are ignored."""
        kw = {f.name: data[f.name] for f in fields(Result) if f.name != "history" and f.name in data}
        kw["f"] = float("nan") if kw.get("f") is None else float(kw["f"])
        kw["max_violation"] = float("inf") if kw.get("max_violation") is None else float(kw["max_violation"])
        return Result(history=History(), **kw)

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


def result_from_raw(cp, raw, pvec, method: str, objective: int = 0, x0=None) -> Result:
    """A :class:`Result` from a raw solve (:class:`~optdesign.compiled.RawSolve`): evaluated in user
    units, feasibility judged per constraint, the most violated one named in the message."""
    ev = cp.evaluate(raw.x, pvec=pvec)
    g = np.array(list(ev["constraints"].values()), float)
    viol_g = cp.violation(g) if g.size else np.zeros(0)
    viol_x = np.maximum(np.maximum(cp.lower - raw.x, raw.x - cp.upper), 0.0)
    scaled = float(cp.scaled_violation(g, raw.x)[0]) if g.size or cp.nx else 0.0
    feasible = bool(scaled <= FEAS_TOL) and all(np.isfinite(list(ev["objectives"].values())))
    max_violation = float(max(viol_g.max(initial=0.0), viol_x.max(initial=0.0)))
    message = raw.status
    if not feasible:
        if viol_g.size and (viol_g / cp.gscale).max() >= (viol_x / cp.span).max(initial=0.0):
            k = int(np.argmax(viol_g / cp.gscale))
            message = (f"infeasible: constraint {cp.constraint_names[k]!r} violated by {viol_g[k]:.4g} "
                       f"(value {g[k]:.6g}, limits [{cp.lbg[k]:g}, {cp.ubg[k]:g}]); solver: {raw.status}")
        else:
            k = int(np.argmax(viol_x / cp.span))
            message = f"infeasible: variable {cp.variable_names[k]!r} outside its bounds; solver: {raw.status}"
    objectives = ev["objectives"]
    name = cp.objective_names[objective] if cp.objective_names else None
    return Result(
        x=cp.as_dict(cp.variable_names, raw.x), f=float(objectives[name]) if name else float("nan"),
        objectives=objectives, constraints=ev["constraints"], outputs=ev["outputs"],
        max_violation=max_violation, feasible=feasible, success=bool(raw.solver_success and feasible),
        status=raw.status, message=message, nit=raw.nit, nfev=raw.nfev,
        history=History(raw.history), wall_time=raw.wall_time, params=cp.params_dict(pvec), method=method,
        problem=cp.name, x0=None if x0 is None else cp.as_dict(cp.variable_names, cp.x_vector(x0)),
    )


def failed_result(cp, x0, message: str, method: str, pvec) -> Result:
    """The placeholder of a solve that raised (never feasible, never best unless all failed)."""
    x0d = cp.as_dict(cp.variable_names, x0)
    nan = float("nan")
    return Result(x=dict(x0d), f=nan, objectives={n: nan for n in cp.objective_names},
                  constraints={n: nan for n in cp.constraint_names}, outputs={n: nan for n in cp.output_names},
                  max_violation=float("inf"), feasible=False, success=False, status="error",
                  message=f"solve failed: {message}", nit=0, nfev=0, params=cp.params_dict(pvec), method=method,
                  problem=cp.name, x0=x0d)
