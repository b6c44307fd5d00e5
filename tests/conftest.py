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
