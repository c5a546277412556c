"""Semi-active control (thesis Chapter 6): inverse model, Table 6.1, Eqs. (6.4)-(6.7), closed loop."""
import numpy as np
import pytest

import optdesign as od
from problems import semi_active as sa
from problems import sdof_landing as sdof

T = sa.THESIS


def test_registry():
    from optdesign import registry
    assert registry.available()["semi-active"][0] == "problems.semi_active"


@pytest.mark.parametrize("model", ["femm", "analytic"])
def test_current_inversion_round_trip(model):
    i_sat = sa.saturation_current(model)
    for i in np.linspace(0.05, i_sat - 0.01, 9):
        current, status = sa.control_current(sa.yield_force(i, model), model)
        assert status == "ok" and current == pytest.approx(i, abs=1e-9)
    assert sa.control_current(10.0, model) == (0.0, "field-off")
    assert sa.control_current(sa.yield_force(i_sat, model) + 1, model) == (i_sat, "saturated")
    with pytest.raises(od.InputError, match="femm"):
        sa.control_current(1000.0, "magic")


def test_table_6_1():
    # to the printed digits: the forces within Table 5.3's Bi° rounding (5e-5 x 10318.5 N), the currents
    # by Eq. (4.41) as the thesis used it (10.684)
    t = T["table_6_1"]
    g, h = sa.inverse_model(4.5, "G"), sa.inverse_model(4.5, "H")
    assert g["F_off"] == pytest.approx(T["F_off"], abs=0.05)
    bi = 5e-5 * T["F_off"]
    assert g["Fy_c"] == pytest.approx(t[("G", "compression")][1], abs=0.05 + bi)
    assert g["Fy_r"] == pytest.approx(t[("G", "rebound")][1], abs=0.05 + bi)
    assert h["Fy_r"] == pytest.approx(t[("H", "rebound")][1], abs=0.5 + bi)
    assert g["I_c"] == pytest.approx(t[("G", "compression")][0], abs=0.005)
    assert g["I_r"] == pytest.approx(t[("G", "rebound")][0], abs=0.005)
    assert h["I_r"] == pytest.approx(t[("H", "rebound")][0], abs=0.05)
    # H at 4.5 m/s needs more than the FEMM fit gives at 2.6 A
    assert h["I_c_status"] == "saturated" and h["Fy_c"] > h["F_max"]


def test_eqs_6_4_and_6_5_refitted_on_the_fig_6_4_grid():
    fits = sa._thesis_grid_fits()
    # G from our currents alone: to 1e-3; H with Table 6.1's 2.187 A at 4.5 m/s: to 1e-4
    assert np.max(np.abs(fits["G"] - np.array(T["eq_6_4"]))) < 1e-3
    assert np.max(np.abs(fits["H"] - np.array(T["eq_6_5"]))) < 1e-4
    assert np.polyval(T["eq_6_5"], 4.5) == pytest.approx(2.171, abs=5e-4)     # not the 2.187 it was fitted to


def test_root_problem_reports_saturation_as_no_root():
    p = sa.build()
    g = od.solve_root(p)
    assert g.success and g.x["I_c"] == pytest.approx(sa.inverse_model(4.5, "G")["I_c"], abs=1e-9)
    h = od.solve_root(p, params={"k": sdof.DESIGNS["H"]["k"]})
    assert not h.success
    assert "no root within the bounds" in h.message and "I_c at a bound" in h.message


def test_eqs_6_4_to_6_7_from_a_sweep():
    v0s = np.linspace(3.5, 4.5, 6)
    p = sa.build()
    g = od.sweep(p, {"v0": v0s})
    assert g.success
    assert np.max(np.abs(g.column("I_c") - np.polyval(T["eq_6_4"], v0s))) <= 0.1
    assert np.ptp(g.column("I_r")) < 1e-9                          # rebound current independent of v0
    assert g.column("I_r")[0] == pytest.approx(T["eq_6_6"], abs=2e-4)
    h = od.sweep(p, {"v0": v0s}, params={"k": sdof.DESIGNS["H"]["k"]})
    ok = h.point_success
    assert ok.tolist() == [True] * 5 + [False]                      # 4.5 m/s: beyond capability
    err = np.abs(h.column("I_c") - np.polyval(T["eq_6_5"], v0s))[ok]
    assert err.max() <= 0.07
    assert h.column("I_r")[0] == pytest.approx(0.5628, abs=1e-4)    # Eq. (6.7) prints 0.5922 (see the report)
    # implicit sensitivity of the current to the sink rate vs a finite difference
    fd = (od.solve_root(p, params={"v0": 4.0 + 1e-5}).x["I_c"] - od.solve_root(p, params={"v0": 4.0 - 1e-5}).x["I_c"]) / 2e-5
    assert od.solve_root(p, params={"v0": 4.0}).sensitivities["I_c"]["v0"] == pytest.approx(fd, rel=1e-5)


def test_closed_loop_soft_landing_without_rebound_oscillation():
    S = sdof.TABLE_5_1["S"]
    g = sa._cycle_metrics(sa.simulate("mrea", n=501), S)
    assert g["stroke_ratio"] == pytest.approx(1.0, abs=0.005)
    assert abs(g["x_after_cycle"]) < 1e-3
    assert g["oscillation_after_cycle"] < 1e-3
    zeta = od.solve(sdof.build_passive_ea(), x0={"zeta": 0.3}).x["zeta"]
    c = sa._cycle_metrics(sa.simulate("passive", zeta=zeta, n=501), S)
    a = sa._cycle_metrics(sa.simulate("undamped", n=501), S)
    assert c["stroke_ratio"] > 1.1 and c["oscillation_after_cycle"] > 0.05   # end-stop, keeps oscillating
    assert a["stroke_ratio"] > 1.5 and a["a_peak"] > g["a_peak"]
    with pytest.raises(od.InputError, match="zeta"):
        sa.simulate("passive")


def test_reproduce_quick(tmp_path):
    out = sa.reproduce(tmp_path, quick=True)
    rows = {r["quantity"].split(" [")[0]: r for r in out["rows"]}
    bad = {q for q, r in rows.items() if r["status"] == "differs" and r["kind"] == "reproduction"}
    # the documented differences only
    assert bad == {"H compression yield force per MREA", "G: compression current fit, coefficient of v0^1",
                   "G: compression current fit, coefficient of v0^0", "H: rebound current (constant over v0)",
                   "H: current at 3 m/s (\"the magnetic field is not activated in both model\")",
                   "peak acceleration, undamped (A)", "peak acceleration, bi-fold MREA (G)",
                   "peak acceleration below the undamped design, passive full stroke (D)"}
    assert rows["H compression current"]["status"] == "open"
    assert all(r["note"] for r in out["rows"] if r["status"] != "ok")
    assert all(r["status"] == "ok" for r in out["rows"] if r["kind"] == "self-check")
    assert all(__import__("pathlib").Path(f).exists() for f in out["figures"])
