"""The Chapter 5 reproduction: Tables 5.2-5.4, Figs. 5.4/5.5 and 5.8-5.12, Eqs. (5.70)/(5.80)/(5.86), the
integrator checks of the closed forms and the non-linear gear study."""
from __future__ import annotations

import math
from pathlib import Path

import casadi as ca
import numpy as np

import optdesign as od

from .builders import (build_bingham, build_bingham_nonlinear, build_nonlinear_response, build_passive_ea,
                       build_passive_ea_stroke, build_response, build_stiffness_linearisation)
from .model import (DAMPER_QUADRATIC, DESIGNS, GEARS, GRAVITY, PHI, PRINTED, TABLE_5_1, THESIS, analytic_history,
                    damping_linearisation)

#: the passive-EA designs of Table 5.2 per gear: (gear, k, minimum-acceleration design, full-stroke design)
PASSIVE_DESIGNS = (("baseline", TABLE_5_1["k_baseline"], "C", "D"), ("optimum", TABLE_5_1["k_optimum"], "E", "F"))
BINGHAM_FACTORS = (0.5, 1.0, 1.25)   # Table 5.4 and Sec. 5.7.4: multiples of the optimum Bingham numbers
FIG_5_8_V0 = [3.0, 3.5, 4.0, 4.5]    # m/s, the sink rates of Figs. 5.8/5.9
#: the lift factors of Fig. 5.8's axis ticks; the trend lines are read as fits through Bi° there (the markers
#: are not legible in the text; on L = 0.5, 0.6, ..., 1 the 3.5 m/s slope would come out -0.6855)
FIG_5_8_L = (0.5, 0.75, 1.0)


# -- checks and studies --------------------------------------------------------------------------
def integrate_check(params: dict, Bi_c: float, Bi_r: float, t_c: float, n: int = 200) -> float:
    """Max |x̄_analytic - x̄_integrated| over both strokes, integrating the non-dimensional ODE
    (Eq. 5.24 in t̄) stroke by stroke with CVODES."""
    x, v, q = ca.MX.sym("x"), ca.MX.sym("v"), ca.MX.sym("q", 2)  # q = zeta, forcing x̄_eq
    ode = ca.vertcat(v, q[1] - 2 * q[0] * v - x)
    k, m, c, v0, S, L = (params[n_] for n_ in ("k", "m", "c", "v0", "S", "L"))
    wn = math.sqrt(k / m)
    zeta = c / (2 * m * wn)
    vbar, dst = v0 / (wn * S), m * GRAVITY / (k * S)
    wd = math.sqrt(1 - zeta**2)
    tg_c = np.linspace(0, t_c, n + 1)[1:]
    Fc = ca.integrator("comp", "cvodes", {"x": ca.vertcat(x, v), "p": q, "ode": ode}, 0.0, list(tg_c),
                       {"abstol": 1e-12, "reltol": 1e-12})
    sc = np.asarray(Fc(x0=[0, -vbar], p=[zeta, 2 * zeta * Bi_c * vbar - dst * (1 - L)])["xf"], float)
    tg_r = np.linspace(0, math.pi / wd, n + 1)[1:]
    Fr = ca.integrator("reb", "cvodes", {"x": ca.vertcat(x, v), "p": q, "ode": ode}, 0.0, list(tg_r),
                       {"abstol": 1e-12, "reltol": 1e-12})
    sr = np.asarray(Fr(x0=[sc[0, -1], 0.0], p=[zeta, -2 * zeta * Bi_r * vbar - dst * (1 - L)])["xf"], float)
    xa_c = analytic_history(params, Bi_c, Bi_r, t_c, tg_c)[0]
    xa_r = analytic_history(params, Bi_c, Bi_r, t_c, t_c + tg_r)[0]
    # the analytic rebound starts from the analytic x̄(t_c), the integrated one from the integrated
    return float(max(np.max(np.abs(xa_c - sc[0])), np.max(np.abs(xa_r - sr[0]))))



def bio_lines(res, v0_values, at=None, decimals: int | None = None) -> dict:
    """Linear fits Bi = a L + b per sink rate from a sweep (the Fig. 5.8/5.9 lines).

    ``at``: fit only the sweep's points at these L; ``decimals``: round each Bi° first (the thesis's
    trend lines go through Bi° as Table 5.3 prints it, to 4 decimals).
    """
    out = {}
    v0c, Lc = res.column("v0"), res.column("L")

    def y(name, m_):
        col = res.column(name)[m_]
        return col if decimals is None else np.round(col, decimals)
    for v in v0_values:
        m_ = np.isclose(v0c, v) & res.point_success
        if at is not None:
            m_ &= np.isclose(Lc[:, None], np.asarray(at)[None, :]).any(axis=1)
        out[float(v)] = {"Bi_c": tuple(np.polyfit(Lc[m_], y("Bi_c", m_), 1)),
                         "Bi_r": tuple(np.polyfit(Lc[m_], y("Bi_r", m_), 1)),
                         "dBi_c/dL": float(np.mean(res.column("dBi_c/dL")[m_]))}
    return out



def _nonlinear_study(G) -> dict:
    """The non-linear gear (Eq. 2.18) with quadratic dampers (Eq. 4.42): the linearised optimum ``G`` on it,
    and the Bingham numbers optimal for it."""
    bc, br = G.x["Bi_c"], G.x["Bi_r"]
    rr = od.solve_root(build_nonlinear_response(), params={"Bi_c": bc, "Bi_r": br})
    nlb = od.solve_root(build_bingham_nonlinear(), guess={"Bi_c": bc, "T_c": 0.1, "Bi_r": br, "T_r": 0.25})
    return {"bc": bc, "br": br, "linearised": rr, "optimum": nlb}


# -- the chapter ---------------------------------------------------------------------------------
@od.reproduction("Chapter 5 - SDOF landing model and optimum Bingham numbers", order=5)
def reproduce(out_dir: Path, quick: bool = False) -> dict:
    """Tables 5.2, 5.3, 5.4, Figs. 5.4/5.5, 5.8/5.9, Eqs. (5.70)/(5.80)/(5.86), integrator checks,
    and the non-linear gear study."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    bingham = build_bingham()
    base = dict(bingham.defaults())
    # Table 5.3, and a self-check of the closed form against CVODES (not a thesis number: in the summary)
    sol = {d: od.solve_root(bingham, params=over) for d, over in DESIGNS.items()}
    cvodes = {d: integrate_check({**base, **over}, sol[d].x["Bi_c"], sol[d].x["Bi_r"], sol[d].x["t_c"])
              for d, over in DESIGNS.items()}
    # Figs. 5.8/5.9: one sweep per design; the slopes also checked against the implicit sensitivities
    Ls = np.linspace(0.5, 1.0, 11)
    sweeps = {d: od.sweep(bingham, {"v0": FIG_5_8_V0, "L": Ls}, params=over) for d, over in DESIGNS.items()}
    lines = {d: bio_lines(sw, FIG_5_8_V0) for d, sw in sweeps.items()}
    fit58 = lines["G"]
    # the printed lines: Bi° at 4 decimals (Table 5.3) at the L of Fig. 5.8's axis ticks, then a trend line
    printed58 = bio_lines(sweeps["G"], FIG_5_8_V0, at=FIG_5_8_L, decimals=4)
    # Table 5.4 and the 1.25x case
    resp = build_response()
    t54 = {d: {f: od.solve_root(resp, params={**DESIGNS[d], "Bi_c": f * sol[d].x["Bi_c"],
                                              "Bi_r": f * sol[d].x["Bi_r"]}) for f in BINGHAM_FACTORS}
           for d in DESIGNS}
    # Table 5.2: passive EA, minimum acceleration (optimisation) and full stroke (root), per gear
    pea, pes = build_passive_ea(), build_passive_ea_stroke()
    passive = {gear: {cmin: od.solve(pea, x0={"zeta": 0.3}, params={"k": k}),
                      cfull: od.solve_root(pes, params={"k": k})} for gear, k, cmin, cfull in PASSIVE_DESIGNS}
    # Statistical linearisation (Eqs. 5.70, 5.80, 5.86); finding (b): the sink rate each printed k_e implies
    lin = build_stiffness_linearisation()
    ke = {gear: od.solve_root(lin, params={"kl": GEARS[gear][2]}) for gear in GEARS}
    ke_kc = {gear: od.solve_root(lin, params={"kl": GEARS[gear][2], "phi": GEARS[gear][0] / GEARS[gear][2]})
             for gear in GEARS}           # the reading used before: phi k = kc, the cubic coefficient
    m = TABLE_5_1["m"]

    def v0_for(ke_, kl, phi):             # Eqs. (5.68)/(5.70) at L = 1 solved for the sink rate
        return math.sqrt(ke_ * (kl + ke_) / (0.75 * phi * kl * m))

    implied = {gear: {"phi": v0_for(float(PRINTED["ke"][gear]), GEARS[gear][2], PHI),
                      "kc": v0_for(float(PRINTED["ke"][gear]), GEARS[gear][2], GEARS[gear][0] / GEARS[gear][2])}
               for gear in GEARS}
    dl = damping_linearisation()
    # Sec. 5.7.4: the text's Bi_c = 1.4186 for H is the c_e,all = 8884 N s/m of Eq. (5.80)
    h_8884 = od.solve_root(bingham, params={**DESIGNS["H"], "c": float(PRINTED["ce_all"]["rms"])})
    # Table 5.2 design E at the thesis's own zeta = 0.29
    cpe = od.compile(pea)
    e029 = cpe.evaluate({"zeta": float(PRINTED["table_5_2"]["E"][0])}, params={"k": TABLE_5_1["k_optimum"]})["outputs"]
    # Beyond the thesis: non-linear gear + quadratic dampers (integrator failures are reported, not fatal)
    try:
        nl, nl_error = _nonlinear_study(sol["G"]), None
    except (RuntimeError, od.InputError) as exc:
        nl, nl_error = None, exc
    for d, fig_name in (("G", "fig_5_8"), ("H", "fig_5_9")):
        sweeps[d].to_csv(out_dir / f"{fig_name}_sweep_{d}.csv")
    figures = [_bio_figure(d, sweeps[d], Ls, out_dir / f"{fig_name}_bio_L_{d}.png")
               for d, fig_name in (("G", "fig_5_8"), ("H", "fig_5_9"))]
    figures += [_histories_figure(base, sol["G"], t54["G"], out_dir / "fig_5_10_12_histories_G.png"),
                _passive_figure(pea, out_dir / "fig_5_4_5_passive_ea.png")]

    P = PRINTED
    t53, t52, t54p, s574 = P["table_5_3"], P["table_5_2"], P["table_5_4"], P["sec_5_7_4"]
    S_cm = 100 * TABLE_5_1["S"]
    to_g = {d: DESIGNS[d]["k"] / m * TABLE_5_1["S"] / GRAVITY for d in DESIGNS}   # x̄'' -> g: ωn² S / g
    zeta = {name: r.x["zeta"] for gear in passive.values() for name, r in gear.items()}
    Xmax = {gear: TABLE_5_1["v0"] / math.sqrt(k / m) for gear, k, _, _ in PASSIVE_DESIGNS}   # undamped peak, m

    def table_5_4(d):   # one design: three rows per multiple of Bi°
        return [r for j, f in enumerate((0.5, 1.0)) for r in (
            od.row("Table 5.4", f"{d}: peak x̄ at {f}Bi°", t54p[d]["x_c"][j], t54[d][f].outputs["x_c"],
                   **({"kind": "consistency", "basis": "full stroke x̄(t_c) = -1 is an equation of the optimum (5.36)"}
                      if f == 1.0 else {})),
            od.row("Table 5.4", f"{d}: x̄ at end of rebound, {f}Bi°", t54p[d]["x_end"][j], t54[d][f].outputs["x_end"],
                   **({"kind": "consistency", "basis": "the return to x̄ = 0 is an equation of the optimum (5.45)",
                       "tolerance": 0.0005, "why": "printed as 0: half a unit in the third decimal of its 0.406 "
                       "neighbour"} if f == 1.0 else {})),
            od.row("Table 5.4", f"{d}: peak x̄'' in compression, {f}Bi°", t54p[d]["A"][j], t54[d][f].outputs["A_peak"],
                   if_not_ok="the peak of the closed form on [0, t_c]; the thesis reads it off Fig. 5.12"))]

    def table_5_2(gear, cmin, cfull):   # one gear: four rows per passive design, its c and the undamped peak
        rows = []
        for name, r52 in ((cmin, passive[gear][cmin]), (cfull, passive[gear][cfull])):
            rows += [
                od.row("Table 5.2", f"ζ design {name}", t52[name][0], r52.x["zeta"],
                       if_not_ok="the non-dimensional curves are identical for both gears at L = 1 (the thesis says "
                                 "so itself), so the minimum-acceleration ζ is design C's; the thesis's 0.290 is "
                                 "inconsistent with its 0.260" if name == "E" else
                                 "the text prints 0.26: the minimum is flat, A/Amax changes by < 1e-4 over 0.26-0.27"
                                 if name == "C" else "the root of peak stroke = S"),
                od.row("Table 5.2", f"X/Xmax design {name}", t52[name][1], r52.outputs["X_ratio"],
                       if_not_ok="follows from ζ (see the ζ row)"),
                od.row("Table 5.2", f"A/Amax design {name}", t52[name][2], r52.outputs["A_ratio"],
                       if_not_ok="follows from ζ (see the ζ row)"),
                od.row("Sec. 5.7.1", f"peak acceleration design {name}", P["accel_g"][name],
                       r52.outputs["accel_peak_g"], unit="g", if_not_ok="follows from ζ")]
        c_full = passive[gear][cfull].outputs["c"]
        implied_zeta = float(P["c_full_stroke"][cfull]) / (2 * math.sqrt(m * dict(
            (g_, k_) for g_, k_, _, _ in PASSIVE_DESIGNS)[gear]))
        return rows + [
            od.row("Sec. 5.7.2", f"full-stroke damping coefficient design {cfull}", P["c_full_stroke"][cfull], c_full,
                   unit="N s/m", if_not_ok=f"the printed value is c = 2 ζ √(k m) at ζ = {implied_zeta:.4f}, ours "
                                           f"{zeta[cfull]:.4f} (Table 5.2 prints {t52[cfull][0]})"),
            od.row("Sec. 5.7.1", f"undamped peak acceleration ({gear} gear)", P["accel_undamped"]["A" if gear ==
                   "baseline" else "B"], passive[gear][cmin].outputs["accel_undamped"], unit="m/s^2",
                   note="v0 ωn with the Table 5.1 k and m",
                   if_not_ok="59.23 needs ωn = 13.162 rad/s; Table 5.1's k and m give 13.171")]

    pct = {key: 100 * (zeta[a] / zeta[b] - 1) for key in P["zeta_increase"] for a, b in [key]}
    red_C = 100 * (1 - passive["baseline"]["C"].outputs["A_ratio"])
    vbar = {gear: TABLE_5_1["v0"] / (math.sqrt(k / m) * TABLE_5_1["S"]) for gear, k, _, _ in PASSIVE_DESIGNS}
    cross = 100 * (1 - passive["baseline"]["C"].outputs["A_ratio"] * vbar["baseline"] / vbar["optimum"])
    g05, g125 = t54["G"][0.5].outputs, t54["G"][1.25].outputs
    fig_reading = "the closed form; the thesis reads its values off Figs. 5.10-5.12"
    zg, vg = sol["G"].outputs["zeta"], sol["G"].outputs["vbar0"]
    a_stop = -2 * zg * 1.25 * sol["G"].x["Bi_r"] * vg - g125["x_end"]   # x̄'' = x̄_eq - x̄ at rest, L = 1 (5.39)
    rows = [
        *(od.row("Table 5.3", f"{name} optimum, design {d}", t53[d][j], sol[d].x[name],
                 note="" if sol[d].success else sol[d].message)
          for d in DESIGNS for j, name in enumerate(("Bi_c", "Bi_r"))),
        *(od.row("Fig. 5.8", f"{what} of Bi_c(L) at v0 = {v}", printed, printed58[v]["Bi_c"][j],
                 note=f"trend line through our Bi_c° rounded to 4 decimals, as Table 5.3 prints it, at L = "
                      f"{', '.join(f'{x:g}' for x in FIG_5_8_L)} (Fig. 5.8's ticks); unrounded, Bi_c°(L) is "
                      f"exactly linear in our model with {what} {fit58[v]['Bi_c'][j]:.6f}",
                 if_not_ok="the rounded points do not give the printed line")
          for v, (a, b) in P["fig_5_8"].items() for j, (what, printed) in enumerate((("slope", a), ("intercept", b)))),
        *(od.row("Sec. 5.7.4", f"analytic x̄(t) against CVODES, design {d}: largest difference", None, err, 1e-8,
                 reference=0.0, kind="self-check", basis="the closed forms (5.29)-(5.44) against the integrated ODE "
                 "(5.24), both strokes", why="integrator tolerance 1e-12", if_not_ok="closed form and ODE disagree")
          for d, err in cvodes.items()),
        *table_5_4("G"),
        *table_5_4("H"),
        # Sec. 5.7.4, design G at 0.5 and 1.25 x its optimum Bingham numbers
        od.row("Sec. 5.7.4", "G: stroke beyond S at 0.5Bi°", s574["overshoot_pct"], 100 * (-g05["x_c"] - 1), unit="%", if_not_ok=fig_reading),
        od.row("Sec. 5.7.4", "G: stroke beyond S at 0.5Bi°", s574["overshoot_cm"], S_cm * (-g05["x_c"] - 1), unit="cm",
               **od.widen(s574["overshoot_cm"], "the text computes it from the 17 % it prints beside it (Table 5.4's "
                          "-1.17) times S = 20 cm (Table 5.1): that rounding, half a unit in the second decimal of "
                          "x̄, times S", by=0.005 * S_cm),
               if_not_ok="3.4 cm is 0.17 x 20 cm from Table 5.4's -1.17; ours -1.165 gives 3.3"),
        od.row("Sec. 5.7.4", "G: x̄ after the rebound at 0.5Bi°", s574["x_end_05"], g05["x_end"], if_not_ok=fig_reading),
        od.row("Sec. 5.7.4", "G: x̄ after the rebound at 0.5Bi°", s574["x_end_05_cm"], S_cm * g05["x_end"], unit="cm",
               **od.widen(s574["x_end_05_cm"], "the text computes it from the 0.41 it prints beside it times S = 20 cm "
                          "(Sec. 5.7.4, Table 5.1): that rounding, half a unit in the second decimal of x̄, times S",
                          by=0.005 * S_cm),
               if_not_ok="8.2 cm is the rounded 0.41 times 20 cm; Table 5.4's 0.406 gives 8.12"),
        od.row("Sec. 5.7.4", "G: peak acceleration at 0.5Bi°", s574["A_05_g"], g05["A_peak"] * to_g["G"], unit="g", if_not_ok=fig_reading),
        od.row("Sec. 5.7.4", "G: stroke short of S at 1.25Bi°", s574["short_pct"], 100 * (1 + g125["x_c"]), unit="%", if_not_ok=fig_reading),
        od.row("Sec. 5.7.4", "G: x̄ below equilibrium after the rebound at 1.25Bi°", s574["x_end_125"], -g125["x_end"],
               if_not_ok="ours rounds to 0.196"),
        od.row("Sec. 5.7.4", "G: x̄ below equilibrium after the rebound at 1.25Bi°", s574["x_end_125_cm"],
               -S_cm * g125["x_end"], unit="cm", if_not_ok=fig_reading),
        od.row("Sec. 5.7.4", "G: peak x̄'' in compression at 1.25Bi°", s574["A_125"], g125["A_peak"], if_not_ok=fig_reading),
        od.row("Sec. 5.7.4", "G: peak acceleration at 1.25Bi°", s574["A_125_g"], g125["A_peak"] * to_g["G"], unit="g", if_not_ok=fig_reading),
        od.row("Sec. 5.7.4", "G: acceleration as the rebound stops at 1.25Bi° (\"nearly 1 g\")", s574["A_end_125_g"],
               abs(a_stop) * to_g["G"], unit="g",
               note="x̄'' of the rebound's closed form (5.41) at t_c + π/ω̄d, before the Bingham damper holds",
               if_not_ok=fig_reading),
        od.row("Sec. 5.7.4", "H: Bi_c° in the text (Table 5.3 prints 1.3533)", s574["H_Bi_c"], sol["H"].x["Bi_c"],
               if_not_ok="see the next row: the text's value is the c_e,all = 8884 N s/m of Eq. (5.80)"),
        od.row("Sec. 5.7.4", "H: Bi_c° with c_e,all = 8884 N s/m", s574["H_Bi_c"], h_8884.x["Bi_c"], kind="consistency",
               basis="Table 5.3's model with the thesis's other damping value, 4 (1918 + 303) N s/m (Sec. 5.6)"),
        *(r for gear, _, cmin, cfull in PASSIVE_DESIGNS for r in table_5_2(gear, cmin, cfull)),
        od.row("Table 5.2", "X/Xmax of design E at the thesis's ζ = 0.290", t52["E"][1], e029["X_ratio"],
               kind="consistency", basis="the passive-EA response at Table 5.2's own ζ for design E",
               if_not_ok=f"{e029['X_ratio']:.4f} rounds to the text's 0.68 (Sec. 5.7.1), not to the table's 0.680"),
        od.row("Sec. 5.7.1", "end-stop stroke of design E at the thesis's ζ = 0.290", P["end_stop"]["E"][1],
               100 * e029["x_peak"], unit="cm", kind="consistency",
               basis="the passive-EA response at Table 5.2's own ζ for design E"),
        od.row("Table 5.2", "A/Amax of design E at the thesis's ζ = 0.290", t52["E"][2], e029["A_ratio"],
               kind="consistency", basis="the passive-EA response at Table 5.2's own ζ for design E",
               if_not_ok="at 0.290 the acceleration is past its minimum"),
        *(r for name, gear in (("C", "baseline"), ("E", "optimum")) for r in (
            od.row("Sec. 5.7.1", f"end-stop stroke X/Xmax of design {name}", P["end_stop"][name][0],
                   passive[gear][name].outputs["X_ratio"],
                   if_not_ok=f"Table 5.2 prints {t52[name][1]} for the same quantity"),
            od.row("Sec. 5.7.1", f"end-stop stroke of design {name}", P["end_stop"][name][1],
                   100 * passive[gear][name].outputs["x_peak"], unit="cm",
                   note=f"X/Xmax times the undamped peak v0/ωn = {100 * Xmax[gear]:.2f} cm",
                   if_not_ok="follows from ζ" if name == "E" else "0.700 x 34.17 cm = 23.9 cm"))),
        *(od.row("Sec. 5.7.1", f"ζ of design {a} over design {b}", P["zeta_increase"][(a, b)], pct[(a, b)], unit="%",
                 if_not_ok=f"the thesis's {P['zeta_increase'][(a, b)]} % is {t52[a][0]}/{t52[b][0]} - 1 of Table 5.2; "
                           "ours follow from our ζ rows") for (a, b) in P["zeta_increase"]),
        od.row("Sec. 5.7.2", "peak non-dimensional acceleration of C and E below A and B (Fig. 5.7)",
               P["accel_reduction"], red_C, unit="%",
               if_not_ok=f"1 - A/Amax for either pair; C against B (the other gear's undamped design) gives "
                         f"{cross:.1f} %"),
        *(od.row("Table 5.1", f"k_e,all {gear} gear", P["k_all"][gear], GEARS[gear][2] + float(P["ke"][gear]),
                 unit="N/m", kind="consistency", basis=f"Eq. (5.71): kl + k_e with the printed k_e {P['ke'][gear]}")
          for gear in GEARS),
        *(od.row("Sec. 5.6 / Eq. 5.70", f"k_e {gear} gear", P["ke"][gear], ke[gear].x["ke"], unit="N/m",
                 note=f"φ = 2.94, self-consistent R = {ke[gear].x['R']:.4f} m at 4.5 m/s",
                 if_not_ok=f"the printed k_e follows at v0 = {implied[gear]['phi']:.3f} m/s (finding b)")
          for gear in GEARS),
        od.row("Sec. 5.6 / Eq. 5.70", "sink rate implied by the printed k_e: optimum gear minus baseline", None,
               implied["optimum"]["phi"] - implied["baseline"]["phi"], 0.01, reference=0.0, kind="consistency",
               basis="Eqs. (5.68)/(5.70) at L = 1 solved for v0 at each printed k_e with φ = 2.94",
               why="both gears at one sink rate to 0.01 m/s, the reading test of finding (b)",
               note=f"{implied['baseline']['phi']:.3f} and {implied['optimum']['phi']:.3f} m/s; with φ k = kc "
                    f"{implied['baseline']['kc']:.3f} and {implied['optimum']['kc']:.3f} m/s"),
        od.row("Sec. 5.6 / Eq. 5.80", "c_e per MREA (statistical)", P["ce"]["rms"], dl["ce_rms"], unit="N s/m",
               note=f"σ_V not stated; ours uses σ of U(0, 5 m/s) = {dl['sigma']:.3f} m/s, the thesis value needs "
                    f"σ = {dl['sigma_for_thesis']:.3f} m/s"),
        od.row("Sec. 5.6 / Eq. 5.86", "c_e per MREA (energy)", P["ce"]["energy"], dl["ce_energy"], unit="N s/m",
               note=f"amplitude not stated; ours uses 5 m/s, the thesis value needs {dl['amplitude_for_thesis']:.2f} "
                    "m/s; Table 5.1's c_e,all = 9172 is used as given"),
        *(od.row("Sec. 5.6", f"c_e,all of four MREAs ({label})", P["ce_all"][key],
                 4 * (round(DAMPER_QUADRATIC[1]) + float(P["ce"][key])), unit="N s/m", kind="consistency",
                 basis=f"Eq. (5.74): 4 (c + c_e) with c = 1918 N s/m (5.73) and the printed c_e = {P['ce'][key]}")
          for key, label in (("rms", "Eq. 5.80"), ("energy", "Eq. 5.86"))),
        od.row("Sec. 5.6", "gap between the two c_e", P["ce_gap"],
               100 * (1 - float(P["ce"]["rms"]) / float(P["ce"]["energy"])), unit="%", kind="consistency",
               basis="1 - 303/375, the thesis's own numbers (the c_e,all differ by 3.1 %)"),
    ]

    checks = {f"analytic vs CVODES max |x̄ error|, design {d}": err for d, err in cvodes.items()}
    for d, fig_name in (("G", "fig_5_8"), ("H", "fig_5_9")):   # implicit sensitivity minus the chart's fitted slope
        checks.update({f"{fig_name}: dBi_c/dL implicit - fitted slope, {d} v0={v}":
                       lines[d][v]["dBi_c/dL"] - lines[d][v]["Bi_c"][0] for v in FIG_5_8_V0})
    summary = {
        **{f"design_{d}": r.to_dict()["best"] for d, r in sol.items()}, "checks": checks,
        "fig_5_8_lines": {str(k): v for k, v in lines["G"].items()},
        "fig_5_9_lines": {str(k): v for k, v in lines["H"].items()},
        **{f"table_5_4_{d}": {str(f): r.outputs for f, r in cases.items()} for d, cases in t54.items()},
        **{f"table_5_2_{name}": passive[gear][name].to_dict() if name == cmin else passive[gear][name].to_dict()["best"]
           for gear, _, cmin, cfull in PASSIVE_DESIGNS for name in (cmin, cfull)},
        **{f"ke_{gear}": {**r.x, **r.outputs, "v0_implied_by_thesis": implied[gear],
                          "phi_k_is_kc": ke_kc[gear].x} for gear, r in ke.items()},
        "ce": dl, "H_with_ce_all_8884": h_8884.x, "design_E_at_zeta_0.29": e029,
    }
    if nl is not None:
        summary["nonlinear"] = {"linearised_optimum_on_nonlinear": nl["linearised"].to_dict()["best"],
                                "nonlinear_optimum": nl["optimum"].to_dict()["best"]}
        rr, nlb = nl["linearised"], nl["optimum"]
        nl_text = (f"Non-linear gear (Eq. 2.18) with four quadratic dampers (Eq. 4.42): the linearised optimum "
                   f"(Bi_c {nl['bc']:.4f}, Bi_r {nl['br']:.4f}) strokes {-1e3 * rr.outputs['x_c']:.1f} mm (S = 200 mm) "
                   f"and ends the rebound at {1e3 * rr.outputs['x_end']:+.1f} mm; the Bingham numbers optimal for the "
                   f"non-linear model are Bi_c {nlb.x['Bi_c']:.4f}, Bi_r {nlb.x['Bi_r']:.4f} "
                   f"({'root found' if nlb.success else nlb.message}).")
    else:
        nl_text = f"Non-linear study failed: {nl_error}"
    text = ("Optimum Bingham numbers are one Newton solve of (rest, full stroke, return); the Bi°-L charts are "
            "one mapped call each, and their slopes are the implicit sensitivities dBi_c/dL. " + nl_text)
    vb, vo = implied["baseline"], implied["optimum"]
    findings = [
        f"(b) Eq. (5.70): with phi = 2.94, which the thesis states for both gears, the printed k_e (70469 and 66499 "
        f"N/m) follow from Eqs. (5.68)/(5.70) at one sink rate, {vb['phi']:.3f} and {vo['phi']:.3f} m/s (the phi k = kc "
        f"reading used before gives {vb['kc']:.3f} and {vo['kc']:.3f}), so the model now uses phi = 2.94: k_e at "
        f"4.5 m/s goes from {ke_kc['baseline'].x['ke']:.0f} to {ke['baseline'].x['ke']:.0f} N/m (baseline) and from "
        f"{ke_kc['optimum'].x['ke']:.0f} to {ke['optimum'].x['ke']:.0f} N/m (optimum); the text does not say why it "
        "evaluated them at about 4.17 m/s rather than 4.5.",
        f"The text's Bi_c = 1.4186 for design H (Sec. 5.7.4) is Table 5.3's model with c_e,all = 8884 N s/m, the "
        f"Eq. (5.80) damping: {h_8884.x['Bi_c']:.4f}; with Table 5.1's 9172 it is {sol['H'].x['Bi_c']:.4f}.",
    ]
    return {"rows": rows, "summary": summary, "figures": [str(f) for f in figures], "text": text,
            "findings": findings}


# -- figures -------------------------------------------------------------------------------------
def _bio_figure(d: str, sw, Ls, path):
    """Figs. 5.8/5.9: optimum Bingham numbers against the rotor lift factor, one line per sink rate."""
    fig, ax = od.plotting.new_figure(1, 2, size=(10, 4))
    sw.plot("Bi_c", x="L", by="v0", ax=ax[0])
    sw.plot("Bi_r", x="L", by="v0", ax=ax[1])
    if d == "G":
        for v, (a, b) in THESIS["fig_5_8"].items():
            ax[0].plot(Ls, a * Ls + b, "k:", lw=1)
        ax[0].set_title("Bi_c°-L (dotted: thesis Fig. 5.8 fits)")
    fig.suptitle(f"Design {d}: optimum Bingham numbers vs rotor lift factor")
    return od.plotting.save_figure(fig, path)


def _histories_figure(base: dict, G, cases: dict, path):
    """Figs. 5.10-5.12: x̄, x̄', x̄'' of design G at 0.5, 1 and 1.25 times its optimum Bingham numbers."""
    bc, br = G.x["Bi_c"], G.x["Bi_r"]
    fig, ax = od.plotting.new_figure(1, 3, size=(13, 3.8))
    for f, rr in cases.items():
        tc = rr.x["t_c"]
        wd = math.sqrt(1 - G.outputs["zeta"] ** 2)
        t = np.linspace(0, tc + math.pi / wd, 400)
        x, v, a = analytic_history({**base, **DESIGNS["G"]}, f * bc, f * br, tc, t)
        for axi, y in zip(ax, (x, v, a)):
            axi.plot(t, y, label=f"{f} Bi°")
    for axi, lab in zip(ax, ("x̄", "x̄'", "x̄''")):
        axi.set_xlabel("t̄")
        axi.set_ylabel(lab)
        axi.grid(True, alpha=0.3)
    ax[0].axhline(-1, color="k", lw=0.8, ls="--")
    ax[0].legend()
    fig.suptitle("Design G, v0 = 4.5 m/s, L = 1 (Figs. 5.10-5.12)")
    return od.plotting.save_figure(fig, path)


def _passive_figure(pea: od.Problem, path):
    """Figs. 5.4/5.5: normalised peaks against ζ for both gears (one mapped evaluation each)."""
    zs = np.linspace(0.02, 0.95, 200)
    fig, ax = od.plotting.new_figure(1, 2, size=(11, 4))
    cpe = od.compile(pea)
    names = cpe.output_names
    for axi, (gear, k) in zip(ax, (("baseline", TABLE_5_1["k_baseline"]), ("optimum", TABLE_5_1["k_optimum"]))):
        ev = cpe.evaluate_batch(zs.reshape(-1, 1), params={"k": k})
        axi.plot(zs, ev["y"][:, names.index("X_ratio")], label="X/Xmax")
        axi2 = axi.twinx()
        axi2.plot(zs, ev["y"][:, names.index("A_ratio")], "C1", label="A/Amax")
        axi.set_xlabel("ζ")
        axi.set_ylabel("normalised displacement")
        axi2.set_ylabel("normalised acceleration", color="C1")
        axi.set_title(f"{gear} gear, L = 1 (Fig. {'5.4' if gear == 'baseline' else '5.5'})")
        axi.grid(True, alpha=0.3)
    return od.plotting.save_figure(fig, path)
