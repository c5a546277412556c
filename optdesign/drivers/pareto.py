"""Pareto fronts of multi-objective problems: NSGA-II, epsilon-constraint SQP, and their hybrid.

``nsga2``
    deap's NSGA-II survivor selection (:func:`deap.tools.selNSGA2`: non-dominated sorting and
    crowding distance) on a real-coded population in the scaled box, with bounded SBX and
    polynomial mutation (deap's operators, as in :mod:`optdesign.drivers.genetic`) and a binary
    crowded-comparison tournament for mating. The population is evaluated in one mapped call.
    Constraints follow Deb's constrained domination: a feasible point dominates every infeasible
    one, and of two infeasible points the less violated dominates. This is done by handing
    selNSGA2 *penalised* objective values -- an infeasible point gets ``worst feasible value +
    total scaled violation`` in every objective -- which makes plain Pareto dominance on those
    values exactly Deb's rule, so deap's sorting and crowding are used unchanged.
``epsilon``
    The epsilon-constraint method with SQP and exact derivatives: the anchors (each objective
    optimised alone, then lexicographically cleaned so that they are not weakly dominated), then
    one objective minimised while the bound on the other(s) is swept across the anchors' range,
    each solve warm-started from its neighbour (the cached solver is reused). Dominated and
    duplicate points are dropped.
``hybrid``
    An NSGA-II front whose points are each refined by an epsilon-constraint SQP solve at their
    own objective level (minimise the first objective with the others bounded by the point's
    own values, started from the point): each refined point weakly dominates its GA parent.

:class:`ParetoFront` holds the result (objectives in their declared sense) and computes the
hypervolume (exact: a sweep in 2-D, HSO slicing in 3-D and more), the knee, and the exports.
"""
from __future__ import annotations

import math
import random
import time

import numpy as np

from ..compiled import METHODS, RawSolve, ScaledEvaluation, compile
from ..checks import finite_bounds, float_option, int_option
from ..errors import InputError
from ..history import History
from ..results import ParetoFront, Result, nondominated_mask, result_from_raw, unique_rows
from ..run import Run
from .local import LocalSolve, StartBlocks, UnitFailure
from ..sampling import unit_sample

PARETO_METHODS = ("nsga2", "epsilon", "hybrid")


# -- deap individuals ------------------------------------------------------------------------
_FITNESS: dict[int, type] = {}


def _fitness_class(k: int):
    """A deap Fitness with k minimised values (one class per k, built once)."""
    from deap import base

    if k not in _FITNESS:
        _FITNESS[k] = type(f"ParetoFitness{k}", (base.Fitness,), {"weights": (-1.0,) * k})
    return _FITNESS[k]


class _Individual(list):
    """Genes in the scaled box [0, 1]^nx; ``fm`` objectives (minimised), ``v`` total scaled violation."""

    def __init__(self, genes, fitness_cls):
        super().__init__(genes)
        self.fitness = fitness_cls()
        self.fm = None
        self.v = math.inf
        self.vmax = math.inf


def _assign_penalised(pop) -> None:
    """Fitness values under which Pareto dominance is Deb's constrained domination."""
    feas = [ind for ind in pop if ind.v == 0.0]
    k = len(pop[0].fitness.weights)
    worst = np.max([ind.fm for ind in feas], axis=0) if feas else np.zeros(k)
    for ind in pop:
        if ind.v == 0.0:
            ind.fitness.values = tuple(float(x) for x in ind.fm)
        else:
            # finite stand-ins keep deap's crowding arithmetic free of inf - inf
            pen = min(ind.v, 1e100)
            ind.fitness.values = tuple(float(w + pen) for w in worst)


def _rank_crowding(pop):
    """NSGA-II rank (0 = first front) and crowding distance of every individual."""
    from deap import tools

    fronts = tools.sortLogNondominated(pop, len(pop))
    for r, front in enumerate(fronts):
        tools.emo.assignCrowdingDist(front)
        for ind in front:
            ind.rank = r


def _crowded_tournament(pop, n):
    """n parents by binary tournaments: lower rank wins, then larger crowding (Python ``random``)."""
    out = []
    for _ in range(n):
        a, b = random.sample(pop, 2)
        if a.rank != b.rank:
            out.append(a if a.rank < b.rank else b)
        elif a.fitness.crowding_dist != b.fitness.crowding_dist:
            out.append(a if a.fitness.crowding_dist > b.fitness.crowding_dist else b)
        else:
            out.append(a if random.random() < 0.5 else b)
    return out


def _run_nsga2(cp, evaluate, points, generations, seed, cxpb, indpb, eta_c, eta_m, bar, run):
    """The NSGA-II loop (Python's ``random`` already seeded by the caller)."""
    from deap import tools

    k, nx = len(cp.objective_names), cp.nx
    sign = cp.sign
    fit_cls = _fitness_class(k)
    rows: list[dict] = []
    evaluations = 0

    def assign(inds):
        nonlocal evaluations
        Z = np.zeros((points, nx))  # padded to one size: one mapped Function for every generation
        Z[:len(inds)] = np.array(inds, float)
        f, g = evaluate(Z)
        Fm, vsum, vmax, _ = cp.deb_keys(f[:len(inds)], g[:len(inds)], sign)  # Deb's rules
        for ind, fm, vs, vm in zip(inds, Fm, vsum, vmax):
            ind.fm, ind.v, ind.vmax = fm, float(vs), float(vm)
        evaluations += len(inds)

    def record(gen, pop):
        feas = np.array([ind.v == 0.0 for ind in pop])
        Fm = np.array([ind.fm for ind in pop], float)
        row = {"stage": "nsga2", "generation": gen, "feasible_fraction": float(feas.mean()),
               "first_front": int(sum(getattr(ind, "rank", 1) == 0 and ind.v == 0.0 for ind in pop)),
               "evaluations": evaluations}
        for j, n in enumerate(cp.objective_names):
            col = sign[j] * Fm[feas, j]
            lo, hi = (float(col.min()), float(col.max())) if col.size else (float("nan"), float("nan"))
            row[f"{n}.best"], row[f"{n}.worst"] = (lo, hi) if sign[j] > 0 else (hi, lo)
        rows.append(row)
        run.record("generation", gen, row)

    pop = [_Individual(z, fit_cls) for z in unit_sample(points, nx, "lhs", seed)]
    assign(pop)
    _assign_penalised(pop)
    _rank_crowding(pop)
    record(0, pop)
    for gen in range(1, generations + 1):
        parents = _crowded_tournament(pop, points + points % 2)
        children = []
        for p1, p2 in zip(parents[::2], parents[1::2]):
            c1, c2 = _Individual(p1, fit_cls), _Individual(p2, fit_cls)
            if random.random() < cxpb:
                tools.cxSimulatedBinaryBounded(c1, c2, eta=eta_c, low=0.0, up=1.0)
            tools.mutPolynomialBounded(c1, eta=eta_m, low=0.0, up=1.0, indpb=indpb)
            tools.mutPolynomialBounded(c2, eta=eta_m, low=0.0, up=1.0, indpb=indpb)
            children += [c1, c2]
        children = children[:points]
        assign(children)
        union = pop + children
        _assign_penalised(union)
        # 'log': Fortin et al.'s O(N log^(k-1) N) sort, the same fronts as the standard one
        pop = tools.selNSGA2(union, points, nd="log")
        _rank_crowding(pop)
        record(gen, pop)
        bar.update(1)
    Z = np.array(pop, float)
    feas = np.array([ind.v == 0.0 for ind in pop])
    return {"Z": Z, "feasible": feas, "history": rows, "evaluations": evaluations}


# -- local solves ----------------------------------------------------------------------------
class _EpsilonUnit(LocalSolve):
    """One epsilon-constraint solve from a start point (picklable): ``(x0, eps)`` -> Result.

    With ``auto`` (the default) a stop SQP does not certify -- e.g. "Non_Regular_Sensitivities"
    at a vertex with a bound and the epsilon row active -- goes on to IPOPT and SLSQP from the
    same start (:mod:`optdesign.drivers.local`).
    """

    def __call__(self, item):
        x0, eps = item
        return super().__call__(x0, None if eps is None else list(eps))


def _meets(cp, res: Result, objective, eps_min, tol=1e-6) -> bool:
    """Whether a solve succeeded and honours its epsilon bounds (minimisation form)."""
    if not res.success:
        return False
    if eps_min is None:
        return True
    others = [i for i in range(len(cp.objective_names)) if i != objective]
    fm = np.array([cp.sign[i] * res.objectives[cp.objective_names[i]] for i in others])
    scale = np.maximum(np.abs(eps_min), 1.0)
    return bool(np.all(fm <= eps_min + tol * scale))


def _better(cp, a: Result | None, b: Result, objective) -> Result:
    if a is None:
        return b
    if a.success != b.success:
        return a if a.success else b
    s = cp.sign[objective]
    return a if s * a.f <= s * b.f else b


def _solve_from(cp, unit, starts, eps_min, objective) -> Result:
    """Try the starts in order; stop at the first solve that converges within its bounds."""
    eps_decl = None if eps_min is None else [cp.sign[i] * e for i, e in zip(
        [i for i in range(len(cp.objective_names)) if i != objective], eps_min)]
    best = None
    for x0 in starts:
        res = unit((x0, eps_decl))
        if _meets(cp, res, objective, eps_min):
            return res
        best = _better(cp, best, res, objective)
    return best


def _fm_of(cp, res: Result) -> np.ndarray:
    return np.array([cp.sign[i] * res.objectives[n] for i, n in enumerate(cp.objective_names)], float)


def _anchors(cp, unit_for, starts, log, nfev):
    """Each objective optimised alone, then every other objective (in turn) at that optimum level."""
    k = len(cp.objective_names)
    anchors = []
    for i in range(k):
        res = None
        for x0 in starts:
            r = unit_for(i)((x0, None))
            nfev[0] += r.nfev
            res = _better(cp, res, r, i)
        if res is None or not res.success:
            raise InputError(f"the anchor solve of objective {cp.objective_names[i]!r} found no feasible optimum "
                             f"from {len(starts)} starts ({res.message if res else 'no start'}); check the "
                             "constraints or give more anchor_starts")
        # lexicographic clean-up: the others, one after the other, without worsening objective i
        for j in range(k):
            if j == i:
                continue
            others = [q for q in range(k) if q != j]
            fm = _fm_of(cp, res)
            eps_min = np.array([fm[q] if q == i else math.inf for q in others])
            eps_min[others.index(i)] += 1e-9 * max(1.0, abs(fm[i]))
            eps_decl = [cp.sign[q] * e if math.isfinite(e) else cp.sign[q] * 1e300 for q, e in zip(others, eps_min)]
            r = unit_for(j)((np.array(list(res.x.values())), eps_decl))
            nfev[0] += r.nfev
            if r.success and np.all(_fm_of(cp, r) <= fm + 1e-9 * np.maximum(np.abs(fm), 1.0)):
                res = r
        anchors.append(res)
        log.append({"stage": "anchor", "objective": cp.objective_names[i], "success": res.success,
                    **{n: res.objectives[n] for n in cp.objective_names}})
    return anchors


def _grid(lo, hi, counts):
    """Snake-ordered grid (warm starts move to a neighbour) over the epsilon box."""
    axes = [np.linspace(a, b, c) for a, b, c in zip(lo, hi, counts)]
    pts = [[]]
    for d, ax in enumerate(axes):
        new = []
        for n, p in enumerate(pts):
            seq = ax if n % 2 == 0 else ax[::-1]
            new += [p + [v] for v in seq]
        pts = new
    return [np.array(p) for p in pts]


# -- the driver ------------------------------------------------------------------------------
def pareto(problem, method: str = "nsga2", points: int = 50, seed: int = 0, generations: int | None = None,
           params: dict | None = None, progress: bool | None = None, executor=None, store=None,
           resume: bool = False, workers: int | None = None, scheduler: str | None = None, objective=0,
           solver: str = "auto",
           crossover_rate: float = 0.9, mutation_rate: float | None = None, eta_c: float = 15.0,
           eta_m: float = 20.0, anchor_starts: int = 4, duplicate_tol: float = 1e-6) -> ParetoFront:
    """Pareto front of a problem that declares two or more objectives.

    Parameters
    ----------
    problem : Problem or CompiledProblem
    method : {"nsga2", "epsilon", "hybrid"}
        See the module docstring.
    points : int
        NSGA-II population size (``nsga2``, ``hybrid``), or the number of epsilon solves
        including the anchors (``epsilon``; for k > 2 objectives a grid of about ``points``
        bounds).
    seed : int
        Seeds the initial Latin hypercube (numpy) and deap's operators (Python's ``random``,
        saved before the run and restored after it) and the anchors' extra starts.
    generations : int, optional
        NSGA-II generations after the initial population (default 100; ignored by ``epsilon``,
        which refuses it).
    params : dict, optional
        Parameter overrides.
    executor, workers, scheduler : optional
        Where the hybrid's refinement solves and NSGA-II's population blocks run (see
        :mod:`optdesign.execution`). The epsilon sweep is one warm-started chain: serial only.
    store : str or Path, optional
        A study database recording every generation, solve and front point (kinds
        ``generation``, ``solve``, ``pareto``); with ``resume=True`` the recorded solves of an
        interrupted epsilon or hybrid run are reused.
    objective : int or str
        The objective minimised by the epsilon solves (the others are bounded).
    solver : {"auto", "sqp", "ipopt", "slsqp"}
        Local method of the epsilon solves and the hybrid's refinement (see :func:`optdesign.solve`).
    crossover_rate, mutation_rate, eta_c, eta_m : float
        NSGA-II variation: SBX probability per pair, per-gene polynomial mutation probability
        (default 1/nx) and their distribution indices.
    anchor_starts : int
        Start points per anchor solve (the centre of the box and seeded LHS points).
    duplicate_tol : float
        Points closer than this (inf-norm, objectives scaled by the front's range) are one point.

    Returns
    -------
    ParetoFront
    """
    t0 = time.perf_counter()
    if method not in PARETO_METHODS:
        raise InputError(f"unknown Pareto method {method!r}; choose one of {', '.join(PARETO_METHODS)}")
    cp = compile(problem)
    k = len(cp.objective_names)
    if k < 2:
        raise InputError(f"problem {cp.name!r} declares {k} objective(s); a Pareto front needs two or more "
                         "(call p.minimize/p.maximize once per objective), or use od.solve")
    idx = cp.check_objective(objective)
    points = int_option("points", points, 2 if method == "epsilon" else 4)
    seed = int_option("seed", seed, 0, hint=" (an explicit non-negative integer seed)")
    if method == "epsilon":
        if generations is not None:
            raise InputError(f"generations={generations!r} applies to nsga2 and hybrid; the epsilon method takes "
                             "only points (drop --generations)")
        if executor not in (None, "serial") or workers not in (None, 1) or scheduler is not None:
            raise InputError(f"executor={executor!r}: the epsilon sweep is one warm-started chain and runs in this "
                             "process; drop --executor/--workers or use method 'hybrid'")
    generations = 100 if generations is None else int_option("generations", generations, 0)
    if solver not in METHODS:
        raise InputError(f"solver must be one of {', '.join(METHODS)}, got {solver!r}")
    if method != "epsilon":
        finite_bounds(cp, "NSGA-II", hint=", or use method 'epsilon'")
    cxpb = float_option("crossover_rate", crossover_rate, 0.0, 1.0)
    indpb = 1.0 / cp.nx if mutation_rate is None else float_option("mutation_rate", mutation_rate, 0.0, 1.0)
    eta_c = float_option("eta_c", eta_c, 0.0, 1e3, low_open=True, hint=" (typical 2-30)")
    eta_m = float_option("eta_m", eta_m, 0.0, 1e3, low_open=True, hint=" (typical 5-100)")
    anchor_starts = int_option("anchor_starts", anchor_starts, 1)
    duplicate_tol = float_option("duplicate_tol", duplicate_tol, 0.0, 1.0)
    pvec = cp.param_vector(params)
    options = {"method": method, "points": points, "generations": None if method == "epsilon" else generations,
               "objective": cp.objective_names[idx], "solver": solver, "crossover_rate": cxpb,
               "mutation_rate": indpb, "eta_c": eta_c, "eta_m": eta_m, "anchor_starts": anchor_starts,
               "params": cp.params_dict(pvec)}
    with Run(cp, "pareto", seed=seed, options=options, store=store, resume=resume, executor=executor,
             workers=workers, scheduler=scheduler, kind="solve" if method == "epsilon" else "generation",
             progress=progress) as run:
        ga_status = ""
        if method == "epsilon":
            results, log, nfev = _epsilon(cp, pvec, points, idx, solver, anchor_starts, seed, run)
            X = np.array([list(r.x.values()) for r in results]) if results else np.zeros((0, cp.nx))
            by_row = results
            history = History(log, kind="solve")
        else:
            block = ScaledEvaluation(cp, pvec)
            saved = random.getstate()
            try:
                random.seed(seed)
                with run.bar(generations, f"NSGA-II {cp.name}") as bar:
                    ga = _run_nsga2(cp, lambda Z: run.map_blocks(block, Z), points, generations, seed, cxpb, indpb,
                                    eta_c, eta_m, bar, run)
            finally:
                random.setstate(saved)
            nfev = ga["evaluations"]
            Zf = ga["Z"][ga["feasible"]]
            if method == "hybrid" and not len(Zf):
                # no feasible individual: the SQP refinement starts from the whole final population
                # (each solve may still reach a feasible point on the front)
                Zf = ga["Z"]
            log = list(ga["history"])
            ga_status = f"nsga2: {generations} generations of {points}"
            X = cp.to_user(Zf) if len(Zf) else np.zeros((0, cp.nx))
            if len(X) and ga["feasible"].any():  # keep the first feasible front only
                ev = cp.evaluate_batch(X, pvec=pvec)
                X = X[nondominated_mask(ev["f"] * cp.sign)]
            by_row = [None] * len(X)
            if method == "hybrid" and len(X):
                by_row, rlog, rfev = _refine(cp, pvec, X, idx, solver, run)
                nfev += rfev
                log += rlog
                X = np.array([list(r.x.values()) if r is not None else x for r, x in zip(by_row, X)])
            history = History(log, kind="generation")
        front = _make_front(cp, pvec, X, by_row, method, history, seed, nfev, t0, options, duplicate_tol,
                            ga_status)
        for i, r in enumerate(front.results):
            run.record("pareto", i, r.to_dict)
        return run.finish(front)


def _epsilon(cp, pvec, points, idx, solver, anchor_starts, seed, run):
    """Anchors, then a warm-started sweep of the bounds on the other objectives."""
    k = len(cp.objective_names)
    others = [i for i in range(k) if i != idx]
    bounded = np.all(np.isfinite(cp.lower)) and np.all(np.isfinite(cp.upper))
    starts = [cp.reference_x]
    if bounded and anchor_starts > 1:
        starts += list(cp.lower + (cp.upper - cp.lower) * unit_sample(anchor_starts - 1, cp.nx, "lhs", seed))
    units = {i: _EpsilonUnit(cp, pvec, solver, i) for i in range(k)}
    log: list[dict] = []
    nfev = [0]
    anchors = _anchors(cp, units.__getitem__, starts, log, nfev)
    A = np.array([_fm_of(cp, a) for a in anchors])      # payoff table, minimisation form
    lo, hi = A[:, others].min(axis=0), A[:, others].max(axis=0)
    if k == 2:
        counts = [max(points - 2, 0)]
        # interior bounds only: the anchors are the end points
        grid = [np.array([v]) for v in np.linspace(lo[0], hi[0], counts[0] + 2)[1:-1]] if counts[0] else []
        start_anchor = anchors[others[0]]        # best in the bounded objective: feasible for every bound
    else:
        n_axis = max(2, int(round(points ** (1.0 / (k - 1)))))
        grid = _grid(lo, hi, [n_axis] * (k - 1))
        start_anchor = anchors[others[0]]
    done = run.stored("solve")
    unit = units[idx]
    results = list(anchors)
    prev = np.array(list(start_anchor.x.values()))
    anchor_x = [np.array(list(a.x.values())) for a in anchors]
    with run.bar(len(grid), f"epsilon {cp.name}") as bar:
        for n, eps in enumerate(grid):
            if n in done:
                res = Result.from_dict(done[n])
            else:
                res = _solve_from(cp, unit, [prev] + anchor_x + starts, eps, idx)
                run.record("solve", n, res.to_dict, status="ok" if res.success else "failed",
                           inputs={"epsilon": eps.tolist()})
            nfev[0] += res.nfev
            ok = _meets(cp, res, idx, eps)
            log.append({"stage": "sweep", "index": n, **{f"eps.{cp.objective_names[o]}": float(cp.sign[o] * e)
                                                         for o, e in zip(others, eps)},
                        "success": bool(ok), "nit": res.nit,
                        **{nm: res.objectives[nm] for nm in cp.objective_names}})
            if ok:
                results.append(res)
                prev = np.array(list(res.x.values()))
            bar.update(1)
    return results, log, nfev[0]


def _result(value) -> Result:
    return value.result if isinstance(value, UnitFailure) else value


def _refine(cp, pvec, X, idx, solver, run):
    """Epsilon-constraint SQP from each NSGA-II point at its own objective level."""
    ev = cp.evaluate_batch(X, pvec=pvec)
    Fm = ev["f"] * cp.sign
    others = [i for i in range(len(cp.objective_names)) if i != idx]
    E = np.array([[float(cp.sign[o] * Fm[i, o]) for o in others] for i in range(len(X))]).reshape(len(X), -1)
    # one mapped solver call per fixed block of points (see StartBlocks); every point its own bounds
    unit = StartBlocks(cp, pvec, solver, idx, X, epsilon=E)
    out = run.map_units("solve", unit, list(range(len(X))), desc=f"refine {cp.name}",
                        save=lambda i, res: {"payload": _result(res).to_dict(),
                                             "status": "ok" if _result(res).success else "failed",
                                             "inputs": {"epsilon": E[i].tolist()}},
                        load=lambda i, record: Result.from_dict(record["payload"]))
    out = [_result(res) for res in out]
    rows, nfev = [], 0
    for i, res in enumerate(out):
        eps_min = Fm[i, others]
        ok = _meets(cp, res, idx, eps_min) and np.all(_fm_of(cp, res) <= Fm[i] + 1e-9 * np.maximum(np.abs(Fm[i]), 1))
        nfev += res.nfev
        rows.append({"stage": "refine", "index": i, "success": bool(ok), "nit": res.nit,
                     **{f"ga.{n}": float(cp.sign[j] * Fm[i, j]) for j, n in enumerate(cp.objective_names)},
                     **{n: res.objectives[n] for n in cp.objective_names}})
        if not ok:
            out[i] = None  # keep the GA point: the refinement did not improve it
    return out, rows, nfev


def _make_front(cp, pvec, X, by_row, method, history, seed, nfev, t0, options, tol, ga_status) -> ParetoFront:
    """Evaluate, keep feasible non-dominated distinct points, sort by the first objective."""
    X = np.atleast_2d(np.asarray(X, float)).reshape(-1, cp.nx)
    results = list(by_row)
    if len(X):
        ev = cp.evaluate_batch(X, pvec=pvec)
        Fm, _, vmax, feas = cp.deb_keys(ev["f"], ev["g"], cp.sign)
        keep = np.flatnonzero(feas)
        nd = keep[nondominated_mask(Fm[keep])]
        Fn = Fm[nd]
        span = np.ptp(Fn, axis=0) if len(Fn) else np.ones(Fm.shape[1])
        span = np.where(span > 0, span, 1.0)
        order = nd[np.argsort(Fn[:, 0], kind="stable")]
        order = order[unique_rows(Fm[order] / span, tol)]
        X, F, G, Y = X[order], ev["f"][order], ev["g"][order], ev["y"][order]
        results = [results[i] for i in order]
    else:
        F = np.zeros((0, len(cp.objective_names)))
        G, Y = np.zeros((0, len(cp.constraint_names))), np.zeros((0, len(cp.output_names)))
    for i, r in enumerate(results):
        if r is None:
            raw = RawSolve(x=X[i], z=cp.to_scaled(X[i]), f_scaled=float("nan"), solver_success=False,
                           status=ga_status or method, nit=0, nfev=0, wall_time=0.0)
            results[i] = result_from_raw(cp, raw, pvec, method, 0)
            if results[i].feasible:  # a GA point: feasible and non-dominated, but no local solve certified it
                how = ("its epsilon refinement did not converge to a point that dominates it" if method == "hybrid"
                       else "no local solve refines it")
                results[i].message = f"{raw.status}: an NSGA-II point, not certified ({how})"
    return ParetoFront(F=F, X=X, results=results, method=method, history=history,
                       objective_names=list(cp.objective_names), senses=list(cp.senses),
                       variable_names=list(cp.variable_names), output_names=list(cp.output_names), Y=Y, G=G,
                       constraint_names=list(cp.constraint_names), problem=cp.name, seed=seed,
                       params=cp.params_dict(pvec), nfev=int(nfev), wall_time=time.perf_counter() - t0,
                       options=options, objective_units=list(cp.objective_units))
