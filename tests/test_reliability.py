"""Reliability: studies survive SIGKILL and Ctrl-C, executors agree, failures are recorded, not fatal.

Simulator failures are exercised against ``optdesign.simulators`` and recorded through the study
API the drivers use (``evaluate_points(..., store=)`` itself is tested in test_simulators.py).
"""
import contextlib
import io
import json
import signal
import sqlite3
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import optdesign as od
from optdesign import registry
from optdesign.execution import SerialExecutor
from optdesign.study import Study, StudyInterrupted

ROOT = Path(__file__).resolve().parents[1]


def comparable(summary: dict) -> dict:
    """The parts of a multistart summary that must not depend on cuts, resumes or executors."""
    best = {k: v for k, v in summary["best"].items() if k != "wall_time"}
    return {"best": best, "optima": summary["optima"], "starts": summary["starts"],
            "converged_to_best": summary["converged_to_best"], "failures": summary["failures"],
            "seed": summary["seed"], "sampler": summary["sampler"]}


def stored_units(path) -> tuple[int, int, int, int]:
    conn = sqlite3.connect(f"{Path(path).resolve().as_uri()}?mode=ro", uri=True)
    try:
        return conn.execute("SELECT count(*), count(DISTINCT idx), coalesce(min(idx), -1), coalesce(max(idx), -1) "
                            "FROM units WHERE kind='start'").fetchone()
    finally:
        conn.close()


def wait_for_units(path: Path, proc, at_least: int, timeout: float = 90.0) -> int:
    t_end = time.time() + timeout
    while time.time() < t_end:
        if proc.poll() is not None:
            raise AssertionError(f"the study ended before it could be killed: {proc.stderr.read()[-500:]}")
        if path.exists() and path.stat().st_size:
            try:
                n = stored_units(path)[0]
            except sqlite3.Error:
                n = 0
            if n >= at_least:
                return n
        time.sleep(0.02)
    raise AssertionError("the study stored too few units in time")


def cli(*args) -> tuple[int, str, str]:
    from optdesign.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in args])
    return code, out.getvalue(), err.getvalue()


N_KILL = 300  # ipopt starts of ~3-5 ms: long enough to be killed mid-run


def test_sigkill_then_resume_gives_the_uninterrupted_summary(tmp_path):
    store = tmp_path / "study.sqlite"
    common = ["multistart", "crosstube-sea", "--starts", N_KILL, "--seed", 7, "--method", "ipopt", "--quiet"]
    proc = subprocess.Popen([sys.executable, "-m", "optdesign.cli", *map(str, common), "--store", str(store),
                             "--out", str(tmp_path / "killed")], cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        wait_for_units(store, proc, at_least=40)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == -signal.SIGKILL
    killed, distinct, lo, hi = stored_units(store)
    assert 40 <= killed < N_KILL and distinct == killed

    code, out, err = cli(*common, "--store", store, "--resume", "--out", tmp_path / "resumed")
    assert code == 0, err
    code, _, err = cli(*common, "--out", tmp_path / "plain")
    assert code == 0, err
    resumed = json.loads((tmp_path / "resumed" / "summary.json").read_text())
    plain = json.loads((tmp_path / "plain" / "summary.json").read_text())
    assert resumed["resumed"] == killed and plain["resumed"] == 0
    assert comparable(resumed) == comparable(plain)
    assert stored_units(store) == (N_KILL, N_KILL, 0, N_KILL - 1)  # no duplicate, no missing unit
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith("study")) == ["study.sqlite"]
    code, text, _ = cli("study", "show", store)
    assert code == 0 and f"start: {N_KILL} of {N_KILL} recorded (ok {N_KILL})" in text
    assert "run 1: stopped without closing (killed)" in text and f"resumed {killed} units" in text


def test_ctrl_c_stops_cleanly_and_says_how_to_resume(tmp_path):
    store = tmp_path / "study.sqlite"
    code = textwrap.dedent(f"""
        import optdesign as od
        from optdesign import registry
        od.multistart(registry.load("crosstube-sea"), starts={N_KILL}, seed=2, method="ipopt",
                      store={str(store)!r}, progress=False)
    """)
    proc = subprocess.Popen([sys.executable, "-c", code], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    try:
        wait_for_units(store, proc, at_least=20)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode != 0
    assert "StudyInterrupted" in err and "--resume" in err and str(store) in err
    n, distinct, _, _ = stored_units(store)
    assert 20 <= n < N_KILL and distinct == n
    conn = sqlite3.connect(f"{store.resolve().as_uri()}?mode=ro", uri=True)
    status, message = conn.execute("SELECT status, message FROM runs").fetchone()
    conn.close()
    assert status == "interrupted" and "resume" in message
    # an interrupted solve is never recorded as a failed start
    conn = sqlite3.connect(f"{store.resolve().as_uri()}?mode=ro", uri=True)
    assert conn.execute("SELECT count(*) FROM units WHERE status != 'ok'").fetchone()[0] == 0
    conn.close()


class InterruptingExecutor(SerialExecutor):
    """Runs the units in a given order and raises KeyboardInterrupt after ``stop`` of them."""

    def __init__(self, order_seed, stop=None):
        self.order_seed, self.stop = order_seed, stop

    def map(self, fn, items, progress=None):
        items = list(items)
        order = np.random.default_rng(self.order_seed).permutation(len(items))
        for k, i in enumerate(order):
            if self.stop is not None and k == self.stop:
                raise KeyboardInterrupt
            yield int(i), fn(items[i])


@pytest.fixture(scope="module")
def crosstube():
    return registry.load("crosstube-sea")


@pytest.fixture(scope="module")
def reference(crosstube):
    return comparable(od.multistart(crosstube, starts=30, seed=11).to_dict())


@settings(max_examples=12, deadline=None)
@given(first=st.integers(0, 2**32 - 1), second=st.integers(0, 2**32 - 1), stop=st.integers(0, 30))
def test_completion_order_and_cut_do_not_change_the_result(tmp_path_factory, crosstube, reference, first, second,
                                                           stop):
    store = tmp_path_factory.mktemp("order") / "s.sqlite"
    kw = dict(starts=30, seed=11, store=store, progress=False)
    if stop < 30:
        with pytest.raises(StudyInterrupted) as info:
            od.multistart(crosstube, executor=InterruptingExecutor(first, stop), **kw)
        assert info.value.done == stop and "resume=True" in info.value.message
    else:
        od.multistart(crosstube, executor=InterruptingExecutor(first), **kw)
    res = od.multistart(crosstube, executor=InterruptingExecutor(second), resume=True, **kw)
    assert res.resumed == min(stop, 30)
    assert comparable(res.to_dict()) == reference


def test_serial_process_and_dask_agree(tmp_path, crosstube, reference):
    results = {"serial": comparable(od.multistart(crosstube, starts=30, seed=11, executor="serial").to_dict())}
    results["process"] = comparable(od.multistart(crosstube, starts=30, seed=11, executor="process", workers=2,
                                                  store=tmp_path / "p.sqlite").to_dict())
    results["dask"] = comparable(od.multistart(crosstube, starts=30, seed=11, executor="dask", workers=2).to_dict())
    assert results["serial"] == reference
    assert results["process"] == reference
    assert results["dask"] == reference


def _infeasible():
    p = od.Problem("impossible")
    x = p.variable("x", lower=0, upper=3)
    y = p.variable("y", lower=0, upper=3)
    p.minimize((x - 1) ** 2 + (y - 1) ** 2, name="dist")
    p.subject_to(x + y <= 1, name="budget")
    p.subject_to(x + y >= 4, name="demand")  # contradicts the budget
    return p


def test_infeasible_problem_completes_with_a_reason(tmp_path):
    store = tmp_path / "s.sqlite"
    res = od.multistart(_infeasible(), starts=8, seed=0, store=store)
    summary = res.to_dict()
    assert summary["best"]["feasible"] is False and summary["best"]["success"] is False
    assert "infeasible: constraint" in res.best.message
    assert "'demand'" in res.best.message or "'budget'" in res.best.message
    # the named constraint is the most violated one (in its scaled units)
    cp = od.compile(_infeasible())
    g = np.array([res.best.constraints[n] for n in cp.constraint_names])
    worst = cp.constraint_names[int(np.argmax(cp.violation(g) / cp.gscale))]
    assert f"'{worst}'" in res.best.message
    again = od.multistart(_infeasible(), starts=8, seed=0, store=store, resume=True)
    assert again.resumed == 8 and comparable(again.to_dict()) == comparable(summary)


SIM = textwrap.dedent("""
    import json, math, os, sys, time
    x = json.load(open(sys.argv[1]))
    mode = int(round(x["k"])) % 5
    if mode == 1:
        os.kill(os.getpid(), 9)           # the program crashes
    if mode == 2:
        time.sleep(30)                    # the program hangs
    if mode == 3:
        print(json.dumps({"y": float("nan")}))
        sys.exit(0)
    if mode == 4:
        sys.exit(3)                       # the program reports an error
    print(json.dumps({"y": x["k"] ** 2}))
""")


class PythonSimulator:
    def __call__(self, x):
        if int(x["k"]) == 7:
            raise RuntimeError("solver diverged at k=7")
        return {"y": math_nan() if int(x["k"]) == 8 else x["k"] ** 2}


def math_nan():
    return float("nan")


def test_simulator_failures_are_recorded_and_the_study_goes_on(tmp_path):
    from optdesign import simulators

    script = tmp_path / "sim.py"
    script.write_text(SIM)
    cmd = simulators.Command([sys.executable, str(script), "{input}"], timeout=1.0, responses=["y"])
    points = [{"k": float(k)} for k in range(10)]
    with pytest.warns(UserWarning, match="failed"):
        external = simulators.evaluate_points(cmd, points, progress=False)
    with pytest.warns(UserWarning):
        python = simulators.evaluate_points(PythonSimulator(), points, progress=False)
    store = tmp_path / "s.sqlite"
    with Study.open(store, problem="toy-simulator", driver="doe", seed=0, options={"points": 10}) as study:
        for kind, evals in (("evaluation", external), ("python_evaluation", python)):
            for ev in evals:
                study.record(kind, ev.index, {"responses": ev.responses}, status="ok" if ev.ok else "error",
                             error=ev.message or None, duration=ev.wall_time, inputs=ev.x)
        recs = study.records("evaluation")
        py = study.records("python_evaluation")
    assert sorted(recs) == list(range(10)) and sorted(py) == list(range(10))
    ok = [i for i, r in recs.items() if r["status"] == "ok"]
    assert ok == [0, 5] and recs[5]["payload"]["responses"] == {"y": 25.0}
    assert "exited with status -9" in recs[1]["error"]         # crashed program
    assert "timed out after 1 s" in recs[2]["error"]           # hung program, killed
    assert "non-finite" in recs[3]["error"]                    # NaN output
    assert "exited with status 3" in recs[4]["error"]          # error exit
    assert "solver diverged at k=7" in py[7]["error"] and "non-finite" in py[8]["error"]
    assert py[9]["status"] == "ok" and py[9]["payload"]["responses"] == {"y": 81.0}
    assert all(r["duration"] is not None for r in recs.values())


def test_cli_store_and_resume_paths(tmp_path):
    store = tmp_path / "cli.sqlite"
    args = ["multistart", "crosstube-sea", "--starts", 12, "--seed", 5, "--quiet"]
    code, _, err = cli(*args, "--store", store, "--out", tmp_path / "a")
    assert code == 0, err
    code, _, err = cli(*args, "--store", store, "--out", tmp_path / "b")
    assert code == 2 and err.count("\n") == 1 and "--resume" in err     # not silently mixed
    code, _, err = cli(*args, "--store", store, "--resume", "--seed", 6, "--out", tmp_path / "c")
    assert code == 2 and "seed 5, not 6" in err and err.count("\n") == 1
    code, _, err = cli(*args, "--store", store, "--resume", "--executor", "process", "--workers", 2,
                       "--out", tmp_path / "d")
    assert code == 0, err
    a = json.loads((tmp_path / "a" / "summary.json").read_text())
    d = json.loads((tmp_path / "d" / "summary.json").read_text())
    assert d["resumed"] == 12 and comparable(a) == comparable(d)
    garbage = tmp_path / "garbage.sqlite"
    garbage.write_text("not a database\n")
    code, _, err = cli(*args, "--store", garbage, "--out", tmp_path / "e")
    assert code == 2 and "not a study database" in err and err.count("\n") == 1
    assert garbage.read_text() == "not a database\n"
    code, out, _ = cli("study", "export", store, "--csv", tmp_path / "csv")
    assert code == 0 and (tmp_path / "csv" / "start.csv").exists()
