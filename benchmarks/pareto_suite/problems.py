"""The multi-objective suite: published problems declared with ``od.Problem``, their analytic fronts
and the NumPy forms pymoo evaluates.

Every problem is minimised in every objective (as published). ``front(n)`` returns about ``n``
points of the exact Pareto front (minimisation form), from the published closed form; where the
closed form describes a curve that constraints cut, the curve is sampled densely and the feasible
non-dominated samples are kept, which is the exact front up to the sampling step.

=============  ====  ===  ===  =====================================================================
problem         n     k    m   front
=============  ====  ===  ===  =====================================================================
``zdt1``        30    2    0   convex, f2 = 1 - sqrt(f1)
``zdt2``        30    2    0   concave, f2 = 1 - f1^2
``zdt3``        30    2    0   five disconnected pieces
``dtlz2``       12    3    0   the unit sphere's positive octant
``bnh``          2    2    2   two smooth pieces (Binh and Korn)
``tnk``          2    2    2   disconnected pieces of a wavy constraint boundary
``constr``       2    2    2   two pieces, one on each constraint
``cf2``         10    2    1   three disconnected pieces of f2 = 1 - sqrt(f1), cut by the constraint
``c2dtlz2-2``   11    2    1   three disconnected arcs of the unit circle (ends and middle)
``c2dtlz2``     12    3    1   four disconnected patches of the sphere (corners and centre)
``truss2d``      3    2    1   two pieces; the stress objective is a max() of two stresses
=============  ====  ===  ===  =====================================================================
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import casadi as ca
import numpy as np

import optdesign as od


@dataclass(frozen=True)
class SuiteProblem:
    """A suite problem: its declaration, exact front, pymoo form and source."""

    name: str
    build: Callable[[], od.Problem]
    front: Callable[[int], np.ndarray]
    pymoo: Callable[[], object]
    source: str
    notes: str = ""


def _nondominated(F) -> np.ndarray:
    from optdesign.results import nondominated_mask

    F = np.asarray(F, float)
    return F[nondominated_mask(F)]


# -- ZDT (Zitzler, Deb and Thiele 2000) --------------------------------------------------------
ZDT = ("E. Zitzler, K. Deb, L. Thiele (2000), Comparison of multiobjective evolutionary algorithms: "
       "empirical results, Evolutionary Computation 8(2), 173-195")
ZDT3_PIECES = ((0.0, 0.0830015349), (0.1822287280, 0.2577623634), (0.4093136748, 0.4538821041),
               (0.6183967944, 0.6525117038), (0.8233317983, 0.8518328654))


def zdt(which: int, n: int = 30) -> od.Problem:
    """ZDT1, ZDT2 or ZDT3 with ``n`` variables in [0, 1]."""
    p = od.Problem(f"zdt{which}", description=f"ZDT{which} (Zitzler, Deb and Thiele 2000)")
    x = [p.variable(f"x{i + 1}", 0.0, 1.0) for i in range(n)]
    f1 = x[0]
    g = 1 + 9.0 / (n - 1) * sum(x[1:])
    if which == 1:
        h = 1 - ca.sqrt(f1 / g)
    elif which == 2:
        h = 1 - (f1 / g) ** 2
    else:
        h = 1 - ca.sqrt(f1 / g) - (f1 / g) * ca.sin(10 * math.pi * f1)
    p.minimize(f1, name="f1")
    p.minimize(g * h, name="f2")
    return p


def zdt_front(which: int):
    def front(n: int) -> np.ndarray:
        if which == 3:   # the published pieces of f1 where 1 - sqrt(f1) - f1 sin(10 pi f1) is non-dominated
            f1 = np.concatenate([np.linspace(a, b, max(2, n // 5)) for a, b in ZDT3_PIECES])
            return np.c_[f1, 1 - np.sqrt(f1) - f1 * np.sin(10 * np.pi * f1)]
        f1 = np.linspace(0.0, 1.0, n)
        return np.c_[f1, 1 - np.sqrt(f1) if which == 1 else 1 - f1**2]
    return front


def _pymoo_named(name: str, **kw):
    def make():
        from pymoo.problems import get_problem

        return get_problem(name, **kw)
    return make


# -- DTLZ2 (Deb, Thiele, Laumanns and Zitzler 2005) -------------------------------------------
DTLZ = ("K. Deb, L. Thiele, M. Laumanns, E. Zitzler (2005), Scalable test problems for evolutionary "
        "multiobjective optimization, in Evolutionary Multiobjective Optimization, Springer, 105-145")


def _dtlz2_objectives(x, m: int):
    g = sum((xi - 0.5) ** 2 for xi in x[m - 1:])
    f = []
    for i in range(m):
        v = 1 + g
        for j in range(m - 1 - i):
            v = v * ca.cos(x[j] * math.pi / 2)
        if i > 0:
            v = v * ca.sin(x[m - 1 - i] * math.pi / 2)
        f.append(v)
    return f


def dtlz2(m: int = 3, n: int = 12) -> od.Problem:
    """DTLZ2 with ``m`` objectives and ``n`` variables in [0, 1] (k = n - m + 1 = 10)."""
    p = od.Problem(f"dtlz2", description="DTLZ2 (Deb, Thiele, Laumanns and Zitzler 2005)")
    x = [p.variable(f"x{i + 1}", 0.0, 1.0) for i in range(n)]
    for i, fi in enumerate(_dtlz2_objectives(x, m)):
        p.minimize(fi, name=f"f{i + 1}")
    return p


def sphere_front(n: int, m: int = 3) -> np.ndarray:
    """About ``n`` points of the unit sphere's positive orthant: evenly spaced angles for two
    objectives, a Das-Dennis lattice projected onto the sphere for three."""
    if m == 2:
        a = np.linspace(0.0, math.pi / 2, n)
        return np.c_[np.cos(a), np.sin(a)]
    from deap.tools import uniform_reference_points

    p = 1
    while math.comb(p + m, m - 1) <= n:
        p += 1
    W = np.asarray(uniform_reference_points(m, p), float)
    return W / np.linalg.norm(W, axis=1, keepdims=True)


# -- C2-DTLZ2 (Jain and Deb 2014) -------------------------------------------------------------
C2DTLZ2 = ("H. Jain, K. Deb (2014), An evolutionary many-objective optimization algorithm using "
           "reference-point based nondominated sorting approach, Part II: handling constraints and extending "
           "to an adaptive approach, IEEE Transactions on Evolutionary Computation 18(4), 602-622")
C2_RADIUS = {2: 0.2, 3: 0.4}    # Jain and Deb's r for two and three objectives


def _c2_terms(f, r):
    m = len(f)
    terms = [(f[i] - 1) ** 2 + sum(f[j] ** 2 for j in range(m) if j != i) - r**2 for i in range(m)]
    terms.append(sum((fi - 1 / math.sqrt(m)) ** 2 for fi in f) - r**2)
    return terms


def c2dtlz2(m: int = 3) -> od.Problem:
    """C2-DTLZ2 with ``m`` objectives and ``m + 9`` variables: DTLZ2 with the feasible front cut to
    ``m + 1`` patches (around each corner and the centre) by ``min(terms) <= 0``."""
    n, r = m + 9, C2_RADIUS[m]
    p = od.Problem("c2dtlz2" if m == 3 else f"c2dtlz2-{m}", description=f"C2-DTLZ2 (Jain and Deb 2014), r = {r}")
    x = [p.variable(f"x{i + 1}", 0.0, 1.0) for i in range(n)]
    f = _dtlz2_objectives(x, m)
    for i, fi in enumerate(f):
        p.minimize(fi, name=f"f{i + 1}")
    terms = _c2_terms(f, r)
    smallest = terms[0]
    for t in terms[1:]:
        smallest = ca.fmin(smallest, t)
    p.subject_to(smallest <= 0, name="c")
    return p


def c2dtlz2_front(m: int):
    def front(n: int) -> np.ndarray:
        """The unit sphere's octant sampled densely, its feasible points, non-dominated."""
        F = sphere_front((40 if m == 3 else 20) * n, m)
        keep = np.min(np.array(_c2_terms(list(F.T), C2_RADIUS[m])), axis=0) <= 0
        return _nondominated(F[keep])
    return front


# -- Binh and Korn 1997 -----------------------------------------------------------------------
BNH = ("T. T. Binh, U. Korn (1997), MOBES: a multiobjective evolution strategy for constrained optimization "
       "problems, Proc. 3rd Int. Conf. on Genetic Algorithms (Mendel 97), 176-182")


def bnh() -> od.Problem:
    from problems.binh_korn import build

    return build()


def bnh_front(n: int) -> np.ndarray:
    """x = y in [0, 3], then y = 3 with x in [3, 5] (the Pareto set), sampled evenly in f1."""
    t = np.linspace(0.0, 3.0, n)
    s = np.linspace(3.0, 5.0, n)
    return np.vstack([np.c_[8 * t**2, 2 * (t - 5) ** 2], np.c_[4 * s**2 + 36, (s - 5) ** 2 + 4]])


# -- TNK (Tanaka et al. 1995) -----------------------------------------------------------------
TNK = ("M. Tanaka, H. Watanabe, Y. Furukawa, T. Tanino (1995), GA-based decision support system for "
       "multicriteria optimization, Proc. IEEE Int. Conf. on Systems, Man and Cybernetics 2, 1556-1561; "
       "as in K. Deb (2001), Multi-objective optimization using evolutionary algorithms, Wiley")


def tnk() -> od.Problem:
    """TNK; ``atan(x1 / x2)`` is written ``atan2(x1, x2)``, the same angle for x2 > 0 and defined at x2 = 0."""
    p = od.Problem("tnk", description="TNK (Tanaka et al. 1995)")
    x1 = p.variable("x1", 0.0, math.pi)
    x2 = p.variable("x2", 0.0, math.pi)
    p.minimize(x1, name="f1")
    p.minimize(x2, name="f2")
    p.subject_to(x1**2 + x2**2 - 1 - 0.1 * ca.cos(16 * ca.atan2(x1, x2)) >= 0, name="c1")
    p.subject_to((x1 - 0.5) ** 2 + (x2 - 0.5) ** 2 <= 0.5, name="c2")
    return p


def tnk_front(n: int) -> np.ndarray:
    """The boundary of c1 (r^2 = 1 + 0.1 cos 16 theta, theta = atan(x1/x2)) sampled densely, its
    points within c2, non-dominated."""
    th = np.linspace(0.0, math.pi / 2, 50 * n)
    r = np.sqrt(1 + 0.1 * np.cos(16 * th))
    x1, x2 = r * np.sin(th), r * np.cos(th)
    ok = (x1 - 0.5) ** 2 + (x2 - 0.5) ** 2 <= 0.5
    return _nondominated(np.c_[x1, x2][ok])


# -- CONSTR (Deb 2001) ------------------------------------------------------------------------
CONSTR = ("K. Deb (2001), Multi-objective optimization using evolutionary algorithms, Wiley; and K. Deb, "
          "A. Pratap, S. Agarwal, T. Meyarivan (2002), A fast and elitist multiobjective genetic algorithm: "
          "NSGA-II, IEEE Transactions on Evolutionary Computation 6(2), 182-197 (problem CONSTR)")


def constr() -> od.Problem:
    p = od.Problem("constr", description="CONSTR (Deb 2001)")
    x1 = p.variable("x1", 0.1, 1.0)
    x2 = p.variable("x2", 0.0, 5.0)
    p.minimize(x1, name="f1")
    p.minimize((1 + x2) / x1, name="f2")
    p.subject_to(x2 + 9 * x1 >= 6, name="g1")
    p.subject_to(-x2 + 9 * x1 >= 1, name="g2")
    return p


def constr_front(n: int) -> np.ndarray:
    """x2 = 6 - 9 x1 for x1 in [7/18, 2/3] (g1 active), then x2 = 0 for x1 in [2/3, 1]."""
    a = np.linspace(7 / 18, 2 / 3, n)
    b = np.linspace(2 / 3, 1.0, n)
    return np.vstack([np.c_[a, (7 - 9 * a) / a], np.c_[b, 1 / b]])


# -- CF2 (Zhang et al. 2009, CEC 2009) --------------------------------------------------------
CF2 = ("Q. Zhang, A. Zhou, S. Zhao, P. N. Suganthan, W. Liu, S. Tiwari (2009), Multiobjective optimization "
       "test instances for the CEC 2009 special session and competition, Technical Report CES-487, University "
       "of Essex (problem CF2)")


def cf2(n: int = 10) -> od.Problem:
    """CF2. The published constraint ``t / (1 + exp(4 |t|)) >= 0`` is written ``t >= 0`` (the
    denominator is positive: the same feasible set, without the kink of ``|t|``)."""
    p = od.Problem("cf2", description="CF2 (CEC 2009)")
    x = [p.variable("x1", 0.0, 1.0)] + [p.variable(f"x{j}", -1.0, 1.0) for j in range(2, n + 1)]
    odd = [j for j in range(2, n + 1) if j % 2 == 1]
    even = [j for j in range(2, n + 1) if j % 2 == 0]
    a = 6 * math.pi * x[0]
    f1 = x[0] + 2.0 / len(odd) * sum((x[j - 1] - ca.sin(a + j * math.pi / n)) ** 2 for j in odd)
    f2 = 1 - ca.sqrt(x[0]) + 2.0 / len(even) * sum((x[j - 1] - ca.cos(a + j * math.pi / n)) ** 2 for j in even)
    p.minimize(f1, name="f1")
    p.minimize(f2, name="f2")
    t = f2 + ca.sqrt(f1) - ca.sin(2 * math.pi * (ca.sqrt(f1) - f2 + 1)) - 1     # N = 2
    p.subject_to(t >= 0, name="t")
    return p


def cf2_front(n: int) -> np.ndarray:
    """f2 = 1 - sqrt(f1) where t = -sin(4 pi sqrt f1) >= 0: f1 in {0} U [1/16, 1/4] U [9/16, 1]."""
    pieces = [np.array([0.0]), np.linspace(1 / 16, 1 / 4, n // 2), np.linspace(9 / 16, 1.0, n // 2)]
    f1 = np.concatenate(pieces)
    return np.c_[f1, 1 - np.sqrt(f1)]


# -- two-bar truss (Deb and Srinivasan 2006) --------------------------------------------------
TRUSS = ("K. Deb, A. Srinivasan (2006), Innovization: innovating design principles through optimization, "
         "Proc. GECCO 2006, 1629-1636 (two-bar truss); front as derived there and in pymoo's Truss2D")
A_MAX, S_MAX = 0.01, 1e5


def truss2d() -> od.Problem:
    """Volume (m^3) against the larger member stress (kPa) of the two-bar truss, stress <= 1e5 kPa."""
    p = od.Problem("truss2d", description="two-bar truss (Deb and Srinivasan 2006)")
    x1 = p.variable("x1", 0.0, A_MAX, unit="m^2", label="area of member AC")
    x2 = p.variable("x2", 0.0, A_MAX, unit="m^2", label="area of member BC")
    y = p.variable("y", 1.0, 3.0, unit="m", label="height of C")
    s_ac = 20 * ca.sqrt(16 + y**2) / (y * x1)
    s_bc = 80 * ca.sqrt(1 + y**2) / (y * x2)
    stress = ca.fmax(s_ac, s_bc)
    p.minimize(x1 * ca.sqrt(16 + y**2) + x2 * ca.sqrt(1 + y**2), name="volume", unit="m^3")
    p.minimize(stress, name="stress", unit="kPa")
    p.subject_to(stress <= S_MAX, name="stress_limit")
    return p


def truss2d_front(n: int) -> np.ndarray:
    """Part A: y = 2, both members at the same stress, S = 400 / V for V up to 2 sqrt(5) A_max
    (x2 at its bound); part B: x2 = A_max, y and x1 as in Deb and Srinivasan's derivation, up to the
    volume of (x1(3), A_max, 3)."""
    T = 2 * math.sqrt(5) * A_MAX
    va = np.linspace(400 / S_MAX, T, n)

    def y_of(v):
        return np.sqrt(3200 * v**2 + 40 * v * np.sqrt(6400 * v**2 - 12) - 4)

    y3, x1_3 = 3.0, 0.0025 * math.sqrt((16 + 9) / (1 + 9))
    v_max = x1_3 * math.sqrt(16 + y3**2) + A_MAX * math.sqrt(1 + y3**2)
    vb = np.linspace(T, v_max, n)
    yb = y_of(vb)
    return np.vstack([np.c_[va, 400 / va], np.c_[vb, (4 + yb**2) / (A_MAX * yb) / vb]])


# -- pymoo forms of the problems pymoo does not ship ------------------------------------------
def _pymoo_constr():
    from pymoo.core.problem import Problem

    class CONSTR(Problem):
        def __init__(self):
            super().__init__(n_var=2, n_obj=2, n_ieq_constr=2, xl=np.array([0.1, 0.0]), xu=np.array([1.0, 5.0]))

        def _evaluate(self, X, out, *args, **kwargs):
            x1, x2 = X[:, 0], X[:, 1]
            out["F"] = np.c_[x1, (1 + x2) / x1]
            out["G"] = np.c_[6 - x2 - 9 * x1, 1 + x2 - 9 * x1]

    return CONSTR()


def _pymoo_cf2(n: int = 10):
    from pymoo.core.problem import Problem

    class CF2(Problem):
        def __init__(self):
            super().__init__(n_var=n, n_obj=2, n_ieq_constr=1, xl=np.r_[0.0, -np.ones(n - 1)], xu=np.ones(n))

        def _evaluate(self, X, out, *args, **kwargs):
            j = np.arange(2, n + 1)
            a = 6 * np.pi * X[:, :1] + j * np.pi / n
            odd, even = j % 2 == 1, j % 2 == 0
            y_odd = X[:, 1:][:, odd] - np.sin(a[:, odd])
            y_even = X[:, 1:][:, even] - np.cos(a[:, even])
            f1 = X[:, 0] + 2.0 / odd.sum() * np.sum(y_odd**2, axis=1)
            f2 = 1 - np.sqrt(X[:, 0]) + 2.0 / even.sum() * np.sum(y_even**2, axis=1)
            t = f2 + np.sqrt(f1) - np.sin(2 * np.pi * (np.sqrt(f1) - f2 + 1)) - 1
            out["F"] = np.c_[f1, f2]
            out["G"] = -t / (1 + np.exp(4 * np.abs(t)))    # as published (<= 0 feasible in pymoo)

    return CF2()


def _pymoo_truss():
    from pymoo.problems.multi.truss2d import Truss2D

    return Truss2D()


def _pymoo_bnh():
    from pymoo.problems.multi.bnh import BNH as PymooBNH

    return PymooBNH()


SUITE: dict[str, SuiteProblem] = {p.name: p for p in [
    SuiteProblem("zdt1", lambda: zdt(1), zdt_front(1), _pymoo_named("zdt1"), ZDT),
    SuiteProblem("zdt2", lambda: zdt(2), zdt_front(2), _pymoo_named("zdt2"), ZDT),
    SuiteProblem("zdt3", lambda: zdt(3), zdt_front(3), _pymoo_named("zdt3"), ZDT,
                 notes="front pieces as published by Zitzler et al."),
    SuiteProblem("dtlz2", dtlz2, sphere_front, _pymoo_named("dtlz2", n_var=12, n_obj=3), DTLZ),
    SuiteProblem("bnh", bnh, bnh_front, _pymoo_bnh, BNH),
    SuiteProblem("tnk", tnk, tnk_front, _pymoo_named("tnk"), TNK),
    SuiteProblem("constr", constr, constr_front, _pymoo_constr, CONSTR),
    SuiteProblem("cf2", cf2, cf2_front, _pymoo_cf2, CF2),
    SuiteProblem("c2dtlz2-2", lambda: c2dtlz2(2), c2dtlz2_front(2), _pymoo_named("c2dtlz2", n_var=11, n_obj=2),
                 C2DTLZ2, notes="two objectives: three arcs of the quarter circle"),
    SuiteProblem("c2dtlz2", c2dtlz2, c2dtlz2_front(3), _pymoo_named("c2dtlz2", n_var=12, n_obj=3), C2DTLZ2),
    SuiteProblem("truss2d", truss2d, truss2d_front, _pymoo_truss, TRUSS,
                 notes="the stress objective is max(sigma_AC, sigma_BC), also in the constraint"),
]}
