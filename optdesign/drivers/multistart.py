"""Multistart: many local solves from seeded start points, clustered into distinct optima."""
from __future__ import annotations

import time

import numpy as np

from ..compiled import METHODS, CompiledProblem, compile
from ..errors import InputError
from ..execution import get_executor, progress_bar
from ..result import MultistartResult, Optimum, Result
from ..sampling import SAMPLERS, sample_box
from .local import result_from_raw


def start_points(cp: CompiledProblem, starts, sampler: str = "lhs", seed=0) -> np.ndarray:
    """Start points (N, nx) in user units: ``starts`` is a count or a list of points."""
    if isinstance(starts, (int, np.integer)) and not isinstance(starts, bool):
        if starts < 1:
            raise InputError(f"starts must be a positive integer, got {starts}")
        if isinstance(sampler, str):
            return sample_box(cp.lower, cp.upper, int(starts), sampler, seed, cp.reference_x, cp.span)
        pts = np.asarray(sampler, float)
    else:
        pts = starts
    try:
        pts = np.array([cp.x_vector(p) for p in pts])
    except TypeError:
        raise InputError(f"starts must be a positive integer or a list of points, got {starts!r}") from None
    if pts.size == 0:
        raise InputError("the list of start points is empty")
    return pts


def cluster_optima(cp: CompiledProblem, runs: list[Result], tol_x: float = 1e-3, tol_f: float = 1e-4,
                   objective: int = 0) -> list[Optimum]:
    """Group converged runs into distinct optima (scaled-x inf-norm and relative f), best first."""
    sign = -1.0 if cp.senses and cp.senses[objective] == "max" else 1.0
    order = sorted((i for i, r in enumerate(runs) if r.status and np.isfinite(r.f)),
                   key=lambda i: (not runs[i].feasible, sign * runs[i].f))
    reps: list[tuple[np.ndarray, float, bool, list[int]]] = []
    for i in order:
        r = runs[i]
        if not (r.success or (r.feasible and r.nit > 0)):
            continue
        z = cp.to_scaled(cp.x_vector(r.x))
        for rz, rf, rfeas, members in reps:
            if rfeas == r.feasible and np.max(np.abs(rz - z)) <= tol_x and abs(rf - r.f) <= tol_f * max(1.0, abs(rf)):
                members.append(i)
                break
        else:
            reps.append((z, r.f, r.feasible, [i]))
    return [Optimum(x=runs[m[0]].x, f=f, feasible=feas, count=len(m), starts=sorted(m)) for _, f, feas, m in reps]


def pick_best(cp: CompiledProblem, runs: list[Result], objective: int = 0) -> Result:
    """Best successful run in the declared sense, else the least violated one."""
    sign = -1.0 if cp.senses and cp.senses[objective] == "max" else 1.0
    ok = [r for r in runs if r.success]
    if ok:
        return min(ok, key=lambda r: sign * r.f)
    return min(runs, key=lambda r: (r.max_violation, sign * r.f if np.isfinite(r.f) else np.inf))


class _StartUnit:
    """One start of a multistart (picklable once the compiled problem is attached by the worker)."""

    def __init__(self, cp, pvec, method, objective):
        self.cp, self.pvec, self.method, self.objective = cp, pvec, method, objective

    def __call__(self, x0):
        raw = self.cp.solve_nlp(x0, self.pvec, method=self.method, objective=self.objective)
        return result_from_raw(self.cp, raw, self.pvec, self.method, self.objective, x0=x0)


def multistart(problem, starts=100, sampler="lhs", seed=0, executor=None, store=None, method: str = "sqp",
               params: dict | None = None, objective=0, tol_x: float = 1e-3, tol_f: float = 1e-4,
               history: bool = True, progress: bool | None = None, workers: int | None = None) -> MultistartResult:
    """Local solves from many start points; cluster the answers into distinct optima.

    Parameters
    ----------
    problem : Problem or CompiledProblem
    starts : int or list of points
        How many seeded start points, or the points themselves (dicts or sequences, user units).
    sampler : {"lhs", "sobol", "uniform"}
        Start-point design in the variable bounds (scaled); ignored for an explicit list.
    seed : int
        Seed of the start-point sampler. The same seed gives the same starts and answer.
    executor : None, "serial", or an executor object
        Where the starts run (see :mod:`optdesign.execution`).
    store : str or Path, optional
        A study database to record every start in (see :mod:`optdesign.study`).
    method : {"sqp", "ipopt", "slsqp"}
    tol_x, tol_f : float
        Two runs are the same optimum when their scaled x differ by at most ``tol_x`` (inf-norm)
        and their objectives by at most ``tol_f`` relative.
    history : bool
        Re-run the best start with the iteration recorder to attach its history.

    Returns
    -------
    MultistartResult
    """
    if method not in METHODS:
        raise InputError(f"unknown method {method!r}; choose one of {', '.join(METHODS)}")
    if isinstance(sampler, str) and sampler not in SAMPLERS:
        raise InputError(f"unknown sampler {sampler!r}; choose one of {', '.join(SAMPLERS)} or pass a list of points")
    cp = compile(problem)
    idx = cp._check_objective(objective)
    pvec = cp.param_vector(params)
    points = start_points(cp, starts, sampler, seed)
    t0 = time.perf_counter()
    unit = _StartUnit(cp, pvec, method, idx)
    runs: list[Result | None] = [None] * len(points)
    ex = get_executor(executor, workers=workers)
    with progress_bar(len(points), f"multistart {cp.name}", progress) as bar:
        for i, res in ex.map(unit, list(points), progress=bar):
            runs[i] = res
    runs_done: list[Result] = [r for r in runs if r is not None]
    optima = cluster_optima(cp, runs_done, tol_x, tol_f, idx)
    best = pick_best(cp, runs_done, idx)
    best_index = runs_done.index(best)
    if history:
        from .local import solve as _solve
        best = _solve(cp, x0=points[best_index], method=method, params=params, objective=idx, history=True)
    converged = next((o.count for o in optima if best_index in o.starts), 0)
    return MultistartResult(best=best, runs=runs_done, optima=optima, converged_to_best=converged,
                            starts=len(points), seed=seed, sampler=sampler if isinstance(sampler, str) else "list",
                            wall_time=time.perf_counter() - t0)
