"""The committed results/reproduction.csv matches a fresh quick run, row by row."""
import math
from pathlib import Path

import pytest

from optdesign.report import read_csv, reproduce_all

COMMITTED = Path(__file__).resolve().parents[1] / "results" / "reproduction.csv"


@pytest.fixture(scope="module")
def fresh(tmp_path_factory):
    return reproduce_all(tmp_path_factory.mktemp("results"), quick=True)["rows"]


def _num(text):
    return None if text in ("", None) else float(text)


def test_committed_report_covers_the_thesis():
    rows = read_csv(COMMITTED)
    assert len(rows) >= 40
    ok = sum(r["status"] == "ok" for r in rows)
    assert ok >= 0.9 * len(rows), f"{ok}/{len(rows)} ok"
    assert all(r["note"] for r in rows if r["status"] != "ok"), "every non-ok row needs a note"
    sources = " ".join(r["source"] for r in rows)
    for needed in ("Table 2.4", "Table 2.5", "Table 2.7", "Table 3.2", "Table 3.3", "Table 4.6", "Table 4.7",
                   "Table 5.2", "Table 5.3", "Table 5.4", "Table 6.1", "Figs. 2.4/2.5", "Fig. 5.8", "Fig. 6.4",
                   "Eq. 4.42", "Eq. (6.4)", "Eq. (6.5)"):
        assert needed in sources, needed
    assert (COMMITTED.parent / "REPORT.md").exists()


def test_committed_rows_match_a_fresh_run(fresh):
    committed = {(r["source"], r["quantity"]): r for r in read_csv(COMMITTED)}
    now = {(r["source"], r["quantity"]): r for r in fresh}
    assert set(now) == set(committed), (sorted(set(now) ^ set(committed)))[:5]
    for key, old in committed.items():
        new = now[key]
        assert new["status"] == old["status"], key
        ours_old, ours_new = _num(old["ours"]), new["ours"]
        if ours_old is None or ours_new is None or not math.isfinite(ours_new):
            assert ours_old is None and (ours_new is None or not math.isfinite(ours_new)), key
            continue
        tol = float(old["tolerance"])
        thesis = _num(old["thesis"])
        scale = 1.0 if new["absolute"] or not thesis else abs(thesis)
        # the CSV prints 6 significant digits; allow that rounding on top of the row's tolerance
        assert abs(ours_new - ours_old) <= tol * scale + 1e-5 * max(abs(ours_old), 1e-12), key
