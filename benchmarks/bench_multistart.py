"""200-start multistart on crosstube-sea: optdesign (scaled SQP, exact derivatives) against SciPy
SLSQP with finite-difference gradients from the same start points.

The baseline is what a careful Python user writes: the response surfaces as NumPy functions, the
variables mapped to [0, 1] by hand, ``scipy.optimize.minimize(method="SLSQP")`` with its default
finite differences. The raw-unit version (no scaling) is reported too.
"""
from __future__ import annotations

import time

import numpy as np
from scipy.optimize import minimize

import optdesign as od
from problems import crosstube_sea as ct

LOWER = np.array([0.030, 0.002, 0.030, 0.002])
UPPER = np.array([0.044, 0.008, 0.044, 0.008])


def _slsqp_fd(starts, scaled: bool):
    span = UPPER - LOWER

    def to_x(u):
        return LOWER + span * u if scaled else u

    def f(u):
        return -ct.surfaces(*to_x(u))[0] / (900.0 if scaled else 1.0)

    limits = np.array([9.06, 0.350, 3.5])
    cons = [{"type": "ineq", "fun": lambda u, i=i: (limits[i] - ct.surfaces(*to_x(u))[i + 1]) /
             (limits[i] if scaled else 1.0)} for i in range(3)]
    bounds = list(zip(np.zeros(4), np.ones(4))) if scaled else list(zip(LOWER, UPPER))
    answers = []
    t0 = time.perf_counter()
    for x0 in starts:
        u0 = (x0 - LOWER) / span if scaled else x0
        res = minimize(f, u0, method="SLSQP", bounds=bounds, constraints=cons, options={"maxiter": 200})
        answers.append((to_x(res.x), -res.fun * (900.0 if scaled else 1.0)))
    return time.perf_counter() - t0, answers


def _converged(answers, x_best, f_best):
    ok = 0
    for x, f in answers:
        sea, mass, delta, n = ct.surfaces(*x)
        feasible = mass <= 9.06 + 1e-6 and delta <= 0.350 + 1e-6 and n <= 3.5 + 1e-6
        ok += feasible and abs(f - f_best) <= 1e-3 * abs(f_best) and np.max(np.abs(x - x_best) / (UPPER - LOWER)) < 1e-3
    return ok


def run(quick: bool = False) -> dict:
    starts_n = 50 if quick else 200
    p = ct.build()
    od.multistart(p, starts=5, seed=1, history=False)  # build and warm the solver once
    t0 = time.perf_counter()
    m = od.multistart(p, starts=starts_n, seed=0, history=False)
    t_ours = time.perf_counter() - t0
    starts = np.array([list(r.x0.values()) for r in m.runs])
    x_best, f_best = np.array(list(m.best.x.values())), m.best.f
    t_fd, ans_fd = _slsqp_fd(starts, scaled=True)
    t_raw, ans_raw = _slsqp_fd(starts, scaled=False)
    ours_rate = starts_n / t_ours
    base_rate = starts_n / t_fd
    return {
        "name": "multistart_vs_slsqp_fd",
        "ours": ours_rate, "baseline": base_rate, "ratio": ours_rate / base_rate, "unit": "starts/s",
        "target": 10.0,
        "ours_converged": m.converged_to_best / starts_n,
        "baseline_converged": _converged(ans_fd, x_best, f_best) / starts_n,
        "baseline_unscaled_converged": _converged(ans_raw, x_best, f_best) / starts_n,
        "baseline_unscaled_rate": starts_n / t_raw,
        "ms_per_start_ours": 1e3 * t_ours / starts_n, "ms_per_start_baseline": 1e3 * t_fd / starts_n,
        "notes": (f"{starts_n} LHS starts (seed 0) on crosstube-sea; optdesign = scaled sqpmethod+qpOASES with "
                  "exact Hessians, including Python-side result building and clustering; baseline = SciPy SLSQP "
                  "with finite differences on hand-scaled variables (unscaled SLSQP-FD reported as "
                  "baseline_unscaled_*)"),
    }


if __name__ == "__main__":
    import json

    print(json.dumps(run(), indent=2))
