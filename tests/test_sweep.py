"""od.sweep: product grids, batched and mapped Newton, retries, continuation, KKT sensitivities."""
import csv
import json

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
    with pytest.raises(od.InputError, match="needs a study file"):
        od.sweep(p, {"r": [1]}, resume=True)
    with pytest.raises(od.InputError, match="chunk must be a positive"):
        od.sweep(p, {"r": [1]}, chunk=0)
    res = od.sweep(p, {"r": [1.0]})
    with pytest.raises(od.InputError, match="no column"):
        res.column("nope")
    with pytest.raises(od.InputError, match="not a grid parameter"):
        res.plot("x", x="s")


# -- units, executors, stores ------------------------------------------------------------------
from optdesign import execution, registry  # noqa: E402
from optdesign.drivers.sweep import chunk_ranges  # noqa: E402


def same_table(a, b):
    assert list(a.columns) == list(b.columns)
    for name in a.columns:
        assert np.array_equal(np.asarray(a.columns[name]), np.asarray(b.columns[name]), equal_nan=True), name


def test_chunks_depend_on_the_grid_shape_only():
    assert chunk_ranges((4, 5), 5) == [range(0, 5), range(5, 10), range(10, 15), range(15, 20)]
    assert chunk_ranges((4, 5)) == [range(0, 20)]                   # rows of 5 merged up to >= 16 points
    assert chunk_ranges((10, 20)) == [range(20 * i, 20 * i + 20) for i in range(10)]   # one row each
    sizes = [len(r) for r in chunk_ranges((100,))]
    assert sum(sizes) == 100 and max(sizes) - min(sizes) <= 15 and min(sizes) >= 10   # balanced 1-D blocks
    assert chunk_ranges((7,), 3) == [range(0, 3), range(3, 6), range(6, 7)]


def test_root_sweep_is_identical_on_serial_process_and_dask():
    problem = registry.load("bingham")
    grid = {"v0": np.linspace(2.0, 3.5, 4), "L": np.linspace(0.5, 0.9, 5)}
    serial = od.sweep(problem, grid)                                  # one batched Newton call
    assert serial.units == 1 and serial.success
    process = od.sweep(problem, grid, executor="process", workers=2, chunk=5)
    dask = od.sweep(problem, grid, executor="dask", workers=2, chunk=3)
    assert process.units == 4 and dask.units == 7
    same_table(serial, process)   # each point's Newton iterates depend on that point only
    same_table(serial, dask)


class _CutAfter(execution.SerialExecutor):
    """A serial executor that is 'interrupted' (Ctrl-C) after ``k`` units."""

    def __init__(self, k):
        self.k = k

    def map(self, fn, items, progress=None):
        for i, value in super().map(fn, items, progress):
            if i >= self.k:
                raise KeyboardInterrupt
            yield i, value


def test_store_and_resume_give_the_uninterrupted_table(tmp_path, capsys):
    problem = registry.load("drop-test")
    grid = {"v0": [2.0, 2.5, 3.0, 3.5], "L": [0.67, 0.75, 0.85, 0.95, 1.0]}
    full = od.sweep(problem, grid)
    store = tmp_path / "sweep.sqlite"
    with pytest.raises(od.StudyInterrupted) as cut:
        od.sweep(problem, grid, chunk=5, store=store, executor=_CutAfter(2))
    assert cut.value.done == 2 and cut.value.total == 4 and "--resume" in cut.value.message
    assert _stored_units(store) == [0, 1]
    with pytest.raises(od.InputError, match="--resume"):
        od.sweep(problem, grid, chunk=5, store=store)                 # never mixed by accident
    with pytest.raises(od.InputError, match="grid="):
        od.sweep(problem, {**grid, "v0": [2.0, 2.5]}, chunk=5, store=store, resume=True)
    resumed = od.sweep(problem, grid, chunk=5, store=store, resume=True, executor="process", workers=2)
    assert resumed.resumed == 2 and resumed.units == 4 and resumed.success
    same_table(full, resumed)
    again = od.sweep(problem, grid, chunk=5, store=store, resume=True)   # everything stored: nothing solved
    assert again.resumed == 4
    same_table(full, again)
    d = again.to_dict()
    assert d["resumed"] == 4 and d["units"] == 4 and json.dumps(d)


def _stored_units(store, kind="sweep"):
    import sqlite3

    conn = sqlite3.connect(f"{store.resolve().as_uri()}?mode=ro", uri=True)
    try:
        return [i for i, in conn.execute("SELECT idx FROM units WHERE kind=? ORDER BY idx", (kind,))]
    finally:
        conn.close()


def test_chunked_optimisation_sweep_matches_serial_on_a_one_optimum_problem():
    # continuation chains only within a unit; a convex problem has one answer from any start
    grid = {"a": np.linspace(-1.0, 2.0, 4), "b": np.linspace(0.0, 1.0, 3)}
    serial = od.sweep(projection(), grid)
    chunked = od.sweep(projection(), grid, executor="process", workers=2, chunk=3)
    assert serial.success and chunked.success and chunked.units == 4
    for name in ("x", "y", "f", "budget", "dx/da", "dy/db"):
        np.testing.assert_allclose(chunked.column(name), serial.column(name), atol=1e-6)
    a, b = serial.column("a"), serial.column("b")
    x = np.where(a + b > 1, a - (a + b - 1) / 2, a)                 # the projection onto x + y <= 1
    np.testing.assert_allclose(serial.column("x"), x, atol=1e-6)


def test_failing_unit_is_recorded_and_the_sweep_goes_on(tmp_path, monkeypatch):
    from optdesign.drivers import sweep as sweep_module

    solve_unit = sweep_module._sweep_root

    def flaky(cp, P, *args, offset=0, **kw):
        if offset == 2:
            raise RuntimeError("model evaluation crashed")
        return solve_unit(cp, P, *args, offset=offset, **kw)

    monkeypatch.setattr(sweep_module, "_sweep_root", flaky)
    store = tmp_path / "s.sqlite"
    grid = {"r": [1.0, 2.0, 3.0, 4.0, 5.0]}
    res = od.sweep(circle_line(), grid, guess={"x": 1.0, "y": 1.0}, chunk=2, store=store)
    assert res.point_success.tolist() == [True, True, False, False, True]
    assert np.isnan(res.column("x")[2:4]).all() and res.column("x")[4] == pytest.approx(5 / np.sqrt(2))
    assert res.failures == [{"unit": 1, "error": "RuntimeError: model evaluation crashed"}]
    assert "points 2..3: RuntimeError: model evaluation crashed" in res.messages
    assert _stored_units(store) == [0, 1, 2]
    assert "sweep 1: RuntimeError: model evaluation crashed" in od.study.show(store)
    monkeypatch.setattr(sweep_module, "_sweep_root", solve_unit)
    again = od.sweep(circle_line(), grid, guess={"x": 1.0, "y": 1.0}, chunk=2, store=store, resume=True)
    same_table(res, again)                      # a recorded failure is kept, not silently re-run
    assert again.resumed == 3 and again.failures == res.failures


def test_cli_sweep_store_and_resume(tmp_path, capsys):
    from optdesign import cli

    store = tmp_path / "cli.sqlite"
    args = ["sweep", "drop-test", "--grid", "v0=1:3:5", "--store", str(store), "--quiet"]
    assert cli.main(args + ["--out", str(tmp_path / "a")]) == 0
    first = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert first["resumed"] == 0 and first["points"] == 5 and first["succeeded"] == 5
    capsys.readouterr()
    assert cli.main(args + ["--out", str(tmp_path / "b")]) == 2                      # needs --resume
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--resume" in err
    assert cli.main(args + ["--resume", "--executor", "process", "--workers", "2", "--out", str(tmp_path / "c")]) == 0
    again = json.loads((tmp_path / "c" / "summary.json").read_text())
    assert again["resumed"] == first["units"] and again["table"] == first["table"]
    assert (tmp_path / "c" / "sweep.csv").exists()
    assert cli.main(["study", "show", str(store)]) == 0
    assert "sweep: 1 of 1 recorded" in capsys.readouterr().out
