"""The report's rows: kinds, tolerances from the printed digits, and the headline."""
import pytest

import optdesign as od
from optdesign.report import PRINTED, counts, differs_by_source, headline


@pytest.mark.parametrize("text, half", [("6.84", 0.005), ("25220", 0.5), ("-0.6856", 5e-5), ("3.305e12", 5e8),
                                        ("1.0", 0.05), ("0", 0.5), ("3.7e-4", 5e-6), ("100.0", 0.05)])
def test_printed_precision(text, half):
    assert od.printed_precision(text) == pytest.approx(half)


def test_printed_precision_rejects_what_is_not_a_number():
    with pytest.raises(od.InputError, match="as printed"):
        od.printed_precision("about 8")


def test_the_tolerance_follows_from_the_print():
    ok = od.row("Table 3.3", "mass", "6.84", 6.8449, unit="kg")
    assert ok["status"] == "ok" and ok["tolerance"] == pytest.approx(0.005) and ok["tolerance_basis"] == PRINTED
    assert ok["quantity"] == "mass [kg]" and ok["thesis"] == "6.84" and ok["kind"] == "reproduction"
    miss = od.row("Table 3.3", "mass", "6.84", 6.795, unit="kg", if_not_ok="Eq. (3.15) gives 6.795")
    assert miss["status"] == "differs" and miss["difference"] == pytest.approx(-0.045)
    assert miss["note"] == "Eq. (3.15) gives 6.795"
    tighter = od.row("Sec. 6.3.2", "current at 3 m/s", "0", 0.0, 0.0)    # tighter than the print: no reason needed
    assert tighter["status"] == "ok" and tighter["tolerance"] == 0.0


def test_a_looser_tolerance_needs_its_reason_in_the_note():
    with pytest.raises(od.InputError, match="looser than the print"):
        od.row("Table 3.3", "mass", "6.84", 6.795, 0.01)
    r = od.row("Figs. 2.4/2.5", "delta", "250.0", 263.6, **od.widen("250.0", "the thesis's own 13 % (Table 2.4)",
                                                                     to=0.13 * 250.0))
    assert r["status"] == "ok" and r["tolerance"] == pytest.approx(32.5)
    assert r["tolerance_basis"] == "the thesis's own 13 % (Table 2.4) (±32.5 in all)"
    assert r["tolerance_basis"] in r["note"]
    # a consistency row may state a looser tolerance in words; a reproduction states the computed amount
    c = od.row("Sec. 4.9", "ratio", "0.83", 0.84, 0.02, kind="consistency", basis="b", why="the print of both carried")
    assert c["status"] == "ok"
    with pytest.raises(od.InputError, match="states no computed amount"):
        od.row("Figs. 2.4/2.5", "delta", "250.0", 263.6, 0.13, relative=True, why="the thesis's own 13 % (Table 2.4)")


def test_widen_states_its_amount_and_its_source():
    by = od.widen("1.59", "Table 5.3's Bi rounding carried", by=0.01)
    assert by["tolerance"] == pytest.approx(0.015) and by["why"].endswith("(±0.01 beyond the print's ±0.005)")
    assert od.row("Table 6.1", "I", "1.59", 1.604, **by)["status"] == "ok"
    assert od.row("Table 6.1", "I", "1.59", 1.606, **by, note="n")["status"] == "differs"
    with pytest.raises(od.InputError, match="where in the thesis"):
        od.widen("1.59", "a model error", by=0.01)
    with pytest.raises(od.InputError, match="by= .* or to="):
        od.widen("1.59", "Table 5.3", by=0.01, to=0.02)
    with pytest.raises(od.InputError, match="finite and >= 0"):
        od.widen("1.59", "Table 5.3", to=float("nan"))
    # a stated amount that does not give the tolerance is caught
    with pytest.raises(od.InputError, match="gives 0.015, not the tolerance"):
        od.row("Table 6.1", "I", "1.59", 1.6, 0.05, why=by["why"])


def test_kinds_and_their_bases():
    with pytest.raises(od.InputError, match="kind must be"):
        od.row("s", "q", "1.0", 1.0, kind="check")
    with pytest.raises(od.InputError, match="holds by"):
        od.row("s", "q", "1.0", 1.0, kind="consistency")
    with pytest.raises(od.InputError, match="predicts a printed number"):
        od.row("s", "q", None, 1.0, 0.1, reference=1.0, why="w")
    with pytest.raises(od.InputError, match="tolerance and why"):
        od.row("s", "q", None, 1.0, reference=1.0, kind="self-check", basis="b")
    with pytest.raises(od.InputError, match="as printed"):
        od.row("s", "q", 6.84, 6.84)
    with pytest.raises(od.InputError, match="not both"):
        od.row("s", "q", "1.0", 1.0, reference=1.0)
    s = od.row("s", "CVODES against the closed form", None, 3e-11, 1e-8, reference=0.0, kind="self-check",
               basis="the ODE integrated", why="integrator tolerance")
    assert s["status"] == "ok" and s["thesis"] == "" and s["reference"] == 0.0 and s["basis"] == "the ODE integrated"


def test_open_and_unexplained_rows():
    o = od.row("Table 6.1", "current", "2.187", None, note="beyond capability")
    assert o["status"] == "open" and o["difference"] is None
    with pytest.raises(od.InputError, match="needs a note"):
        od.row("Table 6.1", "current", "2.187", None)
    with pytest.raises(od.InputError, match="needs a note"):
        od.row("Table 6.1", "current", "2.187", 2.0)


def test_counts_and_headline_count_reproductions_only():
    rows = [od.row("a", "x", "1.0", 1.0), od.row("a", "y", "1.0", 2.0, note="n"),
            od.row("a", "z", "1.0", 1.0, kind="consistency", basis="an input read back")]
    c = counts(rows)
    assert c["reproduction"] == {"ok": 1, "differs": 1, "open": 0}
    assert c["consistency"] == {"ok": 1, "differs": 0, "open": 0} and c["calibration"]["ok"] == 0
    assert headline(rows).startswith("2 reproduction rows") and "1 ok (50 %)" in headline(rows)


def test_differs_by_source_groups_the_differing_reproductions():
    rows = [od.row("Table 5.2", "a", "0.260", 0.265, note="n"), od.row("Table 5.2", "b", "0.700", 0.700),
            od.row("Eq. (3.17)", "c", "928", 1087.6, note="n"), od.row("Eq. (3.17)", "d", "581", 1081.7, note="n"),
            od.row("Table 5.1", "e", "389085", 389085.0, kind="consistency", basis="b")]
    got = differs_by_source(rows)
    assert [g[:3] for g in got] == [["Eq. (3.17)", 2, 2], ["Table 5.2", 1, 2]]
    assert got[1][3] == pytest.approx(0.005 / 0.0005) and got[1][5] == pytest.approx(100 * 0.005 / 0.26)
    assert got[0][4] == pytest.approx((1081.7 - 581) / 0.5)
    rows += [od.row("Table 3.1 row 1", "f", "129.7", 129.2, note="n"), od.row("Table 3.1 row 2", "g", "180.5", 180.5)]
    assert ["Table 3.1", 1, 2] in [g[:3] for g in differs_by_source(rows)]


def test_beyond_rows_have_no_thesis_value_and_never_count():
    with pytest.raises(od.InputError, match="no thesis value"):
        od.row("landing-3dof", "q", "1.0", 1.0, kind="beyond", basis="b")
    with pytest.raises(od.InputError, match="checks"):
        od.row("landing-3dof", "q", None, 1.0, 0.1, reference=1.0, kind="beyond", why="w")
    b = od.row("landing-3dof", "optimal control never worse than the rule", None, 0.0, 1e-6, reference=0.0,
               kind="beyond", basis="the rule is a feasible point of the OCP", why="IPOPT tolerance")
    assert b["status"] == "ok" and b["kind"] == "beyond" and b["thesis"] == ""
    miss = od.row("landing-3dof", "energy balance", None, 0.1, 1e-6, reference=0.0, kind="beyond",
                  basis="work of the rigid body", why="integrator error", note="the balance is off")
    rows = [od.row("a", "x", "1.0", 1.0), b, miss]
    c = counts(rows)
    assert c["beyond"] == {"ok": 1, "differs": 1, "open": 0} and sum(c["reproduction"].values()) == 1
    assert headline(rows).startswith("1 reproduction rows") and "2 further rows" in headline(rows)
