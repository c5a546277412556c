"""Seeded start points in the unit cube, mapped to a problem's bounds."""
from __future__ import annotations

import numpy as np

from .errors import InputError

SAMPLERS = ("lhs", "sobol", "uniform")


def unit_sample(n: int, d: int, sampler: str = "lhs", seed=0) -> np.ndarray:
    """``n`` points in [0, 1]^d from a seeded Latin hypercube, scrambled Sobol or uniform sampler."""
    if int(n) != n or n < 1:
        raise InputError(f"number of points must be a positive integer, got {n!r}")
    n = int(n)
    rng = np.random.default_rng(seed)
    if sampler == "lhs":
        return latin_hypercube(n, d, rng)
    if sampler == "sobol":
        from scipy.stats import qmc  # imported here: scipy.stats takes ~1 s (a cold run would pay it)

        return qmc.Sobol(d=d, scramble=True, seed=rng).random(n)
    if sampler == "uniform":
        return rng.random((n, d))
    raise InputError(f"unknown sampler {sampler!r}; choose one of {', '.join(SAMPLERS)} or pass a list of points")


def latin_hypercube(n: int, d: int, rng: np.random.Generator) -> np.ndarray:
    """A random Latin hypercube of ``n`` points in [0, 1)^d (McKay, Beckman and Conover 1979): one
    point in each of the ``n`` slices of every axis, uniformly placed inside its cell.

    The same points, bit for bit, as ``scipy.stats.qmc.LatinHypercube(d, seed=rng).random(n)`` (which
    draws from a child of ``rng``'s seed sequence), without importing scipy.stats.
    """
    child = np.random.default_rng(rng.bit_generator.seed_seq.spawn(1)[0])
    inside = child.uniform(size=(n, d))
    cells = np.tile(np.arange(1, n + 1), (d, 1))
    for row in cells:
        child.shuffle(row)
    return (cells.T - inside) / n


def sample_box(lower, upper, n: int, sampler: str = "lhs", seed=0, reference=None, span=None) -> np.ndarray:
    """Points inside [lower, upper]; an unbounded side uses reference +- span."""
    lower, upper = np.asarray(lower, float), np.asarray(upper, float)
    lo, hi = lower.copy(), upper.copy()
    ref = np.zeros_like(lo) if reference is None else np.asarray(reference, float)
    sp = np.ones_like(lo) if span is None else np.asarray(span, float)
    lo = np.where(np.isfinite(lo), lo, np.where(np.isfinite(hi), hi - 2 * sp, ref - sp))
    hi = np.where(np.isfinite(hi), hi, lo + 2 * sp)
    u = unit_sample(n, lo.size, sampler, seed)
    return lo + (hi - lo) * u


# -- per-unit randomness ---------------------------------------------------------------------
def unit_seed(seed: int, index: int) -> np.random.SeedSequence:
    """The seed sequence of unit ``index`` of a study seeded with ``seed``.

    It depends only on (seed, index), so a unit draws the same numbers whichever executor runs
    it, in whatever order, and whether or not the study was interrupted and resumed.
    """
    if seed is None or int(seed) != seed or seed < 0 or index < 0:
        raise InputError(f"unit seeds need a non-negative integer study seed and index, got seed={seed!r}, "
                         f"index={index!r}")
    return np.random.SeedSequence([int(seed), int(index)])


def unit_rng(seed: int, index: int) -> np.random.Generator:
    """A numpy Generator for unit ``index`` of a study seeded with ``seed`` (see :func:`unit_seed`)."""
    return np.random.default_rng(unit_seed(seed, index))
