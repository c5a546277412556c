"""SDOF landing models (thesis Chapter 5): Tables 5.2-5.4, Fig. 5.8 lines, linearisation, non-linear gear."""
import math

import numpy as np
import pytest

import optdesign as od
from problems import sdof_landing as sdof

T = sdof.THESIS


@pytest.fixture(scope="module")
def optima():
    b = sdof.build_bingham()
    return {d: od.solve_root(b, params=over) for d, over in sdof.DESIGNS.items()}


def test_registry():
    from optdesign import registry
    names = registry.available()
    for name in ("bingham", "bingham-response", "passive-ea", "passive-ea-stroke", "stiffness-linearisation",
                 "bingham-nonlinear", "nonlinear-response"):
        assert names[name][0] == "problems.sdof_landing"


@pytest.mark.parametrize("design", ["G", "H"])
def test_table_5_3_to_1e4(optima, design):
    r = optima[design]
    assert r.success and r.residual_norm < 1e-12, r.message
    bc, br = T["table_5_3"][design]
    assert round(r.x["Bi_c"], 4) == bc
    assert round(r.x["Bi_r"], 4) == br


def test_table_6_1_forces_from_the_bingham_outputs(optima):
    out = optima["G"].outputs
    assert out["F_off_damper"] == pytest.approx(10318.5, abs=0.05)
    assert out["Fy_c_damper"] == pytest.approx(11523.7, abs=0.5)
    assert out["Fy_r_damper"] == pytest.approx(7373.6, abs=0.5)


def test_sensitivity_is_the_chart_slope(optima):
    # x̄_eq = 2ζ Bi_c v̄0 - δ̄st(1-L) is fixed by the stroke condition, so dBi_c/dL = -δ̄st/(2ζ v̄0)
    r = optima["G"]
    o = r.outputs
    assert r.sensitivities["Bi_c"]["L"] == pytest.approx(-o["dst_bar"] / (2 * o["zeta"] * o["vbar0"]), rel=1e-10)
    assert r.sensitivities["Bi_r"]["L"] == pytest.approx(+o["dst_bar"] / (2 * o["zeta"] * o["vbar0"]), rel=1e-10)
    # and against a central finite difference of two more solves
    b = sdof.build_bingham()
    h = 1e-5
    fd = (od.solve_root(b, params={"v0": 4.5 + h}).x["Bi_c"] - od.solve_root(b, params={"v0": 4.5 - h}).x["Bi_c"]) / (2 * h)
    assert r.sensitivities["Bi_c"]["v0"] == pytest.approx(fd, rel=1e-6)


def test_fig_5_8_lines_from_a_sweep():
    res = od.sweep(sdof.build_bingham(), {"v0": [3.5, 4.0, 4.5], "L": np.linspace(0.5, 1.0, 6)})
    assert res.success
    lines = sdof.bio_lines(res, [3.5, 4.0, 4.5])
    for v, (a, b) in T["fig_5_8"].items():
        slope, icpt = lines[v]["Bi_c"]
        assert slope == pytest.approx(a, abs=2e-3)
        assert icpt == pytest.approx(b, abs=2e-3)
        assert lines[v]["dBi_c/dL"] == pytest.approx(slope, rel=1e-8)
        assert lines[v]["Bi_r"][0] == pytest.approx(-slope, rel=1e-8)   # rebound slope is the mirror image


def test_negative_bingham_at_low_sink_rate():
    r = od.solve_root(sdof.build_bingham(), params={"v0": 3.0, "L": 1.0})
    assert r.success and r.x["Bi_c"] < 0   # the spring alone stops the mass within S (DIGEST)


@pytest.mark.parametrize("design", ["G", "H"])
def test_table_5_4(optima, design):
    resp = sdof.build_response()
    bc, br = optima[design].x["Bi_c"], optima[design].x["Bi_r"]
    t = T["table_5_4"][design]
    for j, f in enumerate((0.5, 1.0)):
        r = od.solve_root(resp, params={**sdof.DESIGNS[design], "Bi_c": f * bc, "Bi_r": f * br})
        assert r.success, r.message
        assert r.outputs["x_c"] == pytest.approx(t["x_c"][j], abs=0.005)
        assert r.outputs["x_end"] == pytest.approx(t["x_end"][j], abs=0.005)
        assert r.outputs["A_peak"] == pytest.approx(t["A"][j], rel=0.01)
    if design == "G":
        r = od.solve_root(resp, params={"Bi_c": 1.25 * bc, "Bi_r": 1.25 * br})
        assert r.outputs["x_c"] == pytest.approx(T["overestimated"]["x_c"], abs=0.005)
        assert r.outputs["x_end"] == pytest.approx(T["overestimated"]["x_end"], abs=0.005)


@pytest.mark.parametrize("design", ["G", "H"])
def test_analytic_response_matches_cvodes(optima, design):
    r = optima[design]
    params = {**sdof.build_bingham().defaults(), **sdof.DESIGNS[design]}
    assert sdof.integrate_check(params, r.x["Bi_c"], r.x["Bi_r"], r.x["t_c"], n=50) < 1e-7


def test_table_5_2_passive_ea():
    pea, pes = sdof.build_passive_ea(), sdof.build_passive_ea_stroke()
    t = T["table_5_2"]
    for k, cmin, cfull in ((389085.0, "C", "D"), (295876.0, "E", "F")):
        rmin = od.solve(pea, x0={"zeta": 0.3}, params={"k": k})
        rfull = od.solve_root(pes, params={"k": k})
        assert rmin.success and rfull.success
        # same ζ for both gears: the non-dimensional curves are identical at L = 1 (design E's 0.29 is not)
        assert rmin.x["zeta"] == pytest.approx(0.265, abs=0.002)
        assert rmin.outputs["X_ratio"] == pytest.approx(t["C"][1], abs=0.01)
        assert rmin.outputs["A_ratio"] == pytest.approx(t["C"][2], abs=0.01)
        assert rfull.x["zeta"] == pytest.approx(t[cfull][0], abs=0.01)
        assert rfull.outputs["x_peak"] == pytest.approx(0.2, abs=1e-9)
        assert rfull.outputs["A_ratio"] == pytest.approx(t[cfull][2], abs=0.015)
        assert rfull.outputs["c"] == pytest.approx(T["c_full_stroke"][cfull], rel=0.01)
    assert abs(od.solve(pea, x0={"zeta": 0.3}, params={"k": 295876.0}).x["zeta"] - t["E"][0]) > 0.02


def test_passive_ea_kkt_sensitivity_matches_finite_difference():
    pea = sdof.build_passive_ea()
    res = od.sweep(pea, {"L": [0.8, 0.8 + 1e-4]})
    fd = np.diff(res.column("zeta"))[0] / 1e-4
    assert res.column("dzeta/dL")[0] == pytest.approx(fd, rel=1e-2)
    assert abs(od.sweep(pea, {"L": [1.0]}).column("dzeta/dv0")[0]) < 1e-9   # ratio curves scale with v̄0 at L = 1


def test_statistical_linearisation_differs_as_documented():
    lin = sdof.build_stiffness_linearisation()
    implied = {}
    for gear in ("baseline", "optimum"):
        kc, kq, kl = sdof.GEARS[gear]
        r = od.solve_root(lin, params={"kl": kl})
        assert r.success
        # self-consistency: R = v0/ω_eq at L = 1 and ke = 3/4 φ kl R² with φ = 2.94
        assert r.x["R"] == pytest.approx(4.5 / math.sqrt((kl + r.x["ke"]) / 2243.0), rel=1e-10)
        assert r.x["ke"] == pytest.approx(0.75 * 2.94 * kl * r.x["R"] ** 2, rel=1e-10)
        assert r.x["ke"] > 1.1 * T["ke"][gear]          # the thesis value needs a smaller amplitude
        # the sink rate at which the printed k_e is the self-consistent one
        ke = T["ke"][gear]
        v = math.sqrt(ke * (kl + ke) / (0.75 * 2.94 * kl * 2243.0))
        assert od.solve_root(lin, params={"kl": kl, "v0": v}).x["ke"] == pytest.approx(ke, rel=1e-9)
        implied[gear] = v
    # with phi = 2.94 both printed k_e belong to one sink rate (finding b of the report)
    assert implied["baseline"] == pytest.approx(4.171, abs=1e-3) and implied["optimum"] == pytest.approx(4.165, abs=1e-3)
    d = sdof.damping_linearisation()
    assert d["ce_energy"] == pytest.approx(8 * 216.5 * 5.0 / (3 * math.pi), rel=1e-6)   # Simpson = closed form
    assert d["ce_rms"] == pytest.approx(math.sqrt(8 / math.pi) * 216.5 * 5 / math.sqrt(12), rel=1e-12)
    assert d["ce_rms"] > 1.5 * T["ce"]["rms"] and d["ce_energy"] > 2 * T["ce"]["energy"]


def test_nonlinear_gear_study(optima):
    bc, br = optima["G"].x["Bi_c"], optima["G"].x["Bi_r"]
    rr = od.solve_root(sdof.build_nonlinear_response(), params={"Bi_c": bc, "Bi_r": br})
    assert rr.success, rr.message
    assert rr.outputs["x_c"] < -0.21           # the linearised optimum overshoots the stroke
    assert rr.outputs["x_end"] < -0.05         # and does not return
    nb = od.solve_root(sdof.build_bingham_nonlinear(), guess={"Bi_c": bc, "T_c": 0.1, "Bi_r": br, "T_r": 0.25})
    assert nb.success, nb.message
    assert nb.x["Bi_c"] > bc                   # the softer non-linear gear needs more yield force
    # the roots are the *first* rests: check against a gridded simulation
    params = {**sdof.build_bingham_nonlinear().defaults()}
    T_c, x_c = sdof.first_rest(params, nb.x["Bi_c"], 0.0, -4.5, +1.0)
    assert T_c == pytest.approx(nb.x["T_c"], abs=0.01) and x_c == pytest.approx(-0.2, abs=2e-3)
    T_r, x_r = sdof.first_rest(params, nb.x["Bi_r"], -0.2, 0.0, -1.0)
    assert T_r == pytest.approx(nb.x["T_r"], abs=0.01) and x_r == pytest.approx(0.0, abs=2e-3)


def test_undamped_and_passive_responses_match_cvodes():
    base = sdof.build_bingham().defaults()
    # passive EA (Bi = 0) with the full-stroke ζ: its first rest is the root t_p
    r = od.solve_root(sdof.build_passive_ea_stroke())
    wn = math.sqrt(base["k"] / base["m"])
    c = 2 * r.x["zeta"] * base["m"] * wn
    assert sdof.integrate_check({**base, "c": c}, 0.0, 0.0, r.x["t_p"], n=50) < 1e-7
    # undamped gear (c = 0): the closed form of Eqs. (5.7)-(5.12) and its first rest at t = π/2 (L = 1)
    assert sdof.integrate_check({**base, "c": 0.0}, 0.0, 0.0, math.pi / 2, n=50) < 1e-7
    import casadi as ca
    nd = sdof.nondimensional(base["k"], base["m"], 0.0, base["v0"], base["S"], 0.7)
    t = 0.9
    x_u, v_u, a_u = sdof.undamped(t, nd)
    x_f, v_f, a_f, _ = sdof.free_response(t, 0.0, 1.0, 0.0, -nd["vbar"], -nd["dst"] * 0.3)
    assert float(ca.evalf(x_u - x_f)) == pytest.approx(0, abs=1e-14)
    assert float(ca.evalf(a_u - a_f)) == pytest.approx(0, abs=1e-14)


def test_command_line_root_and_sweep(tmp_path, capsys):
    import json

    from optdesign.cli import main
    assert main(["root", "bingham", "--param", "k=295876", "--out", str(tmp_path / "root")]) == 0
    best = json.loads((tmp_path / "root" / "summary.json").read_text())["best"]
    assert round(best["x"]["Bi_c"], 4) == T["table_5_3"]["H"][0]
    assert best["sensitivities"]["Bi_c"]["L"] < 0
    assert main(["sweep", "bingham", "--grid", "v0=3.5:4.5:3", "--grid", "L=0.5:1:6",
                 "--out", str(tmp_path / "sweep")]) == 0
    summary = json.loads((tmp_path / "sweep" / "summary.json").read_text())
    assert summary["points"] == 18 and summary["succeeded"] == 18
    header = (tmp_path / "sweep" / "sweep.csv").read_text().splitlines()[0].split(",")
    assert {"v0", "L", "Bi_c", "t_c", "Bi_r", "A_peak", "dBi_c/dL", "success"} <= set(header)
    assert (tmp_path / "sweep" / "sweep_Bi_c.png").exists() and (tmp_path / "sweep" / "sweep_outputs.png").exists()
