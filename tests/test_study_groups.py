"""Group commits of the study store: when a window is committed, what a reader sees, old stores."""
import json
import math
import sqlite3
import time

import pytest

import optdesign as od
from optdesign.study import SCHEMA_VERSION, Study


def _open(path, **kw):
    return Study.open(path, problem="toy", driver="groups", seed=1, options={"n": 10}, **kw)


def _committed(path) -> int:
    conn = sqlite3.connect(f"{path.resolve().as_uri()}?mode=ro", uri=True)
    try:
        return conn.execute("SELECT count(*) FROM units").fetchone()[0]
    finally:
        conn.close()


def test_a_window_is_committed_by_count_by_time_and_at_the_end(tmp_path):
    f = tmp_path / "s.sqlite"
    with _open(f) as s:
        with s.grouped(seconds=60.0, units=5):
            for i in range(4):
                s.record("unit", i, {"i": i})
            assert _committed(f) == 0                       # waiting for its window
            s.record("unit", 4, {"i": 4})
            assert _committed(f) == 5                       # the count closes the window
            s.record("unit", 5, {"i": 5})
            assert _committed(f) == 5
        assert _committed(f) == 6                           # the end of the block commits
        with s.grouped(seconds=0.2, units=1000):
            s.record("unit", 6, {"i": 6})
            assert _committed(f) == 6
            t_end = time.time() + 5.0
            while _committed(f) < 7 and time.time() < t_end:  # no further unit: the timer commits it
                time.sleep(0.02)
            assert _committed(f) == 7
            s.record("unit", 7, {"i": 7})
            assert s.count("unit") == 8 and _committed(f) == 8   # a read commits what waits first
        s.record("unit", 8, {"i": 8})
        assert _committed(f) == 9                           # outside a block: committed at once


def test_interrupted_and_finished_runs_keep_the_last_window(tmp_path):
    f = tmp_path / "s.sqlite"
    with _open(f) as s:
        with s.grouped(seconds=60.0, units=1000):
            s.record("unit", 0, {"x": [math.nan, math.inf]}, iterations=[{"k": 0}])
            s.interrupted("Ctrl-C")
            assert _committed(f) == 1
    with _open(f, resume=True) as s:
        assert math.isnan(s.completed("unit")[0]["x"][0]) and s.iterations("unit", 0) == [{"k": 0}]


def test_a_schema_1_store_is_read_and_upgraded_on_resume(tmp_path):
    f = tmp_path / "old.sqlite"
    _open(f).close()
    conn = sqlite3.connect(f)
    conn.execute("PRAGMA user_version=1")   # what optdesign wrote before MessagePack payloads: JSON text
    conn.execute("INSERT INTO units (kind, idx, run, status, payload, inputs, recorded) VALUES "
                 "('unit', 0, 1, 'ok', ?, ?, 0)", (json.dumps({"f": 1.5, "g": float("nan")}), json.dumps({"x": 2})))
    conn.execute("INSERT INTO iterations VALUES ('unit', 0, 0, ?)", (json.dumps({"k": 3}),))
    conn.commit()
    conn.close()
    with _open(f, resume=True) as s:
        rec = s.records("unit")[0]
        assert rec["payload"]["f"] == 1.5 and math.isnan(rec["payload"]["g"]) and rec["inputs"] == {"x": 2}
        assert s.iterations("unit", 0) == [{"k": 3}]
        s.record("unit", 1, {"f": 2.5})
        assert s.completed("unit") == {0: {"f": 1.5, "g": pytest.approx(math.nan, nan_ok=True)}, 1: {"f": 2.5}}
    conn = sqlite3.connect(f)
    assert conn.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION
    conn.close()


def test_an_integer_beyond_64_bits_is_refused_with_a_reason(tmp_path):
    with _open(tmp_path / "s.sqlite") as s:
        with pytest.raises(od.InputError, match="64 bits"):
            s.record("unit", 0, {"state": 2**70})
