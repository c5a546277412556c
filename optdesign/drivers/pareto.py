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

import csv
import math
import random
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..compiled import CompiledProblem, RawSolve, compile
from ..errors import InputError
from ..execution import get_executor, owns, progress_bar
from ..history import History
from ..result import Result, jsonable, write_json
from ..sampling import unit_sample
from .genetic import _float_option, _int_option
from .local import result_from_raw

PARETO_METHODS = ("nsga2", "epsilon", "hybrid")


# -- front geometry (minimisation form: every objective multiplied by its sign) ---------------
def nondominated_mask(Fm) -> np.ndarray:
    """Boolean mask of the rows of ``Fm`` (n x k, minimised) that no other row dominates."""
    Fm = np.atleast_2d(np.asarray(Fm, float))
    n = Fm.shape[0]
    if n == 0:
        return np.zeros(0, bool)
    if Fm.shape[1] == 2:
        # sorted by (f0, f1), a point is dominated iff an earlier one has a smaller f1, or the same
        # f1 with a smaller f0 (equal points do not dominate each other)
        order = np.lexsort((Fm[:, 1], Fm[:, 0]))
        keep = np.zeros(n, bool)
        best1, best0 = math.inf, math.inf   # smallest f1 so far, and the smallest f0 reaching it
        for i in order:
            a, b = Fm[i]
            if b < best1:
                keep[i], best1, best0 = True, b, a
            elif b == best1 and a == best0:
                keep[i] = True
        return keep
    out = np.ones(n, bool)
    for s in range(0, n, 256):   # blocks keep the n x n comparison small in memory
        blk = Fm[s:s + 256]
        le = np.all(Fm[:, None, :] <= blk[None, :, :], axis=2)   # le[j, i]: row j <= row i everywhere
        lt = np.any(Fm[:, None, :] < blk[None, :, :], axis=2)
        out[s:s + 256] = ~np.any(le & lt, axis=0)
    return out


def _unique_rows(Fm, tol) -> np.ndarray:
    """Indices of rows kept after dropping near-duplicates (inf-norm of range-scaled rows <= tol)."""
    keep: list[int] = []
    for i in range(len(Fm)):
        if all(np.max(np.abs(Fm[i] - Fm[j])) > tol for j in keep):
            keep.append(i)
    return np.array(keep, int)


def _hv2(P, ref) -> float:
    """Exact 2-D hypervolume of points P (minimised, all strictly better than ref)."""
    P = P[np.lexsort((P[:, 1], P[:, 0]))]
    best1 = np.minimum.accumulate(P[:, 1])
    nxt = np.append(P[1:, 0], ref[0])
    return float(np.sum((nxt - P[:, 0]) * (ref[1] - best1)))


def _hv(P, ref) -> float:
    """Hypervolume by slicing along the last objective (HSO, While et al. 2006); exact."""
    n, k = P.shape
    if n == 0:
        return 0.0
    if k == 1:
        return float(ref[0] - P[:, 0].min())
    if k == 2:
        return _hv2(P, ref)
    P = P[np.argsort(P[:, -1], kind="stable")]
    vol = 0.0
    for i in range(n):
        top = P[i + 1, -1] if i + 1 < n else ref[-1]
        depth = top - P[i, -1]
        if depth <= 0:
            continue
        Q = P[:i + 1, :-1]
        Q = Q[nondominated_mask(Q)]
        vol += _hv(Q, ref[:-1]) * depth
    return float(vol)


def hypervolume_min(Fm, ref) -> float:
    """Hypervolume dominated by ``Fm`` (minimised objectives) and bounded by ``ref``."""
    Fm = np.atleast_2d(np.asarray(Fm, float))
    ref = np.asarray(ref, float).ravel()
    if Fm.size == 0:
        return 0.0
    if ref.size != Fm.shape[1]:
        raise InputError(f"reference point has {ref.size} values, the front has {Fm.shape[1]} objectives")
    P = Fm[np.all(np.isfinite(Fm), axis=1) & np.all(Fm < ref, axis=1)]
    if not len(P):
        return 0.0
    return _hv(P[nondominated_mask(P)], ref)


# -- the result ------------------------------------------------------------------------------
@dataclass
class ParetoFront:
    """A Pareto front: feasible non-dominated points, objectives in their declared sense.

    Attributes
    ----------
    F : array (n, k)
        Objective values (a maximised objective is reported as a maximum), sorted by the first.
    X : array (n, nx)
        Variables in user units.
    results : list of Result
        One :class:`~optdesign.result.Result` per point (for NSGA-II points a Result of the
        evaluation, status ``"nsga2"``).
    method : str
        ``"nsga2"``, ``"epsilon"`` or ``"hybrid"``.
    history : History
        Per-generation rows (NSGA-II) and/or per-solve rows (epsilon sweep, refinement).
    """

    F: np.ndarray
    X: np.ndarray
    results: list
    method: str
    history: History
    objective_names: list
    senses: list
    variable_names: list
    output_names: list = field(default_factory=list)
    Y: np.ndarray | None = None
    G: np.ndarray | None = None
    constraint_names: list = field(default_factory=list)
    problem: str = ""
    seed: int | None = None
    params: dict = field(default_factory=dict)
    nfev: int = 0
    wall_time: float = 0.0
    options: dict = field(default_factory=dict)
    objective_units: list = field(default_factory=list)

    # -- geometry ----------------------------------------------------------------------------
    @property
    def sign(self) -> np.ndarray:
        return np.array([-1.0 if s == "max" else 1.0 for s in self.senses])

    @property
    def Fmin(self) -> np.ndarray:
        """Objectives in minimisation form (maximised ones negated)."""
        return np.asarray(self.F, float) * self.sign

    def __len__(self) -> int:
        return int(np.asarray(self.F).shape[0])

    @property
    def success(self) -> bool:
        return len(self) > 0

    def nondominated(self) -> np.ndarray:
        """Indices of the points no other point of the front dominates (all of them, normally)."""
        return np.flatnonzero(nondominated_mask(self.Fmin))

    def ideal(self) -> np.ndarray:
        """Best value of each objective over the front (declared sense)."""
        return self.sign * self.Fmin.min(axis=0) if len(self) else np.full(len(self.senses), np.nan)

    def nadir(self) -> np.ndarray:
        """Worst value of each objective over the front (declared sense)."""
        return self.sign * self.Fmin.max(axis=0) if len(self) else np.full(len(self.senses), np.nan)

    def default_reference(self, margin: float = 0.1) -> np.ndarray:
        """The nadir moved out by ``margin`` of the front's range in each objective."""
        lo, hi = self.Fmin.min(axis=0), self.Fmin.max(axis=0)
        span = np.where(hi > lo, hi - lo, np.maximum(np.abs(hi), 1.0))
        return self.sign * (hi + margin * span)

    def hypervolume(self, ref=None) -> float:
        """Hypervolume dominated by the front up to ``ref`` (declared sense; default
        :meth:`default_reference`). A reference value of a maximised objective is a lower bound.

        Exact: a sweep in 2-D, HSO slicing for 3 or more objectives.
        """
        if not len(self):
            return 0.0
        ref = self.default_reference() if ref is None else np.asarray(ref, float).ravel()
        if ref.size != len(self.senses):
            raise InputError(f"reference point {ref.tolist()} has {ref.size} values; the front has "
                             f"{len(self.senses)} objectives ({', '.join(self.objective_names)})")
        return hypervolume_min(self.Fmin, self.sign * ref)

    def knee(self) -> int:
        """Index of the knee: objectives normalised to [0, 1] over the front, the point farthest
        below the hyperplane through the normalised extremes (smallest sum of normalised values)."""
        if not len(self):
            raise InputError("the front is empty: it has no knee")
        Fm = self.Fmin
        lo, hi = Fm.min(axis=0), Fm.max(axis=0)
        N = (Fm - lo) / np.where(hi > lo, hi - lo, 1.0)
        return int(np.argmin(N.sum(axis=1)))

    # -- export ------------------------------------------------------------------------------
    def table(self) -> list[dict]:
        """One row per point: objectives, then variables, then outputs."""
        rows = []
        Y = self.Y if self.Y is not None else np.zeros((len(self), 0))
        for i in range(len(self)):
            row = {n: float(v) for n, v in zip(self.objective_names, self.F[i])}
            row.update({n: float(v) for n, v in zip(self.variable_names, self.X[i])})
            row.update({n: float(v) for n, v in zip(self.output_names, Y[i])})
            rows.append(row)
        return rows

    def to_csv(self, path) -> Path:
        """Write the front: columns are the objective names, then the variables, then the outputs."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        cols = list(self.objective_names) + list(self.variable_names) + list(self.output_names)
        with path.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(cols)
            for row in self.table():
                w.writerow([repr(row[c]) for c in cols])
        return path

    def to_dict(self, results: bool = False) -> dict:
        """JSON-ready summary: the points, hypervolume (default reference), knee and run data."""
        out = {"method": self.method, "problem": self.problem, "points": len(self),
               "objective_names": list(self.objective_names), "senses": list(self.senses),
               "variable_names": list(self.variable_names), "seed": self.seed, "params": self.params,
               "nfev": self.nfev, "wall_time": self.wall_time, "options": self.options,
               "front": self.table()}
        if len(self):
            ref = self.default_reference()
            k = self.knee()
            out.update({"ideal": self.ideal(), "nadir": self.nadir(), "reference_point": ref,
                        "hypervolume": self.hypervolume(ref), "knee": {"index": k, **self.table()[k]}})
        if results:
            out["results"] = [r.to_dict() for r in self.results]
        return jsonable(out)

    def to_json(self, path) -> Path:
        data = self.to_dict(results=True)
        data["history"] = self.history.to_dict()
        return write_json(data, path)

    def plot(self, path=None, title: str | None = None, reference: dict | None = None, label: str | None = None):
        """The front: a scatter/line in 2-D, pairwise projections for 3+ objectives.

        ``reference`` maps a label to a point (sequence in the objectives' order) drawn beside
        the front. Returns the path when ``path`` is given, else the figure.
        """
        from ..plotting import new_figure, save_figure

        k = len(self.senses)
        names = [f"{n} [{u}]" if u else n for n, u in
                 zip(self.objective_names, self.objective_units or [None] * k)]
        knee = self.knee() if len(self) else None
        title = title or f"{self.problem}: Pareto front ({self.method}, {len(self)} points)"
        if k == 2:
            fig, ax = new_figure()
            pairs = [(ax, 0, 1)]
        else:
            fig, axes = new_figure(k - 1, k - 1, size=(3.2 * (k - 1), 3.0 * (k - 1)), squeeze=False)
            pairs = []
            for r in range(k - 1):
                for c in range(k - 1):
                    if c <= r:
                        pairs.append((axes[r][c], c, r + 1))
                    else:
                        axes[r][c].set_axis_off()
        for ax, a, b in pairs:
            if len(self):
                order = np.argsort(self.F[:, a])
                ax.plot(self.F[order, a], self.F[order, b], "o-" if k == 2 else "o", ms=3, lw=0.8,
                        label=label or self.method)
                ax.plot(self.F[knee, a], self.F[knee, b], "*", ms=12, color="C3", label="knee")
            for j, (lab, pt) in enumerate((reference or {}).items()):
                ax.plot(pt[a], pt[b], "s", ms=7, color=f"C{j + 4}", label=lab)
            ax.set_xlabel(names[a])
            ax.set_ylabel(names[b])
            ax.grid(True, alpha=0.3)
        pairs[0][0].legend(fontsize=8)
        fig.suptitle(title, fontsize=10)
        return save_figure(fig, path) if path is not None else fig

    def save(self, directory) -> list[Path]:
        """Write ``front.csv``, ``front.png`` and (when there is one) ``pareto_history.csv``."""
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        paths = [self.to_csv(directory / "front.csv"), self.plot(directory / "front.png")]
        if len(self.history):
            paths.append(self.history.to_csv(directory / "pareto_history.csv"))
        return paths

    def summary_text(self) -> str:
        lines = [f"{self.problem} [pareto/{self.method}]: {len(self)} non-dominated points, {self.nfev} evaluations, "
                 f"{self.wall_time:.2f} s"]
        if len(self):
            ref = self.default_reference()
            for j, n in enumerate(self.objective_names):
                lines.append(f"  {n} ({self.senses[j]}): {self.F[:, j].min():.6g} .. {self.F[:, j].max():.6g}")
            lines.append(f"  hypervolume {self.hypervolume(ref):.6g} (reference {', '.join(f'{v:.4g}' for v in ref)})")
            k = self.knee()
            lines.append("  knee: " + ", ".join(f"{n} = {v:.6g}" for n, v in zip(self.objective_names, self.F[k]))
                         + "; " + ", ".join(f"{n} = {v:.6g}" for n, v in zip(self.variable_names, self.X[k])))
        return "\n".join(lines)

    def __repr__(self) -> str:
        return f"ParetoFront({self.problem!r}, method={self.method!r}, {len(self)} points)"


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


def _violations(cp: CompiledProblem, F, G, sign):
    """Minimised objectives, violation key, max scaled violation, feasible (Deb's rules)."""
    return cp.deb_keys(F, G, sign)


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


class _EvalBlock:
    """Objectives and constraints of a block of scaled points, one mapped call (picklable)."""

    def __init__(self, cp, pvec):
        self.cp, self.pvec = cp, pvec

    def __call__(self, Z):
        out = self.cp.evaluate_batch(self.cp.to_user(np.asarray(Z, float)),
                                     P=np.tile(self.pvec, (len(Z), 1)) if self.pvec.size else None)
        return out["f"], out["g"]


def _run_nsga2(cp, pvec, evaluate, points, generations, seed, cxpb, indpb, eta_c, eta_m, progress, study):
    """The NSGA-II loop (Python's ``random`` already seeded by the caller)."""
    from deap import tools

    k, nx = len(cp.objective_names), cp.nx
    sign = cp._sign
    fit_cls = _fitness_class(k)
    rows: list[dict] = []
    evaluations = 0

    def assign(inds):
        nonlocal evaluations
        Z = np.zeros((points, nx))  # padded to one size: one mapped Function for every generation
        Z[:len(inds)] = np.array(inds, float)
        f, g = evaluate(Z)
        Fm, vsum, vmax, _ = _violations(cp, f[:len(inds)], g[:len(inds)], sign)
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
        if study is not None:
            study.record("generation", gen, row)

    pop = [_Individual(z, fit_cls) for z in unit_sample(points, nx, "lhs", seed)]
    assign(pop)
    _assign_penalised(pop)
    _rank_crowding(pop)
    record(0, pop)
    with progress_bar(generations, f"NSGA-II {cp.name}", progress) as bar:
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
class _EpsilonUnit:
    """One epsilon-constraint solve from a start point (picklable): ``(x0, eps)`` -> Result."""

    def __init__(self, cp, pvec, method, objective):
        self.cp, self.pvec, self.method, self.objective = cp, pvec, method, objective

    def __call__(self, item):
        x0, eps = item
        eps = None if eps is None else list(eps)
        raw = self.cp.solve_nlp(x0, self.pvec, method=self.method, objective=self.objective, epsilon_upper=eps)
        res = result_from_raw(self.cp, raw, self.pvec, self.method, self.objective, x0=x0)
        if not res.success and self.method == "sqp":
            # sqpmethod can stop short at a vertex (e.g. "Non_Regular_Sensitivities" with a bound and
            # the epsilon row active); IPOPT from the same start settles it
            raw2 = self.cp.solve_nlp(x0, self.pvec, method="ipopt", objective=self.objective, epsilon_upper=eps)
            alt = result_from_raw(self.cp, raw2, self.pvec, "ipopt", self.objective, x0=x0)
            alt.nfev += res.nfev
            alt.nit += res.nit
            alt.status = f"{alt.status} (ipopt after sqp: {res.status})"
            if alt.success or (not res.feasible and alt.max_violation < res.max_violation):
                return alt
        return res


def _meets(cp, res: Result, objective, eps_min, tol=1e-6) -> bool:
    """Whether a solve succeeded and honours its epsilon bounds (minimisation form)."""
    if not res.success:
        return False
    if eps_min is None:
        return True
    others = [i for i in range(len(cp.objective_names)) if i != objective]
    fm = np.array([cp._sign[i] * res.objectives[cp.objective_names[i]] for i in others])
    scale = np.maximum(np.abs(eps_min), 1.0)
    return bool(np.all(fm <= eps_min + tol * scale))


def _better(cp, a: Result | None, b: Result, objective) -> Result:
    if a is None:
        return b
    if a.success != b.success:
        return a if a.success else b
    s = cp._sign[objective]
    return a if s * a.f <= s * b.f else b


def _solve_from(cp, unit, starts, eps_min, objective) -> Result:
    """Try the starts in order; stop at the first solve that converges within its bounds."""
    eps_decl = None if eps_min is None else [cp._sign[i] * e for i, e in zip(
        [i for i in range(len(cp.objective_names)) if i != objective], eps_min)]
    best = None
    for x0 in starts:
        res = unit((x0, eps_decl))
        if _meets(cp, res, objective, eps_min):
            return res
        best = _better(cp, best, res, objective)
    return best


def _result_from_dict(d: dict) -> Result:
    from dataclasses import fields as dc_fields

    names = {f.name for f in dc_fields(Result)} - {"history"}
    return Result(**{k: v for k, v in d.items() if k in names})


def _fm_of(cp, res: Result) -> np.ndarray:
    return np.array([cp._sign[i] * res.objectives[n] for i, n in enumerate(cp.objective_names)], float)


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
            eps_decl = [cp._sign[q] * e if math.isfinite(e) else cp._sign[q] * 1e300 for q, e in zip(others, eps_min)]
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
           solver: str = "sqp",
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
    solver : {"sqp", "ipopt"}
        Local method of the epsilon solves.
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
    idx = cp._check_objective(objective)
    points = _int_option("points", points, 2 if method == "epsilon" else 4)
    seed = _int_option("seed", seed, 0, hint=" (an explicit non-negative integer seed)")
    if method == "epsilon":
        if generations is not None:
            raise InputError(f"generations={generations!r} applies to nsga2 and hybrid; the epsilon method takes "
                             "only points (drop --generations)")
        if executor not in (None, "serial") or workers not in (None, 1) or scheduler is not None:
            raise InputError(f"executor={executor!r}: the epsilon sweep is one warm-started chain and runs in this "
                             "process; drop --executor/--workers or use method 'hybrid'")
    generations = 100 if generations is None else _int_option("generations", generations, 0)
    if solver not in ("sqp", "ipopt"):
        raise InputError(f"solver must be 'sqp' or 'ipopt' (epsilon rows need them), got {solver!r}")
    if method != "epsilon" and not (np.all(np.isfinite(cp.lower)) and np.all(np.isfinite(cp.upper))):
        bad = [n for n, lo, hi in zip(cp.variable_names, cp.lower, cp.upper)
               if not (math.isfinite(lo) and math.isfinite(hi))]
        raise InputError(f"NSGA-II needs finite bounds on every variable; {', '.join(bad)} unbounded: give them "
                         "lower= and upper= in p.variable(...), or use method 'epsilon'")
    cxpb = _float_option("crossover_rate", crossover_rate, 0.0, 1.0)
    indpb = 1.0 / cp.nx if mutation_rate is None else _float_option("mutation_rate", mutation_rate, 0.0, 1.0)
    eta_c = _float_option("eta_c", eta_c, 0.0, 1e3, low_open=True, hint=" (typical 2-30)")
    eta_m = _float_option("eta_m", eta_m, 0.0, 1e3, low_open=True, hint=" (typical 5-100)")
    anchor_starts = _int_option("anchor_starts", anchor_starts, 1)
    duplicate_tol = _float_option("duplicate_tol", duplicate_tol, 0.0, 1.0)
    if resume and store is None:
        raise InputError("resume=True needs store= (the study file to continue)")
    pvec = cp.param_vector(params)
    options = {"method": method, "points": points, "generations": None if method == "epsilon" else generations,
               "objective": cp.objective_names[idx], "solver": solver, "crossover_rate": cxpb,
               "mutation_rate": indpb, "eta_c": eta_c, "eta_m": eta_m, "anchor_starts": anchor_starts,
               "params": cp.params_dict(pvec)}

    study = None
    if store is not None:
        from ..study import Study

        study = Study.open(store, problem=cp, driver="pareto", seed=seed, options=options, resume=resume,
                           executor=executor if isinstance(executor, str) else None, workers=workers)
    own = owns(executor)
    ex = get_executor(executor, workers=workers, scheduler=scheduler)
    ga_status = ""
    try:
        if method == "epsilon":
            results, log, nfev = _epsilon(cp, pvec, points, idx, solver, anchor_starts, seed, progress, study)
            X = np.array([list(r.x.values()) for r in results]) if results else np.zeros((0, cp.nx))
            by_row = results
            history = History(log, kind="solve")
        else:
            nw = max(1, int(getattr(ex, "workers", 1) or 1))
            block = _EvalBlock(cp, pvec)

            def evaluate(Z):
                if nw == 1:
                    return block(Z)
                parts: list = [None] * nw
                for i, value in ex.map(block, np.array_split(np.asarray(Z), nw)):
                    parts[i] = value
                return np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])

            saved = random.getstate()
            try:
                random.seed(seed)
                ga = _run_nsga2(cp, pvec, evaluate, points, generations, seed, cxpb, indpb, eta_c, eta_m,
                                progress, study)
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
                ev = cp.evaluate_batch(X, P=np.tile(pvec, (len(X), 1)) if pvec.size else None)
                X = X[nondominated_mask(ev["f"] * cp._sign)]
            by_row = [None] * len(X)
            if method == "hybrid" and len(X):
                by_row, rlog, rfev = _refine(cp, pvec, X, idx, solver, ex, progress, study)
                nfev += rfev
                log += rlog
                X = np.array([list(r.x.values()) if r is not None else x for r, x in zip(by_row, X)])
            else:
                by_row = [None] * len(X)
            history = History(log, kind="generation")
        front = _make_front(cp, pvec, X, by_row, method, history, seed, nfev, t0, options, duplicate_tol,
                            ga_status)
        if study is not None:
            for i, r in enumerate(front.results):
                study.record("pareto", i, r.to_dict())
            study.finish(front.to_dict())
    except BaseException as exc:
        if study is not None:
            study.interrupted(f"{type(exc).__name__}: {exc}")
        raise
    finally:
        if study is not None:
            study.close()
        if own:
            ex.close()
    return front


def _epsilon(cp, pvec, points, idx, solver, anchor_starts, seed, progress, study):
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
    done = study.completed("solve") if study is not None else {}
    unit = units[idx]
    results = list(anchors)
    prev = np.array(list(start_anchor.x.values()))
    anchor_x = [np.array(list(a.x.values())) for a in anchors]
    with progress_bar(len(grid), f"epsilon {cp.name}", progress) as bar:
        for n, eps in enumerate(grid):
            if n in done:
                res = _result_from_dict(done[n])
            else:
                res = _solve_from(cp, unit, [prev] + anchor_x + starts, eps, idx)
                if study is not None:
                    study.record("solve", n, res.to_dict(), status="ok" if res.success else "failed",
                                 inputs={"epsilon": eps.tolist()})
            nfev[0] += res.nfev
            ok = _meets(cp, res, idx, eps)
            log.append({"stage": "sweep", "index": n, **{f"eps.{cp.objective_names[o]}": float(cp._sign[o] * e)
                                                         for o, e in zip(others, eps)},
                        "success": bool(ok), "nit": res.nit,
                        **{nm: res.objectives[nm] for nm in cp.objective_names}})
            if ok:
                results.append(res)
                prev = np.array(list(res.x.values()))
            bar.update(1)
    return results, log, nfev[0]


def _refine(cp, pvec, X, idx, solver, ex, progress, study):
    """Epsilon-constraint SQP from each NSGA-II point at its own objective level."""
    ev = cp.evaluate_batch(X, P=np.tile(pvec, (len(X), 1)) if pvec.size else None)
    Fm = ev["f"] * cp._sign
    others = [i for i in range(len(cp.objective_names)) if i != idx]
    unit = _EpsilonUnit(cp, pvec, solver, idx)
    done = study.completed("solve") if study is not None else {}
    items = [(X[i], [float(cp._sign[o] * Fm[i, o]) for o in others]) for i in range(len(X))]
    todo = [i for i in range(len(X)) if i not in done]
    out: list = [None] * len(X)
    for i in done:
        if i < len(X):
            out[i] = _result_from_dict(done[i])
    with progress_bar(len(todo), f"refine {cp.name}", progress) as bar:
        for j, res in ex.map(unit, [items[i] for i in todo], progress=bar):
            i = todo[j]
            out[i] = res
            if study is not None:
                study.record("solve", i, res.to_dict(), status="ok" if res.success else "failed",
                             inputs={"epsilon": items[i][1]})
    rows, nfev = [], 0
    for i, res in enumerate(out):
        eps_min = Fm[i, others]
        ok = _meets(cp, res, idx, eps_min) and np.all(_fm_of(cp, res) <= Fm[i] + 1e-9 * np.maximum(np.abs(Fm[i]), 1))
        nfev += res.nfev
        rows.append({"stage": "refine", "index": i, "success": bool(ok), "nit": res.nit,
                     **{f"ga.{n}": float(cp._sign[j] * Fm[i, j]) for j, n in enumerate(cp.objective_names)},
                     **{n: res.objectives[n] for n in cp.objective_names}})
        if not ok:
            out[i] = None  # keep the GA point: the refinement did not improve it
    return out, rows, nfev


def _make_front(cp, pvec, X, by_row, method, history, seed, nfev, t0, options, tol, ga_status) -> ParetoFront:
    """Evaluate, keep feasible non-dominated distinct points, sort by the first objective."""
    X = np.atleast_2d(np.asarray(X, float)).reshape(-1, cp.nx)
    results = list(by_row)
    if len(X):
        ev = cp.evaluate_batch(X, P=np.tile(pvec, (len(X), 1)) if pvec.size else None)
        Fm, _, vmax, feas = _violations(cp, ev["f"], ev["g"], cp._sign)
        keep = np.flatnonzero(feas)
        nd = keep[nondominated_mask(Fm[keep])]
        Fn = Fm[nd]
        span = np.ptp(Fn, axis=0) if len(Fn) else np.ones(Fm.shape[1])
        span = np.where(span > 0, span, 1.0)
        order = nd[np.argsort(Fn[:, 0], kind="stable")]
        order = order[_unique_rows(Fm[order] / span, tol)]
        X, F, G, Y = X[order], ev["f"][order], ev["g"][order], ev["y"][order]
        results = [results[i] for i in order]
    else:
        F = np.zeros((0, len(cp.objective_names)))
        G, Y = np.zeros((0, len(cp.constraint_names))), np.zeros((0, len(cp.output_names)))
    for i, r in enumerate(results):
        if r is None:
            raw = RawSolve(x=X[i], z=cp.to_scaled(X[i]), f_scaled=float("nan"), solver_success=True,
                           status=ga_status or method, nit=0, nfev=0, wall_time=0.0)
            results[i] = result_from_raw(cp, raw, pvec, method, 0)
    units = [o.unit for o in cp.problem.objectives]
    return ParetoFront(F=F, X=X, results=results, method=method, history=history,
                       objective_names=list(cp.objective_names), senses=list(cp.senses),
                       variable_names=list(cp.variable_names), output_names=list(cp.output_names), Y=Y, G=G,
                       constraint_names=list(cp.constraint_names), problem=cp.name, seed=seed,
                       params=cp.params_dict(pvec), nfev=int(nfev), wall_time=time.perf_counter() - t0,
                       options=options, objective_units=units)
