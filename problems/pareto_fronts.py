"""The thesis's trade-offs as Pareto fronts (Chapters 3-5), by od.pareto.

Three two-objective problems:

``crosstube-front`` (Chapter 3)
    Maximise SEA and minimise the C.G. stroke delta_max on the Box-Behnken surrogate
    Eqs. (3.14)-(3.17) (``problems.crosstube_sea.surfaces``), with the mass (3.19) and
    load-factor (3.21) limits kept and the stroke limit (3.20) turned into the second objective.
    The Table 3.2 optimum (SEA 943.1 J/kg at delta_max = 350 mm) must lie on the front.
``passive-ea-front`` (Chapter 5)
    The passive energy absorber c = 2 zeta m wn (Eq. 5.14) on the linear SDOF gear of Table 5.1:
    minimise the peak acceleration [g] and the peak stroke [m] over the damping ratio zeta. The
    responses are the closed forms of ``problems.sdof_landing`` (Eqs. 5.19-5.23 with zeta
    restored): x(t) = e^{-zeta t}(A sin wd t + B cos wd t), the peak stroke at the first rest and
    the peak acceleration the larger of its value at touchdown and at its first interior extremum.
    The gear stiffness is a parameter: one problem for both gears (``params={"k": ...}``, 389 085 N/m
    for designs A/C/E/G, 295 876 N/m for B/D/F/H). Designs
    C/E (minimum acceleration) and D/F (full stroke) must lie on the front; the MREA designs G/H
    (optimum Bingham numbers, Table 5.3) are drawn beside it.
``mrea-front`` (Chapter 4)
    Maximise the dynamic range D and minimise the bobbin volume Vb on the BPM model of
    ``problems.mrea_bifold`` with g7 (Vb <= 3.7e-4 m^3, Eq. 4.38g) relaxed (``Vb_max=inf``);
    the Table 4.5/4.6 design must lie on the front at Vb = 3.7e-4 m^3.
"""
from __future__ import annotations

import math
from pathlib import Path

import casadi as ca
import numpy as np

import optdesign as od

K_BASELINE, K_OPTIMUM = 389085.0, 295876.0   # N/m, Table 5.1
GRAVITY = 9.81


def build_crosstube_front(mass_limit: float = 9.06, n_limit: float = 3.5) -> od.Problem:
    """SEA (max) against the C.G. stroke delta_max (min) on the Chapter 3 surrogate."""
    from problems.crosstube_sea import declare_variables, surfaces

    p = od.Problem("crosstube-front", description="crosstube SEA against C.G. stroke on the Box-Behnken "
                   "surrogate (thesis Ch. 3)")
    x1, x2, x3, x4 = declare_variables(p)
    sea, mass, delta, n = surfaces(x1, x2, x3, x4)      # Eqs. (3.14)-(3.17)
    p.maximize(sea, name="SEA", unit="J/kg")
    p.minimize(delta, name="delta_max", unit="m")       # (3.20) as an objective
    p.subject_to(mass <= mass_limit, name="mass")       # (3.19)
    p.subject_to(n <= n_limit, name="n_max")            # (3.21)
    p.output("mct", mass, unit="kg")
    p.output("n", n, unit="g")
    return p


def build_passive_ea_front() -> od.Problem:
    """Peak acceleration (min) against peak stroke (min) of the passive EA over zeta (Ch. 5).

    The Table 5.1 quantities are declared parameters (baseline gear by default; the optimum gear is
    ``params={"k": K_OPTIMUM}``).
    """
    from problems.sdof_landing import TABLE_5_1, first_stationary_time, free_response, peak_on_interval

    p = od.Problem("passive-ea-front", description="passive EA: peak acceleration against peak stroke over "
                   "the damping ratio (thesis Ch. 5, Table 5.2)")
    zeta = p.variable("zeta", lower=0.02, upper=0.95, label="viscous damping ratio")
    kk = p.parameter("k", K_BASELINE, unit="N/m", label="overall equivalent gear stiffness")
    mm = p.parameter("m", TABLE_5_1["m"], unit="kg")
    vv = p.parameter("v0", TABLE_5_1["v0"], unit="m/s")
    SS = p.parameter("S", TABLE_5_1["S"], unit="m", label="permissible EA stroke")
    LL = p.parameter("L", TABLE_5_1["L"], label="rotor lift factor")
    wn = ca.sqrt(kk / mm)
    vbar, dst = vv / (wn * SS), mm * GRAVITY / (kk * SS)           # Eq. (5.6)
    # Eq. (5.20); the floor only matters outside the bounds, where a failed QP step may land
    wd = ca.sqrt(ca.fmax(1 - zeta**2, 1e-6))
    xeq = -dst * (1 - LL)

    def resp(t):  # non-dimensional x, x', x'' from touchdown x(0) = 0, x'(0) = -v0 (Eqs. 5.19-5.23)
        return free_response(t, zeta, wd, 0, -vbar, xeq)

    A, B, _, _ = resp(0)[3]
    t_rest = first_stationary_time(A, B, zeta, wd)                 # first rest: peak stroke
    x_peak = -resp(t_rest)[0] * SS
    a_peak = peak_on_interval(resp(0)[3], zeta, wd, t_rest, lambda t: resp(t)[2]) * wn**2 * SS
    p.minimize(a_peak / GRAVITY, name="accel_peak", unit="g")
    p.minimize(x_peak, name="stroke_peak", unit="m")
    p.output("c", 2 * zeta * mm * wn, unit="N s/m")                 # Eq. (5.14)
    p.output("X_ratio", x_peak * wn / vv)                            # X(zeta)/Xmax, Table 5.2 (L = 1)
    p.output("A_ratio", a_peak / (vv * wn))                          # A(zeta)/Amax
    return p


def build_mrea_front() -> od.Problem:
    """Dynamic range D (max) against bobbin volume Vb (min), g7 relaxed (Ch. 4)."""
    from problems.mrea_bifold import build

    p = build(Vb_max=math.inf)          # (4.38g) relaxed: the volume becomes the second objective
    p.name = "mrea-front"
    p.description = "bi-fold MREA: dynamic range against bobbin volume, g7 relaxed (thesis Ch. 4)"
    p.minimize(p.outputs["Vb"], name="volume", unit="m^3")
    return p


# -- reproduction ----------------------------------------------------------------------------
def _interp(front: od.ParetoFront, at: float, along: int, value: int) -> float:
    """Objective ``value`` of the front interpolated at objective ``along`` = ``at`` (NaN outside)."""
    F = front.F
    o = np.argsort(F[:, along])
    lo, hi = F[o[0], along], F[o[-1], along]
    slack = 1e-7 * max(abs(lo), abs(hi), 1e-300)   # an anchor design sits at the end, up to rounding
    if not (lo - slack <= at <= hi + slack):
        return float("nan")
    at = min(max(at, lo), hi)
    return float(np.interp(at, F[o, along], F[o, value]))


def _distance(front: od.ParetoFront, point) -> float:
    """Distance of ``point`` from the front's polyline (2-D), objectives scaled by the front's range."""
    F = front.F[np.argsort(front.F[:, 0])]
    span = np.ptp(F, axis=0)
    span = np.where(span > 0, span, 1.0)
    P, q = F / span, np.asarray(point, float) / span
    if len(P) == 1:
        return float(np.linalg.norm(P[0] - q))
    a, b = P[:-1], P[1:]
    d = b - a
    t = np.clip(np.einsum("ij,ij->i", q - a, d) / np.maximum(np.einsum("ij,ij->i", d, d), 1e-300), 0.0, 1.0)
    return float(np.min(np.linalg.norm(a + t[:, None] * d - q, axis=1)))


def _fronts_figure(path, title, fronts: dict, markers: dict, xi: int, yi: int, xlabel: str, ylabel: str,
                   xscale: float = 1.0, yscale: float = 1.0, vline: tuple | None = None):
    fig, ax = od.plotting.new_figure(size=(6.8, 4.6))
    styles = ["-", "--", ":", "-."]
    for n, (lab, fr) in enumerate(fronts.items()):
        o = np.argsort(fr.F[:, xi])
        ax.plot(fr.F[o, xi] * xscale, fr.F[o, yi] * yscale, styles[n % 4] if "NSGA" not in lab else "",
                marker="." if "NSGA" in lab or "hybrid" in lab else None, ms=4, lw=1.2, label=lab)
    for n, (lab, (x, y)) in enumerate(markers.items()):
        ax.plot(x * xscale, y * yscale, "s^Dv*oP"[n % 7], ms=8, label=lab, color=f"C{(n + 3) % 10}")
    if vline is not None:
        ax.axvline(vline[0] * xscale, color="0.4", lw=0.8, ls=":", label=vline[1])
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return od.plotting.save_figure(fig, path)


def _crosstube(out: Path, quick: bool) -> dict:
    """SEA against delta_max by epsilon SQP, NSGA-II and the hybrid, beside the single-objective optimum."""
    from problems.crosstube_sea import THESIS, build

    p = build_crosstube_front()
    n = 30 if quick else 80
    eps = od.pareto(p, method="epsilon", points=n)
    gens = 40 if quick else 100
    # NSGA-II's row reports its budget-limited front, so a quick run spends the same budget on it
    ga = od.pareto(p, method="nsga2", points=80, generations=100, seed=0)
    hyb = od.pareto(p, method="hybrid", points=n, generations=gens, seed=0)   # the same GA front, refined
    eps.save(out / "crosstube_epsilon")
    single = od.solve(build(), x0=np.array(THESIS["starts_mm"][0]) / 1000)
    sea = {lab: _interp(fr, 0.350, 1, 0) for lab, fr in (("epsilon", eps), ("nsga2", ga), ("hybrid", hyb))}
    gap = abs(sea["epsilon"] - single.f) / single.f
    ref = np.array([eps.F[:, 0].min() - 10.0, eps.F[:, 1].max() + 0.01])
    hv = {lab: fr.hypervolume(ref) for lab, fr in (("epsilon", eps), ("nsga2", ga), ("hybrid", hyb))}
    figure = _fronts_figure(out / "crosstube_front.png", "Crosstubes: SEA against C.G. stroke (Ch. 3 surrogate)",
                            {"epsilon SQP": eps, "hybrid NSGA-II + SQP": hyb, "NSGA-II": ga},
                            {"Table 3.2 optimum (od.solve)": (single.outputs["delta"], single.f)},
                            1, 0, "delta_max [mm]", "SEA [J/kg]", xscale=1000.0,
                            vline=(0.350, "delta_max limit 350 mm (3.20)"))
    summary = {"epsilon": eps.to_dict(), "nsga2_points": len(ga), "hybrid_points": len(hyb),
               "hypervolume": hv, "reference_point": ref, "sea_at_350mm": sea["epsilon"],
               "single_objective": single.to_dict(), "wall_time": {"epsilon": eps.wall_time,
                                                                    "nsga2": ga.wall_time,
                                                                    "hybrid": hyb.wall_time}}
    return {"thesis_sea": THESIS["SEA"], "sea_at_350mm": sea, "gap": gap, "hypervolume": hv, "figure": figure,
            "summary": summary}


def _passive(out: Path, quick: bool) -> dict:
    """Per gear, the passive-EA front by epsilon SQP and where designs C-F (and the MREA G/H) sit on it."""
    from problems import sdof_landing as sl

    fronts, markers, info, gears = {}, {}, {}, {}
    # k is a parameter of each problem: build and compile them once for both gears
    front_problem = build_passive_ea_front()
    passive_min, passive_stroke, bingham = sl.build_passive_ea(), sl.build_passive_ea_stroke(), sl.build_bingham()
    for gear, k, opt, full, mrea in (("baseline", K_BASELINE, "C", "D", "G"), ("optimum", K_OPTIMUM, "E", "F", "H")):
        fr = od.pareto(front_problem, method="epsilon", points=100, params={"k": k})  # 1 variable: ~1 ms per solve
        fr.save(out / f"passive_{gear}_epsilon")
        c = od.solve(passive_min, params={"k": k})              # minimum acceleration (C/E)
        d = od.solve_root(passive_stroke, params={"k": k})      # full stroke (D/F)
        g = od.solve_root(bingham, params={"k": k})             # MREA, optimum Bingham numbers (G/H)
        pt_c = (c.outputs["x_peak"], c.outputs["accel_peak_g"])
        pt_d = (d.outputs["x_peak"], d.outputs["accel_peak_g"])
        pt_g = (0.200, g.outputs["accel_peak"] / GRAVITY)  # x(t_c) = -S by construction (Eq. 5.36)
        # "lies on the front": the distance of each design from the front's polyline, and the front's
        # acceleration at the full stroke
        gears[gear] = {"opt": opt, "full": full, "front_min_accel": fr.F[:, 0].min(),
                       "gap_opt": _distance(fr, (pt_c[1], pt_c[0])), "gap_full": _distance(fr, (pt_d[1], pt_d[0])),
                       "front_accel_at_S": _interp(fr, 0.200, 1, 0)}
        # The MREA-minus-front gap has no thesis number (its argument is that the MREA beats the
        # passive EA), so it is reported in the summary ("mrea_minus_front_g") and text, not as a row.
        fronts[f"passive EA, {gear} gear (k = {k:.0f} N/m)"] = fr
        markers[f"{opt} (min. accel., zeta = {c.x['zeta']:.3f})"] = pt_c
        markers[f"{full} (full stroke, zeta = {d.x['zeta']:.3f})"] = pt_d
        markers[f"{mrea} (MREA, Bi_c = {g.x['Bi_c']:.4f})"] = pt_g
        a_front_S = gears[gear]["front_accel_at_S"]
        info[gear] = {"front": fr.to_dict(), "design_min_accel": {"zeta": c.x["zeta"], "stroke": pt_c[0],
                                                                  "accel_g": pt_c[1]},
                      "design_full_stroke": {"zeta": d.x["zeta"], "stroke": pt_d[0], "accel_g": pt_d[1]},
                      "mrea": {"Bi_c": g.x["Bi_c"], "Bi_r": g.x["Bi_r"], "stroke": pt_g[0], "accel_g": pt_g[1]},
                      "front_accel_at_S": a_front_S, "mrea_minus_front_g": pt_g[1] - a_front_S}
    figure = _fronts_figure(out / "passive_ea_front.png",
                            "Passive EA: peak acceleration against peak stroke over zeta (Ch. 5)",
                            fronts, markers, 1, 0, "peak stroke [mm]", "peak acceleration [g]", xscale=1000.0,
                            vline=(0.200, "permissible stroke S = 200 mm"))
    return {"thesis_g": sl.PRINTED["accel_g"], "gears": gears, "figure": figure, "summary": info}


def _mrea(out: Path, quick: bool) -> dict:
    """D against Vb with g7 relaxed, beside the g7-constrained optimum (multistart)."""
    from problems import mrea_bifold as mb

    p = build_mrea_front()
    eps = od.pareto(p, method="epsilon", points=20 if quick else 40)
    hyb = od.pareto(p, method="hybrid", points=40, generations=20 if quick else 60, seed=0)
    eps.save(out / "mrea_epsilon")
    single = od.multistart(mb.build(), starts=10 if quick else 30, seed=0).best   # g7 active at 3.7e-4 m^3
    d_front = _interp(eps, 3.7e-4, 1, 0)
    figure = _fronts_figure(out / "mrea_front.png", "Bi-fold MREA: dynamic range against bobbin volume (g7 relaxed)",
                            {"epsilon SQP": eps, "hybrid NSGA-II + SQP": hyb},
                            {"g7-constrained optimum (Vb <= 3.7e-4)": (single.outputs["Vb"], single.f)},
                            1, 0, "bobbin volume Vb [cm^3]", "dynamic range D at 5 m/s", xscale=1e6,
                            vline=(3.7e-4, "g7 limit 3.7e-4 m^3 (4.38g)"))
    summary = {"epsilon": eps.to_dict(), "hybrid": {"points": len(hyb), "D_range": [hyb.F[:, 0].min(), hyb.F[:, 0].max()]
                                                    if len(hyb) else None},
               "D_at_3.7e-4": d_front, "single_objective": single.to_dict()}
    return {"thesis_D": mb.THESIS["D"], "D_at_3.7e-4": d_front, "gap": abs(d_front - single.f) / single.f,
            "hybrid_points": len(hyb), "figure": figure, "summary": summary}


def crosstube_printed() -> dict:
    from problems.crosstube_sea import PRINTED

    return PRINTED["table_3_2"]


@od.reproduction("Multi-objective fronts (Chapters 3-5)", order=7)
def reproduce(out_dir, quick: bool = False) -> dict:
    """The three fronts, their CSV/PNG files and the side-by-side rows."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    ct, pas, mr = _crosstube(out, quick), _passive(out, quick), _mrea(out, quick)
    sea = ct["sea_at_350mm"]

    sea_p, d_p = crosstube_printed()["SEA"], "2.0"
    rows = [
        od.row("Table 3.2", "front SEA at delta_max = 350 mm (epsilon SQP)", sea_p, sea["epsilon"], unit="J/kg"),
        od.row("Table 3.2", "front SEA at delta_max = 350 mm (NSGA-II)", sea_p, sea["nsga2"], unit="J/kg",
               note="NSGA-II front interpolated", if_not_ok="the GA's budget-limited front lies below the optimum"),
        od.row("Table 3.2", "front SEA at delta_max = 350 mm (hybrid)", sea_p, sea["hybrid"], unit="J/kg"),
        od.row("Table 3.2", "gap between the front and the single-objective optimum (od.solve)", None, ct["gap"], 1e-4,
               reference=0.0, kind="self-check", basis="the epsilon front at 350 mm is the constrained optimum",
               why="relative, the front's interpolation", if_not_ok="the optimum is off the epsilon front"),
        *(r for g in pas["gears"].values() for r in (
            od.row("Sec. 5.7.1", f"front minimum peak acceleration (design {g['opt']})", pas["thesis_g"][g["opt"]],
                   g["front_min_accel"], unit="g"),
            od.row("Sec. 5.7.1", f"front peak acceleration at 200 mm stroke (design {g['full']})",
                   pas["thesis_g"][g["full"]], g["front_accel_at_S"], unit="g"),
            od.row("Table 5.2", f"distance of design {g['opt']} (sdof_landing) from the front, range-scaled", None,
                   g["gap_opt"], 1e-3, reference=0.0, kind="self-check", why="1e-3 of the front's range",
                   basis="the minimum-acceleration design lies on the front", if_not_ok="design off the front"),
            od.row("Table 5.2", f"distance of design {g['full']} (sdof_landing) from the front, range-scaled", None,
                   g["gap_full"], 1e-3, reference=0.0, kind="self-check", why="1e-3 of the front's range",
                   basis="the full-stroke design lies on the front", if_not_ok="design off the front"))),
        od.row("Table 4.5", "front D at Vb = 3.7e-4 m^3 (epsilon SQP)", d_p, mr["D_at_3.7e-4"]),
        od.row("Table 4.5", "gap between the front and the g7-constrained optimum (multistart)", None, mr["gap"], 1e-3,
               reference=0.0, kind="self-check", basis="the front at the g7 limit is the constrained optimum",
               why="relative, the front's interpolation", if_not_ok="the optimum is off the epsilon front"),
    ]

    hv, info = ct["hypervolume"], pas["summary"]
    text = (f"Crosstubes: the epsilon-SQP front gives SEA {sea['epsilon']:.2f} J/kg at delta_max = 350 mm (Table 3.2: "
            f"943.1); hypervolumes epsilon {hv['epsilon']:.4g}, hybrid {hv['hybrid']:.4g}, NSGA-II {hv['nsga2']:.4g}. "
            f"Passive EA: the front runs from the minimum-acceleration designs C/E to stiffer dampers; at the full "
            f"200 mm stroke it gives {info['baseline']['front_accel_at_S']:.2f} g (baseline gear) and "
            f"{info['optimum']['front_accel_at_S']:.2f} g (optimum gear). The MREA designs at their optimum Bingham "
            f"numbers reach {info['baseline']['mrea']['accel_g']:.2f} g (G) and {info['optimum']['mrea']['accel_g']:.2f} g "
            f"(H) at the same stroke: G lies {info['baseline']['mrea_minus_front_g']:+.2f} g from the baseline front, "
            f"H {info['optimum']['mrea_minus_front_g']:+.2f} g from the optimum-gear front, so with the Table 5.1 "
            "numbers only H is better than every full-stroke passive damper; what no passive damper has is the "
            "minimum-acceleration point and a stroke within 200 mm at once (C/E need more than 200 mm). "
            f"MREA: D = {mr['D_at_3.7e-4']:.4f} at Vb = 3.7e-4 m^3 on the front (Table 4.5: 2.0); NSGA-II alone stays "
            f"inside the narrow F_off band and covers only part of the front ({mr['hybrid_points']} hybrid points).")
    summary = {"crosstube": ct["summary"], "passive_ea": info, "mrea": mr["summary"]}
    figures = [ct["figure"], pas["figure"], mr["figure"]]
    return {"rows": rows, "summary": summary, "figures": figures, "text": text}
