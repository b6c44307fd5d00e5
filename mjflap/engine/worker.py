"""What an engine's worker runs for one point, whichever engine it belongs to: the flight, with
the aero models the driver registered installed first, its deterministic failures returned as
values."""
from __future__ import annotations

from mjflap.errors import InputError, SimulationError


def registered_models() -> dict:
    """The aero models registered in this process (``register_model``), for the workers; {} when
    mjflap.aero was never imported here (then none can be registered)."""
    import sys
    registry = sys.modules.get("mjflap.aero.registry")
    return registry.registrations() if registry is not None else {}


def run_task(fly, task: dict, models: dict | None = None):
    """What a worker runs for one point: ``("ok", result)``, or ``("failed", kind, message)`` for a
    deterministic failure (bad input, divergence), returned as a value so no engine retries it.
    Anything else propagates (and an engine may retry it: it may be the machine, not the point).
    ``models``: the driver's ``aero.registry.registrations()``, registered here first (a worker
    process knows only the models of installed packages by itself)."""
    if models:
        from mjflap.aero.registry import install_registrations
        install_registrations(models)
    try:
        return ("ok", fly(task))
    except InputError as e:
        return ("failed", "InputError", str(e))
    except SimulationError as e:
        return ("failed", "SimulationError", str(e))
