"""The bi-fold MREA design problem (thesis Section 4.8, ``problems/mrea_bifold``) as NumPy array code.

What a pymoo or deap user writes to evaluate a whole population in one call: the same equations
as :mod:`problems.mrea_bifold.model` (Eqs. 4.11-4.38, the reconstructed geometry, the smoothed
48 kPa yield-stress cap), with NumPy instead of CasADi. :func:`check` verifies that both give the
same objective and constraints to 1e-12 (relative) on random designs (the default "valve" reading
of the areas).
"""
from __future__ import annotations

import math

import numpy as np

from problems.mrea_bifold import model as m

# the Section 4.8 limits at their defaults (problems.mrea_bifold.builders.build)
F_OFF_MIN, F_OFF_MAX, F_TAU_MIN = 15.0e3, 15.25e3, 14.0e3
B_MAX, RE_MAX, DIN_MAX, VB_MAX = m.B_SAT_FLUID, 1600.0, 0.095, 3.7e-4
LOWER = np.array([0.5e-3, 3.5e-3, 8.0e-3, 5.0e-3, 1.02, 1.43])
UPPER = np.array([2.0e-3, 8.0e-3, 35.0e-3, 20.0e-3, 1.07, 1.45])
VP, CURRENT, CROSSINGS, ROUGHNESS = 5.0, 3.0, 4.0, 0.0


def evaluate(X):
    """D and the constraint values g (N, 7) -- F_off, F_off, F_tau, B, Re, Din, Vb -- at designs X (N, 6)."""
    d, w, l, lc, gamma, beta = (X[:, k] for k in range(6))
    c = gamma * m.B_SAT_FLUID / m.B_SAT_STEEL
    # the "valve" reading of Eq. (4.35): pi/4 Di^2 = c pi Db l, a cubic in Di solved by 12 Newton steps
    # from the right of its positive root, as the CasADi model does
    Di = 4 * c * l + 2 * w
    for _ in range(12):
        f = Di**3 + (w - 4 * c * l) * Di**2 - 8 * c * l * w * Di - 4 * c * l * d * (2 * w - d)
        Di = Di - f / (3 * Di**2 + 2 * (w - 4 * c * l) * Di - 8 * c * l * w)
    Dp = Di / beta
    Do = Di + 2 * w
    Din = np.sqrt(Do**2 + Di**2 - m.DR**2)
    A1 = math.pi / 4 * (Di**2 - m.DR**2)
    l3 = 4 * A1 / (math.pi * (Din + Do + Di + m.DR))
    H = l3 + lc + l
    Ds = Din + 2 * m.SHELL_WALL
    Db1, Db2 = Di + d, Di + 2 * w - d
    Db = 2 * Db1 * Db2 / (Db1 + Db2)
    A_tau = math.pi * Db * l
    Vb = math.pi / 4 * Ds**2 * H
    N = w * lc / (math.pi / 4 * m.D_WIRE**2)
    # magnetic circuit, Eqs. (4.32)-(4.33)
    mus, mut = m.MU0 * m.MU_STEEL, m.MU0 * m.MU_FLUID
    l12 = 0.5 * (l + l3) + lc
    links = [(l12, A1), (l12, math.pi / 4 * (Din**2 - Do**2)),
             ((Din + Do - Di - m.DR) / 4, math.pi * (Din + Do + Di + m.DR) * l3 / 4),
             ((Di - m.DR) / 4, math.pi * (3 * Di + m.DR) * l / 4), (w - 2 * d, math.pi * (Di + w) * l),
             ((Din - Do) / 4, math.pi * (Din + 3 * Do) * l / 4)]
    Rt = sum(lj / (mus * Aj) for lj, Aj in links)
    B = N * CURRENT / (CROSSINGS * d / mut + A_tau * Rt)
    # yield stress, Eq. (4.34), with the smoothed cap
    tau = 1e3 * (52.962 * B**4 - 176.51 * B**3 + 158.79 * B**2 + 13.708 * B + 0.1442)
    s = m.CAP_SMOOTHING
    tau_y = 0.5 * (tau + m.TAU_MAX - np.sqrt((tau - m.TAU_MAX) ** 2 + s**2))
    # damper, Eqs. (4.11)-(4.27)
    Ap = math.pi / 4 * (Dp**2 - m.DR**2)
    Ad = math.pi * Db * d
    Vd = Ap * VP / Ad
    Dh, L = 2 * d, 4 * l
    Re = m.RHO * Dh * Vd / m.ETA
    Rf = np.maximum(Re, 1e-12)
    rough = (ROUGHNESS / 3.7) ** 1.11 * Dh ** -1.11

    def haaland(re):
        return 1.0 / (1.8 * np.log10(rough + 6.9 / re)) ** 2

    alpha = (Rf - 2000.0) / 2000.0
    transition = (1 - alpha) * 96.0 / 2000.0 + alpha * haaland(4000.0)
    f = np.where(Rf <= 2000.0, 96.0 / Rf, np.where(Rf <= 4000.0, transition, haaland(Rf)))
    dp_eta = f * m.RHO * L * Vd**2 / (2 * Dh)
    dp_ml = m.RHO * m.K_MINOR * Vd**2
    F_off = (dp_eta + dp_ml) * Ap
    F_tau = 4 * L * tau_y / Dh * Ap
    D = (F_off + F_tau) / F_off
    return D, np.column_stack([F_off, F_off, F_tau, B, Re, Din, Vb])


#: g_i as (value, lower, upper) limits, in the order of the constraints of problems.mrea_bifold.build
LIMITS = [(F_OFF_MIN, np.inf), (-np.inf, F_OFF_MAX), (F_TAU_MIN, np.inf), (-np.inf, B_MAX), (-np.inf, RE_MAX),
          (-np.inf, DIN_MAX), (-np.inf, VB_MAX)]


def scaled_violations(g, gscale):
    """pymoo's inequality constraints G <= 0: each limit's violation divided by its scale (the
    compiled problem's gscale), so that pymoo's total violation is optdesign's Deb key."""
    lo = np.array([a for a, _ in LIMITS])
    hi = np.array([b for _, b in LIMITS])
    return np.maximum(lo - g, g - hi) / gscale


def check(cp, n: int = 2000, seed: int = 0) -> float:
    """Largest relative difference between this code and the compiled CasADi problem (objective and
    constraints) on ``n`` random designs; raises if it exceeds 1e-12."""
    X = LOWER + (UPPER - LOWER) * np.random.default_rng(seed).random((n, 6))
    D, g = evaluate(X)
    ref = cp.evaluate_batch(X)
    err = max(float(np.max(np.abs(D - ref["f"][:, 0]) / np.abs(ref["f"][:, 0]))),
              float(np.max(np.abs(g - ref["g"]) / np.maximum(np.abs(ref["g"]), 1e-300))))
    if not err <= 1e-12:
        raise AssertionError(f"the NumPy MREA model differs from the CasADi one by {err:.3g} (relative)")
    bounds = np.allclose(LOWER, cp.lower) and np.allclose(UPPER, cp.upper)
    if not bounds or not np.allclose([a for a, _ in LIMITS], cp.lbg) or not np.allclose([b for _, b in LIMITS], cp.ubg):
        raise AssertionError("the NumPy MREA problem's bounds or limits differ from the compiled problem's")
    return err
