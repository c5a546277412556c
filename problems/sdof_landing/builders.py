"""The Chapter 5 problems: optimum Bingham numbers, responses, the passive EA, the linearisation and the
non-linear gear (see the package docstring).

Every quantity of Table 5.1 is a declared parameter with the baseline gear as its default (design H is
``params={"k": 295876.0}``), so none of these builders takes an argument: one quantity, one door.
"""
from __future__ import annotations

import math

import casadi as ca

import optdesign as od

from .model import (DAMPER_QUADRATIC, GEARS, GRAVITY, N_DAMPERS, PHI, TABLE_5_1, THESIS, compression, first_rest,
                    nondimensional, passive_response, peak_on_interval, rebound, strokes)

#: the SDOF parameters of Table 5.1: default (the baseline gear), unit, label
PARAMETERS = {"k": (TABLE_5_1["k_baseline"], "N/m", "overall equivalent gear stiffness k_e,all"),
              "m": (TABLE_5_1["m"], "kg", "helicopter mass"),
              "c": (TABLE_5_1["c"], "N s/m", "overall equivalent damping c_e,all"),
              "v0": (TABLE_5_1["v0"], "m/s", "sink rate"),
              "S": (TABLE_5_1["S"], "m", "permissible EA stroke"),
              "L": (TABLE_5_1["L"], None, "rotor lift factor")}

#: one start for every sink rate and lift factor (Newton converges from it over v0 2.5-5 m/s, L 0.3-1)
BINGHAM_GUESS = {"Bi_c": 1.0, "t_c": 1.2, "Bi_r": 0.6}


def _declare_parameters(p, *names):
    """Declare the Table 5.1 parameters named (in that order) and return their symbols."""
    return tuple(p.parameter(n, PARAMETERS[n][0], unit=PARAMETERS[n][1], label=PARAMETERS[n][2]) for n in names)


def declare_bingham(p) -> dict:
    """Declare the Bingham root problem on ``p`` (parameters, unknowns, equations, outputs).

    Returns the symbols (``Bi_c``, ``t_c``, ``Bi_r``, parameters and ``nd``) so that other
    problems (the semi-active inverse model) can extend it.
    """
    kk, mm, cc, vv, SS, LL = _declare_parameters(p, "k", "m", "c", "v0", "S", "L")
    Bi_c = p.variable("Bi_c", lower=-5.0, upper=10.0, label="compression Bingham number f_yc/(c v0)")
    t_c = p.variable("t_c", lower=1e-3, upper=4.0, label="non-dimensional time of the first rest")
    Bi_r = p.variable("Bi_r", lower=-5.0, upper=30.0, label="rebound Bingham number f_yr/(c v0)")
    nd = nondimensional(kk, mm, cc, vv, SS, LL)
    x_c, v_c, a_c, coef = compression(t_c, Bi_c, nd)
    half = math.pi / nd["wd"]
    x_r, _, _, _ = rebound(half, x_c, Bi_r, nd)
    p.equation(v_c == 0, name="rest")               # Eq. (5.34)
    p.equation(x_c + 1 == 0, name="full_stroke")    # Eq. (5.36)
    p.equation(x_r == 0, name="equilibrium")        # Eq. (5.45) at t_c + π/ω̄d (5.46)
    zeta, vbar = nd["zeta"], nd["vbar"]
    peak = peak_on_interval(coef, zeta, nd["wd"], t_c, lambda t: compression(t, Bi_c, nd)[2])
    p.output("zeta", zeta)
    p.output("vbar0", vbar)
    p.output("dst_bar", nd["dst"])
    p.output("Fy_c", Bi_c * cc * vv, unit="N")                      # Eq. (5.28), all dampers
    p.output("Fy_r", Bi_r * cc * vv, unit="N")                      # Eq. (5.38)
    p.output("Fy_c_damper", Bi_c * cc * vv / N_DAMPERS, unit="N")   # per MREA (Table 6.1)
    p.output("Fy_r_damper", Bi_r * cc * vv / N_DAMPERS, unit="N")
    p.output("F_off_damper", cc * vv / N_DAMPERS, unit="N")         # field-off force per MREA at v0
    p.output("A_peak", peak)                                        # max x̄'' in compression (5.48)
    p.output("F_peak", peak / (2 * zeta * vbar))                    # Eq. (5.49)
    p.output("accel_peak", peak * nd["wn"] ** 2 * SS, unit="m/s^2")
    p.output("t_r", t_c + half)                                     # Eq. (5.46)
    return {"Bi_c": Bi_c, "t_c": t_c, "Bi_r": Bi_r, "k": kk, "m": mm, "c": cc, "v0": vv, "S": SS, "L": LL, "nd": nd}


def build_bingham() -> od.Problem:
    """Optimum Bingham numbers of the SDOF model with MREA (Eqs. 5.29-5.46, Table 5.3)."""
    p = od.Problem("bingham", description="optimum Bingham numbers: full stroke at rest, return to "
                   "equilibrium after one rebound (thesis Ch. 5, Table 5.3)")
    declare_bingham(p)
    p.metadata.update(thesis=THESIS, guess=dict(BINGHAM_GUESS))
    return p


def build_response() -> od.Problem:
    """Peaks of the MREA response for given Bingham numbers (Table 5.4): rest time as the unknown."""
    p = od.Problem("bingham-response", description="peak responses of the SDOF+MREA model for given "
                   "Bingham numbers (thesis Table 5.4)")
    kk, mm, cc, vv, SS, LL = _declare_parameters(p, "k", "m", "c", "v0", "S", "L")
    bc = p.parameter("Bi_c", 1.1168, label="compression Bingham number")
    br = p.parameter("Bi_r", 0.7146, label="rebound Bingham number")
    t_c = p.variable("t_c", lower=1e-3, upper=4.0, label="non-dimensional time of the first rest")
    nd = nondimensional(kk, mm, cc, vv, SS, LL)
    x_c, v_c, _, coef = compression(t_c, bc, nd)
    p.equation(v_c == 0, name="rest")
    half = math.pi / nd["wd"]
    x_end, _, a_end, _ = rebound(half, x_c, br, nd)
    peak = peak_on_interval(coef, nd["zeta"], nd["wd"], t_c, lambda t: compression(t, bc, nd)[2])
    # At rest the Bingham damper holds if the spring+gravity force is below the rebound yield force.
    hold = 2 * nd["zeta"] * br * nd["vbar"]
    net = x_end + nd["dst"] * (1 - LL)
    p.output("x_c", x_c)
    p.output("x_end", x_end)
    p.output("A_peak", peak)
    p.output("F_peak", peak / (2 * nd["zeta"] * nd["vbar"]))
    p.output("A_end", ca.if_else(ca.fabs(net) <= hold, 0, -net + ca.sign(net) * hold))
    p.output("stroke_used", -x_c * SS, unit="m")
    p.metadata.update(thesis=THESIS, guess={"t_c": 1.2})
    return p


def _passive_outputs(p, q, zeta, mm, SS):
    """The Table 5.2 quantities of a passive-EA problem."""
    p.output("X_ratio", -q["x_peak"] / q["x_max"])                  # X(ζ)/Xmax (Table 5.2)
    p.output("A_ratio", q["a_peak"] / q["a_max"])                   # A(ζ)/Amax (Table 5.2)
    p.output("c", 2 * zeta * mm * q["wn"], unit="N s/m")            # Eq. (5.14)
    p.output("x_peak", -q["x_peak"] * SS, unit="m")
    p.output("accel_peak", q["a_peak"] * q["wn"] ** 2 * SS, unit="m/s^2")
    p.output("accel_peak_g", q["a_peak"] * q["wn"] ** 2 * SS / GRAVITY, unit="g")
    p.output("accel_undamped", q["a_max"] * q["wn"] ** 2 * SS, unit="m/s^2")


def build_passive_ea() -> od.Problem:
    """ζ of minimum peak acceleration of the passive EA (Table 5.2 designs C and E, Figs. 5.4-5.5)."""
    p = od.Problem("passive-ea", description="passive EA damping ratio for minimum peak acceleration "
                   "(thesis Table 5.2, designs C/E)")
    kk, mm, vv, SS, LL = _declare_parameters(p, "k", "m", "v0", "S", "L")  # c = 2 zeta m wn (Eq. 5.14)
    zeta = p.variable("zeta", lower=0.02, upper=0.95, label="viscous damping ratio")
    q = passive_response(zeta, kk, mm, vv, SS, LL)
    p.minimize(q["a_peak"] / q["a_max"], name="A_norm")
    _passive_outputs(p, q, zeta, mm, SS)
    p.metadata["thesis"] = THESIS
    return p


def build_passive_ea_stroke() -> od.Problem:
    """ζ for which the passive EA uses exactly the full stroke (Table 5.2 designs D and F)."""
    p = od.Problem("passive-ea-stroke", description="passive EA damping ratio for full stroke, peak "
                   "displacement = S (thesis Table 5.2, designs D/F)")
    kk, mm, vv, SS, LL = _declare_parameters(p, "k", "m", "v0", "S", "L")  # c = 2 zeta m wn (Eq. 5.14)
    zeta = p.variable("zeta", lower=0.0, upper=0.99, label="viscous damping ratio")
    t_p = p.variable("t_p", lower=1e-3, upper=4.0, label="non-dimensional time of the peak")
    q = passive_response(zeta, kk, mm, vv, SS, LL)
    p.equation(q["vel"](t_p) == 0, name="rest")
    p.equation(q["disp"](t_p) + 1 == 0, name="full_stroke")
    _passive_outputs(p, q, zeta, mm, SS)
    p.metadata.update(thesis=THESIS, guess={"zeta": 0.4, "t_p": 1.3})
    return p


def build_stiffness_linearisation() -> od.Problem:
    """Statistical linearisation of the cubic gear (Eqs. 5.61-5.71), solved self-consistently.

    ke = 3/4 φ k [R² + 4 δst(1-L)] (Eq. 5.70) with k the linear coefficient kl of Eq. 2.18/3.30 and
    φ = 2.94, which the thesis states for both gears (Eq. 5.54; finding (b) of the report: with it both
    printed k_e follow at one sink rate), and the amplitude R = √((δst(1-L))² + (v0/ωeq)²) (Eq. 5.68
    read without its stray outer square) with ωeq² = (kl + ke)/m: R and ke depend on each other, so
    both are unknowns of a root problem.
    """
    p = od.Problem("stiffness-linearisation", description="equivalent linear stiffness of the cubic "
                   "gear by statistical linearisation (thesis Eq. 5.70)")
    phi = p.parameter("phi", PHI, label="non-linearity factor of Eq. (5.54)")
    kls = p.parameter("kl", GEARS["baseline"][2], unit="N/m", label="linear coefficient of the gear curve")
    mm = p.parameter("m", TABLE_5_1["m"], unit="kg")
    vv = p.parameter("v0", TABLE_5_1["v0"], unit="m/s")
    LL = p.parameter("L", TABLE_5_1["L"])
    ke = p.variable("ke", lower=0.0, upper=1e7, unit="N/m", label="equivalent stiffness of the non-linear terms")
    R = p.variable("R", lower=1e-4, upper=5.0, unit="m", label="amplitude of the equivalent linear response")
    keq = kls + ke
    dst = mm * GRAVITY / keq
    p.equation((ke - 0.75 * phi * kls * (R**2 + 4 * dst * (1 - LL))) / kls == 0, name="ke_570")      # (5.70)
    p.equation(R - ca.sqrt((dst * (1 - LL)) ** 2 + vv**2 * mm / keq) == 0, name="amplitude_568")    # (5.68)
    p.output("ke_all", keq, unit="N/m")                                                            # (5.71)
    p.metadata["guess"] = {"ke": 7e4, "R": 0.3}
    return p


# -- non-linear gear + quadratic damper on a CasADi integrator (beyond the thesis) -------------
def _nonlinear_parameters(p) -> dict:
    """The parameters of the non-linear model: Table 5.1, the baseline gear (Eq. 2.18), four dampers (Eq. 4.42)."""
    kc, kq, kl = GEARS["baseline"]
    return {"m": p.parameter("m", TABLE_5_1["m"], unit="kg"), "v0": p.parameter("v0", TABLE_5_1["v0"], unit="m/s"),
            "S": p.parameter("S", TABLE_5_1["S"], unit="m"), "L": p.parameter("L", TABLE_5_1["L"]),
            "c": p.parameter("c", TABLE_5_1["c"], unit="N s/m", label="c_e,all used to define Bi (Table 5.1)"),
            "kc": p.parameter("kc", kc, unit="N/m^3"), "kq": p.parameter("kq", kq, unit="N/m^2"),
            "kl": p.parameter("kl", kl, unit="N/m"), "n": p.parameter("n", N_DAMPERS, label="number of MREAs"),
            "cq": p.parameter("cq", DAMPER_QUADRATIC[0], unit="N s^2/m^2"),
            "cl": p.parameter("cl", DAMPER_QUADRATIC[1], unit="N s/m")}


def _nonlinear_guess(params: dict) -> dict:
    """Stroke durations for given Bingham numbers from a gridded simulation (Newton then polishes)."""
    T_c, x_c = first_rest(params, params["Bi_c"], 0.0, -params["v0"], +1.0)
    T_r, _ = first_rest(params, params["Bi_r"], x_c, 0.0, -1.0)
    return {"T_c": T_c, "T_r": T_r}


def build_bingham_nonlinear() -> od.Problem:
    """Bingham numbers optimal for the non-linear gear + quadratic damper (integrator root problem)."""
    p = od.Problem("bingham-nonlinear", symbolic="MX", description="optimum Bingham numbers for the "
                   "non-linear gear (Eq. 2.18) with quadratic dampers (Eq. 4.42), by root-finding on a "
                   "CasADi integrator (beyond the thesis)")
    P = _nonlinear_parameters(p)
    Bi_c = p.variable("Bi_c", lower=-5.0, upper=10.0)
    T_c = p.variable("T_c", lower=0.01, upper=1.0, unit="s", label="duration of the compression stroke")
    Bi_r = p.variable("Bi_r", lower=-5.0, upper=30.0)
    T_r = p.variable("T_r", lower=0.01, upper=1.0, unit="s", label="duration of the rebound stroke")
    end_c, end_r = strokes(P, Bi_c, T_c, Bi_r, T_r)
    p.equation(end_c[1] / P["v0"] == 0, name="rest")
    p.equation(end_c[0] / P["S"] + 1 == 0, name="full_stroke")
    p.equation(end_r[1] / P["v0"] == 0, name="rebound_rest")
    p.equation(end_r[0] / P["S"] == 0, name="equilibrium")
    p.output("Fy_c_damper", Bi_c * P["c"] * P["v0"] / P["n"], unit="N")
    p.output("Fy_r_damper", Bi_r * P["c"] * P["v0"] / P["n"], unit="N")
    p.metadata["guess"] = {"Bi_c": 1.0, "T_c": 0.1, "Bi_r": 0.7, "T_r": 0.25}
    return p


def build_nonlinear_response() -> od.Problem:
    """Response of the non-linear model for given Bingham numbers: stroke durations as unknowns."""
    p = od.Problem("nonlinear-response", symbolic="MX", description="non-linear gear + quadratic damper "
                   "response to given Bingham numbers (ends of the two strokes)")
    P = _nonlinear_parameters(p)
    bc = p.parameter("Bi_c", 1.1168)
    br = p.parameter("Bi_r", 0.7146)
    T_c = p.variable("T_c", lower=0.01, upper=1.0, unit="s")
    T_r = p.variable("T_r", lower=0.01, upper=1.0, unit="s")
    end_c, end_r = strokes(P, bc, T_c, br, T_r)
    p.equation(end_c[1] / P["v0"] == 0, name="rest")
    p.equation(end_r[1] / P["v0"] == 0, name="rebound_rest")
    p.output("x_c", end_c[0], unit="m")
    p.output("x_end", end_r[0], unit="m")
    p.metadata["guess"] = _nonlinear_guess
    return p

