"""Designs of experiments: shapes, codings, resolution, D-optimality, natural units, errors."""
import itertools
import math

import casadi as ca
import numpy as np
import pydoe
import pytest
from hypothesis import given, settings, strategies as st, HealthCheck

import optdesign as od
from optdesign import doe
from optdesign.sampling import unit_sample


def _problem(bounds=((0.030, 0.044), (0.002, 0.008), (0.030, 0.044), (0.002, 0.008))):
    p = od.Problem("box")
    xs = [p.variable(f"x{i + 1}", lo, hi) for i, (lo, hi) in enumerate(bounds)]
    p.minimize(sum(x**2 for x in xs))
    return p


def test_box_behnken_is_pydoes_and_coded():
    B = doe.box_behnken(4, center=3)
    assert B.shape == (27, 4)
    np.testing.assert_array_equal(B, pydoe.bbdesign(4, center=3))
    assert set(np.unique(B)) == {-1.0, 0.0, 1.0}
    assert np.sum(np.all(B == 0, axis=1)) == 3
    # every pair of factors carries a 2^2 factorial with the others at 0
    for i, j in itertools.combinations(range(4), 2):
        rows = B[(B[:, [k for k in range(4) if k not in (i, j)]] == 0).all(axis=1) & (B[:, i] != 0)]
        assert sorted(map(tuple, rows[:, [i, j]])) == [(-1, -1), (-1, 1), (1, -1), (1, 1)]


@pytest.mark.parametrize("k", [0, 1, 2])
def test_box_behnken_needs_three_factors(k):
    with pytest.raises(od.InputError, match="k >= 3"):
        doe.box_behnken(k)


def test_central_composite_faces():
    ccc = doe.central_composite(3, center=(2, 2), alpha="rotatable")
    assert ccc.shape == (8 + 2 + 6 + 2, 3)
    assert np.max(np.abs(ccc)) == pytest.approx(8 ** 0.25)  # rotatable alpha = (2^k)^(1/4)
    for face in ("inscribed", "faced"):
        D = doe.central_composite(3, face=face)
        assert np.max(np.abs(D)) == pytest.approx(1.0)
    with pytest.raises(od.InputError, match="unknown face"):
        doe.central_composite(3, face="round")


def test_full_factorial_levels_in_coded_units():
    F = doe.full_factorial([3, 2, 1])
    assert F.shape == (6, 3)
    assert set(F[:, 0]) == {-1.0, 0.0, 1.0} and set(F[:, 1]) == {-1.0, 1.0} and set(F[:, 2]) == {0.0}
    assert len({tuple(r) for r in F}) == 6
    assert doe.full_factorial(3, k=4).shape == (81, 4)
    with pytest.raises(od.InputError, match="needs k"):
        doe.full_factorial(3)


def test_resolution_of_known_designs():
    assert doe.resolution(pydoe.fracfact("a b ab")) == 3
    assert doe.resolution(pydoe.fracfact("a b c abc")) == 4
    assert doe.resolution(pydoe.fracfact("a b c d abcd")) == 5
    assert doe.resolution(doe.full_factorial([2, 2, 2])) == math.inf
    # each generator word has length 5 (abcdf, abceg) but their product defg has length 4
    assert doe.resolution(pydoe.fracfact("a b c d e abcd abce")) == 4


def test_fractional_by_generator():
    H = doe.fractional_factorial("a b c abc")
    assert H.shape == (8, 4) and doe.resolution(H) == 4
    with pytest.raises(od.InputError, match="bad generator"):
        doe.fractional_factorial("a b 9")
    with pytest.raises(od.InputError, match="either generator"):
        doe.fractional_factorial("a b ab", resolution=3, k=3)


@pytest.mark.parametrize("k,res", [(k, r) for k in range(3, 11) for r in (3, 4, 5)])
def test_fractional_by_resolution_has_that_resolution(k, res):
    H = doe.fractional_factorial(resolution=res, k=k)
    assert H.shape[1] == k and set(np.unique(H)) == {-1.0, 1.0}
    assert len({tuple(r) for r in H}) == H.shape[0]  # no repeated runs
    assert doe.resolution(H) >= res
    assert math.log2(H.shape[0]) == int(math.log2(H.shape[0]))


@pytest.mark.parametrize("k,res,runs", [(4, 3, 8), (5, 3, 8), (7, 3, 8), (5, 4, 16), (8, 4, 16), (6, 5, 32),
                                        (8, 5, 64), (10, 5, 128), (9, 4, 32)])
def test_own_generator_search(k, res, runs):
    H = doe.fractional_factorial(resolution=res, k=k, method="search")
    assert doe.resolution(H) >= res
    assert H.shape[0] == runs  # the smallest regular fraction of that resolution


def test_falls_back_when_pydoe_returns_a_lower_resolution(monkeypatch):
    # Simulate upstream issue 153: a resolution-III design returned when IV was asked for.
    monkeypatch.setattr(pydoe, "fracfact_by_res", lambda n, res: pydoe.fracfact("a b c ab ac"))
    H = doe.fractional_factorial(resolution=4, k=5)
    assert doe.resolution(H) >= 4 and H.shape == (16, 5)


def test_plackett_burman_orthogonal():
    H = doe.plackett_burman(11)
    assert H.shape == (12, 11)
    np.testing.assert_array_equal(H.T @ H, 12 * np.eye(11))


def test_latin_hypercube_and_sobol_in_unit_cube():
    L = doe.latin_hypercube(3, 10, seed=4)
    np.testing.assert_array_equal(L, unit_sample(10, 3, "lhs", 4))  # the sampler is shared
    assert np.all((L >= 0) & (L <= 1))
    for j in range(3):  # one point per stratum
        assert sorted(np.floor(L[:, j] * 10).astype(int)) == list(range(10))
    assert not np.allclose(L, doe.latin_hypercube(3, 10, seed=5))
    M = doe.latin_hypercube(3, 10, seed=4, criterion="maximin")
    np.testing.assert_array_equal(M, doe.latin_hypercube(3, 10, seed=4, criterion="maximin"))
    S = doe.sobol(2, 16, seed=1)
    assert S.shape == (16, 2) and np.all((S >= 0) & (S < 1))
    np.testing.assert_array_equal(S, doe.sobol(2, 16, seed=1))
    with pytest.raises(od.InputError, match="unknown criterion"):
        doe.latin_hypercube(3, 10, criterion="best")


def test_d_criterion_is_det_of_model_matrix():
    B = doe.box_behnken(3, center=3)
    a, b, c = B.T
    X = np.column_stack([np.ones(len(B)), a, b, c, a * a, b * b, c * c, a * b, a * c, b * c])
    assert doe.d_criterion(B) == pytest.approx(np.linalg.det(X.T @ X), rel=1e-10)
    assert doe.d_criterion(B, "linear") == pytest.approx(np.linalg.det(X[:, :4].T @ X[:, :4]), rel=1e-10)
    assert doe.d_criterion(B[:5]) == 0.0
    # scaling variable j by s multiplies det by s^(2 * its total power over the terms): 2*(1+2+1+1)=10
    s = np.array([2.0, 1.0, 1.0])
    assert doe.d_criterion(B * s) == pytest.approx(doe.d_criterion(B) * 2.0**10, rel=1e-10)


def test_d_optimal_beats_bbd_and_random_and_is_seeded():
    G = doe.full_factorial(3, k=3)
    D, idx = doe.d_optimal(G, 15, seed=1, return_indices=True)
    np.testing.assert_array_equal(D, G[idx])
    np.testing.assert_array_equal(D, doe.d_optimal(G, 15, seed=1))
    dd = doe.d_criterion(D)
    assert dd >= doe.d_criterion(doe.box_behnken(3, center=3)) * (1 + 1e-9)
    rng = np.random.default_rng(0)
    assert all(dd >= doe.d_criterion(G[rng.choice(27, 15, replace=False)]) for _ in range(200))
    # pydoe's Fedorov on the same candidates as a peer
    assert dd >= doe.d_criterion(pydoe.fedorov(G, 15, 2)) * (1 - 1e-9)
    U = doe.d_optimal(G, 15, seed=1, replicates=False)
    assert len({tuple(r) for r in U}) == 15


def test_d_optimal_errors():
    G = doe.full_factorial(3, k=3)
    with pytest.raises(od.InputError, match="fewer than the 10 terms"):
        doe.d_optimal(G, 9)
    with pytest.raises(od.InputError, match="cannot support"):
        doe.d_optimal(doe.full_factorial(2, k=3), 12)


def test_design_in_natural_units():
    p = _problem()
    d = od.doe.design(p, "bbd", center=3)
    lo, hi = p.bounds()
    assert len(d) == 27 and d.names == ["x1", "x2", "x3", "x4"] and d.coding == "[-1,1]"
    assert np.all(d.points >= lo - 1e-15) and np.all(d.points <= hi + 1e-15)
    np.testing.assert_allclose(d.to_coded(d.points), d.coded, atol=1e-12)
    assert set(np.round(d.points[:, 0] * 1000, 9)) == {30.0, 37.0, 44.0}
    assert np.asarray(d).shape == (27, 4) and d.as_dicts()[0].keys() == {"x1", "x2", "x3", "x4"}
    s = od.doe.design(p, "sobol", n=8, seed=2)
    assert s.coding == "[0,1]" and np.all((s.points >= lo) & (s.points <= hi))
    np.testing.assert_allclose(s.to_natural(s.coded), s.points)
    c = od.doe.design(p, "ccd")  # faced by default: stays inside the bounds
    assert np.all(c.points >= lo - 1e-15) and np.all(c.points <= hi + 1e-15)
    dopt = od.doe.design(p, "d_optimal", n=27, seed=0)
    assert dopt.d_criterion() >= d.d_criterion()
    assert od.doe.design(p, "fractional", resolution=4).coded.shape == (8, 4)
    assert od.doe.design(p, "lhs", n=12, seed=0, criterion="maximin").points.shape == (12, 4)
    assert od.doe.design(p, "pb").coded.shape == (8, 4)
    assert od.doe.design(p, "full", levels=[3, 2, 2, 2]).coded.shape == (24, 4)


def test_design_symbolic_coding():
    p = _problem()
    d = od.doe.design(p, "bbd")
    x = [p.symbol(n) for n in d.names]
    c = d.to_coded(x)
    f = ca.Function("f", x, c)
    out = np.array([float(v) for v in f(*d.points[5])])
    np.testing.assert_allclose(out, d.coded[5], atol=1e-12)


@pytest.mark.parametrize("kind,kw,match", [
    ("bbx", {}, "unknown design kind 'bbx'; choose one of"),
    ("lhs", {}, "needs n"),
    ("bbd", {"n": 3}, "takes options"),
    ("d_optimal", {"n": 10}, "fewer than the 15 terms"),
])
def test_design_bad_requests(kind, kw, match):
    with pytest.raises(od.InputError, match=match):
        od.doe.design(_problem(), kind, **kw)


def test_design_needs_bounded_variables():
    p = od.Problem("free")
    x = p.variable("x", lower=0)
    p.variable("y", 0, 1)
    p.minimize(x)
    with pytest.raises(od.InputError, match="variable 'x' has bounds"):
        od.doe.design(p, "ccd")
    with pytest.raises(od.InputError, match="k >= 3"):
        od.doe.design(_problem(((0, 1), (0, 1))), "bbd")


_bounds = st.lists(st.tuples(st.floats(-1e6, 1e6), st.floats(1e-6, 1e6)), min_size=1, max_size=5)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(bounds=_bounds, seed=st.integers(0, 1000), coding=st.sampled_from(["[-1,1]", "[0,1]"]))
def test_coded_natural_round_trip(bounds, seed, coding):
    lo = np.array([b[0] for b in bounds])
    hi = lo + np.array([b[1] for b in bounds])
    rng = np.random.default_rng(seed)
    C = rng.uniform(-1, 1, size=(7, len(lo)))
    X = doe.to_natural(C, lo, hi, coding)
    # coding loses |x| / width digits: that much rounding is inherent, not an error
    cond = 1.0 + np.max(np.abs(np.r_[lo, hi])) / np.min(hi - lo)
    np.testing.assert_allclose(doe.to_coded(X, lo, hi, coding), C, atol=1e-14 * cond)
    Xn = rng.uniform(lo, hi, size=(7, len(lo)))
    back = doe.to_natural(doe.to_coded(Xn, lo, hi, coding), lo, hi, coding)
    np.testing.assert_allclose(back, Xn, rtol=1e-9, atol=1e-9 * np.max(np.abs(np.r_[lo, hi])))
    ends = doe.to_natural(np.array([[-1.0] * len(lo), [1.0] * len(lo)]) if coding == "[-1,1]"
                          else np.array([[0.0] * len(lo), [1.0] * len(lo)]), lo, hi, coding)
    np.testing.assert_allclose(ends, [lo, hi], rtol=1e-12, atol=1e-9 * np.max(np.abs(np.r_[lo, hi])))
