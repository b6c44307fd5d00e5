"""MuJoCo's ellipsoid fluid model (``fluidshape="ellipsoid"``), ported to a blade-element kernel.

Why a port: MuJoCo applies its fluid forces as generalised forces (``qfrc_fluid``), which pass
"through the joint" as far as a force/torque sensor can tell, so the simulated Nano17 would not
see them. The rig therefore keeps MuJoCo's own fluid forces off (density = viscosity = 0) and
applies this port's wrench through ``xfrc_applied`` like every other model.

The wing is the strips themselves as thin boxes: strip i is a box geom of half-sizes
(h, dr_i / 2, c_i / 2) centred at (0, r_i, -c_i / 2) in the wing frame, h the membrane's
half-thickness. For each box, exactly as MuJoCo 4's ``mj_ellipsoidFluidModel``:
- the box's local 6-D velocity, v = u + omega x p with omega the wing's angular velocity and u the
  velocity of B relative to the air (aero.base, kernel API 2: u = 0 and omega = the hinges' on a
  fixed rig, where the body's terms add exactly 0);
- added-mass forces from the virtual mass and inertia (the velocity terms; MuJoCo leaves out the
  acceleration terms because they depend on qacc);
- Magnus lift, Kutta lift, blunt and slender quadratic drag, angular drag and Stokes viscosity,
  with MuJoCo's default ``fluidcoef`` (0.5, 0.25, 1.5, 1.0, 1.0);
summed to one wrench about B. The virtual masses and inertias are what MuJoCo's compiler computes
for those boxes (read from a compiled helper model, so the port uses MuJoCo's own numbers).
tests/test_aero_models.py maps the port's wrench through the hinge axes and checks it against
MuJoCo's ``qfrc_fluid`` on the same state to 1e-9 relative.
"""
import math

import mujoco
import numba
import numpy as np

from .base import AeroModel

MEMBRANE_HALF_THICKNESS = 0.0005
"""m, half-thickness of the wing's membrane boxes (as the rig's membrane geoms)."""
FLUID_COEFFICIENTS = (0.5, 0.25, 1.5, 1.0, 1.0)
"""MuJoCo's default fluidcoef: blunt drag, slender drag, angular drag, Kutta lift, Magnus lift."""
N_SCALARS = 7
"""coeffs layout: 5 fluid coefficients, dynamic viscosity (Pa s), half-thickness h (m), then
per strip virtual mass (3) and virtual inertia (3)."""


@numba.njit(cache=True)
def _cross(a0, a1, a2, b0, b1, b2):
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@numba.njit(cache=True)
def _max_moment(d0, d1, d2):
    m = d1 if d1 > d2 else d2
    return 8.0 / 15.0 * math.pi * d0 * m ** 4


@numba.njit(cache=True)
def mujoco_fluid_kernel(state, r, c, dr, rho, coeffs, out):
    theta_r, dthf, dthr = state[0], state[1], state[2]
    blunt, slender, angdrag, kutta, magnus = coeffs[0], coeffs[1], coeffs[2], coeffs[3], coeffs[4]
    mu, h = coeffs[5], coeffs[6]
    # wing angular velocity in the wing (= box) frame: the hinges' plus the body's
    wx = -math.sin(theta_r) * dthf + state[10]
    wy = dthr + state[11]
    wz = math.cos(theta_r) * dthf + state[12]
    ux, uy, uz = state[7], state[8], state[9]
    for i in range(6):
        out[i] = 0.0
    n = r.shape[0]
    for i in range(n):
        s0, s1, s2 = h, 0.5 * dr[i], 0.5 * c[i]
        px, py, pz = 0.0, r[i], -0.5 * c[i]
        vx, vy, vz = _cross(wx, wy, wz, px, py, pz)
        vx, vy, vz = vx + ux, vy + uy, vz + uz
        vm0, vm1, vm2 = coeffs[N_SCALARS + 6 * i], coeffs[N_SCALARS + 6 * i + 1], coeffs[N_SCALARS + 6 * i + 2]
        vi0, vi1, vi2 = coeffs[N_SCALARS + 6 * i + 3], coeffs[N_SCALARS + 6 * i + 4], coeffs[N_SCALARS + 6 * i + 5]
        # added mass (velocity terms)
        lm0, lm1, lm2 = rho * vm0 * vx, rho * vm1 * vy, rho * vm2 * vz
        am0, am1, am2 = rho * vi0 * wx, rho * vi1 * wy, rho * vi2 * wz
        f0, f1, f2 = _cross(lm0, lm1, lm2, wx, wy, wz)
        t0, t1, t2 = _cross(lm0, lm1, lm2, vx, vy, vz)
        u0, u1, u2 = _cross(am0, am1, am2, wx, wy, wz)
        t0 += u0
        t1 += u1
        t2 += u2
        # viscous forces
        volume = 4.0 / 3.0 * math.pi * s0 * s1 * s2
        d_max = max(max(s0, s1), s2)
        d_min = min(min(s0, s1), s2)
        d_mid = s0 + s1 + s2 - d_max - d_min
        a_max = math.pi * d_max * d_mid
        g0, g1, g2 = _cross(wx, wy, wz, vx, vy, vz)
        k = magnus * rho * volume
        g0, g1, g2 = g0 * k, g1 * k, g2 * k
        proj_denom = (s1 * s2) ** 4 * vx * vx + (s2 * s0) ** 4 * vy * vy + (s0 * s1) ** 4 * vz * vz
        proj_num = (s1 * s2 * vx) ** 2 + (s2 * s0 * vy) ** 2 + (s0 * s1 * vz) ** 2
        a_proj = math.pi * math.sqrt(proj_denom / max(mujoco_minval, proj_num))
        nx, ny, nz = (s1 * s2) ** 2 * vx, (s2 * s0) ** 2 * vy, (s0 * s1) ** 2 * vz
        speed = math.sqrt(vx * vx + vy * vy + vz * vz)
        # MuJoCo 4.0.1 does not floor this denominator at mjMINVAL (its documented source did):
        # thin boxes moving almost edgewise have speed * proj_denom ~ 1e-16, and only the
        # unfloored quotient reproduces qfrc_fluid (tests/test_aero_models.py).
        den = speed * proj_denom
        cos_a = proj_num / den if den > 0.0 else 0.0
        k0, k1, k2 = _cross(nx, ny, nz, vx, vy, vz)
        kk = kutta * rho * cos_a * a_proj
        k0, k1, k2 = _cross(k0 * kk, k1 * kk, k2 * kk, vx, vy, vz)
        eq_d = 2.0 / 3.0 * (s0 + s1 + s2)
        lin_f = 3.0 * math.pi * eq_d
        lin_t = math.pi * eq_d ** 3
        i_max = 8.0 / 15.0 * math.pi * d_mid * d_max ** 4
        ii0, ii1, ii2 = _max_moment(s0, s1, s2), _max_moment(s1, s2, s0), _max_moment(s2, s0, s1)
        mv0 = wx * (angdrag * ii0 + slender * (i_max - ii0))
        mv1 = wy * (angdrag * ii1 + slender * (i_max - ii1))
        mv2 = wz * (angdrag * ii2 + slender * (i_max - ii2))
        drag_lin = mu * lin_f + rho * speed * (a_proj * blunt + slender * (a_max - a_proj))
        drag_ang = mu * lin_t + rho * math.sqrt(mv0 * mv0 + mv1 * mv1 + mv2 * mv2)
        t0 -= drag_ang * wx
        t1 -= drag_ang * wy
        t2 -= drag_ang * wz
        f0 += g0 + k0 - drag_lin * vx
        f1 += g1 + k1 - drag_lin * vy
        f2 += g2 + k2 - drag_lin * vz
        # force at the box centre -> wrench about B
        m0, m1, m2 = _cross(px, py, pz, f0, f1, f2)
        out[0] += f0
        out[1] += f1
        out[2] += f2
        out[3] += t0 + m0
        out[4] += t1 + m1
        out[5] += t2 + m2


mujoco_minval = 1e-15   # mjMINVAL


def strip_boxes_spec(strips, half_thickness=MEMBRANE_HALF_THICKNESS, fluid=True) -> mujoco.MjSpec:
    """A wing body (hinges flap about z and rotation about y through B, as in the rigs) whose geoms
    are the strips as boxes with ``fluidshape="ellipsoid"`` (MuJoCo's defaults otherwise)."""
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    flap = spec.worldbody.add_body(name="flap")
    flap.add_joint(name="flap", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 0, 1])
    flap.mass, flap.inertia = 1e-3, [1e-6, 1e-6, 1e-6]
    # Without an ellipsoid geom of its own the flap link would get MuJoCo's inertia-box fluid
    # model; a 1 um sphere on the axis keeps it on the ellipsoid model with negligible loads.
    hub = flap.add_geom(name="hub", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[1e-6, 0, 0],
                        contype=0, conaffinity=0, density=0)
    if fluid:
        hub.fluid_ellipsoid = 1.0
    wing = flap.add_body(name="wing")
    wing.add_joint(name="rotation", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 1, 0])
    wing.mass, wing.inertia = 1e-3, [1e-6, 1e-6, 1e-6]
    wing.explicitinertial = True
    flap.explicitinertial = True
    for i in range(strips.n):
        g = wing.add_geom(name=f"strip_{i}", type=mujoco.mjtGeom.mjGEOM_BOX,
                          size=[half_thickness, 0.5 * strips.dr[i], 0.5 * strips.c[i]],
                          pos=[0.0, strips.r[i], -0.5 * strips.c[i]], contype=0, conaffinity=0, density=0)
        if fluid:
            g.fluid_ellipsoid = 1.0
    return spec


class MujocoFluidModel(AeroModel):
    """MuJoCo's ellipsoid fluid model on the strips (module docstring).

    Args:
        viscosity: Pa s, dynamic viscosity of the air (rho nu = 1.2 x 1.5e-5).
        half_thickness: m, half-thickness of the strip boxes.
    """

    kernel_api = 2                   # reads the body's motion (free flight)
    name = "mujoco-fluid"
    source = ("MuJoCo 4 ellipsoid fluid model (mj_ellipsoidFluidModel: added mass, Magnus and Kutta lift, "
              "blunt/slender/angular drag, Stokes viscosity), fluidcoef 0.5 0.25 1.5 1.0 1.0")
    notes = ("Each strip is a 1 mm thick box; virtual masses from MuJoCo's compiler; wrench applied through "
             "xfrc_applied (MuJoCo's own fluid forces stay off: the sensor could not see them).")
    coefficient_names = ("blunt_drag", "slender_drag", "angular_drag", "kutta_lift", "magnus_lift",
                         "viscosity", "half_thickness")

    def __init__(self, viscosity=1.8e-5, half_thickness=MEMBRANE_HALF_THICKNESS):
        self.viscosity = float(viscosity)
        self.half_thickness = float(half_thickness)
        self._cache = {}

    def coefficients(self):
        return np.array([*FLUID_COEFFICIENTS, self.viscosity, self.half_thickness])

    def kernel_data(self, strips):
        key = (strips.r.tobytes(), strips.c.tobytes(), strips.dr.tobytes())
        if key not in self._cache:
            m = strip_boxes_spec(strips, self.half_thickness).compile()
            fl = m.geom_fluid.reshape(m.ngeom, -1)
            per_strip = np.concatenate([fl[m.geom(f"strip_{i}").id, 6:12] for i in range(strips.n)])
            self._cache[key] = np.ascontiguousarray(np.concatenate([self.coefficients(), per_strip]))
        return self._cache[key]

    @staticmethod
    def kernel():
        return mujoco_fluid_kernel
