"""Aerodynamic models behind one interface, chosen by name (``get_model``)."""
from mjflap.resources import use_user_numba_cache

use_user_numba_cache()      # before a kernel below is compiled: an installed package is never written into

from mjflap.errors import InputError  # noqa: E402

from .base import AeroModel, WingWrench  # noqa: E402
from .mujoco_fluid import MujocoFluidModel  # noqa: E402
from .paper import PaperModel  # noqa: E402
from .sane_dickinson import SaneDickinsonModel  # noqa: E402
from .vortex_lattice import FRICTION, VortexLatticeModel  # noqa: E402
from .whitney_wood import WhitneyWoodModel  # noqa: E402

VORTEX_LATTICE_OPTIONS = ("M", "N", "core", "wake_step", "wake_chords", "blowup_factor", "friction", "edge")
EDGES = ("no-suction", "polhamus", "sheet")
"""``vortex-lattice:edge=...``: the separated leading edge (default no-suction; the others are experimental)."""
_CHOICES = {"edge": EDGES, "friction": FRICTION}
"""The vortex-lattice options whose value is a name, with the names allowed."""

_REGISTRY = {
    "paper": lambda: PaperModel(),
    "paper-truncated": lambda: PaperModel(truncated=True),
    "sane-dickinson": lambda: SaneDickinsonModel(),
    "whitney-wood": lambda: WhitneyWoodModel(),
    "mujoco-fluid": lambda: MujocoFluidModel(),
    "vortex-lattice": lambda: VortexLatticeModel(separation="no-suction"),
    "vortex-lattice-attached": lambda: VortexLatticeModel(separation="none"),
}


def model_names():
    """Registered model names, sorted."""
    return sorted(_REGISTRY)


def parse_model_spec(name: str) -> tuple[str, dict]:
    """``name`` checked and split into the registered model and its options: ``(base, options)``,
    options the vortex-lattice keywords given after the colon (M, N ints; ``edge`` its separation;
    ``friction`` one of ``FRICTION``; the rest floats), in the order given. Raises InputError naming
    ``name`` as written."""
    base, _, opts = str(name).partition(":")
    if base not in _REGISTRY:
        raise InputError(f"aero model {name!r} is unknown; choose one of {', '.join(model_names())}")
    if not opts:
        return base, {}
    if not base.startswith("vortex-lattice"):
        raise InputError(f"aero model {base!r} takes no options (only the vortex-lattice models do)")
    kw = {}
    for item in opts.split(","):
        key, eq, val = item.partition("=")
        key = key.strip()
        if not eq or key not in VORTEX_LATTICE_OPTIONS:
            raise InputError(f"vortex-lattice option {item!r} must be KEY=VALUE with KEY one of "
                             f"{', '.join(VORTEX_LATTICE_OPTIONS)}")
        if key in kw:
            raise InputError(f"vortex-lattice option {key} is given twice in {name!r}")
        if key == "edge" and base != "vortex-lattice":
            raise InputError(f"{base} takes no edge= option (its leading edge is attached); "
                             f"edge= belongs to vortex-lattice")
        if key in _CHOICES:
            val = val.strip()
            if val not in _CHOICES[key]:
                raise InputError(f"vortex-lattice option {key} = {val!r} must be one of {', '.join(_CHOICES[key])}")
            kw[key] = val
            continue
        try:
            kw[key] = int(val) if key in ("M", "N") else float(val)
        except ValueError:
            raise InputError(f"vortex-lattice option {key} = {val!r} is not a number") from None
    return base, kw


def check_model(name: str, what: str = "aero model") -> str:
    """``name`` if it names a registered model with valid options (``get_model`` builds one, which
    checks every option's range); else InputError, one line (prefixed by ``what`` unless it is the
    default). For the checks made before any work: a bad spec in a sweep is refused before anything
    flies or is written."""
    try:
        get_model(name)
    except InputError as e:
        if what == "aero model":
            raise
        raise InputError(f"{what} {name!r}: {e}") from None
    return name


def get_model(name: str) -> AeroModel:
    """A fresh instance of the model registered as ``name``. The vortex-lattice models take
    options after a colon, e.g. ``vortex-lattice:M=8,N=16,core=0.2,wake_step=0.25,wake_chords=24``
    and ``friction=`` one of ``FRICTION`` (Blasius' laminar skin friction, default, or none);
    ``vortex-lattice`` also takes ``edge=`` one of ``EDGES`` (its separated leading edge)."""
    base, kw = parse_model_spec(name)
    if not kw:
        return _REGISTRY[base]()
    separation = kw.pop("edge", "none" if base == "vortex-lattice-attached" else "no-suction")
    return VortexLatticeModel(separation=separation, **kw)


__all__ = ["AeroModel", "WingWrench", "PaperModel", "SaneDickinsonModel", "WhitneyWoodModel", "MujocoFluidModel",
           "VortexLatticeModel",
           "check_model", "get_model", "model_names", "parse_model_spec"]
