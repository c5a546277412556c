"""Classic design problems and the two non-HS classics of issue 13, declared with ``od.Problem``.

Engineering problems RC15-RC31 are transcribed from the MATLAB source ``cec20_func.m`` (bounds
from ``Cal_par.m``) of

    [CEC20] A. Kumar, G. Wu, M. Z. Ali, R. Mallipeddi, P. N. Suganthan, S. Das (2020), *A
    test-suite of non-convex constrained optimization problems from the real-world and some
    baseline results*, Swarm and Evolutionary Computation 56, 100693; code at
    github.com/P-N-Suganthan/2020-RW-Constrained-Optimisation,

and their best-known ``f*`` from Table 3 of that paper (11 significant digits; no ``x*`` is
published there). These problems have no standard start point: the start is the centre of the
bounds, which is also what ``od.solve`` uses when no ``x0`` is given.

The other problems have closed-form optima, derived in their docstrings and checked against the
published figures named there.
"""
from __future__ import annotations

import math
from math import pi, sqrt

import casadi as ca
import numpy as np

import optdesign as od

from .cases import EXACT, Case, register, variables

CEC20 = "Kumar et al. (2020) real-world constrained suite"


def centre(lower, upper) -> tuple:
    return tuple((np.asarray(lower, float) + np.asarray(upper, float)) / 2)


def case(name, declare, **kw):
    kw.setdefault("title", declare.__doc__.strip().splitlines()[0].rstrip("."))
    register(Case(name=name, declare=declare, **kw))
    return declare


# -- the two classics of issue 13 -----------------------------------------------------------
_G01_LO, _G01_HI = (0,) * 13, (1,) * 9 + (100, 100, 100, 1)


def g01(p):
    """Concave quadratic over a polytope, 13 variables (CEC 2006 g01).

    ``f = 5 sum(x1..x4) - 5 sum(x1^2..x4^2) - sum(x5..x13)`` under nine linear inequalities;
    the optimum lies at the vertex x* = (1, ..., 1, 3, 3, 3, 1), f* = -15, where six
    constraints are active.
    """
    x = variables(p, 13, lower=_G01_LO, upper=_G01_HI)
    p.minimize(5 * sum(x[:4]) - 5 * sum(xi**2 for xi in x[:4]) - sum(x[4:]))
    p.subject_to(2 * x[0] + 2 * x[1] + x[9] + x[10] <= 10)
    p.subject_to(2 * x[0] + 2 * x[2] + x[9] + x[11] <= 10)
    p.subject_to(2 * x[1] + 2 * x[2] + x[10] + x[11] <= 10)
    p.subject_to(-8 * x[0] + x[9] <= 0)
    p.subject_to(-8 * x[1] + x[10] <= 0)
    p.subject_to(-8 * x[2] + x[11] <= 0)
    p.subject_to(-2 * x[3] - x[4] + x[9] <= 0)
    p.subject_to(-2 * x[5] - x[6] + x[10] <= 0)
    p.subject_to(-2 * x[7] - x[8] + x[11] <= 0)


case("g01", g01, x0=centre(_G01_LO, _G01_HI), fstar=-15, xstar=(1,) * 9 + (3, 3, 3, 1), n=13, m=9, digits=EXACT,
     tags=("nonconvex", "issue-13"),
     source="Floudas & Pardalos (1990), A Collection of Test Problems for Constrained Global Optimization "
            "Algorithms, LNCS 455; as g01 in Liang et al. (2006), Problem definitions and evaluation criteria for "
            "the CEC 2006 special session on constrained real-parameter optimization (f*, x*)",
     notes="no standard start: the centre of the bounds; the issue's 'concave 13-variable benchmark'")


def g03(p):
    """Scaled product of 10 variables on the unit sphere (CEC 2006 g03).

    ``f = -(sqrt n)^n prod x_i`` with ``sum x_i^2 = 1``, ``0 <= x_i <= 1``, n = 10. By the
    arithmetic-geometric mean inequality ``prod x_i^2 <= (1/n)^n`` on the sphere, so the exact
    optimum is f* = -1 at x_i = 1/sqrt(n). (The CEC 2006 value -1.0005001 relaxes the equality
    to |h| <= 1e-4.)
    """
    x = variables(p, 10, lower=0, upper=1)
    prod = x[0]
    for xi in x[1:]:
        prod = prod * xi
    p.minimize(-(sqrt(10) ** 10) * prod)
    p.subject_to(sum(xi**2 for xi in x) == 1)


case("g03", g03, x0=(0.5,) * 10, fstar=-1, xstar=(1 / sqrt(10),) * 10, n=10, m=1, digits=EXACT,
     tags=("nonconvex", "degenerate", "issue-13"),
     source="Michalewicz, Nazhiyath & Michalewicz (1996), A note on usefulness of geometrical crossover for "
            "numerical optimization problems; as g03 in Liang et al. (2006) CEC 2006 report; exact-equality "
            "optimum derived (AM-GM)",
     notes="no standard start: the centre of the bounds; the issue's '10-variable product objective under one "
           "equality'; the gradient vanishes wherever two variables are 0")


# -- trusses and beams with closed-form optima ----------------------------------------------
_S_MAX = 1e8  # Pa


def _two_bar_stresses(p):
    x1 = p.variable("x1", lower=0, upper=0.01, unit="m^2", label="area of member AC")
    x2 = p.variable("x2", lower=0, upper=0.01, unit="m^2", label="area of member BC")
    y = p.variable("y", lower=1, upper=3, unit="m", label="height of joint C")
    p.minimize(x1 * ca.sqrt(16 + y**2) + x2 * ca.sqrt(1 + y**2), name="volume", unit="m^3")
    s1 = 20e3 * ca.sqrt(16 + y**2) / (y * x1)
    s2 = 80e3 * ca.sqrt(1 + y**2) / (y * x2)
    return s1, s2


def two_bar_truss(p):
    """Two-bar truss, minimum volume under a stress limit (two stress constraints).

    Deb, Pratap & Moitra (2000) in SI units (forces in N, stresses in Pa): the members carry
    20e3*sqrt(16+y^2)/(y*x1) and 80e3*sqrt(1+y^2)/(y*x2), each at most S = 1e8 Pa. At the
    optimum both stresses are at the limit, so V(y) = (400e3 + 100e3*y^2)/(y*S), minimal at
    y = 2: V* = 400e3/S = 0.004 m^3 with x1 = sqrt(20)*1e-4, x2 = sqrt(5)*4e-4 -- the left end
    400/S_max of the reference Pareto front of pymoo's Truss2D (kN, kPa).
    """
    s1, s2 = _two_bar_stresses(p)
    p.subject_to(s1 <= _S_MAX, name="stress_AC")
    p.subject_to(s2 <= _S_MAX, name="stress_BC")


def two_bar_truss_fmax(p):
    """Two-bar truss with the stress limit written naturally as one ``fmax`` constraint.

    The same problem as ``two_bar_truss``, declared the way issue 13 reports it:
    ``p.subject_to(ca.fmax(s1, s2) <= 1e8)``.
    """
    s1, s2 = _two_bar_stresses(p)
    p.subject_to(ca.fmax(s1, s2) <= _S_MAX, name="max_stress")


_TRUSS = dict(x0=(0.005, 0.005, 2), fstar=400e3 / _S_MAX, xstar=(sqrt(20) * 1e-4, sqrt(5) * 4e-4, 2), n=3,
              digits=EXACT, source="Deb, Pratap & Moitra (2000), Mechanical component design for multiple "
              "objectives using elitist non-dominated sorting GA, PPSN VI (LNCS 1917); pymoo Truss2D; "
              "optimum derived in closed form")
case("two_bar_truss", two_bar_truss, m=2, notes="no standard start: the centre of the bounds", **_TRUSS)
case("two_bar_truss_fmax", two_bar_truss_fmax, m=1, tags=("nonsmooth", "issue-13"),
     notes="no standard start: the centre of the bounds; the issue's fmax truss", **_TRUSS)


_CANTILEVER_C = (61, 37, 19, 7, 1)
_CANTILEVER_S = sum(c**0.25 for c in _CANTILEVER_C)


def cantilever_beam(p):
    """Stepped cantilever beam of five square hollow sections, minimum weight under a tip-deflection limit.

    ``f = 0.0624 sum x_i`` with ``61/x1^3 + 37/x2^3 + 19/x3^3 + 7/x4^3 + 1/x5^3 <= 1``. The KKT
    conditions give x_i = c_i^(1/4) S^(1/3), S = sum c_i^(1/4), and f* = 0.0624 S^(4/3) =
    1.33995636...; the best-known 1.3400 at x = (6.0089, 5.3049, 4.5023, 3.5077, 2.1504) of
    Gandomi, Yang & Alavi (2013, Engineering with Computers 29:17-35) agrees to its digits.
    """
    x = variables(p, 5, lower=0.01, upper=100)
    p.minimize(0.0624 * sum(x), name="weight")
    p.subject_to(sum(c / xi**3 for c, xi in zip(_CANTILEVER_C, x)) <= 1, name="deflection")


case("cantilever_beam", cantilever_beam, x0=centre((0.01,) * 5, (100,) * 5), fstar=0.0624 * _CANTILEVER_S ** (4 / 3),
     xstar=tuple(c**0.25 * _CANTILEVER_S ** (1 / 3) for c in _CANTILEVER_C), n=5, m=1, digits=EXACT,
     source="Fleury & Braibant (1986), Structural optimization: a new dual method using mixed variables, "
            "IJNME 23:409-428; optimum derived in closed form",
     notes="no standard start: the centre of the bounds")


# -- CEC 2020 real-world problems (best-known f*, no published x*) --------------------------
def cec(name, declare, number, lower, upper, fstar, m, tags=(), notes=""):
    case(name, declare, x0=centre(lower, upper), fstar=fstar, n=len(lower), m=m, digits=11, tags=tags,
         source=f"{CEC20}, problem RC{number:02d} (cec20_func.m, Cal_par.m); f* from Table 3",
         notes=("no standard start: the centre of the bounds. " + notes).strip())


_RC15 = ((2.6, 0.7, 17, 7.3, 7.3, 2.9, 5), (3.6, 0.8, 28, 8.3, 8.3, 3.9, 5.5))


def speed_reducer(p):
    """Weight of a speed reducer (Golinski's problem), 7 variables, 11 constraints."""
    x1, x2, x3, x4, x5, x6, x7 = variables(p, 7, *_RC15)
    p.minimize(0.7854 * x1 * x2**2 * (3.3333 * x3**2 + 14.9334 * x3 - 43.0934) - 1.508 * x1 * (x6**2 + x7**2)
               + 7.477 * (x6**3 + x7**3) + 0.7854 * (x4 * x6**2 + x5 * x7**2), name="weight")
    p.subject_to(x1 * x2**2 * x3 >= 27, name="bending")
    p.subject_to(x1 * x2**2 * x3**2 >= 397.5, name="contact_stress")
    p.subject_to(x2 * x6**4 * x3 / x4**3 >= 1.93, name="shaft1_deflection")
    p.subject_to(x2 * x7**4 * x3 / x5**3 >= 1.93, name="shaft2_deflection")
    p.subject_to(10 / x6**3 * ca.sqrt(16.91e6 + (745 * x4 / (x2 * x3)) ** 2) <= 1100, name="shaft1_stress")
    p.subject_to(10 / x7**3 * ca.sqrt(157.5e6 + (745 * x5 / (x2 * x3)) ** 2) <= 850, name="shaft2_stress")
    p.subject_to(x2 * x3 <= 40, name="space")
    p.subject_to(x1 / x2 >= 5, name="width_min")
    p.subject_to(x1 / x2 <= 12, name="width_max")
    p.subject_to(1.5 * x6 - x4 + 1.9 <= 0, name="shaft1_design")
    p.subject_to(1.1 * x7 - x5 + 1.9 <= 0, name="shaft2_design")


cec("speed_reducer", speed_reducer, 15, *_RC15, fstar=2994.4244658, m=11)

_RC17 = ((0.05, 0.25, 2.0), (2, 1.3, 15.0))


def tension_compression_spring(p):
    """Weight of a tension/compression spring: wire diameter, coil diameter, active coils."""
    d, D, N = variables(p, 3, *_RC17)
    p.minimize(d**2 * D * (N + 2), name="weight")
    p.subject_to(1 - D**3 * N / (71785 * d**4) <= 0, name="deflection")
    p.subject_to((4 * D**2 - d * D) / (12566 * (D * d**3 - d**4)) + 1 / (5108 * d**2) - 1 <= 0, name="shear")
    p.subject_to(1 - 140.45 * d / (D**2 * N) <= 0, name="surge_frequency")
    p.subject_to((d + D) / 1.5 - 1 <= 0, name="outer_diameter")


cec("tension_compression_spring", tension_compression_spring, 17, *_RC17, fstar=0.012665232788, m=4,
    notes="cec20_func.m declares 4 constraints (Table 3 lists 3)")

_RC18 = ((0, 0, 10, 10), (99, 99, 200, 200))


def pressure_vessel(p):
    """Cost of a cylindrical pressure vessel: shell and head thicknesses, radius, length (continuous)."""
    ts, th, r, length = variables(p, 4, *_RC18)
    p.minimize(0.6224 * ts * r * length + 1.7781 * th * r**2 + 3.1661 * ts**2 * length + 19.84 * ts**2 * r,
               name="cost")
    p.subject_to(-ts + 0.0193 * r <= 0, name="shell_thickness")
    p.subject_to(-th + 0.00954 * r <= 0, name="head_thickness")
    p.subject_to(-pi * r**2 * length - 4 / 3 * pi * r**3 + 1296000 <= 0, name="volume")
    p.subject_to(length - 240 <= 0, name="length")


cec("pressure_vessel", pressure_vessel, 18, *_RC18, fstar=5885.3327736, m=4,
    notes="continuous thicknesses in [0, 99] (cec20_func.m rounds them to multiples of 0.0625; its Table 3 "
          "value 5885.3327736 is the continuous optimum)")

_RC19 = ((0.125, 0.1, 0.1, 0.1), (2, 10, 10, 2))


def welded_beam(p):
    """Cost of a welded beam: weld size and length, bar height and thickness."""
    x1, x2, x3, x4 = variables(p, 4, *_RC19)
    P, L, delta_max, E, G, tau_max, sigma_max = 6000, 14, 0.25, 30e6, 12e6, 13600, 30000
    p.minimize(1.10471 * x1**2 * x2 + 0.04811 * x3 * x4 * (14 + x2), name="cost")
    Pc = 4.013 * E * ca.sqrt(x3**2 * x4**6 / 30) / L**2 * (1 - x3 / (2 * L) * sqrt(E / (4 * G)))
    sigma = 6 * P * L / (x4 * x3**2)
    delta = 6 * P * L**3 / (E * x3**2 * x4)
    J = 2 * (sqrt(2) * x1 * x2 * (x2**2 / 4 + (x1 + x3) ** 2 / 4))
    R = ca.sqrt(x2**2 / 4 + (x1 + x3) ** 2 / 4)
    M = P * (L + x2 / 2)
    tau2 = M * R / J
    tau1 = P / (sqrt(2) * x1 * x2)
    tau = ca.sqrt(tau1**2 + 2 * tau1 * tau2 * x2 / (2 * R) + tau2**2)
    p.subject_to(tau - tau_max <= 0, name="shear_stress")
    p.subject_to(sigma - sigma_max <= 0, name="bending_stress")
    p.subject_to(x1 - x4 <= 0, name="weld_thickness")
    p.subject_to(delta - delta_max <= 0, name="deflection")
    p.subject_to(P - Pc <= 0, name="buckling")


cec("welded_beam", welded_beam, 19, *_RC19, fstar=1.6702177263, m=5,
    notes="the CEC 2020 variant (deflection 6PL^3/(E x3^2 x4)); Coello's variant has f* = 1.7249")

_RC20 = ((0, 0), (1, 1))


def three_bar_truss(p):
    """Volume of a three-bar truss under stress limits (member areas, normalised units)."""
    x1, x2 = variables(p, 2, *_RC20)
    p.minimize((2 * sqrt(2) * x1 + x2) * 100, name="volume")
    p.subject_to((sqrt(2) * x1 + x2) / (sqrt(2) * x1**2 + 2 * x1 * x2) * 2 - 2 <= 0, name="stress_1")
    p.subject_to(x2 / (sqrt(2) * x1**2 + 2 * x1 * x2) * 2 - 2 <= 0, name="stress_2")
    p.subject_to(1 / (sqrt(2) * x2 + x1) * 2 - 2 <= 0, name="stress_3")


cec("three_bar_truss", three_bar_truss, 20, *_RC20, fstar=263.89584338, m=3,
    notes="the stresses divide by the areas, undefined at the lower bounds 0")

_RC29 = ((20, 1, 20, 0.1), (50, 10, 50, 60))


def gas_transmission_compressor(p):
    """Cost of a gas transmission compressor station (pipe length, pressure ratio, diameter, speed ratio)."""
    x1, x2, x3, x4 = variables(p, 4, *_RC29)
    p.minimize(8.61e5 * x1**0.5 * x2 * x3 ** (-2 / 3) * x4 ** (-1 / 2) + 3.69e4 * x3 + 7.72e8 / x1 * x2**0.219
               - 765.43e6 / x1, name="cost")
    p.subject_to(x4 / x2**2 + 1 / x2**2 - 1 <= 0)


cec("gas_transmission_compressor", gas_transmission_compressor, 29, *_RC29, fstar=2964895.4173, m=1,
    tags=("badly-scaled",))

_RC31 = ((12,) * 4, (60,) * 4)


def gear_train(p):
    """Gear train ratio error, continuous tooth numbers: (1/6.931 - x1 x2/(x3 x4))^2."""
    x1, x2, x3, x4 = variables(p, 4, *_RC31)
    p.minimize((1 / 6.931 - x1 * x2 / (x3 * x4)) ** 2, name="ratio_error")


cec("gear_train", gear_train, 31, *_RC31, fstar=0.0, m=0,
    notes="continuous relaxation of integer tooth numbers: f* = 0 on a 3-dimensional manifold (solved = "
          "f <= 1e-8)")
