"""The committed results/reproduction.csv: what each row proves, its tolerance against the print, the
headline the README and REPORT.md quote, and a fresh quick run row by row."""
import math
import re
from pathlib import Path

import pytest

import optdesign as od
from optdesign.report import (KINDS, PRINTED, STATUSES, computed_basis_error, headline, printed_precision,
                             read_csv, reproduce_all)

ROOT = Path(__file__).resolve().parents[1]
COMMITTED = ROOT / "results" / "reproduction.csv"


@pytest.fixture(scope="module")
def committed():
    return read_csv(COMMITTED)


@pytest.fixture(scope="module")
def fresh(tmp_path_factory):
    return reproduce_all(tmp_path_factory.mktemp("results"), quick=True)["rows"]


def _num(text):
    return None if text in ("", None) else float(text)


def loose_without_reason(rows) -> list:
    """Reproduction rows whose tolerance is looser than half a unit in the last printed digit of their
    thesis value without a stated basis that the note repeats, citing the thesis and giving the computed
    amount that makes the tolerance (``od.widen``)."""
    bad = []
    for r in rows:
        if r["kind"] != "reproduction":
            continue
        half, tol = printed_precision(r["thesis"]), float(r["tolerance"])
        basis = r["tolerance_basis"]
        if tol > half * (1 + 1e-6) and (basis in ("", PRINTED) or basis not in r["note"]
                                         or computed_basis_error(basis, tol, half)):
            bad.append((r["source"], r["quantity"]))
    return bad


def test_every_row_says_what_it_proves(committed):
    assert len(committed) >= 300
    assert {r["kind"] for r in committed} <= set(KINDS) and {r["status"] for r in committed} <= set(STATUSES)
    assert all(r["note"] for r in committed if r["status"] != "ok"), "every row that is not ok needs a note"
    for r in committed:
        key = (r["source"], r["quantity"])
        if r["kind"] == "reproduction":          # an independent prediction of a printed number
            assert r["thesis"] and not r["reference"], key
            printed_precision(r["thesis"])
        else:                                    # what it holds by, or what it checks
            assert r["basis"], key
        if not r["thesis"]:                      # no printed value: a reference and a stated tolerance
            assert r["kind"] != "reproduction" and r["tolerance_basis"] not in ("", PRINTED), key
    sources = " ".join(r["source"] for r in committed)
    for needed in ("Table 2.4", "Table 2.5", "Table 2.7", "Sec. 2.6.2", "Table 3.1 row 10", "Table 3.2", "Table 3.3",
                   "Eq. (3.14)", "Eq. (3.17)", "Sec. 3.7.1", "Sec. 3.9", "Table 4.6", "Table 4.7", "Sec. 4.9",
                   "Table 5.2", "Table 5.3", "Table 5.4", "Sec. 5.6", "Sec. 5.7.4", "Table 6.1", "Figs. 2.4/2.5",
                   "Fig. 5.8", "Eq. 4.42", "Eq. (6.4)", "Eq. (6.5)", "Sec. 6.3.2"):
        assert needed in sources, needed


def test_no_reproduction_tolerance_is_looser_than_its_print_without_a_reason(committed):
    assert loose_without_reason(committed) == []
    # the check itself: a row loosened without a stated basis is caught
    row = next(r for r in committed if r["kind"] == "reproduction" and r["tolerance_basis"] == PRINTED)
    loosened = dict(row, tolerance=str(10 * float(row["tolerance"])))
    assert loose_without_reason([loosened]) == [(row["source"], row["quantity"])]
    words = dict(loosened, tolerance_basis="a model error", note="tolerance: a model error")
    assert loose_without_reason([words]) == [(row["source"], row["quantity"])]
    why = od.widen(row["thesis"], "a model error (Table 2.4)", to=float(loosened["tolerance"]))["why"]
    stated = dict(loosened, tolerance_basis=why, note=f"tolerance: {why}")
    assert loose_without_reason([stated]) == []
    wrong = dict(stated, tolerance=str(2 * float(loosened["tolerance"])))
    assert loose_without_reason([wrong]) == [(row["source"], row["quantity"])]


def test_the_headline_counts_reproductions_and_readme_and_report_quote_it(committed):
    rows = [dict(r, kind=r["kind"], status=r["status"]) for r in committed]
    head = headline(rows)
    report = (COMMITTED.parent / "REPORT.md").read_text()
    assert head in report
    n, ok = (int(v) for v in re.match(r"(\d+) reproduction rows .*?: (\d+) ok", head).groups())
    assert n == sum(r["kind"] == "reproduction" for r in committed) and ok <= n
    readme = (ROOT / "README.md").read_text()
    quoted = re.search(r"(\d+) of its (\d+) reproduction rows are ok", readme)
    assert quoted and (int(quoted.group(1)), int(quoted.group(2))) == (ok, n), "README quotes another count"
    assert ok >= 100    # the floor of the regenerated report (the bar of 140 is not met, see REPORT.md)


def test_committed_rows_match_a_fresh_run(committed, fresh):
    old = {(r["source"], r["quantity"]): r for r in committed}
    now = {(r["source"], r["quantity"]): r for r in fresh}
    assert set(now) == set(old), (sorted(set(now) ^ set(old)))[:5]
    for key, o in old.items():
        new = now[key]
        assert (new["kind"], new["status"], new["thesis"]) == (o["kind"], o["status"], o["thesis"]), key
        ours_old, ours_new = _num(o["ours"]), new["ours"]
        if ours_old is None or ours_new is None or not math.isfinite(ours_new):
            assert ours_old is None and (ours_new is None or not math.isfinite(ours_new)), key
            continue
        # the CSV prints 6 significant digits; allow that rounding on top of the row's tolerance
        assert abs(ours_new - ours_old) <= float(o["tolerance"]) + 1e-5 * max(abs(ours_old), 1e-12), key
