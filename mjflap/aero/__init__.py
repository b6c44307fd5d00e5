"""Aerodynamic models behind one interface, chosen by name (``get_model``)."""
from ..errors import InputError
from .base import AeroModel, WingWrench
from .paper import PaperModel

_REGISTRY = {
    "paper": lambda: PaperModel(),
    "paper-truncated": lambda: PaperModel(truncated=True),
}


def model_names():
    """Registered model names, sorted."""
    return sorted(_REGISTRY)


def get_model(name: str) -> AeroModel:
    """A fresh instance of the model registered as ``name``."""
    try:
        return _REGISTRY[name]()
    except KeyError:
        raise InputError(f"aero model {name!r} is unknown; choose one of {', '.join(model_names())}") from None


__all__ = ["AeroModel", "WingWrench", "PaperModel", "get_model", "model_names"]
