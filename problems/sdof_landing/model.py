"""The SDOF landing model of thesis Chapter 5: closed-form strokes, the passive EA, the linearisations
and the non-linear gear with quadratic dampers on a CasADi integrator (see the package docstring)."""
from __future__ import annotations

import math

import casadi as ca
import numpy as np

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

#: the numbers of Chapter 5 as printed (their digits set the report's tolerances)
PRINTED = {
    "table_5_3": {"G": ("1.1168", "0.7146"), "H": ("1.3533", "0.5185")},
    "fig_5_8": {3.5: ("-0.6856", "0.8989"), 4.0: ("-0.5998", "1.2839"), 4.5: ("-0.533", "1.6498")},
    "table_5_4": {"G": {"x_c": ("-1.17", "-1.0"), "x_end": ("0.406", "0"), "A": ("1.54", "1.68"), "A_r": ("0", "0")},
                  "H": {"x_c": ("-1.22", "-1.0"), "x_end": ("0.41", "0"), "A": ("1.81", "2.09"), "A_r": ("0", "0")}},
    # Table 5.2: zeta, X/Xmax, A/Amax
    "table_5_2": {"C": ("0.260", "0.700", "0.810"), "D": ("0.430", "0.600", "0.900"),
                  "E": ("0.290", "0.680", "0.810"), "F": ("0.570", "0.510", "1.140")},
    "accel_g": {"C": "4.9", "E": "4.3", "D": "5.4", "F": "6.0"},              # Sec. 5.7.1
    "accel_undamped": {"A": "59.23", "B": "51.7"},                            # m/s^2, Sec. 5.7.1
    "end_stop": {"C": ("0.71", "24.0"), "E": ("0.68", "26.6")},               # X/Xmax, cm, Sec. 5.7.1
    "zeta_increase": {("E", "C"): "11.5", ("D", "C"): "65.4", ("F", "E"): "96.6"},   # %, Sec. 5.7.1
    "accel_reduction": "30",                                                  # %, Sec. 5.7.2 (Fig. 5.7)
    "c_full_stroke": {"D": "25220", "F": "29540"},                            # N s/m, Sec. 5.7.2
    "ke": {"baseline": "70469", "optimum": "66499"},                          # N/m, Sec. 5.6
    "ce": {"rms": "303", "energy": "375"},                                    # N s/m per MREA, Sec. 5.6
    "ce_all": {"rms": "8884", "energy": "9172"}, "ce_gap": "19",               # N s/m, %, Sec. 5.6
    "k_all": {"baseline": "389085", "optimum": "295876"},                     # N/m, Table 5.1
    "stiffness_decrease": "24",                                               # %, Sec. 5.7.1 (optimum vs baseline)
    # Sec. 5.7.4: design G at 0.5, 1.25 x Bi°, and design H's Bi_c in the text
    "sec_5_7_4": {"overshoot_pct": "17", "overshoot_cm": "3.4", "x_end_05": "0.41", "x_end_05_cm": "8.2",
                  "short_pct": "7", "x_end_125": "0.195", "x_end_125_cm": "3.9", "A_05_g": "5.4",
                  "A_125": "1.76", "A_125_g": "6.2", "A_end_125_g": "1", "H_Bi_c": "1.4186"},
}
#: Eq. (5.54): phi relates the averaged non-linear stiffness to the linear one, "approximated to 2.94 for
#: both systems" (Sec. 5.4.1); F_s = k (phi x^3 - phi x^2 + x) with k the linear coefficient
PHI = 2.94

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


def passive_response(zeta, k, m, v0, S, L) -> dict:
    """Passive-EA (Bi = 0) response quantities and the undamped peaks they are normalised by (Section 5.7.1)."""
    wn = ca.sqrt(k / m)
    vbar, dst = v0 / (wn * S), m * GRAVITY / (k * S)
    wd = ca.sqrt(1 - zeta**2)
    xeq = -dst * (1 - L)
    _, _, _, coef = free_response(0, zeta, wd, 0, -vbar, xeq)
    accel = lambda t: free_response(t, zeta, wd, 0, -vbar, xeq)[2]  # noqa: E731
    disp = lambda t: free_response(t, zeta, wd, 0, -vbar, xeq)[0]  # noqa: E731
    A, B, P, Q = coef
    # first rest: stationary point of the displacement e^{-ζt}(A sin + B cos)
    t_rest = first_stationary_time(A, B, zeta, wd)
    x_peak = disp(t_rest)
    a_peak = peak_on_interval(coef, zeta, wd, t_rest, accel)
    R = ca.sqrt(vbar**2 + (dst * (1 - L)) ** 2)       # undamped amplitude (Eqs. 5.7, 5.12)
    x_max, a_max = R + dst * (1 - L), R
    return {"wn": wn, "vbar": vbar, "t_rest": t_rest, "x_peak": x_peak, "a_peak": a_peak, "x_max": x_max,
            "a_max": a_max, "disp": disp, "vel": lambda t: free_response(t, zeta, wd, 0, -vbar, xeq)[1]}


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


# -- linearisations (Section 5.6) ----------------------------------------------------------------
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


def strokes(P: dict, Bi_c, T_c, Bi_r, T_r, kind: str = "cvodes"):
    """States (x, v) at the ends of the compression stroke (duration T_c, from touchdown) and of the
    rebound stroke (duration T_r, from rest at the end of compression); ``P`` holds the parameters."""
    F = _phase_integrator(kind)
    common = [P["m"], P["L"], P["kc"], P["kq"], P["kl"], P["n"], P["cq"], P["cl"]]
    fyc = Bi_c * P["c"] * P["v0"]
    fyr = Bi_r * P["c"] * P["v0"]
    end_c = F(x0=ca.vertcat(0, -P["v0"]), p=ca.vertcat(T_c, fyc, *common))["xf"]
    end_r = F(x0=ca.vertcat(end_c[0], 0), p=ca.vertcat(T_r, -fyr, *common))["xf"]
    return end_c, end_r
