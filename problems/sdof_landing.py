"""SDOF helicopter landing models and optimum Bingham numbers (thesis Chapter 5).

Non-dimensional SDOF model (Sections 5.3.1-5.3.3), time t̄ = ωn t, displacement x̄ = x/S
(negative = compression), v̄0 = v0/(ωn S), δ̄st = m g/(k S), c = 2 ζ m ωn (Eq. 5.14), and the
yield-force term f_y/(kS) = 2 ζ Bi v̄0 (Eqs. 5.28/5.38; ζ is lost in the extracted text, DIGEST
Ch. 5). Every stroke is a damped free response towards a shifted equilibrium:

    x̄'' + 2ζ x̄' + x̄ = x̄_eq,   x̄_eq = 2ζ Bi_c v̄0 - δ̄st(1-L)  (compression, Eq. 5.29)
                                x̄_eq = -2ζ Bi_r v̄0 - δ̄st(1-L) (rebound, Eq. 5.39)

with ζ = 0 for the undamped gear (Eqs. 5.7-5.12) and Bi = 0 for the passive EA (5.19-5.23).
:func:`free_response` writes the displacement, velocity and acceleration in closed form
(Eqs. 5.29-5.33, 5.39-5.44); the thesis' printed "(2 - ω̄d²)" is "(ζ² - ω̄d²)".

Optimum Bingham numbers (DIGEST Ch. 5): Bi_c is the root of x̄(t̄c) = -1 where t̄c is the first
rest (x̄'(t̄c) = 0, Eq. 5.34-5.36); starting at rest at t̄c, Bi_r is the root of
x̄(t̄c + π/ω̄d) = 0 (Eqs. 5.45/5.46). The thesis iterates these by fixed point; here they are one
Newton solve of three equations in (Bi_c, t_c, Bi_r), and a sweep of it draws the Bi°-L charts.

Problems registered: ``bingham`` (root), ``bingham-response`` (given Bi, the peaks: Table 5.4),
``passive-ea`` (ζ of minimum peak acceleration, optimisation), ``passive-ea-stroke`` (ζ of full
stroke, root), ``stiffness-linearisation`` (Eq. 5.70, root), and the non-linear gear model
``bingham-nonlinear`` / ``nonlinear-response`` (MX problems on a CasADi integrator).
"""
from __future__ import annotations

import math
from pathlib import Path

import casadi as ca
import numpy as np

import optdesign as od

GRAVITY = 9.81
N_DAMPERS = 4  # four MREAs share the load (Section 5.6: c_e,all is the sum of four dampers)

#: Table 5.1 (designs A, C, E, G: baseline gear; B, D, F, H: optimum gear)
TABLE_5_1 = {"k_baseline": 389085.0, "k_optimum": 295876.0, "m": 2243.0, "v0": 4.5, "S": 0.200,
             "c": 9172.0, "L": 1.0}
DESIGNS = {"G": {"k": 389085.0}, "H": {"k": 295876.0}}

THESIS = {
    "table_5_3": {"G": (1.1168, 0.7146), "H": (1.3533, 0.5185)},
    # Fig. 5.8 (design G) linear fits Bi_c = a L + b
    "fig_5_8": {3.5: (-0.6856, 0.8989), 4.0: (-0.5998, 1.2839), 4.5: (-0.533, 1.6498)},
    # Table 5.4: peak displacement (compression), rebound end, peak acceleration (compression)
    "table_5_4": {"G": {"x_c": (-1.17, -1.0), "x_end": (0.406, 0.0), "A": (1.54, 1.68)},
                  "H": {"x_c": (-1.22, -1.0), "x_end": (0.41, 0.0), "A": (1.81, 2.09)}},
    # Section 5.7.4 text: 1.25x case
    "overestimated": {"x_c": -0.93, "x_end": -0.195},
    # Table 5.2: zeta, X/Xmax, A/Amax for designs C, D, E, F
    "table_5_2": {"C": (0.260, 0.700, 0.810), "D": (0.430, 0.600, 0.900),
                  "E": (0.290, 0.680, 0.810), "F": (0.570, 0.510, 1.140)},
    "c_full_stroke": {"D": 25220.0, "F": 29540.0},        # N s/m, Section 5.7.2
    "accel_undamped": {"A": 59.23, "B": 51.7},             # m/s^2, Section 5.7.1
    "accel_g": {"C": 4.9, "E": 4.3, "D": 5.4, "F": 6.0},   # g, Section 5.7.1
    "ke": {"baseline": 70469.0, "optimum": 66499.0},       # N/m, Section 5.6 (Eq. 5.70)
    "ce": {"rms": 303.0, "energy": 375.0},                 # N s/m per MREA, Eqs. (5.80)/(5.86)
}

#: non-linear gear curves, F = kc δ³ - kq δ² + kl δ (Eqs. 2.18 and 3.30; δ > 0 compresses)
GEARS = {"baseline": (934372.0, 935237.0, 318616.0), "optimum": (691093.0, 663521.0, 229377.0)}
#: field-off damper force per MREA, F = cq V|V| + cl V (Eq. 4.42: 0.2165 V² + 1.9179 V kN)
DAMPER_QUADRATIC = (216.5, 1917.9)


# -- closed-form responses ----------------------------------------------------------------------
def nondimensional(k, m, c, v0, S, L):
    """ωn, ζ, v̄0, δ̄st, ω̄d (Eqs. 5.6, 5.8, 5.14, 5.20)."""
    wn = ca.sqrt(k / m)
    zeta = c / (2 * m * wn)
    return {"wn": wn, "zeta": zeta, "vbar": v0 / (wn * S), "dst": m * GRAVITY / (k * S),
            "wd": ca.sqrt(1 - zeta**2), "L": L}


def free_response(t, zeta, wd, x0, v0, xeq):
    """x̄, x̄', x̄'' of x̄'' + 2ζx̄' + x̄ = xeq from (x0, v0) at t = 0 (Eqs. 5.19-5.23, 5.29-5.33).

    Written as x̄ = e^{-ζt}(A sin ω̄d t + B cos ω̄d t) + xeq; the acceleration coefficients are
    ``(P, Q)`` so that x̄'' = e^{-ζt}(P sin + Q cos) (Eq. 5.31 with ζ restored).
    """
    B = x0 - xeq
    A = (v0 + zeta * B) / wd
    e, s, c = ca.exp(-zeta * t), ca.sin(wd * t), ca.cos(wd * t)
    x = e * (A * s + B * c) + xeq
    v = e * ((wd * A - zeta * B) * c - (wd * B + zeta * A) * s)
    P = (zeta**2 - wd**2) * A + 2 * zeta * wd * B
    Q = (zeta**2 - wd**2) * B - 2 * zeta * wd * A
    a = e * (P * s + Q * c)
    return x, v, a, (A, B, P, Q)


def undamped(t, nd):
    """Undamped gear (Eqs. 5.7-5.12): x̄ = C1n sin t̄ + C2n cos t̄ - δ̄st(1-L), C1n = -v̄0, C2n = δ̄st(1-L)."""
    c1, c2 = -nd["vbar"], nd["dst"] * (1 - nd["L"])
    x = c1 * ca.sin(t) + c2 * ca.cos(t) - c2
    v = c1 * ca.cos(t) - c2 * ca.sin(t)            # (5.9)
    a = -(c1 * ca.sin(t) + c2 * ca.cos(t))          # (5.10)
    return x, v, a


def first_stationary_time(P, Q, zeta, wd):
    """First t > 0 where d/dt[e^{-ζt}(P sin ω̄d t + Q cos ω̄d t)] = 0 (like Eq. 5.35, any quadrant)."""
    dP = -zeta * P - wd * Q   # derivative coefficients: e^{-ζt}(dP sin + dQ cos)
    dQ = wd * P - zeta * Q
    alpha = ca.atan2(-dQ, dP)  # dP sin θ + dQ cos θ = 0  <=>  θ = alpha + nπ
    theta = alpha - math.pi * ca.floor(alpha / math.pi)
    theta = ca.if_else(theta < 1e-12, theta + math.pi, theta)
    return theta / wd


def compression(t, Bi_c, nd):
    """Compression stroke from touchdown (Eqs. 5.29-5.33): x̄(0) = 0, x̄'(0) = -v̄0."""
    xeq = 2 * nd["zeta"] * Bi_c * nd["vbar"] - nd["dst"] * (1 - nd["L"])
    return free_response(t, nd["zeta"], nd["wd"], 0, -nd["vbar"], xeq)


def rebound(tau, x_c, Bi_r, nd):
    """Rebound stroke, ``tau`` after the rest at x̄ = x_c (Eqs. 5.39-5.44)."""
    xeq = -2 * nd["zeta"] * Bi_r * nd["vbar"] - nd["dst"] * (1 - nd["L"])
    return free_response(tau, nd["zeta"], nd["wd"], x_c, 0, xeq)


def peak_on_interval(coef, zeta, wd, t_end, value):
    """max over [0, t_end] of e^{-ζt}(P sin + Q cos) given ``value(t)`` (at most one interior extremum)."""
    _, _, P, Q = coef
    ts = first_stationary_time(P, Q, zeta, wd)
    interior = ca.if_else(ts < t_end, value(ts), -1e300)
    return ca.fmax(ca.fmax(value(0), value(t_end)), interior)


# -- problems ------------------------------------------------------------------------------------
_PARAMETERS = {"k": ("N/m", "overall equivalent gear stiffness k_e,all"), "m": ("kg", "helicopter mass"),
               "c": ("N s/m", "overall equivalent damping c_e,all"), "v0": ("m/s", "sink rate"),
               "S": ("m", "permissible EA stroke"), "L": (None, "rotor lift factor")}


def _declare_parameters(p, **values):
    """Declare the Table 5.1 parameters given (in the order given) and return their symbols."""
    return tuple(p.parameter(name, value, unit=_PARAMETERS[name][0], label=_PARAMETERS[name][1])
                 for name, value in values.items())


#: one start for every sink rate and lift factor (Newton converges from it over v0 2.5-5 m/s, L 0.3-1)
BINGHAM_GUESS = {"Bi_c": 1.0, "t_c": 1.2, "Bi_r": 0.6}


def declare_bingham(p, k, m, c, v0, S, L) -> dict:
    """Declare the Bingham root problem on ``p`` (parameters, unknowns, equations, outputs).

    Returns the symbols (``Bi_c``, ``t_c``, ``Bi_r``, parameters and ``nd``) so that other
    problems (the semi-active inverse model) can extend it.
    """
    kk, mm, cc, vv, SS, LL = _declare_parameters(p, k=k, m=m, c=c, v0=v0, S=S, L=L)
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


def build_bingham(k=TABLE_5_1["k_baseline"], m=TABLE_5_1["m"], c=TABLE_5_1["c"], v0=TABLE_5_1["v0"],
                  S=TABLE_5_1["S"], L=TABLE_5_1["L"]) -> od.Problem:
    """Optimum Bingham numbers of the SDOF model with MREA (Eqs. 5.29-5.46, Table 5.3)."""
    p = od.Problem("bingham", description="optimum Bingham numbers: full stroke at rest, return to "
                   "equilibrium after one rebound (thesis Ch. 5, Table 5.3)")
    declare_bingham(p, k, m, c, v0, S, L)
    p.metadata.update(thesis=THESIS, guess=dict(BINGHAM_GUESS))
    return p


def build_response(k=TABLE_5_1["k_baseline"], m=TABLE_5_1["m"], c=TABLE_5_1["c"], v0=TABLE_5_1["v0"],
                   S=TABLE_5_1["S"], L=TABLE_5_1["L"], Bi_c=1.1168, Bi_r=0.7146) -> od.Problem:
    """Peaks of the MREA response for given Bingham numbers (Table 5.4): rest time as the unknown."""
    p = od.Problem("bingham-response", description="peak responses of the SDOF+MREA model for given "
                   "Bingham numbers (thesis Table 5.4)")
    kk, mm, cc, vv, SS, LL = _declare_parameters(p, k=k, m=m, c=c, v0=v0, S=S, L=L)
    bc = p.parameter("Bi_c", Bi_c, label="compression Bingham number")
    br = p.parameter("Bi_r", Bi_r, label="rebound Bingham number")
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


def _passive(p, zeta, kk, mm, vv, SS, LL):
    """Passive-EA response quantities normalised by the undamped peaks (Section 5.7.1)."""
    wn = ca.sqrt(kk / mm)
    vbar, dst = vv / (wn * SS), mm * GRAVITY / (kk * SS)
    wd = ca.sqrt(1 - zeta**2)
    xeq = -dst * (1 - LL)
    _, _, _, coef = free_response(0, zeta, wd, 0, -vbar, xeq)
    accel = lambda t: free_response(t, zeta, wd, 0, -vbar, xeq)[2]  # noqa: E731
    disp = lambda t: free_response(t, zeta, wd, 0, -vbar, xeq)[0]  # noqa: E731
    A, B, P, Q = coef
    # first rest: stationary point of the displacement e^{-ζt}(A sin + B cos)
    t_rest = first_stationary_time(A, B, zeta, wd)
    x_peak = disp(t_rest)
    a_peak = peak_on_interval(coef, zeta, wd, t_rest, accel)
    R = ca.sqrt(vbar**2 + (dst * (1 - LL)) ** 2)       # undamped amplitude (Eqs. 5.7, 5.12)
    x_max, a_max = R + dst * (1 - LL), R
    return {"wn": wn, "vbar": vbar, "t_rest": t_rest, "x_peak": x_peak, "a_peak": a_peak, "x_max": x_max,
            "a_max": a_max, "disp": disp, "vel": lambda t: free_response(t, zeta, wd, 0, -vbar, xeq)[1]}


def _passive_outputs(p, q, zeta, mm, SS):
    p.output("X_ratio", -q["x_peak"] / q["x_max"])                  # X(ζ)/Xmax (Table 5.2)
    p.output("A_ratio", q["a_peak"] / q["a_max"])                   # A(ζ)/Amax (Table 5.2)
    p.output("c", 2 * zeta * mm * q["wn"], unit="N s/m")            # Eq. (5.14)
    p.output("x_peak", -q["x_peak"] * SS, unit="m")
    p.output("accel_peak", q["a_peak"] * q["wn"] ** 2 * SS, unit="m/s^2")
    p.output("accel_peak_g", q["a_peak"] * q["wn"] ** 2 * SS / GRAVITY, unit="g")
    p.output("accel_undamped", q["a_max"] * q["wn"] ** 2 * SS, unit="m/s^2")


def build_passive_ea(k=TABLE_5_1["k_baseline"], m=TABLE_5_1["m"], v0=TABLE_5_1["v0"], S=TABLE_5_1["S"],
                     L=TABLE_5_1["L"]) -> od.Problem:
    """ζ of minimum peak acceleration of the passive EA (Table 5.2 designs C and E, Figs. 5.4-5.5)."""
    p = od.Problem("passive-ea", description="passive EA damping ratio for minimum peak acceleration "
                   "(thesis Table 5.2, designs C/E)")
    kk, mm, vv, SS, LL = _declare_parameters(p, k=k, m=m, v0=v0, S=S, L=L)  # c = 2 zeta m wn (Eq. 5.14)
    zeta = p.variable("zeta", lower=0.02, upper=0.95, label="viscous damping ratio")
    q = _passive(p, zeta, kk, mm, vv, SS, LL)
    p.minimize(q["a_peak"] / q["a_max"], name="A_norm")
    _passive_outputs(p, q, zeta, mm, SS)
    p.metadata["thesis"] = THESIS
    return p


def build_passive_ea_stroke(k=TABLE_5_1["k_baseline"], m=TABLE_5_1["m"], v0=TABLE_5_1["v0"], S=TABLE_5_1["S"],
                            L=TABLE_5_1["L"]) -> od.Problem:
    """ζ for which the passive EA uses exactly the full stroke (Table 5.2 designs D and F)."""
    p = od.Problem("passive-ea-stroke", description="passive EA damping ratio for full stroke, peak "
                   "displacement = S (thesis Table 5.2, designs D/F)")
    kk, mm, vv, SS, LL = _declare_parameters(p, k=k, m=m, v0=v0, S=S, L=L)  # c = 2 zeta m wn (Eq. 5.14)
    zeta = p.variable("zeta", lower=0.0, upper=0.99, label="viscous damping ratio")
    t_p = p.variable("t_p", lower=1e-3, upper=4.0, label="non-dimensional time of the peak")
    q = _passive(p, zeta, kk, mm, vv, SS, LL)
    p.equation(q["vel"](t_p) == 0, name="rest")
    p.equation(q["disp"](t_p) + 1 == 0, name="full_stroke")
    _passive_outputs(p, q, zeta, mm, SS)
    p.metadata.update(thesis=THESIS, guess={"zeta": 0.4, "t_p": 1.3})
    return p


def build_stiffness_linearisation(kc=GEARS["baseline"][0], kl=GEARS["baseline"][2], m=TABLE_5_1["m"],
                                  v0=TABLE_5_1["v0"], L=TABLE_5_1["L"]) -> od.Problem:
    """Statistical linearisation of the cubic gear (Eqs. 5.61-5.71), solved self-consistently.

    ke = 3/4 φk [R² + 4 δst(1-L)] (Eq. 5.70) with φk = kc, the cubic coefficient of Eq. 2.18/3.30
    (the thesis rounds φ to 2.94 for both gears), and the amplitude R = √((δst(1-L))² + (v0/ωeq)²)
    (Eq. 5.68 read without its stray outer square) with ωeq² = (kl + ke)/m: R and ke depend on
    each other, so both are unknowns of a root problem.
    """
    p = od.Problem("stiffness-linearisation", description="equivalent linear stiffness of the cubic "
                   "gear by statistical linearisation (thesis Eq. 5.70)")
    kcs = p.parameter("kc", kc, unit="N/m^3")
    kls = p.parameter("kl", kl, unit="N/m")
    mm = p.parameter("m", m, unit="kg")
    vv = p.parameter("v0", v0, unit="m/s")
    LL = p.parameter("L", L)
    ke = p.variable("ke", lower=0.0, upper=1e7, unit="N/m", label="equivalent stiffness of the non-linear terms")
    R = p.variable("R", lower=1e-4, upper=5.0, unit="m", label="amplitude of the equivalent linear response")
    keq = kls + ke
    dst = mm * GRAVITY / keq
    p.equation((ke - 0.75 * kcs * (R**2 + 4 * dst * (1 - LL))) / kls == 0, name="ke_570")      # (5.70)
    p.equation(R - ca.sqrt((dst * (1 - LL)) ** 2 + vv**2 * mm / keq) == 0, name="amplitude_568")  # (5.68)
    p.output("ke_all", keq, unit="N/m")                                                          # (5.71)
    p.metadata["guess"] = {"ke": 7e4, "R": 0.3}
    return p


# -- non-linear gear + quadratic damper on a CasADi integrator (beyond the thesis) -------------
_INTEGRATORS: dict = {}


def _phase_integrator(kind: str = "cvodes"):
    """One stroke of the dimensional model, time scaled to τ ∈ [0, 1] (duration T a parameter).

    m x'' = F_gear(-x) - n (cq v|v| + cl v) + f - m g (1 - L), with F_gear of Eq. 2.18/3.30
    (δ = -x), the field-off force of Eq. 4.42 per damper times n dampers, and f the signed yield
    force of the stroke (+f_yc in compression, -f_yr in rebound, Eq. 5.24).
    """
    if kind not in _INTEGRATORS:
        s = ca.MX.sym("s", 2)
        q = ca.MX.sym("q", 10)  # T, f, m, L, kc, kq, kl, n, cq, cl
        T, f, m, L, kc, kq, kl, n, cq, cl = (q[i] for i in range(10))
        x, v = s[0], s[1]
        d = -x
        gear = kc * d**3 - kq * d**2 + kl * d
        acc = (gear - n * (cq * v * ca.fabs(v) + cl * v) + f - m * GRAVITY * (1 - L)) / m
        opts = {"abstol": 1e-10, "reltol": 1e-10} if kind == "cvodes" else {"number_of_finite_elements": 200}
        _INTEGRATORS[kind] = ca.integrator("stroke", kind, {"x": s, "p": q, "ode": T * ca.vertcat(v, acc)}, 0.0, 1.0,
                                           opts)
    return _INTEGRATORS[kind]


def _grid_integrator(t_max: float = 1.5, n: int = 300):
    """The stroke ODE on a fixed output grid (T = 1: real time), for start guesses."""
    key = ("grid", t_max, n)
    if key not in _INTEGRATORS:
        s = ca.MX.sym("s", 2)
        q = ca.MX.sym("q", 10)
        T, f, m, L, kc, kq, kl, nn, cq, cl = (q[i] for i in range(10))
        x, v = s[0], s[1]
        d = -x
        acc = (kc * d**3 - kq * d**2 + kl * d - nn * (cq * v * ca.fabs(v) + cl * v) + f - m * GRAVITY * (1 - L)) / m
        grid = list(np.linspace(0, t_max, n + 1)[1:])
        _INTEGRATORS[key] = (ca.integrator("stroke_grid", "cvodes", {"x": s, "p": q, "ode": T * ca.vertcat(v, acc)},
                                           0.0, grid, {"abstol": 1e-8, "reltol": 1e-8}), np.array(grid))
    return _INTEGRATORS[key]


def first_rest(params: dict, Bi: float, x0: float, v0: float, sign: float):
    """(time, x) of the first zero of the velocity from (x0, v0), by a gridded CVODES run.

    ``sign`` is +1 for compression (yield force +f_yc) and -1 for rebound (-f_yr).
    """
    F, grid = _grid_integrator()
    q = [1.0, sign * Bi * params["c"] * params["v0"], params["m"], params["L"], params["kc"], params["kq"],
         params["kl"], params["n"], params["cq"], params["cl"]]
    xs = np.asarray(F(x0=[x0, v0], p=q)["xf"], float)
    v = xs[1]
    start = np.sign(v[0]) if v[0] != 0 else np.sign(v[1])
    idx = np.flatnonzero(np.sign(v) != start)
    if idx.size == 0:
        return float(grid[-1]), float(xs[0, -1])
    i = int(idx[0])
    if i == 0:
        return float(grid[0]), float(xs[0, 0])
    w = v[i - 1] / (v[i - 1] - v[i])   # linear interpolation of the crossing
    return float(grid[i - 1] + w * (grid[i] - grid[i - 1])), float(xs[0, i - 1] + w * (xs[0, i] - xs[0, i - 1]))


def _nonlinear_guess(params: dict) -> dict:
    """Stroke durations for given Bingham numbers from a gridded simulation (Newton then polishes)."""
    T_c, x_c = first_rest(params, params["Bi_c"], 0.0, -params["v0"], +1.0)
    T_r, _ = first_rest(params, params["Bi_r"], x_c, 0.0, -1.0)
    return {"T_c": T_c, "T_r": T_r}


def _nonlinear_parameters(p, m, v0, S, L, c, gear, n):
    kc, kq, kl = gear
    return {"m": p.parameter("m", m, unit="kg"), "v0": p.parameter("v0", v0, unit="m/s"),
            "S": p.parameter("S", S, unit="m"), "L": p.parameter("L", L),
            "c": p.parameter("c", c, unit="N s/m", label="c_e,all used to define Bi (Table 5.1)"),
            "kc": p.parameter("kc", kc, unit="N/m^3"), "kq": p.parameter("kq", kq, unit="N/m^2"),
            "kl": p.parameter("kl", kl, unit="N/m"), "n": p.parameter("n", n, label="number of MREAs"),
            "cq": p.parameter("cq", DAMPER_QUADRATIC[0], unit="N s^2/m^2"),
            "cl": p.parameter("cl", DAMPER_QUADRATIC[1], unit="N s/m")}


def _strokes(P, Bi_c, T_c, Bi_r, T_r, kind="cvodes"):
    F = _phase_integrator(kind)
    common = [P["m"], P["L"], P["kc"], P["kq"], P["kl"], P["n"], P["cq"], P["cl"]]
    fyc = Bi_c * P["c"] * P["v0"]
    fyr = Bi_r * P["c"] * P["v0"]
    end_c = F(x0=ca.vertcat(0, -P["v0"]), p=ca.vertcat(T_c, fyc, *common))["xf"]
    end_r = F(x0=ca.vertcat(end_c[0], 0), p=ca.vertcat(T_r, -fyr, *common))["xf"]
    return end_c, end_r


def build_bingham_nonlinear(m=TABLE_5_1["m"], v0=TABLE_5_1["v0"], S=TABLE_5_1["S"], L=TABLE_5_1["L"],
                            c=TABLE_5_1["c"], gear=GEARS["baseline"], n=N_DAMPERS) -> od.Problem:
    """Bingham numbers optimal for the non-linear gear + quadratic damper (integrator root problem)."""
    p = od.Problem("bingham-nonlinear", symbolic="MX", description="optimum Bingham numbers for the "
                   "non-linear gear (Eq. 2.18) with quadratic dampers (Eq. 4.42), by root-finding on a "
                   "CasADi integrator (beyond the thesis)")
    P = _nonlinear_parameters(p, m, v0, S, L, c, gear, n)
    Bi_c = p.variable("Bi_c", lower=-5.0, upper=10.0)
    T_c = p.variable("T_c", lower=0.01, upper=1.0, unit="s", label="duration of the compression stroke")
    Bi_r = p.variable("Bi_r", lower=-5.0, upper=30.0)
    T_r = p.variable("T_r", lower=0.01, upper=1.0, unit="s", label="duration of the rebound stroke")
    end_c, end_r = _strokes(P, Bi_c, T_c, Bi_r, T_r)
    p.equation(end_c[1] / P["v0"] == 0, name="rest")
    p.equation(end_c[0] / P["S"] + 1 == 0, name="full_stroke")
    p.equation(end_r[1] / P["v0"] == 0, name="rebound_rest")
    p.equation(end_r[0] / P["S"] == 0, name="equilibrium")
    p.output("Fy_c_damper", Bi_c * P["c"] * P["v0"] / P["n"], unit="N")
    p.output("Fy_r_damper", Bi_r * P["c"] * P["v0"] / P["n"], unit="N")
    p.metadata["guess"] = {"Bi_c": 1.0, "T_c": 0.1, "Bi_r": 0.7, "T_r": 0.25}
    return p


def build_nonlinear_response(m=TABLE_5_1["m"], v0=TABLE_5_1["v0"], S=TABLE_5_1["S"], L=TABLE_5_1["L"],
                             c=TABLE_5_1["c"], gear=GEARS["baseline"], n=N_DAMPERS, Bi_c=1.1168,
                             Bi_r=0.7146) -> od.Problem:
    """Response of the non-linear model for given Bingham numbers: stroke durations as unknowns."""
    p = od.Problem("nonlinear-response", symbolic="MX", description="non-linear gear + quadratic damper "
                   "response to given Bingham numbers (ends of the two strokes)")
    P = _nonlinear_parameters(p, m, v0, S, L, c, gear, n)
    bc = p.parameter("Bi_c", Bi_c)
    br = p.parameter("Bi_r", Bi_r)
    T_c = p.variable("T_c", lower=0.01, upper=1.0, unit="s")
    T_r = p.variable("T_r", lower=0.01, upper=1.0, unit="s")
    end_c, end_r = _strokes(P, bc, T_c, br, T_r)
    p.equation(end_c[1] / P["v0"] == 0, name="rest")
    p.equation(end_r[1] / P["v0"] == 0, name="rebound_rest")
    p.output("x_c", end_c[0], unit="m")
    p.output("x_end", end_r[0], unit="m")
    p.metadata["guess"] = _nonlinear_guess
    return p


PROBLEMS = {
    "bingham": build_bingham,
    "bingham-response": build_response,
    "passive-ea": build_passive_ea,
    "passive-ea-stroke": build_passive_ea_stroke,
    "stiffness-linearisation": build_stiffness_linearisation,
    "bingham-nonlinear": build_bingham_nonlinear,
    "nonlinear-response": build_nonlinear_response,
}


# -- checks and studies --------------------------------------------------------------------------
def damping_linearisation(cq=DAMPER_QUADRATIC[0], v_max=5.0):
    """Equivalent linear damping of the quadratic term cq V|V| per MREA (Eqs. 5.80 and 5.86).

    Choices (the thesis states neither σ nor the amplitude): Eq. (5.80) in Caughey's form
    c_e = √(8/π) cq σ_V with σ_V the standard deviation of a velocity spread uniformly over
    [0, v_max] ("over the velocity up to 5 m/s"); Eq. (5.86) c_e = E/(π ω R²) with E of
    Eq. (5.83) by Simpson's rule for a sinusoidal velocity of amplitude v_max.
    """
    from scipy.integrate import simpson

    sigma = v_max / math.sqrt(12.0)
    ce_rms = math.sqrt(8.0 / math.pi) * cq * sigma
    omega, R = 1.0, v_max           # any ω: c_e depends on the velocity amplitude ωR only
    t = np.linspace(0.0, math.pi / omega, 2001)
    E = 2 * cq * omega**3 * R**3 * simpson(np.sin(omega * t) ** 3, x=t)          # (5.83)
    ce_energy = E / (math.pi * omega * R**2)                                      # (5.86)
    return {"ce_rms": ce_rms, "ce_energy": ce_energy, "sigma": sigma,
            "sigma_for_thesis": THESIS["ce"]["rms"] / (math.sqrt(8 / math.pi) * cq),
            "amplitude_for_thesis": THESIS["ce"]["energy"] * 3 * math.pi / (8 * cq)}


def analytic_history(params: dict, Bi_c: float, Bi_r: float, t_c: float, t):
    """Non-dimensional x̄, x̄', x̄'' over times ``t`` (compression to t_c, then rebound)."""
    k, m, c, v0, S, L = (ca.SX.sym(n) for n in ("k", "m", "c", "v0", "S", "L"))
    ts, bc, br, tc = ca.SX.sym("t"), ca.SX.sym("bc"), ca.SX.sym("br"), ca.SX.sym("tc")
    nd = nondimensional(k, m, c, v0, S, L)
    xc, vc, ac, _ = compression(ts, bc, nd)
    xtc = compression(tc, bc, nd)[0]
    xr, vr, ar, _ = rebound(ts - tc, xtc, br, nd)
    out = [ca.if_else(ts <= tc, a, b) for a, b in ((xc, xr), (vc, vr), (ac, ar))]
    f = ca.Function("hist", [ts, k, m, c, v0, S, L, bc, br, tc], out)
    t = np.asarray(t, float)
    fm = f.map(t.size)
    vals = [params[n] for n in ("k", "m", "c", "v0", "S", "L")]
    res = fm(t.reshape(1, -1), *vals, Bi_c, Bi_r, t_c)
    return [np.asarray(r, float).ravel() for r in res]


def integrate_check(params: dict, Bi_c: float, Bi_r: float, t_c: float, n: int = 200) -> float:
    """Max |x̄_analytic - x̄_integrated| over both strokes, integrating the non-dimensional ODE
    (Eq. 5.24 in t̄) stroke by stroke with CVODES."""
    x, v, q = ca.MX.sym("x"), ca.MX.sym("v"), ca.MX.sym("q", 2)  # q = zeta, forcing x̄_eq
    ode = ca.vertcat(v, q[1] - 2 * q[0] * v - x)
    k, m, c, v0, S, L = (params[n_] for n_ in ("k", "m", "c", "v0", "S", "L"))
    wn = math.sqrt(k / m)
    zeta = c / (2 * m * wn)
    vbar, dst = v0 / (wn * S), m * GRAVITY / (k * S)
    wd = math.sqrt(1 - zeta**2)
    tg_c = np.linspace(0, t_c, n + 1)[1:]
    Fc = ca.integrator("comp", "cvodes", {"x": ca.vertcat(x, v), "p": q, "ode": ode}, 0.0, list(tg_c),
                       {"abstol": 1e-12, "reltol": 1e-12})
    sc = np.asarray(Fc(x0=[0, -vbar], p=[zeta, 2 * zeta * Bi_c * vbar - dst * (1 - L)])["xf"], float)
    tg_r = np.linspace(0, math.pi / wd, n + 1)[1:]
    Fr = ca.integrator("reb", "cvodes", {"x": ca.vertcat(x, v), "p": q, "ode": ode}, 0.0, list(tg_r),
                       {"abstol": 1e-12, "reltol": 1e-12})
    sr = np.asarray(Fr(x0=[sc[0, -1], 0.0], p=[zeta, -2 * zeta * Bi_r * vbar - dst * (1 - L)])["xf"], float)
    xa_c = analytic_history(params, Bi_c, Bi_r, t_c, tg_c)[0]
    xa_r = analytic_history(params, Bi_c, Bi_r, t_c, t_c + tg_r)[0]
    # the analytic rebound starts from the analytic x̄(t_c), the integrated one from the integrated
    return float(max(np.max(np.abs(xa_c - sc[0])), np.max(np.abs(xa_r - sr[0]))))


def bio_lines(res, v0_values) -> dict:
    """Linear fits Bi = a L + b per sink rate from a sweep (the Fig. 5.8/5.9 lines)."""
    out = {}
    v0c, Lc = res.column("v0"), res.column("L")
    for v in v0_values:
        m_ = np.isclose(v0c, v) & res.point_success
        out[float(v)] = {"Bi_c": tuple(np.polyfit(Lc[m_], res.column("Bi_c")[m_], 1)),
                         "Bi_r": tuple(np.polyfit(Lc[m_], res.column("Bi_r")[m_], 1)),
                         "dBi_c/dL": float(np.mean(res.column("dBi_c/dL")[m_]))}
    return out


def reproduce(out_dir: Path, quick: bool = False) -> dict:
    """Tables 5.2, 5.3, 5.4, Figs. 5.4/5.5, 5.8/5.9, Eqs. (5.70)/(5.80)/(5.86), integrator checks,
    and the non-linear gear study."""
    from optdesign.plotting import new_figure, save_figure
    from optdesign.report import row

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    rows, figures, summary = [], [], {}
    bingham = build_bingham()
    base = dict(bingham.defaults())

    # Table 5.3
    sol = {}
    for d, over in DESIGNS.items():
        r = od.solve_root(bingham, params=over)
        sol[d] = r
        tc, tr = THESIS["table_5_3"][d]
        rows.append(row("Table 5.3", f"Bi_c optimum, design {d}", tc, r.x["Bi_c"], 5e-5 / tc,
                        note="" if r.success else r.message))
        rows.append(row("Table 5.3", f"Bi_r optimum, design {d}", tr, r.x["Bi_r"], 5e-5 / tr,
                        note="" if r.success else r.message))
        summary[f"design_{d}"] = r.to_dict()["best"]
        err = integrate_check({**base, **over}, r.x["Bi_c"], r.x["Bi_r"], r.x["t_c"])
        # a self-check, not a thesis number: kept in the summary (the tests assert it)
        summary.setdefault("checks", {})[f"analytic vs CVODES max |x̄ error|, design {d}"] = err

    # Figs. 5.8/5.9 from one sweep per design
    v0s = [3.0, 3.5, 4.0, 4.5]
    Ls = np.linspace(0.5, 1.0, 11)
    for d, fig_name in (("G", "fig_5_8"), ("H", "fig_5_9")):
        sw = od.sweep(bingham, {"v0": v0s, "L": Ls}, params=DESIGNS[d])
        lines = bio_lines(sw, v0s)
        summary[f"{fig_name}_lines"] = {str(k): v for k, v in lines.items()}
        if d == "G":
            for v, (a, b) in THESIS["fig_5_8"].items():
                rows.append(row("Fig. 5.8", f"slope dBi_c/dL at v0 = {v}", a, lines[v]["Bi_c"][0], 2e-3,
                                note="" if abs(lines[v]["Bi_c"][0] - a) <= 2e-3 * abs(a) else "fit differs"))
                rows.append(row("Fig. 5.8", f"intercept of Bi_c(L) at v0 = {v}", b, lines[v]["Bi_c"][1], 2e-3,
                                note="" if abs(lines[v]["Bi_c"][1] - b) <= 2e-3 * abs(b) else "fit differs"))
        for v in v0s:  # self-check of the implicit sensitivities against the chart's fitted slope
            summary.setdefault("checks", {})[f"{fig_name}: dBi_c/dL implicit - fitted slope, {d} v0={v}"] = \
                lines[v]["dBi_c/dL"] - lines[v]["Bi_c"][0]
        fig, ax = new_figure(1, 2, size=(10, 4))
        sw.plot("Bi_c", x="L", by="v0", ax=ax[0])
        sw.plot("Bi_r", x="L", by="v0", ax=ax[1])
        if d == "G":
            for v, (a, b) in THESIS["fig_5_8"].items():
                ax[0].plot(Ls, a * Ls + b, "k:", lw=1)
            ax[0].set_title("Bi_c°-L (dotted: thesis Fig. 5.8 fits)")
        fig.suptitle(f"Design {d}: optimum Bingham numbers vs rotor lift factor")
        figures.append(save_figure(fig, out_dir / f"{fig_name}_bio_L_{d}.png"))
        sw.to_csv(out_dir / f"{fig_name}_sweep_{d}.csv")

    # Table 5.4 and the 1.25x case
    resp = build_response()
    for d in DESIGNS:
        bc, br = sol[d].x["Bi_c"], sol[d].x["Bi_r"]
        t54 = THESIS["table_5_4"][d]
        cases = {}
        for f in (0.5, 1.0, 1.25):
            r = od.solve_root(resp, params={**DESIGNS[d], "Bi_c": f * bc, "Bi_r": f * br})
            cases[f] = r.outputs
        summary[f"table_5_4_{d}"] = {str(k): v for k, v in cases.items()}
        for j, f in enumerate((0.5, 1.0)):
            rows.append(row("Table 5.4", f"{d}: peak x̄ at {f}Bi°", t54["x_c"][j], cases[f]["x_c"], 0.005, absolute=True,
                            note="" if abs(cases[f]["x_c"] - t54["x_c"][j]) <= 0.005 else "peak displacement differs"))
            rows.append(row("Table 5.4", f"{d}: x̄ at end of rebound, {f}Bi°", t54["x_end"][j], cases[f]["x_end"], 0.005,
                            absolute=True, note="" if abs(cases[f]["x_end"] - t54["x_end"][j]) <= 0.005 else "differs"))
            ok_a = abs(cases[f]["A_peak"] - t54["A"][j]) <= 0.01 * t54["A"][j]
            rows.append(row("Table 5.4", f"{d}: peak x̄'' in compression, {f}Bi°", t54["A"][j], cases[f]["A_peak"], 0.01,
                            note="" if ok_a else "thesis values read from Figs. 5.12 (peak of the closed form "
                                                 "x̄'' = e^{-ζt}(P sin + Q cos) on [0, t_c])"))
        if d == "G":
            ov = THESIS["overestimated"]
            rows.append(row("Sec. 5.7.4", "G: peak x̄ at 1.25Bi° (7 % short of full stroke)", ov["x_c"], cases[1.25]["x_c"],
                            0.005, absolute=True, note="" if abs(cases[1.25]["x_c"] - ov["x_c"]) <= 0.005 else "differs"))
            rows.append(row("Sec. 5.7.4", "G: x̄ at end of rebound, 1.25Bi°", ov["x_end"], cases[1.25]["x_end"], 0.005,
                            absolute=True, note="" if abs(cases[1.25]["x_end"] - ov["x_end"]) <= 0.005 else "differs"))
        # Figs. 5.10-5.12 time histories
        if d == "G":
            fig, ax = new_figure(1, 3, size=(13, 3.8))
            for f in (0.5, 1.0, 1.25):
                rr = od.solve_root(resp, params={**DESIGNS[d], "Bi_c": f * bc, "Bi_r": f * br})
                tc = rr.x["t_c"]
                wd = math.sqrt(1 - sol[d].outputs["zeta"] ** 2)
                t = np.linspace(0, tc + math.pi / wd, 400)
                x, v, a = analytic_history({**base, **DESIGNS[d]}, f * bc, f * br, tc, t)
                for axi, y in zip(ax, (x, v, a)):
                    axi.plot(t, y, label=f"{f} Bi°")
            for axi, lab in zip(ax, ("x̄", "x̄'", "x̄''")):
                axi.set_xlabel("t̄")
                axi.set_ylabel(lab)
                axi.grid(True, alpha=0.3)
            ax[0].axhline(-1, color="k", lw=0.8, ls="--")
            ax[0].legend()
            fig.suptitle("Design G, v0 = 4.5 m/s, L = 1 (Figs. 5.10-5.12)")
            figures.append(save_figure(fig, out_dir / "fig_5_10_12_histories_G.png"))

    # Table 5.2 (passive EA)
    pea, pes = build_passive_ea(), build_passive_ea_stroke()
    t52 = THESIS["table_5_2"]
    for gear, k, cmin, cfull in (("baseline", TABLE_5_1["k_baseline"], "C", "D"), ("optimum", TABLE_5_1["k_optimum"], "E", "F")):
        rmin = od.solve(pea, x0={"zeta": 0.3}, params={"k": k})
        rfull = od.solve_root(pes, params={"k": k})
        summary[f"table_5_2_{cmin}"] = rmin.to_dict()
        summary[f"table_5_2_{cfull}"] = rfull.to_dict()["best"]
        for name, r, z in ((cmin, rmin, rmin.x["zeta"]), (cfull, rfull, rfull.x["zeta"])):
            tz, tx, ta = t52[name]
            note_z = ""
            if abs(z - tz) > 0.01:
                note_z = ("the non-dimensional curves are identical for both gears at L = 1 (the thesis says so "
                          "itself), so the minimum-acceleration ζ is the same as design C; the thesis' 0.29 is "
                          "inconsistent" if name == "E" else "differs")
            rows.append(row("Table 5.2", f"ζ design {name}", tz, z, 0.01, absolute=True, note=note_z))
            xr, ar = r.outputs["X_ratio"], r.outputs["A_ratio"]
            rows.append(row("Table 5.2", f"X/Xmax design {name}", tx, xr, 0.015, absolute=True,
                            note="" if abs(xr - tx) <= 0.015 else "follows from ζ (see the ζ row); thesis read from Figs. 5.4/5.5"))
            rows.append(row("Table 5.2", f"A/Amax design {name}", ta, ar, 0.015, absolute=True,
                            note="" if abs(ar - ta) <= 0.015 else "follows from ζ; thesis read from Figs. 5.4/5.5"))
            ga = r.outputs["accel_peak_g"]
            tg = THESIS["accel_g"][name]
            rows.append(row("Sec. 5.7.1", f"peak acceleration design {name}", tg, ga, 0.05, unit="g",
                            note="" if abs(ga - tg) <= 0.05 * tg else "thesis quotes rounded g levels read from its figures"))
        cth = THESIS["c_full_stroke"][cfull]
        rows.append(row("Sec. 5.7.2", f"full-stroke damping coefficient design {cfull}", cth, rfull.outputs["c"], 0.01,
                        unit="N s/m", note="" if abs(rfull.outputs["c"] - cth) <= 0.01 * cth else "differs"))
        au = THESIS["accel_undamped"]["A" if gear == "baseline" else "B"]
        rows.append(row("Sec. 5.7.1", f"undamped peak acceleration ({gear} gear)", au, rmin.outputs["accel_undamped"],
                        0.005, unit="m/s^2", note="" if abs(rmin.outputs["accel_undamped"] - au) <= 0.005 * au else "differs"))
    # Figs. 5.4/5.5: normalised peaks vs ζ (one mapped evaluation each)
    zs = np.linspace(0.02, 0.95, 200)
    fig, ax = new_figure(1, 2, size=(11, 4))
    for axi, (gear, k) in zip(ax, (("baseline", TABLE_5_1["k_baseline"]), ("optimum", TABLE_5_1["k_optimum"]))):
        cpe = od.compile(pea)
        ev = cpe.evaluate_batch(zs.reshape(-1, 1), params={"k": k})
        names = cpe.output_names
        axi.plot(zs, ev["y"][:, names.index("X_ratio")], label="X/Xmax")
        axi2 = axi.twinx()
        axi2.plot(zs, ev["y"][:, names.index("A_ratio")], "C1", label="A/Amax")
        axi.set_xlabel("ζ")
        axi.set_ylabel("normalised displacement")
        axi2.set_ylabel("normalised acceleration", color="C1")
        axi.set_title(f"{gear} gear, L = 1 (Fig. {'5.4' if gear == 'baseline' else '5.5'})")
        axi.grid(True, alpha=0.3)
    figures.append(save_figure(fig, out_dir / "fig_5_4_5_passive_ea.png"))

    # Statistical linearisation (Eqs. 5.70, 5.80, 5.86)
    lin = build_stiffness_linearisation()
    for gear in ("baseline", "optimum"):
        kc, kq, kl = GEARS[gear]
        r = od.solve_root(lin, params={"kc": kc, "kl": kl})
        th = THESIS["ke"][gear]
        R_thesis = math.sqrt(th / (0.75 * kc))
        summary[f"ke_{gear}"] = {**r.x, **r.outputs, "R_implied_by_thesis": R_thesis}
        rows.append(row("Sec. 5.6 / Eq. 5.70", f"k_e {gear} gear", th, r.x["ke"], 0.01, unit="N/m",
                        note=f"self-consistent Eqs. (5.68)/(5.70) give R = {r.x['R']:.4f} m; the thesis value needs "
                             f"R = {R_thesis:.4f} m, which (5.68) does not give for v0 = 4.5 m/s (DIGEST Ch. 5)"))
    dl = damping_linearisation()
    summary["ce"] = dl
    rows.append(row("Sec. 5.6 / Eq. 5.80", "c_e per MREA (statistical)", THESIS["ce"]["rms"], dl["ce_rms"], 0.02,
                    unit="N s/m", note=f"σ_V not stated; ours uses σ of U(0, 5 m/s) = {dl['sigma']:.3f} m/s, the thesis "
                                       f"value needs σ = {dl['sigma_for_thesis']:.3f} m/s"))
    rows.append(row("Sec. 5.6 / Eq. 5.86", "c_e per MREA (energy)", THESIS["ce"]["energy"], dl["ce_energy"], 0.02,
                    unit="N s/m", note=f"amplitude not stated; ours uses 5 m/s, the thesis value needs "
                                       f"{dl['amplitude_for_thesis']:.2f} m/s; Table 5.1's c_e,all = 9172 is used as given"))

    # Beyond the thesis: non-linear gear + quadratic dampers
    nl_text = ""
    try:
        nlr = build_nonlinear_response()
        bc, br = sol["G"].x["Bi_c"], sol["G"].x["Bi_r"]
        rr = od.solve_root(nlr, params={"Bi_c": bc, "Bi_r": br})
        nlb = od.solve_root(build_bingham_nonlinear(), guess={"Bi_c": bc, "T_c": 0.1, "Bi_r": br, "T_r": 0.25})
        summary["nonlinear"] = {"linearised_optimum_on_nonlinear": rr.to_dict()["best"],
                                "nonlinear_optimum": nlb.to_dict()["best"]}
        rows.append(row("beyond", "non-linear model: stroke used with linearised Bi° (design G)", TABLE_5_1["S"],
                        -rr.outputs["x_c"], 1e-3, unit="m",
                        note="the linearised optimum misses full stroke on the non-linear gear + quadratic damper "
                             "model" if abs(-rr.outputs["x_c"] - 0.2) > 2e-4 else ""))
        rows.append(row("beyond", "non-linear model: position after rebound with linearised Bi° (design G)", 0.0,
                        rr.outputs["x_end"], 1e-3, unit="m", absolute=True,
                        note="the linearised optimum misses the return to equilibrium" if abs(rr.outputs["x_end"]) > 1e-3 else ""))
        nl_text = (f"Non-linear gear (Eq. 2.18) with four quadratic dampers (Eq. 4.42): the linearised optimum "
                   f"(Bi_c {bc:.4f}, Bi_r {br:.4f}) strokes {-1e3 * rr.outputs['x_c']:.1f} mm (S = 200 mm) and "
                   f"ends the rebound at {1e3 * rr.outputs['x_end']:+.1f} mm; the Bingham numbers optimal for the "
                   f"non-linear model are Bi_c {nlb.x['Bi_c']:.4f}, Bi_r {nlb.x['Bi_r']:.4f} "
                   f"({'root found' if nlb.success else nlb.message}).")
    except (RuntimeError, od.InputError) as exc:  # integrator failures are reported, not fatal
        nl_text = f"Non-linear study failed: {exc}"
    text = ("Optimum Bingham numbers are one Newton solve of (rest, full stroke, return); the Bi°-L charts are "
            "one mapped call each, and their slopes are the implicit sensitivities dBi_c/dL. " + nl_text)
    return {"rows": rows, "summary": summary, "figures": [str(f) for f in figures], "text": text}
