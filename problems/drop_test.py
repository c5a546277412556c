"""Drop test of the conventional skid gear: bilinear energy balance (thesis Chapter 2, Section 2.3).

Root problem ``drop-test``: the unknown is the C.G. deflection ``delta`` [m] at which the bilinear
gear (elastic stiffness Ke up to the yield deflection dy, then Ki) has absorbed the impact energy
of the air-borne helicopter with rotor lift, Eq. (2.1):

    E_b(delta) = 1/2 m v0^2 + m g delta (1 - L)

with E_b = 1/2 Ke delta^2 for delta <= dy (Eq. 2.5) and Eq. (2.14) beyond. The branch is chosen
symbolically (``casadi.if_else``), so one Newton solve handles both; the closed forms Eqs. (2.7) and
(2.15), picked by the threshold velocity of Eq. (2.8), are an output (``delta_closed``) that checks
the root. Eq. (2.7) is printed with a stray factor 2; the energy balance (2.6) it comes from has
delta = (1-L) m g/Ke + sqrt(((1-L) m g/Ke)^2 + m v0^2/Ke), which reproduces Table 2.4 (DIGEST).

Outputs: the effective mass m_e (Eq. 2.4, h = v0^2/(2g)), the impact energy (Eq. 2.1), the
threshold velocity (Eq. 2.8), the branch (0 elastic, 1 plastic) and the load factor n (Eq. 1.2) for
a given peak acceleration ``Ay``. Defaults are the baseline gear (Fig. 2.3, DIGEST Ch. 2).
"""
from __future__ import annotations

import functools
from pathlib import Path

import casadi as ca
import numpy as np

import optdesign as od

BASELINE = {"Ke": 261891.0, "Ki": 63885.0, "dy": 0.100}                     # Fig. 2.3
#: optimum gear, Fig. 3.13: F = 179113 d and F = 47397 d + 13500 intersect at dy = 0.1025 m
OPTIMUM = {"Ke": 179113.0, "Ki": 47397.0, "dy": 13500.0 / (179113.0 - 47397.0)}
DELTA_LIMIT = 0.350  # m, Section 2.6.1

# Thesis tables, the numbers as printed (their digits set the report's tolerances).
TABLE_2_4 = [  # v0, m, L, analytical delta mm, ABAQUS-1 mm
    (3.0, 1000, 0.67, "229.70", "206.59"), (3.0, 1500, 0.67, "311.08", "283.41"), (3.0, 2000, 0.67, "388.28", "369.82"),
    (3.0, 1000, 1.0, "207.68", "187.39"), (3.0, 1500, 1.0, "271.76", "244.81"), (3.0, 2000, 1.0, "329.44", "302.62"),
    (4.0, 1000, 0.67, "331.21", "316.30"), (4.0, 1500, 0.67, "445.33", "447.06"), (4.0, 2000, 0.67, "549.96", "478.28"),
    (4.0, 1000, 1.0, "304.48", "287.59"), (4.0, 1500, 1.0, "399.10", "396.59"), (4.0, 2000, 1.0, "482.50", "465.31"),
]
TABLE_2_5 = [  # v0, m, L, ABAQUS-2 delta mm, m_e kg
    (3.0, 1000, 0.67, "210.0", "789.6"), (3.0, 1500, 0.67, "289.34", "1111.3"), (3.0, 2000, 0.67, "375.20", "1397.1"),
    (3.0, 1000, 1.0, "192.14", "704.8"), (3.0, 1500, 1.0, "253.65", "966.0"), (3.0, 2000, 1.0, "314.29", "1186.8"),
    (4.0, 1000, 0.67, "318.75", "811.7"), (4.0, 1500, 0.67, "446.86", "1144.2"), (4.0, 2000, 0.67, "480.37", "1505.0"),
    (4.0, 1000, 1.0, "291.48", "736.7"), (4.0, 1500, 1.0, "397.47", "1009.2"), (4.0, 2000, 1.0, "467.14", "1271.6"),
]
#: test: (delta_max mm, L, v0 m/s, m_e kg), Table 2.6
TABLE_2_6 = {"limit load": ("250.0", 0.67, 2.0, "1427.0"), "reserve energy": ("262.0", 1.0, 2.44, "1220.0")}
#: test: (v0 m/s, Ay m/s^2, n g), Table 2.7
TABLE_2_7 = {"limit load": (2.00, 15.85, "2.32"), "reserve energy": (2.44, 20.5, "2.68")}
#: test: (release height mm, touchdown instant s), Section 2.6.2
FREE_FALL = {"limit load": ("203.9", "0.20387"), "reserve energy": ("303.5", "0.24873")}
THRESHOLDS_TEXT = {0.67: "0.91", 1.0: "1.076"}   # m/s, quoted in Section 2.6.1
#: Section 2.6.2, ABAQUS: the peak C.G. deflections of the two certification drops [mm] and their deviation
#: from Table 2.6 [%]; the accelerations from the slope of the springback velocity (Fig. 2.7) [m/s^2] and their
#: errors against the ABAQUS peaks of Table 2.7 [%], the velocity-slope readings (v1, v2, t1, t2) behind them
ABAQUS_PEAKS = {"limit load": ("248.5", "0.6"), "reserve energy": ("257", "1.9")}
VELOCITY_SLOPES = {"limit load": ((0.81, -1.77, 0.456, 0.276), "14.3", "9.8"),
                   "reserve energy": ((0.709, -2.253, 0.450, 0.300), "19.75", "3.7")}
#: Section 2.6.3: the inelastic stiffness "63855 down from 261891 N/m (75.6 % drop)" (Fig. 2.3 prints 63885)
STIFFNESS_DROP = ("63855", "75.6")
#: Section 3.9 / Fig. 3.7: the optimum gear at 2.0 m/s, L = 2/3 "increases only by 5 mm above" 350 mm,
#: "confirmed by ABAQUS and the effective mass is set equal to 1298 kg"
OPTIMUM_LIMIT_LOAD = {"delta_mm": "355", "m_e": "1298"}


def analytic_vs_fe_error() -> float:
    """The thesis's own analytic-vs-ABAQUS-1 difference, largest over Table 2.4 (its error column,
    |analytic - FE| / analytic): the model error of an analytic deflection against the FE charts."""
    return max(abs(float(a) - float(f)) / float(a) for *_, a, f in TABLE_2_4)


# -- the problem ---------------------------------------------------------------------------------
def build() -> od.Problem:
    """The drop-test root problem; every quantity is a declared parameter (change it per solve)."""
    p = od.Problem("drop-test", description="C.G. deflection of a bilinear skid gear in a drop test "
                   "(thesis Eqs. 2.1-2.17)")
    delta = p.variable("delta", lower=0.0, upper=2.0, unit="m", label="C.G. deflection", display_unit="mm",
                       display_factor=1000.0)
    v0_ = p.parameter("v0", 2.44, unit="m/s", label="sink rate")
    m_ = p.parameter("m", 2260.0, unit="kg", label="helicopter mass")
    L_ = p.parameter("L", 1.0, label="rotor lift factor")
    ke = p.parameter("Ke", BASELINE["Ke"], unit="N/m", label="elastic stiffness")
    ki = p.parameter("Ki", BASELINE["Ki"], unit="N/m", label="inelastic stiffness")
    dy_ = p.parameter("dy", BASELINE["dy"], unit="m", label="yield deflection")
    g_ = p.parameter("g", 9.81, unit="m/s2")
    ay = p.parameter("Ay", 0.0, unit="m/s2", label="peak vertical acceleration")

    e_air = 0.5 * m_ * v0_**2 + m_ * g_ * delta * (1 - L_)                          # (2.1)
    e_el = 0.5 * ke * delta**2                                                      # (2.5)
    e_pl = 0.5 * ki * delta**2 + (ke - ki) * dy_ * delta - 0.5 * (ke - ki) * dy_**2  # (2.14)
    plastic = delta > dy_
    # Scaled by the yield energy so that the residual tolerance is relative.
    p.equation((ca.if_else(plastic, e_pl, e_el) - e_air) / (0.5 * ke * dy_**2) == 0, name="energy_balance")

    w = (1 - L_) * m_ * g_
    v_thr = ca.sqrt(ca.fmax(ke / m_ * (dy_**2 - 2 * w * dy_ / ke), 0.0))             # (2.8)
    d_el = w / ke + ca.sqrt((w / ke) ** 2 + m_ * v0_**2 / ke)                        # (2.7), without the stray 2
    kbar = ke / ki
    b = (kbar - 1) * dy_ - w / ki
    d_pl = (1 - kbar) * dy_ + w / ki + ca.sqrt(b**2 + (kbar - 1) * dy_**2 + m_ * v0_**2 / ki)   # (2.15)
    h = v0_**2 / (2 * g_)
    me = m_ * (h + (1 - L_) * delta) / (h + delta)                                  # (2.4)
    p.output("m_e", me, unit="kg")
    p.output("impact_energy", e_air, unit="J")
    p.output("v_threshold", v_thr, unit="m/s")
    p.output("branch", ca.if_else(plastic, 1, 0))
    p.output("delta_closed", ca.if_else(v0_ > v_thr, d_pl, d_el), unit="m")
    p.output("n", me / m_ * (ay + g_) / g_ + L_, unit="g")                          # (1.2)
    p.output("force", ca.if_else(plastic, ke * dy_ + ki * (delta - dy_), ke * delta), unit="N")
    p.metadata["guess"] = {"delta": 0.3}
    return p


@functools.lru_cache(maxsize=1)
def _drop_test() -> od.Problem:
    """The problem, built (and so compiled) once for every chart."""
    return build()


def chart(gear: dict, L: float, m: float = 2260.0, v0=None, path=None, title: str | None = None):
    """Deflection and effective mass versus sink rate (Figs. 2.4/2.5, 3.7/3.8) by ``od.sweep``.

    Returns (SweepResult, figure path or None). The feasible region is delta <= 350 mm.
    """
    new_figure, save_figure = od.plotting.new_figure, od.plotting.save_figure
    v0 = np.linspace(1.0, 5.0, 41) if v0 is None else np.asarray(v0, float)
    sw = od.sweep(_drop_test(), {"v0": v0}, params={"m": m, "L": L, **gear}, sensitivities=False, progress=False)
    if path is not None:
        d, me, vv = sw.column("delta"), sw.column("m_e"), sw.column("v0")
        fig, ax = new_figure()
        ax.plot(vv, -d, "C0-", label="displacement")
        ax.axhline(-DELTA_LIMIT, color="k", ls="--", lw=1, label="max. deflection 350 mm")
        feasible = d <= DELTA_LIMIT
        if feasible.any():
            v_lim = float(vv[feasible].max())
            ax.axvline(v_lim, color="k", ls=":", lw=1)
            ax.axvspan(vv.min(), v_lim, color="C2", alpha=0.08, label=f"feasible (v0 <= {v_lim:.2f} m/s)")
        ax.set_xlabel("sink rate, m/s")
        ax.set_ylabel("displacement, m")
        ax2 = ax.twinx()
        ax2.plot(vv, me, "C3-", label="effective mass")
        ax2.set_ylabel("effective mass, kg")
        lines = ax.get_legend_handles_labels()
        lines2 = ax2.get_legend_handles_labels()
        ax.legend(lines[0] + lines2[0], lines[1] + lines2[1], fontsize=8, loc="lower left")
        ax.grid(True, alpha=0.3)
        ax.set_title(title or f"drop-test parameters, L = {L:g}")
        path = save_figure(fig, path)
    return sw, path


# -- the chapter ---------------------------------------------------------------------------------
@od.reproduction("Chapter 2 - drop test of the conventional skid gear", order=2)
def reproduce(out_dir: Path, quick: bool = False) -> dict:
    """Tables 2.4-2.7, the free fall of Sec. 2.6.2 and the charts of Figs. 2.4/2.5 and 3.7/3.8."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    cp = od.compile(build())
    t24 = _table_2_4(cp, out_dir / "table_2_4.csv")
    t25 = _table_2_5(cp)
    t26 = _table_2_6(cp)
    t27 = _table_2_7(cp)
    thr = {L: {"ours": cp.evaluate({"delta": 0.1}, params={"L": L})["outputs"]["v_threshold"], "text": v_text}
           for L, v_text in THRESHOLDS_TEXT.items()}                                       # Eq. (2.8)
    g = cp.param_defaults[cp.parameter_names.index("g")]
    fall = {test: {"h_mm": 1000 * v0**2 / (2 * g), "t": v0 / g, "thesis": FREE_FALL[test]}
            for test, (_, _, v0, _) in TABLE_2_6.items()}                                  # v0 = sqrt(2 g h)
    charts, figures = _charts(out_dir)
    # Section 3.9: the optimum gear at 2.0 m/s, L = 2/3 overshoots 350 mm by 5 mm with m_e = 1298 kg.
    opt = od.solve_root(cp, params={"v0": 2.0, "L": 0.67, **OPTIMUM}, sensitivities=False)
    opt_thesis_me = cp.evaluate({"delta": float(OPTIMUM_LIMIT_LOAD["delta_mm"]) / 1000},
                                params={"v0": 2.0, "L": 0.67, **OPTIMUM})["outputs"]["m_e"]
    fe_error = analytic_vs_fe_error()
    chart_why = (f"the thesis's own analytic-vs-ABAQUS difference, up to {100 * fe_error:.1f} % (Table 2.4, "
                 "Sec. 2.6.1): its charts are ABAQUS runs with tuned m_e, ours the analytic root")

    def chart_tol(printed):   # a deflection of the analytic model against an ABAQUS one
        return od.widen(printed, chart_why, to=fe_error * abs(float(printed)))

    def me_tol(printed, c):   # the chart's m_e tolerance: the deflection's model error carried through Eq. (2.4)
        return od.widen(printed, f"the {100 * fe_error:.1f} % deflection error of Table 2.4 carried through "
                                 f"Eq. (2.4): |dm_e/d delta| x {100 * fe_error:.1f} % of delta", to=c["chart_m_e_tol"])

    def carried(printed, c, key, what):   # the deflection error carried through F(delta) into A_y or n
        return od.widen(printed, f"the {100 * fe_error:.1f} % deflection error of Table 2.4 carried through "
                                 f"{what}: the largest change over delta (1 +- {fe_error:.3f})", by=c[key])

    rows = [
        *(od.row("Table 2.4", f"delta analytical v0={c['v0']:g} m={c['m']} L={c['L']:g}", c["thesis_mm"],
                 c["delta_mm"], unit="mm") for c in t24),
        *(od.row("Table 2.5", f"m_e v0={c['v0']:g} m={c['m']} L={c['L']:g}", c["thesis"], c["m_e"], unit="kg",
                 kind="consistency", basis=f"Eq. (2.4) at the printed ABAQUS-2 deflection {c['delta_abaqus2_mm']} mm",
                 if_not_ok=f"at the ABAQUS-1 deflection Eq. (2.4) gives {c['m_e_abaqus1']:.2f} kg")
          for c in t25),
        *(od.row("Sec. 2.6.1", f"threshold velocity L={L:g}", c["text"], c["ours"], unit="m/s",
                 if_not_ok="Eq. (2.8) with the Fig. 2.3 gear gives this; the text's value does not follow from it "
                           "(DIGEST)") for L, c in thr.items()),
        *(r for test, c in t26.items() for r in (   # three rows per certification drop
            od.row("Table 2.6", f"m_e {test}", c["thesis"], c["m_e"], unit="kg", kind="consistency",
                   basis=f"Eq. (2.4) at the tabulated {c['delta_max_mm']} mm",
                   if_not_ok=f"the printed m_e corresponds to {c['delta_for_thesis_mm']:.1f} mm in Eq. (2.4)"),
            # Table 2.6 was read off Figs. 2.4/2.5 (ABAQUS with tuned m_e); ours is the analytic chart.
            od.row("Figs. 2.4/2.5", f"delta_max read at the {test} drop (v0={c['v0']:g}, L={c['L']:g})",
                   c["delta_max_mm"], c["chart_delta_mm"], **chart_tol(c["delta_max_mm"]), unit="mm",
                   note="ours is the bilinear root (Eq. 2.15) at the drop; the thesis reads Table 2.6 off polynomial "
                        "trend lines of ABAQUS runs ('Poly.' in Figs. 2.4/2.5)"),
            od.row("Figs. 2.4/2.5", f"m_e read at the {test} drop (v0={c['v0']:g}, L={c['L']:g})", c["thesis"],
                   c["chart_m_e"], **me_tol(c["thesis"], c), unit="kg"),
            # Sec. 2.6.2: ABAQUS drops the printed m_e from rest (free fall to v0, no lift)
            od.row("Sec. 2.6.2", f"ABAQUS peak deflection, {test} drop of the printed m_e", ABAQUS_PEAKS[test][0],
                   c["drop_delta_mm"], **chart_tol(ABAQUS_PEAKS[test][0]), unit="mm",
                   note=f"the bilinear root (Eq. 2.15) for m_e = {c['thesis']} kg dropped at {c['v0']:g} m/s, L = 0"),
            od.row("Sec. 2.6.2", f"ABAQUS peak deflection below Table 2.6, {test} drop", ABAQUS_PEAKS[test][1],
                   100 * (1 - float(ABAQUS_PEAKS[test][0]) / float(c["delta_max_mm"])), unit="%", kind="consistency",
                   basis=f"1 - {ABAQUS_PEAKS[test][0]} / {c['delta_max_mm']} mm, the thesis's own numbers"))),
        *(r for test, c in t27.items() for r in (
            od.row("Table 2.7", f"A_y {test} (F/m_e - g at the analytic drop)", f"{c['Ay']:g}", c["Ay_chart"],
                   **carried(f"{c['Ay']:g}", c, "Ay_spread", "the bilinear F and Eq. (2.4)"), unit="m/s^2",
                   note=f"the bilinear gear force at the chart's deflection over its m_e: the peak acceleration "
                        f"of the drop; the thesis's is ABAQUS ({c['Ay']:g} m/s^2)"),
            od.row("Table 2.7", f"n {test} (Eq. 1.2 at the analytic drop)", c["thesis"], c["n_chart"],
                   **carried(c["thesis"], c, "n_spread", "the bilinear F"), unit="g",
                   note="Eq. (1.2) with A_y = F/m_e - g is n = F/(m g) + L: the gear force at the chart's deflection"),
            od.row("Sec. 2.6.2", f"A_y from the springback velocity slope, {test} drop", VELOCITY_SLOPES[test][1],
                   c["Ay_slope"], unit="m/s^2", kind="consistency",
                   basis="(v1 - v2) / (t1 - t2) of the thesis's own Fig. 2.7 readings"),
            od.row("Sec. 2.6.2", f"error of the velocity-slope A_y against ABAQUS, {test} drop",
                   VELOCITY_SLOPES[test][2], 100 * (1 - float(VELOCITY_SLOPES[test][1]) / c["Ay"]), unit="%",
                   kind="consistency", basis="1 - slope A_y / ABAQUS A_y, the thesis's own numbers"))),
        od.row("Sec. 2.6.3", "drop of the inelastic stiffness from the elastic one", STIFFNESS_DROP[1],
               100 * (1 - float(STIFFNESS_DROP[0]) / BASELINE["Ke"]), unit="%", kind="consistency",
               basis=f"1 - {STIFFNESS_DROP[0]} / 261891, the thesis's own numbers (Fig. 2.3's 63885 gives "
                     f"{100 * (1 - BASELINE['Ki'] / BASELINE['Ke']):.2f} %)"),
        *(od.row("Table 2.7", f"n {test}", c["thesis"], c["n"], unit="g", kind="consistency",
                 basis=f"Eq. (1.2) at the thesis's A_y = {c['Ay']:g} m/s^2 (ABAQUS) and Eq. (2.4) at Table 2.6's "
                       "deflection",
                 if_not_ok=f"with the printed m_e {TABLE_2_6[test][3]} kg Eq. (1.2) gives {c['n_thesis_me']:.3f}")
          for test, c in t27.items()),
        *(r for test, c in fall.items() for r in (
            od.row("Sec. 2.6.2", f"release height, {test} drop", c["thesis"][0], c["h_mm"], unit="mm",
                   kind="consistency", basis="free fall h = v0^2/(2g) to the Table 2.6 sink rate, g = 9.81 m/s^2",
                   if_not_ok="the printed height needs g = "
                             f"{TABLE_2_6[test][2] ** 2 / (2 * float(c['thesis'][0]) / 1000):.4f} m/s^2"),
            od.row("Sec. 2.6.2", f"touchdown instant, {test} drop", c["thesis"][1], c["t"], unit="s",
                   kind="consistency", basis="free fall t = v0/g to the Table 2.6 sink rate, g = 9.81 m/s^2"))),
        od.row("Sec. 3.9", "optimum gear delta at 2.0 m/s, L=0.67", OPTIMUM_LIMIT_LOAD["delta_mm"],
               1000 * opt.x["delta"], **chart_tol(OPTIMUM_LIMIT_LOAD["delta_mm"]), unit="mm",
               note="bilinear idealisation of Fig. 3.13 (Ke = 179113, Ki = 47397 N/m); the thesis value is ABAQUS"),
        od.row("Sec. 3.9", "optimum gear m_e at 2.0 m/s, L=0.67", OPTIMUM_LIMIT_LOAD["m_e"], opt_thesis_me, unit="kg",
               kind="consistency", basis=f"Eq. (2.4) at the thesis's {OPTIMUM_LIMIT_LOAD['delta_mm']} mm "
                                          f"(ours at our {1000 * opt.x['delta']:.1f} mm: {opt.outputs['m_e']:.1f} kg)"),
    ]
    summary = {"table_2_4": t24, "table_2_5": t25, "table_2_6": t26, "table_2_7": t27,
               "v_threshold": {str(L): c for L, c in thr.items()}, "free_fall": fall, "charts": charts,
               "analytic_vs_fe_error": fe_error,
               "optimum_limit_load": {"delta_mm": 1000 * opt.x["delta"], "m_e": opt.outputs["m_e"],
                                      "m_e_at_thesis_delta": opt_thesis_me}}
    return {"rows": rows, "summary": summary, "figures": [str(f) for f in figures],
            "text": "Bilinear energy balance (Eqs. 2.1-2.17) solved as a root problem with the elastic/plastic "
                    "branch chosen symbolically; charts by `od.sweep` over the sink rate. The yield deflection "
                    "0.100 m of the baseline gear is read off Fig. 2.3 (not printed); with it, the printed Ke "
                    "and Ki predict the twelve analytical deflections of Table 2.4 to their printed 0.01 mm."}


def _table_2_4(cp, csv_path) -> list[dict]:
    """Analytical deflections: one mapped root solve over the 12 cases (v0, L, m order)."""
    sw = od.sweep(cp, {"v0": [3.0, 4.0], "L": [0.67, 1.0], "m": [1000.0, 1500.0, 2000.0]},
                  sensitivities=False, progress=False)
    sw.to_csv(csv_path)
    got = {(r["v0"], r["m"], r["L"]): r for r in sw.rows()}
    return [{"v0": v0, "m": m, "L": L, "delta_mm": 1000 * r["delta"], "closed_mm": 1000 * r["delta_closed"],
             "thesis_mm": d_an, "abaqus1_mm": d_fe, "branch": r["branch"]}
            for v0, m, L, d_an, d_fe in TABLE_2_4 for r in [got[(v0, float(m), L)]]]


def _m_e(cp, cases) -> np.ndarray:
    """Eq. (2.4) at given (v0, m, L, delta [m]) cases, one mapped evaluation."""
    names = cp.parameter_names
    P = np.tile(cp.param_defaults, (len(cases), 1))
    for i, (v0, m, L, _) in enumerate(cases):
        P[i, names.index("v0")], P[i, names.index("m")], P[i, names.index("L")] = v0, m, L
    X = np.array([[d] for *_, d in cases])
    return cp.evaluate_batch(X, P=P)["y"][:, cp.output_names.index("m_e")]


def _table_2_5(cp) -> list[dict]:
    """m_e from the ABAQUS-2 deflections (Eq. 2.4), and from the ABAQUS-1 ones for comparison."""
    abaqus1 = {(v0, m, L): float(d1) for v0, m, L, _, d1 in TABLE_2_4}
    me2 = _m_e(cp, [(v0, m, L, float(d) / 1000) for v0, m, L, d, _ in TABLE_2_5])
    me1 = _m_e(cp, [(v0, m, L, abaqus1[(v0, m, L)] / 1000) for v0, m, L, _, _ in TABLE_2_5])
    return [{"v0": v0, "m": m, "L": L, "delta_abaqus2_mm": d, "m_e": float(a), "m_e_abaqus1": float(b), "thesis": me_t}
            for (v0, m, L, d, me_t), a, b in zip(TABLE_2_5, me2, me1)]


def _table_2_6(cp) -> dict:
    """Effective masses of the two certification drops: Eq. (2.4) at the tabulated deflection, and the
    analytic chart (the root) at the drop's v0 and L with its m_e and that m_e's tolerance."""
    out = {}
    for test, (dmax, L, v0, me_t) in TABLE_2_6.items():
        ev = cp.evaluate({"delta": float(dmax) / 1000}, params={"v0": v0, "L": L})
        root = od.solve_root(cp, params={"L": L, "v0": v0}, sensitivities=False)
        d = root.x["delta"]
        h = v0**2 / (2 * 9.81)
        m = cp.param_defaults[cp.parameter_names.index("m")]
        dme_dd = -m * L * h / (h + d) ** 2          # d/d(delta) of Eq. (2.4)
        me = float(me_t)
        drop = od.solve_root(cp, params={"L": 0.0, "v0": v0, "m": me}, sensitivities=False)   # Sec. 2.6.2
        out[test] = {"delta_max_mm": dmax, "L": L, "v0": v0, "m_e": ev["outputs"]["m_e"], "thesis": me_t,
                     "drop_delta_mm": 1000 * drop.x["delta"],
                     "delta_for_thesis_mm": 1000 * (m * h - me * h) / (me - m * (1 - L)),   # Eq. (2.4) inverted
                     "chart_delta_mm": 1000 * d, "chart_m_e": root.outputs["m_e"],
                     "chart_m_e_tol": abs(dme_dd) * analytic_vs_fe_error() * d}
    return out


def _table_2_7(cp) -> dict:
    """Load factors of the two drops (Eq. 1.2) at their Table 2.6 deflections and with the printed m_e; the
    peak acceleration A_y = F/m_e - g and n of the analytic drop (the chart's root), with the spread that the
    Table 2.4 deflection error carried through them gives; A_y from the velocity slopes of Sec. 2.6.2."""
    out = {}
    err = analytic_vs_fe_error()
    m, g = (cp.param_defaults[cp.parameter_names.index(k)] for k in ("m", "g"))
    for test, (v0, ay, n_t) in TABLE_2_7.items():
        dmax, L, _, me_t = TABLE_2_6[test]
        n = cp.evaluate({"delta": float(dmax) / 1000}, params={"v0": v0, "L": L, "Ay": ay})["outputs"]["n"]
        d = od.solve_root(cp, params={"L": L, "v0": v0}, sensitivities=False).x["delta"]

        def chain(delta):   # (A_y, n) of the analytic drop at deflection delta
            o = cp.evaluate({"delta": delta}, params={"v0": v0, "L": L})["outputs"]
            return o["force"] / o["m_e"] - g, o["force"] / (m * g) + L
        (a0, n0), shifted = chain(d), [chain(d * (1 + s * err)) for s in (-1, 1)]
        (v1, v2, t1, t2), _, _ = VELOCITY_SLOPES[test]
        out[test] = {"Ay": ay, "n": n, "thesis": n_t, "n_thesis_me": float(me_t) / m * (ay + g) / g + L,
                     "Ay_chart": a0, "n_chart": n0, "Ay_spread": max(abs(a - a0) for a, _ in shifted),
                     "n_spread": max(abs(b - n0) for _, b in shifted), "Ay_slope": (v1 - v2) / (t1 - t2)}
    return out


def _charts(out_dir: Path) -> tuple[dict, list]:
    """Baseline (Figs. 2.4/2.5) and optimum gear (Figs. 3.7/3.8) charts: feasible range and figure paths."""
    charts, figures = {}, []
    for gear_name, gear, figs in (("baseline", BASELINE, ("fig_2_4", "fig_2_5")),
                                  ("optimum", OPTIMUM, ("fig_3_7", "fig_3_8"))):
        for L, fig in zip((0.67, 1.0), figs):
            swc, path = chart(gear, L, path=out_dir / f"{fig}_{gear_name}_L{L:g}.png",
                              title=f"{gear_name} gear, L = {L:g} ({fig.replace('_', ' ', 1).replace('_', '.')})")
            figures.append(path)
            d = swc.column("delta")
            feasible = swc.column("v0")[d <= DELTA_LIMIT]
            charts[f"{gear_name}_L{L:g}"] = {"v0_max_feasible": float(feasible.max()) if feasible.size else None,
                                             "all_solved": swc.success}
    return charts, figures
