"""optdesign.simulators: the Command adapter for external programs and batch evaluation."""
import json
import sys
import textwrap

import pytest

import optdesign as od
from optdesign.simulators import Command, evaluate_points, parse_json, parse_key_value

PY = sys.executable


@pytest.fixture
def script(tmp_path):
    """Write a small Python program and return its path."""
    def make(body: str, name="sim.py"):
        path = tmp_path / name
        path.write_text(textwrap.dedent(body))
        return str(path)
    return make


def test_command_json_stdout(script):
    s = script("""
        import json, sys
        a, b = float(sys.argv[1]), float(sys.argv[2])
        print("solver banner")
        print(json.dumps({"f": a * a + b, "g": a - b}))
    """)
    sim = Command([PY, s, "{a}", "{b:.3f}"], parser="json", timeout=30)
    out = sim({"a": 2.0, "b": 0.5})
    assert out == {"f": 4.5, "g": 1.5}


def test_command_output_file_and_key_value(script):
    s = script("""
        import json, sys
        x = json.load(open(sys.argv[1]))
        open(sys.argv[2], "w").write(f"SEA = {10 * x['r']}\\nmass: 2.5\\nnot a number line\\n")
    """)
    sim = Command(f"{PY} {s} {{input}} {{output}}", parser="key=value", responses=["SEA", "mass"])
    assert sim({"r": 0.25}) == {"SEA": 2.5, "mass": 2.5}


def test_command_failures_are_recorded_not_dropped(script, tmp_path):
    s = script("""
        import json, math, sys, time
        x = float(sys.argv[1])
        if x < 0:
            sys.stderr.write("mesh distortion at step 12\\n"); sys.exit(3)
        if x > 10:
            time.sleep(20)
        print(json.dumps({"y": math.nan if x == 5 else x}))
    """)
    sim = Command([PY, s, "{x}"], timeout=1.0)
    pts = [{"x": 1.0}, {"x": -1.0}, {"x": 50.0}, {"x": 5.0}]
    with pytest.warns(UserWarning, match="3 of 4 simulator evaluation"):
        evs = evaluate_points(sim, pts, responses=["y"])
    assert [e.ok for e in evs] == [True, False, False, False]
    assert evs[0].responses == {"y": 1.0}
    assert "status 3" in evs[1].message and "mesh distortion" in evs[1].message
    assert "timed out" in evs[2].message
    assert "non-finite" in evs[3].message
    assert [e.index for e in evs] == [0, 1, 2, 3]


def test_command_retries(script, tmp_path):
    counter = tmp_path / "count.txt"
    s = script(f"""
        import json, pathlib, sys
        c = pathlib.Path({str(counter)!r})
        n = int(c.read_text()) if c.exists() else 0
        c.write_text(str(n + 1))
        if n < 2:
            sys.exit(1)
        print(json.dumps({{"y": 1.0}}))
    """)
    assert Command([PY, s], retries=2)({}) == {"y": 1.0}
    assert counter.read_text() == "3"
    counter.unlink()
    with pytest.raises(od.SimulatorError, match="after 2 attempt"):
        Command([PY, s], retries=1)({})


def test_python_callable_errors_are_recorded():
    def simulate(x):
        if x["a"] > 1:
            raise RuntimeError("diverged")
        if x["a"] < 0:
            return {"other": 1.0}
        return {"y": x["a"] ** 2}

    with pytest.warns(UserWarning, match="2 of 3"):
        evs = evaluate_points(simulate, [{"a": 0.5}, {"a": 2.0}, {"a": -1.0}], responses=["y"])
    assert evs[0].ok and evs[0].responses["y"] == 0.25
    assert not evs[1].ok and "RuntimeError: diverged" in evs[1].message
    assert not evs[2].ok and "lacks response 'y'" in evs[2].message


def test_bad_input():
    with pytest.raises(od.InputError, match="non-empty"):
        Command([])
    with pytest.raises(od.InputError, match="unknown parser"):
        Command(["true"], parser="xml")
    with pytest.raises(od.InputError, match="timeout"):
        Command(["true"], timeout=-1)
    with pytest.raises(od.InputError, match="neither a variable"):
        Command(["echo", "{nope}"])({"x": 1.0})
    with pytest.raises(od.InputError, match="callable"):
        evaluate_points(42, [{"x": 1.0}])


def test_parsers():
    assert parse_json('noise\n{"a": 1}\n') == {"a": 1}
    assert parse_key_value("a = 1.5\nb: 2e3\n") == {"a": 1.5, "b": 2000.0}
    with pytest.raises(od.SimulatorError):
        parse_json("no json here")
    with pytest.raises(od.SimulatorError):
        parse_key_value("nothing useful")


# -- study store and resume ----------------------------------------------------------------
class Counting:
    """A simulator that counts its calls and fails on purpose at some points."""

    def __init__(self):
        self.calls = 0

    def __call__(self, x):
        self.calls += 1
        if x["a"] == 2.0:
            raise RuntimeError("mesh distortion")
        if x["a"] == 3.0:
            return {"y": float("nan")}
        return {"y": x["a"] ** 2}


def test_evaluations_are_stored_as_they_complete_and_resumed_without_calls(tmp_path):
    from optdesign.study import Study

    store = tmp_path / "doe.sqlite"
    pts = [{"a": float(a)} for a in range(6)]
    sim = Counting()
    with pytest.warns(UserWarning, match="2 of 6"):
        first = evaluate_points(sim, pts, responses=["y"], store=store, name="counting")
    assert sim.calls == 6 and not any(e.resumed for e in first)
    assert [e.status for e in first] == ["ok", "ok", "error", "nan", "ok", "ok"]
    with Study.open(store, problem="counting", driver="evaluate", options={"responses": ["y"]}, resume=True) as st:
        recs = st.records("evaluation")
    assert sorted(recs) == list(range(6))
    assert recs[2]["status"] == "error" and "RuntimeError: mesh distortion" in recs[2]["error"]
    assert recs[3]["status"] == "nan" and "non-finite" in recs[3]["error"]
    assert recs[4]["inputs"] == {"a": 4.0} and recs[4]["payload"]["responses"] == {"y": 16.0}
    assert all(r["duration"] is not None and r["duration"] >= 0 for r in recs.values())
    # resumed: no new calls, the same evaluations (failures and their messages included)
    sim2 = Counting()
    with pytest.warns(UserWarning, match="2 of 6"):
        again = evaluate_points(sim2, pts, responses=["y"], store=store, name="counting", resume=True)
    assert sim2.calls == 0 and all(e.resumed for e in again)
    def key(e):  # NaN responses compare by their JSON text
        return e.index, e.x, json.dumps(e.responses), e.ok, e.status, e.message, e.round

    assert [key(e) for e in again] == [key(e) for e in first]
    # more points on resume: only the new ones run
    more = pts + [{"a": 6.0}, {"a": 7.0}]
    with pytest.warns(UserWarning):
        grown = evaluate_points(sim2, more, responses=["y"], store=store, name="counting", resume=True)
    assert sim2.calls == 2 and [e.resumed for e in grown] == [True] * 6 + [False] * 2
    with pytest.raises(od.InputError, match="--resume"):
        evaluate_points(sim2, pts, responses=["y"], store=store, name="counting")
    with pytest.raises(od.InputError, match="other points"):
        evaluate_points(sim2, [{"a": 0.5}], responses=["y"], store=store, name="counting", resume=True)
    with pytest.raises(od.InputError, match="needs a study file"):
        evaluate_points(sim2, pts, resume=True)


def test_interrupted_evaluations_keep_the_finished_ones(tmp_path, capsys):
    store = tmp_path / "cut.sqlite"

    def stops_at_3(x):
        if x["a"] == 3.0:
            raise KeyboardInterrupt  # what Ctrl-C does inside a Python simulator
        return {"y": x["a"]}

    pts = [{"a": float(a)} for a in range(5)]
    with pytest.raises(od.StudyInterrupted) as cut:
        evaluate_points(stops_at_3, pts, store=store, name="sim")
    assert cut.value.done == 3 and "--resume" in cut.value.message
    calls = []

    def square(x):
        calls.append(x["a"])
        return {"y": x["a"] ** 2}

    evs = evaluate_points(square, pts, store=store, name="sim", resume=True)
    assert calls == [3.0, 4.0] and [e.resumed for e in evs] == [True, True, True, False, False]
    assert [e.responses["y"] for e in evs] == [0.0, 1.0, 2.0, 9.0, 16.0] and all(e.ok for e in evs)
