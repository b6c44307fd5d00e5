"""Each command's ``--help``, kept as text so that it answers at once.

A command's arguments take their defaults from the library (mjflap/cli/arguments.py), and building
them loads the library (numba, MuJoCo, SciPy: about a second). ``mjflap COMMAND --help`` therefore
prints the text stored in help.json instead, which ``python -m mjflap.cli.help_text`` writes from the
real parser (at ``COLUMNS`` = 80) and tests/test_cli.py holds equal to it: the stored text cannot
drift from the arguments a command really takes.
"""
from __future__ import annotations

import json
import os

HELP_FILE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "help.json")
WIDTH = 80


def live_help() -> dict[str, str]:
    """{command: its --help text} from the real parser, wrapped at WIDTH columns."""
    import argparse

    from mjflap.cli import build_parser
    old = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = str(WIDTH)
    try:
        parser = build_parser()
        sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        return {name: p.format_help() for name, p in sub.choices.items()}
    finally:
        if old is None:
            os.environ.pop("COLUMNS", None)
        else:
            os.environ["COLUMNS"] = old


def stored_help(command: str) -> str | None:
    """The stored --help text of ``command``, or None where there is none (then the parser prints it)."""
    try:
        with open(HELP_FILE, encoding="utf-8") as fh:
            text = json.load(fh).get(command)
    except (OSError, ValueError):
        return None
    return text if isinstance(text, str) else None


def write() -> str:
    """Write help.json from the real parser; returns its path."""
    from mjflap.output.atomic import write_text
    write_text(HELP_FILE, json.dumps(live_help(), indent=1, sort_keys=True) + "\n")
    return HELP_FILE


if __name__ == "__main__":
    print(f"wrote {write()}")
