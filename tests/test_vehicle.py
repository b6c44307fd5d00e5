"""The free-flight vehicle and its rig: the presets state what they claim, the body falls at g in vacuum,
momentum follows the applied forces, a symmetric beat neither rolls nor yaws, a differential one rolls
the right way, and the compiled loop flies as its plain reference does, the same way every time."""
import math

import mujoco
import numpy as np
import pytest

from mjflap.errors import InputError
from mjflap.geometry.mass import lamina_mass_properties
from mjflap.resources import model_file
from mjflap.vehicle.model import PRESETS, Vehicle, WingDrive
from mjflap.vehicle.rig import FreeFlightRig
from tests.test_models import _steps_without_warnings


def _start(rig, drive):
    """The rest keyframe with the wings on their references' first sample."""
    m = rig.model
    th, dth, _ = rig.vehicle.beat_references(drive)
    q, v = m.key("rest").qpos.copy(), np.zeros(m.nv)
    jq, jv = rig.joint_indices()
    q[jq], v[jv] = th[0], dth[0]
    rig.set_state(q, v)
    return rig.vehicle.beat_commands(m, drive)


def _euler_angles(quat):
    """(roll, pitch, yaw) rad of a body quaternion (w, x, y, z), z-y-x order."""
    w, x, y, z = quat
    return (math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y)),
            math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x)))),
            math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)))


def test_the_hummingbird_preset_is_purdues_numbers():
    v = Vehicle("hummingbird")
    rig = FreeFlightRig(v)
    assert rig.mass == pytest.approx(12.45e-3, rel=1e-12)
    assert v.strips.length == pytest.approx(0.070, rel=1e-12)
    assert v.strips.mean_chord == pytest.approx(0.0212, rel=1e-3)       # strips of the piecewise-linear table
    assert 1.0 / (rig.timestep * v.steps_per_beat) == pytest.approx(34.0, rel=1e-12)
    # its wings are the lamina of the scaled planform, as the MJCF states them (7 digits)
    lam = lamina_mass_properties(v.planform, float(rig.model.body("left_wing").mass[0]))
    b = rig.model.body("left_wing")
    np.testing.assert_allclose(b.ipos, lam.com, rtol=1e-6)
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, b.iquat)
    R = R.reshape(3, 3)
    np.testing.assert_allclose(R @ np.diag(b.inertia) @ R.T, lam.inertia, rtol=1e-5, atol=1e-6 * lam.inertia.max())


def test_the_paper_scale_vehicle_is_the_designed_thorax_with_a_stated_margin():
    import json
    v = Vehicle("paper-scale")
    rig = FreeFlightRig(v)
    designed = json.load(open(model_file("thorax", "designed.json")))
    assert v.f == pytest.approx(designed["omega_e"] / (2 * math.pi), rel=1e-12)
    assert v.strips.length == pytest.approx(designed["span"], rel=1e-12)
    I = rig.model.body("left_wing").inertia
    J = np.array([[designed["jx"], 0, 0], [0, designed["jy"], designed["jyz"]], [0, designed["jyz"], designed["jz"]]])
    assert sorted(I) == pytest.approx(sorted(np.linalg.eigvalsh(J)), rel=1e-9)
    # 54.8 g: 80 % of the weight the designed thorax's F_v of 0.3361 N per wing lifts (README)
    assert rig.weight == pytest.approx(0.8 * 2 * 0.3361, rel=2e-3)


@pytest.mark.parametrize("name", PRESETS)
def test_each_vehicle_scene_steps_without_warnings_and_its_servos_are_stiff(name):
    v = Vehicle(name)
    m = mujoco.MjModel.from_xml_path(model_file("vehicle", v.preset.model))
    assert m.opt.density == 0 and m.opt.viscosity == 0
    _steps_without_warnings(m)
    rig = FreeFlightRig(v)
    d = mujoco.MjData(rig.model)
    mujoco.mj_resetDataKeyframe(rig.model, d, rig.model.key("rest").id)
    mujoco.mj_forward(rig.model, d)
    M = np.zeros((rig.model.nv, rig.model.nv))
    mujoco.mj_fullM(rig.model, d, M)
    _, dofs = rig.joint_indices()
    for (kp, kv), dof in zip(v.servo_gains(rig.model), dofs):
        wn = math.sqrt(kp / M[dof, dof])
        assert wn > 10 * 2 * math.pi * v.f          # the servos follow the beat's first harmonics closely
        assert 0.7 < kv / (2 * M[dof, dof] * wn) < 1.5


def test_a_vehicle_in_vacuum_falls_at_g():
    """Wings held still, no air: semi-implicit Euler's exact fall z_n = z_0 - g dt^2 n (n + 1) / 2, no turn."""
    rig = FreeFlightRig(Vehicle("hummingbird"), None)
    m = rig.model
    rig.set_state(m.key("rest").qpos, np.zeros(m.nv))
    n = 2000
    rec = rig.fly(np.zeros((n, m.nu)))
    q, _ = rig.state()
    dt, g = rig.timestep, 9.81
    assert q[2] == pytest.approx(1.0 - g * dt * dt * n * (n + 1) / 2, rel=1e-12)
    np.testing.assert_allclose(q[3:7], [1, 0, 0, 0], atol=1e-12)
    assert np.all(rec.force == 0) and np.all(rec.aero == 0)


@pytest.mark.parametrize("name", PRESETS)
def test_momentum_follows_the_air_and_gravity(name):
    """The whole vehicle's momentum changes by the time integral of the wings' air and its weight (to the
    integrator's O(dt) over two beats)."""
    rig = FreeFlightRig(Vehicle(name))
    cmd = _start(rig, WingDrive(60.0))
    m, d = rig.model, rig.data

    def momentum():
        mujoco.mj_forward(m, d)
        mujoco.mj_subtreeVel(m, d)
        return rig.mass * d.subtree_linvel[m.body("body").id].copy()
    p0 = momentum()
    rec = rig.fly(np.tile(cmd, (2, 1)))
    T = 2 * cmd.shape[0] * rig.timestep
    impulse = (rec.mean_force + rig.mass * m.opt.gravity) * T
    scale = rig.weight * T
    assert np.abs(rec.mean_force).max() > 0.5 * rig.weight        # the air did work here
    np.testing.assert_allclose(momentum() - p0, impulse, atol=2e-3 * scale)


@pytest.mark.parametrize("name", PRESETS)
def test_a_symmetric_beat_neither_rolls_nor_yaws_and_a_differential_one_rolls(name):
    """Mirror-symmetric wings keep the body in its plane of symmetry (y, roll, yaw and their rates ~ round-off);
    a larger left amplitude lifts the left side (roll rate > 0 about x forward), and the mirrored
    differential rolls the other way by the same amount."""
    rig = FreeFlightRig(Vehicle(name))
    rig.fly(np.tile(_start(rig, WingDrive(60.0)), (3, 1)))
    q, v = rig.state()
    roll, _, yaw = _euler_angles(q[3:7])
    assert max(abs(q[1]), abs(roll), abs(yaw), abs(v[1]), abs(v[3]), abs(v[5])) < 1e-10
    rates = []
    for diff in (10.0, -10.0):
        rig.fly(_start(rig, WingDrive(60.0, differential_deg=diff)))
        rates.append(rig.state()[1][3])
    assert rates[0] > 0.1
    assert rates[1] == pytest.approx(-rates[0], rel=1e-9)


def test_the_differential_rotation_phase_is_eq_18s_phi_r_moved_on_each_wing():
    """The drive's rotation advance (an exact shift of the sampled rotation's Fourier series) against Eq. 18's
    own closed form at phi_r = +-10 deg (``beat_reference``, from the forcing's spectrum): the left wing's
    rotation is the phi_r = +10 beat, the right's the mirrored -10 beat, the flaps untouched; no advance is
    the nominal beat bit for bit."""
    from dataclasses import replace

    from mjflap.geometry.kinematics import beat_reference
    v = Vehicle("paper-scale")
    nominal = v.beat_references(WingDrive(60.0, differential_deg=4.0))
    zero = v.beat_references(WingDrive(60.0, differential_deg=4.0, rotation_phase_differential_deg=0.0))
    assert all(np.array_equal(a, b) for a, b in zip(nominal, zero))
    th, dth, _ = v.beat_references(WingDrive(60.0, differential_deg=4.0, rotation_phase_differential_deg=20.0))
    assert np.array_equal(th[:, [0, 2]], nominal[0][:, [0, 2]]) and np.array_equal(dth[:, [0, 2]],
                                                                                    nominal[1][:, [0, 2]])
    for col, sign, amp, phi in ((1, 1.0, 62.0, 10.0), (3, -1.0, 58.0, -10.0)):
        ref = beat_reference(replace(v.kinematics, theta_f_deg=amp, phi_r_deg=phi), v.f, v.steps_per_beat, 0)
        assert np.abs(sign * th[:, col] - ref.theta_r).max() < 1e-6
        # Eq. 18's rotation is not band-limited at the 400 samples (test_vehicle_kinematics): its closed-form
        # rate differs from the shifted series' by what lies above the samples' Nyquist frequency
        assert np.abs(sign * dth[:, col] - ref.dtheta_r).max() < 1e-4 * np.abs(ref.dtheta_r).max()
        assert np.abs(ref.theta_r - nominal[0][:, col] * sign).max() > 0.1      # it did move


@pytest.mark.parametrize("name", PRESETS)
def test_a_differential_rotation_phase_rolls_and_its_mirror_rolls_back(name):
    """Flipping one wing earlier and the other later rolls the body; the mirrored change rolls it the other way
    by the same amount (mirror symmetry of the vehicle and of the advance)."""
    rig = FreeFlightRig(Vehicle(name))
    rates = []
    for phase in (20.0, -20.0):
        rig.fly(_start(rig, WingDrive(60.0, rotation_phase_differential_deg=phase)))
        rates.append(rig.state()[1][3])
    assert abs(rates[0]) > 0.1
    assert rates[1] == pytest.approx(-rates[0], rel=1e-9)


def test_the_compiled_loop_flies_as_the_plain_reference_and_repeats():
    rig = FreeFlightRig(Vehicle("paper-scale"), "sane-dickinson")
    runs = []
    for loop in ("compiled", "python", "compiled"):
        cmd = _start(rig, WingDrive(60.0, offset_deg=5.0, differential_deg=4.0))
        rec = rig.fly(np.tile(cmd, (2, 1)), every=7, loop=loop)
        runs.append((rec, rig.state()))
    (a, sa), (b, sb), (c, sc) = runs
    for field in ("qpos", "qvel", "aero", "force", "moment", "mean_force", "mean_moment"):
        x, y = getattr(a, field), getattr(b, field)
        np.testing.assert_allclose(x, y, rtol=1e-9, atol=1e-9 * np.abs(x).max(), err_msg=field)
        assert np.array_equal(x, getattr(c, field)), field                   # the same flight, bit for bit
    assert np.array_equal(sa[0], sc[0]) and np.array_equal(sa[1], sc[1])
    assert a.t[1] - a.t[0] == pytest.approx(7 * rig.timestep)


def test_bad_vehicle_input_is_refused_in_one_line():
    with pytest.raises(InputError, match=r"vehicle = 'bat' must be one of paper-scale, hummingbird"):
        Vehicle("bat")
    from mjflap.aero.paper import PaperModel

    class Blind(PaperModel):        # a model written for the first kernel API: it reads no body motion
        kernel_api = 1
    blind = Blind()
    blind.name = "blind"
    with pytest.raises(InputError, match=r"air = 'blind' cannot fly on a free body") as e:
        FreeFlightRig(Vehicle("hummingbird"), blind)
    assert "\n" not in str(e.value)
    with pytest.raises(InputError, match=r"amplitude = 95.0 deg is outside the allowed range \(0, 90\] deg"):
        WingDrive(95.0)
    with pytest.raises(InputError, match=r"a wing's amplitude .* = 95 deg is outside"):
        WingDrive(85.0, differential_deg=20.0)
    for bad in (61.0, -60.5, math.nan):
        with pytest.raises(InputError, match=r"rotation_phase_differential = .* deg is outside the allowed range "
                                             r"\[-60, 60\] deg$"):
            WingDrive(60.0, rotation_phase_differential_deg=bad)


@pytest.mark.parametrize("build, says", [
    (lambda: Vehicle(["paper-scale"]), "vehicle = ['paper-scale'] must be one of paper-scale, hummingbird"),
    (lambda: Vehicle(strips=True), "strips = True is outside the allowed range [1, 10000]"),
    (lambda: FreeFlightRig("paper-scale"), "vehicle = 'paper-scale' must be a Vehicle"),
    (lambda: FreeFlightRig(Vehicle(), rho=-1.0), "rho = -1.0 kg/m^3 is outside the allowed range [0.001, 10000]"),
    (lambda: FreeFlightRig(Vehicle(), rho=math.nan), "rho = nan must be a finite number"),
    (lambda: FreeFlightRig(Vehicle(), rho="1.2"), "rho = '1.2' is not a number"),
    (lambda: FreeFlightRig(Vehicle(), split_added_inertia="yes"), "split_added_inertia = 'yes' must be True or False"),
])
def test_a_vehicle_or_rig_of_the_wrong_type_is_refused_in_one_line(build, says):
    """Each was a TypeError or AttributeError, or (a bool for strips, a negative or NaN air density, a string for
    the split) taken without a word."""
    with pytest.raises(InputError) as e:
        build()
    assert says in str(e.value) and "\n" not in str(e.value)


def test_the_vortex_lattice_flies_each_wing_with_its_own_wake():
    """A stateful air flies one instance per wing, each returned to rest by ``set_state``: a mirror-symmetric
    beat keeps the body in its plane of symmetry with two wakes (one wake for both wings would not), the
    compiled loop flies as the plain reference (to 1e-4 of each signal's scale: a wake step can move by one
    physics step on round-off, as on the fixed rig), and the same start flies the same flight bit for bit."""
    rig = FreeFlightRig(Vehicle("paper-scale"), "vortex-lattice")
    left, right = rig.wing_airs
    assert left is rig.air and right is not left and right.stateful
    runs = []
    for loop in ("compiled", "python", "compiled"):
        cmd = _start(rig, WingDrive(60.0))[:150]
        rec = rig.fly(cmd, every=5, loop=loop)
        runs.append((rec, rig.state()))
        assert left.wake()["steps"] == right.wake()["steps"] == 150
    (a, sa), (b, sb), (c, sc) = runs
    q, v = sa
    roll, _, yaw = _euler_angles(q[3:7])
    assert max(abs(q[1]), abs(roll), abs(yaw), abs(v[1]), abs(v[3]), abs(v[5])) < 1e-9
    assert np.abs(a.force[:, 2]).max() > 0.1
    for field in ("qpos", "qvel", "aero", "force", "moment"):
        x, y = getattr(a, field), getattr(b, field)
        np.testing.assert_allclose(x, y, rtol=0, atol=1e-4 * np.abs(x).max(), err_msg=field)
        assert np.array_equal(x, getattr(c, field)), field


def test_a_flight_started_in_the_wake_another_left_carries_it_on():
    """``wake_here`` re-expresses each wing's wake about where the body is and moves its clock back; a flight
    started there with ``wake_start`` flies as the flight that had not stopped (to 1e-9 of each signal's
    scale: the re-expressed wake points differ in their last bits), not as one from rest."""
    rig = FreeFlightRig(Vehicle("paper-scale"), "vortex-lattice")
    cmd = _start(rig, WingDrive(60.0, offset_deg=5.0))
    start = rig.flight_state()
    whole = rig.fly(cmd[:160])
    rig.set_state(*start)
    rig.fly(cmd[:80])
    here, wake = rig.flight_state(), rig.wake_here()
    rig.wake_start = wake
    rig.set_state(*here)
    cut = rig.fly(cmd[80:160])
    rig.wake_start = None
    rig.set_state(*here)
    rest = rig.fly(cmd[80:160])
    for field in ("qpos", "qvel", "aero"):
        x, y = getattr(whole, field)[80:], getattr(cut, field)
        np.testing.assert_allclose(y, x, rtol=0, atol=1e-9 * np.abs(x).max(), err_msg=field)
    assert np.abs(rest.aero - whole.aero[80:]).max() > 0.01 * np.abs(whole.aero).max()


def test_a_wake_to_carry_on_needs_a_stateful_air_that_has_flown():
    with pytest.raises(InputError, match="wake_here needs a stateful air"):
        FreeFlightRig(Vehicle("paper-scale"), "paper").wake_here()
    from mjflap.aero.vortex_lattice import VortexLatticeModel
    with pytest.raises(ValueError, match="has flown nothing yet"):
        VortexLatticeModel().rebased(0.0)


QUASI_STEADY_FLIGHT_SHA256 = {
    "sane-dickinson": "f7fadfe142cfb5e64e62f7ed6f047b1bda403337479785810656f0711e07a91f",
    "paper": "d36060b23ec1c7b54fa9f467b5cbf6664f9707333cbd8e5426c04b9a82850606",
}
"""sha256 of two beats of free flight (qpos, qvel, aero, force, moment) from the rest keyframe, computed on the
code before the rig could split the rotation hinges' added inertia (commit 46ab385)."""


@pytest.mark.parametrize("air", sorted(QUASI_STEADY_FLIGHT_SHA256))
def test_a_quasi_steady_free_flight_is_the_old_codes_bit_for_bit(air):
    import hashlib
    rig = FreeFlightRig(Vehicle("paper-scale"), air)
    assert rig.split == 0.0 and not np.any(rig.model.dof_armature)
    rig.set_state(rig.model.key("rest").qpos, np.zeros(rig.model.nv))
    cmd = rig.vehicle.beat_commands(rig.model, WingDrive(60.0, offset_deg=5.0, differential_deg=4.0))
    rec = rig.fly(np.tile(cmd, (2, 1)))
    h = hashlib.sha256()
    for a in (rec.qpos, rec.qvel, rec.aero, rec.force, rec.moment):
        h.update(np.ascontiguousarray(a).tobytes())
    assert h.hexdigest() == QUASI_STEADY_FLIGHT_SHA256[air]


def test_the_split_added_inertia_damps_the_rotation_hinges_step_rate_ringing():
    """``split_added_inertia=True`` puts Theodorsen's flat-plate added inertia about the leading edge on each
    rotation hinge's armature (and M a_{k-1} on its qfrc_applied): the compiled loop flies it as the plain
    reference does (to 1e-4 of each signal's scale, as the lattice's other loop test), and the rotation hinge's
    step-to-step ringing from the lattice's explicit added mass (the RMS of its acceleration's second
    difference over the RMS of the acceleration, 150 steps from rest into a 60 deg beat) falls by more than
    half (docs/background/vortex-lattice.md, On a free body, gives the figures)."""
    from mjflap.vehicle.rig import rotation_added_inertia
    ringing, runs = {}, []
    for split, loop in ((False, "compiled"), (True, "compiled"), (True, "python")):
        rig = FreeFlightRig(Vehicle("paper-scale"), "vortex-lattice", split_added_inertia=split)
        st = rig.vehicle.strips
        M = 9.0 * math.pi / 128.0 * rig.rho * sum(c ** 4 * dr for c, dr in zip(st.c, st.dr))
        assert rotation_added_inertia(st, rig.rho) == pytest.approx(M, rel=1e-12)
        jq, jv = rig.joint_indices()
        expect = np.zeros(rig.model.nv)
        if split:
            expect[jv[[1, 3]]] = M
        np.testing.assert_allclose(rig.model.dof_armature, expect, rtol=1e-12, atol=0)
        assert rig.split == pytest.approx(M if split else 0.0, rel=1e-12)
        rig.set_state(rig.model.key("rest").qpos, np.zeros(rig.model.nv))
        rec = rig.fly(rig.vehicle.beat_commands(rig.model, WingDrive(60.0))[:150], loop=loop)
        a = np.diff(rec.qvel[:, jv[1]]) / rig.timestep
        ringing[split] = np.sqrt(np.mean(np.diff(a, 2) ** 2)) / np.sqrt(np.mean(a ** 2))
        if split:
            runs.append(rec)
    assert ringing[True] < 0.5 * ringing[False]
    a, b = runs
    for field in ("qpos", "qvel", "aero", "force", "moment"):
        x, y = getattr(a, field), getattr(b, field)
        np.testing.assert_allclose(x, y, rtol=0, atol=1e-4 * np.abs(x).max(), err_msg=field)
