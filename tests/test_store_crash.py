"""Group commits under SIGKILL: a study killed at random points keeps whole units only, none twice,
loses at most the last commit window, and resumes to the answer of an uninterrupted run.

Each test kills a child process (``kill -9``) at times drawn from a seeded generator, inspects the
store it left (SQLite integrity, every payload and input decodes to the value the unit produced,
no index twice, nothing that was not finished) and resumes it, several times, before it runs to
the end.
"""
import json
import os
import signal
import sqlite3
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import msgpack
import numpy as np

import optdesign as od
from optdesign.study import COMMIT_SECONDS

ROOT = Path(__file__).resolve().parents[1]
N_UNITS = 6000          # ~0.5 ms each: about 3 s of units per child
N_STARTS = 3000         # sqp starts on crosstube-sea, well under 1 ms each
SLACK = 0.5             # s: scheduling on a shared machine (timer thread, GIL, the kill itself)

CHILD = textwrap.dedent("""
    import os, sys, time
    from optdesign.run import Run

    n, store, log, resume = int(sys.argv[1]), sys.argv[2], sys.argv[3], sys.argv[4] == "1"
    fd = os.open(log, os.O_WRONLY | os.O_APPEND | os.O_CREAT)

    def unit(i):
        time.sleep(0.0004)
        os.write(fd, f"{i} {time.time()!r}\\n".encode())   # finished: the run loop records it next
        return i

    def save(i, v):
        return {"payload": {"i": v, "x": [v / 7, float("nan"), float("inf")], "tag": "u" * (v % 13)},
                "inputs": {"i": i}, "duration": 0.0004}

    with Run("crash-toy", "crash", seed=0, options={"n": n}, store=store, resume=resume, kind="unit",
             total=n) as run:
        values = run.map_units("unit", unit, list(range(n)), save=save, load=lambda i, rec: rec["payload"]["i"])
        run.finish(values, summary=lambda: {"n": len(values), "sum": sum(values)})
""")


def expected_payload(i: int) -> dict:
    return {"i": i, "x": [i / 7, float("nan"), float("inf")], "tag": "u" * (i % 13)}


def same(a, b) -> bool:
    """Equality that treats NaN as equal to NaN (payloads keep NaN exactly)."""
    return json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)


def read_store(path: Path) -> dict[int, dict]:
    """Every unit of the store, checked: the file is intact and every row decodes whole.

    Read through a read-only connection (opening the study would add a run to it).
    """
    conn = sqlite3.connect(f"{path.resolve().as_uri()}?mode=ro", uri=True)
    try:
        assert conn.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
        n, distinct = conn.execute("SELECT count(*), count(DISTINCT idx) FROM units").fetchone()
        assert n == distinct                                   # no unit twice
        rows = conn.execute("SELECT idx, payload, inputs FROM units WHERE kind='unit'").fetchall()
    finally:
        conn.close()
    return {i: {"payload": msgpack.unpackb(p), "inputs": msgpack.unpackb(x)} for i, p, x in rows}


def wait_until(predicate, proc, timeout=120.0):
    t_end = time.time() + timeout
    while time.time() < t_end:
        if proc.poll() is not None:
            return False
        if predicate():
            return True
        time.sleep(0.01)
    raise AssertionError("the child did not get going in time")


def finished_log(log: Path) -> dict[int, float]:
    """index -> time the unit finished, from the child's log (a torn last line is skipped)."""
    out = {}
    for line in log.read_text().splitlines():
        parts = line.split()
        if len(parts) == 2:
            try:
                out[int(parts[0])] = float(parts[1])
            except ValueError:
                pass
    return out


def test_kill_at_random_points_loses_at_most_the_last_window(tmp_path):
    store, log, script = tmp_path / "toy.sqlite", tmp_path / "finished.log", tmp_path / "child.py"
    script.write_text(CHILD)
    rng = np.random.default_rng(2027)
    kills, before, checked = 0, 0, 0
    for attempt in range(4):
        lines = len(log.read_text().splitlines()) if log.exists() else 0
        launched = time.time()
        proc = subprocess.Popen([sys.executable, str(script), str(N_UNITS), str(store), str(log),
                                 "1" if attempt else "0"], cwd=ROOT, stderr=subprocess.PIPE, text=True)
        try:
            started = wait_until(lambda: log.exists() and len(log.read_text().splitlines()) > lines, proc)
            assert started, proc.stderr.read()[-800:]
            time.sleep(float(rng.uniform(0.4, 1.4)))
            killed_at = time.time()
            proc.send_signal(signal.SIGKILL)
            proc.wait(timeout=30)
        finally:
            if proc.poll() is None:
                proc.kill()
        if proc.returncode != -signal.SIGKILL:
            break                                   # it finished first: nothing more to cut
        kills += 1
        records = read_store(store)
        finished = finished_log(log)
        assert set(records) <= set(finished)        # only units that were finished
        for i, rec in records.items():              # whole units: every row decodes to what was saved
            assert same(rec["payload"], expected_payload(i)) and rec["inputs"] == {"i": i}
        # units this child finished well before the kill (earlier children's last windows were lost with them)
        old = [i for i, t in finished.items() if launched < t < killed_at - COMMIT_SECONDS - SLACK]
        lost = sorted(set(old) - set(records))
        assert not lost, f"{len(lost)} units finished more than a window before the kill were lost: {lost[:5]}"
        checked += len(old)
        assert len(records) >= before               # a committed unit is never lost later
        before = len(records)
    assert kills >= 2 and checked > 0           # (the window bound was tested on real units)
    done = subprocess.run([sys.executable, str(script), str(N_UNITS), str(store), str(log), "1"], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-800:]
    records = read_store(store)
    assert sorted(records) == list(range(N_UNITS))
    assert all(same(rec["payload"], expected_payload(i)) for i, rec in records.items())
    conn = sqlite3.connect(f"{store.resolve().as_uri()}?mode=ro", uri=True)
    statuses = [s for s, in conn.execute("SELECT status FROM runs ORDER BY id")]
    summary = json.loads(conn.execute("SELECT summary FROM runs ORDER BY id DESC LIMIT 1").fetchone()[0])
    conn.close()
    assert statuses[-1] == "complete" and statuses[:-1] == ["running"] * kills   # killed runs never closed
    assert summary == {"n": N_UNITS, "sum": N_UNITS * (N_UNITS - 1) // 2}


def comparable(summary: dict) -> dict:
    best = {k: v for k, v in summary["best"].items() if k != "wall_time"}
    return {"best": best, "optima": summary["optima"], "starts": summary["starts"],
            "converged_to_best": summary["converged_to_best"], "failures": summary["failures"]}


def test_sigkilled_multistart_resumes_to_the_uninterrupted_answer(tmp_path):
    store = tmp_path / "ms.sqlite"
    args = ["multistart", "crosstube-sea", "--starts", str(N_STARTS), "--seed", "3", "--quiet"]
    rng = np.random.default_rng(7)

    def stored() -> int:
        if not store.exists() or not store.stat().st_size:
            return 0
        try:
            conn = sqlite3.connect(f"{store.resolve().as_uri()}?mode=ro", uri=True)
            try:
                return conn.execute("SELECT count(*) FROM units").fetchone()[0]
            finally:
                conn.close()
        except sqlite3.Error:
            return 0

    kills, counts = 0, [0]
    for attempt in range(3):
        resume = ["--resume"] if attempt else []
        proc = subprocess.Popen([sys.executable, "-m", "optdesign.cli", *args, "--store", str(store), *resume,
                                 "--out", str(tmp_path / f"cut{attempt}")], cwd=ROOT, stderr=subprocess.PIPE,
                                text=True)
        try:
            if wait_until(lambda: stored() > counts[-1], proc):
                time.sleep(float(rng.uniform(0.0, 0.4)))
                proc.send_signal(signal.SIGKILL)
            proc.wait(timeout=120)
        finally:
            if proc.poll() is None:
                proc.kill()
        if proc.returncode != -signal.SIGKILL:
            break
        kills += 1
        conn = sqlite3.connect(f"{store.resolve().as_uri()}?mode=ro", uri=True)
        assert conn.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
        n, distinct, top = conn.execute("SELECT count(*), count(DISTINCT idx), max(idx) FROM units").fetchone()
        conn.close()
        assert n == distinct and n >= counts[-1] and top < N_STARTS
        counts.append(n)
    assert kills >= 1
    from optdesign.cli import main

    assert main([*args, "--store", str(store), "--resume", "--out", str(tmp_path / "resumed")]) == 0
    resumed = json.loads((tmp_path / "resumed" / "summary.json").read_text())
    assert resumed["resumed"] == counts[-1]
    conn = sqlite3.connect(f"{store.resolve().as_uri()}?mode=ro", uri=True)
    rows = conn.execute("SELECT idx, payload FROM units ORDER BY idx").fetchall()
    conn.close()
    assert [i for i, _ in rows] == list(range(N_STARTS))
    assert all(od.Result.from_dict(msgpack.unpackb(p)).x for _, p in rows)     # every stored start decodes whole
    assert main([*args, "--out", str(tmp_path / "plain")]) == 0
    plain = json.loads((tmp_path / "plain" / "summary.json").read_text())
    assert plain["resumed"] == 0 and comparable(resumed) == comparable(plain)
