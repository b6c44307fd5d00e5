"""The hover set point in a stateful air's grown wake: the mirror-symmetric part of a deviation against the
vehicle's own mirror image, the linear steady state against a set point built into the error, the grown wake's
beats against plain beat maps, and the controller about it against the LQR it wraps."""
import numpy as np
import pytest

from mjflap.errors import InputError
from mjflap.vehicle.control import beat_lqr, fly_hover
from mjflap.vehicle.model import Vehicle
from mjflap.vehicle.rig import FreeFlightRig
from mjflap.vehicle.stability import COORDINATES, perturbed_state, stability
from mjflap.vehicle.trim import periodicity_error, trim
from mjflap.vehicle.wake_set_point import (
    HELD,
    WakeLqr,
    WakeSetPoint,
    mirror_symmetric,
    steady_state,
    wake_set_point,
)


@pytest.fixture(scope="module")
def paper():
    rig = FreeFlightRig(Vehicle("paper-scale"))
    orbit = trim(rig=rig)
    return rig, orbit, stability(orbit, rig)


def _beat_error(rig, orbit, d):
    start = perturbed_state((orbit.qpos, orbit.qvel, orbit.joint_acc), d)
    rig.set_state(*start)
    rig.fly(rig.vehicle.beat_commands(rig.model, orbit.drive))
    return periodicity_error((orbit.qpos, orbit.qvel, orbit.joint_acc), rig.flight_state())


def test_the_symmetric_part_is_what_a_symmetric_start_keeps_and_an_antisymmetric_one_loses(paper):
    """A start moved in pitch and forward speed only stays mirror-symmetric over a beat: its error is its own
    symmetric part; the linear response to a start moved in roll and side speed only is antisymmetric: its
    symmetric part is round-off (the sign convention of the right wing's joints is the vehicle's, not assumed)."""
    rig, orbit, _ = paper
    d = np.zeros(len(COORDINATES))
    d[COORDINATES.index("pitch")], d[COORDINATES.index("vx")] = 0.02, 0.05
    e = _beat_error(rig, orbit, d)
    assert np.abs(e).max() > 1e-3
    assert np.allclose(mirror_symmetric(e, COORDINATES), e, rtol=0, atol=1e-9 * np.abs(e).max())
    d[:] = 0.0
    d[COORDINATES.index("roll")], d[COORDINATES.index("vy")] = 2e-5, 5e-5
    e = _beat_error(rig, orbit, d) - _beat_error(rig, orbit, -d)     # the linear part: odd in d
    assert np.abs(e).max() > 1e-6
    assert np.abs(mirror_symmetric(e, COORDINATES)).max() < 1e-6 * np.abs(e).max()
    s = mirror_symmetric(e + 1.0, COORDINATES)
    assert np.array_equal(mirror_symmetric(s, COORDINATES), s)
    with pytest.raises(InputError, match="one entry per coordinate"):
        mirror_symmetric(e[:5], COORDINATES)


def test_the_steady_state_recovers_the_set_point_the_error_was_built_from(paper):
    _, _, st = paper
    rng = np.random.default_rng(3)
    ds = mirror_symmetric(rng.normal(size=len(COORDINATES)) * 1e-2, COORDINATES)
    for h in HELD:
        ds[COORDINATES.index(h)] = 0.0
    du = np.array([0.02, -0.01, 0.0, 0.0])       # the rotation phase differential is held (steady_state)
    c = -((st.monodromy - np.eye(len(COORDINATES))) @ ds + st.drive @ du)
    got_ds, got_du = steady_state(st, c, COORDINATES)
    assert np.allclose(got_ds, ds, rtol=0, atol=1e-8) and np.allclose(got_du, du, rtol=0, atol=1e-8)
    assert all(got_ds[COORDINATES.index(h)] == 0.0 for h in HELD)


def test_the_wake_set_point_needs_a_stateful_air_and_a_sound_range_of_beats(paper):
    rig, orbit, st = paper
    with pytest.raises(InputError, match="needs a stateful air"):
        wake_set_point(orbit, rig, st)
    lattice = FreeFlightRig(Vehicle("paper-scale"), "vortex-lattice")
    with pytest.raises(InputError, match="2 <= first <= last <= 200"):
        wake_set_point(orbit, lattice, st, first=1, last=3)


def test_the_grown_wake_s_beats_carry_the_wake_on(paper):
    """In the lattice (the paper air's orbit and map stand in for its own: the mechanism is checked, not the
    set point's size), the first beat is the from-rest beat map, bit for bit, the next ones fly on in its
    wake and differ, and the rig's wake_start is left as it was."""
    _, orbit, st = paper
    lattice = FreeFlightRig(Vehicle("paper-scale"), "vortex-lattice")
    sp = wake_set_point(orbit, lattice, st, first=2, last=2)
    assert lattice.wake_start is None
    assert sp.errors.shape == (2, len(COORDINATES)) and sp.beats == (2, 2)
    assert np.array_equal(sp.errors[0], _beat_error(lattice, orbit, np.zeros(len(COORDINATES))))
    lattice.set_state(orbit.qpos, orbit.qvel, orbit.joint_acc)
    lattice.fly(lattice.vehicle.beat_commands(lattice.model, orbit.drive))
    lattice.wake_start = lattice.wake_here()
    assert np.array_equal(sp.errors[1], _beat_error(lattice, orbit, np.zeros(len(COORDINATES))))
    assert np.abs(sp.errors[1] - sp.errors[0]).max() > 1e-6
    assert np.array_equal(sp.error, mirror_symmetric(sp.errors[1:].mean(axis=0), COORDINATES))
    ds, du = steady_state(st, sp.error, COORDINATES)
    assert np.array_equal(sp.state, ds) and np.array_equal(sp.drive, du)
    with pytest.raises(InputError, match="iterations = 0 is outside the allowed range"):
        wake_set_point(orbit, lattice, st, first=2, last=3, iterations=0)


def test_the_controller_about_a_set_point_is_the_lqr_about_it(paper):
    """With no set point the flight is the LQR's, bit for bit; with one, its law is du - K (e - ds) - K_i S."""
    rig, orbit, st = paper
    lqr = beat_lqr(orbit, st)
    n = len(COORDINATES)
    none = WakeSetPoint(state=np.zeros(n), drive=np.zeros(st.drive.shape[1]), error=np.zeros(n),
                        errors=np.zeros((2, n)))
    d = np.zeros(n)
    d[0], d[3] = 3e-3, np.radians(3.0)
    start = perturbed_state((orbit.qpos, orbit.qvel, orbit.joint_acc), d)
    a = fly_hover(orbit, rig, start, 5, lqr)
    b = fly_hover(orbit, rig, start, 5, WakeLqr(lqr, none))
    assert np.array_equal(a.deviation, b.deviation) and np.array_equal(a.drive, b.drive)
    ds, du = np.zeros(n), np.array([0.01, -0.02, 0.005, 0.003])
    ds[COORDINATES.index("pitch")] = 0.03
    law, ref = WakeLqr(lqr, WakeSetPoint(state=ds, drive=du, error=none.error, errors=none.errors)).law(), lqr.law()
    e = np.linspace(-1e-3, 1e-3, n)
    for _ in range(3):                                           # the integral sums run alike
        assert np.allclose(law(e), du + ref(e - ds), rtol=0, atol=1e-15)


def test_the_controller_about_a_set_point_flies_an_lqr_of_fewer_inputs(paper):
    """An LQR designed on the first three inputs (``beat_lqr(inputs=3)``) about a set point of all four: its
    law moves the first three by the LQR's change about the set point and leaves the fourth at the set
    point's, and it flies (the drive's clip takes the whole change)."""
    rig, orbit, st = paper
    three = beat_lqr(orbit, st, inputs=3)
    n = len(COORDINATES)
    ds, du = np.zeros(n), np.array([0.01, -0.02, 0.005, 0.003])
    ds[COORDINATES.index("pitch")] = 0.03
    sp = WakeSetPoint(state=ds, drive=du, error=np.zeros(n), errors=np.zeros((2, n)))
    law, ref = WakeLqr(three, sp).law(), three.law()
    e = np.linspace(-1e-3, 1e-3, n)
    for _ in range(3):
        got, want = law(e), ref(e - ds)
        assert got.shape == (4,) and got[3] == du[3]
        assert np.allclose(got[:3], du[:3] + want, rtol=0, atol=1e-15)
    flight = fly_hover(orbit, rig, (orbit.qpos, orbit.qvel, orbit.joint_acc), 2, WakeLqr(three, sp))
    assert np.allclose(flight.drive[:, 3], np.degrees(du[3]), rtol=0, atol=1e-12)
