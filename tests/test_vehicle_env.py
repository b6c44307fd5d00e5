"""The vehicle's Gymnasium environments (mjflap.vehicle.env): gymnasium's own checker passes with no warning,
the same seed flies the same rollout bit for bit (in a vector env's workers too), the servo commands are
``Vehicle.beat_commands``'s (the differential rotation phase's too), the observation is zero on the orbit, the
clock keeps 500 Hz, and the per-beat LQR on the four servo inputs, driving the vehicle through the action space,
holds the hover that open loop (or a mirrored mapping) loses; ``inputs=3`` gives the three-input action. The
ids register on import, and gymnasium's module:id form finds them in a fresh process. With actuation="thorax"
(the session's one thorax trim, put in the environments' cache): the checker, the same seed's rollout, the
excitation commands as ``Vehicle.thorax_commands`` gives them, and the LQR on the four thorax inputs bringing
back an offset that open loop keeps."""
import math
import pathlib
import subprocess
import sys
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from mjflap.errors import InputError
from mjflap.vehicle import env as E
from mjflap.vehicle.model import WingDrive


def _rollout(env, seed, steps, actions=None):
    """(observations (steps + 1, n), rewards (steps,), info t (steps,)) with actions from the action space
    seeded by ``seed`` (or the given (steps, m))."""
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    out, rewards, ts = [obs], [], []
    for i in range(steps):
        a = env.action_space.sample() if actions is None else actions[i]
        obs, r, term, trunc, info = env.step(a)
        out.append(obs)
        rewards.append(r)
        ts.append(info["t"])
        if term or trunc:
            break
    return np.array(out), np.array(rewards), np.array(ts)


@pytest.mark.parametrize("env_id", E.IDS)
def test_gymnasiums_checker_passes_with_no_warning(env_id):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gymnasium.make(env_id)
        check_env(env.unwrapped)
        env.close()


def test_the_same_seed_flies_the_same_rollout_bit_for_bit_and_another_seed_does_not():
    env = gymnasium.make("mjflap/Recover-v0")
    a = _rollout(env, 3, 40)
    b = _rollout(env, 3, 40)
    c = _rollout(env, 4, 40)
    assert a[0].shape == (41, E.OBSERVATION_SIZE) and a[0].dtype == np.float32
    assert all(np.array_equal(x, y) for x, y in zip(a, b))
    assert not np.array_equal(a[0][0], c[0][0])
    # a fresh environment (its own rig, the process's cached orbit) flies it too
    assert all(np.array_equal(x, y) for x, y in zip(a, _rollout(gymnasium.make("mjflap/Recover-v0"), 3, 40)))


def test_a_vector_env_of_two_workers_flies_each_seed_as_a_single_env_does():
    single = gymnasium.make("mjflap/Hover-v0")
    actions = np.random.default_rng(0).uniform(-0.3, 0.3, (12, 2, 4)).astype(np.float32)
    vec = gymnasium.make_vec("mjflap/Hover-v0", num_envs=2, vectorization_mode="async")
    try:
        obs, _ = vec.reset(seed=7)          # the workers are seeded 7 and 8
        seen = [obs]
        for a in actions:
            obs, _, term, trunc, _ = vec.step(a)
            assert not (term.any() or trunc.any())
            seen.append(obs)
    finally:
        vec.close()
    seen = np.array(seen)
    for w in range(2):
        ref = _rollout(single, 7 + w, len(actions), actions[:, w])[0]
        assert np.array_equal(seen[:, w], ref)


def test_the_ids_register_on_import_and_by_module_id_in_a_fresh_process():
    assert all(i in gymnasium.registry for i in E.IDS)
    code = ("import sys, gymnasium\n"
            "assert 'mjflap' not in sys.modules\n"
            # found, imported and built up to its first check (a bad air: no trim is flown)
            "try:\n"
            "    gymnasium.make('mjflap.vehicle.env:mjflap/Hover-v0', air='nonsense')\n"
            "except ValueError as e:\n"
            "    assert 'nonsense' in str(e), e\n"
            "else:\n"
            "    raise SystemExit('a bad air was taken')\n"
            "assert gymnasium.spec('mjflap/Recover-v0').entry_point == 'mjflap.vehicle.env:RecoverEnv'\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr


def test_importing_mjflap_after_gymnasium_registers_the_ids_and_importing_it_alone_loads_no_gymnasium():
    code = ("import sys, gymnasium, mjflap\n"
            "assert gymnasium.spec('mjflap/Hover-v0').entry_point == 'mjflap.vehicle.env:HoverEnv'\n"
            "assert gymnasium.spec('mjflap/Recover-v0').entry_point == 'mjflap.vehicle.env:RecoverEnv'\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    alone = subprocess.run([sys.executable, "-c", "import sys, mjflap; assert 'gymnasium' not in sys.modules"],
                           capture_output=True, text=True, timeout=120)
    assert alone.returncode == 0, alone.stderr


def test_the_servo_commands_are_beat_commands_at_every_phase():
    env = gymnasium.make("mjflap/Hover-v0").unwrapped
    rig, basis = env.rig, env._basis
    N = rig.vehicle.steps_per_beat
    for drive in (env.orbit.drive, WingDrive(70.0, -8.0, 25.0), WingDrive(40.0, 12.0, -30.0),
                  WingDrive(70.0, -8.0, 25.0, 37.5), WingDrive(40.0, 12.0, -30.0, -60.0),
                  WingDrive(59.0, 0.0, 0.0, 0.1)):
        left, right = drive.amplitudes_deg()
        got = basis.commands(np.arange(N), left, right, drive.offset_deg, drive.rotation_phase_differential_deg)
        np.testing.assert_allclose(got, rig.vehicle.beat_commands(rig.model, drive), rtol=1e-12, atol=1e-12)
    phases = np.array([N - 1, 0, 7])            # any samples, in any order; a phase of 0 is the plain table
    np.testing.assert_allclose(basis.commands(phases, 50.0, 40.0, 3.0, -20.0),
                               rig.vehicle.beat_commands(rig.model, WingDrive(45.0, 3.0, 10.0, -20.0))[phases],
                               rtol=1e-12, atol=1e-12)
    plain = (basis.rotation[phases] + math.radians(50.0) * basis.flap[0, phases]
             + math.radians(40.0) * basis.flap[1, phases] + math.radians(3.0) * basis.offset)
    assert np.array_equal(basis.commands(phases, 50.0, 40.0, 3.0, 0.0), plain)
    # the action's mapping: an action of 0 is the orbit's drive, 1 the stated scales, each wing clipped
    d = env.orbit.drive
    assert env.action_space.shape == (4,) and env.observation_space.shape == (E.OBSERVATION_SIZE,)
    assert env.drive(np.zeros(4)) == pytest.approx((*d.amplitudes_deg(), d.offset_deg, 0.0), abs=1e-12)
    left, right, off, phase = env.drive(np.array([0.5, -1.0, 0.25, -0.75]))
    s = E.ACTION_SCALE_DEG
    assert left == pytest.approx(d.amplitude_deg + 0.5 * s[0] + 0.125 * s[2], abs=1e-12)
    assert right == pytest.approx(d.amplitude_deg + 0.5 * s[0] - 0.125 * s[2], abs=1e-12)
    assert off == pytest.approx(d.offset_deg - s[1], abs=1e-12)
    assert phase == pytest.approx(-0.75 * s[3], abs=1e-12) and s[3] == 60.0
    assert env.drive(np.array([1.0, 0.0, 1.0, 0.0]))[0] == E.AMPLITUDE_LIMITS_DEG[1]
    assert env.drive(np.array([0.0, 0.0, 0.0, 5.0]))[3] == 60.0           # clipped to [-1, 1]: the phase's bound


def test_on_the_orbit_the_observation_is_zero_and_the_reward_one_and_the_clock_keeps_500_hz():
    env = gymnasium.make("mjflap/Hover-v0", offset_mm=0.0, tilt_deg=0.0).unwrapped
    obs, info = env.reset(seed=0)
    dt, N = env.rig.timestep, env.rig.vehicle.steps_per_beat
    body = [obs[:12]]
    assert list(obs[12:]) == [1.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    for i in range(300):
        obs, r, term, trunc, info = env.step(np.zeros(4, dtype=np.float32))
        assert not term and info["t"] == pytest.approx((i + 1) / E.CONTROL_HZ, abs=0.5 * dt)
        k = round(info["t"] / dt)
        np.testing.assert_allclose(obs[12:14], [math.cos(2 * math.pi * k / N), math.sin(2 * math.pi * k / N)],
                                   atol=1e-6)
        if info["t"] <= 2.0 / env.rig.vehicle.f:
            body.append(obs[:12])
            assert r > 1.0 - 1e-6
    # the unstable orbit, flown open loop from its start, stays on itself for two beats (the reference is
    # the orbit at the same phase; one sample off would show its motion, e.g. ~1e-2 of the velocity scale)
    assert np.abs(body).max() < 1e-5
    assert len(body) > 50


def test_truncation_and_termination():
    env = gymnasium.make("mjflap/Hover-v0", seconds=0.01)
    env.reset(seed=1)
    flags = [env.step(np.zeros(4, dtype=np.float32))[2:4] for _ in range(5)]
    assert flags == [(False, False)] * 4 + [(False, True)]
    # open loop from a 3 mm, 3 deg kick the unstable orbit leaves its 0.1 m box: terminated, reward 0
    env = gymnasium.make("mjflap/Hover-v0", seconds=5.0)
    obs, rewards, _ = _rollout(env, 1, 2500, np.zeros((2500, 4), dtype=np.float32))
    assert len(rewards) < 2500 and rewards[-1] == 0.0 and np.abs(obs[-1][:3]).max() == 1.0
    assert np.all((rewards[:-1] > 0) & (rewards[:-1] <= 1))


def _fly(env, seed, policy, steps, sign=1.0):
    """(position errors m, attitude errors rad, terminated) of ``steps`` steps under ``policy`` (None: 0)."""
    env.reset(seed=seed)
    pos, att = [], []
    for _ in range(steps):
        a = np.zeros(env.action_space.shape, dtype=np.float32) if policy is None else sign * policy()
        _, _, term, _, info = env.step(a)
        pos.append(info.get("position_error", np.inf))
        att.append(info.get("attitude_error", np.inf))
        if term:
            return np.array(pos), np.array(att), True
    return np.array(pos), np.array(att), False


def test_the_lqr_through_the_action_space_holds_the_hover_that_open_loop_loses():
    env = gymnasium.make("mjflap/Hover-v0").unwrapped
    policy = E.BeatLqrPolicy(env)
    assert policy.gain.gain.shape[0] == 4                   # on the four servo inputs
    env.reset(seed=0)
    assert abs(policy()[3]) > 1e-3                          # the kick's roll asks for the rotation phase
    pos, att, term = _fly(env, 0, policy, 500)              # 1 s from a 3 mm, 3 deg kick
    assert not term and pos.max() < 0.01 and pos[-1] < 0.6 * pos[0] and att[-1] < math.radians(0.5)
    # the same second open loop, or with the action's sign reversed, does not hold it
    for p, sign in ((None, 1.0), (policy, -1.0)):
        pos, _, term = _fly(env, 0, p, 500, sign)
        assert term or pos.max() > 0.02


def test_inputs_3_gives_the_three_input_action_its_rotation_phase_held_at_0_and_the_lqr_on_those_three():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gymnasium.make("mjflap/Recover-v0", inputs=3)
        check_env(env.unwrapped)
    env = env.unwrapped
    assert env.action_space.shape == (3,) and env.observation_space.shape == (E.OBSERVATION_SIZE - 1,)
    four = gymnasium.make("mjflap/Recover-v0").unwrapped
    a = np.array([0.5, -0.2, 0.3], dtype=np.float32)
    assert env.drive(a) == four.drive(np.append(a, 0.0)) and env.drive(a)[3] == 0.0
    # the same actions fly the same flight as the four-input environment's with its 4th at 0
    actions = np.random.default_rng(1).uniform(-0.3, 0.3, (30, 3)).astype(np.float32)
    three = _rollout(env, 5, 30, actions)
    padded = _rollout(four, 5, 30, np.hstack([actions, np.zeros((30, 1), np.float32)]))
    assert np.array_equal(three[0], padded[0][:, :-1]) and not np.any(padded[0][:, -1])
    assert all(np.array_equal(x, y) for x, y in zip(three[1:], padded[1:]))
    with pytest.raises(InputError, match="must be 3 finite numbers in"):
        env.step(np.zeros(4))
    policy = E.BeatLqrPolicy(env)
    assert policy.gain.gain.shape[0] == 3 and policy().shape == (3,)


@pytest.mark.slow
def test_the_lqr_through_the_action_space_recovers_from_a_30_degree_tilt():
    env = gymnasium.make("mjflap/Recover-v0").unwrapped
    policy = E.BeatLqrPolicy(env)
    for seed in (2, 3, 7):                                     # starts tilted 23-25 deg
        pos, att, term = _fly(env, seed, policy, 1000)
        assert not term and att[0] > math.radians(20)
        assert np.all(att[250:] < math.radians(5)) and np.all(pos[:] < 0.05) and pos[-1] < 1e-3


@pytest.mark.parametrize("kwargs, says", [
    ({"vehicle": "dragonfly"}, "vehicle = 'dragonfly' must be one of paper-scale, hummingbird"),
    ({"air": "vortex-lattice:N=0"}, "vortex-lattice option N = '0' is outside the allowed range [1, 200]"),
    ({"air": "nonsense"}, "nonsense"),
    ({"air": None}, "air = None must be an aero model spec"),
    ({"seconds": 0}, "seconds = 0 s is outside the allowed range (0, 600] s"),
    ({"offset_mm": 60}, "offset_mm = 60 mm is outside the allowed range [0, 50] mm"),
    ({"tilt_deg": -1}, "tilt_deg = -1 deg is outside the allowed range [0, 30] deg"),
    ({"render_mode": "human"}, "render_mode = 'human' must be None"),
    ({"inputs": 2}, "inputs = 2 must be None or 3 or 4 (how many of the servo drive's inputs the action sets)"),
    ({"inputs": True}, "inputs = True must be None or 3 or 4"),
    ({"inputs": 3.0}, "inputs = 3.0 must be None or 3 or 4"),             # was a TypeError from a slice
    ({"inputs": 3, "actuation": "thorax"}, "inputs = 3 must be None or 4 (how many of the thorax drive's"),
])
def test_bad_keywords_are_refused_in_one_line(kwargs, says):
    with pytest.raises(InputError) as e:
        E.HoverEnv(**kwargs)
    assert says in str(e.value) and "\n" not in str(e.value)


def test_bad_recover_keywords_actions_and_options_are_refused_in_one_line():
    with pytest.raises(InputError, match=r"tilt_deg = 61 deg is outside the allowed range \[0, 60\] deg"):
        gymnasium.make("mjflap/Recover-v0", tilt_deg=61)       # through gymnasium.make as well
    with pytest.raises(InputError, match=r"rate = 11 rad/s is outside the allowed range \[0, 10\] rad/s"):
        gymnasium.make("mjflap/Recover-v0", rate=11)
    with pytest.raises(InputError, match=r"speed = 1 m/s is outside the allowed range \[0, 0.5\] m/s"):
        gymnasium.make("mjflap/Recover-v0", speed=1)
    env = E.HoverEnv()
    with pytest.raises(gymnasium.error.ResetNeeded):
        env.step(np.zeros(3))
    env.reset(seed=0)
    for bad in (np.zeros(3), [0.0, float("nan"), 0.0, 0.0], "abcd", [[0.0, 1.0], [2.0]]):   # the last two: ValueErrors
        with pytest.raises(InputError, match="must be 4 finite numbers in"):
            env.step(bad)
    assert E.HoverEnv(inputs=np.int64(3)).action_space.shape == (3,)      # a numpy count, as a Python one
    with pytest.raises(InputError, match="take no reset options"):
        env.reset(options={"tilt": 3})


# -- the thorax vehicle's environments (actuation="thorax") -------------------------------------------------
def test_the_thorax_drive_basis_gives_the_vehicles_own_commands_at_every_phase():
    from mjflap.vehicle.model import ThoraxDrive, Vehicle
    from mjflap.vehicle.rig import FreeFlightRig
    rig = FreeFlightRig(Vehicle("paper-scale", actuation="thorax"))
    basis, N = E.ThoraxDriveBasis(rig), rig.vehicle.steps_per_beat
    for drive in (ThoraxDrive(17.0), ThoraxDrive(20.0, 3.0, 4.0, -2.0), ThoraxDrive(8.0, -12.0, -6.0, 10.0)):
        (la, lb), (ra, rb) = drive.per_wing_deg()
        got = basis.commands(np.arange(N), la, lb, ra, rb)
        np.testing.assert_allclose(got, rig.vehicle.beat_commands(rig.model, drive), rtol=1e-12, atol=1e-12)
    phases = np.array([N - 1, 0, 7])            # any samples, in any order
    np.testing.assert_allclose(basis.commands(phases, 20.0, 1.0, 18.0, -1.0),
                               rig.vehicle.beat_commands(rig.model, ThoraxDrive(19.0, 0.0, 2.0, 2.0))[phases],
                               rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("kwargs, says", [
    ({"actuation": "muscle"}, "actuation = 'muscle' must be one of servo, thorax"),
    ({"actuation": "thorax", "vehicle": "hummingbird"}, "drives the paper-scale vehicle only"),
    ({"actuation": "thorax", "thorax": 3}, "thorax = 3 must be a thorax design file's path"),
    # a path object is a path, as for Vehicle (it was refused as no string)
    ({"actuation": "thorax", "thorax": pathlib.Path("/nonexistent/design.json")}, "does not exist"),
    ({"thorax": "models/thorax/designed.json"}, "actuation = 'servo'"),
])
def test_a_bad_thorax_choice_is_refused_in_one_line_before_any_trim(kwargs, says):
    with pytest.raises(InputError) as e:
        gymnasium.make("mjflap/Hover-v0", **kwargs)
    assert says in str(e.value) and "\n" not in str(e.value)


def _thorax_rig(params):
    from mjflap.vehicle.model import Vehicle
    from mjflap.vehicle.rig import FreeFlightRig
    return FreeFlightRig(Vehicle("paper-scale", actuation="thorax", thorax=params))


def test_two_thorax_designs_made_in_memory_that_differ_get_two_orbits(monkeypatch):
    """``hover_orbit``'s cache and its check of a given orbit tell two ``ThoraxParams`` apart by their values:
    a design in memory that differs in one parameter is trimmed anew and is refused another's orbit (every
    design in memory was called "ThoraxParams", so its orbit passed for any other's); equal values share one."""
    from types import SimpleNamespace

    from mjflap.thorax.params import load_thorax_params
    from mjflap.vehicle.model import THORAX_DESIGN
    a = load_thorax_params(THORAX_DESIGN)
    b = a.with_(kf1=1.01 * a.kf1)
    rig_a, rig_b, rig_a2 = _thorax_rig(a), _thorax_rig(b), _thorax_rig(a.with_())
    monkeypatch.setattr(E, "_ORBITS", {})
    monkeypatch.setattr(E, "trim", lambda rig: SimpleNamespace(trimmed_for=rig.vehicle.thorax))
    air = rig_a.vehicle.preset.air
    first, second = E.hover_orbit(rig_a, "paper-scale", air), E.hover_orbit(rig_b, "paper-scale", air)
    assert first.trimmed_for == a and second.trimmed_for == b
    assert E.hover_orbit(rig_a2, "paper-scale", air) is first                       # equal values: one orbit
    # an orbit of design a, as trim.trim makes it (its record names the design as the vehicle does)
    orbit_a = SimpleNamespace(record=SimpleNamespace(vehicle="paper-scale", actuation="thorax", air=rig_a.air.name,
                                                     thorax_design=rig_a.vehicle.thorax_source), thorax=a)
    assert E.hover_orbit(rig_a2, "paper-scale", air, orbit=orbit_a) is orbit_a
    with pytest.raises(InputError, match="not of this rig's") as e:
        E.hover_orbit(rig_b, "paper-scale", air, orbit=orbit_a)
    assert "\n" not in str(e.value)


@pytest.fixture(scope="module")
def thorax_env(thorax_orbit, tmp_path_factory):
    """The session's thorax orbit given to the environments' cache (``hover_orbit(orbit=)``), so no environment
    here trims again; yields a Hover-v0 thorax environment's unwrapped instance."""
    from mjflap.resources import model_file
    from mjflap.vehicle.model import Vehicle
    from mjflap.vehicle.rig import FreeFlightRig
    rig, orbit = thorax_orbit
    air = rig.vehicle.preset.air
    assert E.hover_orbit(rig, "paper-scale", air, orbit=orbit) is orbit
    with pytest.raises(InputError, match="not of this rig's"):         # a servo trim is not the thorax's
        E.hover_orbit(rig, "paper-scale", air, orbit=gymnasium.make("mjflap/Hover-v0").unwrapped.orbit)
    import json
    design = json.loads(open(model_file("thorax", "designed.json")).read())
    other = tmp_path_factory.mktemp("design") / "other.json"            # another design's values
    other.write_text(json.dumps(dict(design, kf1=1.01 * rig.vehicle.thorax.kf1)))
    other_rig = FreeFlightRig(Vehicle("paper-scale", actuation="thorax", thorax=str(other)))
    with pytest.raises(InputError, match="thorax design"):              # nor is another design's
        E.hover_orbit(other_rig, "paper-scale", air, orbit=orbit)
    same = tmp_path_factory.mktemp("design") / "same.json"              # the same values under another name
    same.write_text(json.dumps(design))
    same_rig = FreeFlightRig(Vehicle("paper-scale", actuation="thorax", thorax=str(same)))
    assert E.hover_orbit(same_rig, "paper-scale", air, orbit=orbit) is orbit
    yield gymnasium.make("mjflap/Hover-v0", actuation="thorax").unwrapped
    E._ORBITS.pop(E.orbit_key(rig, air), None)


@pytest.mark.slow
@pytest.mark.parametrize("env_id", E.IDS)
def test_gymnasiums_checker_passes_on_the_thorax_environments_with_no_warning(env_id, thorax_env):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gymnasium.make(env_id, actuation="thorax")
        check_env(env.unwrapped)
        assert env.action_space.shape == (4,) and env.observation_space.shape == (E.OBSERVATION_SIZE,)
        env.close()


@pytest.mark.slow
def test_the_same_seed_flies_the_same_thorax_rollout_bit_for_bit_and_another_seed_does_not(thorax_env):
    env = gymnasium.make("mjflap/Recover-v0", actuation="thorax")
    a, b, c = _rollout(env, 3, 30), _rollout(env, 3, 30), _rollout(env, 4, 30)
    assert a[0].shape == (31, E.OBSERVATION_SIZE) and a[0].dtype == np.float32
    assert all(np.array_equal(x, y) for x, y in zip(a, b))
    assert not np.array_equal(a[0][0], c[0][0])
    fresh = gymnasium.make("mjflap/Recover-v0", actuation="thorax")        # its own rig, the cached orbit
    assert all(np.array_equal(x, y) for x, y in zip(a, _rollout(fresh, 3, 30)))


@pytest.mark.slow
def test_the_thorax_action_maps_onto_each_wings_excitation_and_on_the_orbit_the_observation_is_zero(thorax_env):
    from mjflap.thorax.params import THETA_E_MIN_DEG
    env = thorax_env
    d, s = env.orbit.drive, E.THORAX_ACTION_SCALE_DEG
    assert env.drive(np.zeros(4)) == pytest.approx((d.amplitude_deg, d.bias_deg, d.amplitude_deg, d.bias_deg),
                                                   abs=1e-12)
    la, lb, ra, rb = env.drive(np.array([0.5, -1.0, 0.25, 1.0]))
    assert (la, ra) == pytest.approx((d.amplitude_deg + 0.5 * s[0] + 0.125 * s[2],
                                      d.amplitude_deg + 0.5 * s[0] - 0.125 * s[2]), abs=1e-12)
    assert (lb, rb) == pytest.approx((d.bias_deg - s[1] + 0.5 * s[3], d.bias_deg - s[1] - 0.5 * s[3]), abs=1e-12)
    assert env.drive(np.full(4, -10.0))[0] >= THETA_E_MIN_DEG       # clipped to [-1, 1] first, then each wing
    on = gymnasium.make("mjflap/Hover-v0", actuation="thorax", offset_mm=0.0, tilt_deg=0.0).unwrapped
    obs, _ = on.reset(seed=0)
    assert list(obs[12:]) == [1.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    body, N = [obs[:12]], on.rig.vehicle.steps_per_beat
    while True:
        obs, r, term, _, info = on.step(np.zeros(4, dtype=np.float32))
        assert not term and r > 1.0 - 1e-6
        body.append(obs[:12])
        if info["t"] > 2.0 * N * on.rig.timestep:
            break
    # the orbit flown from its start stays on itself, the attitude (yaw too: this orbit keeps its heading) with it
    assert np.abs(body).max() < 1e-5 and len(body) > 50


@pytest.mark.slow
def test_the_lqr_through_the_thorax_action_space_brings_an_offset_back_that_open_loop_keeps(thorax_env,
                                                                                            thorax_stability,
                                                                                            monkeypatch):
    """From 3 mm off the orbit in each axis, no tilt (the thorax vehicle does not hold a roll kick:
    docs/background/free-flight.md#thorax-hover), 2 s: the LQR on the four thorax inputs brings the offset
    below half of it; open loop the offset stays (the position is neutral)."""
    import mjflap.vehicle.stability
    monkeypatch.setattr(mjflap.vehicle.stability, "stability", lambda orbit, rig: thorax_stability)
    env = gymnasium.make("mjflap/Hover-v0", actuation="thorax", tilt_deg=0.0).unwrapped
    policy = E.BeatLqrPolicy(env)
    assert policy.gain.holds_heading
    pos, _, term = _fly(env, 0, policy, 1000)
    assert not term and pos[-1] < 0.5 * pos[0] and policy().shape == (4,)
    pos, _, term = _fly(env, 0, None, 1000)
    assert not term and pos[-1] > 0.9 * pos[0]
