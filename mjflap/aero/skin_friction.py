"""Laminar skin friction on the flat-plate wing: Blasius' law per blade element, compiled.

A potential-flow lattice carries no viscous stress, so an inviscid plate's force is its pressure
jump alone and its drag at small angles is C_L tan(alpha): nothing at zero lift. A real plate has
the shear of its boundary layers. Each blade element (radius r, chord c, width dr) gets the
friction of a flat plate in laminar flow on both faces, Blasius' C_f = 1.328 / sqrt(Re_c) per face
(H. Blasius, Z. Math. Phys. 56, 1908), at the chordwise component u of
the air's velocity relative to the element:

    dF = 2 x 0.5 rho u^2 c dr x 1.328 / sqrt(|u| c / nu) = 1.328 rho sqrt(nu c) |u|^1.5 dr,

along the chord, in the direction of the air's relative motion. Choices (no constant tuned; the velocity
was chosen with Dickinson's revolving-wing fit in view, docs/background/vortex-lattice.md):
- u is the kinematic chordwise speed, -(V0_z + w_x r): on the plate (x_w = 0, LE on z_w = 0) it is
  the same at every chordwise position, so the element needs no centre of pressure; the force lies
  in the plate along z_w, so its moment about the origin is r dF about x_w alone;
- the spanwise component is left out: on a yawed flat plate the chordwise boundary layer does not
  depend on the spanwise flow (the independence principle; W. R. Sears, J. Aeronaut. Sci. 15, 1948);
- both faces carry the attached-flow shear, also where the leading edge separates (an assumption;
  Blasius' law is a thin-layer asymptote, marginal at Re ~100);
- the induced velocity of the wake and bound vortices is left out of u.
The force scales as Re^-1/2 in coefficient form: small at the rig's Reynolds numbers (10^4 to
2 x 10^4), and a large share of the drag at small angles at Robofly's (100-200, where Dickinson et
al. 1999 measured their fits).
"""
import math

import numba

BLASIUS = 1.328
"""Blasius' laminar flat-plate friction: C_f sqrt(Re_x) over a plate of length x, per face."""


@numba.njit(cache=True)
def add_laminar_friction(r, c, dr, nu, rho, V0, om, out):
    """Add the elements' friction to the wrench ``out`` (6,) (F N, M N m about the origin, wing
    frame). r, c, dr (n,) m: element radius along y_w, chord, width; nu m^2/s kinematic viscosity;
    rho kg/m^3; V0 (3,) m/s the wing origin's velocity and om (3,) rad/s the angular velocity, both
    in the wing frame."""
    for i in range(r.shape[0]):
        u = -(V0[2] + om[0] * r[i])
        f = BLASIUS * rho * math.sqrt(nu * c[i]) * abs(u) ** 1.5 * dr[i]
        if u < 0.0:
            f = -f
        out[2] += f
        out[3] += r[i] * f
