"""Probabilistic landing envelope of ``landing-3dof``: exceedance probabilities under uncertain sink
speed, mass and attitude.

Distributions (assumptions, stated in the report): sink speed v0 ~ U(1.0, 4.5) m/s (uniform so
that the conditional exceedance is resolved over the whole range; the probability per sink speed
is what a certification engineer reads, weighting by a field distribution is left to the user),
mass m ~ N(2260 kg, 5 %), pitch ~ N(0, 3 deg), roll ~ N(0, 2 deg), rotor lift 2/3 (27.473(a)).
Samples are a scrambled Sobol sequence (``od.doe.sobol``, seeded) mapped through the inverse
CDFs. Each batch of samples is evaluated at once (:func:`.lanes.responses_batch`: the per-drop
constants, first step and peaks as mapped CasADi calls, the step folded over the grid in SIMD lanes;
``workers`` > 1 shares the groups of lanes between threads). Each gear runs on the coarsest grid of :data:`STEPS`
whose peaks agree with a grid four times finer to 1e-4 (the report's step-refinement rows check
this on envelope samples): the passive gears' peaks are smooth and need 400 steps over 0.4 s,
the semi-active gears' yield-force reversals 1600.

A limit is exceeded when the peak stroke passes the gear's deflection limit or the peak load
factor passes n_limit. Probabilities carry 95 % Wilson score intervals; the sink speed at which
the exceedance passes 1 % is read where the Wilson estimate of P(exceed | v0 in a bin) first
crosses 1 %, interpolated between bin centres.
"""
from __future__ import annotations

import math
import time

import numpy as np

import optdesign as od
from problems import crosstube_model as ct

from .builders import GEARS, N_LIMIT
from .lanes import kernel, responses_batch
from .model import RESPONSES, parameter_table

DISTRIBUTIONS = {
    "v0": ("uniform", 1.0, 4.5, "m/s"),
    "m": ("normal", 2260.0, 0.05 * 2260.0, "kg"),
    "pitch": ("normal", 0.0, 3.0, "deg"),
    "roll": ("normal", 0.0, 2.0, "deg"),
}
Z95 = 1.959963984540054
#: integrator steps over 0.4 s per gear (see the module docstring)
STEPS = {"baseline": 400, "optimum": 400, "baseline-semi-active": 1600, "optimum-semi-active": 1600}


def wilson(k: int, n: int, z: float = Z95) -> tuple[float, float, float]:
    """Wilson score interval of a binomial proportion: (estimate k/n, lower, upper)."""
    if n <= 0:
        return float("nan"), float("nan"), float("nan")
    p = k / n
    den = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return p, max(0.0, centre - half), min(1.0, centre + half)


def samples(n: int, seed: int = 0) -> dict:
    """``n`` seeded Sobol samples of the uncertain quantities (name -> array)."""
    import warnings

    from scipy.stats import norm

    with warnings.catch_warnings():   # Sobol balance needs a power of 2; 10 000 points are used as asked
        warnings.filterwarnings("ignore", message=".*balance properties of Sobol.*")
        U = od.doe.sobol(len(DISTRIBUTIONS), n, seed=seed)
    out = {}
    for j, (name, (kind, a, b, _)) in enumerate(DISTRIBUTIONS.items()):
        u = np.clip(U[:, j], 1e-12, 1 - 1e-12)
        out[name] = a + (b - a) * u if kind == "uniform" else a + b * norm.ppf(u)
    return out


def evaluate(gear: str, draws: dict, batch: int = 1000, workers: int = 1, steps: int | None = None,
             duration: float = 0.4) -> dict:
    """Responses of ``gear`` (a name of :data:`GEARS`) at every draw, ``batch`` draws at a time;
    ``steps`` defaults to the gear's :data:`STEPS`. ``wall_time`` is the evaluation alone: the
    lanes' C code is compiled before (once per machine, then loaded from the cache)."""
    if gear not in GEARS:
        raise od.InputError(f"unknown gear {gear!r}; choose one of {', '.join(GEARS)}")
    steps = STEPS[gear] if steps is None else steps
    table = parameter_table()
    names = list(table)
    base = {n: v[0] for n, v in table.items()}
    base.update(GEARS[gear]["params"])
    x = np.array([GEARS[gear]["x"][k] for k in ct.VARIABLES], float)
    n = len(next(iter(draws.values())))
    P = np.tile(np.array([base[k] for k in names], float)[:, None], n)
    for name, values in draws.items():
        P[names.index(name)] = values
    out = np.empty((len(RESPONSES), n))
    kernel()
    t0 = time.perf_counter()
    for start in range(0, n, batch):
        stop = min(n, start + batch)
        out[:, start:stop] = responses_batch(np.tile(x[:, None], stop - start), P[:, start:stop], steps, duration,
                                             threads=workers)
    wall = time.perf_counter() - t0
    res = dict(zip(RESPONSES, out))
    res["stroke_limit"] = np.full(n, base["stroke_limit"])
    return {"responses": res, "wall_time": wall, "samples": n, "steps": steps}


def exceedance(resp: dict, v0, n_limit: float = N_LIMIT, bins: int = 14) -> dict:
    """Probabilities of exceeding each limit (Wilson 95 %) and the sink speed where it passes 1 %."""
    stroke = resp["stroke_max"] > resp["stroke_limit"]
    load = resp["n_peak"] > n_limit
    # a peak beyond the simulated time is a lower bound: counted as exceeding when it already does
    undetermined = int(np.sum((resp["peak_inside"] < 0.5) & ~stroke))
    flags = {"stroke": stroke, "load_factor": load, "any": stroke | load}
    out = {"undetermined": undetermined, "n": int(v0.size)}
    edges = np.linspace(v0.min(), v0.max(), bins + 1)
    centres = 0.5 * (edges[1:] + edges[:-1])
    which = np.clip(np.digitize(v0, edges) - 1, 0, bins - 1)
    for name, f in flags.items():
        p, lo, hi = wilson(int(f.sum()), f.size)
        per_bin = [wilson(int(f[which == b].sum()), int((which == b).sum())) for b in range(bins)]
        est = np.array([b[0] for b in per_bin])
        cross = None
        above = np.flatnonzero(est > 0.01)
        if above.size:
            i = above[0]
            if i == 0:
                cross = float(centres[0])
            else:
                e0, e1 = est[i - 1], est[i]
                cross = float(centres[i - 1] + (0.01 - e0) / (e1 - e0) * (centres[i] - centres[i - 1]))
        out[name] = {"p": p, "ci95": [lo, hi], "v0_at_1pct": cross,
                     "per_bin": {"v0": centres.tolist(), "p": est.tolist(), "lo": [b[1] for b in per_bin],
                                 "hi": [b[2] for b in per_bin]}}
    return out


def envelope(n: int = 10_000, seed: int = 0, gears=tuple(GEARS), batch: int = 1000, workers: int = 1) -> dict:
    """The envelope of every gear on the same ``n`` samples: exceedance and timing per gear."""
    draws = samples(n, seed)
    out = {"n": n, "seed": seed, "distributions": {k: list(v) for k, v in DISTRIBUTIONS.items()}, "gears": {}}
    for gear in gears:
        ev = evaluate(gear, draws, batch=batch, workers=workers)
        out["gears"][gear] = {"wall_time": ev["wall_time"], "steps": ev["steps"],
                              **exceedance(ev["responses"], draws["v0"]),
                              "responses": ev["responses"]}
    out["draws"] = draws
    return out
