"""Writes that are never half-done: build under a temporary name, then rename."""
from __future__ import annotations

import os
import shutil
import tempfile

from .errors import InputError


def write_text(path: str, text: str) -> None:
    """Write ``text`` to ``path`` atomically (temporary file in the same folder, then rename)."""
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{os.path.basename(path)}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_dir(path: str, files: dict) -> None:
    """Make ``path`` a folder holding exactly ``files`` ({name: text}), all or nothing.

    The files are written into a temporary sibling folder that replaces ``path`` by renames,
    so a reader sees either the old folder or the complete new one."""
    path = os.path.abspath(path)
    if os.path.exists(path) and not os.path.isdir(path):
        raise InputError(f"--out {path!r} exists and is not a folder")
    parent = os.path.dirname(path)
    os.makedirs(parent, exist_ok=True)
    tmp = tempfile.mkdtemp(dir=parent, prefix=f".{os.path.basename(path)}.", suffix=".tmp")
    try:
        for name, text in files.items():
            with open(os.path.join(tmp, name), "w") as fh:
                fh.write(text)
        if os.path.isdir(path):
            old = tempfile.mkdtemp(dir=parent, prefix=f".{os.path.basename(path)}.", suffix=".old")
            os.rmdir(old)
            os.replace(path, old)
            os.replace(tmp, path)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(tmp, path)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def csv_text(header, columns) -> str:
    """CSV text with a header row and full-precision float columns (each (n,))."""
    import numpy as np
    a = np.column_stack([np.asarray(c, dtype=float) for c in columns])
    lines = [",".join(header)] + [",".join(repr(float(v)) for v in row) for row in a]
    return "\n".join(lines) + "\n"
