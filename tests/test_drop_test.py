"""Drop test of the conventional gear (thesis Chapter 2): Tables 2.4-2.7 and the charts."""
import numpy as np
import pytest

import optdesign as od
import problems.drop_test as dt


@pytest.fixture(scope="module")
def table_2_4():
    sw = od.sweep(dt.build(), {"v0": [3.0, 4.0], "L": [0.67, 1.0], "m": [1000.0, 1500.0, 2000.0]},
                  sensitivities=False, progress=False)
    return {(r["v0"], r["m"], r["L"]): r for r in sw.rows()}


def test_table_2_4_analytical_column_to_001_mm(table_2_4):
    for v0, m, L, d_thesis, _ in dt.TABLE_2_4:
        r = table_2_4[(v0, float(m), L)]
        assert r["success"]
        assert abs(1000 * r["delta"] - float(d_thesis)) <= 0.005, (v0, m, L)   # half the printed 0.01 mm
        assert abs(r["delta"] - r["delta_closed"]) < 1e-9                       # root == Eq. (2.15)
        assert r["branch"] == 1                                                 # all plastic


def test_elastic_branch_and_threshold():
    root = od.solve_root(dt.build(), params={"v0": 0.5, "L": 1.0}, sensitivities=False)
    assert root.success and root.outputs["branch"] == 0
    ke, m = dt.BASELINE["Ke"], 2260.0
    assert root.x["delta"] == pytest.approx(np.sqrt(m * 0.5**2 / ke), rel=1e-9)   # Eq. (2.7), L = 1
    assert root.outputs["v_threshold"] == pytest.approx(1.076, abs=5e-4)        # Eq. (2.8), text 1.076
    thr = od.compile(dt.build()).evaluate({"delta": 0.1}, params={"L": 0.67})["outputs"]["v_threshold"]
    assert thr == pytest.approx(0.715, abs=1e-3)   # what Eq. (2.8) gives; the text's 0.91 does not follow
    # at the threshold velocity the gear just reaches dy
    r = od.solve_root(dt.build(), params={"v0": root.outputs["v_threshold"], "L": 1.0}, sensitivities=False)
    assert r.x["delta"] == pytest.approx(dt.BASELINE["dy"], rel=1e-6)


def test_table_2_5_effective_mass():
    # Eq. (2.4) at the printed ABAQUS-2 deflection gives nine of the twelve m_e to their printed 0.1 kg;
    # 1009.2 kg follows from the ABAQUS-1 deflection instead, 966.0 and 1505.0 from neither.
    rows = {(r["v0"], r["m"], r["L"]): r for r in dt._table_2_5(od.compile(dt.build()))}
    off = {(3.0, 1500, 1.0), (4.0, 2000, 0.67), (4.0, 1500, 1.0)}
    for key, r in rows.items():
        hit = abs(r["m_e"] - float(r["thesis"])) <= 0.05
        assert hit == (key not in off), key
    assert abs(rows[(4.0, 1500, 1.0)]["m_e_abaqus1"] - 1009.2) <= 0.05


def test_tables_2_6_and_2_7():
    cp = od.compile(dt.build())
    me_limit = cp.evaluate({"delta": 0.250}, params={"v0": 2.0, "L": 0.67})["outputs"]["m_e"]
    assert me_limit == pytest.approx(1427.0, rel=2e-3)
    me_res = cp.evaluate({"delta": 0.262}, params={"v0": 2.44, "L": 1.0})["outputs"]["m_e"]
    assert me_res == pytest.approx(1220.0, rel=1e-2)      # 1212.8 at 262 mm; 1220 is ~257 mm
    n_limit = cp.evaluate({"delta": 0.250}, params={"v0": 2.0, "L": 0.67, "Ay": 15.85})["outputs"]["n"]
    n_res = cp.evaluate({"delta": 0.262}, params={"v0": 2.44, "L": 1.0, "Ay": 20.5})["outputs"]["n"]
    assert n_limit == pytest.approx(2.32, abs=0.01)
    assert n_res == pytest.approx(2.68, abs=0.03)


def test_impact_energy_and_load_factor_identity():
    # Eq. (2.1) at L = 1 is the kinetic energy; Eq. (1.2) with Ay = 0 and L = 0 gives m_e/m
    ev = od.compile(dt.build()).evaluate({"delta": 0.3}, params={"v0": 2.44, "L": 1.0})["outputs"]
    assert ev["impact_energy"] == pytest.approx(0.5 * 2260 * 2.44**2)
    ev0 = od.compile(dt.build()).evaluate({"delta": 0.3}, params={"L": 0.0, "Ay": 0.0})["outputs"]
    assert ev0["n"] == pytest.approx(ev0["m_e"] / 2260)


def test_charts_feasible_region(tmp_path):
    sw, path = dt.chart(dt.BASELINE, 1.0, path=tmp_path / "fig.png")
    assert path.exists() and sw.success and sw.points == 41
    d = sw.column("delta")
    assert np.all(np.diff(d) > 0)                    # deflection grows with sink rate
    assert np.all(np.diff(sw.column("m_e")) > 0)     # and so does m_e at L = 1
    v_ok = sw.column("v0")[d <= dt.DELTA_LIMIT].max()
    # the softer optimum gear has a narrower feasible range (Sec. 3.9)
    sw_opt, _ = dt.chart(dt.OPTIMUM, 1.0)
    assert sw_opt.column("v0")[sw_opt.column("delta") <= dt.DELTA_LIMIT].max() < v_ok


def test_reproduce(tmp_path):
    res = dt.reproduce(tmp_path)
    assert len(res["figures"]) == 4
    t24 = [r for r in res["rows"] if r["source"] == "Table 2.4"]
    assert len(t24) == 12 and all(r["status"] == "ok" and r["kind"] == "reproduction" for r in t24)
    assert all(r["kind"] == "consistency" for r in res["rows"] if r["source"] == "Table 2.5")
    free_fall = {r["quantity"]: r["status"] for r in res["rows"]
                 if r["source"] == "Sec. 2.6.2" and r["quantity"].startswith(("release height", "touchdown"))}
    # g = 9.81 gives 303.4 mm for the reserve-energy drop, the thesis prints 303.5
    assert free_fall == {"release height, limit load drop [mm]": "ok", "touchdown instant, limit load drop [s]": "ok",
                         "release height, reserve energy drop [mm]": "differs",
                         "touchdown instant, reserve energy drop [s]": "ok"}
    assert all(r["note"] for r in res["rows"] if r["status"] != "ok")
    # Sec. 2.6.2: ABAQUS drops the printed m_e from rest; the analytic root lands within Table 2.4's 13 %
    abaqus = [r for r in res["rows"] if r["quantity"].startswith("ABAQUS peak deflection, ")]
    assert len(abaqus) == 2 and all(r["kind"] == "reproduction" for r in abaqus)
    assert all(0 < r["difference"] <= r["tolerance"] for r in abaqus), "the analytic model is softer than ABAQUS"
