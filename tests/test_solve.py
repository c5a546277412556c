import numpy as np
import pytest

import optdesign as od


def rosen_constrained():
    p = od.Problem("rosen")
    x = p.variable("x", -1.5, 1.5)
    y = p.variable("y", -0.5, 2.5)
    p.minimize(100 * (y - x**2) ** 2 + (1 - x) ** 2, name="f")
    p.subject_to(x**2 + y**2 <= 1.5, name="disk")
    p.output("r2", x**2 + y**2)
    return p


@pytest.mark.parametrize("method", ["sqp", "ipopt", "slsqp"])
def test_methods_agree(method):
    r = od.solve(rosen_constrained(), x0={"x": -1.0, "y": 2.0}, method=method)
    assert r.success, r.message
    assert r.constraints["disk"] == pytest.approx(1.5, abs=1e-5)
    assert r.x["x"] == pytest.approx(0.90723, abs=1e-5)
    assert r.f == pytest.approx(0.0086157, abs=1e-6)
    assert r.nit > 0 and r.nfev > 0


def test_history_records_iterations_in_user_units(tmp_path):
    r = od.solve(rosen_constrained(), x0={"x": -1.0, "y": 2.0})
    h = r.history
    assert len(h) >= 3
    assert h[0]["x.x"] == pytest.approx(-1.0) and h[0]["x.y"] == pytest.approx(2.0)
    assert h[-1]["objective"] == pytest.approx(r.f, rel=1e-6)
    assert h[-1]["max_violation"] < 1e-6
    assert np.isfinite(h[1]["step"])
    path = h.to_csv(tmp_path / "history.csv")
    text = path.read_text().splitlines()
    assert text[0].startswith("iteration,objective,max_violation,step,x.x,x.y")
    assert len(text) == len(h) + 1
    png = h.plot(tmp_path / "history.png")
    assert png.stat().st_size > 1000


def test_maximum_reported_as_maximum():
    p = od.Problem("max")
    x = p.variable("x", 0, 4)
    p.maximize(-(x - 3) ** 2 + 10, name="gain")
    r = od.solve(p)
    assert r.f == pytest.approx(10.0)
    assert r.history[-1]["objective"] == pytest.approx(10.0)


def test_infeasible_problem_names_the_violated_constraint():
    p = od.Problem("infeasible")
    x = p.variable("x", 0, 1)
    y = p.variable("y", 0, 1)
    p.minimize(x + y)
    p.subject_to(x + y >= 3, name="too_much")
    r = od.solve(p)
    assert not r.feasible and not r.success
    assert "too_much" in r.message
    assert r.max_violation == pytest.approx(1.0, abs=1e-6)


def test_result_to_dict_and_json(tmp_path):
    import json

    r = od.solve(rosen_constrained())
    d = r.to_dict()
    for key in ("x", "f", "objectives", "constraints", "outputs", "max_violation", "feasible", "success",
                "status", "message", "nit", "nfev", "wall_time"):
        assert key in d
    r.to_json(tmp_path / "r.json")
    back = json.loads((tmp_path / "r.json").read_text())
    assert back["x"]["x"] == pytest.approx(r.x["x"]) and len(back["history"]) == len(r.history)


def test_unknown_method():
    with pytest.raises(od.InputError, match="unknown method 'newton'"):
        od.solve(rosen_constrained(), method="newton")


def test_multistart_clusters_distinct_optima():
    # two symmetric minima at x = +-1 and a constrained corner
    p = od.Problem("double-well")
    x = p.variable("x", -2, 2)
    p.minimize((x**2 - 1) ** 2 + 0.1 * x, name="f")
    m = od.multistart(p, starts=40, seed=3)
    assert len(m.optima) == 2
    assert sum(o.count for o in m.optima) == 40
    assert m.best.x["x"] == pytest.approx(-1.0, abs=0.05)
    assert m.optima[0].f < m.optima[1].f
    assert m.converged_to_best == m.optima[0].count


def test_multistart_seed_reproduces_and_samplers():
    p = rosen_constrained()
    a = od.multistart(p, starts=10, seed=7, history=False)
    b = od.multistart(p, starts=10, seed=7, history=False)
    assert [r.x0 for r in a.runs] == [r.x0 for r in b.runs]
    c = od.multistart(p, starts=10, seed=8, history=False)
    assert [r.x0 for r in a.runs] != [r.x0 for r in c.runs]
    for sampler in ("sobol", "uniform"):
        m = od.multistart(p, starts=8, seed=0, sampler=sampler, history=False)
        assert m.best.success
    pts = [{"x": 0.5, "y": 0.5}, {"x": -1, "y": 2}]
    m = od.multistart(p, starts=pts, history=False)
    assert m.starts == 2 and m.runs[1].x0 == {"x": -1.0, "y": 2.0}
    with pytest.raises(od.InputError, match="positive integer"):
        od.multistart(p, starts=0)
    with pytest.raises(od.InputError, match="unknown sampler"):
        od.multistart(p, starts=3, sampler="halton")
