"""The wing's rotational inertial power (Sec. V) and the claim built on it."""
import numpy as np
import pytest

from mjflap.geometry.frames import wing_angular_acceleration, wing_angular_velocity
from mjflap.geometry.kinematics import KinematicParams, reference_motion
from mjflap.geometry.mass import MassProperties
from mjflap.lab.inertial import rotation_inertial_power, rotation_inertial_torque
from mjflap.paper import points
from mjflap.paper.claims import CLAIMS, NOT, REPRODUCED


def _wing(com=(0.0, 0.11, -0.03), mass=0.012):
    I = np.diag([2.0e-4, 1.0e-5, 1.9e-4])
    return MassProperties(mass=mass, com=np.array(com), inertia=I)


def _motion(phi=5.0):
    return reference_motion(KinematicParams(theta_f_deg=80.0, alpha_d_deg=35, alpha_u_deg=35, phi_r_deg=phi), 2.0,
                            2048, 1)


def test_all_three_components_average_to_zero():
    """omega . dH/dt = dT/dt: the kinetic energy is periodic, so the whole inertial power averages
    to zero over a beat; only the rotation-axis share may not."""
    m, w = _motion(), _wing()
    om = wing_angular_velocity(m.theta_r, m.dtheta_f, m.dtheta_r)
    dom = wing_angular_acceleration(m.theta_r, m.dtheta_f, m.dtheta_r, m.ddtheta_f, m.ddtheta_r)
    J = w.inertia_about_origin()
    full = np.sum((dom @ J.T + np.cross(om, om @ J.T)) * om, axis=1)
    scale = np.mean(np.abs(full))
    assert abs(np.mean(full)) < 1e-5 * scale   # sampled beat: spectral derivatives of a clipped forcing
    assert abs(np.mean(rotation_inertial_power(m, w))) > 1e-3 * scale


def test_rotation_axis_torque_against_lagrange():
    """tau_y = d/dt(dT/d dtheta_r) - dT/dtheta_r, with T the kinetic energy, by finite differences."""
    m, w = _motion(), _wing()
    J = w.inertia_about_origin()

    def T(thr, dthf, dthr):
        om = wing_angular_velocity(np.asarray(thr), np.asarray(dthf), np.asarray(dthr))
        return 0.5 * np.einsum("...i,ij,...j->...", om, J, om)
    h = 1e-6
    p = (T(m.theta_r, m.dtheta_f, m.dtheta_r + h) - T(m.theta_r, m.dtheta_f, m.dtheta_r - h)) / (2 * h)
    dt = m.t[1] - m.t[0]
    dp = (np.roll(p, -1) - np.roll(p, 1)) / (2 * dt)
    dT = (T(m.theta_r + h, m.dtheta_f, m.dtheta_r) - T(m.theta_r - h, m.dtheta_f, m.dtheta_r)) / (2 * h)
    tau = rotation_inertial_torque(m, w)
    assert np.max(np.abs(tau - (dp - dT))) < 1e-2 * np.max(np.abs(tau))   # second-order differences in t


def test_centre_of_mass_on_the_axis_and_symmetric_inertia_gives_no_mean_power():
    m = _motion()
    w = MassProperties(mass=0.0, com=np.zeros(3), inertia=np.diag([1e-4, 1e-5, 1e-4]))
    p = rotation_inertial_power(m, w)     # only J_y ddtheta_r dtheta_r = d/dt(J_y dtheta_r^2 / 2) is left
    assert abs(np.mean(p)) < 1e-5 * np.mean(np.abs(p))


def _pt(exp, pid, tf, dt, phi, p_rot, p_in, alpha=35.0):
    return {"id": pid, "params": {"theta_f_deg": tf, "delta_t": dt, "phi_r_deg": phi, "alpha_deg": alpha},
            "measured": {"P_rot": p_rot}, "inertial": {"P_rot_inertial": p_in, "P_rot_with_inertia": p_rot + p_in}}


@pytest.mark.parametrize("p_in, verdict", [(-0.02, REPRODUCED), (0.0, NOT), (0.05, NOT)])
def test_inertial_claim_verdicts(p_in, verdict):
    phis = [-10.0, 0.0, 10.0, 20.0]
    exp2 = [_pt("exp2", f"e2_{dt}_{phi}", 90.0, dt, phi, 0.001 * phi, p_in) for dt in (90.0, 150.0, 3000.0)
            for phi in phis]
    exp3 = [_pt("exp3", f"e3_{a}", 90.0, 150.0, 0.0, 0.001 * (a - 30), p_in, alpha=a) for a in (20.0, 30.0, 40.0)]
    text, source, needs, fn = CLAIMS["conclusion-9-inertial"]
    v, evidence = fn({"exp2": {"points": exp2}, "exp3": {"points": exp3}})
    assert v == verdict, evidence
    assert "with inertia" in evidence


def test_inertial_claim_without_the_data_says_so():
    exp2 = [{"id": "a", "params": {"theta_f_deg": 90.0, "delta_t": 150.0, "phi_r_deg": 0.0},
             "measured": {"P_rot": 0.0}}]
    v, evidence = CLAIMS["conclusion-9-inertial"][3]({"exp2": {"points": exp2}, "exp3": {"points": []}})
    assert v == NOT and "inertial" in evidence


def test_a_points_inertial_power_uses_the_labs_belief(monkeypatch):
    """Computed from encoder kinematics like a real lab would: with the lab's mass properties of the
    wing (CAD inertia, tared mass and COM), never the simulator's own."""
    flown, fly = [], points.run_flapper

    def run(params, *, config, kinematics=None):
        flown.append(fly(params, config=config, kinematics=kinematics))
        return flown[-1]
    monkeypatch.setattr(points, "run_flapper", run)
    d = points.fly_point({"id": "p", "params": {"theta_f_deg": 80.0, "alpha_deg": 35.0}, "re": 18326.0, "cycles": 1,
                          "physics": "paper", "model": "paper", "beats": False, "seed": 3})
    r = flown[0]
    belief = float(np.mean(rotation_inertial_power(r.encoder, r.lab.mass_properties)))
    truth = float(np.mean(rotation_inertial_power(r.encoder, r.lab.truth)))
    assert d["inertial"]["P_rot_inertial"] == belief
    assert d["inertial"]["P_rot_with_inertia"] == d["measured"]["P_rot"] + belief
    assert abs(belief / truth - 1) > 1e-4        # the lab's belief is not the truth (CAD inertia)
