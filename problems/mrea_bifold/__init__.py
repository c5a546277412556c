"""Bi-fold magnetorheological energy absorber (MREA) for maximum dynamic range (thesis Chapter 4).

The damper force is the Bingham-plastic model with minor losses (BPM), Eqs. (4.11)-(4.27); the
yield stress comes from the magnetic circuit Eqs. (4.28)-(4.33) with the links of Table 4.2 and
the MRF-132DG curve Eq. (4.34), capped at 48 kPa (Table 4.4). Design variables (Table 4.3, SI):

    d      MR valve (gap) thickness           0.5 - 2.0 mm
    w      coil width (= radial slot width)   3.5 - 8.0 mm
    l      active length of one gap           8.0 - 35.0 mm
    lc     coil length                        5.0 - 20.0 mm
    gamma  core-to-gap flux ratio at saturation, Eq. (4.35)   1.02 - 1.07
    beta   bobbin core diameter / piston diameter, Eq. (4.36) 1.43 - 1.45

Maximise D = F_on / F_off at Vp = 5 m/s and I = 3 A (Eq. 4.37) subject to (4.38a-g); (4.38h-s)
are the variable bounds above.

Geometry (Fig. 4.12 is missing from the text; this reconstruction is ours, see DIGEST Ch. 4).
Half section of one of the two bobbins (one at each end of the damper), axis at the bottom. The
enlarged end of the inner tube enters an annular slot of width w in the bobbin; with the piston
moving towards this bobbin the fluid leaves the bore at the pole face (entrance), runs along the
inner gap, turns round the tube end at the coil (bend), runs back along the outer gap and leaves
into the return annulus (exit)::

        r
        ^  ===================================================================  Ds/2, shell 2.5 mm
        |                       return annulus (to the other bobbin)  <-- exit
        |  +----------+------------------------------------+                   Din/2
        |  |          |  outer sleeve (link 2)             |
        |  |          +------------+-----------------------+  link 6           Do/2 = Di/2 + w
        |  |  flange  |            |  outer gap d   ----->
        |  |  (l3)    |    coil    |  ==== tube end, wall w - 2d (link 5) ==== inner tube
        |  |  link 3  |   w x lc   |  inner gap d   <-----
        |  |          +------------+-----------------------+  link 4           Di/2 = beta Dp / 2
        |  |          core (link 1)                        |  <-- entrance from the bore (Dp)
        |  +----------+------------------------------------+                   Dr/2 (piston rod)
        +--|<-- l3 -->|<--- lc --->|<--------- l --------->|------------------------> x
           |<----------------------- H ------------------->|

* Di = beta Dp; the inner gap runs from Di to Di + 2d (mean diameter Db1 = Di + d), the outer gap
  from Do - 2d to Do with Do = Di + 2w (mean diameter Db2 = Di + 2w - d); the tube wall between
  them is the radial link 5 of length w - 2d (Table 4.2). Db = 2 Db1 Db2 / (Db1 + Db2) (4.23).
* gamma (4.35) compares the core's full section A1 = pi/4 Di^2 with the gap area of the equivalent
  single-flow valve A_tau = pi Db l (Fig. 4.8, the valve of Eq. 4.23): pi/4 Di^2 = gamma (B_tau,sat /
  B_s,sat) pi Db l, a cubic in Di solved by an unrolled Newton iteration, so (gamma, beta, d, w, l) give Di
  and Dp. This reading (``areas="valve"``) gives gamma = 1.017 at the printed Dp = 41.4 mm (Table 4.5:
  1.02) and puts the optimum at (0.80, 7.33, 24.79, 7.20) mm against the printed (0.80, 7.3, 24.9, 7.2);
  the inner-gap reading used before (``areas="inner-gap"``: pi/4 (Di^2 - Dr^2) and pi (Di + d) l) gives
  1.071 and (0.80, 7.60, 25.97, 6.99) mm. Table 4.2's pi/4 (Di^2 - Dr^2) remains the area of link 1 of the
  circuit; with it in gamma too the printed point would need gamma = 0.976, outside its bounds.
* The other steel links carry the core's flux at the same density: the outer sleeve
  A2 = pi/4 (Din^2 - Do^2) = A1 gives Din, and the flange A3 = pi (Din + Do + Di + Dr) l3 / 4 = A1
  gives l3 (Table 4.2 areas). H = l3 + lc + l, the shell is Ds = Din + 2 x 2.5 mm.
* The bobbin volume is the section of the device the bobbin occupies, Vb = pi/4 Ds^2 H
  (g7 limits it to 3.7e-4 m^3; Table 4.6 gives Ds = 100 mm and H = 48 mm: 3.77e-4 m^3). Beyond the
  corner of the 48 kPa cap D does not depend on lc, so g7 only bounds a flat range of coil lengths;
  the report gives the corner, the shortest coil reaching the cap (7.20 mm, Table 4.6: 7.2).
* The flux of one bobbin crosses the inner and the outer gap (links 1-4, gap, 5, gap, 6, 2, 3).
* N = w lc / (pi/4 d_wire^2) turns of 22 AWG wire (DIGEST: Table 4.7 prints 164).

Choices where the thesis is open (each reported beside the thesis value by ``reproduce``):

* Eq. (4.17) is used without the 1/2 (DIGEST); Sum K = 0.1 + 0.6 + 2 x 0.18 = 1.06.
* Eq. (4.32) prints a gap term 2d/mu_tau. The flux of this circuit crosses two gaps; counting 2d
  for each (``gap_crossings=4``: 4d in all) gives B = 0.927 T at the Table 4.6 design against
  0.939 T of Table 4.7 and Fig. 4.20, and the yield-stress cap at 3.03 A (Fig. 4.21: 3.0 A). The
  printed count (``gap_crossings=2``) gives 1.56 T there.
* The FEMM fit Eq. (4.41) is used as the thesis evaluated it, with the linear coefficient 10.684 (printed
  10.864): it then peaks at 2.6 A, gives 13 476.5 N there (Sec. 5.7.4) and the currents of Chapter 6
  (``FEMM_FIT``; ``"femm-printed"`` is the printed cubic).
* The wall roughness of Eqs. (4.14)-(4.15) is not given: smooth walls (``roughness=0``). It only
  matters above Re = 2000, which the design never reaches.
* The 48 kPa cap is a smooth minimum rounded over 100 Pa (``cap_smoothing``): on the hard ``fmin`` the
  optimum is a flat range of lc from the corner of the cap (B = 0.936 T) on, where SQP runs out of
  iterations. The rounding lowers tau_y by at most 50 Pa (0.1 %) and lets SQP climb the flat range to
  the g7 limit for a gain in D below 1e-3; the report evaluates the optimum at the corner.

The package: :mod:`.model` (the physics, the fits other chapters use, the thesis's numbers),
:mod:`.builders` (the ``mrea-bifold`` problem) and :mod:`.reproduction` (the chapter's report).
"""
# the public names of the chapter, re-exported from its modules
from .builders import OUTPUTS, build
from .model import (AREA_READINGS, B_SAT_FLUID, B_SAT_STEEL, CAP_SMOOTHING, CONTROL_LIMIT, D_WIRE, DR, ETA, FEMM_FIT,
                    K_MINOR, MU0, MU_FLUID, MU_STEEL, PRINTED, RHO, SHELL_WALL, TAU_MAX, THESIS, VARIABLES,
                    current_for_yield_force, current_range,
                    damper, evaluate_model, field_off_force, friction_factor, gamma_for_piston, geometry,
                    magnetic_flux_density, table46_point, thesis_starts, yield_force_fit, yield_stress)
from .reproduction import current_curves, reproduce, velocity_curves

