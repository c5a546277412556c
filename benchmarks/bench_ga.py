"""Whole GA generations on mrea-bifold: optdesign against pymoo's GA and against deap, same problem,
same operators, rates, distribution indices, population, generations and initial population.

* optdesign: ``od.genetic(cp, population=200, generations=G, seed=s, polish=None)``: the model
  as one mapped CasADi call per generation, the operators as NumPy array operations;
* ``ga_generation_vs_pymoo``: pymoo's ``GA`` with ``SBX(prob=0.9, eta=15, prob_var=0.5)`` and
  ``PM(eta=20, prob_var=1/6)``, binary tournaments under Deb's rules (its default), on a
  vectorised ``Problem`` (``elementwise=False``) whose ``_evaluate`` is the MR damper model written
  in NumPy (:mod:`benchmarks.mrea_numpy`, equal to the CasADi model to 1e-12, checked first); the
  constraints are divided by the compiled problem's scales, so that pymoo's total violation is
  optdesign's Deb key. No duplicate elimination (optdesign does none); pymoo keeps its own
  survival (the best of parents and children), optdesign its elitist generations;
* ``ga_generation_vs_deap_numpy``: deap's ``cxSimulatedBinaryBounded``, ``mutPolynomialBounded``,
  ``selTournament`` and ``HallOfFame`` with the same rates and two elites, the individuals
  without a fitness evaluated in one call of the NumPy model per generation.

Per generation = a whole run's wall time / G (the initial population included on every side).
Evaluations are counted alike: every population member evaluated is one (``r.evaluations``,
pymoo's ``evaluator.n_eval``, deap's evaluated individuals). Warm: each side runs once first,
then the sides alternate ``repeats`` times (medians); cold: each side in a fresh process after
its imports (optdesign's problem build, compile and mapped Function included).

    python benchmarks/bench_ga.py [--quick]
"""
from __future__ import annotations

import random
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from benchmarks.common import alternate, fresh, spread  # noqa: E402

NPOP, CXPB, ETA_C, ETA_M, ELITE = 200, 0.9, 15.0, 20.0, 2
FEAS_TOL = 1e-6  # optdesign's feasibility tolerance on the scaled violation (optdesign.compiled.FEAS_TOL)


def _compiled():
    import optdesign as od
    from problems import mrea_bifold

    return od.compile(mrea_bifold.build())


def initial_population(cp, seed: int) -> np.ndarray:
    """optdesign's generation 0 (a seeded Latin hypercube), in user units: every side starts from it."""
    from optdesign.sampling import unit_sample

    return cp.to_user(unit_sample(NPOP, cp.nx, "lhs", seed))


def ours(cp, generations: int, seed: int):
    import optdesign as od

    return od.genetic(cp, population=NPOP, generations=generations, seed=seed, polish=None, progress=False)


def pymoo_ga(X0, gscale, generations: int, seed: int):
    from pymoo.algorithms.soo.nonconvex.ga import GA
    from pymoo.core.problem import Problem
    from pymoo.operators.crossover.sbx import SBX
    from pymoo.operators.mutation.pm import PM
    from pymoo.optimize import minimize

    from benchmarks import mrea_numpy as mn

    class MREA(Problem):
        def __init__(self):
            super().__init__(n_var=6, n_obj=1, n_ieq_constr=7, xl=mn.LOWER, xu=mn.UPPER, elementwise=False)

        def _evaluate(self, X, out, *args, **kwargs):
            D, g = mn.evaluate(X)
            out["F"] = -D[:, None]
            out["G"] = mn.scaled_violations(g, gscale)

    algorithm = GA(pop_size=NPOP, sampling=np.asarray(X0), crossover=SBX(prob=CXPB, eta=ETA_C, prob_var=0.5),
                   mutation=PM(prob=1.0, eta=ETA_M, prob_var=1.0 / 6), eliminate_duplicates=False)
    res = minimize(MREA(), algorithm, ("n_gen", generations + 1), seed=seed, verbose=False)
    best = -float(res.F[0]) if res.F is not None else float("nan")
    return best, int(res.algorithm.evaluator.n_eval)


def deap_numpy_ga(X0, gscale, generations: int, seed: int):
    """A deap GA whose population is evaluated by one NumPy call per generation."""
    from deap import base, tools

    from benchmarks import mrea_numpy as mn

    class Fitness(base.Fitness):
        weights = (-1.0, -1.0)          # (total scaled violation, -D): Deb's rules, lexicographic

    class Individual(list):
        def __init__(self, genes):
            super().__init__(genes)
            self.fitness = Fitness()

    span = mn.UPPER - mn.LOWER
    tb = base.Toolbox()
    tb.register("mate", tools.cxSimulatedBinaryBounded, eta=ETA_C, low=0.0, up=1.0)
    tb.register("mutate", tools.mutPolynomialBounded, eta=ETA_M, low=0.0, up=1.0, indpb=1.0 / 6)
    tb.register("select", tools.selTournament, tournsize=2)
    evaluations = 0

    def evaluate(individuals):
        nonlocal evaluations
        if not individuals:
            return
        D, g = mn.evaluate(mn.LOWER + span * np.array(individuals))
        v = np.maximum(mn.scaled_violations(g, gscale), 0.0)
        bad = ~np.isfinite(D) | np.isnan(g).any(axis=1)
        key_v = np.where(bad, np.inf, np.where(v.max(axis=1) <= FEAS_TOL, 0.0, v.sum(axis=1)))
        key_f = np.where(bad, np.inf, -D)
        for ind, kv, kf in zip(individuals, key_v.tolist(), key_f.tolist()):
            ind.fitness.values = (kv, kf)
        evaluations += len(individuals)

    state = random.getstate()
    random.seed(seed)
    try:
        pop = [Individual(z) for z in (np.asarray(X0) - mn.LOWER) / span]
        evaluate(pop)
        hof = tools.HallOfFame(20)
        hof.update(pop)
        for _ in range(generations):
            off = [tb.clone(i) for i in tb.select(pop, len(pop))]
            for c1, c2 in zip(off[::2], off[1::2]):
                if random.random() < CXPB:
                    tb.mate(c1, c2)
                    del c1.fitness.values, c2.fitness.values
            for mutant in off:
                tb.mutate(mutant)
                del mutant.fitness.values
            evaluate([i for i in off if not i.fitness.valid])
            off.sort(key=lambda i: i.fitness.wvalues, reverse=True)
            off[-ELITE:] = [tb.clone(i) for i in hof[:ELITE]]
            pop = off
            hof.update(pop)
        head = hof[0].fitness.values
        return (-head[1] if head[0] == 0.0 else float("nan")), evaluations
    finally:
        random.setstate(state)


# -- cold: each side in a fresh process -------------------------------------------------------
def ours_cold(generations: int, seed: int) -> dict:
    t0 = time.perf_counter()
    import optdesign  # noqa: F401 - the imports are not timed (as the peers')
    import problems.mrea_bifold  # noqa: F401

    t1 = time.perf_counter()
    cp = _compiled()
    r = ours(cp, generations, seed)
    return {"seconds": time.perf_counter() - t1, "import_s": t1 - t0, "best": r.ga_best.f}


def baseline_cold(which: str, generations: int, seed: int) -> dict:
    cp = _compiled()  # (the start population and the scales come from it; not timed)
    X0, gscale = initial_population(cp, seed), cp.gscale
    if which == "pymoo":
        import pymoo.algorithms.soo.nonconvex.ga  # noqa: F401 - imported before the timing
    t0 = time.perf_counter()
    best, _ = (pymoo_ga if which == "pymoo" else deap_numpy_ga)(X0, gscale, generations, seed)
    return {"seconds": time.perf_counter() - t0, "best": best}


def run(quick: bool = False) -> list[dict]:
    from benchmarks import mrea_numpy as mn

    generations = 100             # --quick: the same run (the cold ratio depends on it), one repeat
    repeats = 1 if quick else 3
    seed = 0
    cp = _compiled()
    agreement = mn.check(cp)
    X0, gscale = initial_population(cp, seed), cp.gscale
    ours(cp, 3, seed), pymoo_ga(X0, gscale, 3, seed), deap_numpy_ga(X0, gscale, 3, seed)   # warm
    timed = alternate({"ours": lambda: ours(cp, generations, seed),
                       "pymoo": lambda: pymoo_ga(X0, gscale, generations, seed),
                       "deap": lambda: deap_numpy_ga(X0, gscale, generations, seed)}, repeats)
    r = timed["ours"][2]
    assert np.allclose(r.history.rows[0]["diversity"], (cp.to_scaled(X0)).std(axis=0).mean())  # same start
    per_gen = {k: v[0] / generations for k, v in timed.items()}
    # the model alone: one mapped CasADi call against one NumPy call, same population
    from optdesign.compiled import ScaledEvaluation
    evaluate = ScaledEvaluation(cp, cp.param_vector())
    Z = cp.to_scaled(X0)
    t_eval = alternate({"casadi": lambda: evaluate(Z), "numpy": lambda: mn.evaluate(X0)}, 200)
    cold_ours = fresh("benchmarks.bench_ga", "ours_cold", generations, seed)
    out = []
    for key, name, target, peer in (
            ("pymoo", "ga_generation_vs_pymoo", 1.5,
             "pymoo GA (SBX prob 0.9 eta 15 prob_var 0.5, PM eta 20 prob_var 1/6, binary tournaments by Deb's rules, "
             "no duplicate elimination) on a vectorised NumPy problem"),
            ("deap", "ga_generation_vs_deap_numpy", 3.0,
             "deap GA (its SBX, polynomial mutation, binary tournament, hall of fame, 2 elites) whose population "
             "is evaluated by one NumPy call per generation")):
        t_base, samples, (best, evaluations) = timed[key]
        cold = fresh("benchmarks.bench_ga", "baseline_cold", key, generations, seed)
        ratios = [b / o for b, o in zip(samples, timed["ours"][1])]
        out.append({
            "name": name, "ours": 1e3 * per_gen["ours"], "baseline": 1e3 * per_gen[key], "unit": "ms/generation",
            "ratio": per_gen[key] / per_gen["ours"], "target": target,
            "ratio_cold": cold["seconds"] / cold_ours["seconds"], "ratio_spread": spread(ratios),
            "cold_seconds_ours": cold_ours["seconds"], "cold_seconds_baseline": cold["seconds"],
            "best_D_ours": r.ga_best.f, "best_D_baseline": best,
            "evaluations_ours": r.evaluations, "evaluations_baseline": evaluations,
            "model_ms_casadi_mapped": 1e3 * t_eval["casadi"][0], "model_ms_numpy": 1e3 * t_eval["numpy"][0],
            "numpy_model_agreement": agreement,
            "notes": (f"mrea-bifold, population {NPOP}, {generations} generations, seed {seed}, the same initial "
                      f"Latin hypercube; optdesign od.genetic (no polish) against {peer}; per generation = whole "
                      f"run / {generations}. NumPy model = CasADi model to {agreement:.1e}; the model alone costs "
                      f"{1e3 * t_eval['casadi'][0]:.2f} ms mapped in CasADi and {1e3 * t_eval['numpy'][0]:.2f} ms in "
                      f"NumPy per population. Best D: {r.ga_best.f:.4f} vs {best:.4f}; evaluations "
                      f"{r.evaluations} vs {evaluations} (every member evaluated counts one). Warm: median of "
                      f"{repeats} alternated runs; cold: fresh processes after imports (optdesign's build and compile "
                      "included)" + ("; --quick: one pair of runs instead of three, so the warm ratio carries one "
                                     "sample's noise (it has differed from the full run's median by up to half)"
                                     if quick else "")),
        })
    return out


if __name__ == "__main__":
    import json

    print(json.dumps(run(quick="--quick" in sys.argv), indent=2))
