"""The report's rows: kinds, tolerances from the printed digits, and the headline."""
import pytest

import optdesign as od
from optdesign.report import PRINTED, counts, headline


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
    r = od.row("Figs. 2.4/2.5", "delta", "250.0", 263.6, 0.13, relative=True, why="the thesis's own 13 % (Table 2.4)")
    assert r["status"] == "ok" and r["tolerance"] == pytest.approx(32.5)
    assert r["tolerance_basis"] == "the thesis's own 13 % (Table 2.4)" and r["tolerance_basis"] in r["note"]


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
