"""The Chapter 3 pipeline end to end on the calibrated reduced-order crosstube simulator.

calibrate the simulator (``problems.crosstube_model``) -> Box-Behnken design (27 runs) -> simulator
runs through the executor -> quadratic response surfaces for SEA, mass, delta_max, n_max -> SQP
multistart on the surrogate -> verification with the simulator (Table 3.3) -> trust-region
refinement until the surrogate and the simulator agree (``od.surrogate_optimize``).

Beyond the thesis, the same simulator is optimised twice more: by the same pipeline on kriging
models of the same 27 runs (``model="kriging"``), and by constrained EGO (``od.ego``, a 9-run
Latin hypercube and then one run per round); all three answers are checked against the
simulator's own optimum (multistart SQP on its exact expressions, ``crosstube_model.optimum_problem``).

The specification is the thesis's own problem (``problems.crosstube_sea.build()``): its variables,
bounds, objective (max SEA) and limits (m_ct <= 9.06 kg, delta_max <= 0.350 m, n_max <= 3.5). Only
names, senses and limits are taken from it; the responses come from the simulator.
"""
from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np

import optdesign as od

from . import crosstube_model as cm
from . import crosstube_sea

THESIS_OPT_MM = crosstube_sea.THESIS["x_mm"]          # Table 3.2
#: Sec. 3.7.1, as printed (%): R^2 and R^2-adj of the first-round quadratic fits
THESIS_FITS = {"SEA": ("94.86", "88.86"), "delta_max": ("96.67", "92.78"), "n_max": ("99.88", "99.74")}
TABLE_3_4 = {"Ke": "179113", "Ki": "47397"}           # N/m, the optimum gear (ABAQUS static test)
TABLE_3_4_REDUCTION = {"Ke": "31.6", "Ki": "25.8"}    # %, the optimum gear's stiffness below the baseline's
FIG_3_13_INTERCEPT = "13500"                          # N, the inelastic line F = 47397 delta + 13500 (Fig. 3.13)
#: Eq. (3.30), the cubic fit of the optimum gear's static curve: delta^3, delta^2, delta coefficients [N/m^k]
EQ_3_30 = ("691093", "-663521", "229377")
FIG_3_13_RANGE = 0.35                                 # m, the deflection axis of Fig. 3.13 (the fit's range)
#: Sec. 3.9, as printed: the optimum against the baseline, both ABAQUS; each percentage is computed from the
#: rounded values the text prints beside it (e.g. "97.4 % ... (341 out of 350 mm)")
SEC_3_9 = {"stroke_increase_mm": "84", "stroke_increase_pct": "32.7", "stroke_share_pct": "97.4",
           "accel_baseline": "21", "accel_optimum": "15.2", "accel_reduction_pct": "27.6",
           "n_reduction_pct": "18", "sea_increase_pct": "35"}
UNITS = {"SEA": ("J/kg", 1.0), "mass": ("kg", 1.0), "delta_max": ("mm", 1000.0), "n_max": ("g", 1.0)}


def run_pipeline(calibration: dict | None = None, executor=None, constraint_tolerance: float = 1e-4, **kw):
    """Calibrate (if needed) and run the surrogate optimisation; returns (calibration, SurrogateResult)."""
    cal = calibration or cm.calibrate()
    sim = cm.CrosstubeSimulator(cal["theta"])
    res = od.surrogate_optimize(crosstube_sea.build(), sim, executor=executor,
                                constraint_tolerance=constraint_tolerance, **kw)
    return cal, res


def _parity_calibration(cal, path):
    new_figure, save_figure = od.plotting.new_figure, od.plotting.save_figure
    fig, axes = new_figure(1, 3, size=(11, 3.8))
    spec = (("delta_max", "delta", 1000, "delta_max, mm"), ("n_max", "n", 1, "n_max, g"), ("SEA", "sea", 1, "SEA, J/kg"))
    for ax, (key, ekey, fac, label) in zip(axes, spec):
        t = np.array([r["thesis"][key] for r in cal["rows"]]) * fac
        m = np.array([r["model"][key] for r in cal["rows"]]) * fac
        ax.plot(t[1:], m[1:], "o", label="Table 3.1 FE rows")
        ax.plot(t[:1], m[:1], "s", color="C3", label="baseline (Sec. 2.6)")
        lo, hi = min(t.min(), m.min()), max(t.max(), m.max())
        ax.plot([lo, hi], [lo, hi], "k--", lw=1)
        ax.plot([lo, hi], [0.9 * lo, 0.9 * hi], "k:", lw=0.8)
        ax.plot([lo, hi], [1.1 * lo, 1.1 * hi], "k:", lw=0.8)
        ax.set_xlabel(f"thesis FE {label}")
        ax.set_ylabel(f"reduced-order model {label}")
        ax.set_title(f"median |error| {100 * cal['median_abs_error'][ekey]:.1f} %", fontsize=9)
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=8)
    return save_figure(fig, path)


def _sea_vs_x2(res, sim, path):
    """Fig. 3.3: SEA versus the aft wall thickness x2, the others at the optimum."""
    new_figure, save_figure = od.plotting.new_figure, od.plotting.save_figure
    x2 = np.linspace(0.002, 0.008, 25)
    xs = res.best.x
    X = np.array([[xs["x1"], v, xs["x3"], xs["x4"]] for v in x2])
    global_fit = res.round_surfaces[0]["SEA"].predict(X)
    simulated = np.array([sim(dict(zip(cm.VARIABLES, row)))["SEA"] for row in X])
    thesis = np.array([crosstube_sea.surfaces(*row)[0] for row in X])
    fig, ax = new_figure()
    ax.plot(x2 * 1000, simulated, "C3o-", ms=3, label="reduced-order simulator (ABAQUS stand-in)")
    ax.plot(x2 * 1000, global_fit, "C0-", label="RSM, first BBD round")
    ax.plot(x2 * 1000, thesis, "k--", lw=1, label="thesis RSM Eq. (3.14)")
    ax.set_xlabel("aft crosstube thickness x2, mm")
    ax.set_ylabel("SEA, J/kg")
    ax.set_title("SEA vs x2 at the optimum (Fig. 3.3)", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return save_figure(fig, path), {"x2_mm": (x2 * 1000).tolist(), "simulator": simulated.tolist(),
                                    "rsm_round0": np.asarray(global_fit).tolist()}


def _force_deflection(sim, x_opt, path):
    """Figs. 2.3 and 3.13: static force-deflection of the baseline and optimum gears."""
    new_figure, save_figure = od.plotting.new_figure, od.plotting.save_figure
    d = np.linspace(0, 0.35, 71)
    fig, ax = new_figure()
    for x, label, color, eq, bil in ((cm.BASELINE, "baseline", "C0", cm.eq_2_18, cm.BASELINE_STATIC),
                                     (x_opt, "optimum", "C3", cm.eq_3_30, cm.OPTIMUM_STATIC)):
        ax.plot(d, sim.static_curve(x, d) / 1000, "-", color=color, lw=2, label=f"{label}: reduced-order model")
        ax.plot(d, eq(d) / 1000, ":", color=color, label=f"{label}: thesis non-linear fit")
        f_bil = np.where(d <= bil["dy"], bil["Ke"] * d, bil["Ke"] * bil["dy"] + bil["Ki"] * (d - bil["dy"]))
        ax.plot(d, f_bil / 1000, "--", color=color, lw=0.8, label=f"{label}: thesis bilinear")
    ax.set_xlabel("C.G. displacement, m")
    ax.set_ylabel("force, kN")
    ax.set_title("static force-deflection (Figs. 2.3, 3.13)", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    return save_figure(fig, path)


def _accuracy_why(key: str) -> str:
    return f"the calibrated model's stated accuracy, +-{100 * cm.ACCURACY[key]:g} % (crosstube_model.ACCURACY)"


def _loo_tolerance(printed: str, key: str, loo: dict) -> dict:
    """A prediction of the reduced-order model at a design it was not fitted to: the model's largest
    leave-one-out error over the ten FE designs of Table 3.1 (``crosstube_model.leave_one_out``)."""
    err = loo["max_abs_error"][key]
    return od.widen(printed, f"the reduced-order model's largest leave-one-out error of {key} over the ten FE "
                             f"designs of Table 3.1, {100 * err:.1f} %", to=err * abs(float(printed)))


#: the rounding of the baseline's printed 9.06 kg (Table 3.3), relative: it sets ell, so every mass and every
#: mass coefficient carries it
ELL_ROUNDING = 0.005 / 9.06


def _ell_tolerance(printed: str, value: float) -> dict:
    return od.widen(printed, "ell comes from the baseline's printed 9.06 kg (Table 3.3); its rounding (+-0.005 kg) "
                             "carried through ell", by=abs(value) * ELL_ROUNDING)


def _mass_row(source, quantity, printed: str, mass: float, **kw):
    return od.row(source, quantity, printed, mass, **_ell_tolerance(printed, mass), unit="kg", **kw)


def _calibration_rows(cal, loo) -> list:
    """Table 3.1 row by row (mass predicted, the drop responses fitted and predicted with the row left out of the
    fit), the baseline and Fig. 2.3."""
    rows = []
    for r, t, out in zip(cal["rows"][1:], cm.TABLE_3_1, loo["rows"]):
        at = "(" + ", ".join(f"{v:g}" for v in t[:4]) + ") mm"
        printed = dict(zip(("mass", "delta_max", "n_max", "SEA"), t[4:]))
        rows.append(_mass_row(r["source"], f"m_ct at {at}", printed["mass"], r["model"]["mass"],
                              note="thin-walled tubes, rho ell pi sum(2 R t - t^2)"))
        rows += [od.row(r["source"], f"{key} at {at}", printed[key], r["model"][key] * UNITS[key][1],
                        cm.ACCURACY[key], relative=True, why=_accuracy_why(key), unit=UNITS[key][0],
                        kind="calibration", basis="least-squares target of the reduced-order model",
                        if_not_ok="calibration residual beyond the stated accuracy")
                 for key in ("delta_max", "n_max", "SEA")]
        # the same design predicted by the model refitted without it: an independent prediction
        rows += [od.row(r["source"], f"{key} at {at}, left out of the calibration", printed[key],
                        out["prediction"][key] * UNITS[key][1], unit=UNITS[key][0],
                        note="the reduced-order model refitted without this design (the baseline, the other nine designs "
                             "and the static curve)"
                             + ("" if out["success"] else "; the refit did not converge"),
                        if_not_ok=f"a reduced-order model (two bilinear tubes) against ABAQUS: "
                                  f"{100 * out['error'][key]:+.1f} %")
                 for key in ("delta_max", "n_max", "SEA")]
    base = cal["rows"][0]
    rows += [od.row("Table 3.3 baseline", f"model {key}", cm.BASELINE_PRINTED[key], base["model"][key] * UNITS[key][1],
                    cm.ACCURACY[key], relative=True, why=_accuracy_why(key), unit=UNITS[key][0], kind="calibration",
                    basis="least-squares target of the reduced-order model (Sec. 2.6 ABAQUS baseline)",
                    if_not_ok="calibration residual beyond the stated accuracy")
             for key in ("delta_max", "n_max", "SEA")]
    rows.append(od.row("Table 3.3 baseline", "model m_ct", cm.BASELINE_PRINTED["mass"], base["model"]["mass"], unit="kg",
                       kind="consistency", basis="ell is chosen to give the baseline's 9.06 kg"))
    for key in ("Ke", "Ki", "dy"):
        thesis = None if key == "dy" else str(int(cal["static"][key]["thesis"]))
        rows.append(od.row("Fig. 2.3 baseline", f"bilinear {key}", thesis, cal["static"][key]["model"],
                           **({"tolerance": 0.0005, "why": "half a unit in the third decimal of the 0.100 m reading",
                               "reference": cal["static"][key]["thesis"]} if key == "dy" else {}),
                           unit="m" if key == "dy" else "N/m", kind="calibration",
                           basis="least-squares target of the reduced-order model"
                                 + (" (0.1 m is read off Fig. 2.3, not printed)" if key == "dy" else ""),
                           if_not_ok="the calibration residual of the static curve (weighed with the drop rows)"))
    return rows


def _fit_rows(fits0, surfaces0) -> list:
    """Sec. 3.7.1: R^2 of the first-round fits and their coefficients against Eqs. (3.14)-(3.17)."""
    fit_note = "a different simulator: the thesis fitted ABAQUS runs, ours the reduced-order model"
    rows = [od.row("Sec. 3.7.1", f"{label} {key}", printed, 100 * fits0[key][attr], unit="%", note=fit_note)
            for key, pair in THESIS_FITS.items() for label, attr, printed in
            (("R2", "r2", pair[0]), ("R2-adj", "r2_adj", pair[1]))]
    for key, printed in crosstube_sea.PRINTED_SURFACES.items():
        coef = surfaces0[key].coefficients
        eq = {"SEA": "3.14", "mass": "3.15", "delta_max": "3.16", "n_max": "3.17"}[key]
        for term, value in printed.items():
            exact = key == "mass" and term in ("x1*x2", "x3*x4", "x2^2", "x4^2")
            rows.append(od.row(f"Eq. ({eq})", f"{key} coefficient of {term}", value, coef[term],
                               **(_ell_tolerance(value, coef[term]) if exact else {}),
                               note="the first-round BBD fit to the " + (
                                   "exact tube mass rho ell pi sum(2 R t - t^2): 2 pi rho ell and -pi rho ell"
                                   if exact else "reduced-order simulator (x in metres)"),
                               if_not_ok=("Eq. (3.15)'s x2^2 coefficient is not half its x1*x2 one (25892.85): "
                                          "the thesis fitted FE masses" if exact else fit_note)))
    return rows


def _optimum_rows(res, sim, x_mm, t33, loo) -> list:
    """Tables 3.2-3.4: our pipeline's optimum; the simulator at the printed optimum (the FE column, Table 3.4)."""
    rows = [od.row("Table 3.2", "pipeline optimum x1", crosstube_sea.PRINTED["table_3_2"]["x_mm"][0], x_mm[0],
                   unit="mm", note="optimum of the calibrated reduced-order model, refined until verified"),
            od.row("Table 3.2", "pipeline optimum x2, x3, x4: largest gap to (2.0, 30.0, 2.0)", None,
                   max(abs(a - b) for a, b in zip(x_mm[1:], THESIS_OPT_MM[1:])), 0.05, reference=0.0, unit="mm",
                   kind="consistency", basis="the lower bounds of x2, x3 and x4 are active", why="half the printed 0.1 mm")]
    for key, c in t33.items():
        u = c["unit"]
        if key == "delta_max":
            rows.append(od.row("Table 3.3", f"optimum {key} meta-model", c["meta"], c["surrogate"], unit=u,
                               kind="consistency", basis="the delta_max constraint is active at our optimum"))
        elif key == "mass":
            rows.append(_mass_row("Table 3.3", "optimum mass meta-model", c["meta"], c["surrogate"],
                                  note="our surrogate at our optimum", if_not_ok="our optimum's x1 is "
                                  f"{x_mm[0]:.2f} mm against 37.6"))
        else:
            rows.append(od.row("Table 3.3", f"optimum {key} meta-model", c["meta"], c["surrogate"],
                               **_loo_tolerance(c["meta"], key, loo), unit=u, note="our surrogate at our optimum",
                               if_not_ok="beyond the model's leave-one-out error"))
        if key == "mass":
            rows.append(_mass_row("Table 3.3", "mass at the printed optimum (FE model column)", c["fe"],
                                  c["at_thesis_optimum"], note="the tube formula at (37.6, 2.0, 30.0, 2.0) mm",
                                  if_not_ok="the thesis's FE mass is 0.7 % above the tube formula (and Eq. 3.15's "
                                            "6.795 kg)"))
        else:
            rows.append(od.row("Table 3.3", f"{key} at the printed optimum (FE model column)", c["fe"],
                               c["at_thesis_optimum"], **_loo_tolerance(c["fe"], key, loo),
                               unit=u, note="reduced-order simulator at (37.6, 2.0, 30.0, 2.0) mm (ABAQUS in the "
                                            "thesis)", if_not_ok="beyond the model's leave-one-out error"))
    x_opt = dict(zip(cm.VARIABLES, (v / 1000 for v in THESIS_OPT_MM)))
    bil, base = sim.bilinear(x_opt), sim.bilinear(cm.BASELINE)
    rows += [od.row("Table 3.4", f"optimum gear {key}", TABLE_3_4[key], bil[key], unit="N/m",
                    note="the model's bilinear idealisation at the printed optimum (not a calibration target)",
                    if_not_ok="the baseline's static curve is fitted to 1.3 %; the optimum's is a prediction")
             for key in ("Ke", "Ki")]
    rows += [od.row("Table 3.4", f"optimum gear {key} reduction from the baseline's", TABLE_3_4_REDUCTION[key],
                    100 * (1 - bil[key] / base[key]), unit="%",
                    note=f"the model's bilinear idealisations, {base[key]:.0f} -> {bil[key]:.0f} N/m",
                    if_not_ok="in the model both stiffnesses scale with the tubes' second moments by one factor, "
                              "so they drop alike; ABAQUS's inelastic stiffness drops less")
             for key in ("Ke", "Ki")]
    rows.append(od.row("Fig. 3.13", "intercept of the optimum gear's inelastic line", FIG_3_13_INTERCEPT,
                       (bil["Ke"] - bil["Ki"]) * bil["dy"], unit="N", note="(Ke - Ki) delta_y of the model's bilinear "
                       "idealisation at the printed optimum", if_not_ok="follows from Ke, Ki and delta_y"))
    d = np.linspace(0.0, FIG_3_13_RANGE, 71)
    cubic = np.linalg.lstsq(np.column_stack([d**3, d**2, d]), sim.static_curve(x_opt, d), rcond=None)[0]
    rows += [od.row("Eq. (3.30)", f"optimum gear static curve, coefficient of delta^{3 - j}", EQ_3_30[j], cubic[j],
                    unit=f"N/m^{3 - j}", note="least-squares cubic through 0 of the model's static curve at the printed "
                    f"optimum over 0-{FIG_3_13_RANGE:g} m (the axis of Fig. 3.13; the thesis's fit range is not stated)",
                    if_not_ok="the model's curve is piecewise linear (two bilinear tubes), ABAQUS's smooth")
             for j in range(3)]
    return rows


def _sec_3_9_rows(sim) -> list:
    """Sec. 3.9: stroke, acceleration, load factor and SEA of the printed optimum against the baseline, both
    by the simulator. The tolerances are the print's: carried through a difference or a ratio, the model's
    +-10-15 % accuracy would allow nearly any value, so the note gives it instead."""
    base = sim(cm.BASELINE)
    opt = sim(dict(zip(cm.VARIABLES, (v / 1000 for v in THESIS_OPT_MM))))

    def accel(r):   # Eq. (1.2) solved for A_y: n = (m_e/m)(A_y + g)/g + L
        return (r["n_max"] - cm.LIFT) * cm.G * cm.MASS / r["m_e"] - cm.G

    db, do = 1000 * base["delta_max"], 1000 * opt["delta_max"]
    ab, ao = accel(base), accel(opt)
    miss = "the reduced-order model (calibrated at the baseline, +-10-15 % on each response) does not resolve it"

    def rounded(printed, f, inputs, text):   # the text's rounded inputs carried through its own formula f
        spread = sum(abs(f(*(v + (h if j == i else 0.0) for j, (v, h) in enumerate(inputs)))
                         - f(*(v - (h if j == i else 0.0) for j, (v, h) in enumerate(inputs)))) / 2
                     for i in range(len(inputs)))
        return od.widen(printed, f"the thesis computes it from {text} (Sec. 3.9, Table 3.3): their rounding "
                                 "(half a unit each) carried through", by=spread)

    d341, d257, a21, a152 = (341.0, 0.5), (257.0, 0.5), (21.0, 0.5), (15.2, 0.05)
    rows = [
        od.row("Sec. 3.9", "stroke increase, printed optimum over baseline", SEC_3_9["stroke_increase_mm"], do - db,
               **rounded(SEC_3_9["stroke_increase_mm"], lambda a, b: a - b, [d341, d257], "341 - 257 mm"),
               unit="mm", note=f"simulator: {db:.1f} mm baseline, {do:.1f} mm optimum (ABAQUS 257 and 341)",
               if_not_ok=miss),
        od.row("Sec. 3.9", "stroke increase, printed optimum over baseline (relative)", SEC_3_9["stroke_increase_pct"],
               100 * (do / db - 1), **rounded(SEC_3_9["stroke_increase_pct"], lambda a, b: 100 * (a / b - 1),
                                              [d341, d257], "341 and 257 mm"), unit="%", if_not_ok=miss),
        od.row("Sec. 3.9", "share of the 350 mm stroke used by the printed optimum", SEC_3_9["stroke_share_pct"],
               100 * do / 350.0, **rounded(SEC_3_9["stroke_share_pct"], lambda a: 100 * a / 350.0, [d341],
                                           "341 out of 350 mm"), unit="%", if_not_ok=miss),
        od.row("Sec. 3.9", "peak acceleration, baseline (Eq. 1.2 from n_max and m_e)", SEC_3_9["accel_baseline"], ab,
               unit="m/s^2", if_not_ok=miss),
        od.row("Sec. 3.9", "peak acceleration, printed optimum (Eq. 1.2 from n_max and m_e)", SEC_3_9["accel_optimum"],
               ao, unit="m/s^2", if_not_ok=miss),
        od.row("Sec. 3.9", "peak acceleration reduction", SEC_3_9["accel_reduction_pct"], 100 * (1 - ao / ab),
               **rounded(SEC_3_9["accel_reduction_pct"], lambda a, b: 100 * (1 - b / a), [a21, a152],
                         "21 and 15.2 m/s^2"), unit="%", if_not_ok=miss),
        od.row("Sec. 3.9", "load factor reduction", SEC_3_9["n_reduction_pct"], 100 * (1 - opt["n_max"] / base["n_max"]),
               **rounded(SEC_3_9["n_reduction_pct"], lambda a, b: 100 * (1 - b / a), [(2.68, 0.005), (2.20, 0.005)],
                         "2.68 and 2.20 g"), unit="%", if_not_ok=miss),
        od.row("Sec. 3.9", "SEA increase", SEC_3_9["sea_increase_pct"], 100 * (opt["SEA"] / base["SEA"] - 1),
               **rounded(SEC_3_9["sea_increase_pct"], lambda a, b: 100 * (b / a - 1), [(702.0, 0.5), (948.0, 0.5)],
                         "702 and 948 J/kg"), unit="%", if_not_ok=miss),
    ]
    return rows


BEYOND_BASIS = ("the reduced-order simulator's own optimum: multistart SQP on its exact expressions "
                "(crosstube_model.optimum_problem)")


def _beyond(cal, sim, quadratic, out_dir: Path):
    """Kriging and EGO beside the 27-run quadratic on the same simulator: rows, a table, figures, a summary.

    The same settings with ``quick`` (a quick run is checked against the committed rows)."""
    truth = od.multistart(cm.optimum_problem(cal["theta"]), starts=40, seed=0)
    with warnings.catch_warnings(record=True) as caught:  # cond(R) of the smooth responses: kept in the summary
        warnings.simplefilter("always")
        kriging = od.surrogate_optimize(crosstube_sea.build(), sim, model="kriging", constraint_tolerance=1e-4,
                                        starts=50)
    ego = od.ego(crosstube_sea.build(), sim, budget=40, seed=0, constraint_tolerance=1e-4)
    kriging.save(out_dir / "kriging")
    figures = ego.save(out_dir / "ego")
    sea_star = truth.best.f

    def loo(surface):  # leave-one-out RMSE [J/kg] and Q² (predicted R²) of an SEA surface
        if surface.interpolates:
            return surface.rmse_loo, surface.q2
        return math.sqrt(surface.press / surface.n), surface.r2_pred

    methods = [("quadratic RSM, 27-run BBD + trust-region refinement", len(quadratic.evaluations),
                len(quadratic.evaluations), quadratic.simulator["SEA"], quadratic.verified, loo(quadratic.surfaces["SEA"])),
               ("kriging, the same 27 runs + trust-region refinement", len(kriging.evaluations),
                len(kriging.evaluations), kriging.simulator["SEA"], kriging.verified, loo(kriging.surfaces["SEA"])),
               ("constrained EGO, 9-run LHS + one run per round", ego.calls, ego.best_index + 1, ego.best.f,
                ego.success, loo(ego.models["SEA"]))]
    rows, table = [], []
    for label, calls, to_answer, sea, ok, (rmse, q2) in methods:
        gap = sea / sea_star - 1
        rows.append(od.row("Beyond the thesis", f"{label}: verified SEA", None, sea, 0.01, relative=True,
                           reference=sea_star, unit="J/kg", kind="self-check", basis=BEYOND_BASIS,
                           why="within 1 % of the optimum, the criterion of the EGO benchmarks",
                           note=f"{calls} simulator calls, the answer at call {to_answer}; SEA LOO RMSE {rmse:.3g} J/kg"
                                + (f"; stopped: {ego.stop.split(': ', 1)[-1]}" if label.startswith("constrained EGO")
                                   else ""),
                           if_not_ok=f"{'verified' if ok else 'not verified'} on the simulator, {100 * gap:+.2f} % from "
                                     "its optimum"))
        table.append([label, calls, to_answer, sea, f"{100 * gap:+.3f} %", "yes" if ok else "no", rmse, q2])
    header = ["method", "simulator calls", "answer at call", "verified SEA [J/kg]", "vs. the simulator's optimum",
              "verified", "SEA LOO RMSE [J/kg]", "SEA Q² (LOO)"]
    title = (f"Beyond the thesis: three surrogate strategies on the reduced-order simulator (its optimum "
             f"{sea_star:.2f} J/kg at ({', '.join(f'{1000 * v:.2f}' for v in truth.best.x.values())}) mm)")
    summary = {"simulator_optimum": {"x": truth.best.x, "SEA": sea_star, "success": truth.success},
               "kriging": {"evaluations": len(kriging.evaluations), "simulator": kriging.simulator,
                           "warnings": sorted({str(w.message).split(";")[0] for w in caught}),
                           "verified": kriging.verified, "x": kriging.best.x,
                           "fits_final": kriging.rounds[-1]["fits"]},
               "ego": {"calls": ego.calls, "best_index": ego.best_index, "x": ego.best.x, "SEA": ego.best.f,
                       "constraints": ego.best.constraints, "success": ego.success, "message": ego.message,
                       "models": {k: m.fit_summary() for k, m in ego.models.items()}}}
    return rows, (title, header, table), [p for p in figures if p.name in ("ego_history.png", "kriging_parity_SEA.png")], \
        summary


@od.reproduction("Chapter 3 - surrogate pipeline on the calibrated reduced-order crosstube simulator", order=3.1)
def reproduce(out_dir: Path, quick: bool = False) -> dict:
    """Calibration, surrogate optimisation with verification/refinement, plots and thesis rows."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    cal = cm.calibrate()
    loo = cm.leave_one_out()
    cal_fixed = cm.calibrate("fixed")
    sim = cm.CrosstubeSimulator(cal["theta"])
    _, res = run_pipeline(cal, starts=20 if quick else 50)
    base = cal["rows"][0]                       # the baseline design (Sec. 2.6)
    fits0 = res.rounds[0]["fits"]               # first-round fits: the thesis's BBD + quadratic
    x_mm = [1000 * res.best.x[k] for k in cm.VARIABLES]
    sim_opt, sur_opt = res.simulator, res.surrogate
    printed = crosstube_sea.PRINTED["table_3_3"]
    thesis_x = dict(zip(cm.VARIABLES, (v / 1000 for v in THESIS_OPT_MM)))
    at_thesis = sim(thesis_x)                   # the simulator at the printed optimum (Table 3.3 FE column)
    t33 = {key: {"unit": UNITS[key][0], "meta": printed[key][1], "fe": printed[key][2],
                 "surrogate": sur_opt[key] * UNITS[key][1], "simulator": sim_opt[key] * UNITS[key][1],
                 "at_thesis_optimum": at_thesis[key] * UNITS[key][1]} for key in UNITS}
    bil = sim.bilinear(res.best.x)
    dist_mm = float(np.linalg.norm(np.array(x_mm) - np.array(THESIS_OPT_MM)))
    rel_sea = abs(sur_opt["SEA"] / sim_opt["SEA"] - 1)
    figures = [_parity_calibration(cal, out_dir / "calibration_parity.png"),
               *(s.plot_predicted(out_dir / f"rsm_parity_{name}.png", actual="simulator", predicted="quadratic RSM")
                 for name, s in res.round_surfaces[0].items())]
    p, fig33 = _sea_vs_x2(res, sim, out_dir / "fig_3_3_sea_vs_x2.png")
    figures += [p, _force_deflection(sim, res.best.x, out_dir / "force_deflection.png")]
    res.save(out_dir)

    beyond_rows, beyond_table, beyond_figures, beyond = _beyond(cal, sim, res, out_dir)
    figures += beyond_figures
    rows = [*_calibration_rows(cal, loo), *_fit_rows(fits0, res.round_surfaces[0]),
            *_optimum_rows(res, sim, x_mm, t33, loo), *_sec_3_9_rows(sim), *beyond_rows]
    summary = {
        "calibration": {"rows": cal["rows"], "median_abs_error": cal["median_abs_error"], "theta": cal["theta"],
                        "rms": cal["rms"], "static": cal["static"], "eq_2_18_rms_rel": cal["eq_2_18_rms_rel"],
                        "hardening_tangent_ratio": cal["hardening_tangent_ratio"],
                        "fixed_effective_mass": {"median_abs_error": cal_fixed["median_abs_error"],
                                                 "theta": cal_fixed["theta"]}},
        "leave_one_out": loo,
        "fits": {k: {"r2": v["r2"], "r2_adj": v["r2_adj"], "r2_pred": v["r2_pred"], "terms": v["terms"],
                     "term_names": v["term_names"]} for k, v in fits0.items()},
        "fits_final": {k: {"r2": v["r2"], "r2_adj": v["r2_adj"], "r2_pred": v["r2_pred"], "terms": v["terms"]}
                       for k, v in res.rounds[-1]["fits"].items()},
        "rounds": res.rounds,
        "optimum": {"x": res.best.x, "x_mm": dict(zip(cm.VARIABLES, x_mm)), "f": res.best.f},
        "verification": {"surrogate": sur_opt, "simulator": sim_opt, "verified": res.verified,
                         "rel_error_SEA": rel_sea, "message": res.message},
        "thesis": {"x": dict(zip(cm.VARIABLES, [v / 1000 for v in THESIS_OPT_MM])), "x_mm": list(THESIS_OPT_MM),
                   "SEA": crosstube_sea.THESIS["SEA"]},
        "distance_from_thesis_mm": dist_mm,
        "optimum_gear_bilinear": bil,
        "evaluations": len(res.evaluations), "failed_evaluations": len(res.failures),
        "fig_3_3": fig33,
    }
    summary["at_thesis_optimum"] = at_thesis
    summary["beyond_the_thesis"] = beyond
    summary["optimum_gear_bilinear_at_thesis_optimum"] = sim.bilinear(thesis_x)
    text = (f"Reduced-order simulator calibrated to the thesis FE data (median |error| delta "
            f"{100 * cal['median_abs_error']['delta']:.1f} %, n {100 * cal['median_abs_error']['n']:.1f} %, "
            f"SEA {100 * cal['median_abs_error']['sea']:.1f} %). `od.surrogate_optimize`: {len(res.rounds)} rounds, "
            f"{len(res.evaluations)} simulator runs; optimum ({', '.join(f'{v:.2f}' for v in x_mm)}) mm, "
            f"{dist_mm:.2f} mm from the thesis's (37.6, 2.0, 30.0, 2.0); SEA surrogate {sur_opt['SEA']:.1f}, "
            f"simulator {sim_opt['SEA']:.1f} J/kg ({100 * rel_sea:.2f} %), "
            f"{'feasible' if sim_opt['feasible'] else 'INFEASIBLE'} on the simulator. Beyond the thesis, kriging "
            f"models of the same runs and constrained EGO on the same simulator: see the table below "
            f"(the rows 'Beyond the thesis' are self-checks against the simulator's own optimum).")
    return {"rows": rows, "summary": summary, "figures": [str(f) for f in figures], "text": text,
            "tables": [beyond_table]}


