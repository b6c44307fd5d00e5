"""The limited LQR (mjflap.vehicle.recovery): the LQR's law within its limits and outside a recovery, the
demand limited during one, the integral held while tilted, the same hover as the LQR from a small kick, and
recovery trials that the LQR fails and it passes. The 100-trial campaigns are docs figures
(docs/background/free-flight.md)."""
import math

import numpy as np
import pytest

from mjflap.errors import InputError
from mjflap.vehicle import trials as T
from mjflap.vehicle.control import beat_lqr
from mjflap.vehicle.model import Vehicle
from mjflap.vehicle.recovery import LimitedLqr, limited_lqr
from mjflap.vehicle.rig import FreeFlightRig
from mjflap.vehicle.stability import stability
from mjflap.vehicle.trim import trim


@pytest.fixture(scope="module")
def design():
    """(orbit, stability) of paper-scale."""
    rig = FreeFlightRig(Vehicle("paper-scale"))
    orbit = trim(rig=rig)
    return orbit, stability(orbit, rig)


def test_within_its_limits_the_law_is_the_lqrs_and_beyond_it_limits_the_demand(design):
    orbit, st = design
    ctl = limited_lqr(orbit, st)
    lqr = beat_lqr(orbit, st)
    np.testing.assert_array_equal(ctl.lqr.gain, lqr.gain)
    rng = np.random.default_rng(3)
    small, ref = ctl.law(), lqr.law()
    for _ in range(6):                      # the sums too: six beats of small deviations
        e = np.zeros(24)
        e[:3] = rng.uniform(-1, 1, 3) * 2e-3
        e[3:5] = rng.uniform(-1, 1, 2) * math.radians(3.0)
        e[10:16] = rng.uniform(-1, 1, 6) * 0.05
        np.testing.assert_allclose(small(e), ref(e), rtol=0, atol=1e-15)
    # far off but never tilted past the freeze (a robustness flight): still the LQR's law
    far = np.zeros(24)
    far[:3], far[10:13] = [0.03, 0.0, 0.0], [0.0, 0.8, 0.0]
    small, ref = ctl.law(), lqr.law()
    for _ in range(3):
        np.testing.assert_allclose(small(far), ref(far), rtol=0, atol=1e-15)
    # tilted past it, a recovery: the position and velocity parts are fed back as if at the limits, in
    # their directions, until the vehicle is back within them
    e = np.zeros(24)
    e[:3] = [0.3, -0.4, 0.0]                # 0.5 m
    e[10:13] = [0.0, 2.0, 0.0]              # 2 m/s
    e[3] = math.radians(20.0)               # tilted beyond the freeze: the integral holds
    seen = e.copy()
    seen[:3] *= ctl.position_limit / 0.5
    seen[10:13] *= ctl.velocity_limit / 2.0
    law = ctl.law()
    expected = -lqr.gain @ seen[lqr.kept]
    np.testing.assert_allclose(law(e), expected, rtol=1e-12)
    np.testing.assert_allclose(law(e), expected, rtol=1e-12)      # no sum was added while tilted
    upright = e.copy()
    upright[3] = 0.0
    lim = _limited_copy(upright, ctl)
    np.testing.assert_allclose(law(upright), -lqr.gain @ lim[lqr.kept], rtol=1e-12)    # sums still 0
    np.testing.assert_allclose(law(upright), -lqr.gain @ lim[lqr.kept] - lqr.integral_gain @ lim[:3],
                               rtol=1e-12)      # upright, its limited position was summed
    home = np.zeros(24)
    home[:3] = [2e-3, 0.0, 0.0]                 # within the limits: the recovery ends, the LQR's law again
    np.testing.assert_allclose(law(home), -lqr.gain @ home[lqr.kept] - lqr.integral_gain @ (2 * lim[:3]),
                               rtol=1e-12)
    np.testing.assert_allclose(law(far), -lqr.gain @ far[lqr.kept] - lqr.integral_gain @ (2 * lim[:3] + home[:3]),
                               rtol=1e-12)


def _limited_copy(e, ctl: LimitedLqr):
    e = e.copy()
    for part, limit in ((slice(0, 3), ctl.position_limit), (slice(10, 13), ctl.velocity_limit)):
        n = np.linalg.norm(e[part])
        if n > limit:
            e[part] *= limit / n
    return e


@pytest.mark.parametrize("kw, says", [
    (dict(position_limit=0.0), "position_limit = 0.0 m is outside the allowed range (0, 1] m"),
    (dict(velocity_limit=math.inf), "velocity_limit = inf m/s is outside the allowed range (0, 10] m/s"),
    (dict(freeze_tilt=-1.0), "freeze_tilt = -1.0 rad is outside the allowed range"),
])
def test_bad_limits_are_refused(design, kw, says):
    with pytest.raises(InputError, match=says.replace("(", r"\(").replace(")", r"\)").replace("[", r"\[")
                       .replace("]", r"\]")):
        limited_lqr(*design, **kw)


@pytest.mark.slow
def test_from_the_default_kick_it_flies_the_lqrs_hover():
    """The default kick (3 mm, 3 deg) stays within the limits: the same flight as the LQR's, bit for bit."""
    from mjflap.vehicle.hover import hover
    a = hover("paper-scale", seconds=0.5, controller="lqr")
    b = hover("paper-scale", seconds=0.5, controller="lqr-limited")
    np.testing.assert_array_equal(a.flight.qpos, b.flight.qpos)
    assert b.record.controller == "lqr-limited"


@pytest.fixture(scope="module")
def kicked():
    """Recovery trials (30 deg, 3 rad/s, 0.2 m/s) of paper-scale from the noisy sensors, seeds 102 and 104,
    under each controller (one design each)."""
    return {c: [T.run_trial(T._Setup("paper-scale", "", c, "noisy", 5.0, "recovery", 3.0), s) for s in (102, 104)]
            for c in ("lqr", "lqr-limited")}


@pytest.mark.slow
def test_it_recovers_kicks_that_the_lqr_does_not(kicked):
    """Two kicks that the LQR fails and the limited LQR passes: both mostly in roll, both within the position
    bound under the LQR too, which misses only the attitude deadline (tilted more than 5 deg after 0.5 s)."""
    for old, new in zip(kicked["lqr"], kicked["lqr-limited"]):
        assert old.kick == new.kick
        assert abs(old.kick[0]) > 0.7 * np.hypot(old.kick[0], old.kick[1])        # a roll-dominated kick
        assert not old.passed and new.passed
        assert 5.0 < old.tilt_max_judged_deg < 90.0 and old.position_max_judged <= T.ROBUST_BOUND
        assert new.tilt_max_judged_deg <= 5.0 and new.position_max_judged <= T.ROBUST_BOUND


def test_it_takes_the_deviation_as_its_lqr_does():
    """``fly_hover`` measures the deviation from the orbit at its own heading for a gain that reads yaw
    (``BeatLqr.holds_heading``, a thorax vehicle's default): the limited LQR says what its LQR does."""
    from mjflap.vehicle.control import BeatLqr
    for held in (False, True):
        lqr = BeatLqr(gain=np.zeros((4, 24)), kept=np.arange(24), closed_loop=np.zeros(24), holds_heading=held)
        assert LimitedLqr(lqr=lqr).holds_heading is held
