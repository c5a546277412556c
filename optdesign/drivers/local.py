"""Local gradient-based solve: SQP (CasADi sqpmethod + qpOASES), IPOPT, or SciPy SLSQP."""
from __future__ import annotations

import numpy as np

from ..compiled import FEAS_TOL, METHODS, CompiledProblem, RawSolve, compile
from ..errors import InputError
from ..history import History
from ..result import Result


def result_from_raw(cp: CompiledProblem, raw: RawSolve, pvec, method: str, objective: int = 0,
                    x0=None) -> Result:
    """Evaluate a raw solve in user units and judge its feasibility."""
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


def solve(problem, x0=None, method: str = "sqp", params: dict | None = None, objective=0,
          history: bool = True, verbose: bool = False, options: dict | None = None,
          scaling: bool = True) -> Result:
    """Solve a design problem from one start point.

    Parameters
    ----------
    problem : Problem or CompiledProblem
    x0 : dict or sequence, optional
        Start point in user units; default the centre of the bounds.
    method : {"sqp", "ipopt", "slsqp"}
        ``sqp`` is CasADi's sqpmethod with qpOASES and exact Hessians; ``slsqp`` is SciPy's
        SLSQP fed exact CasADi gradients.
    params : dict, optional
        Parameter values overriding the declared defaults (no rebuild).
    objective : int or str
        Which objective to optimise when several are declared.
    history : bool
        Record the iteration history (objective, violation, step, x per iteration).
    scaling : bool
        Solve the scaled NLP (default). ``False`` solves in raw units.

    Returns
    -------
    Result
    """
    if method not in METHODS:
        raise InputError(f"unknown method {method!r}; choose one of {', '.join(METHODS)}")
    cp = compile(problem, scaling=scaling)
    cp._check_objective(objective)
    pvec = cp.param_vector(params)
    start = cp.reference_x if x0 is None else cp.x_vector(x0)
    idx = cp._check_objective(objective)
    raw = cp.solve_nlp(start, pvec, method=method, objective=idx, history=history, verbose=verbose,
                       options=options)
    return result_from_raw(cp, raw, pvec, method, idx, x0=start)
