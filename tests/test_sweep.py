"""od.sweep: product grids, batched and mapped Newton, retries, continuation, KKT sensitivities."""
import csv
import json
import math

import numpy as np
import pytest

import optdesign as od


def circle_line():
    p = od.Problem("circle-line")
    x = p.variable("x", 0.0, 10.0)
    y = p.variable("y", 0.0, 10.0)
    r = p.parameter("r", 2.0)
    s = p.parameter("s", 1.0)   # line y = s x
    p.equation(x**2 + y**2 == r**2, name="circle")
    p.equation(y - s * x == 0, name="line")
    p.output("dist", (x**2 + y**2) ** 0.5)
    return p


def projection():
    """min (x-a)² + (y-b)² s.t. x + y <= 1: active for a + b > 1, then x = a - (a+b-1)/2."""
    p = od.Problem("projection")
    x = p.variable("x", -5, 5)
    y = p.variable("y", -5, 5)
    a = p.parameter("a", 0.0)
    b = p.parameter("b", 0.5)
    p.minimize((x - a) ** 2 + (y - b) ** 2, name="f")
    p.subject_to(x + y <= 1, name="budget")
    p.output("xy", x * y)
    return p


@pytest.mark.parametrize("engine", ["batch", "rootfinder"])
def test_root_sweep_grid_order_columns_and_sensitivities(engine):
    rs, ss = [1.0, 2.0, 3.0], [0.5, 1.0]
    res = od.sweep(circle_line(), {"r": rs, "s": ss}, guess={"x": 1.0, "y": 1.0}, engine=engine)
    assert res.success and res.points == 6 and res.failed == 0
    assert res.column("r").tolist() == [1, 1, 2, 2, 3, 3]          # first key slowest
    assert res.column("s").tolist() == [0.5, 1.0] * 3
    x = res.column("r") / np.sqrt(1 + res.column("s") ** 2)
    np.testing.assert_allclose(res.column("x"), x, atol=1e-10)
    np.testing.assert_allclose(res.column("dist"), res.column("r"), atol=1e-10)
    # dx/dr = 1/sqrt(1+s²); dx/ds = -r s / (1+s²)^1.5
    np.testing.assert_allclose(res.column("dx/dr"), 1 / np.sqrt(1 + res.column("s") ** 2), atol=1e-9)
    np.testing.assert_allclose(res.column("dx/ds"), -res.column("r") * res.column("s") / (1 + res.column("s") ** 2) ** 1.5,
                               atol=1e-9)
    assert set(res.sensitivity_columns) == {"dx/dr", "dx/ds", "dy/dr", "dy/ds"}
    assert np.all(res.column("residual_norm") < 1e-9)


def test_engines_agree_on_a_larger_grid():
    g = {"r": np.linspace(0.5, 3, 15), "s": np.linspace(0.1, 3, 12)}
    a = od.sweep(circle_line(), g, guess={"x": 1.0, "y": 1.0}, engine="batch")
    b = od.sweep(circle_line(), g, guess={"x": 1.0, "y": 1.0}, engine="rootfinder")
    assert a.success and b.success
    np.testing.assert_allclose(a.column("x"), b.column("x"), atol=1e-10)


def test_failed_points_are_retried_and_rootless_points_reported():
    p = od.Problem("sqrt")
    x = p.variable("x", 0.0, 10.0)
    a = p.parameter("a", 4.0)
    p.equation(x**2 - a == 0, name="square")
    # from -1 Newton goes to -sqrt(a) (outside the bounds): every point is retried; a = -1 has no root
    res = od.sweep(p, {"a": [-1.0, 1.0, 4.0, 9.0]}, guess={"x": -1.0})
    assert res.retried == 4
    assert res.point_success.tolist() == [False, True, True, True]
    np.testing.assert_allclose(res.column("x")[1:], [1, 2, 3], atol=1e-7)
    assert not res.success and res.failed == 1
    assert "no root" in res.messages[0]
    assert np.isnan(res.column("dx/da")[0]) and res.column("dx/da")[2] == pytest.approx(0.25, abs=1e-6)


def test_optimisation_sweep_continuation_and_kkt_sensitivities():
    res = od.sweep(projection(), {"a": [0.0, 1.0, 2.0]})
    assert res.success and res.kind == "optimization"
    np.testing.assert_allclose(res.column("x"), [0.0, 0.75, 1.25], atol=1e-6)
    # inactive at a = 0 (dx/da = 1, dx/db = 0); active after (1/2, -1/2)
    np.testing.assert_allclose(res.column("dx/da"), [1.0, 0.5, 0.5], atol=1e-6)
    np.testing.assert_allclose(res.column("dx/db"), [0.0, -0.5, -0.5], atol=1e-6)
    np.testing.assert_allclose(res.column("dy/da"), [0.0, -0.5, -0.5], atol=1e-6)
    assert "f" in res.columns and "budget" in res.columns and "xy" in res.output_columns


def test_kkt_sensitivity_matches_finite_differences():
    p = od.Problem("nl")
    x = p.variable("x", 0.1, 5)
    c = p.parameter("c", 2.0)
    p.minimize(x**3 / 3 - c * x, name="f")   # x* = sqrt(c), dx/dc = 1/(2 sqrt(c))
    res = od.sweep(p, {"c": [1.0, 2.0, 4.0]})
    np.testing.assert_allclose(res.column("x"), np.sqrt([1, 2, 4]), atol=1e-6)
    np.testing.assert_allclose(res.column("dx/dc"), 0.5 / np.sqrt([1, 2, 4]), atol=1e-6)


def test_outputs_csv_json_plots(tmp_path):
    res = od.sweep(circle_line(), {"r": [1.0, 2.0], "s": [0.5, 1.0, 2.0]}, guess={"x": 1, "y": 1})
    paths = res.save(tmp_path)
    assert (tmp_path / "sweep.csv").exists()
    with (tmp_path / "sweep.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 6 and {"r", "s", "x", "y", "dist", "dx/dr", "success"} <= set(rows[0])
    assert (tmp_path / "sweep_x.png").exists() and (tmp_path / "sweep_outputs.png").exists()
    assert all(p.exists() for p in paths)
    d = res.to_dict()
    json.dumps(d)
    assert d["points"] == 6 and d["succeeded"] == 6 and len(d["table"]["x"]) == 6
    res.to_json(tmp_path / "sweep.json")
    assert json.loads((tmp_path / "sweep.json").read_text())["table"]["r"][0] == 1.0
    assert res.plot("x", x="s", by="r", path=tmp_path / "x.png").exists()
    assert "6/6 points solved" in res.summary_text()
    assert len(res.rows()) == 6


def test_bad_input():
    p = circle_line()
    with pytest.raises(od.InputError, match="not a parameter"):
        od.sweep(p, {"radius": [1, 2]})
    with pytest.raises(od.InputError, match="non-empty dict"):
        od.sweep(p, {})
    with pytest.raises(od.InputError, match="finite numbers"):
        od.sweep(p, {"r": []})
    with pytest.raises(od.InputError, match="engine"):
        od.sweep(p, {"r": [1]}, engine="magic")
    with pytest.raises(od.InputError, match="in this process"):
        od.sweep(p, {"r": [1]}, executor="process")
    res = od.sweep(p, {"r": [1.0]})
    with pytest.raises(od.InputError, match="no column"):
        res.column("nope")
    with pytest.raises(od.InputError, match="not a grid parameter"):
        res.plot("x", x="s")
