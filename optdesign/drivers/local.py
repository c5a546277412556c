"""Local gradient-based solve: SQP (CasADi sqpmethod + qpOASES), IPOPT, or SciPy SLSQP."""
from __future__ import annotations

from ..compiled import METHODS, compile
from ..errors import InputError
from ..results import Result, result_from_raw


class LocalSolve:
    """One local solve of a compiled problem from a start point, as a picklable executor unit:
    ``x0 -> Result`` (a multistart's start, a GA individual's polish, an epsilon-constraint row)."""

    def __init__(self, cp, pvec, method: str, objective: int, history: bool = False, options: dict | None = None):
        self.cp, self.pvec, self.method, self.objective, self.history = cp, pvec, method, objective, history
        self.options = options

    def __call__(self, x0, epsilon_upper=None, method: str | None = None) -> Result:
        method = method or self.method
        raw = self.cp.solve_nlp(x0, self.pvec, method=method, objective=self.objective, history=self.history,
                                epsilon_upper=epsilon_upper, options=self.options if method == self.method else None)
        return result_from_raw(self.cp, raw, self.pvec, method, self.objective, x0=x0)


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
    idx = cp.check_objective(objective)
    pvec = cp.param_vector(params)
    start = cp.reference_x if x0 is None else cp.x_vector(x0)
    raw = cp.solve_nlp(start, pvec, method=method, objective=idx, history=history, verbose=verbose,
                       options=options)
    return result_from_raw(cp, raw, pvec, method, idx, x0=start)
