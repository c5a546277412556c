"""Pareto fronts on Binh-Korn: od.pareto (NSGA-II, epsilon SQP, hybrid) against pymoo's NSGA-II.

Same budget for both NSGA-IIs: a population of ``points`` for ``generations`` generations after the
initial one (pymoo's ``n_gen`` counts the initial population, so it gets ``generations + 1``);
pymoo evaluates the vectorised NumPy problem, optdesign the compiled CasADi problem in one mapped
call. The quality measure is the hypervolume (reference (140, 50)) as a fraction of the true
front's, which is integrated analytically. ``ours``/``baseline`` are those fractions for the
NSGA-IIs; the times, the evaluations and the epsilon and hybrid methods are reported beside them.
"""
from __future__ import annotations

import time

import numpy as np

import optdesign as od
from optdesign.results import hypervolume_min
from problems import binh_korn

REF = binh_korn.REF
bnh = binh_korn.build
true_hypervolume = binh_korn.true_hypervolume


def _pymoo(points: int, generations: int, seed: int):
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.problem import Problem
    from pymoo.optimize import minimize

    class BNH(Problem):
        def __init__(self):
            super().__init__(n_var=2, n_obj=2, n_ieq_constr=2, xl=np.array([0.0, 0.0]), xu=np.array([5.0, 3.0]))

        def _evaluate(self, X, out, *args, **kwargs):
            x, y = X[:, 0], X[:, 1]
            out["F"] = np.c_[4 * x**2 + 4 * y**2, (x - 5) ** 2 + (y - 5) ** 2]
            out["G"] = np.c_[(x - 5) ** 2 + y**2 - 25, 7.7 - (x - 8) ** 2 - (y + 3) ** 2]

    t0 = time.perf_counter()
    res = minimize(BNH(), NSGA2(pop_size=points), ("n_gen", generations + 1), seed=seed, verbose=False)
    wall = time.perf_counter() - t0
    F = np.atleast_2d(res.F) if res.F is not None else np.zeros((0, 2))
    return wall, F, int(res.algorithm.evaluator.n_eval)


def run(quick: bool = False) -> dict:
    points, generations = (50, 50) if quick else (100, 100)
    seeds = [0, 1, 2] if quick else [0, 1, 2, 3, 4]
    p = bnh()
    true = true_hypervolume()
    od.pareto(p, method="nsga2", points=points, generations=2, seed=99)   # compile and warm once
    _pymoo(points, 2, 99)                                                  # and warm pymoo the same way
    ours_t, ours_hv, base_t, base_hv, base_n = [], [], [], [], []
    for s in seeds:
        t0 = time.perf_counter()
        fr = od.pareto(p, method="nsga2", points=points, generations=generations, seed=s)
        ours_t.append(time.perf_counter() - t0)
        ours_hv.append(fr.hypervolume(REF) / true)
        wall, F, n_eval = _pymoo(points, generations, s)
        base_t.append(wall)
        base_hv.append(hypervolume_min(F, REF) / true)
        base_n.append(n_eval)
    t0 = time.perf_counter()
    eps = od.pareto(p, method="epsilon", points=points)
    eps_t = time.perf_counter() - t0
    t0 = time.perf_counter()
    hyb = od.pareto(p, method="hybrid", points=points, generations=generations // 2, seed=0)
    hyb_t = time.perf_counter() - t0
    ours, base = float(np.mean(ours_hv)), float(np.mean(base_hv))
    return {
        "name": "pareto_nsga2_vs_pymoo",
        "ours": ours, "baseline": base, "ratio": ours / base, "unit": "hypervolume / true front's",
        "ours_seconds": float(np.mean(ours_t)), "baseline_seconds": float(np.mean(base_t)),
        "time_ratio": float(np.mean(base_t) / np.mean(ours_t)),
        "ours_evaluations": fr.nfev, "baseline_evaluations": int(np.mean(base_n)),
        "ours_hv_per_seed": ours_hv, "baseline_hv_per_seed": base_hv,
        "epsilon": {"hv_fraction": eps.hypervolume(REF) / true, "seconds": eps_t, "points": len(eps),
                    "evaluations": eps.nfev},
        "hybrid": {"hv_fraction": hyb.hypervolume(REF) / true, "seconds": hyb_t, "points": len(hyb),
                   "evaluations": hyb.nfev, "generations": generations // 2},
        "notes": (f"Binh-Korn, population {points}, {generations} generations, seeds {seeds}; hypervolume to "
                  f"(140, 50) as a fraction of the analytic true front ({true:.2f}); time_ratio = pymoo "
                  "seconds / optdesign seconds; epsilon = anchors + warm-started SQP sweep with the same "
                  "number of points; hybrid = NSGA-II for half the generations, then an SQP refinement of "
                  "every point; both NSGA-IIs warmed up by a 2-generation run; the epsilon and hybrid "
                  "evaluation counts are objective/constraint evaluations (nfev), without derivative calls"),
    }


if __name__ == "__main__":
    import json

    print(json.dumps(run(), indent=2))
