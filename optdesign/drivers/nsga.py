"""NSGA-II and NSGA-III on deap (survivor selection) with a population evaluated in one mapped call.

``nsga2``
    deap's NSGA-II survivor selection (:func:`deap.tools.selNSGA2`: non-dominated sorting and
    crowding distance) on a real-coded population in the scaled box, with bounded SBX and
    polynomial mutation (deap's operators, as in :mod:`optdesign.drivers.genetic`) and a binary
    crowded-comparison tournament for mating. Constraints follow Deb's constrained domination: a
    feasible point dominates every infeasible one, and of two infeasible points the less violated
    dominates. This is done by handing selNSGA2 *penalised* objective values -- an infeasible
    point gets ``worst feasible value + total scaled violation`` in every objective -- which makes
    plain Pareto dominance on those values exactly Deb's rule, so deap's sorting and crowding are
    used unchanged.
``nsga3``
    Deb and Jain's reference-point NSGA-III (IEEE TEVC 18(4), 2014; deap's
    :func:`deap.tools.selNSGA3`) for three or more objectives: the reference points are the
    Das-Dennis lattice (:func:`deap.tools.uniform_reference_points`) with about ``points``
    members. Constraints as in Jain and Deb's Part II: the feasible individuals are selected by
    NSGA-III, and when there are fewer than the population, the least violated infeasible ones
    fill it; mating is a binary tournament on feasibility and violation, else random.
"""
from __future__ import annotations

import math
import random

import numpy as np

from ..sampling import unit_sample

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


def _feasibility_tournament(pop, n):
    """n parents by binary tournaments on the violation (0 when feasible), ties at random."""
    out = []
    for _ in range(n):
        a, b = random.sample(pop, 2)
        out.append(a if a.v < b.v or (a.v == b.v and random.random() < 0.5) else b)
    return out


def reference_lattice(k: int, points: int) -> np.ndarray:
    """The Das-Dennis simplex lattice with the most divisions whose size does not exceed ``points``
    (at least the k corners): the reference points of NSGA-III and the CHIM weights of NBI."""
    from deap import tools

    p = 1
    while math.comb(p + 1 + k - 1, k - 1) <= points:
        p += 1
    return np.asarray(tools.uniform_reference_points(k, p), float)


def _select_nsga3(union, n, ref_points):
    from deap import tools

    feas = [ind for ind in union if ind.v == 0.0]
    if len(feas) >= n:
        for ind in feas:
            ind.fitness.values = tuple(float(x) for x in ind.fm)
        return tools.selNSGA3(feas, n, ref_points, nd="log")
    rest = sorted((ind for ind in union if ind.v != 0.0), key=lambda ind: ind.v)
    return feas + rest[:n - len(feas)]


def run_nsga(cp, evaluate, points, generations, seed, cxpb, indpb, eta_c, eta_m, bar, run, variant="nsga2"):
    """The NSGA-II or NSGA-III loop (Python's ``random`` already seeded by the caller).

    ``evaluate(Z) -> (F, G)`` evaluates a scaled population. Returns the final population
    ``Z``, its feasibility flags, the per-generation rows and the number of evaluations.
    """
    from deap import tools

    k, nx = len(cp.objective_names), cp.nx
    sign = cp.sign
    fit_cls = _fitness_class(k)
    ref_points = reference_lattice(k, points) if variant == "nsga3" else None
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
        row = {"stage": variant, "generation": gen, "feasible_fraction": float(feas.mean()),
               "first_front": int(sum(getattr(ind, "rank", 1) == 0 and ind.v == 0.0 for ind in pop)),
               "evaluations": evaluations}
        for j, n in enumerate(cp.objective_names):
            col = sign[j] * Fm[feas, j]
            lo, hi = (float(col.min()), float(col.max())) if col.size else (float("nan"), float("nan"))
            row[f"{n}.best"], row[f"{n}.worst"] = (lo, hi) if sign[j] > 0 else (hi, lo)
        rows.append(row)
        run.record("generation", gen, row)

    def rank(pop):
        _assign_penalised(pop)
        _rank_crowding(pop)

    pop = [_Individual(z, fit_cls) for z in unit_sample(points, nx, "lhs", seed)]
    assign(pop)
    rank(pop)
    record(0, pop)
    for gen in range(1, generations + 1):
        pick = _crowded_tournament if variant == "nsga2" else _feasibility_tournament
        parents = pick(pop, points + points % 2)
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
        if variant == "nsga2":
            _assign_penalised(union)
            # 'log': Fortin et al.'s O(N log^(k-1) N) sort, the same fronts as the standard one
            pop = tools.selNSGA2(union, points, nd="log")
        else:
            pop = _select_nsga3(union, points, ref_points)
        rank(pop)
        record(gen, pop)
        bar.update(1)
    Z = np.array(pop, float)
    feas = np.array([ind.v == 0.0 for ind in pop])
    return {"Z": Z, "feasible": feas, "history": rows, "evaluations": evaluations}
