import math

import casadi as ca
import pytest

import optdesign as od


def make():
    p = od.Problem("demo")
    x = p.variable("x", lower=0, upper=2, unit="m")
    y = p.variable("y", lower=-1, upper=1)
    k = p.parameter("k", 3.0)
    return p, x, y, k


def test_declaration_and_kinds():
    p, x, y, k = make()
    p.minimize((x - 1) ** 2 + k * y**2, name="cost")
    p.subject_to(x + y <= 2, name="sum")
    p.subject_to(x >= 0.1, name="low")
    p.subject_to(x - y == 0.5, name="eq")
    p.subject_to(od.bounded(-1, x * y, 1), name="range")
    p.output("prod", x * y)
    assert p.kind == "optimization"
    kinds = {c.name: c.kind for c in p.constraints}
    assert kinds == {"sum": "<=", "low": ">=", "eq": "==", "range": "range"}
    low = next(c for c in p.constraints if c.name == "low")
    assert low.lower == 0.1 and math.isinf(low.upper)
    p.maximize(x, name="second")
    assert p.kind == "multiobjective"


def test_vector_constraint_is_split():
    p, x, y, k = make()
    p.subject_to(ca.vertcat(x, y) <= 1, name="box")
    assert [c.name for c in p.constraints] == ["box[0]", "box[1]"]


@pytest.mark.parametrize("lower, upper, match", [
    (2, 1, "lower bound 2.0 > upper bound 1.0"),
    (float("nan"), 1, "NaN bound"),
    ("a", 1, "must be a number"),
])
def test_bad_bounds(lower, upper, match):
    p = od.Problem("bad")
    with pytest.raises(od.InputError, match=match):
        p.variable("x", lower=lower, upper=upper)


def test_bad_names_and_duplicates():
    p, x, y, k = make()
    with pytest.raises(od.InputError, match="already used"):
        p.variable("x", 0, 1)
    with pytest.raises(od.InputError, match="invalid"):
        p.variable("2x", 0, 1)
    with pytest.raises(od.InputError, match="invalid"):
        p.parameter("lambda", 1.0)
    p.minimize(x, name="f")
    with pytest.raises(od.InputError, match="already used"):
        p.output("f", y)


def test_undeclared_symbols_and_non_comparisons():
    p, x, y, k = make()
    stray = ca.SX.sym("stray")
    with pytest.raises(od.InputError, match="not declared.*stray"):
        p.minimize(x + stray)
    with pytest.raises(od.InputError, match="not a comparison"):
        p.subject_to(x + y, name="c")
    with pytest.raises(od.InputError, match="plain True"):
        p.subject_to(1 < 2, name="c2")
    with pytest.raises(od.InputError, match="need lower <= upper"):
        p.subject_to(od.bounded(2, x, 1), name="c3")


def test_mx_problem_rejects_sx():
    p = od.Problem("m", symbolic="MX")
    x = p.variable("x", 0, 1)
    assert isinstance(x, ca.MX)
    with pytest.raises(od.InputError, match="SX expression"):
        p.minimize(ca.SX.sym("z"))


def test_solving_without_objective_is_an_input_error():
    p, x, y, k = make()
    p.subject_to(x <= 1, name="c")
    with pytest.raises(od.InputError, match="no objective"):
        od.solve(p)


def test_equation_problem_kind():
    p = od.Problem("r")
    x = p.variable("x", 0, 3)
    p.equation(x**2 == 2, name="sq")
    assert p.kind == "root"
    assert p.equations[0].name == "sq"
