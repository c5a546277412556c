"""Binh and Korn (1997): the standard constrained bi-objective test problem, with its exact front.

    minimise f1 = 4x² + 4y²,  f2 = (x - 5)² + (y - 5)²
    subject to (x - 5)² + y² <= 25,  (x - 8)² + (y + 3)² >= 7.7,  x in [0, 5], y in [0, 3]

The Pareto set is x = y in [0, 3], then y = 3 with x in [3, 5]; the tests and the pymoo
benchmark measure fronts against :func:`true_hypervolume`.
"""
from scipy.integrate import quad

import optdesign as od

REF = (140.0, 50.0)  # hypervolume reference point used by the tests and the benchmark


def build() -> od.Problem:
    """The Binh-Korn problem (two objectives, two constraints)."""
    p = od.Problem("binh-korn", description="Binh-Korn constrained bi-objective test problem")
    x = p.variable("x", 0.0, 5.0)
    y = p.variable("y", 0.0, 3.0)
    p.minimize(4 * x**2 + 4 * y**2, name="f1")
    p.minimize((x - 5) ** 2 + (y - 5) ** 2, name="f2")
    p.subject_to((x - 5) ** 2 + y**2 <= 25, name="c1")
    p.subject_to((x - 8) ** 2 + (y + 3) ** 2 >= 7.7, name="c2")
    p.output("r2", x**2 + y**2)
    return p


def true_hypervolume(ref=REF) -> float:
    """Hypervolume of the exact front to ``ref``: the integral over f1 of (ref2 - f2(f1)),
    each branch of the Pareto set integrated in its own parameter."""
    seg1 = quad(lambda t: (ref[1] - 2 * (t - 5) ** 2) * 16 * t, 0.0, 3.0)[0]        # f1 = 8 t^2
    seg2 = quad(lambda x: (ref[1] - (x - 5) ** 2 - 4) * 8 * x, 3.0, 5.0)[0]         # f1 = 4 x^2 + 36
    return seg1 + seg2 + (ref[0] - 136.0) * (ref[1] - 4.0)
