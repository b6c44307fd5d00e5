"""Shared by the tutorial scripts: where their figures go and how big a run they make.

MJFLAP_EXAMPLES_SMALL=1 (what `make examples` sets by default) keeps every script under about a minute;
0 runs the sizes a study would use. Figures go to docs/assets/examples/ in a checkout (the docs embed
them), or to MJFLAP_EXAMPLES_OUT where that is set.
"""
import os

HERE = os.path.dirname(os.path.abspath(__file__))
SMALL = os.environ.get("MJFLAP_EXAMPLES_SMALL", "1") != "0"
FIGURES = os.environ.get("MJFLAP_EXAMPLES_OUT", os.path.join(os.path.dirname(HERE), "docs", "assets", "examples"))
WORK = os.environ.get("MJFLAP_EXAMPLES_WORK", os.path.join(os.path.dirname(HERE), "build", "examples"))


def figure_path(name: str) -> str:
    os.makedirs(FIGURES, exist_ok=True)
    return os.path.join(FIGURES, name)


def work_dir(name: str) -> str:
    """A fresh folder for a script's outputs (mjflap writes only into folders it made, or empty ones)."""
    import shutil
    path = os.path.join(WORK, name)
    shutil.rmtree(path, ignore_errors=True)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    return path
