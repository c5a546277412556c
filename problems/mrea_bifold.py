"""Bi-fold magnetorheological energy absorber (MREA) for maximum dynamic range (thesis Chapter 4).

The damper force is the Bingham-plastic model with minor losses (BPM), Eqs. (4.11)-(4.27); the
yield stress comes from the magnetic circuit Eqs. (4.28)-(4.33) with the links of Table 4.2 and
the MRF-132DG curve Eq. (4.34), capped at 48 kPa (Table 4.4). Design variables (Table 4.3, SI):

    d      MR valve (gap) thickness           0.5 - 2.0 mm
    w      coil width (= radial slot width)   3.5 - 8.0 mm
    l      active length of one gap           8.0 - 35.0 mm
    lc     coil length                        5.0 - 20.0 mm
    gamma  core-to-gap flux ratio at saturation, Eq. (4.35)   1.02 - 1.07
    beta   bobbin core diameter / piston diameter, Eq. (4.36) 1.43 - 1.45

Maximise D = F_on / F_off at Vp = 5 m/s and I = 3 A (Eq. 4.37) subject to (4.38a-g); (4.38h-s)
are the variable bounds above.

Geometry (Fig. 4.12 is missing from the text; this reconstruction is ours, see DIGEST Ch. 4).
Half section of one of the two bobbins (one at each end of the damper), axis at the bottom. The
enlarged end of the inner tube enters an annular slot of width w in the bobbin; with the piston
moving towards this bobbin the fluid leaves the bore at the pole face (entrance), runs along the
inner gap, turns round the tube end at the coil (bend), runs back along the outer gap and leaves
into the return annulus (exit)::

        r
        ^  ===================================================================  Ds/2, shell 2.5 mm
        |                       return annulus (to the other bobbin)  <-- exit
        |  +----------+------------------------------------+                   Din/2
        |  |          |  outer sleeve (link 2)             |
        |  |          +------------+-----------------------+  link 6           Do/2 = Di/2 + w
        |  |  flange  |            |  outer gap d   ----->
        |  |  (l3)    |    coil    |  ==== tube end, wall w - 2d (link 5) ==== inner tube
        |  |  link 3  |   w x lc   |  inner gap d   <-----
        |  |          +------------+-----------------------+  link 4           Di/2 = beta Dp / 2
        |  |          core (link 1)                        |  <-- entrance from the bore (Dp)
        |  +----------+------------------------------------+                   Dr/2 (piston rod)
        +--|<-- l3 -->|<--- lc --->|<--------- l --------->|------------------------> x
           |<----------------------- H ------------------->|

* Di = beta Dp; the inner gap runs from Di to Di + 2d (mean diameter Db1 = Di + d), the outer gap
  from Do - 2d to Do with Do = Di + 2w (mean diameter Db2 = Di + 2w - d); the tube wall between
  them is the radial link 5 of length w - 2d (Table 4.2). Db = 2 Db1 Db2 / (Db1 + Db2) (4.23).
* The gap area the flux crosses is A_tau = pi (Di + d) l (the inner gap), and gamma fixes the
  core: A1 = pi/4 (Di^2 - Dr^2) = gamma (B_tau,sat / B_s,sat) A_tau (4.35). With Di = beta Dp
  this is a quadratic in Di, so (gamma, beta, d, l) give Di and Dp.
* The other steel links carry the core's flux at the same density: the outer sleeve
  A2 = pi/4 (Din^2 - Do^2) = A1 gives Din, and the flange A3 = pi (Din + Do + Di + Dr) l3 / 4 = A1
  gives l3 (Table 4.2 areas). H = l3 + lc + l, the shell is Ds = Din + 2 x 2.5 mm.
* The bobbin volume is the section of the device the bobbin occupies, Vb = pi/4 Ds^2 H
  (g7 limits it to 3.7e-4 m^3; Table 4.6 gives Ds = 100 mm and H = 48 mm: 3.77e-4 m^3). g7 is
  active at the optimum; it is what makes lc stop at the corner of the yield-stress cap.
* The flux of one bobbin crosses the inner and the outer gap (links 1-4, gap, 5, gap, 6, 2, 3).
* N = w lc / (pi/4 d_wire^2) turns of 22 AWG wire (DIGEST: Table 4.7 prints 164).

Choices where the thesis is open (each reported beside the thesis value by ``reproduce``):

* Eq. (4.17) is used without the 1/2 (DIGEST); Sum K = 0.1 + 0.6 + 2 x 0.18 = 1.06.
* Eq. (4.32) prints a gap term 2d/mu_tau. The flux of this circuit crosses two gaps; counting 2d
  for each (``gap_crossings=4``: 4d in all) gives B = 0.943 T at the Table 4.6 design against
  0.939 T of Table 4.7 and Fig. 4.20, and makes the yield-stress cap bind exactly at I = 3 A as
  Fig. 4.21 states. The printed count (``gap_crossings=2``) gives 1.60 T there.
* gamma: with A_tau as above the Table 4.6 dimensions (Dp = 41.4 mm) mean gamma = 1.071, where
  Table 4.5 prints 1.02.
* The wall roughness of Eqs. (4.14)-(4.15) is not given: smooth walls (``roughness=0``). It only
  matters above Re = 2000, which the design never reaches.
* The 48 kPa cap is a smooth minimum rounded over 100 Pa (``cap_smoothing``): the optimum sits at
  the corner of the cap (B = 0.94 T), where SQP on the hard ``fmin`` runs out of iterations. It
  lowers tau_y by at most 50 Pa (0.1 %), 24 Pa at the Table 4.6 design.
"""
from __future__ import annotations

import math
from pathlib import Path

import casadi as ca
import numpy as np

import optdesign as od

MU0 = 4e-7 * math.pi
RHO = 3050.0          # kg/m^3, MRF-132DG (Table 4.4)
ETA = 0.112           # Pa s
MU_FLUID = 6.0        # relative permeability of the fluid
MU_STEEL = 1404.0     # steel 1006
B_SAT_FLUID = 1.6     # T
B_SAT_STEEL = 3.0     # T
TAU_MAX = 48.0e3      # Pa, cap of the yield stress (Table 4.4)
DR = 0.012            # m, piston rod diameter
D_WIRE = 0.64262e-3   # m, 22 AWG
K_MINOR = 0.1 + 0.6 + 2 * 0.18   # entrance + exit + two bends (Section 4.5)
SHELL_WALL = 2.5e-3   # m, Ds = Din + 2 x wall (DIGEST)
CAP_SMOOTHING = 100.0  # Pa: rounding of the 48 kPa cap so that SQP sees a smooth optimum at its corner
VARIABLES = ("d", "w", "l", "lc", "gamma", "beta")

THESIS = {
    "table_4_6": {"Ds": 100.0, "H": 48.0, "d": 0.80, "w": 7.3, "Db": 66.672, "Dp": 41.4, "l": 24.9,
                  "lc": 7.2},                         # mm
    "table_4_7": {"Re": 1600.0, "N": 164.0, "B": 0.939, "tau_y": 48.0, "F_tau": 14.82, "F_off": 15.0},
    "D": 2.0,                                         # Table 4.5
    "gamma_beta": (1.02, 1.45),                       # Table 4.5 optimum
    "table_4_5_starts": [(0.80, 8.0, 24.8, 5.7, 1.02, 1.45), (0.80, 8.0, 24.4, 5.6, 1.03, 1.45),
                         (0.80, 7.9, 24.1, 5.6, 1.05, 1.448), (0.80, 7.9, 24.8, 5.7, 1.02, 1.45),
                         (0.80, 8.0, 24.6, 5.6, 1.028, 1.45)],  # mm, mm, mm, mm, -, -
    "D_at_1ms": {"BP": 9.0, "BPM": 8.0},              # Fig. 4.16
    "error_5ms": {"force": 0.18, "D": 0.28},          # Figs. 4.15/4.16
    "eq_4_42": (0.2165, 1.9179),                      # F_off = a V^2 + b V, kN
    "eq_4_40": (-0.7408, 3.1233, 2.2031, 0.0443),     # analytic F_tau(I), kN, I in A
    "eq_4_41": (0.0543, -2.2634, 10.864, 0.0443),     # FEMM F_tau(I)
}


# -- material and flow laws ------------------------------------------------------------------
def yield_stress(B, cap: bool = True, smoothing: float = 0.0):
    """MRF-132DG yield stress [Pa] from the gap flux density B [T], Eq. (4.34) (kPa in the thesis).

    With ``cap`` the stress is limited to 48 kPa (Table 4.4), reached at B = 0.939 T. A positive
    ``smoothing`` [Pa] rounds the corner of the cap: min(a, b) ~ (a + b - sqrt((a - b)^2 + s^2)) / 2,
    at most s/2 below the hard cap at the corner and within s^2 / (4 |a - b|) away from it.
    """
    tau = 1e3 * (52.962 * B**4 - 176.51 * B**3 + 158.79 * B**2 + 13.708 * B + 0.1442)
    if not cap:
        return tau
    if smoothing > 0:
        return 0.5 * (tau + TAU_MAX - ca.sqrt((tau - TAU_MAX) ** 2 + smoothing**2))
    return ca.fmin(tau, TAU_MAX)


def friction_factor(Re, roughness=0.0, Dh=1.0):
    """Darcy friction factor, Eqs. (4.13)-(4.16), piecewise in Re with ``casadi.if_else``.

    ``roughness`` and the hydraulic diameter ``Dh`` in metres (relative roughness roughness/Dh).
    """
    Re = ca.fmax(Re, 1e-12)  # f * Vd^2 -> 0 as Vp -> 0 instead of inf * 0
    # (e/Dh/3.7)^1.11 split so that a zero roughness leaves no 0^1.11 in the derivatives (NaN)
    rough = (roughness / 3.7) ** 1.11 * Dh ** -1.11

    def haaland(re):  # Eq. (4.15); the sign of the log is lost in the text, f is its square anyway
        return 1.0 / (1.8 * ca.log10(rough + 6.9 / re)) ** 2

    alpha = (Re - 2000.0) / (4000.0 - 2000.0)                     # (4.16)
    transition = (1 - alpha) * 96.0 / 2000.0 + alpha * haaland(4000.0)   # (4.14)
    return ca.if_else(Re <= 2000.0, 96.0 / Re, ca.if_else(Re <= 4000.0, transition, haaland(Re)))


# -- the model ---------------------------------------------------------------------------------
def geometry(d, w, l, lc, gamma, beta):
    """Diameters, lengths and areas of the reconstructed geometry (see the module docstring)."""
    c = gamma * B_SAT_FLUID / B_SAT_STEEL          # A1 = c * A_tau, Eq. (4.35)
    # pi/4 (Di^2 - Dr^2) = c pi (Di + d) l  ->  Di^2 - 4 c l Di - (Dr^2 + 4 c l d) = 0
    Di = 2 * c * l + ca.sqrt((2 * c * l) ** 2 + DR**2 + 4 * c * l * d)
    Dp = Di / beta                                  # (4.36)
    Do = Di + 2 * w
    Din = ca.sqrt(Do**2 + Di**2 - DR**2)            # A2 = A1
    A1 = math.pi / 4 * (Di**2 - DR**2)
    l3 = 4 * A1 / (math.pi * (Din + Do + Di + DR))  # A3 = A1
    H = l3 + lc + l
    Ds = Din + 2 * SHELL_WALL
    Db1, Db2 = Di + d, Di + 2 * w - d
    return {
        "Di": Di, "Dp": Dp, "Do": Do, "Din": Din, "Ds": Ds, "l3": l3, "H": H,
        "Db1": Db1, "Db2": Db2, "Db": 2 * Db1 * Db2 / (Db1 + Db2),         # (4.23)
        "A1": A1, "A_tau": math.pi * (Di + d) * l,
        "Vb": math.pi / 4 * Ds**2 * H,
        "N": w * lc / (math.pi / 4 * D_WIRE**2),
    }


def magnetic_flux_density(geo, d, w, l, lc, current, gap_crossings=4.0):
    """Gap flux density [T], Eqs. (4.32)-(4.33) with the Table 4.2 links (linear steel)."""
    Di, Do, Din, l3 = geo["Di"], geo["Do"], geo["Din"], geo["l3"]
    mus, mut = MU0 * MU_STEEL, MU0 * MU_FLUID
    l12 = 0.5 * (l + l3) + lc
    links = [  # (length, area) of links 1-6, Table 4.2
        (l12, geo["A1"]),
        (l12, math.pi / 4 * (Din**2 - Do**2)),
        ((Din + Do - Di - DR) / 4, math.pi * (Din + Do + Di + DR) * l3 / 4),
        ((Di - DR) / 4, math.pi * (3 * Di + DR) * l / 4),
        (w - 2 * d, math.pi * (Di + w) * l),
        ((Din - Do) / 4, math.pi * (Din + 3 * Do) * l / 4),
    ]
    Rt = sum(lj / (mus * Aj) for lj, Aj in links)                       # (4.33)
    return geo["N"] * current / (gap_crossings * d / mut + geo["A_tau"] * Rt)   # (4.32)


def damper(geo, d, l, Vp, tau_y, roughness=0.0, rho=RHO, eta=ETA, k_minor=K_MINOR):
    """BPM (and BP) forces at piston speed Vp [m/s], Eqs. (4.11)-(4.27)."""
    Ap = math.pi / 4 * (geo["Dp"] ** 2 - DR**2)      # (4.21)
    Ad = math.pi * geo["Db"] * d                     # (4.22)
    Vd = Ap * Vp / Ad                                # (4.20)
    Dh, L = 2 * d, 4 * l
    Re = rho * Dh * Vd / eta                         # (4.16): 2 rho d Vd / eta
    f = friction_factor(Re, roughness, Dh)
    dp_eta = f * rho * L * Vd**2 / (2 * Dh)          # (4.12)
    dp_ml = rho * k_minor * Vd**2                    # (4.17), without 1/2 (DIGEST)
    dp_tau = 4 * L * tau_y / Dh                      # (4.18)
    F_off = (dp_eta + dp_ml) * Ap                    # (4.24)
    F_tau = dp_tau * Ap                              # (4.25)
    F_on = F_off + F_tau                             # (4.26)
    F_off_bp = dp_eta * Ap                           # BP model: no minor losses
    return {"Ap": Ap, "Vd": Vd, "Re": Re, "f": f, "F_off": F_off, "F_tau": F_tau, "F_on": F_on,
            "D": F_on / F_off, "F_off_BP": F_off_bp, "F_on_BP": F_off_bp + F_tau,
            "D_BP": (F_off_bp + F_tau) / F_off_bp}


def evaluate_model(d, w, l, lc, gamma, beta, Vp=5.0, current=3.0, gap_crossings=4.0, roughness=0.0,
                   cap_smoothing=CAP_SMOOTHING):
    """Every model quantity (CasADi expressions or numbers) for one design."""
    geo = geometry(d, w, l, lc, gamma, beta)
    B = magnetic_flux_density(geo, d, w, l, lc, current, gap_crossings)
    tau_y = yield_stress(B, smoothing=cap_smoothing)
    out = dict(geo)
    out.update(damper(geo, d, l, Vp, tau_y, roughness))
    out.update({"B": B, "tau_y": tau_y})
    return out


OUTPUTS = [("F_off", "N"), ("F_tau", "N"), ("F_on", "N"), ("Re", None), ("B", "T"), ("N", None),
           ("Vb", "m^3"), ("Dp", "m"), ("Db", "m"), ("Db1", "m"), ("Db2", "m"), ("Din", "m"), ("Ds", "m"),
           ("H", "m"), ("Di", "m"), ("Do", "m"), ("l3", "m"), ("tau_y", "Pa"), ("Vd", "m/s"),
           ("F_off_BP", "N"), ("F_on_BP", "N"), ("D_BP", None)]


def build(F_off_min: float = 15.0e3, F_off_max: float = 15.25e3, F_tau_min: float = 14.0e3,
          B_max: float = B_SAT_FLUID, Re_max: float = 1600.0, Din_max: float = 0.095,
          Vb_max: float = 3.7e-4, cap_smoothing: float = CAP_SMOOTHING) -> od.Problem:
    """The Section 4.8 problem: maximise D at 5 m/s and 3 A subject to (4.38a-s).

    Parameters are the limits of constraints (4.38a-g); the variable bounds are (4.38h-s).
    ``cap_smoothing`` [Pa] rounds the corner of the 48 kPa yield-stress cap (0: the hard
    ``fmin``, on which SQP cannot converge because the optimum sits at the corner).
    Problem parameters (changeable per solve): ``Vp`` [m/s], ``I`` [A], ``gap_crossings`` and
    ``roughness`` [m].
    """
    p = od.Problem("mrea-bifold", description="bi-fold MR energy absorber, maximum dynamic range at 5 m/s "
                   "(thesis Ch. 4)")
    mm = dict(unit="m", display_unit="mm", display_factor=1000.0)
    d = p.variable("d", 0.5e-3, 2.0e-3, label="MR valve thickness", **mm)
    w = p.variable("w", 3.5e-3, 8.0e-3, label="coil width", **mm)
    l = p.variable("l", 8.0e-3, 35.0e-3, label="active length of one MR gap", **mm)
    lc = p.variable("lc", 5.0e-3, 20.0e-3, label="coil length", **mm)
    gamma = p.variable("gamma", 1.02, 1.07, label="core/gap flux ratio at saturation (4.35)")
    beta = p.variable("beta", 1.43, 1.45, label="bobbin core / piston diameter (4.36)")
    Vp = p.parameter("Vp", 5.0, unit="m/s", label="design impact velocity")
    current = p.parameter("I", 3.0, unit="A", label="coil current")
    crossings = p.parameter("gap_crossings", 4.0, label="gap thicknesses d in the magnetic path (4.32)")
    rough = p.parameter("roughness", 0.0, unit="m", label="MR valve wall roughness (4.14-4.15)")
    m = evaluate_model(d, w, l, lc, gamma, beta, Vp, current, crossings, rough, cap_smoothing)
    p.maximize(m["D"], name="D")                                   # (4.37)
    p.subject_to(m["F_off"] >= F_off_min, name="F_off_min")        # (4.38a)
    p.subject_to(m["F_off"] <= F_off_max, name="F_off_max")        # (4.38b)
    p.subject_to(m["F_tau"] >= F_tau_min, name="F_tau_min")        # (4.38c)
    p.subject_to(m["B"] <= B_max, name="B_max")                    # (4.38d)
    p.subject_to(m["Re"] <= Re_max, name="Re_max")                 # (4.38e)
    p.subject_to(m["Din"] <= Din_max, name="Din_max")              # (4.38f)
    p.subject_to(m["Vb"] <= Vb_max, name="Vb_max")                 # (4.38g)
    for name, unit in OUTPUTS:
        p.output(name, m[name], unit=unit)
    p.metadata["thesis"] = THESIS
    return p


# -- reference points and the fits other chapters use -----------------------------------------
def gamma_for_piston(Dp: float, d: float, l: float, beta: float) -> float:
    """gamma (4.35) that gives piston diameter ``Dp`` [m] for gap ``d``, length ``l`` and ``beta``."""
    Di = beta * Dp
    return (math.pi / 4 * (Di**2 - DR**2)) * B_SAT_STEEL / (B_SAT_FLUID * math.pi * (Di + d) * l)


def table46_point() -> dict:
    """The Table 4.6 design as variables: d, w, l, lc printed, beta = 1.45 (Table 4.5) and the
    gamma that reproduces Dp = 41.4 mm in this geometry (1.071; Table 4.5 prints 1.02)."""
    t = THESIS["table_4_6"]
    d, w, l, lc = (t[k] * 1e-3 for k in ("d", "w", "l", "lc"))
    beta = THESIS["gamma_beta"][1]
    return {"d": d, "w": w, "l": l, "lc": lc, "gamma": gamma_for_piston(t["Dp"] * 1e-3, d, l, beta), "beta": beta}


_FITS = {"analytic": THESIS["eq_4_40"], "femm": THESIS["eq_4_41"]}


def _fit_coefficients(fit: str):
    if fit not in _FITS:
        raise od.InputError(f"fit must be 'femm' (Eq. 4.41) or 'analytic' (Eq. 4.40), got {fit!r}")
    return _FITS[fit]


def yield_force_fit(current, fit: str = "femm"):
    """MR yield force [N] at coil current [A] from the thesis fits, Eq. (4.41) FEMM or (4.40) analytic.

    Works on numbers, numpy arrays and CasADi expressions.
    """
    a3, a2, a1, a0 = _fit_coefficients(fit)
    return 1e3 * (((a3 * current + a2) * current + a1) * current + a0)


#: Highest current each fit is used to: the FEMM curve is flat "starting from current I = 2.6 A" and
#: "the maximum controllable damping force [is] generated at I = 2.6 A" (Section 4.9; the cubic
#: itself peaks at 2.654 A); the analytic yield stress reaches its 48 kPa cap at 3.0 A.
CONTROL_LIMIT = {"femm": 2.6, "analytic": 3.0}


def current_range(fit: str = "femm") -> tuple[float, float]:
    """Currents [A] over which a fit is used and increases: [0, 2.6] (FEMM), [0, 3.0] (analytic)."""
    _fit_coefficients(fit)
    return 0.0, CONTROL_LIMIT[fit]


def current_for_yield_force(F, fit: str = "femm"):
    """Coil current [A] that gives MR yield force ``F`` [N]: the inverse of Eq. (4.41) or (4.40).

    Chapter 6 turns the optimum yield forces of the control law into currents with it. The
    fit is inverted on its increasing branch (see :func:`current_range`); a force at or below
    the fit's zero-current value (44.3 N) needs no current (0 A).

    Parameters
    ----------
    F : float or array
        Yield force in newtons.
    fit : {"femm", "analytic"}

    Raises
    ------
    od.InputError
        When a force exceeds what the fit reaches (13.94 kN FEMM at 2.6 A, 14.76 kN analytic at 3 A).
    """
    coeffs = _fit_coefficients(fit)
    _, i_max = current_range(fit)
    f_max = float(yield_force_fit(i_max, fit))
    F_arr = np.atleast_1d(np.asarray(F, float))
    if not np.all(np.isfinite(F_arr)):
        raise od.InputError(f"yield force must be finite, got {F!r}")
    if np.any(F_arr > f_max * (1 + 1e-12)):
        raise od.InputError(f"yield force {F_arr.max():.6g} N exceeds the {fit} fit's maximum {f_max:.6g} N "
                            f"(at {i_max:.4g} A); ask for at most {f_max:.6g} N")
    out = np.empty_like(F_arr)
    f0 = 1e3 * coeffs[3]
    for k, Fk in enumerate(F_arr):
        if Fk <= f0:
            out[k] = 0.0
            continue
        roots = np.roots([coeffs[0], coeffs[1], coeffs[2], coeffs[3] - Fk / 1e3])
        real = [float(r.real) for r in roots if abs(r.imag) < 1e-9 and -1e-12 <= r.real <= i_max + 1e-9]
        out[k] = min(max(min(real), 0.0), i_max)
    return float(out[0]) if np.ndim(F) == 0 else out


def field_off_force(V):
    """Field-off force [N] of the optimum MREA at piston speed V [m/s], the fit Eq. (4.42).

    F_off = 0.2165 V^2 + 1.9179 V kN; numbers, arrays or CasADi expressions.
    """
    a, b = THESIS["eq_4_42"]
    return 1e3 * (a * V**2 + b * V)


# -- curves ------------------------------------------------------------------------------------
def _evaluate(cp, x, Vp, current):
    """Outputs at one design over arrays of speeds and currents (one mapped call)."""
    Vp, current = np.broadcast_arrays(np.asarray(Vp, float), np.asarray(current, float))
    n = Vp.size
    P = np.tile(cp.param_vector(), (n, 1))
    P[:, cp.parameter_names.index("Vp")] = Vp.ravel()
    P[:, cp.parameter_names.index("I")] = current.ravel()
    X = np.tile(cp.x_vector(x), (n, 1))
    out = cp.evaluate_batch(X, P=P)
    cols = {name: out["y"][:, k] for k, name in enumerate(cp.output_names)}
    cols["D"] = out["f"][:, 0]
    return cols


def velocity_curves(x=None, V=None, currents=(0.0, 1.0, 2.0, 3.0), problem=None) -> dict:
    """BP and BPM forces and dynamic range against speed (Figs. 4.15-4.17, 4.23) at design ``x``."""
    cp = od.compile(problem or build())
    x = table46_point() if x is None else x
    V = np.linspace(0.0, 5.0, 51) if V is None else np.asarray(V, float)
    out = {"V": V}
    for i in currents:
        c = _evaluate(cp, x, V, np.full_like(V, i))
        out[i] = c
    return out


def current_curves(x=None, I=None, problem=None) -> dict:
    """B, tau_y and F_tau against current at 5 m/s (Figs. 4.20-4.22) at design ``x``."""
    cp = od.compile(problem or build())
    x = table46_point() if x is None else x
    I = np.linspace(0.0, 3.0, 31) if I is None else np.asarray(I, float)
    c = _evaluate(cp, x, np.full_like(I, 5.0), I)
    c["I"] = I
    return c


# -- reproduction ------------------------------------------------------------------------------
def thesis_starts() -> list[dict]:
    """The five GA optima of Table 4.5 as SI start points."""
    return [dict(zip(VARIABLES, (a * 1e-3, b * 1e-3, c * 1e-3, e * 1e-3, g, h)))
            for a, b, c, e, g, h in THESIS["table_4_5_starts"]]


def _fit_quadratic(V, F):
    """Least-squares F = a V^2 + b V (the form of Eq. 4.42)."""
    A = np.column_stack([V**2, V])
    return np.linalg.lstsq(A, F, rcond=None)[0]


def reproduce(out_dir: Path, quick: bool = False) -> dict:
    """Tables 4.5-4.7, Figs. 4.15-4.17 and 4.20-4.23, Eqs. (4.40) and (4.42)."""
    from optdesign.plotting import new_figure, save_figure
    from optdesign.report import row

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    p = build()
    cp = od.compile(p)
    rows, figures = [], []
    t6, t7 = THESIS["table_4_6"], THESIS["table_4_7"]

    # Tables 4.6/4.7: the model at the printed optimum
    x46 = table46_point()
    ev = cp.evaluate(x46)
    o, D46 = ev["outputs"], ev["objectives"]["D"]
    kN, mm = 1e-3, 1e3
    crossings2 = cp.evaluate(x46, params={"gap_crossings": 2.0})["outputs"]["B"]
    src = "Table 4.7 (at Table 4.6 dims)"
    rows += [
        row(src, "Re", t7["Re"], o["Re"], 0.01),
        row(src, "F_off", t7["F_off"], o["F_off"] * kN, 0.02, unit="kN"),
        row(src, "F_tau", t7["F_tau"], o["F_tau"] * kN, 0.02, unit="kN"),
        row("Table 4.5 (at Table 4.6 dims)", "D", THESIS["D"], D46, 0.02),
        row(src, "N", t7["N"], o["N"], 0.03, unit="turns"),
        row(src, "B", t7["B"], o["B"], 0.10, unit="T",
            note=f"gap term 4d/mu (2d per gap); the printed 2d gives {crossings2:.3f} T"),
        row(src, "tau_y", t7["tau_y"], o["tau_y"] * kN, 0.01, unit="kPa"),
        row("Table 4.6", "Db from the reconstructed geometry", t6["Db"], o["Db"] * mm, 0.01, unit="mm"),
        row("Table 4.6", "Ds = Din + 5 mm", t6["Ds"], o["Ds"] * mm, 0.01, unit="mm"),
        row("Table 4.6", "H = l3 + lc + l", t6["H"], o["H"] * mm, 0.02, unit="mm",
            note="flange sized for the core flux (A3 = A1) gives l3 = "
                 f"{o['l3'] * mm:.1f} mm; the thesis's l3 rule is not in the text (48 mm needs "
                 f"{t6['H'] - t6['l'] - t6['lc']:.1f} mm)"),
        row("Table 4.5", "gamma that gives Dp = 41.4 mm", THESIS["gamma_beta"][0], x46["gamma"], 0.01,
            note="with A_tau = pi (Di + d) l (DIGEST) the Table 4.6 dimensions mean gamma = 1.071; "
                 "Table 4.5 prints 1.02"),
    ]

    # Table 4.5: GA + SQP from several seeds, and SQP from the thesis's own GA optima
    seeds = [0, 1, 2] if quick else [0, 1, 2, 3, 4]
    pop, gens = (60, 40) if quick else (100, 60)
    study = od.genetic_study(p, seeds=seeds, population=pop, generations=gens, polish="sqp")
    study.save(out / "ga_study")
    best_run = max(study.runs, key=lambda r: (r.ga_best.feasible, r.ga_best.f))  # the best GA, for its plot
    figures += [f for f in best_run.save(out / "ga") if f.suffix == ".png"]
    b, bo = study.best, study.best.outputs
    # a share, so that the quick run (fewer seeds) reports the same quantity
    rows.append(row("Table 4.5", "share of GA+SQP seeds polished to one optimum", 1.0,
                    study.converged_to_best / len(seeds), 0, absolute=True,
                    note="" if study.converged_to_best == len(seeds) else "some seeds polished elsewhere"))
    ms = od.multistart(p, starts=thesis_starts(), history=False)
    rows.append(row("Table 4.5", "SQP from the 5 printed GA optima reaching one optimum", 5, ms.converged_to_best,
                    0, absolute=True, note="" if ms.converged_to_best == 5 else "some starts polished elsewhere"))
    same = max(abs(a - c) / (hi - lo) for a, c, lo, hi in zip(ms.best.x.values(), b.x.values(), cp.lower, cp.upper))
    rows.append(row("Table 4.5", "max scaled |x| gap, printed-start optimum vs GA+SQP optimum", 0.0, same, 1e-3,
                    absolute=True, note="" if same <= 1e-3 else "two different optima"))
    src = "Table 4.6 (GA+SQP optimum)"
    rows.append(row("Table 4.5 (GA+SQP optimum)", "D", THESIS["D"], b.f, 0.02))
    for k in ("d", "w", "l", "lc"):
        rows.append(row(src, k, t6[k], b.x[k] * mm, 0.08, unit="mm"))
    rows += [
        row("Table 4.5 (GA+SQP optimum)", "gamma", THESIS["gamma_beta"][0], b.x["gamma"], 0.01),
        row("Table 4.5 (GA+SQP optimum)", "beta", THESIS["gamma_beta"][1], b.x["beta"], 0.01),
        row(src, "Dp", t6["Dp"], bo["Dp"] * mm, 0.02, unit="mm"),
        row(src, "Db", t6["Db"], bo["Db"] * mm, 0.02, unit="mm"),
        row(src, "H", t6["H"], bo["H"] * mm, 0.02, unit="mm"),
        row("Table 4.7 (GA+SQP optimum)", "F_off", t7["F_off"], bo["F_off"] * kN, 0.02, unit="kN"),
        row("Table 4.7 (GA+SQP optimum)", "Re", t7["Re"], bo["Re"], 0.01),
        row("Table 4.7 (GA+SQP optimum)", "F_tau", t7["F_tau"], bo["F_tau"] * kN, 0.05, unit="kN",
            note="" if abs(bo["F_tau"] * kN / t7["F_tau"] - 1) <= 0.05 else "see the optimum's l"),
        row("Table 4.7 (GA+SQP optimum)", "B", t7["B"], bo["B"], 0.02, unit="T"),
        row("g7 (GA+SQP optimum)", "bobbin volume Vb at its limit", 3.7e-4, bo["Vb"], 1e-3, unit="m^3",
            note="" if abs(bo["Vb"] / 3.7e-4 - 1) <= 1e-3 else "g7 not active"),
    ]

    # Figs. 4.15-4.17 and 4.23, Eq. (4.42): forces against speed at the Table 4.6 design
    V = np.linspace(0.0, 5.0, 51)
    vc = velocity_curves(x46, V, problem=p)
    on = vc[3.0]
    k1, k5 = int(np.argmin(abs(V - 1.0))), int(np.argmin(abs(V - 5.0)))
    with np.errstate(invalid="ignore", divide="ignore"):  # D is 0/0 at rest
        err_force = (on["F_on"] - on["F_on_BP"]) / on["F_on"]
        err_D = (on["D_BP"] - on["D"]) / on["D"]
    rows += [
        row("Fig. 4.16", "D at 1 m/s, BPM", THESIS["D_at_1ms"]["BPM"], on["D"][k1], 0.05,
            note="the thesis reads the value off its figure"),
        row("Fig. 4.16", "D at 1 m/s, BP", THESIS["D_at_1ms"]["BP"], on["D_BP"][k1], 0.05),
        row("Fig. 4.15", "BP error in on-state force at 5 m/s", THESIS["error_5ms"]["force"], err_force[k5], 0.01,
            absolute=True),
        row("Fig. 4.16", "BP error in D at 5 m/s", THESIS["error_5ms"]["D"], err_D[k5], 0.01, absolute=True),
    ]
    a, bcoef = _fit_quadratic(V, on["F_off"] * kN)
    rows += [
        row("Eq. 4.42", "F_off fit, V^2 coefficient", THESIS["eq_4_42"][0], a, 0.02, unit="kN s^2/m^2"),
        row("Eq. 4.42", "F_off fit, V coefficient", THESIS["eq_4_42"][1], bcoef, 0.02, unit="kN s/m"),
        row("Eq. 4.42", "F_off at 5 m/s", float(field_off_force(5.0)) * kN, on["F_off"][k5] * kN, 0.02, unit="kN"),
    ]
    fig, ax = new_figure(1, 2, size=(11, 4))
    ax[0].plot(V, on["F_on_BP"] * kN, label="BP model")
    ax[0].plot(V, on["F_on"] * kN, label="BPM model")
    ax[0].set_xlabel("impact velocity [m/s]")
    ax[0].set_ylabel("on-state damping force [kN]")
    ax0 = ax[0].twinx()
    ax0.plot(V[1:], 100 * err_force[1:], "k:", label="error")
    ax0.set_ylabel("error [%]")
    ax[0].set_title("Fig. 4.15: on-state force, BP vs BPM (3 A)")
    ax[0].legend(loc="upper left")
    m1 = V >= 1.0
    ax[1].plot(V[m1], on["D_BP"][m1], label="BP model")
    ax[1].plot(V[m1], on["D"][m1], label="BPM model")
    ax[1].set_xlabel("impact velocity [m/s]")
    ax[1].set_ylabel("dynamic range D")
    ax1 = ax[1].twinx()
    ax1.plot(V[m1], 100 * err_D[m1], "k:", label="error")
    ax1.set_ylabel("error [%]")
    ax[1].set_title("Fig. 4.16: dynamic range")
    ax[1].legend(loc="upper right")
    for axis in ax:
        axis.grid(True, alpha=0.3)
    figures.append(save_figure(fig, out / "fig4_15_16_bp_vs_bpm.png"))
    fig, ax = new_figure(1, 2, size=(11, 4))
    for i in (0.0, 1.0, 2.0, 3.0):
        ax[0].plot(V, vc[i]["F_on"] * kN, label=f"I = {i:g} A")
    ax[0].set_title("Fig. 4.17: damping force at 0-3 A (BPM)")
    ax[1].plot(V, on["F_off_BP"] * kN, label="off-state, BP")
    ax[1].plot(V, on["F_off"] * kN, label="off-state, BPM")
    ax[1].plot(V, field_off_force(V) * kN, "k--", label="Eq. (4.42)")
    ax[1].set_title("Fig. 4.23: field-off force and Eq. (4.42)")
    for axis in ax:
        axis.set_xlabel("impact velocity [m/s]")
        axis.set_ylabel("damping force [kN]")
        axis.grid(True, alpha=0.3)
        axis.legend()
    figures.append(save_figure(fig, out / "fig4_17_23_force_velocity.png"))

    # Figs. 4.20-4.22 and Eq. (4.40): against current at the Table 4.6 design
    I = np.linspace(0.0, 3.0, 31)
    cc = current_curves(x46, I, problem=p)
    for i in (1.0, 2.0, 3.0):
        k = int(np.argmin(abs(I - i)))
        rows.append(row("Eq. 4.40", f"analytic F_tau at {i:g} A", float(yield_force_fit(i, "analytic")) * kN,
                        cc["F_tau"][k] * kN, 0.02, unit="kN"))
    uncapped = np.asarray(yield_stress(cc["B"], cap=False), float).ravel()
    i_cap = float(np.interp(TAU_MAX, uncapped, I))
    rows.append(row("Fig. 4.21", "current at which tau_y reaches 48 kPa", 3.0, i_cap, 0.02, unit="A"))
    fig, ax = new_figure(1, 3, size=(14, 4))
    ax[0].plot(I, cc["B"], label="analytic circuit (ours)")
    ax[0].set_ylabel("B [T]")
    ax[0].set_title("Fig. 4.20: flux density")
    ax[1].plot(I, cc["tau_y"] * kN, label="Eq. (4.34), capped")
    ax[1].set_ylabel("yield stress [kPa]")
    ax[1].set_title("Fig. 4.21: yield stress")
    ax[2].plot(I, cc["F_tau"] * kN, label="ours")
    ax[2].plot(I, yield_force_fit(I, "analytic") * kN, "k--", label="Eq. (4.40) analytic fit")
    ax[2].plot(I, yield_force_fit(I, "femm") * kN, "k:", label="Eq. (4.41) FEMM fit")
    ax[2].set_ylabel("MR yield force [kN]")
    ax[2].set_title("Fig. 4.22: yield force")
    for axis in ax:
        axis.set_xlabel("current [A]")
        axis.grid(True, alpha=0.3)
        axis.legend()
    figures.append(save_figure(fig, out / "fig4_20_22_current.png"))

    text = (f"The BPM model at the Table 4.6 dimensions (gamma = {x46['gamma']:.4f} gives Dp = 41.4 mm) and a "
            f"GA+SQP study ({len(seeds)} seeds, population {pop}, {gens} generations, each run's best individual "
            f"polished by SQP with exact derivatives): {study.converged_to_best}/{len(seeds)} seeds reach "
            f"D = {b.f:.4f}, and SQP from the five printed GA optima of Table 4.5 reaches the same point "
            f"({ms.converged_to_best}/5). Active at the optimum: F_off = 15 kN, Re = 1600, Din = 95 mm, "
            "Vb = 3.7e-4 m^3, gamma at its lower bound and B at the 48 kPa corner of the yield-stress cap. "
            "Reconstruction choices (geometry, 2d per gap in Eq. 4.32, a 100 Pa rounding of the cap) are in "
            "the module docstring.")
    summary = {
        "table_4_6_point": {"x": x46, "outputs": o, "D": D46, "B_printed_gap_term": crossings2},
        "optimum": b.to_dict(), "study": study.to_dict(), "thesis_starts": ms.to_dict(),
        "eq_4_42_fit": {"a": a, "b": bcoef}, "current_for_tau_cap": i_cap, "thesis": THESIS,
    }
    def mm(x):
        return ", ".join(f"{1e3 * x[k]:.3g}" for k in ("d", "w", "l", "lc")) + f"; {x['gamma']:.3g}, {x['beta']:.3g}"
    header = ["start", "x (d, w, l, lc [mm]; gamma, beta)", "D", "polished x", "polished D", "optimum"]
    tables = [
        ("Table 4.5: GA runs (one per seed), each polished by SQP",
         header, [[f"seed {s}", mm(r.ga_best.x), r.ga_best.f, mm(r.best.x), r.best.f,
                   next((k for k, o in enumerate(study.optima) if i in o.starts), "-")]
                  for i, (s, r) in enumerate(zip(study.seeds, study.runs))]),
        ("Table 4.5: SQP from the five GA optima printed in the thesis", header,
         [[f"printed GA optimum {i + 1}", mm(run.x0), "-", mm(run.x), run.f, ms.optimum_index(i)]
          for i, run in enumerate(ms.runs)]),
    ]
    return {"rows": rows, "summary": summary, "figures": [str(f) for f in figures], "text": text, "tables": tables}
