"""The ``landing-3dof`` problem and its certification drop cases (14 CFR Part 27)."""
from __future__ import annotations

import casadi as ca

import optdesign as od
from problems import crosstube_model as ct
from problems import sdof_landing as sdof

from .model import INCH, OPTIMUM_TUBES, RESPONSES, drop_speed, parameter_table, simulator

#: the limit load factor the thesis designs the crosstubes to (Chapter 3 constraint n_max <= 3.5)
N_LIMIT = 3.5
#: assumption: the maximum nose-up attitude that keeps the tail clear of the ground (27.481(a));
#: the thesis gives no tail geometry, 10 degrees is typical of light skid helicopters
TAIL_DOWN_PITCH = 10.0

#: the gears studied: parameter overrides (the design x for the crosstube gears) and their limits
GEARS = {
    "baseline": {"x": {k: ct.BASELINE[k] for k in ct.VARIABLES}, "params": {}},
    "optimum": {"x": dict(OPTIMUM_TUBES), "params": {}},
    "baseline-semi-active": {"x": {k: ct.BASELINE[k] for k in ct.VARIABLES},
                             "params": {"Ke": sdof.TABLE_5_1["k_baseline"], "Ki": sdof.TABLE_5_1["k_baseline"],
                                        "c": sdof.TABLE_5_1["c"] / sdof.N_DAMPERS, "semi_active": 1.0,
                                        "stroke_limit": sdof.TABLE_5_1["S"]}},
    "optimum-semi-active": {"x": {k: ct.BASELINE[k] for k in ct.VARIABLES},
                            "params": {"Ke": sdof.TABLE_5_1["k_optimum"], "Ki": sdof.TABLE_5_1["k_optimum"],
                                       "c": sdof.TABLE_5_1["c"] / sdof.N_DAMPERS, "semi_active": 1.0,
                                       "stroke_limit": sdof.TABLE_5_1["S"]}},
}


def certification_cases() -> dict:
    """The drop cases of 14 CFR Part 27 as parameter overrides, each with the limits it is judged by.

    Returns name -> {"params", "checks", "reading"}; ``checks`` names the constraints of
    ``landing-3dof`` that decide pass/fail (``stroke``: the deflection limit, ``load_factor``:
    n <= n_limit).
    """
    v_limit = drop_speed(13 * INCH)            # 27.725(a)(1): 13 in.
    v_reserve = drop_speed(1.5 * 13 * INCH)    # 27.727(a): 1.5 x the limit drop height
    both = ["stroke", "load_factor"]
    return {
        "27.725 limit drop": {
            "params": {"v0": v_limit, "lift": 2 / 3}, "checks": both,
            "reading": "level drop from 13 in. (contact speed 2.545 m/s) with rotor lift 2/3 of the weight through "
                       "the C.G. (27.725(a)(1), (b) and 27.473(a)); the stroke and the limit load factor must hold. "
                       "This is also 27.501(b): the vertical reactions of the level landing."},
        "27.727 reserve energy": {
            "params": {"v0": v_reserve, "lift": 1.0}, "checks": ["stroke"],
            "reading": "drop from 1.5 x 13 in. (3.117 m/s) with rotor lift up to 1.5 x the limit drop's, i.e. the "
                       "weight (27.727(a), (b)); 'no collapse' (27.727(c)) read as the stroke staying within the "
                       "deflection limit; no load-factor limit applies."},
        "27.501(c) drag": {
            "params": {"v0": v_limit, "lift": 2 / 3, "mu_x": 0.5}, "checks": both,
            "reading": "the limit drop with a drag reaction of 50 % of the vertical reaction at each contact, acting "
                       "aft at the ground (27.501(c)(1)); its nose-down moment is resisted by the pitch inertia."},
        "27.501(d) side load, to the right": {
            "params": {"v0": v_limit, "lift": 2 / 3, "mu_y": 0.25}, "checks": both,
            "reading": "the limit drop with a side reaction of 25 % of the vertical reactions in one direction, "
                       "shared by the skids (27.501(d)(2)-(3)); the rolling moment is resisted by the roll inertia "
                       "(d)(4). The two senses of (d)(5) (inward, outward of the leading skid) are this case and "
                       "its mirror image."},
        "27.501(d) side load, to the left": {
            "params": {"v0": v_limit, "lift": 2 / 3, "mu_y": -0.25}, "checks": both,
            "reading": "the mirror image of the previous case (27.501(d)(5)): the same loads on the other skid."},
        "27.501(e) one-skid landing": {
            "params": {"v0": v_limit, "lift": 2 / 3, "contact_left": 0.0}, "checks": both,
            "reading": "level drop at the limit sink speed onto the right skid only (27.501(e)); the unbalanced "
                       "moment is resisted by the roll inertia (e)(2). The regulation prescribes the load of "
                       "(b) on the contact side; the model computes the dynamic drop onto one skid instead."},
        "27.481 tail-down": {
            "params": {"v0": v_limit, "lift": 2 / 3, "pitch": TAIL_DOWN_PITCH}, "checks": both,
            "reading": f"the limit drop in the maximum nose-up attitude with tail clearance (27.481(a)), assumed "
                       f"{TAIL_DOWN_PITCH:g} deg; ground loads perpendicular to the ground (27.481(b): no drag)."},
    }


def build(steps: int = 1600, duration: float = 0.4) -> od.Problem:
    """Heave-pitch-roll drop of the skid helicopter on two crosstubes, with optional MREAs.

    Variables are the crosstube dimensions of Chapter 3 (x1, x2 aft outer radius and wall, x3, x4
    forward); the objective is the peak load factor at the C.G. subject to the deflection limit
    and n <= n_limit. Every quantity of the drop, the helicopter and the gear is a declared
    parameter (``params={"roll": 5.0}``); the build arguments are the integrator's fixed grid:
    ``steps`` RK4 steps (each two sub-steps) over ``duration`` seconds. ``metadata["cases"]``
    holds the 14 CFR Part 27 drop cases (``optdesign cases landing-3dof``).
    """
    if int(steps) != steps or steps < 10:
        raise od.InputError(f"steps must be an integer of at least 10, got {steps!r}")
    if not duration > 0:
        raise od.InputError(f"duration must be a positive number of seconds, got {duration!r}")
    p = od.Problem("landing-3dof", symbolic="MX",
                   description="heave-pitch-roll drop of a skid helicopter on two elastoplastic crosstubes with "
                               "optional MREAs (14 CFR 27 drop cases; beyond the thesis)")
    mm = dict(unit="m", display_unit="mm", display_factor=1000.0)
    labels = {"x1": "aft crosstube outer radius", "x2": "aft crosstube wall", "x3": "forward crosstube outer radius",
              "x4": "forward crosstube wall"}
    x = [p.variable(k, *ct.BOUNDS[k], label=labels[k], **mm) for k in ct.VARIABLES]
    table = parameter_table()
    pars = [p.parameter(n, d, unit=u, label=lab) for n, (d, u, lab) in table.items()]
    n_limit = p.parameter("n_limit", N_LIMIT, unit="g", label="limit load factor (Chapter 3: 3.5)")
    r = simulator(int(steps), float(duration))["responses"](ca.vertcat(*x), ca.vertcat(*pars))
    out = dict(zip(RESPONSES, ca.vertsplit(r)))
    p.minimize(out["n_peak"], name="n_peak", unit="g")
    p.subject_to(out["stroke_max"] - pars[list(table).index("stroke_limit")] <= 0, name="stroke")
    p.subject_to(out["n_peak"] - n_limit <= 0, name="load_factor")
    units = {"a_peak": "m/s^2", "n_peak": "g", "E_absorbed": "J", "E_plastic": "J", "E_damper": "J", "E_impact": "J",
             "load_aft": "N", "load_fwd": "N"}
    for name in RESPONSES:
        if name != "n_peak":
            p.output(name, out[name], unit=units.get(name, "m" if name.startswith("stroke") else None))
    p.output("crosstube_mass", ct.crosstube_mass(*x), unit="kg")
    p.metadata.update(x=dict(GEARS["baseline"]["x"]), cases=certification_cases(), designs=GEARS,
                      steps=int(steps), duration=float(duration))
    return p
