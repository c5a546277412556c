"""Response surfaces: statsmodels OLS as the oracle, input errors, selection, records, properties."""
import json

import casadi as ca
import numpy as np
import pandas as pd
import pytest
import statsmodels.api as sm
import statsmodels.formula.api as smf
from hypothesis import given, settings, strategies as st, HealthCheck

import optdesign as od
from optdesign import rsm


def _data(n=40, seed=1, noise=0.3):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-2.0, 3.0, size=(n, 3))
    a, b, c = X.T
    y = 1.0 + 2 * a - b + 0.5 * c + 0.8 * a * b - 0.3 * b**2 + 0.1 * c**2 + noise * rng.standard_normal(n)
    return X, y


FORMULA = {"linear": "a + b + c", "interaction": "a + b + c + a:b + a:c + b:c",
           "quadratic": "a + b + c + I(a**2) + I(b**2) + I(c**2) + a:b + a:c + b:c"}


def _sm_name(term):
    if term == "1":
        return "Intercept"
    if "^" in term:
        v, p = term.split("^")
        return f"I({v} ** {p})"
    return term.replace("*", ":")


@pytest.mark.parametrize("model", ["linear", "interaction", "quadratic"])
def test_matches_statsmodels_ols(model):
    X, y = _data()
    fit = od.rsm.fit(X, y, model=model)
    df = pd.DataFrame(X, columns=list("abc")).assign(y=y)
    ols = smf.ols(f"y ~ {FORMULA[model]}", df).fit()  # patsy builds its own model matrix
    names = [_sm_name(t) for t in fit.term_names]
    assert sorted(names) == sorted(ols.params.index)
    tol = dict(rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose([fit.coefficients[t] for t in fit.term_names], ols.params[names], **tol)
    rows = {r["term"]: r for r in fit.anova()}
    np.testing.assert_allclose([rows[t]["std_error"] for t in fit.term_names], ols.bse[names], **tol)
    np.testing.assert_allclose([rows[t]["t"] for t in fit.term_names], ols.tvalues[names], **tol)
    np.testing.assert_allclose([rows[t]["p"] for t in fit.term_names], ols.pvalues[names], **tol)
    np.testing.assert_allclose(fit.r2, ols.rsquared, **tol)
    np.testing.assert_allclose(fit.r2_adj, ols.rsquared_adj, **tol)
    np.testing.assert_allclose(fit.fitted, ols.fittedvalues, **tol)
    np.testing.assert_allclose(fit.residuals, ols.resid, rtol=1e-8, atol=1e-10)
    infl = ols.get_influence()
    np.testing.assert_allclose(fit.leverage, infl.hat_matrix_diag, **tol)
    np.testing.assert_allclose(fit.press, np.sum(infl.resid_press**2), **tol)
    np.testing.assert_allclose(fit.s, np.sqrt(ols.mse_resid), **tol)
    np.testing.assert_allclose(fit.f_statistic, ols.fvalue, **tol)
    np.testing.assert_allclose(fit.f_pvalue, ols.f_pvalue, rtol=1e-8, atol=1e-300)


def test_cubic_terms_match_ols_on_own_matrix():
    X, y = _data(n=60, seed=4)
    fit = od.rsm.fit(X, y, model="cubic")
    assert fit.p == 20 and {"a^3", "a^2*b", "a*b^2", "a*b*c"} <= set(fit.term_names)
    a, b, c = X.T
    cols = {"1": np.ones_like(a), "a^3": a**3, "a^2*b": a * a * b, "a*b*c": a * b * c, "b*c^2": b * c * c}
    F = np.column_stack([rsm.model_matrix(X, [rsm.parse_term(t, list("abc"))])[:, 0] for t in fit.term_names])
    for t, col in cols.items():
        np.testing.assert_allclose(F[:, fit.term_names.index(t)], col, rtol=1e-14)
    ols = sm.OLS(y, F).fit()
    np.testing.assert_allclose(list(fit.coefficients.values()), ols.params, rtol=1e-8, atol=1e-11)
    np.testing.assert_allclose(fit.r2_adj, ols.rsquared_adj, rtol=1e-10)
    np.testing.assert_allclose(fit.press, np.sum(ols.get_influence().resid_press**2), rtol=1e-8)


def test_no_intercept_uses_uncentred_r2_like_statsmodels():
    X, y = _data()
    fit = od.rsm.fit(X, y, model=["a", "b", "a*b"])
    ols = sm.OLS(y, np.column_stack([X[:, 0], X[:, 1], X[:, 0] * X[:, 1]])).fit()
    np.testing.assert_allclose(fit.r2, ols.rsquared, rtol=1e-10)
    np.testing.assert_allclose(fit.r2_adj, ols.rsquared_adj, rtol=1e-10)


def test_lack_of_fit_matches_cell_means_f_test():
    rng = np.random.default_rng(3)
    C = od.doe.box_behnken(3, center=4)
    y = 3 + C[:, 0] + 2 * C[:, 1] ** 2 + 0.7 * C[:, 0] ** 3 + 0.2 * rng.standard_normal(len(C))
    fit = od.rsm.fit(C, y, model="quadratic")
    lof = fit.lack_of_fit()
    assert lof["df_pure_error"] == 3 and lof["df_lack_of_fit"] == len(C) - 3 - 1 - 10 + 1
    # Oracle: F-test of the quadratic against one mean per distinct design point.
    keys = [tuple(r) for r in C]
    cells = {k: i for i, k in enumerate(dict.fromkeys(keys))}
    D = np.zeros((len(C), len(cells)))
    D[np.arange(len(C)), [cells[k] for k in keys]] = 1.0
    full = sm.OLS(y, D).fit()
    reduced = sm.OLS(y, rsm.model_matrix(C, fit.terms)).fit()
    f, p, df = full.compare_f_test(reduced)
    np.testing.assert_allclose([lof["f"], lof["p"]], [f, p], rtol=1e-8)
    assert lof["df_lack_of_fit"] == df
    assert "Lack-of-Fit" in fit.summary_text() and "Pure Error" in fit.summary_text()


def test_lack_of_fit_without_replicates_raises():
    X, y = _data()
    with pytest.raises(od.InputError, match="replicated runs"):
        od.rsm.fit(X, y).lack_of_fit()


# -- input errors -------------------------------------------------------------------------------
def test_rank_deficient_names_aliased_terms():
    F = np.vstack([od.doe.full_factorial([2, 2, 2])] * 2)  # two levels: every square equals the intercept
    y = F @ [1.0, 2.0, 3.0] + 1.0
    with pytest.raises(od.InputError, match=r"rank-deficient.*a\^2 = 1\*\[1\]") as e:
        od.rsm.fit(F, y, model="quadratic")
    assert "b^2" in str(e.value) and "c^2" in str(e.value)


def test_fewer_runs_than_terms():
    X, y = _data(n=8)
    with pytest.raises(od.InputError, match="8 runs are fewer than the 10 terms"):
        od.rsm.fit(X, y, model="quadratic")


def test_nonfinite_rows_listed_or_dropped():
    X, y = _data()
    y[[2, 5]] = np.nan
    X[7, 1] = np.inf
    with pytest.raises(od.InputError, match=r"\[2, 5, 7\].*drop_nonfinite=True"):
        od.rsm.fit(X, y)
    with pytest.warns(UserWarning, match=r"rows \[2, 5, 7\]"):
        fit = od.rsm.fit(X, y, drop_nonfinite=True)
    assert fit.n == 37 and fit.dropped_rows == [2, 5, 7]


@pytest.mark.parametrize("kw, match", [
    (dict(y=np.ones(5)), "40 runs but y has 5"),
    (dict(y=np.ones((40, 2))), "one response at a time"),
    (dict(names=["a", "b"]), "names has 2 entries"),
    (dict(model="quartic"), "unknown model"),
    (dict(model=["1", "a", "z^2"]), "unknown variable 'z'"),
    (dict(select="forward"), "unknown select"),
    (dict(alpha=1.5), "alpha must be"),
])
def test_bad_requests(kw, match):
    X, y = _data()
    args = dict(y=y)
    args.update(kw)
    with pytest.raises(od.InputError, match=match):
        od.rsm.fit(X, **args)


def test_predict_shape_errors_and_single_point():
    X, y = _data()
    fit = od.rsm.fit(X, y)
    assert isinstance(fit.predict(X[0]), float)
    np.testing.assert_allclose(fit.predict(X[0]), fit.fitted[0], rtol=1e-12)
    with pytest.raises(od.InputError, match="expected"):
        fit.predict(np.ones((3, 2)))


# -- selection ----------------------------------------------------------------------------------
def test_backward_keeps_hierarchy_by_default():
    rng = np.random.default_rng(7)
    X = od.doe.full_factorial(3, k=3)
    X = np.vstack([X, X])
    a, b, c = X.T
    y = 2.0 + 5.0 * a * b + 3.0 * c + 0.05 * rng.standard_normal(len(X))
    hier = od.rsm.fit(X, y, model="quadratic", select="backward")
    assert set(hier.term_names) == {"1", "a", "b", "c", "a*b"}  # a, b kept below a*b
    assert {s["term"] for s in hier.selection} == {"a^2", "b^2", "c^2", "a*c", "b*c"}
    assert all(s["p"] > 0.05 for s in hier.selection)
    flat = od.rsm.fit(X, y, model="quadratic", select="backward", hierarchy=False)
    assert set(flat.term_names) == {"1", "c", "a*b"}
    assert all(r["p"] <= 0.05 for r in flat.anova() if r["term"] != "1")


def test_stepwise_finds_the_true_terms():
    rng = np.random.default_rng(2)
    X = rng.uniform(-1, 1, size=(50, 3))
    a, b, c = X.T
    y = 1 + 4 * a - 3 * b**2 + 2 * a * c + 0.05 * rng.standard_normal(50)
    fit = od.rsm.fit(X, y, model="quadratic", select="stepwise")
    assert set(fit.term_names) == {"1", "a", "b", "c", "b^2", "a*c"}
    assert [s["action"] for s in fit.selection][:1] == ["add"]


def test_backward_without_residual_df_raises():
    X = np.random.default_rng(0).uniform(-1, 1, size=(6, 2))  # 6 runs, 6 quadratic terms
    with pytest.raises(od.InputError, match="residual degrees of freedom"):
        od.rsm.fit(X, X[:, 0] + X[:, 1] ** 2, model="quadratic", select="backward")


# -- records, expressions, plots ----------------------------------------------------------------
def test_expression_equals_predict_and_json_roundtrip(tmp_path):
    X, y = _data()
    fit = od.rsm.fit(X, y, model="quadratic", names=["u", "v", "w"], response="load")
    x = ca.SX.sym("x", 3)
    f = ca.Function("f", [x], [fit.expression([x[0], x[1], x[2]])])
    P = np.random.default_rng(0).uniform(-2, 3, size=(5, 3))
    np.testing.assert_allclose(np.array(f.map(5)(P.T)).ravel(), fit.predict(P), rtol=1e-12)
    d = json.loads(json.dumps(fit.to_dict()))
    assert d["terms"][:4] == ["1", "u", "v", "w"] and "u^2" in d["terms"] and "u*v" in d["terms"]
    again = rsm.ResponseSurface.from_dict(d)
    np.testing.assert_allclose(list(again.coefficients.values()), list(fit.coefficients.values()), rtol=1e-12)
    path = fit.to_json(tmp_path / "s.json")
    assert json.loads(path.read_text())["statistics"]["r2"] == pytest.approx(fit.r2)
    txt = fit.summary_text()
    for word in ("Coefficients", "R-sq(adj)", "R-sq(pred)", "Analysis of Variance", "load ="):
        assert word in txt


def test_expression_from_problem_symbols_by_name():
    X, y = _data()
    fit = od.rsm.fit(X, y, names=["p", "q", "r"])
    prob = od.Problem("demo")
    for n in "rqp":  # declared in another order: matched by name
        prob.variable(n, -2, 3)
    e = fit.expression(prob)
    f = ca.Function("f", [prob.symbol("p"), prob.symbol("q"), prob.symbol("r")], [e])
    assert float(f(*X[3])) == pytest.approx(fit.fitted[3], rel=1e-12)


def test_save_writes_csv_json_and_three_plots(tmp_path):
    X, y = _data()
    paths = od.rsm.fit(X, y, response="SEA").save(tmp_path)
    names = sorted(p.name for p in paths)
    assert names == ["SEA_coefficients.csv", "SEA_main_effects.png", "SEA_predicted_vs_actual.png",
                     "SEA_residuals_vs_fitted.png", "SEA_surface.json"]
    assert all(p.stat().st_size > 0 for p in paths)


def test_surrogate_of_a_problem_reproduces_its_optimum():
    p = od.Problem("bowl")
    x = p.variable("x", -1, 2)
    z = p.variable("z", 0, 3)
    p.minimize((x - 0.5) ** 2 + 2 * (z - 1) ** 2 + x * z, name="f")
    p.subject_to(x + z >= 1.2, name="g")
    p.output("h", x * z)
    s = od.rsm.surrogate(p, "ccd", model="quadratic")
    assert s.design.kind == "central_composite" and len(s.design) == 4 + 4 + 8
    assert all(v.r2 == pytest.approx(1.0, abs=1e-12) for v in s.surfaces.values())
    a, b = od.solve(p), od.solve(s.problem)
    assert b.success and b.x["x"] == pytest.approx(a.x["x"], abs=1e-7) and b.f == pytest.approx(a.f, rel=1e-9)
    assert "surrogate of 'bowl'" in s.summary_text()


def test_surrogate_with_a_simulator_callable():
    p = od.Problem("sim")
    p.variable("x", 0, 1)
    p.variable("z", 0, 1)
    p.minimize(p.symbol("x") + p.symbol("z"), name="f")  # template: names, sense and bounds

    def simulator(point):
        return {"f": (point["x"] - 0.3) ** 2 + (point["z"] - 0.6) ** 2}
    s = od.rsm.surrogate(p, "full", levels=3, evaluate=simulator)
    r = od.solve(s.problem)
    assert r.x["x"] == pytest.approx(0.3, abs=1e-7) and r.x["z"] == pytest.approx(0.6, abs=1e-7)
    with pytest.raises(od.InputError, match="returned no value"):
        od.rsm.surrogate(p, "full", levels=3, evaluate=lambda pt: {"g": 1.0})


# -- properties ---------------------------------------------------------------------------------
_settings = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@_settings
@given(seed=st.integers(0, 10_000), n=st.integers(12, 40))
def test_r2_within_unit_interval(seed, n):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, 2))
    y = rng.normal(size=n) * rng.uniform(0.1, 100)
    for model in ("linear", "quadratic"):
        fit = od.rsm.fit(X, y, model=model)
        assert 0.0 <= fit.r2 <= 1.0
        assert fit.r2_adj <= fit.r2 + 1e-15


@_settings
@given(seed=st.integers(0, 10_000), k=st.integers(1, 3), model=st.sampled_from(["linear", "interaction",
                                                                                  "quadratic", "cubic"]))
def test_exact_recovery_of_polynomial_data(seed, k, model):
    rng = np.random.default_rng(seed)
    terms = rsm.model_terms(model, k)
    X = rng.uniform(-3, 3, size=(len(terms) + 8, k))
    beta = rng.uniform(-5, 5, size=len(terms))
    y = rsm.model_matrix(X, terms) @ beta
    fit = od.rsm.fit(X, y, model=model)
    np.testing.assert_allclose(list(fit.coefficients.values()), beta, rtol=1e-7, atol=1e-7)
    assert fit.r2 == pytest.approx(1.0, abs=1e-10)


@_settings
@given(seed=st.integers(0, 10_000), logs=st.lists(st.floats(-4, 4), min_size=3, max_size=3))
def test_predictions_unchanged_when_x_is_rescaled(seed, logs):
    rng = np.random.default_rng(seed)
    X, y = _data(seed=seed)
    s = 10.0 ** np.array(logs)
    P = rng.uniform(-2, 3, size=(6, 3))
    a = od.rsm.fit(X, y, model="quadratic")
    b = od.rsm.fit(X * s, y, model="quadratic")
    np.testing.assert_allclose(b.predict(P * s), a.predict(P), rtol=1e-9, atol=1e-9)
    assert b.r2 == pytest.approx(a.r2, rel=1e-10)
    assert b.press == pytest.approx(a.press, rel=1e-9)
