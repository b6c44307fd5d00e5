"""Aerodynamic models behind one interface (``AeroModel``), chosen by spec (``get_model``):
mjflap's own, those registered at run time (``register_model``) and those of installed packages
(the ``mjflap.aero_models`` entry points; ``mjflap.aero.registry``)."""
from mjflap.resources import use_user_numba_cache

use_user_numba_cache()      # before a kernel below is compiled: an installed package is never written into

from .base import KERNEL_API, STATE_FIELDS, AeroModel, ModelOption, WingWrench  # noqa: E402
from .mujoco_fluid import MujocoFluidModel  # noqa: E402
from .paper import PaperModel  # noqa: E402
from .registry import (  # noqa: E402
    ENTRY_POINT_GROUP,
    builtin_model,
    check_model,
    check_sweep_model,
    get_model,
    model_label,
    model_names,
    model_options,
    model_origin,
    parse_model_spec,
    register_model,
)
from .sane_dickinson import SaneDickinsonModel  # noqa: E402
from .vortex_lattice import EDGE_OPTION, OPTIONS, VortexLatticeModel  # noqa: E402
from .whitney_wood import WhitneyWoodModel  # noqa: E402


def _vortex_lattice(edge: str = "no-suction", **options) -> VortexLatticeModel:
    return VortexLatticeModel(separation=edge, **options)


def _vortex_lattice_attached(**options) -> VortexLatticeModel:
    return VortexLatticeModel(separation="none", **options)


builtin_model("paper", PaperModel)
builtin_model("paper-truncated", lambda: PaperModel(truncated=True))
builtin_model("sane-dickinson", SaneDickinsonModel)
builtin_model("whitney-wood", WhitneyWoodModel)
builtin_model("mujoco-fluid", MujocoFluidModel)
builtin_model("vortex-lattice", _vortex_lattice, (*OPTIONS, EDGE_OPTION))
builtin_model("vortex-lattice-attached", _vortex_lattice_attached, OPTIONS)

__all__ = ["KERNEL_API", "STATE_FIELDS", "ENTRY_POINT_GROUP", "AeroModel", "ModelOption", "WingWrench",
           "PaperModel", "SaneDickinsonModel", "WhitneyWoodModel", "MujocoFluidModel", "VortexLatticeModel",
           "check_model", "check_sweep_model", "get_model", "model_label", "model_names", "model_options",
           "model_origin", "parse_model_spec", "register_model"]
