"""od.solve_root: Newton, bounds, least-squares fallback, no-root reports, sensitivities."""
import json
import math

import casadi as ca
import pytest

import optdesign as od


def circle_line(r=2.0):
    """x² + y² = r², y = x: root (r/√2, r/√2) in the positive quadrant."""
    p = od.Problem("circle-line")
    x = p.variable("x", 0.0, 5.0)
    y = p.variable("y", 0.0, 5.0)
    rr = p.parameter("r", r)
    p.equation(x**2 + y**2 == rr**2, name="circle")
    p.equation(y - x == 0, name="line")
    p.output("sum", x + y)
    return p


def square_root(lower=0.0, upper=10.0, a=4.0):
    p = od.Problem("sqrt")
    x = p.variable("x", lower, upper)
    aa = p.parameter("a", a)
    p.equation(x**2 - aa == 0, name="square")
    return p


def test_newton_root_outputs_and_sensitivities():
    r = od.solve_root(circle_line(), guess={"x": 1.0, "y": 2.0})
    assert r.success and not r.fallback, r.message
    assert r.x["x"] == pytest.approx(math.sqrt(2), abs=1e-12)
    assert r.residual_norm < 1e-12
    assert r.outputs["sum"] == pytest.approx(2 * math.sqrt(2), abs=1e-12)
    # x = r/√2 -> dx/dr = 1/√2 (implicit differentiation)
    assert r.sensitivities["x"]["r"] == pytest.approx(1 / math.sqrt(2), abs=1e-10)
    assert r.sensitivities["y"]["r"] == pytest.approx(1 / math.sqrt(2), abs=1e-10)
    assert r.nit > 0 and r.method == "newton"


def test_parameters_change_without_rebuild():
    p = circle_line()
    cp = od.compile(p)
    r1 = od.solve_root(cp, params={"r": 3.0})
    assert r1.x["x"] == pytest.approx(3 / math.sqrt(2), abs=1e-12)
    from optdesign.drivers.roots import rootfinder
    assert rootfinder(cp) is rootfinder(cp)  # built once, cached


def test_newton_outside_bounds_falls_back_to_bounded_least_squares():
    # from -3 Newton converges to -2, outside [0, 10]; the fallback finds +2
    r = od.solve_root(square_root(), guess={"x": -3.0})
    assert r.success, r.message
    assert r.fallback
    assert r.x["x"] == pytest.approx(2.0, abs=1e-7)
    assert "fallback" in r.message


def test_no_root_in_bounds_is_reported_not_raised():
    r = od.solve_root(square_root(lower=3.0, upper=5.0), guess={"x": 4.0})
    assert not r.success
    assert "no root within the bounds" in r.message
    assert "x at a bound" in r.message
    assert r.sensitivities is None
    r = od.solve_root(square_root(a=-1.0))      # no real root at all
    assert not r.success and r.residual_norm > 0.5


def test_nan_during_newton_is_survived():
    p = od.Problem("log")
    x = p.variable("x", 1e-3, 10.0)
    p.equation(ca.log(x) - 1 == 0, name="log")
    r = od.solve_root(p, guess={"x": 9.0})   # Newton steps to x < 0 -> NaN, then the fallback
    assert r.success, r.message
    assert r.x["x"] == pytest.approx(math.e, abs=1e-8)


def test_mx_problem_with_integrator():
    # shoot x'' = -x from x(0) = 0 with initial velocity u so that x(1) = 0.5
    p = od.Problem("shoot", symbolic="MX")
    u = p.variable("u", 0.0, 5.0)
    target = p.parameter("target", 0.5)
    s = ca.MX.sym("s", 2)
    F = ca.integrator("F", "cvodes", {"x": s, "ode": ca.vertcat(s[1], -s[0])}, 0.0, 1.0,
                      {"abstol": 1e-12, "reltol": 1e-12})
    xf = F(x0=ca.vertcat(0, u))["xf"]
    p.equation(xf[0] == target, name="hit")
    r = od.solve_root(p, guess={"u": 1.0})
    assert r.success, r.message
    assert r.x["u"] == pytest.approx(0.5 / math.sin(1.0), rel=1e-8)
    assert r.sensitivities["u"]["target"] == pytest.approx(1 / math.sin(1.0), rel=1e-6)


def test_bad_input():
    p = od.Problem("bad")
    x = p.variable("x", 0, 1)
    y = p.variable("y", 0, 1)
    p.equation(x + y == 1)
    with pytest.raises(od.InputError, match="1 equations for 2 unknowns"):
        od.solve_root(p)
    q = od.Problem("opt")
    z = q.variable("z", 0, 1)
    q.minimize(z**2)
    with pytest.raises(od.InputError, match="no equations"):
        od.solve_root(q)
    with pytest.raises(od.InputError, match="unknown parameter"):
        od.solve_root(circle_line(), params={"radius": 1})
    with pytest.raises(od.InputError, match="tol"):
        od.solve_root(circle_line(), tol=-1)


def test_result_contract(tmp_path):
    r = od.solve_root(circle_line(), guess={"x": 1.0, "y": 2.0})
    d = r.to_dict()
    assert d["best"]["x"]["x"] == pytest.approx(math.sqrt(2))
    assert d["residual_norm"] < 1e-12 and d["sensitivities"]["x"]["r"] > 0
    json.dumps(d)
    paths = r.save(tmp_path)
    assert (tmp_path / "root.csv").exists() and paths
    assert "root found" in r.summary_text()
    failed = od.solve_root(square_root(lower=3.0, upper=5.0))
    assert "NO ROOT" in failed.summary_text()
    json.dumps(failed.to_dict())


def test_guess_from_metadata_and_callable():
    p = square_root()
    p.metadata["guess"] = lambda params: {"x": params["a"]}
    r = od.solve_root(p, params={"a": 9.0})
    assert r.success and r.x0["x"] == 9.0 and r.x["x"] == pytest.approx(3.0)
    r = od.solve_root(p, guess=[1.0])
    assert r.x0["x"] == 1.0
