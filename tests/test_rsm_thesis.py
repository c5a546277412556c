"""Thesis Chapter 3 checks: the Box-Behnken refit of Eqs. (3.14)-(3.17), the surrogate optimum,
adjusted R² (Eq. 3.9) and the D-criterion |XᵀX| of the 27-run design."""
import itertools

import casadi as ca
import numpy as np
import pytest

import optdesign as od
from problems.crosstube_sea import THESIS, build, surfaces

RESPONSES = ("SEA", "mct", "delta", "n")
NAMES = ["x1", "x2", "x3", "x4"]
BBD_DET_THESIS = 3.305e12  # Section 3.7.1, Minitab, "in its own scaling"


def _true_coefficients():
    """Coefficients of Eqs. (3.14)-(3.17) read off the module's polynomials by exact derivatives at 0."""
    x = ca.SX.sym("x", 4)
    out = {}
    for name, f in zip(RESPONSES, surfaces(x[0], x[1], x[2], x[3])):
        H, g = ca.hessian(f, x)
        F = ca.Function("F", [x], [f, g, H])
        f0, g0, H0 = (np.array(v, float) for v in F(np.zeros(4)))
        c = {"1": float(f0.ravel()[0])}
        for i in range(4):
            c[NAMES[i]] = float(g0.ravel()[i])
            c[f"{NAMES[i]}^2"] = H0[i, i] / 2
        for i, j in itertools.combinations(range(4), 2):
            c[f"{NAMES[i]}*{NAMES[j]}"] = H0[i, j]
        out[name] = c
    return out


@pytest.fixture(scope="module")
def bbd_fits():
    p = build()
    d = od.doe.design(p, "bbd", center=3)  # pydoe bbdesign(4, center=3) on the Chapter 3 bounds
    ys = dict(zip(RESPONSES, surfaces(*d.points.T)))
    return d, {k: od.rsm.fit(d, y, model="quadratic", response=k) for k, y in ys.items()}


def test_design_is_the_27_run_bbd_on_chapter3_bounds(bbd_fits):
    d, _ = bbd_fits
    assert len(d) == 27 and d.names == NAMES
    assert sorted(set(np.round(1000 * d.points[:, 0], 9))) == [30.0, 37.0, 44.0]
    assert sorted(set(np.round(1000 * d.points[:, 1], 9))) == [2.0, 5.0, 8.0]


@pytest.mark.parametrize("response", RESPONSES)
def test_refit_recovers_coefficients_with_r2_one(bbd_fits, response):
    d, fits = bbd_fits
    fit, true = fits[response], _true_coefficients()[response]
    assert fit.r2 == pytest.approx(1.0, abs=1e-12)
    assert fit.r2_adj == pytest.approx(1.0, abs=1e-11)
    # Compare each term's contribution over the design range: the thesis's zero terms come back
    # as rounding noise only, the printed ones to ~1e-9 relative.
    span = np.max(np.abs(d.points), axis=0)
    yscale = np.max(np.abs(fit.y))
    for term, est in fit.coefficients.items():
        e = od.rsm.parse_term(term, NAMES)
        size = float(np.prod(span ** np.array(e)))
        assert abs(est - true[term]) * size <= 1e-10 * yscale, (term, est, true[term])
        if true[term] != 0:
            assert est == pytest.approx(true[term], rel=1e-8)


def test_adjusted_r2_is_eq_3_9():
    # The thesis prints R² and R²-adj for the 27-run, 15-term fits (Section 3.7.1); Eq. (3.9) with
    # s = 27, p = 15 reproduces each R²-adj from its R² to the printed 0.01 %.
    for r2, r2adj in [(0.9486, 0.8886), (0.9667, 0.9278), (0.9988, 0.9974)]:
        assert od.rsm.adjusted_r2(r2, 27, 15) == pytest.approx(r2adj, abs=1.5e-4)


def test_surrogate_from_expression_has_the_crosstube_optimum(bbd_fits):
    d, fits = bbd_fits
    s = od.Problem("crosstube-rsm")
    x = [s.variable(v.name, v.lower, v.upper, unit=v.unit) for v in build().variables]
    s.maximize(fits["SEA"].expression(x), name="SEA")
    s.subject_to(fits["mct"].expression(x) <= 9.06, name="mass")
    s.subject_to(fits["delta"].expression(x) <= 0.350, name="delta_max")
    s.subject_to(fits["n"].expression(x) <= 3.5, name="n_max")
    ours = od.multistart(s, starts=20, seed=0, history=False)
    ref = od.multistart(build(), starts=20, seed=0, history=False)
    assert ours.best.success and ref.best.success
    for k in NAMES:
        assert ours.best.x[k] == pytest.approx(ref.best.x[k], rel=1e-6, abs=1e-9)
    assert ours.best.f == pytest.approx(ref.best.f, rel=1e-8)
    # and both sit at the Table 3.2 optimum (37.6, 2.0, 30.0, 2.0) mm, printed to 0.1 mm
    np.testing.assert_allclose([1000 * ours.best.x[k] for k in NAMES], THESIS["x_mm"], atol=0.05)
    assert ours.best.f == pytest.approx(THESIS["SEA"], rel=2e-3)
    # the one-call flow gives the same surrogate optimum
    one = od.rsm.surrogate(build(), "bbd", center=3)
    r = od.solve(one.problem, x0=ref.best.x)
    assert r.success and r.f == pytest.approx(ref.best.f, rel=1e-8)


def test_d_criterion_of_bbd_and_d_optimal_from_the_3_4_grid():
    B = od.doe.box_behnken(4, center=3)
    det_bbd = od.doe.d_criterion(B, "quadratic")
    # independent check: numpy det of the explicitly built 27 x 15 model matrix
    cols = [np.ones(27)] + [B[:, i] for i in range(4)] + [B[:, i] ** 2 for i in range(4)] + \
        [B[:, i] * B[:, j] for i, j in itertools.combinations(range(4), 2)]
    X = np.column_stack(cols)
    assert det_bbd == pytest.approx(np.linalg.det(X.T @ X), rel=1e-10)
    # Coded units give 3.131e12 for the BBD itself, 5.3 % below the thesis's 3.305e12.
    assert det_bbd == pytest.approx(BBD_DET_THESIS, rel=0.06)
    # In metres the same design has |XᵀX| of order 1e-100, in mm 1e44: the thesis's value is coded.
    assert od.doe.d_criterion(od.doe.design(build(), "bbd", center=3).points) < 1e-90
    # Minitab's "Select Optimal Design" with the BBD's 25 distinct points as candidates (27 runs,
    # replicates allowed) exchanges one centre run for a repeated edge run; that design's
    # determinant is the thesis's figure, to its four printed digits.
    M = od.doe.d_optimal(np.unique(B, axis=0), 27, model="quadratic", seed=0)
    assert od.doe.d_criterion(M) == pytest.approx(BBD_DET_THESIS, rel=5e-4)
    rows_b, rows_m = [sorted(map(tuple, A)) for A in (B, M)]
    extra = [r for r in set(rows_m) if rows_m.count(r) > rows_b.count(r)]
    assert sum(rows_m.count(r) - rows_b.count(r) for r in extra) == 1   # one run exchanged
    assert rows_m.count((0.0,) * 4) == 2                                  # a centre run left
    D = od.doe.d_optimal(od.doe.full_factorial(3, k=4), 27, model="quadratic", seed=0)
    det_d = od.doe.d_criterion(D, "quadratic")
    assert D.shape == (27, 4) and set(np.unique(D)) <= {-1.0, 0.0, 1.0}
    assert det_d >= det_bbd and det_d >= od.doe.d_criterion(M)
