"""The benchmark runner's bookkeeping (not the timings: those are measured in benchmarks/)."""
from benchmarks import run as runner


def entry(ratio, date, load):
    return {"ours": 1.0, "baseline": ratio, "ratio": ratio, "unit": "s", "notes": "n", "date": date, "load": load}


def test_merge_keeps_the_other_entries_and_states_every_load():
    old = {"machine": "m", "quick": False, "date": "2026-12-14", "load": [1.0, 1.2],
           "benchmarks": {"a": entry(2.0, "2026-12-14", [1.0, 1.2]), "b": entry(3.0, "2026-12-14", [0.5, 0.7])}}
    new = {"machine": "m", "quick": False, "date": "2026-12-15", "load": [4.0, 5.0],
           "benchmarks": {"b": entry(4.0, "2026-12-15", [4.0, 5.0])}}
    m = runner.merged(old, new)
    assert m["benchmarks"]["a"]["ratio"] == 2.0 and m["benchmarks"]["b"]["ratio"] == 4.0
    assert m["load"] == [1.0, 5.0] and m["date"] == "2026-12-14 to 2026-12-15"
    text = runner.table(m)
    assert "load average 1.0 to 5.0 around the modules" in text and text.count("\n| ") == 3
