import pytest

from mjflap import KinematicParams, RunConfig
from mjflap.lab.runner import run_flapper


@pytest.fixture(scope="session")
def nominal_run():
    """The paper's nominal kinematics, flown once for the whole session (10 beats, seed 0)."""
    return run_flapper(KinematicParams(), config=RunConfig())


@pytest.fixture(scope="session")
def wide_run():
    """Theta_f = 90 deg, the other nominal parameters."""
    return run_flapper(KinematicParams(theta_f_deg=90.0), config=RunConfig())


@pytest.fixture(scope="session")
def thorax_default():
    """The thorax model at the Fig. 4 parameters, flown to its steady state once per session."""
    from mjflap.thorax.steady_state import simulate_thorax
    return simulate_thorax()


@pytest.fixture(scope="session")
def thorax_orbit():
    """(rig, Trim): the paper-scale vehicle on the shipped thorax design, trimmed once for the whole session
    (a whole thorax trim: every test that takes it is slow). Its rig is shared: a test sets its state."""
    from mjflap.vehicle.model import Vehicle
    from mjflap.vehicle.rig import FreeFlightRig
    from mjflap.vehicle.trim import trim
    rig = FreeFlightRig(Vehicle("paper-scale", actuation="thorax"))
    return rig, trim(rig=rig)


@pytest.fixture(scope="session")
def thorax_stability(thorax_orbit):
    """The stability of ``thorax_orbit`` (64 beat maps), once for the whole session."""
    from mjflap.vehicle.stability import stability
    rig, o = thorax_orbit
    return stability(o, rig)
