"""mjflap: a MuJoCo virtual robotic flapper for "Optimal Hovering Kinematics of Flapping Wings
for Micro Air Vehicles".

Python API (the CLI's verbs under the same names)::

    from mjflap import KinematicParams, RunConfig, run_flapper, evaluate_log
    result = run_flapper(KinematicParams(theta_f_deg=90), config=RunConfig(cycles=10))
    result.measured.CL, result.model.CL

The names below are imported when first used, so ``import mjflap`` (and the command line's
``--help``) loads neither numba nor MuJoCo.
"""
import importlib

_EXPORTS = {
    "InputError": "mjflap.errors", "SimulationError": "mjflap.errors",
    "KinematicParams": "mjflap.geometry.kinematics", "WingMotion": "mjflap.geometry.kinematics",
    "reference_motion": "mjflap.geometry.kinematics",
    "evaluate_log": "mjflap.lab.encoder_log",
    "RunConfig": "mjflap.lab.runner", "RunResult": "mjflap.lab.runner", "run_flapper": "mjflap.lab.runner",
}
_ALIASES = {"run": "run_flapper", "evaluate": "evaluate_log"}
"""The CLI's verb names."""

__version__ = "0.1.0"
__all__ = [*_EXPORTS, *_ALIASES]


def __getattr__(name):
    target = _ALIASES.get(name, name)
    if target in _EXPORTS:
        value = getattr(importlib.import_module(_EXPORTS[target]), target)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'mjflap' has no attribute {name!r}")


def __dir__():
    return sorted([*globals(), *__all__])
