"""Multistart: many local solves from seeded start points, clustered into distinct optima.

Starts are units of a study: with ``store=`` each finished start is committed to a SQLite
study (:mod:`optdesign.study`) and ``resume=True`` skips the stored ones. The start points come
from the seeded sampler over all ``starts`` at once and every solve is deterministic, so the
answer is the same whichever executor ran the starts and wherever the study was cut.

Ctrl-C: the run loop (:mod:`optdesign.run`) stops, marks the run interrupted and raises
:class:`optdesign.study.StudyInterrupted` (a ``KeyboardInterrupt``); the starts stored so far
are kept.
"""
from __future__ import annotations

import time

import numpy as np

from ..compiled import METHODS, CompiledProblem, compile
from ..errors import InputError
from ..results import MultistartResult, Optimum, Result, failed_result
from ..run import Run
from ..sampling import SAMPLERS, sample_box
from ..study import digest
from .local import LocalSolve, solve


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


class UnitFailure:
    """What a start returns instead of raising: its one-line error and the placeholder run."""

    def __init__(self, message: str, result: Result):
        self.message, self.result = message, result

    def __repr__(self) -> str:
        return f"UnitFailure({self.message!r})"


class _StartUnit(LocalSolve):
    """One start of a multistart (picklable: the executors ship the compiled problem by reference)."""

    def __call__(self, x0):
        try:
            return super().__call__(x0)
        except Exception as exc:  # a failing model evaluation must not end the study
            message = " ".join(f"{type(exc).__name__}: {exc}".split())[:500]
            return UnitFailure(message, failed_result(self.cp, x0, message, self.method, self.pvec))


def _start_record(cp, x0, value) -> dict:
    """The stored unit of a finished start (``Study.record`` keywords)."""
    failed = isinstance(value, UnitFailure)
    run = value.result if failed else value
    return {"payload": run.payload(), "status": "error" if failed else "ok",
            "error": value.message if failed else None, "duration": run.wall_time,
            "inputs": cp.as_dict(cp.variable_names, x0)}


def _start_from_record(index, record):
    run = Result.from_dict(record["payload"])
    return run if record["status"] == "ok" else UnitFailure(record["error"] or run.message, run)


def multistart(problem, starts=100, sampler="lhs", seed=0, executor=None, store=None, resume: bool = False,
               method: str = "sqp", params: dict | None = None, objective=0, tol_x: float = 1e-3,
               tol_f: float = 1e-4, history: bool = True, progress: bool | None = None,
               workers: int | None = None, scheduler: str | None = None, options: dict | None = None) -> MultistartResult:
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
    executor : {"serial", "process", "dask"}, an executor object, or None (serial)
        Where the starts run (see :mod:`optdesign.execution`); the answer does not depend on it.
    store : str or Path, optional
        A study database that records every finished start (see :mod:`optdesign.study`).
    resume : bool
        Continue the study in ``store``: stored starts are not solved again.
    workers : int, optional
        Worker processes of the ``process`` executor or of a local Dask cluster.
    scheduler : str, optional
        Address of a running Dask scheduler (implies ``executor="dask"``).
    method : {"sqp", "ipopt", "slsqp"}
    options : dict, optional
        nlpsol options of every local solve, e.g. ``{"convexify_strategy": "eigen-clip"}``: an
        sqp solve of an indefinite problem (the EGO infill criterion) can otherwise step uphill.
    tol_x, tol_f : float
        Two runs are the same optimum when their scaled x differ by at most ``tol_x`` (inf-norm)
        and their objectives by at most ``tol_f`` relative.
    history : bool
        Re-run the best start with the iteration recorder to attach its history.

    Returns
    -------
    MultistartResult
        ``resumed`` counts the starts that were already in the store; ``failures`` lists the
        starts whose solve raised (index and message).

    Raises
    ------
    StudyInterrupted
        On Ctrl-C, after the finished starts are stored (a ``KeyboardInterrupt`` subclass).
    """
    if method not in METHODS:
        raise InputError(f"unknown method {method!r}; choose one of {', '.join(METHODS)}")
    if isinstance(sampler, str) and sampler not in SAMPLERS:
        raise InputError(f"unknown sampler {sampler!r}; choose one of {', '.join(SAMPLERS)} or pass a list of points")
    cp = compile(problem)
    idx = cp.check_objective(objective)
    pvec = cp.param_vector(params)
    points = start_points(cp, starts, sampler, seed)
    n = len(points)
    sampler_name = sampler if isinstance(sampler, str) else "list"
    t0 = time.perf_counter()
    study_options = {"starts": n, "sampler": sampler_name, "points": digest(points), "method": method,
               "params": cp.params_dict(pvec), "objective": cp.objective_names[idx],
               **({"options": options} if options else {})}
    with Run(cp, "multistart", seed=seed, options=study_options, store=store, resume=resume, executor=executor,
             workers=workers, scheduler=scheduler, kind="start", total=n, progress=progress,
             require_seed=True) as run:
        values = run.map_units("start", _StartUnit(cp, pvec, method, idx, options=options), list(points),
                               save=lambda i, value: _start_record(cp, points[i], value), load=_start_from_record,
                               desc=f"multistart {cp.name}")
        runs = [v.result if isinstance(v, UnitFailure) else v for v in values]
        failures = [{"start": i, "error": v.message} for i, v in enumerate(values) if isinstance(v, UnitFailure)]
        optima = cluster_optima(cp, runs, tol_x, tol_f, idx)
        best = pick_best(cp, runs, idx)
        best_index = next(i for i, r in enumerate(runs) if r is best)
        if history and best.status != "error":
            best = solve(cp, x0=points[best_index], method=method, params=params, objective=idx, history=True,
                         options=options)
            if len(best.history):
                run.record_iterations("start", best_index, best.history.rows)
        converged = next((o.count for o in optima if best_index in o.starts), 0)
        result = MultistartResult(best=best, runs=runs, optima=optima, converged_to_best=converged, starts=n,
                                  seed=seed, sampler=sampler_name, wall_time=time.perf_counter() - t0,
                                  failures=failures, resumed=run.resumed)
        return run.finish(result)
