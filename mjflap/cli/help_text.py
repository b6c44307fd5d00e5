"""Each command's ``--help``, kept as text so that it answers at once.

A command's arguments take their defaults from the library (mjflap/cli/arguments.py), and building
them loads the library (numba, MuJoCo, SciPy: about a second). ``mjflap COMMAND --help`` therefore
prints the text stored in help.json instead, which ``make help-text`` writes from the real parser
(``mjflap.cli.help_texts()``, at ``COLUMNS`` = WIDTH) and tests/test_cli.py holds equal to it: the
stored text cannot drift from the arguments a command really takes.
"""
from __future__ import annotations

import json
import os

HELP_FILE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "help.json")
WIDTH = 80


def stored_help(command: str) -> str | None:
    """The stored --help text of ``command``, or None where there is none (then the parser prints it)."""
    try:
        with open(HELP_FILE, encoding="utf-8") as fh:
            text = json.load(fh).get(command)
    except (OSError, ValueError):
        return None
    return text if isinstance(text, str) else None


def write(texts: dict[str, str]) -> str:
    """Write ``texts`` ({command: --help text}, ``mjflap.cli.help_texts()``) to help.json; returns its path."""
    from mjflap.output.atomic import write_text
    write_text(HELP_FILE, json.dumps(texts, indent=1, sort_keys=True) + "\n")
    return HELP_FILE
