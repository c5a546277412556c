"""Published global-optimisation test functions for surrogate and EGO studies.

Branin (Dixon & Szegö 1978; the form and constants of Surjanovic & Bingham, *Virtual Library of
Simulation Experiments*) and Hartmann-6 (Hartmann 1972, same source), each with its domain and its
published global minimum. The functions take numpy arrays or CasADi symbols, one per variable.

Two constrained problems with published optima:

* Gramacy et al. (2016), "Modeling an augmented Lagrangian for blackbox constrained optimization",
  *Technometrics* 58:1 (also Picheny et al. 2016, NeurIPS): minimise x1 + x2 on [0, 1]² subject to
  c1 = 1.5 - x1 - 2 x2 - 0.5 sin(2 pi (x1² - 2 x2)) <= 0 and c2 = x1² + x2² - 1.5 <= 0;
  f* = 0.5998 at (0.1954, 0.4044), a disconnected feasible region.
* Sasena's "new Branin" (Sasena 2002, PhD thesis, University of Michigan; Parr, Keane, Forrester &
  Holden 2012, *Eng. Optim.* 44:1147): minimise -(x1 - 10)² - (x2 - 15)² on the Branin domain
  subject to Branin(x) <= 5; f* = -268.788 at (3.273, 0.0489), on the constraint boundary.

Every builder's problem is its own simulator (``od.ego(build_branin())``, ``optdesign ego branin``).
"""
from __future__ import annotations

import math

import casadi as ca
import numpy as np

import optdesign as od

BRANIN_BOUNDS = ((-5.0, 10.0), (0.0, 15.0))
BRANIN_MIN = 0.397887  # at (-pi, 12.275), (pi, 2.275), (9.42478, 2.475)
BRANIN_ARGMIN = ((-math.pi, 12.275), (math.pi, 2.275), (9.42478, 2.475))

HARTMANN6_BOUNDS = ((0.0, 1.0),) * 6
HARTMANN6_MIN = -3.32237  # at (0.20169, 0.150011, 0.476874, 0.275332, 0.311652, 0.6573)
HARTMANN6_ARGMIN = (0.20169, 0.150011, 0.476874, 0.275332, 0.311652, 0.6573)
GRAMACY_BOUNDS = ((0.0, 1.0), (0.0, 1.0))
GRAMACY_MIN = 0.5998  # at (0.1954, 0.4044), Gramacy et al. 2016
SASENA_MIN = -268.788  # at (3.273, 0.0489), Sasena 2002 / Parr et al. 2012
_H6_ALPHA = (1.0, 1.2, 3.0, 3.2)
_H6_A = ((10, 3, 17, 3.5, 1.7, 8), (0.05, 10, 17, 0.1, 8, 14), (3, 3.5, 1.7, 10, 17, 8), (17, 8, 0.05, 10, 0.1, 14))
_H6_P = 1e-4 * np.array([[1312, 1696, 5569, 124, 8283, 5886], [2329, 4135, 8307, 3736, 1004, 9991],
                         [2348, 1451, 3522, 2883, 3047, 6650], [4047, 8828, 8732, 5743, 1091, 381]])


def _lib(x):
    return ca if isinstance(x, (ca.SX, ca.MX, ca.DM)) else np


def branin(x1, x2):
    """Branin-Hoo: ``(x2 - b x1² + c x1 - r)² + s (1 - t) cos x1 + s`` on [-5, 10] x [0, 15]."""
    b, c, r, s, t = 5.1 / (4 * math.pi ** 2), 5 / math.pi, 6.0, 10.0, 1 / (8 * math.pi)
    return (x2 - b * x1 ** 2 + c * x1 - r) ** 2 + s * (1 - t) * _lib(x1).cos(x1) + s


def hartmann6(*x):
    """Hartmann 6-D: ``-sum_i alpha_i exp(-sum_j A_ij (x_j - P_ij)²)`` on [0, 1]^6."""
    if len(x) != 6:
        raise ValueError(f"hartmann6 takes 6 variables, got {len(x)}")
    lib = _lib(x[0])
    return -sum(a * lib.exp(-sum(A[j] * (x[j] - P[j]) ** 2 for j in range(6)))
                for a, A, P in zip(_H6_ALPHA, _H6_A, _H6_P))


def build_branin() -> od.Problem:
    """Minimise Branin over its domain (three global minima of 0.397887)."""
    p = od.Problem("branin", description="Branin-Hoo test function (global minimum 0.397887)")
    x1 = p.variable("x1", *BRANIN_BOUNDS[0])
    x2 = p.variable("x2", *BRANIN_BOUNDS[1])
    p.minimize(branin(x1, x2), name="f")
    return p


def build_hartmann6() -> od.Problem:
    """Minimise Hartmann-6 over the unit cube (global minimum -3.32237)."""
    p = od.Problem("hartmann6", description="Hartmann 6-D test function (global minimum -3.32237)")
    xs = [p.variable(f"x{i + 1}", 0.0, 1.0) for i in range(6)]
    p.minimize(hartmann6(*xs), name="f")
    return p


def build_gramacy() -> od.Problem:
    """Minimise x1 + x2 subject to Gramacy et al.'s (2016) two constraints (minimum 0.5998)."""
    p = od.Problem("gramacy-constrained", description="Gramacy et al. 2016 constrained toy problem (minimum 0.5998)")
    x1 = p.variable("x1", *GRAMACY_BOUNDS[0])
    x2 = p.variable("x2", *GRAMACY_BOUNDS[1])
    p.minimize(x1 + x2, name="f")
    p.subject_to(1.5 - x1 - 2 * x2 - 0.5 * ca.sin(2 * math.pi * (x1 ** 2 - 2 * x2)) <= 0, name="c1")
    p.subject_to(x1 ** 2 + x2 ** 2 - 1.5 <= 0, name="c2")
    return p


def build_sasena() -> od.Problem:
    """Sasena's new Branin: minimise -(x1-10)² - (x2-15)² subject to Branin <= 5 (minimum -268.788)."""
    p = od.Problem("sasena-branin", description="Sasena's constrained 'new Branin' (minimum -268.788)")
    x1 = p.variable("x1", *BRANIN_BOUNDS[0])
    x2 = p.variable("x2", *BRANIN_BOUNDS[1])
    p.minimize(-(x1 - 10) ** 2 - (x2 - 15) ** 2, name="f")
    p.subject_to(branin(x1, x2) <= 5, name="branin")
    return p
