"""SDOF helicopter landing models and optimum Bingham numbers (thesis Chapter 5).

Non-dimensional SDOF model (Sections 5.3.1-5.3.3), time t̄ = ωn t, displacement x̄ = x/S
(negative = compression), v̄0 = v0/(ωn S), δ̄st = m g/(k S), c = 2 ζ m ωn (Eq. 5.14), and the
yield-force term f_y/(kS) = 2 ζ Bi v̄0 (Eqs. 5.28/5.38; ζ is lost in the extracted text, DIGEST
Ch. 5). Every stroke is a damped free response towards a shifted equilibrium:

    x̄'' + 2ζ x̄' + x̄ = x̄_eq,   x̄_eq = 2ζ Bi_c v̄0 - δ̄st(1-L)  (compression, Eq. 5.29)
                                x̄_eq = -2ζ Bi_r v̄0 - δ̄st(1-L) (rebound, Eq. 5.39)

with ζ = 0 for the undamped gear (Eqs. 5.7-5.12) and Bi = 0 for the passive EA (5.19-5.23).
:func:`free_response` writes the displacement, velocity and acceleration in closed form
(Eqs. 5.29-5.33, 5.39-5.44); the thesis' printed "(2 - ω̄d²)" is "(ζ² - ω̄d²)".

Optimum Bingham numbers (DIGEST Ch. 5): Bi_c is the root of x̄(t̄c) = -1 where t̄c is the first
rest (x̄'(t̄c) = 0, Eq. 5.34-5.36); starting at rest at t̄c, Bi_r is the root of
x̄(t̄c + π/ω̄d) = 0 (Eqs. 5.45/5.46). The thesis iterates these by fixed point; here they are one
Newton solve of three equations in (Bi_c, t_c, Bi_r), and a sweep of it draws the Bi°-L charts.

Problems registered: ``bingham`` (root), ``bingham-response`` (given Bi, the peaks: Table 5.4),
``passive-ea`` (ζ of minimum peak acceleration, optimisation), ``passive-ea-stroke`` (ζ of full
stroke, root), ``stiffness-linearisation`` (Eq. 5.70, root), and the non-linear gear model
``bingham-nonlinear`` / ``nonlinear-response`` (MX problems on a CasADi integrator). Every quantity
of Table 5.1 is a declared parameter (the baseline gear by default): ``params={"k": 295876.0}`` is
design H, without rebuilding.

The package: :mod:`.model` (closed forms, the passive EA, the linearisations, the non-linear gear on
a CasADi integrator, the thesis's numbers), :mod:`.builders` (the seven problems) and
:mod:`.reproduction` (the checks of the closed forms and the chapter's report).

"""
# the public names of the chapter, re-exported from its modules
from .builders import (BINGHAM_GUESS, PARAMETERS, build_bingham, build_bingham_nonlinear, build_nonlinear_response,
                       build_passive_ea, build_passive_ea_stroke, build_response, build_stiffness_linearisation,
                       declare_bingham)
from .model import (DAMPER_QUADRATIC, DESIGNS, GEARS, GRAVITY, N_DAMPERS, PHI, PRINTED, TABLE_5_1, THESIS,
                    analytic_history, compression, damping_linearisation, first_rest, first_stationary_time,
                    free_response, nondimensional, passive_response, peak_on_interval, rebound, strokes, undamped)
from .reproduction import bio_lines, integrate_check, reproduce
