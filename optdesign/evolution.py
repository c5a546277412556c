"""Population operators of the evolutionary drivers, on the whole population as NumPy arrays.

A population is an ``(N, nx)`` array of genes in the scaled box [0, 1]^nx. Every random draw
comes from an explicit :class:`numpy.random.Generator` (the GA seeds it from its run seed and
stores its state with every generation), so a run does not depend on Python's ``random``, on
the executor that evaluated the population or on where it was resumed.

The operators are those of Deb's NSGA-II C code, as deap implements them
(:func:`deap.tools.cxSimulatedBinaryBounded`, :func:`deap.tools.mutPolynomialBounded`,
:func:`deap.tools.selTournament`), with the same distributions of children for the same
parents (``tests/test_evolution.py`` compares them draw for draw in distribution):

* :func:`deb_ranks` and :func:`tournament`: selection under Deb's feasibility rules (Deb 2000,
  "An efficient constraint handling method for genetic algorithms", CMAME 186) as the
  lexicographic key (total scaled violation, objective), both minimised;
* :func:`sbx_pairs`: bounded simulated binary crossover (Deb & Agrawal 1995) of consecutive
  pairs, each gene crossed with probability 1/2;
* :func:`polynomial_mutation`: bounded polynomial mutation (Deb & Goyal 1996);
* :class:`HallOfFame`: the best distinct individuals ever seen.
"""
from __future__ import annotations

import numpy as np


def deb_ranks(key_v, key_f) -> np.ndarray:
    """Rank of every individual under Deb's rules (0 = best): less violation first, then the
    lower objective; exact ties keep the population order."""
    order = np.lexsort((np.asarray(key_f, float), np.asarray(key_v, float)))
    ranks = np.empty(order.size, dtype=np.intp)
    ranks[order] = np.arange(order.size)
    return ranks


def tournament(rng: np.random.Generator, ranks, k: int, size: int = 2) -> np.ndarray:
    """Indices of ``k`` tournament winners: each tournament draws ``size`` aspirants uniformly
    (with replacement, as deap's ``selTournament``) and keeps the best ranked."""
    ranks = np.asarray(ranks)
    aspirants = rng.integers(0, ranks.size, size=(k, size))
    return aspirants[np.arange(k), np.argmin(ranks[aspirants], axis=1)]


def _sbx_spread(u, beta, eta):
    """SBX spread factor beta_q for uniform draws ``u`` and the bound-limited beta of each gene."""
    e = 1.0 / (eta + 1.0)
    alpha = 2.0 - beta ** -(eta + 1.0)
    return np.where(u <= 1.0 / alpha, (u * alpha) ** e, (1.0 / (2.0 - u * alpha)) ** e)


def sbx(rng: np.random.Generator, A, B, eta: float, low: float = 0.0, up: float = 1.0):
    """Bounded SBX of parent rows ``A`` and ``B`` (same shape): the two children arrays.

    Each gene is crossed with probability 1/2 when the parents differ by more than 1e-14;
    the two children of a crossed gene are swapped with probability 1/2 (deap's
    ``cxSimulatedBinaryBounded``, Deb's C code).
    """
    A, B = np.asarray(A, float), np.asarray(B, float)
    u_cross, u_spread, u_swap = rng.random((3,) + A.shape)
    x1, x2 = np.minimum(A, B), np.maximum(A, B)
    diff = x2 - x1
    crossed = (u_cross <= 0.5) & (diff > 1e-14)
    d = np.where(crossed, diff, 1.0)  # genes not crossed: any positive spread, the value is dropped
    c1 = 0.5 * (x1 + x2 - _sbx_spread(u_spread, 1.0 + 2.0 * (x1 - low) / d, eta) * d)
    c2 = 0.5 * (x1 + x2 + _sbx_spread(u_spread, 1.0 + 2.0 * (up - x2) / d, eta) * d)
    c1, c2 = np.clip(c1, low, up), np.clip(c2, low, up)
    swap = u_swap <= 0.5
    return (np.where(crossed, np.where(swap, c2, c1), A), np.where(crossed, np.where(swap, c1, c2), B))


def sbx_pairs(rng: np.random.Generator, Z, rate: float, eta: float, low: float = 0.0, up: float = 1.0):
    """Rows (0, 1), (2, 3), ... of ``Z`` recombined by :func:`sbx` with probability ``rate`` per
    pair (an odd last row is left as it is); returns a new array."""
    Z = np.array(Z, float)
    pairs = Z.shape[0] // 2
    mate = np.flatnonzero(rng.random(pairs) < rate)
    if mate.size:
        first, second = sbx(rng, Z[2 * mate], Z[2 * mate + 1], eta, low, up)
        Z[2 * mate], Z[2 * mate + 1] = first, second
    return Z


def polynomial_mutation(rng: np.random.Generator, Z, eta: float, rate: float, low: float = 0.0,
                        up: float = 1.0) -> np.ndarray:
    """Bounded polynomial mutation of every gene with probability ``rate`` (deap's
    ``mutPolynomialBounded``); returns a new array."""
    Z = np.asarray(Z, float)
    mutate = np.nonzero(rng.random(Z.shape) <= rate)
    u = rng.random(Z.shape)[mutate]  # (drawn for every gene: the stream does not depend on the rate)
    z = Z[mutate]
    span = up - low
    e = 1.0 / (eta + 1.0)
    # both bases stay in (0, 2]: 2u + (1 - 2u) t and 2(1 - u) + 2(u - 1/2) t for t in [0, 1]
    below = (2.0 * u + (1.0 - 2.0 * u) * (1.0 - (z - low) / span) ** (eta + 1.0)) ** e - 1.0
    above = 1.0 - (2.0 * (1.0 - u) + 2.0 * (u - 0.5) * (1.0 - (up - z) / span) ** (eta + 1.0)) ** e
    out = Z.copy()
    out[mutate] = np.clip(z + np.where(u < 0.5, below, above) * span, low, up)
    return out


class HallOfFame:
    """The ``size`` best distinct individuals ever seen, best first (Deb's rules).

    Attributes ``Z`` (genes), ``key_v``, ``key_f`` and ``vmax`` (Deb keys and max violation),
    rows in rank order. Two individuals are the same when their genes are exactly equal.
    """

    def __init__(self, size: int, nx: int):
        self.size = int(size)
        self.Z = np.zeros((0, nx))
        self.key_v = self.key_f = self.vmax = np.zeros(0)

    def __len__(self) -> int:
        return self.Z.shape[0]

    def update(self, Z, key_v, key_f, vmax) -> None:
        """Merge a population into the hall of fame."""
        Z = np.vstack([self.Z, Z])
        kv, kf, vm = (np.concatenate([a, np.asarray(b, float)]) for a, b in
                      ((self.key_v, key_v), (self.key_f, key_f), (self.vmax, vmax)))
        order = np.lexsort((kf, kv))
        rows = np.ascontiguousarray(Z[order])
        # each row as one opaque value: np.unique(axis=0) does the same five times slower
        _, first = np.unique(rows.view(np.dtype((np.void, rows.itemsize * rows.shape[1]))).ravel(),
                             return_index=True)  # the best of each set of equal rows
        keep = order[np.sort(first)[:self.size]]
        self.Z, self.key_v, self.key_f, self.vmax = Z[keep], kv[keep], kf[keep], vm[keep]

    def state(self) -> dict:
        """JSON-ready contents (for a stored generation)."""
        return {"z": self.Z.tolist(), "key_v": self.key_v.tolist(), "key_f": self.key_f.tolist(),
                "vmax": self.vmax.tolist()}

    def restore(self, state: dict) -> "HallOfFame":
        nx = self.Z.shape[1]
        self.Z = np.asarray(state["z"], float).reshape(-1, nx)
        self.key_v, self.key_f, self.vmax = (np.asarray(state[k], float) for k in ("key_v", "key_f", "vmax"))
        return self


def generator_state(rng: np.random.Generator) -> dict:
    """A Generator's bit-generator state with its big integers as strings (storable in 64-bit formats)."""
    return _strings(rng.bit_generator.state)


def restore_generator(state: dict) -> np.random.Generator:
    """The Generator of a :func:`generator_state`."""
    plain = _integers(state)
    bit = getattr(np.random, plain["bit_generator"])()
    bit.state = plain
    return np.random.Generator(bit)


def _strings(value):
    if isinstance(value, dict):
        return {k: _strings(v) for k, v in value.items()}
    if isinstance(value, (int, np.integer)) and not isinstance(value, bool):
        return str(int(value))
    return value


def _integers(value):
    if isinstance(value, dict):
        return {k: _integers(v) for k, v in value.items()}
    if isinstance(value, str) and value.lstrip("-").isdigit():
        return int(value)
    return value
