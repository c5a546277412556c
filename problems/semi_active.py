"""Semi-active control of the SDOF helicopter with four bi-fold MREAs (thesis Chapter 6).

Inverse model (Section 6.3.2): sink rate v0 -> optimum Bi_c (Chapter 5 root) -> yield force per
MREA f_y = Bi c_e,all v0 / 4 (Table 6.1, DIGEST Ch. 6) -> current, by inverting the yield-force fit
of Fig. 4.22:

    Eq. (4.41) FEMM:      F_tau = 0.0543 I³ - 2.2634 I² + 10.684 I + 0.0443   [kN, I in A]
    Eq. (4.40) analytic:  F_tau = -0.7408 I³ + 3.1233 I² + 2.2031 I + 0.0443

Eq. (4.41) is used as the thesis evaluated it, with the linear coefficient 10.684 (printed 10.864;
``mrea_bifold.FEMM_FIT``): it peaks at 2.6 A (Section 4.9: "almost plateau ... starting from current
I = 2.6 A") and gives the thesis's currents from its forces. The analytic curve saturates at 3.0 A;
those are the upper current bounds. Both cubics
are monotone on [0, I_sat], so the inverse is unique. A yield force above F(I_sat) is beyond the
damper's capability; one below F(0) = 44.3 N needs no field (I = 0).

``semi-active`` is one root problem: the three Bingham equations plus F_tau(I_c) = f_yc and
F_tau(I_r) = f_yr with I in [0, I_sat]; a sweep of it over v0 gives Eqs. (6.4)/(6.5), and its
implicit sensitivities give dI_c/dv0. The rebound yield force is independent of v0 (the rebound
starts at rest at x̄ = -1 whatever the sink rate, Section 6.2), hence the constant rebound current
of Eqs. (6.6)/(6.7).
"""
from __future__ import annotations

import functools
import math
from pathlib import Path

import casadi as ca
import numpy as np

import optdesign as od
from problems import mrea_bifold as mrea
from problems import sdof_landing as sdof
from problems.mrea_bifold import yield_force_fit as yield_force  # Eqs. (4.40)/(4.41), N at I [A]

THESIS = {
    # Table 6.1 per MREA at v0 = 4.5 m/s, L = 1: current [A], yield force [N], desired stroking load [N]
    "table_6_1": {("G", "compression"): (1.59, 11523.7, 21842.2), ("G", "rebound"): (0.83, 7373.6, 17692.1),
                  ("H", "compression"): (2.187, 13153.0, 23471.5), ("H", "rebound"): (0.6, 5350.0, 15668.5)},
    "F_off": 10318.5,                                           # N per MREA at 4.5 m/s (Section 5.7.4, 6.3.2)
    "eq_6_4": (0.748, -4.5532, 6.9293),                         # G: I = a v0² + b v0 + c
    "eq_6_5": (0.7546, -4.2406, 5.9731),                        # H
    "eq_6_6": 0.8285, "eq_6_7": 0.5922,                         # rebound currents [A]
    "peak_accel": {"A": 60.0, "G": 56.0},                       # m/s², Section 6.3.2 (Figs. 6.5/6.6)
}
#: the same numbers as printed (their digits set the report's tolerances)
PRINTED = {
    "table_6_1": {("G", "compression"): ("1.59", "11523.7", "21842.2"), ("G", "rebound"): ("0.83", "7373.6", "17692.1"),
                  ("H", "compression"): ("2.187", "13153.0", "23471.5"), ("H", "rebound"): ("0.6", "5350", "15668.5")},
    "F_off": "10318.5",
    "eq_6_4": ("0.748", "-4.5532", "6.9293"), "eq_6_5": ("0.7546", "-4.2406", "5.9731"),
    "eq_6_6": "0.8285", "eq_6_7": "0.5922",
    "peak_accel": {"A": "60", "G": "56"}, "passive_reduction": "8",      # m/s^2; % (Sec. 6.3.2, "~8 %")
    "sec_5_7_4": {"F_max": "13476.5", "D": "2.31", "Bi_max": "1.31"},     # N at 2.6 A; Sec. 5.7.4
}
#: the sink rates of Fig. 6.4 (its markers) at which Eqs. (6.4)/(6.5) were fitted
FIG_6_4_V0 = (3.0, 3.5, 4.0, 4.5)


# -- the inverse model and the closed loop -----------------------------------------------------
def saturation_current(model: str = "femm") -> float:
    """Highest current of the yield-force fit (2.6 A FEMM, 3.0 A analytic; see mrea_bifold.CONTROL_LIMIT)."""
    return mrea.current_range(model)[1]


def control_current(force: float, model: str = "femm") -> tuple[float, str]:
    """Current [A] for the yield force ``force`` [N] per MREA, with the controller's status.

    Returns ``(current, status)``: ``"ok"``; ``"field-off"`` (force at or below F(0) = 44.3 N:
    I = 0); or ``"saturated"`` (force above F(I_sat): the current is capped at I_sat and the force
    is beyond the damper's capability). The inversion itself is
    :func:`problems.mrea_bifold.current_for_yield_force`.
    """
    force = float(force)
    if not math.isfinite(force):
        raise od.InputError(f"yield force must be a finite number of newtons, got {force!r}")
    i_sat = saturation_current(model)
    if force <= float(yield_force(0.0, model)):
        return 0.0, "field-off"
    if force > float(yield_force(i_sat, model)):
        return i_sat, "saturated"
    return float(mrea.current_for_yield_force(force, model)), "ok"


@functools.lru_cache(maxsize=1)
def _bingham() -> od.Problem:
    """The Chapter 5 root problem, built and compiled once for every inverse-model call."""
    return sdof.build_bingham()


def inverse_model(v0: float, design: str = "G", L: float = 1.0, model: str = "femm") -> dict:
    """Sink rate -> Bi_c, Bi_r -> yield forces -> currents, with the saturation status."""
    if design not in sdof.DESIGNS:
        raise od.InputError(f"design must be 'G' or 'H', got {design!r}")
    r = od.solve_root(_bingham(), params={**sdof.DESIGNS[design], "v0": v0, "L": L})
    if not r.success:
        return {"success": False, "message": r.message}
    fc, fr = r.outputs["Fy_c_damper"], r.outputs["Fy_r_damper"]
    ic, sc = control_current(fc, model)
    ir, sr = control_current(fr, model)
    return {"success": True, "Bi_c": r.x["Bi_c"], "Bi_r": r.x["Bi_r"], "t_c": r.x["t_c"], "Fy_c": fc, "Fy_r": fr,
            "F_off": r.outputs["F_off_damper"], "I_c": ic, "I_c_status": sc, "I_r": ir, "I_r_status": sr,
            "F_max": float(yield_force(saturation_current(model), model))}


def simulate(kind: str, design: str = "G", v0: float = 4.5, L: float = 1.0, t_end: float = 2.5, n: int = 1001,
             zeta: float | None = None, model: str = "femm", eps: float = 1e-3) -> dict:
    """Dimensional time history of the SDOF helicopter (Eq. 6.2), CVODES.

    ``kind``: ``"undamped"`` (configuration A/B), ``"passive"`` (viscous EA with damping ratio
    ``zeta``) or ``"mrea"`` (c_e,all plus the controlled yield force: the current I_c from the
    inverse model at touchdown while the piston compresses, switched to I_r at the stroke reversal;
    sgn(v) smoothed as tanh(v/eps)).
    """
    k, m = sdof.DESIGNS[design]["k"], sdof.TABLE_5_1["m"]
    c_all = sdof.TABLE_5_1["c"]
    x, v = ca.MX.sym("x"), ca.MX.sym("v")
    fy_c = fy_r = 0.0
    info: dict = {}
    if kind == "undamped":
        c = 0.0
    elif kind == "passive":
        if zeta is None:
            raise od.InputError("a passive simulation needs zeta (the viscous damping ratio)")
        c = 2 * zeta * math.sqrt(k * m)
    elif kind == "mrea":
        c = c_all
        info = inverse_model(v0, design, L, model)
        if not info.get("success"):
            raise od.InputError(f"no optimum Bingham numbers at v0 = {v0}: {info.get('message')}")
        # the controller applies the currents; the force is whatever the fit gives at that current
        fy_c = sdof.N_DAMPERS * yield_force(info["I_c"], model)
        fy_r = sdof.N_DAMPERS * yield_force(info["I_r"], model)
    else:
        raise od.InputError(f"kind must be 'undamped', 'passive' or 'mrea', got {kind!r}")
    fy = ca.if_else(v < 0, fy_c, fy_r) * ca.tanh(v / eps)
    acc = -(c * v + k * x + fy + m * sdof.GRAVITY * (1 - L)) / m          # Eq. (6.2)
    t = np.linspace(0, t_end, n)
    F = ca.integrator("sdof", "cvodes", {"x": ca.vertcat(x, v), "ode": ca.vertcat(v, acc)}, 0.0, list(t[1:]),
                      {"abstol": 1e-10, "reltol": 1e-9, "max_num_steps": 100000})
    xs = np.hstack([[[0.0], [-v0]], np.asarray(F(x0=[0.0, -v0])["xf"], float)])
    xv, vv = xs
    a = -(c * vv + k * xv + np.where(vv < 0, fy_c, fy_r) * np.tanh(vv / eps) + m * sdof.GRAVITY * (1 - L)) / m
    return {"t": t, "x": xv, "v": vv, "a": a, "info": info}


def _cycle_metrics(sim: dict, S: float) -> dict:
    t, x, v = sim["t"], sim["x"], sim["v"]
    # end of the first cycle: the first rest after the first upward motion
    up = np.flatnonzero(v > 1e-6)
    after = up[0] if up.size else len(v) - 1
    down = np.flatnonzero(v[after:] <= 1e-6)
    end = after + (down[0] if down.size else len(v) - 1 - after)
    tail = slice(end, None)
    return {"x_min": float(x.min()), "stroke_ratio": float(-x.min() / S), "a_peak": float(np.max(np.abs(sim["a"]))),
            "t_cycle": float(t[min(end, len(t) - 1)]), "x_after_cycle": float(x[min(end, len(t) - 1)]),
            "oscillation_after_cycle": float(np.ptp(x[tail])) if end < len(x) else 0.0}


# -- the problem ---------------------------------------------------------------------------------
def build(model: str = "femm") -> od.Problem:
    """Inverse model as one root problem: Bingham numbers and the two currents (Section 6.3.2).

    ``model`` (structural) picks the yield-force fit: ``"femm"`` (Eq. 4.41) or ``"analytic"`` (Eq. 4.40);
    the SDOF quantities of Table 5.1 are declared parameters (the baseline gear by default).
    """
    i_sat = saturation_current(model)
    p = od.Problem("semi-active", description="semi-active inverse model: sink rate -> optimum Bingham "
                   f"numbers -> yield forces -> MREA currents (Eq. {'4.41 FEMM' if model == 'femm' else '4.40'}, "
                   "thesis Ch. 6)")
    s = sdof.declare_bingham(p)
    I_c = p.variable("I_c", lower=0.0, upper=i_sat, unit="A", label="compression current (set at touchdown)")
    I_r = p.variable("I_r", lower=0.0, upper=i_sat, unit="A", label="rebound current (set at stroke reversal)")
    f_off = s["c"] * s["v0"] / sdof.N_DAMPERS
    # residuals in units of the field-off force per damper, so they are O(1) like the others
    p.equation((yield_force(I_c, model) - s["Bi_c"] * f_off) / f_off == 0, name="compression_force")
    p.equation((yield_force(I_r, model) - s["Bi_r"] * f_off) / f_off == 0, name="rebound_force")
    p.output("stroking_load_c", f_off + s["Bi_c"] * f_off, unit="N")   # Table 6.1 desired stroking load
    p.output("stroking_load_r", f_off + s["Bi_r"] * f_off, unit="N")
    p.metadata.update(thesis=THESIS, guess={**sdof.BINGHAM_GUESS, "I_c": 1.0, "I_r": 0.7}, model=model)
    return p


# -- the chapter ---------------------------------------------------------------------------------
#: the designs of Chapter 6 and their thesis equations: (design, compression-current fit, rebound current)
CURRENT_EQUATIONS = (("G", "eq_6_4", "eq_6_6"), ("H", "eq_6_5", "eq_6_7"))


def _table_6_1() -> dict:
    """Table 6.1 from the inverse model at 4.5 m/s: per (design, stroke) the force, current and their notes."""
    out = {}
    h44 = inverse_model(4.4, "H")
    for d in ("G", "H"):
        inv = inverse_model(4.5, d)
        for stroke, F, I, status in (("compression", inv["Fy_c"], inv["I_c"], inv["I_c_status"]),
                                     ("rebound", inv["Fy_r"], inv["I_r"], inv["I_r_status"])):
            thesis_F = THESIS["table_6_1"][(d, stroke)][1]
            # the note of a force that misses the thesis: two readings that come near the printed 13153 N
            force_note = (f"the printed 13153 N is {thesis_F / inv['F_off']:.4f} x F_off, not Table 5.3's Bi_c° = "
                          f"{inv['Bi_c']:.4f} ({F:.1f} N); near it: Eq. (4.41) as printed at 2.0 A "
                          f"({float(yield_force(2.0, 'femm-printed')):.1f} N) and H's Bi_c° at 4.4 m/s times the 4.5 m/s "
                          f"field-off force ({h44['Bi_c'] * inv['F_off']:.1f} N)"
                          if (d, stroke) == ("H", "compression") else "")
            # the thesis carries Bi° at Table 5.3's 4 decimals (11523.7 N = 1.1168 x 10318.5 N): so do we
            bi = round(inv["Bi_c" if stroke == "compression" else "Bi_r"], 4)
            F4 = bi * inv["F_off"]
            I4 = I if status == "saturated" else float(mrea.current_for_yield_force(F4)) if F4 > 0 else 0.0
            out[(d, stroke)] = {"inverse": inv, "F": F, "I": I, "status": status, "force_note": force_note,
                                "Bi_rounded": bi, "F_rounded": F4, "I_rounded": I4}
    return out


def _current_sweep(sa: od.Problem, d: str, eq: str, v0s, csv_path) -> dict:
    """Eq. (6.4)/(6.5) and the rebound current: one sweep of the semi-active root problem over v0."""
    sw = od.sweep(sa, {"v0": v0s}, params=sdof.DESIGNS[d])
    sw.to_csv(csv_path)
    ok = sw.point_success
    Ic, Ir, vv = sw.column("I_c"), sw.column("I_r"), sw.column("v0")
    fit = np.polyval(THESIS[eq], v0s)
    band = (vv >= 3.5 - 1e-9) & ok
    err = float(np.max(np.abs(Ic[band] - fit[band]))) if band.any() else float("nan")
    # failed points: saturated (above I_sat) or field-off (Bi_c <= 0: I = 0), from the inverse model
    reasons = {float(v): inverse_model(float(v), d)["I_c_status"] for v in vv[~ok]}
    v_worst = float(vv[band][np.argmax(np.abs(Ic[band] - fit[band]))]) if band.any() else float("nan")
    return {"sweep": sw, "ok": ok, "I_c": Ic, "I_r": Ir, "v0": vv, "max_fit_gap": err, "v_worst": v_worst,
            "reasons": reasons, "I_r_solved": Ir[ok]}


@od.reproduction("Chapter 6 - semi-active control of the MREA landing gear", order=6)
def reproduce(out_dir: Path, quick: bool = False) -> dict:
    """Table 6.1, Eqs. (6.4)-(6.7), Fig. 6.4 and the closed-loop simulations of Figs. 6.5/6.6."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    t61 = _table_6_1()
    v0s = np.linspace(3.0, 4.5, 7 if quick else 16)
    sa = build()
    currents = {d: _current_sweep(sa, d, eq, v0s, out_dir / f"current_sweep_{d}.csv") for d, eq, _ in CURRENT_EQUATIONS}
    # Figs. 6.5/6.6: closed-loop simulation of G against the undamped and passive designs
    z_min = od.solve(sdof.build_passive_ea(), x0={"zeta": 0.3}).x["zeta"]
    z_full = od.solve_root(sdof.build_passive_ea_stroke()).x["zeta"]
    sims = {"undamped (A)": simulate("undamped"),
            f"passive, min. accel. (C, ζ={z_min:.3f})": simulate("passive", zeta=z_min),
            f"passive, full stroke (D, ζ={z_full:.3f})": simulate("passive", zeta=z_full),
            "bi-fold MREA (G)": simulate("mrea")}
    S = sdof.TABLE_5_1["S"]
    metrics = {k: _cycle_metrics(v, S) for k, v in sims.items()}
    g = metrics["bi-fold MREA (G)"]
    figures = [_current_figure(currents, out_dir / "fig_6_4_current.png"),
               _simulation_figure(sims, S, out_dir / "fig_6_5_6_simulation.png")]

    P = PRINTED
    fits, fits_rounded = _thesis_grid_fits(), _thesis_grid_fits(rounded=True)
    off3 = {d: inverse_model(3.0, d) for d in ("G", "H")}
    f_off = t61[("G", "compression")]["inverse"]["F_off"]
    f_max = float(yield_force(saturation_current("femm")))
    h8884 = od.solve_root(_bingham(), params={**sdof.DESIGNS["H"], "c": 8884.0})
    i_67 = mrea.current_for_yield_force(h8884.x["Bi_r"] * f_off)
    a_und, a_full = metrics["undamped (A)"]["a_peak"], next(v["a_peak"] for k, v in metrics.items() if "full" in k)
    fit_note = "Eq. (4.41) as the thesis used it (linear coefficient 10.684, finding c)"

    rows = [
        od.row("Sec. 6.3.2", "field-off force per MREA at 4.5 m/s", P["F_off"], f_off, unit="N", kind="consistency",
               basis="c_e,all v0 / 4 = 9172 x 4.5 / 4 (Table 5.1), an input read back"),
        *(r for (d, stroke), c in t61.items() for r in (
            od.row("Table 6.1", f"{d} {stroke} yield force per MREA", P["table_6_1"][(d, stroke)][1], c["F_rounded"],
                   unit="N", note=f"our Bi° rounded to Table 5.3's 4 decimals ({c['Bi_rounded']:.4f}, as the thesis "
                   f"carries it) x the field-off force; unrounded {c['F']:.2f} N", if_not_ok=c["force_note"]),
            od.row("Table 6.1", f"{d} {stroke} desired stroking load", P["table_6_1"][(d, stroke)][2],
                   float(P["F_off"]) + float(P["table_6_1"][(d, stroke)][1]), unit="N", kind="consistency",
                   basis="the field-off force plus the printed yield force, the thesis's own numbers"),
            od.row("Table 6.1", f"{d} {stroke} current", P["table_6_1"][(d, stroke)][0], None, unit="A",
                   note=f"beyond the damper's capability: {c['F']:.0f} N needed, the FEMM fit gives at most "
                        f"{c['inverse']['F_max']:.1f} N at 2.6 A (Sec. 5.7.4 says so of the text's Bi_c° = 1.4186)")
            if c["status"] == "saturated" else
            od.row("Table 6.1", f"{d} {stroke} current", P["table_6_1"][(d, stroke)][0], c["I_rounded"], unit="A",
                   note=f"{fit_note}, inverted at the force row's force", if_not_ok="follows from the force row"),
            od.row("Table 6.1", f"{d} {stroke} current for the printed yield force", P["table_6_1"][(d, stroke)][0],
                   mrea.current_for_yield_force(float(P["table_6_1"][(d, stroke)][1])), unit="A", kind="consistency",
                   basis=f"{fit_note} inverted at the printed force"))),
        *(od.row(f"Eq. ({eq[3:].replace('_', '.')})", f"{d}: compression current fit, coefficient of v0^{2 - j}",
                 P[eq][j], fits[d][j], unit="A", note=f"least squares through the inverse model's currents at "
                 f"v0 = 3, 3.5, 4, 4.5 m/s (the markers of Fig. 6.4), {fit_note}",
                 **({"kind": "consistency", "basis": "at 4.5 m/s H is beyond capability: the fit takes Table 6.1's "
                     "2.187 A there"} if d == "H" else {}),
                 if_not_ok="the currents at 3.5 and 4 m/s are not printed; the fit matches to 1e-3 (with Bi_c° "
                           "rounded to 4 decimals first, as Table 6.1 carries it: "
                           f"{fits_rounded[d][j]:.5f}, so the rounding does not explain the last digit)")
          for d, eq, _ in CURRENT_EQUATIONS for j in range(3)),
        od.row("Eq. (6.5)", "H: compression current at 4.5 m/s from the fit", P["table_6_1"][("H", "compression")][0],
               float(np.polyval(THESIS["eq_6_5"], 4.5)), unit="A", kind="consistency",
               basis="Eq. (6.5) evaluated at 4.5 m/s",
               if_not_ok="a least-squares quadratic need not pass through its end point (finding d)"),
        *(r for d, eq, eq_r in CURRENT_EQUATIONS for c in [currents[d]] for r in (
            od.row(f"Eq. ({eq_r[3:].replace('_', '.')})", f"{d}: rebound current (constant over v0)", P[eq_r],
                   t61[(d, "rebound")]["I_rounded"], unit="A",
                   note=f"{fit_note}, at Table 6.1's rebound force (Bi_r° at 4 decimals); the sweep's unrounded "
                        f"current is {float(np.mean(c['I_r_solved'])):.6f} A at every v0", if_not_ok=f"{float(i_67):.4f} A is the current for the c_e,all = 8884 run's Bi_r° "
                   f"= {h8884.x['Bi_r']:.4f} at the 10318.5 N field-off force (like Sec. 5.7.4's 1.4186)"
                   if d == "H" else "differs"),
            od.row(f"Eq. ({eq_r[3:].replace('_', '.')})", f"{d}: spread of the rebound current over v0", None,
                   float(np.ptp(c["I_r_solved"])), 1e-9, reference=0.0, unit="A", kind="self-check",
                   basis="the rebound starts at rest at x̄ = -1 whatever the sink rate (Sec. 6.2)",
                   why="solver tolerance", if_not_ok="rebound current varies with v0"))),
        *(od.row("Sec. 6.3.2", f"{d}: current at 3 m/s (\"the magnetic field is not activated in both model\")", "0",
                 off3[d]["I_c"], 0.0, unit="A", note=f"Bi_c° = {off3[d]['Bi_c']:.4f} at 3 m/s",
                 if_not_ok=f"a positive Bi_c° needs {off3[d]['Fy_c']:.0f} N; Eq. (6.5) itself gives "
                           f"{np.polyval(THESIS['eq_6_5'], 3.0):.3f} A at 3 m/s") for d in ("G", "H")),
        od.row("Sec. 5.7.4", "yield force at 2.6 A from Eq. (4.41)", P["sec_5_7_4"]["F_max"], f_max, unit="N",
               kind="consistency", basis=fit_note),
        od.row("Sec. 5.7.4", "dynamic range at 4.5 m/s and 2.6 A", P["sec_5_7_4"]["D"], 1 + f_max / f_off,
               kind="consistency", basis="1 + F(2.6 A) / the 10318.5 N field-off force"),
        od.row("Sec. 5.7.4", "largest Bingham number the MREA reaches at 4.5 m/s", P["sec_5_7_4"]["Bi_max"],
               f_max / f_off, kind="consistency", basis="F(2.6 A) / the 10318.5 N field-off force"),
        od.row("Sec. 6.3.2", "G closed loop: stroke used / S (soft landing)", None, g["stroke_ratio"], 0.01,
               reference=1.0, kind="self-check", basis="the inverse model's currents re-simulated on the same linear "
               "model give full stroke", why="tanh(v/1e-3) for sgn(v) and a 2.5 ms output grid",
               if_not_ok="does not reach the full stroke"),
        od.row("Sec. 6.3.2", "G closed loop: position after one cycle", None, g["x_after_cycle"], 0.002, reference=0.0,
               unit="m", kind="self-check", basis="... and return to equilibrium after one cycle",
               why="tanh(v/1e-3) for sgn(v) and a 2.5 ms output grid", if_not_ok="does not return to equilibrium"),
        od.row("Sec. 6.3.2", "G closed loop: motion after the first cycle (peak to peak)", None,
               g["oscillation_after_cycle"], 0.002, reference=0.0, unit="m", kind="self-check",
               basis="... and stay there", why="tanh(v/1e-3) for sgn(v) and a 2.5 ms output grid",
               if_not_ok="rebound oscillation remains"),
        od.row("Sec. 6.3.2", "peak acceleration, undamped (A)", P["peak_accel"]["A"], a_und, unit="m/s^2",
               if_not_ok="v0 ωn = 59.27 m/s^2; Sec. 5.7.1 prints 59.23 for the same design"),
        od.row("Sec. 6.3.2", "peak acceleration, bi-fold MREA (G)", P["peak_accel"]["G"], g["a_peak"], unit="m/s^2",
               if_not_ok="the thesis's own Table 5.4 peak 1.68 x ωn² S gives 58.3 m/s^2, not 56"),
        od.row("Sec. 6.3.2", "peak acceleration below the undamped design, passive full stroke (D)",
               P["passive_reduction"], 100 * (1 - a_full / a_und), unit="%",
               note="read as (A - D)/A; the MREA's (A - G)/A is "
                    f"{100 * (1 - g['a_peak'] / a_und):.1f} % in ours, 6.7 % in the thesis (60 -> 56)",
               if_not_ok="follows from ζ of design D"),
    ]
    fc = mrea.current_for_yield_force(11523.7, "femm-printed")
    findings = [
        f"(c) The thesis's currents come from Eq. (4.41) with the linear coefficient 10.684, not the printed "
        f"10.864: that cubic peaks at 2.6 A with {f_max:.1f} N (Sec. 5.7.4: 13476.5 N, D = 2.31, Bi_max = 1.31) and "
        f"inverts the Table 6.1 forces to {mrea.current_for_yield_force(11523.7):.3f}, "
        f"{mrea.current_for_yield_force(7373.6):.4f}, {mrea.current_for_yield_force(13153.0):.3f} and "
        f"{mrea.current_for_yield_force(5350.0):.2f} A (printed 1.59, 0.8285, 2.187, 0.6), where the printed cubic "
        f"gives {fc:.3f} A for 11523.7 N; the model now uses 10.684 (G's compression current at 4.5 m/s "
        f"{float(mrea.current_for_yield_force(c_g := t61[('G', 'compression')]['F'], 'femm-printed')):.4f} -> "
        f"{float(mrea.current_for_yield_force(c_g)):.4f} A).",
        f"(d) Eq. (6.5) is the least-squares quadratic through the currents at 3, 3.5, 4 and 4.5 m/s with Table 6.1's "
        f"2.187 A at 4.5 m/s (our inverse model there is beyond capability); it does not pass through that point: at "
        f"4.5 m/s it gives {np.polyval(THESIS['eq_6_5'], 4.5):.3f} A, and the same fit of our currents gives "
        f"({', '.join(f'{c:.4f}' for c in fits['H'])}) against (0.7546, -4.2406, 5.9731).",
    ]

    summary = {
        **{f"table_6_1_{d}": t61[(d, "compression")]["inverse"] for d in ("G", "H")},
        **{f"currents_{d}": {"v0": c["v0"].tolist(), "I_c": c["I_c"].tolist(), "I_r": c["I_r"].tolist(),
                             "success": c["ok"].tolist(), "failed": c["reasons"],
                             "dI_c/dv0": c["sweep"].column("dI_c/dv0").tolist()} for d, c in currents.items()},
        "simulations": metrics,
    }
    a_und = metrics["undamped (A)"]["a_peak"]
    passive_osc = min(metrics[k]["oscillation_after_cycle"] for k in metrics if k.startswith("passive"))
    text = (f"Closed loop (G): stroke {100 * g['stroke_ratio']:.1f} % of S, at rest {1e3 * g['x_after_cycle']:+.2f} mm "
            f"from equilibrium after one cycle ({g['t_cycle']:.2f} s), no motion afterwards "
            f"({1e3 * g['oscillation_after_cycle']:.2f} mm peak to peak); the passive designs keep oscillating "
            f"(>= {1e3 * passive_osc:.0f} mm peak to peak). Peak acceleration {g['a_peak']:.1f} m/s² vs "
            f"{a_und:.1f} undamped.")
    summary["eq_6_4_6_5_on_the_fig_6_4_grid"] = {d: list(map(float, f)) for d, f in fits.items()}
    return {"rows": rows, "summary": summary, "figures": [str(f) for f in figures], "text": text,
            "findings": findings}


def _dF_dI(current, model: str = "femm") -> float:
    """Slope of the yield-force fit [N/A] at ``current``."""
    a3, a2, a1, _ = mrea.FEMM_FIT if model == "femm" else mrea.THESIS["eq_4_40"]
    return 1e3 * (3 * a3 * current**2 + 2 * a2 * current + a1)


def _thesis_grid_fits(rounded: bool = False) -> dict:
    """Eqs. (6.4)/(6.5) refitted: least-squares quadratics of the inverse model's compression currents at the
    sink rates of Fig. 6.4 (field-off points at 0 A); at 4.5 m/s H is beyond capability and takes Table 6.1's
    2.187 A, as the thesis's fit does. ``rounded``: each current for Bi_c° rounded to 4 decimals first, as
    Table 6.1 carries it (11523.7 N = 1.1168 x 10318.5 N)."""
    out = {}
    for d in ("G", "H"):
        currents = []
        for v in FIG_6_4_V0:
            inv = inverse_model(v, d)
            if inv["I_c_status"] == "saturated":
                currents.append(THESIS["table_6_1"][(d, "compression")][0])
            elif rounded and inv["I_c"] > 0:
                currents.append(float(mrea.current_for_yield_force(round(inv["Bi_c"], 4) * inv["F_off"])))
            else:
                currents.append(inv["I_c"])
        out[d] = np.polyfit(FIG_6_4_V0, currents, 2)
    return out


def _current_figure(currents: dict, path):
    """Fig. 6.4: compression current against sink rate, the inverse model beside the thesis fits."""
    fig, ax = od.plotting.new_figure()
    for d, eq, _ in CURRENT_EQUATIONS:
        c = currents[d]
        ok, vv = c["ok"], c["v0"]
        ax.plot(vv[ok], c["I_c"][ok], "o-", label=f"{d}: inverse model (Eq. 4.41)")
        vf = np.linspace(3.0, 4.5, 50)
        ax.plot(vf, np.polyval(THESIS[eq], vf), "--", label=f"{d}: thesis Eq. ({eq[3:].replace('_', '.')})")
        sat = [v for v, st in c["reasons"].items() if st == "saturated"]
        off = [v for v, st in c["reasons"].items() if st != "saturated"]
        if sat:
            ax.plot(sat, [saturation_current("femm")] * len(sat), "x", color="C3", ms=10, mew=2,
                    label=f"{d}: beyond capability (capped at 2.6 A)")
        if off:
            ax.plot(off, [0.0] * len(off), "s", mfc="none", color=ax.lines[-2].get_color(), ms=7,
                    label=f"{d}: field-off suffices (I = 0)")
    ax.set_xlabel("sink rate v0 [m/s]")
    ax.set_ylabel("compression current [A]")
    ax.set_title("Fig. 6.4: current vs sink rate (L = 1)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return od.plotting.save_figure(fig, path)


def _simulation_figure(sims: dict, S: float, path):
    """Figs. 6.5/6.6: displacement and acceleration histories of the closed loop and the passive designs."""
    fig, ax = od.plotting.new_figure(1, 2, size=(12, 4.2))
    for name, sim in sims.items():
        ax[0].plot(sim["t"], sim["x"], label=name)
        ax[1].plot(sim["t"], sim["a"], label=name)
    ax[0].axhline(-S, color="k", ls="--", lw=0.8)
    ax[0].set_ylabel("displacement [m]")
    ax[1].set_ylabel("acceleration [m/s²]")
    ax[1].set_xlim(0, 1.0)
    for a_ in ax:
        a_.set_xlabel("time [s]")
        a_.grid(True, alpha=0.3)
    ax[0].legend(fontsize=8)
    fig.suptitle("Figs. 6.5/6.6: v0 = 4.5 m/s, L = 1, baseline gear")
    return od.plotting.save_figure(fig, path)

