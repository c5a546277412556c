"""The Chapter 4 reproduction: Tables 4.5-4.7, Figs. 4.15-4.17 and 4.20-4.23, Eqs. (4.40) and (4.42)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.optimize import brentq

import optdesign as od

from .builders import build
from .model import (B_SAT_FLUID, B_SAT_STEEL, DR, PRINTED, TAU_MAX, THESIS, field_off_force, gamma_for_piston, table46_point, thesis_starts,
                    yield_force_fit, yield_stress)

KN, MM = 1e-3, 1e3   # display factors: N -> kN, m -> mm


# -- curves of the compiled problem --------------------------------------------------------------
def _evaluate(cp, x, Vp, current):
    """Outputs at one design over arrays of speeds and currents (one mapped call)."""
    Vp, current = np.broadcast_arrays(np.asarray(Vp, float), np.asarray(current, float))
    n = Vp.size
    P = np.tile(cp.param_vector(), (n, 1))
    P[:, cp.parameter_names.index("Vp")] = Vp.ravel()
    P[:, cp.parameter_names.index("I")] = current.ravel()
    X = np.tile(cp.x_vector(x), (n, 1))
    out = cp.evaluate_batch(X, P=P)
    cols = {name: out["y"][:, k] for k, name in enumerate(cp.output_names)}
    cols["D"] = out["f"][:, 0]
    return cols


def velocity_curves(x=None, V=None, currents=(0.0, 1.0, 2.0, 3.0), problem=None) -> dict:
    """BP and BPM forces and dynamic range against speed (Figs. 4.15-4.17, 4.23) at design ``x``."""
    cp = od.compile(problem or build())
    x = table46_point() if x is None else x
    V = np.linspace(0.0, 5.0, 51) if V is None else np.asarray(V, float)
    out = {"V": V}
    for i in currents:
        c = _evaluate(cp, x, V, np.full_like(V, i))
        out[i] = c
    return out


def current_curves(x=None, I=None, problem=None) -> dict:
    """B, tau_y and F_tau against current at 5 m/s (Figs. 4.20-4.22) at design ``x``."""
    cp = od.compile(problem or build())
    x = table46_point() if x is None else x
    I = np.linspace(0.0, 3.0, 31) if I is None else np.asarray(I, float)
    c = _evaluate(cp, x, np.full_like(I, 5.0), I)
    c["I"] = I
    return c


def _fit_quadratic(V, F):
    """Least-squares F = a V^2 + b V (the form of Eq. 4.42)."""
    A = np.column_stack([V**2, V])
    return np.linalg.lstsq(A, F, rcond=None)[0]


# -- checks of the chapter ---------------------------------------------------------------------
#: the printed inputs of the Table 4.6 point and half a unit of their last digit [m]: d, w, l, lc and Dp
#: (through gamma); beta = 1.45 sits on its bound and is exact
_ROUNDING = {"d": 0.005e-3, "w": 0.05e-3, "l": 0.05e-3, "lc": 0.05e-3, "Dp": 0.05e-3}


def _point(areas="valve", **shift) -> dict:
    """The Table 4.6 point with printed inputs shifted by ``shift`` [m] (gamma follows Dp)."""
    t = THESIS["table_4_6"]
    v = {k: t[k] * 1e-3 + shift.get(k, 0.0) for k in ("d", "w", "l", "lc", "Dp")}
    beta = THESIS["gamma_beta"][1]
    return {"d": v["d"], "w": v["w"], "l": v["l"], "lc": v["lc"], "beta": beta,
            "gamma": gamma_for_piston(v["Dp"], v["d"], v["w"], v["l"], beta, areas)}


def input_rounding(cp, keys) -> dict:
    """First-order spread of outputs (and "D", "gamma") from the printed inputs' rounding at the Table 4.6
    point: sum over d, w, l, lc, Dp of |y(p + h) - y(p - h)| / 2, h half a unit of the printed digit."""
    def values(x):
        ev = cp.evaluate(x)
        return {**ev["outputs"], "D": ev["objectives"]["D"], "gamma": x["gamma"]}

    spread = dict.fromkeys(keys, 0.0)
    for name, h in _ROUNDING.items():
        up, down = values(_point(**{name: h})), values(_point(**{name: -h}))
        for k in keys:
            spread[k] += abs(up[k] - down[k]) / 2
    return spread


def cap_flux_density() -> float:
    """B [T] at which Eq. (4.34) reaches the 48 kPa cap (0.9393 T)."""
    return float(brentq(lambda B: float(yield_stress(B, cap=False)) - TAU_MAX, 0.5, 1.5, xtol=1e-12))


def cap_corner(cp, x: dict) -> dict:
    """The optimum's coil length at the corner of the yield-stress cap: the shortest ``lc`` whose B reaches
    the cap with the other variables of ``x`` fixed. D is flat in lc beyond it (the hard cap), up to the
    g7 limit; the smoothed cap of the problem lets SQP climb to that limit for a gain below 1e-3."""
    b_cap = cap_flux_density()
    lc = brentq(lambda v: cp.evaluate({**x, "lc": v})["outputs"]["B"] - b_cap, cp.lower[3], x["lc"] + 1e-12, xtol=1e-12)
    return {"lc": lc, "B_cap": b_cap, "x": {**x, "lc": lc}}


# -- the chapter ---------------------------------------------------------------------------------
@od.reproduction("Chapter 4 - bi-fold MR energy absorber", order=4)
def reproduce(out_dir: Path, quick: bool = False) -> dict:
    """Tables 4.5-4.7, Figs. 4.15-4.17 and 4.20-4.23, Eqs. (4.40)-(4.42) and the FEMM comparison of Sec. 4.9."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    p = build()
    cp = od.compile(p)
    t6, t7, pr = PRINTED["table_4_6"], PRINTED["table_4_7"], PRINTED
    mm6 = {k: THESIS["table_4_6"][k] for k in THESIS["table_4_6"]}

    # the model at the printed optimum (Tables 4.6/4.7), the spread its printed digits allow
    x46 = table46_point()
    ev = cp.evaluate(x46)
    o, D46 = ev["outputs"], ev["objectives"]["D"]
    spread = input_rounding(cp, ["Re", "F_off", "F_tau", "N", "B", "tau_y", "Db", "Ds", "H", "D", "gamma"])
    crossings2 = cp.evaluate(x46, params={"gap_crossings": 2.0})["outputs"]["B"]
    # finding (a): the inner-gap reading of the areas, at the printed point and at its own optimum
    inner = build(areas="inner-gap")
    gamma_inner = table46_point("inner-gap")["gamma"]
    ms_inner = od.multistart(inner, starts=thesis_starts(), history=False)
    # Table 4.5: GA + SQP from several seeds, and SQP from the thesis's own GA optima
    seeds = [0, 1, 2] if quick else [0, 1, 2, 3, 4]
    pop, gens = (60, 40) if quick else (100, 60)
    study = od.genetic_study(p, seeds=seeds, population=pop, generations=gens, polish="sqp")
    study.save(out / "ga_study")
    best_run = max(study.runs, key=lambda r: (r.ga_best.feasible, r.ga_best.f))  # the best GA, for its plot
    b = study.best
    ms = od.multistart(p, starts=thesis_starts(), history=False)
    same = max(abs(a - c) / (hi - lo) for a, c, lo, hi in zip(ms.best.x.values(), b.x.values(), cp.lower, cp.upper))
    corner = cap_corner(cp, b.x)
    evc = cp.evaluate(corner["x"])
    bo, Dc = evc["outputs"], evc["objectives"]["D"]
    # forces against speed at the Table 4.6 design (Figs. 4.15-4.17, 4.23; Eq. 4.42)
    V = np.linspace(0.0, 5.0, 51)
    vc = velocity_curves(x46, V, problem=p)
    on = vc[3.0]
    k1, k5 = int(np.argmin(abs(V - 1.0))), int(np.argmin(abs(V - 5.0)))
    with np.errstate(invalid="ignore", divide="ignore"):  # D is 0/0 at rest
        err_force = (on["F_on"] - on["F_on_BP"]) / on["F_on"]
        err_D = (on["D_BP"] - on["D"]) / on["D"]
    a, bcoef = _fit_quadratic(V, on["F_off"] * KN)
    # against current at the Table 4.6 design (Figs. 4.20-4.22, Eq. 4.40)
    I = np.linspace(0.0, 3.0, 31)
    cc = current_curves(x46, I, problem=p)
    # the thesis's cubics (4.40)/(4.41) share the intercept 0.0443 kN, F_tau at 0 A: fitted through that point
    f0 = cc["F_tau"][0] * KN
    cubic = [*np.linalg.lstsq(np.column_stack([I**3, I**2, I]), cc["F_tau"] * KN - f0, rcond=None)[0], f0]
    uncapped = np.asarray(yield_stress(cc["B"], cap=False), float).ravel()
    i_cap = float(np.interp(TAU_MAX, uncapped, I)) if uncapped.max() >= TAU_MAX else float(
        brentq(lambda i: float(yield_stress(current_curves(x46, [i], problem=p)["B"][0], cap=False)) - TAU_MAX, 2.0, 4.0))
    # Sec. 4.9: the circuit's flux through the inner and outer gaps against FEMM's averages
    b_inner = o["B"] * o["Db"] / o["Db1"]          # the valve-area flux through the inner gap pi Db1 l
    b_outer = o["B"] * o["Db"] / o["Db2"]
    femm = {k: float(v) for k, v in pr["femm_B"].items()}
    f26 = {fit: float(yield_force_fit(2.6, fit)) * KN for fit in ("femm", "femm-printed")}
    figures = [*(f for f in best_run.save(out / "ga") if f.suffix == ".png"),
               _bp_vs_bpm_figure(V, on, err_force, err_D, out / "fig4_15_16_bp_vs_bpm.png"),
               _force_velocity_figure(V, vc, on, out / "fig4_17_23_force_velocity.png"),
               _current_figure(I, cc, out / "fig4_20_22_current.png")]

    def rounding_why(key, scale=1.0):   # a tolerance that adds the printed inputs' rounding to the print
        return od.widen(_printed_of(key), "the spread of Table 4.6's printed d, w, l, lc and Dp (half a unit each, "
                        "first order)", by=spread[key] * scale)

    def _printed_of(key):
        return {"Re": t7["Re"], "F_off": t7["F_off"], "F_tau": t7["F_tau"], "N": t7["N"], "B": t7["B"],
                "tau_y": t7["tau_y"], "Db": t6["Db"], "Ds": t6["Ds"], "H": t6["H"], "D": pr["D_analytic"],
                "gamma": pr["gamma"]}[key]

    at46, ga = "Table 4.7 (at Table 4.6 dims)", "Tables 4.5-4.7 (GA+SQP optimum)"
    recon = "the optimum of our reconstruction of Fig. 4.12 (geometry, area reading, gap count: package docstring)"
    ks = "Sum K = 1.06 and Eq. (4.17) without its 1/2 (DIGEST), read to match the off-state force"
    rows = [
        # at the printed optimum
        od.row(at46, "Re", t7["Re"], o["Re"], kind="consistency", **rounding_why("Re"),
               basis="Eqs. (4.16), (4.20)-(4.23) at the printed Dp and the reconstructed Db"),
        od.row(at46, "F_off", t7["F_off"], o["F_off"] * KN, unit="kN", kind="calibration", basis=ks,
               **rounding_why("F_off", KN), if_not_ok="differs beyond the inputs' rounding"),
        od.row(at46, "F_tau", t7["F_tau"], o["F_tau"] * KN, unit="kN", kind="consistency",
               basis="Eqs. (4.18), (4.25) at the printed dims with the circuit's tau_y", **rounding_why("F_tau", KN),
               if_not_ok=f"tau_y {o['tau_y'] * KN:.2f} kPa here; even at the 48 kPa cap the printed Dp and l give "
                         f"at most {o['F_tau'] * KN * TAU_MAX / o['tau_y'] + spread['F_tau'] * KN:.2f} kN"),
        od.row("Sec. 4.9", "D of the analytic model at the printed dims", pr["D_analytic"], D46, kind="calibration",
               basis=ks, **rounding_why("D")),
        od.row(at46, "N", t7["N"], o["N"], unit="turns", kind="consistency", basis="w lc / (pi/4 d_wire^2) at the "
               "printed w and lc (DIGEST)", **rounding_why("N"), if_not_ok="the coil window packs 162 turns"),
        od.row(at46, "B", t7["B"], o["B"], unit="T", kind="calibration", **rounding_why("B"),
               basis=f"4 d in the gap term of Eq. (4.32), chosen for this value (the printed 2 d gives {crossings2:.3f} T)",
               if_not_ok="the gap count is a discrete reading; the valve-area reading of finding (a) lowers B"),
        od.row(at46, "tau_y", t7["tau_y"], o["tau_y"] * KN, unit="kPa", kind="consistency",
               basis="Eq. (4.34) capped at 48 kPa (Table 4.4)", **rounding_why("tau_y", KN),
               if_not_ok="B is below the 0.939 T of the cap here"),
        od.row("Table 4.6", "Db from the reconstructed geometry", t6["Db"], o["Db"] * MM, unit="mm", kind="calibration",
               basis="the geometry reading Db1 = Di + d, Db2 = Di + 2w - d (DIGEST), chosen to fit", **rounding_why("Db", MM)),
        od.row("Table 4.6", "Ds = Din + 5 mm", t6["Ds"], o["Ds"] * MM, unit="mm", kind="calibration",
               basis="Din from A2 = A1 and a 2.5 mm shell (DIGEST), chosen to fit", **rounding_why("Ds", MM)),
        od.row("Table 4.6", "H = l3 + lc + l", t6["H"], o["H"] * MM, unit="mm", kind="calibration",
               basis="a flange sized for the core flux (A3 = A1)", **rounding_why("H", MM),
               if_not_ok=f"l3 = {o['l3'] * MM:.1f} mm; the thesis's l3 rule is not in the text (48 mm needs "
                         f"{mm6['H'] - mm6['l'] - mm6['lc']:.1f} mm)"),
        od.row("Table 4.5", "gamma that gives Dp = 41.4 mm at the printed d, w, l", pr["gamma"], x46["gamma"],
               kind="calibration", **rounding_why("gamma"),
               basis="the valve reading of the areas in Eq. (4.35), chosen by this comparison (finding a)",
               note=f"the inner-gap reading (A1 = pi/4 (Di^2 - Dr^2), A_tau = pi (Di + d) l) gives {gamma_inner:.4f}"),
        # GA + SQP
        od.row("Table 4.5", "share of GA+SQP seeds polished to one optimum", None, study.converged_to_best / len(seeds),
               0.0, reference=1.0, kind="self-check", basis="every GA seed polishes to the same optimum",
               why="all seeds", if_not_ok="some seeds polished elsewhere"),
        od.row("Table 4.5", "SQP from the 5 printed GA optima reaching one optimum", None, ms.converged_to_best, 0.0,
               reference=5, kind="self-check", basis="the thesis's five GA optima polish to one point", why="all five",
               if_not_ok="some starts polished elsewhere"),
        od.row("Table 4.5", "max scaled |x| gap, printed-start optimum vs GA+SQP optimum", None, same, 1e-3,
               reference=0.0, kind="self-check", basis="the two studies find the same optimum",
               why="1e-3 of each variable's range", if_not_ok="two different optima"),
        od.row(ga, "D", pr["D"], Dc),
        od.row(ga, "D (Sec. 4.9 text)", pr["D_analytic"], Dc, if_not_ok="Table 4.5 prints 2.0"),
        *(od.row(ga, k, t6[k], corner["x"][k] * MM, unit="mm",
                 note="at the cap corner: the shortest coil that reaches 48 kPa, D is flat from there to the g7 limit "
                      f"(lc = {b.x['lc'] * MM:.2f} mm, D + {b.f - Dc:.1e} on the smoothed cap)" if k == "lc" else "",
                 if_not_ok=recon) for k in ("d", "w", "l", "lc")),
        od.row(ga, "gamma", pr["gamma"], b.x["gamma"], kind="consistency", basis="the lower bound of gamma is active"),
        od.row(ga, "beta", pr["beta"], b.x["beta"], kind="consistency", basis="the upper bound of beta is active"),
        *(od.row(ga, k, t6[k], bo[k] * MM, unit="mm", if_not_ok=recon) for k in ("Dp", "Db", "H")),
        od.row(ga, "N", t7["N"], bo["N"], unit="turns", if_not_ok="follows from w and lc"),
        od.row(ga, "F_off", t7["F_off"], bo["F_off"] * KN, unit="kN", kind="consistency",
               basis="g1 (F_off >= 15 kN) is active"),
        od.row(ga, "Re", t7["Re"], bo["Re"], kind="consistency", basis="g5 (Re <= 1600) is active"),
        od.row(ga, "F_tau", t7["F_tau"], bo["F_tau"] * KN, unit="kN", if_not_ok="follows from the optimum's l and Dp"),
        od.row("Sec. 4.9", "analytic yield force at the optimum (\"down from 14.8 kN for the analytical model\")",
               pr["F_tau_text"], bo["F_tau"] * KN, unit="kN", if_not_ok="follows from the optimum's l and Dp"),
        od.row(ga, "tau_y", t7["tau_y"], bo["tau_y"] * KN, unit="kPa", kind="consistency",
               basis="the optimum sits at the corner of the 48 kPa cap (Table 4.4)"),
        od.row(ga, "Ds = Din + 5 mm", t6["Ds"], bo["Ds"] * MM, unit="mm", kind="consistency",
               basis="g6 (Din <= 95 mm) is active"),
        od.row(ga, "B", t7["B"], bo["B"], unit="T", kind="consistency",
               basis="the coil length at the corner of the cap: B where Eq. (4.34) reaches 48 kPa",
               if_not_ok=f"Eq. (4.34) reaches 48 kPa at {corner['B_cap']:.4f} T; at 0.939 T it gives "
                         f"{float(yield_stress(float(t7['B']), cap=False)) * KN:.2f} kPa"),
        od.row("(4.38g)", "bobbin volume Vb at its limit (GA+SQP optimum)", pr["Vb_max"], b.outputs["Vb"], unit="m^3",
               kind="consistency", basis="g7 is active", if_not_ok="g7 not active"),
        # the curves at the printed optimum
        od.row("Fig. 4.16", "D at 1 m/s, BPM", pr["D_at_1ms"]["BPM"], on["D"][k1], kind="calibration", basis=ks,
               note="the thesis reads the value off its figure"),
        od.row("Fig. 4.16", "D at 1 m/s, BP", pr["D_at_1ms"]["BP"], on["D_BP"][k1],
               note="the BP model has no minor losses: no reading of Eq. (4.17) enters"),
        od.row("Fig. 4.15", "BP error in on-state force at 5 m/s", pr["error_5ms"]["force"], 100 * err_force[k5], unit="%",
               kind="calibration", basis=ks),
        od.row("Fig. 4.16", "BP error in D at 5 m/s", pr["error_5ms"]["D"], 100 * err_D[k5], unit="%", kind="calibration",
               basis=ks),
        od.row("Eq. 4.42", "F_off fit, V^2 coefficient", pr["eq_4_42"][0], a, unit="kN s^2/m^2", kind="calibration",
               basis=ks, if_not_ok="the least-squares quadratic of the BPM off-state curve over 0-5 m/s"),
        od.row("Eq. 4.42", "F_off fit, V coefficient", pr["eq_4_42"][1], bcoef, unit="kN s/m", kind="calibration",
               basis=ks, if_not_ok="the least-squares quadratic of the BPM off-state curve over 0-5 m/s"),
        *(od.row("Eq. 4.40", f"analytic F_tau(I) cubic, coefficient of I^{3 - j}", pr["eq_4_40"][j], cubic[j],
                 unit="kN/A^" + str(3 - j) if j < 3 else "kN",
                 kind="reproduction" if j < 3 else "consistency",
                 **({} if j < 3 else {"basis": "the cubic passes through F_tau at 0 A, Eq. (4.34)'s 0.1442 kPa "
                                               "through Eq. (4.25)"}),
                 note="the least-squares cubic through F_tau(0) of our circuit's F_tau over 0-3 A at the Table 4.6 "
                      "point",
                 if_not_ok="our circuit's curve (4 d in the gap, linear steel) against the thesis's fitted one")
          for j in range(4)),
        od.row("Fig. 4.21", "current at which tau_y reaches 48 kPa", pr["cap_current"], i_cap, unit="A",
               kind="calibration", basis="the gap count of Eq. (4.32)"),
        # Sec. 4.9: the analytic circuit against FEMM
        *(od.row("Sec. 4.9", f"{where} gap flux density, circuit vs FEMM", pr["femm_B"][key], val, unit="T",
                 **od.widen(pr["femm_B"][key], "the thesis's own analytic-vs-FEMM difference of the mean gap flux, "
                            "0.939 - 0.827 T (Sec. 4.9)", to=femm["gap"]),
                 note="the circuit's flux over the gap's own area pi Db_i l (flux continuity)",
                 if_not_ok="the circuit assumes uniform flux normal to the gap; FEMM shows the tangential leak")
          for where, key, val in (("inner", "inner", b_inner), ("outer", "outer", b_outer))),
        od.row("Sec. 4.9", "outer/inner gap flux density ratio", None, b_outer / b_inner,
               femm["outer"] / femm["inner"] * (0.0005 / femm["outer"] + 0.0005 / femm["inner"]),
               reference=femm["outer"] / femm["inner"], kind="consistency",
               basis="FEMM's 0.749/0.904 against the gap areas' Db1/Db2 (one flux through both gaps)",
               why="the print of 0.749 and 0.904 carried through the ratio",
               if_not_ok="FEMM's outer gap carries a little more of the flux than continuity alone gives"),
        od.row("Sec. 4.9", "mean of the FEMM gap flux densities", pr["femm_B"]["mean"], (femm["inner"] + femm["outer"]) / 2,
               kind="consistency", basis="(0.904 + 0.749) / 2, the thesis's own numbers"),
        od.row("Sec. 4.9", "analytic minus FEMM mean flux density", pr["femm_B"]["gap"], float(t7["B"]) - femm["mean"],
               kind="consistency", basis="0.939 - 0.827, the thesis's own numbers"),
        od.row("Sec. 4.9", "analytic B at the printed dims vs the FEMM mean 0.827 T", pr["femm_B"]["mean"], o["B"],
               femm["gap"], why="the thesis's own analytic-vs-FEMM difference, 0.112 T (Sec. 4.9)", unit="T",
               kind="calibration", basis="the gap count of Eq. (4.32)"),
        od.row("Sec. 4.9", "FEMM yield force at 2.6 A from Eq. (4.41)", pr["femm_at_2_6A"], f26["femm"], unit="kN",
               kind="consistency", basis="Eq. (4.41) as the thesis used it (finding c) at 2.6 A",
               if_not_ok=f"the fit gives 13.476 kN (13 476.5 N, Sec. 5.7.4); the printed Eq. (4.41) gives "
                         f"{f26['femm-printed']:.3f}: 13.742 kN is the FEMM run itself"),
        od.row("Sec. 4.9", "D with the FEMM yield force", pr["D_femm"], 1 + float(pr["femm_at_2_6A"]) / float(t7["F_off"]),
               kind="consistency", basis="1 + 13.742 / 15.0, the thesis's own FEMM force and F_off"),
        od.row("Sec. 4.9", "drop of D from the analytic circuit to FEMM", pr["D_drop"],
               100 * (1 - float(pr["D_femm"]) / float(pr["D_analytic"])), unit="%", kind="consistency",
               basis="1 - 1.92 / 1.99, the thesis's own numbers"),
    ]

    xc, xi = corner["x"], ms_inner.best.x
    findings = [
        f"(a) gamma: the areas of Eq. (4.35) are the core's full section pi/4 Di^2 and the equivalent single valve "
        f"pi Db l (Fig. 4.8); with them the printed Dp = 41.4 mm means gamma = {x46['gamma']:.4f} (printed 1.02), "
        f"with the inner-gap reading used before {gamma_inner:.4f}, and the optimum moves from (d, w, l, lc) = "
        f"({', '.join(f'{xi[k] * MM:.2f}' for k in ('d', 'w', 'l', 'lc'))}) mm, D "
        f"{ms_inner.best.f:.4f} to ({', '.join(f'{xc[k] * MM:.2f}' for k in ('d', 'w', 'l', 'lc'))}) mm, "
        f"D {Dc:.4f} against the printed (0.80, 7.3, 24.9, 7.2), D 2.0 (with Dp/Db {ms_inner.best.outputs['Dp'] * MM:.2f}/"
        f"{ms_inner.best.outputs['Db'] * MM:.3f} -> {bo['Dp'] * MM:.2f}/{bo['Db'] * MM:.3f} mm against 41.4/66.672); "
        "Table 4.2's pi/4 (Di^2 - Dr^2) stays the area of the circuit's link 1, and with it in gamma the printed "
        f"point would need gamma = {_gamma_rod_valve(x46):.3f}, below the 1.02 bound.",
    ]
    text = (f"The BPM model at the Table 4.6 dimensions (gamma = {x46['gamma']:.4f} gives Dp = 41.4 mm) and a "
            f"GA+SQP study ({len(seeds)} seeds, population {pop}, {gens} generations, each run's best individual "
            f"polished by SQP with exact derivatives): {study.converged_to_best}/{len(seeds)} seeds reach "
            f"D = {b.f:.4f}, and SQP from the five printed GA optima of Table 4.5 reaches the same point "
            f"({ms.converged_to_best}/5). Active at the optimum: F_off = 15 kN, Re = 1600, Din = 95 mm, "
            "Vb = 3.7e-4 m^3, gamma and beta at their bounds; D is flat in lc beyond the corner of the 48 kPa cap, "
            f"whose shortest coil ({corner['lc'] * MM:.2f} mm) the rows report. Reconstruction choices (geometry, "
            "the area reading, 4 d in Eq. 4.32, a 100 Pa rounding of the cap) are in the package docstring.")
    summary = {
        "table_4_6_point": {"x": x46, "outputs": o, "D": D46, "B_printed_gap_term": crossings2, "rounding": spread},
        "optimum": b.to_dict(), "cap_corner": {"x": corner["x"], "outputs": bo, "D": Dc, "B_cap": corner["B_cap"]},
        "study": study.to_dict(), "thesis_starts": ms.to_dict(),
        "inner_gap_reading": {"gamma_at_table_4_6": gamma_inner, "optimum": ms_inner.best.to_dict()},
        "eq_4_42_fit": {"a": a, "b": bcoef}, "eq_4_40_fit": [float(c) for c in cubic], "current_for_tau_cap": i_cap,
        "gap_flux": {"inner": b_inner, "outer": b_outer}, "femm_fit_at_2_6A": f26, "thesis": THESIS,
    }

    def mm(x):
        return ", ".join(f"{1e3 * x[k]:.3g}" for k in ("d", "w", "l", "lc")) + f"; {x['gamma']:.3g}, {x['beta']:.3g}"
    header = ["start", "x (d, w, l, lc [mm]; gamma, beta)", "D", "polished x", "polished D", "optimum"]
    tables = [
        ("Table 4.5: GA runs (one per seed), each polished by SQP",
         header, [[f"seed {s}", mm(r.ga_best.x), r.ga_best.f, mm(r.best.x), r.best.f,
                   next((k for k, o in enumerate(study.optima) if i in o.starts), "-")]
                  for i, (s, r) in enumerate(zip(study.seeds, study.runs))]),
        ("Table 4.5: SQP from the five GA optima printed in the thesis", header,
         [[f"printed GA optimum {i + 1}", mm(run.x0), "-", mm(run.x), run.f, ms.optimum_index(i)]
          for i, run in enumerate(ms.runs)]),
        ("Finding (a): the two readings of the areas against the printed optimum",
         ["reading", "gamma at the printed Dp", "optimum x (d, w, l, lc [mm]; gamma, beta)", "D", "Dp [mm]", "Db [mm]"],
         [["printed (Tables 4.5/4.6)", "1.02", "0.80, 7.3, 24.9, 7.2; 1.02, 1.45", "2.0", "41.4", "66.672"],
          ["valve (used)", x46["gamma"], mm(corner["x"]), Dc, bo["Dp"] * MM, bo["Db"] * MM],
          ["inner gap (before)", gamma_inner, mm(ms_inner.best.x), ms_inner.best.f, ms_inner.best.outputs["Dp"] * MM,
           ms_inner.best.outputs["Db"] * MM]]),
    ]
    return {"rows": rows, "summary": summary, "figures": [str(f) for f in figures], "text": text, "tables": tables,
            "findings": findings}


def _gamma_rod_valve(x46) -> float:
    """gamma at the printed point with Table 4.2's core area pi/4 (Di^2 - Dr^2) and the valve area pi Db l."""
    t = THESIS["table_4_6"]
    Di = x46["beta"] * t["Dp"] * 1e-3
    d, w, l = x46["d"], x46["w"], x46["l"]
    Db = 2 * (Di + d) * (Di + 2 * w - d) / (2 * Di + 2 * w)
    return (np.pi / 4 * (Di**2 - DR**2)) * B_SAT_STEEL / (B_SAT_FLUID * np.pi * Db * l)


def _bp_vs_bpm_figure(V, on, err_force, err_D, path):
    """Figs. 4.15/4.16: on-state force and dynamic range, BP against BPM, with the BP error."""
    fig, ax = od.plotting.new_figure(1, 2, size=(11, 4))
    ax[0].plot(V, on["F_on_BP"] * KN, label="BP model")
    ax[0].plot(V, on["F_on"] * KN, label="BPM model")
    ax[0].set_xlabel("impact velocity [m/s]")
    ax[0].set_ylabel("on-state damping force [kN]")
    ax0 = ax[0].twinx()
    ax0.plot(V[1:], 100 * err_force[1:], "k:", label="error")
    ax0.set_ylabel("error [%]")
    ax[0].set_title("Fig. 4.15: on-state force, BP vs BPM (3 A)")
    ax[0].legend(loc="upper left")
    m1 = V >= 1.0
    ax[1].plot(V[m1], on["D_BP"][m1], label="BP model")
    ax[1].plot(V[m1], on["D"][m1], label="BPM model")
    ax[1].set_xlabel("impact velocity [m/s]")
    ax[1].set_ylabel("dynamic range D")
    ax1 = ax[1].twinx()
    ax1.plot(V[m1], 100 * err_D[m1], "k:", label="error")
    ax1.set_ylabel("error [%]")
    ax[1].set_title("Fig. 4.16: dynamic range")
    ax[1].legend(loc="upper right")
    for axis in ax:
        axis.grid(True, alpha=0.3)
    return od.plotting.save_figure(fig, path)


def _force_velocity_figure(V, vc, on, path):
    """Figs. 4.17/4.23: force at 0-3 A, and the field-off force beside Eq. (4.42)."""
    fig, ax = od.plotting.new_figure(1, 2, size=(11, 4))
    for i in (0.0, 1.0, 2.0, 3.0):
        ax[0].plot(V, vc[i]["F_on"] * KN, label=f"I = {i:g} A")
    ax[0].set_title("Fig. 4.17: damping force at 0-3 A (BPM)")
    ax[1].plot(V, on["F_off_BP"] * KN, label="off-state, BP")
    ax[1].plot(V, on["F_off"] * KN, label="off-state, BPM")
    ax[1].plot(V, field_off_force(V) * KN, "k--", label="Eq. (4.42)")
    ax[1].set_title("Fig. 4.23: field-off force and Eq. (4.42)")
    for axis in ax:
        axis.set_xlabel("impact velocity [m/s]")
        axis.set_ylabel("damping force [kN]")
        axis.grid(True, alpha=0.3)
        axis.legend()
    return od.plotting.save_figure(fig, path)


def _current_figure(I, cc, path):
    """Figs. 4.20-4.22: flux density, yield stress and yield force against current."""
    fig, ax = od.plotting.new_figure(1, 3, size=(14, 4))
    ax[0].plot(I, cc["B"], label="analytic circuit (ours)")
    ax[0].set_ylabel("B [T]")
    ax[0].set_title("Fig. 4.20: flux density")
    ax[1].plot(I, cc["tau_y"] * KN, label="Eq. (4.34), capped")
    ax[1].set_ylabel("yield stress [kPa]")
    ax[1].set_title("Fig. 4.21: yield stress")
    ax[2].plot(I, cc["F_tau"] * KN, label="ours")
    ax[2].plot(I, yield_force_fit(I, "analytic") * KN, "k--", label="Eq. (4.40) analytic fit")
    ax[2].plot(I, yield_force_fit(I, "femm") * KN, "k:", label="Eq. (4.41) FEMM fit")
    ax[2].set_ylabel("MR yield force [kN]")
    ax[2].set_title("Fig. 4.22: yield force")
    for axis in ax:
        axis.set_xlabel("current [A]")
        axis.grid(True, alpha=0.3)
        axis.legend()
    return od.plotting.save_figure(fig, path)
