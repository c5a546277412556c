"""Optimal MR current by direct collocation on the Chapter 5 SDOF model (``mrea-optimal-control``).

Model (Chapter 5, dimensional; compression x > 0): m x'' = m g (1 - L) - k x - c x' - n F_tau(I) sgn(x'),
with c = c_e,all, n = 4 MREAs and F_tau(I) the FEMM yield-force fit of Eq. (4.41) on [0, 2.6 A].
The landing is two phases of free durations: compression (x' >= 0, from x = 0, x' = v0 to the
first rest) and rebound (x' <= 0, from that rest to rest again). Knowing the sign of x' in each
phase makes the dynamics smooth, so the OCP is a plain NLP:

    min A   s.t.  |x''(t_k)| <= A at every collocation point and at the start of every interval,
                  where the current steps (epigraph form of the peak),
                  x <= S (the stroke limit), I(t) in [0, I_max],
                  the rebound ends at rest at the static equilibrium x_eq = m g (1 - L)/k
                  (the rebound condition of the Bingham rule, Eq. 5.45: no bounce past it).

Discretisation: Legendre-Gauss-Radau collocation of degree 3 on N intervals per phase, the
current piecewise constant per interval (CasADi's ``Opti`` with IPOPT).

The reference is the Bingham rule of Table 5.3 / Chapter 6: constant yield forces Bi_c c v0 and
Bi_r c v0 (currents by inverting Eq. 4.41, held in the fit's range), evaluated in closed form
(Eqs. 5.29-5.48, :func:`problems.sdof_landing.build_response`). Where its forces need no
clipping the rule is a feasible point of this OCP (full stroke, rest at the equilibrium after one
rebound, rebound accelerations below the compression peak), so the optimum cannot be worse: the
``gap`` (rule peak - optimal peak) / rule peak is >= 0 (tested). Where the rule's Bi_c is negative
(the spring alone stops the drop, v0 below about 3.3 m/s for design G) its force is clipped to the
field-off value and it misses the rebound condition; the comparison then says so.
"""
from __future__ import annotations

import functools
import math

import casadi as ca
import numpy as np

import optdesign as od
from problems import mrea_bifold as mrea
from problems import sdof_landing as sdof

from .model import GRAVITY, bingham_rule

DEGREE = 3


def radau(degree: int = DEGREE):
    """Collocation points (with 0), the derivative matrix C and the end weights D of LGR collocation."""
    tau = np.append(0, ca.collocation_points(degree, "radau"))
    C = np.zeros((degree + 1, degree + 1))
    D = np.zeros(degree + 1)
    for j in range(degree + 1):
        coeff = np.poly1d([1.0])
        for r in range(degree + 1):
            if r != j:
                coeff *= np.poly1d([1.0, -tau[r]]) / (tau[j] - tau[r])
        D[j] = coeff(1.0)
        dcoeff = np.polyder(coeff)
        for r in range(degree + 1):
            C[j, r] = dcoeff(tau[r])
    return tau, C, D


def design(name: str = "G") -> dict:
    """Table 5.1 quantities of a design (G: baseline stiffness, H: optimum)."""
    T = sdof.TABLE_5_1
    return {"k": sdof.DESIGNS[name]["k"], "m": T["m"], "c": T["c"], "S": T["S"], "L": T["L"], "n": sdof.N_DAMPERS}


def bingham_currents(v0: float, d: dict) -> dict:
    """The Bingham rule's yield forces per MREA and currents at ``v0`` (Chapter 6 inverse model)."""
    bc, br = (float(v) for v in bingham_rule()(ca.DM([v0, d["k"], d["m"], d["c"], d["S"], d["L"]])))
    i_lo, i_hi = mrea.current_range()
    f_lo, f_hi = float(mrea.yield_force_fit(i_lo)), float(mrea.yield_force_fit(i_hi))
    out = {"Bi_c": bc, "Bi_r": br}
    for key, bi in (("c", bc), ("r", br)):
        f = bi * d["c"] * v0 / d["n"]
        f_clip = min(max(f, f_lo), f_hi)
        out[f"F_{key}"] = f_clip
        out[f"I_{key}"] = float(mrea.current_for_yield_force(f_clip)) if f_clip > f_lo else 0.0
        out[f"saturated_{key}"] = f > f_hi
    return out


def bingham_response(v0: float, name: str = "G") -> dict:
    """The Bingham rule's landing in closed form: peak compression acceleration [m/s^2], stroke used [m],
    position after the rebound [m] and whether it meets the OCP's limits (stroke <= S, rest at the
    equilibrium within 1 mm)."""
    d = design(name)
    ref = bingham_currents(v0, d)
    bi_c, bi_r = ref["F_c"] * d["n"] / (d["c"] * v0), ref["F_r"] * d["n"] / (d["c"] * v0)
    r = od.solve_root(_response(), params={"k": d["k"], "v0": v0, "Bi_c": bi_c, "Bi_r": bi_r})
    wn2 = d["k"] / d["m"]
    out = {"A": r.outputs["A_peak"] * wn2 * d["S"], "stroke": r.outputs["stroke_used"],
           "x_end": r.outputs["x_end"] * d["S"], "success": r.success, **ref}
    out["feasible"] = bool(out["stroke"] <= d["S"] * (1 + 1e-6) and abs(out["x_end"]) <= 1e-3)
    return out


@functools.lru_cache(maxsize=1)
def _response() -> od.Problem:
    return sdof.build_response()


def solve(v0: float, name: str = "G", intervals: int = 40) -> dict:
    """Minimum-peak-acceleration current history at sink speed ``v0`` [m/s] for design ``name``.

    Returns the peak acceleration ``A`` [m/s^2], the stroke used, the current and state histories,
    the phase durations and IPOPT's status; the Bingham rule's currents are the start.
    """
    if not (math.isfinite(v0) and v0 > 0):
        raise od.InputError(f"sink speed must be a positive number of m/s, got {v0!r}")
    d = design(name)
    k, m, c, S, L, n = (d[q] for q in ("k", "m", "c", "S", "L", "n"))
    i_max = mrea.current_range()[1]
    ref = bingham_currents(v0, d)
    tau, C, D = radau()
    x_eq = m * GRAVITY * (1 - L) / k
    opti = ca.Opti()
    A = opti.variable()
    T = opti.variable(2)                               # phase durations
    wn = math.sqrt(k / m)
    x_top = min(S, v0 / wn)

    def guess(ph, frac):
        """A start for the states: the undamped quarter swings, down to the stroke and back."""
        th = 0.5 * math.pi * frac
        if ph == 0:
            return [x_top * math.sin(th), v0 * math.cos(th)]
        return [x_eq + (x_top - x_eq) * math.cos(th), -(x_top - x_eq) * wn * math.sin(th)]

    Xs, Is, accel = [], [], []
    start = ca.vertcat(0.0, v0)
    for ph, sign in enumerate((1.0, -1.0)):           # compression: x' > 0; rebound: x' < 0
        h = T[ph] / intervals
        I = opti.variable(intervals)
        Is.append(I)
        opti.subject_to(opti.bounded(0, I, i_max))
        xk = start
        X = [xk]
        for i in range(intervals):
            Xc = opti.variable(2, DEGREE)
            fy = n * mrea.yield_force_fit(I[i])
            # the interval's start with its own current: the force jumps between intervals (and at
            # touchdown, x = 0, x' = v0), where no Radau point is
            a_start = (m * GRAVITY * (1 - L) - k * xk[0] - c * xk[1] - sign * fy) / m
            opti.subject_to(opti.bounded(-A, a_start, A))
            pts = ca.horzcat(xk, Xc)
            xend = D[0] * xk
            for j in range(1, DEGREE + 1):
                xp = sum(C[r, j] * pts[:, r] for r in range(DEGREE + 1))
                xj, vj = Xc[0, j - 1], Xc[1, j - 1]
                a = (m * GRAVITY * (1 - L) - k * xj - c * vj - sign * fy) / m
                opti.subject_to(xp == h * ca.vertcat(vj, a))
                opti.subject_to(sign * vj >= 0)
                opti.subject_to(xj <= S)
                opti.subject_to(opti.bounded(-A, a, A))    # epigraph of the peak |x''|
                accel.append(a)
                xend += D[j] * pts[:, j]
                opti.set_initial(Xc[:, j - 1], guess(ph, (i + tau[j]) / intervals))
            xk = opti.variable(2)
            opti.set_initial(xk, guess(ph, (i + 1) / intervals))
            opti.subject_to(xk == xend)
            X.append(xk)
        opti.subject_to(xk[1] == 0)                   # each phase ends at rest
        Xs.append(X)
        start = xk
    opti.subject_to(Xs[1][-1][0] == x_eq)             # rebound condition: rest at the equilibrium
    opti.subject_to(opti.bounded(1e-3, T, 1.0))
    opti.minimize(A)
    # start: the Bingham rule's currents, the undamped quarter period per phase
    opti.set_initial(T, [0.5 * math.pi / wn, 0.5 * math.pi / wn])
    opti.set_initial(Is[0], ref["I_c"])
    opti.set_initial(Is[1], ref["I_r"])
    opti.set_initial(A, v0 * wn)
    # expand: the NLP as SX, which IPOPT evaluates faster than the MX graph Opti builds
    opti.solver("ipopt", {"print_time": False, "expand": True},
                {"print_level": 0, "sb": "yes", "max_iter": 3000, "tol": 1e-9})
    try:
        sol = opti.solve()
        stats, ok = sol.stats(), True
        val = sol.value
    except RuntimeError:
        stats, ok, val = opti.stats(), False, opti.debug.value
    xs = np.array([[float(val(xk[0])), float(val(xk[1]))] for X in Xs for xk in X])
    Tv = np.array(val(T)).ravel()
    t = np.concatenate([np.linspace(0, Tv[0], intervals + 1), Tv[0] + np.linspace(0, Tv[1], intervals + 1)])
    return {"v0": v0, "design": name, "success": ok and stats.get("success", False),
            "status": stats.get("return_status", ""), "A": float(val(A)), "stroke": float(xs[:, 0].max()),
            "T": Tv.tolist(), "t": t, "x": xs[:, 0], "v": xs[:, 1],
            "I": np.concatenate([np.array(val(Is[0])).ravel(), np.array(val(Is[1])).ravel()]),
            "bingham": ref, "intervals": intervals}


def compare(v0s, name: str = "G", intervals: int = 40) -> list[dict]:
    """Optimal control against the Bingham rule at each sink speed (same model, same limits)."""
    rows = []
    for v0 in v0s:
        opt = solve(float(v0), name, intervals)
        rule = bingham_response(float(v0), name)
        rows.append({"v0": float(v0), "optimal": opt, "bingham": rule, "gap": (rule["A"] - opt["A"]) / rule["A"]})
    return rows
