"""Benchmark: a 100 x 100 ``bingham`` sweep over (v0, L) against a Python loop of scipy's fsolve.

The baseline is what a user would write without optdesign: the same three equations (rest, full
stroke, return to equilibrium; thesis Eqs. 5.29-5.46) as NumPy functions, solved point by point
with ``scipy.optimize.fsolve`` from the same constant guess. ``ours`` is ``od.sweep`` (one mapped
CasADi Newton call for all points, residual check, retries) without the sensitivity columns, which
fsolve does not give; the time with sensitivities is reported in the notes. Both sides take the best
of a few repeats (the machines are shared).

Run: ``python3 benchmarks/bench_sweep.py [--quick]``.
"""
from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path

import numpy as np
from scipy.optimize import fsolve

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import optdesign as od  # noqa: E402
from problems import sdof_landing as sdof  # noqa: E402

G = 9.81


def _residuals(u, k, m, c, v0, S, L):
    """The bingham equations in NumPy (what a user would hand to fsolve)."""
    Bi_c, t_c, Bi_r = u
    wn = math.sqrt(k / m)
    z = c / (2 * m * wn)
    vb, ds, wd = v0 / (wn * S), m * G / (k * S), math.sqrt(1 - z * z)

    def resp(t, x0, v0_, xe):
        B = x0 - xe
        A = (v0_ + z * B) / wd
        e, s, co = math.exp(-z * t), math.sin(wd * t), math.cos(wd * t)
        return e * (A * s + B * co) + xe, e * ((wd * A - z * B) * co - (wd * B + z * A) * s)

    xc, vc = resp(t_c, 0.0, -vb, 2 * z * Bi_c * vb - ds * (1 - L))
    xr, _ = resp(math.pi / wd, xc, 0.0, -2 * z * Bi_r * vb - ds * (1 - L))
    return [vc, xc + 1, xr]


def _fsolve_grid(v0s, Ls, guess, d):
    X = np.empty((len(v0s) * len(Ls), 3))
    ok = np.zeros(len(X), bool)
    i = 0
    for v0 in v0s:
        for L in Ls:
            x, info, ier, _ = fsolve(_residuals, guess, args=(d["k"], d["m"], d["c"], v0, d["S"], L),
                                     full_output=True, xtol=1e-12)
            X[i], ok[i] = x, ier == 1
            i += 1
    return X, ok


def cold(n: int, side: str) -> dict:
    """One sweep of the n x n grid in this (fresh) process: optdesign's build, compile and the
    batched Newton Function included (imports excluded, as for fsolve)."""
    v0s, Ls = np.linspace(3.0, 4.5, n), np.linspace(0.5, 1.0, n)
    t0 = time.perf_counter()
    problem = sdof.build_bingham()
    if side == "ours":
        od.sweep(problem, {"v0": v0s, "L": Ls}, sensitivities=False)
    else:
        _fsolve_grid(v0s, Ls, [sdof.BINGHAM_GUESS[k] for k in ("Bi_c", "t_c", "Bi_r")], problem.defaults())
    return {"seconds": time.perf_counter() - t0}


def run(quick: bool = False) -> dict:
    """Time both on the same grid; returns {"ours", "baseline", "ratio", "unit", "notes"}."""
    from benchmarks.common import fresh

    n = 100  # --quick: the same grid (the batched solve's fixed cost weighs on a small one)
    v0s, Ls = np.linspace(3.0, 4.5, n), np.linspace(0.5, 1.0, n)
    problem = sdof.build_bingham()
    guess = [sdof.BINGHAM_GUESS[k] for k in ("Bi_c", "t_c", "Bi_r")]
    od.sweep(problem, {"v0": v0s[:3], "L": Ls[:3]})  # compile and build the solver objects once
    od.sweep(problem, {"v0": v0s, "L": Ls}, sensitivities=False)  # build the n*n map once (cached)
    # best of a few repeats on both sides: the 2-core machines are shared
    ours = ours_sens = math.inf
    for _ in range(1 if quick else 3):
        t0 = time.perf_counter()
        res = od.sweep(problem, {"v0": v0s, "L": Ls}, sensitivities=False)
        ours = min(ours, time.perf_counter() - t0)
        t0 = time.perf_counter()
        res_s = od.sweep(problem, {"v0": v0s, "L": Ls})
        ours_sens = min(ours_sens, time.perf_counter() - t0)
    d = problem.defaults()
    baseline = math.inf
    for _ in range(1 if quick else 2):
        t0 = time.perf_counter()
        X, ok = _fsolve_grid(v0s, Ls, guess, d)
        baseline = min(baseline, time.perf_counter() - t0)
    cold_ours, cold_base = fresh("benchmarks.bench_sweep", "cold", n, "ours"), fresh("benchmarks.bench_sweep", "cold", n,
                                                                                      "fsolve")
    ours_x = np.column_stack([res.column(k) for k in ("Bi_c", "t_c", "Bi_r")])
    both = ok & res.point_success
    agree = float(np.max(np.abs(ours_x[both] - X[both]))) if both.any() else float("nan")
    notes = (f"{n}x{n} grid v0 3-4.5 m/s x L 0.5-1; optdesign {int(res.point_success.sum())}/{n * n} solved "
             f"(batched newton {1e3 * res.timings.get('newton', 0):.0f} ms), fsolve {int(ok.sum())}/{n * n}; "
             f"max |difference| of the roots {agree:.2e}; with the 18 sensitivity columns optdesign takes "
             f"{ours_sens:.3f} s ({baseline / ours_sens:.1f}x)")
    notes += "; cold: each side in a fresh process after its imports (optdesign's build and compile included)"
    return {"name": "sweep_vs_python_loop", "ours": ours, "baseline": baseline, "ratio": baseline / ours, "unit": "s",
            "ratio_cold": cold_base["seconds"] / cold_ours["seconds"], "target": 10.0, "notes": notes,
            "agreement": agree, "solved_ours": int(res.point_success.sum()), "solved_baseline": int(ok.sum()),
            "ours_with_sensitivities": ours_sens, "points": n * n, "sensitivity_points": int(res_s.point_success.sum())}


if __name__ == "__main__":
    out = run(quick="--quick" in sys.argv)
    print(json.dumps(out, indent=2))
