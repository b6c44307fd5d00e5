"""Writes that are never half-done: build under a temporary name, then rename.

Every temporary name is ``.NAME.PID.XXXXXXXX.tmp`` beside its target (PID of the writer,
random letters from ``tempfile``), so a later write to the same place can recognise and remove
the leftovers of a killed writer (:func:`remove_stale`). The up-front checks probe an output
target with that same pattern, so a name too long for its temporary, a read-only folder or a
dangling symlink is refused before any work. A write that fails (a full disk) raises
OutputError with one line and leaves nothing half-written.
"""
from __future__ import annotations

import contextlib
import errno
import json
import os
import re
import shutil
import stat
import tempfile
import time

from mjflap.errors import InputError, OutputError, one_line
from mjflap.resources import PACKAGE_DIR, protected_folders

STAMP = ".mjflap-output"
"""File that marks a folder as made by mjflap (so a later run of the same command may write into it
again); it holds ``{"made_for": MARKER}``, the result file of the command that made it (run.json,
thorax.json, summary.json, ...), and no other command writes into that folder. Only this file counts:
a folder that merely holds a ``run.json`` is the user's. (An empty one, of an older mjflap, is
claimed by the next command that writes there.)"""
STALE_AGE_S = 24 * 3600.0
"""s, age after which a temporary file is stale even when its writer's PID is alive (PIDs are
reused, and a writer on another machine sharing the folder has a PID this one cannot see)."""


def temp_prefix(name: str) -> str:
    """The temporary-name prefix for target ``name`` (a file or folder name): ``.NAME.PID.``."""
    return f".{name}.{os.getpid()}."


_RANDOM = re.compile(r"[a-z0-9_]{8}")
"""The random part ``tempfile.mkstemp`` and ``mkdtemp`` put in a name."""


def stamp_text(marker: str) -> str:
    """The content of STAMP for a folder made for ``marker`` (a command's result file)."""
    return json.dumps({"made_for": marker}) + "\n"


RESULT_FILES = ("summary.json", "design.json", "compare.json", "thorax.json", "revolve.json", "run.json",
                "evaluate.json")
"""The result file of each command that writes a folder, the replay's first: a replay folder also holds
a thorax.json, a design folder a thorax's."""
_IN_PROGRESS = {"search.json": "design.json", "points": "summary.json"}
"""What a folder of a command still under way (or interrupted) holds before its result file."""


def folder_owner(path: str) -> str | None:
    """The result file (``made_for``) the mjflap folder ``path`` was made for. A folder whose STAMP is
    empty or unreadable (an older mjflap's) is owned by the first result file of ``RESULT_FILES`` it
    holds, else by what an unfinished command leaves there; None when it holds none of them."""
    try:
        with open(os.path.join(path, STAMP), encoding="utf-8") as fh:
            made = json.loads(fh.read(4096) or "null")
    except (OSError, ValueError, RecursionError):      # a damaged marker: judged by what the folder holds
        made = None
    owner = made.get("made_for") if isinstance(made, dict) else None
    if isinstance(owner, str):
        return owner
    for name in RESULT_FILES:
        if os.path.isfile(os.path.join(path, name)):
            return name
    for name, result in _IN_PROGRESS.items():
        if os.path.exists(os.path.join(path, name)):
            return result
    return None


def check_not_package(path: str, what: str, data_ok: bool = False) -> None:
    """InputError unless ``path`` lies outside mjflap's own files (the package, its models and its
    experiments): nothing mjflap does writes into the installed package, or into a checkout's data.
    ``data_ok``: a regeneration command (``make harmonics``) may write a checkout's models/ (in an
    installed wheel they lie inside the package and stay refused)."""
    full = os.path.realpath(os.path.abspath(path))
    for folder in (PACKAGE_DIR, *(() if data_ok else protected_folders())):
        root = os.path.realpath(folder)
        if full == root or full.startswith(root + os.sep):
            raise InputError(f"{what} {path!r} lies inside mjflap's own files ({root}), which are read-only: "
                             "choose a folder of your own")


def check_no_links(path: str, what: str = "--out") -> None:
    """InputError if the existing mjflap folder ``path`` holds a symbolic link anywhere in its tree:
    a write through it would land outside the folder (mjflap never makes links)."""
    for folder, dirs, files in os.walk(path):
        for name in dirs + files:
            p = os.path.join(folder, name)
            if os.path.islink(p):
                raise InputError(f"{what} {path!r} holds a symbolic link, {os.path.relpath(p, path)!r} -> "
                                 f"{os.readlink(p)!r}: mjflap writes only inside its own folders and never through "
                                 "a link; remove it or choose another folder")


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


TEMPORARY_STAMP = ".mjflap-temporary"
"""File made first in every temporary folder: only a folder that holds it (or ``STAMP``) is one of
mjflap's leftovers, so a user's folder that happens to match the name pattern is never removed."""


def remove_stale(folder: str, name: str) -> list:
    """Remove the temporary leftovers of ``name`` in ``folder`` whose writer is dead (its PID is
    gone) or that are older than STALE_AGE_S; returns the paths removed. Temporaries of live
    writers are never touched, nor is a symlink, nor a folder without ``TEMPORARY_STAMP`` or
    ``STAMP`` (not mjflap's). Matches ``.NAME.PID.XXXXXXXX.tmp`` (files, folders)."""
    removed = []
    start = f".{name}."
    try:
        entries = os.listdir(folder)
    except OSError:
        return removed
    now = time.time()
    for e in entries:
        if not (e.startswith(start) and e.endswith(".tmp")):
            continue
        middle = e[len(start):-len(".tmp")].split(".")
        p = os.path.join(folder, e)
        try:
            st = os.lstat(p)
        except OSError:
            continue
        if not (len(middle) == 2 and middle[0].isdigit() and _RANDOM.fullmatch(middle[1])):
            continue                                 # only .NAME.PID.XXXXXXXX.tmp
        if stat.S_ISLNK(st.st_mode):
            continue                                 # mjflap never makes a link
        is_dir = stat.S_ISDIR(st.st_mode)
        if is_dir and not any(os.path.isfile(os.path.join(p, f)) and not os.path.islink(os.path.join(p, f))
                              for f in (TEMPORARY_STAMP, STAMP)):
            continue                                 # a folder mjflap did not make
        pid = int(middle[0])
        age = now - st.st_mtime
        if pid == os.getpid():
            continue
        if not _pid_alive(pid) or age > STALE_AGE_S:
            try:
                if is_dir:
                    shutil.rmtree(p)
                else:
                    os.unlink(p)
                removed.append(p)
            except OSError:
                pass
    return removed


def _write_error(path: str, e: OSError) -> OutputError:
    return OutputError(f"cannot write {path!r}: {e.strerror or e}; nothing was half-written there")


def write_text(path: str, text) -> None:
    """Write ``text`` (str, or bytes for binary files) to ``path`` atomically (temporary file in
    the same folder, then rename). A failed write (a full disk) raises OutputError and leaves
    the old file, if any, as it was."""
    os.replace(_temporary_copy(path, text), path)


def _temporary_copy(path: str, text) -> str:
    """``text`` written completely under a temporary name beside ``path``; returns that name.
    A failed write (a full disk) raises OutputError and leaves no temporary."""
    folder = os.path.dirname(os.path.abspath(path))
    tmp = None
    try:
        os.makedirs(folder, exist_ok=True)
        remove_stale(folder, os.path.basename(path))
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=temp_prefix(os.path.basename(path)), suffix=".tmp")
        with os.fdopen(fd, "wb" if isinstance(text, bytes) else "w", encoding=None if isinstance(text, bytes)
                       else "utf-8") as fh:
            fh.write(text)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; honour the user's umask
        return tmp
    except OSError as e:
        if tmp is not None and os.path.exists(tmp):
            os.unlink(tmp)
        raise _write_error(path, e) from None
    except BaseException:
        if tmp is not None and os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _probe(folder: str, name: str, what: str, path: str, inside=()) -> None:
    """Create (and remove) a temporary with the writer's own pattern for ``name`` in ``folder``,
    and in it, if it is a folder, a file for each of ``inside``: the only honest test of a
    target (os.access says yes to root everywhere; a name can be too long only once padded).
    A name with a subfolder (``sub/file``) is probed by its file name: its temporary lives in
    the subfolder, which the writer makes."""
    name = os.path.basename(name)
    try:
        if inside is None:
            fd, p = tempfile.mkstemp(dir=folder, prefix=temp_prefix(name), suffix=".tmp")
            os.close(fd)
            os.unlink(p)
            return
        p = tempfile.mkdtemp(dir=folder, prefix=temp_prefix(name), suffix=".tmp")
        try:
            for n in inside:
                fd, q = tempfile.mkstemp(dir=p, prefix=temp_prefix(os.path.basename(n)), suffix=".tmp")
                os.close(fd)
        finally:
            shutil.rmtree(p, ignore_errors=True)
    except OSError as e:
        why = "the name is too long for its temporary" if e.errno == errno.ENAMETOOLONG else e.strerror
        where = "" if os.path.abspath(folder) == os.path.abspath(path) else f" in {folder!r}"
        raise InputError(f"{what} {path!r} cannot be written{where} ({why})") from None


FOLDER_ROOM = 600
"""Characters an output folder's path leaves for what is written inside it (points/NAME/ID.json and
the writer's temporary names)."""


def check_path_length(path: str, what: str, room: int = 0) -> None:
    """InputError (one line) where ``path``, with ``room`` more characters below it, would pass the
    system's limits: a name longer than its NAME_MAX, or a path longer than its PATH_MAX (the write
    would fail after the work)."""
    full = os.path.abspath(path)
    anchor = os.path.dirname(full)
    while anchor and not os.path.isdir(anchor):
        anchor = os.path.dirname(anchor)
    try:
        name_max, path_max = os.pathconf(anchor or "/", "PC_NAME_MAX"), os.pathconf(anchor or "/", "PC_PATH_MAX")
    except (OSError, ValueError):
        name_max, path_max = 255, 4096
    longest = max((len(p.encode()) for p in full.split(os.sep)), default=0)
    if longest > name_max:
        raise InputError(f"{what} {one_line(path, 80)!r} has a name of {longest} bytes; names here allow at most "
                         f"{name_max}")
    if len(full.encode()) + room > path_max:
        raise InputError(f"{what} {one_line(path, 80)!r} is {len(full.encode())} bytes long; paths here allow "
                         f"{path_max}, and this one must leave {room} for what is written below it: choose a "
                         "shorter one")


def check_out_dir(path: str, marker: str = "", names=()) -> str:
    """Validate an output folder before any work is done; return its absolute path.

    It may be new (its first existing ancestor must be a folder where the writer's temporary
    folder can really be created), empty, or one that mjflap made (holding STAMP). Any other
    existing folder is refused, so a typo in ``--out`` can never overwrite a user's files; so is
    a dangling symlink. ``names``: the files that will be written into it (each is probed with
    the temporary name it will get). ``marker``: the command's result file; a folder that mjflap
    made for another command's (STAMP's ``made_for``) is refused, so commands never mix their
    results. A folder inside mjflap's own files, and one holding a symbolic link, are refused too."""
    if not path:
        raise InputError("--out '' is empty; give a folder name")
    check_path_length(path, "--out", FOLDER_ROOM)
    check_not_package(path, "--out")
    path = os.path.abspath(path)
    check_not_in_other_output(path, "--out")      # a folder inside another's is that command's results
    names = [n for n in names] or ([marker] if marker else [])
    if os.path.islink(path) and not os.path.exists(path):
        raise InputError(f"--out {path!r} is a symlink to {os.readlink(path)!r}, which does not exist")
    if os.path.exists(path):
        if not os.path.isdir(path):
            raise InputError(f"--out {path!r} exists and is not a folder")
        try:
            entries = os.listdir(path)
        except OSError as e:
            raise InputError(f"--out {path!r} cannot be read ({e.strerror})") from None
        if entries and not os.path.isfile(os.path.join(path, STAMP)):
            raise InputError(f"--out {path!r} is a non-empty folder that mjflap did not make (no {STAMP} marker); "
                             "refusing to write into it")
        # A folder holding only the stamp holds no result: a command that claimed it and was killed
        # before writing one (its live holder keeps the lock, which ``hold_out_dir`` asks for).
        owner = folder_owner(path) if set(entries) - {STAMP} else None
        if marker and owner is not None and owner != marker:
            raise InputError(f"--out {path!r} holds another command's results (it was made for {owner}; this "
                             f"command writes {marker}): commands never write into each other's folders; choose "
                             "another --out")
        check_no_links(path)
        for n in names + [STAMP]:
            _probe(path, n, "--out", path, inside=None)
        return path
    parent = os.path.dirname(path)
    while not os.path.lexists(parent):
        parent = os.path.dirname(parent)
    if not os.path.isdir(parent):
        raise InputError(f"--out {path!r} cannot be created: {parent!r} is not a writable folder")
    if parent == os.path.dirname(path):
        _probe(parent, os.path.basename(path), "--out", path, inside=names + [STAMP])
    else:
        # Intermediate folders are made first; probe the first of them with the writer's pattern.
        first = os.path.relpath(path, parent).split(os.sep)[0]
        _probe(parent, first, "--out", path, inside=[os.path.basename(path)])
        if len(temp_prefix(os.path.basename(path))) + 12 > 255:
            raise InputError(f"--out {path!r} cannot be written (the name is too long for its temporary)")
    return path


def check_not_in_other_output(path: str, what: str, out: str | None = None) -> None:
    """InputError (one line) where the file ``path`` lies inside an mjflap command's output folder (its
    ``STAMP``) other than ``out`` (the writing command's own): its files are that command's results."""
    own = None if out is None else os.path.abspath(out)
    d = os.path.dirname(os.path.abspath(path))
    while True:
        if d != own and os.path.isfile(os.path.join(d, STAMP)):
            raise InputError(f"{what} {path!r} lies inside {d!r}, the output folder of another mjflap command (its "
                             "files are that command's results): write it elsewhere, or into this command's --out")
        if d == own or os.path.dirname(d) == d:
            return
        d = os.path.dirname(d)


def check_out_file(path: str, what: str, data_ok: bool = False) -> str:
    """Validate a file output target (``what``: the flag or function, for the message) before any
    work is done; return its absolute path. Its folder (or, for folders ``write_text`` will make,
    their first existing ancestor) is probed with the temporary name ``write_text`` will use, so a
    read-only folder or a name too long for its temporary is refused up front (InputError), and so
    is a target inside mjflap's own files (``check_not_package``; ``data_ok`` as there) or inside any
    mjflap command's output folder (its ``STAMP``: a file there is that command's result, or would
    be taken for one)."""
    if not path:
        raise InputError(f"{what} '' is empty; give a file name")
    check_path_length(path, what, room=40)        # the writer's temporary name is longer than the file's
    check_not_package(path, what, data_ok)
    full = os.path.abspath(path)
    if os.path.isdir(full):
        raise InputError(f"{what} {path!r} is a folder, not a file")
    d = os.path.dirname(full)
    while True:
        if os.path.isfile(os.path.join(d, STAMP)):
            raise InputError(f"{what} {path!r} lies inside {d!r}, the output folder of an mjflap command (its "
                             "files are that command's results): write it elsewhere")
        if os.path.dirname(d) == d:
            break
        d = os.path.dirname(d)
    folder = os.path.dirname(full)
    parent = folder
    while not os.path.lexists(parent):
        parent = os.path.dirname(parent)
    if not os.path.isdir(parent):
        raise InputError(f"{what} {path!r} cannot be created: {parent!r} is not a folder")
    if parent == folder:
        _probe(folder, os.path.basename(full), what, path, inside=None)
    else:
        first = os.path.relpath(folder, parent).split(os.sep)[0]
        _probe(parent, first, what, path, inside=[os.path.basename(full)])
    return full


def write_dir(path: str, files: dict, marker: str) -> str:
    """Write ``files`` ({name: str or bytes}; a name may hold a subfolder, ``sub/file``) into
    folder ``path`` with nothing ever half-written.

    A new folder is built under a temporary name and renamed into place. Into an existing
    output folder every file is first written whole under a temporary name (a full disk then
    leaves the old set complete, marker included), then the marker is removed, the files are
    renamed over the old ones and ``marker`` last, so the marker's presence means the set is
    complete. Stale temporaries of dead writers are removed first. Other files in the
    folder are left alone. The whole write holds the folder's advisory lock
    (mjflap.output.locking), so two writers never mix their sets: the second waits up to
    WRITE_WAIT_S s, then fails with OutputError. A full disk raises OutputError. Returns the
    folder's absolute path (the target is validated by ``check_out_dir`` first)."""
    from mjflap.output.locking import WRITE_WAIT_S, folder_lock
    path = check_out_dir(path, marker, names=list(files))
    names = [n for n in files if n != marker] + [marker]
    if not os.path.exists(path):
        parent = os.path.dirname(path)
        tmp = None
        try:
            os.makedirs(parent, exist_ok=True)
            remove_stale(parent, os.path.basename(path))
            tmp = tempfile.mkdtemp(dir=parent, prefix=temp_prefix(os.path.basename(path)), suffix=".tmp")
            with open(os.path.join(tmp, TEMPORARY_STAMP), "w"):        # ours, should this writer be killed
                pass
            for name in names + [STAMP]:
                content = stamp_text(marker) if name == STAMP else files[name]
                os.makedirs(os.path.dirname(os.path.join(tmp, name)), exist_ok=True)
                with open(os.path.join(tmp, name), "wb" if isinstance(content, bytes) else "w",
                          encoding=None if isinstance(content, bytes) else "utf-8") as fh:
                    fh.write(content)
            os.unlink(os.path.join(tmp, TEMPORARY_STAMP))
            os.chmod(tmp, 0o777 & ~_umask())
            os.replace(tmp, path)
            return path
        except OSError as e:
            shutil.rmtree(tmp, ignore_errors=True) if tmp else None
            # Another mjflap writer made the folder first: write into it as into any of ours.
            if not (e.errno in (errno.ENOTEMPTY, errno.EEXIST) and os.path.isdir(path)):
                raise _write_error(path, e) from None
        except BaseException:
            if tmp:
                shutil.rmtree(tmp, ignore_errors=True)
            raise
    with folder_lock(path, wait_s=WRITE_WAIT_S):
        check_out_dir(path, marker, names=list(files))     # again under the lock: another writer may have been first
        remove_stale(os.path.dirname(path), os.path.basename(path))
        marker_path = os.path.join(path, marker)
        temps = []
        try:
            # the stamp first, so nothing that can fail sits between the marker's removal and the renames
            for name, content in [(STAMP, stamp_text(marker))] + [(n, files[n]) for n in names]:
                temps.append((_temporary_copy(os.path.join(path, name), content), name))
        except BaseException:
            for tmp, _ in temps:
                os.unlink(tmp)
            raise
        try:
            if os.path.exists(marker_path):
                os.unlink(marker_path)  # the set is incomplete until the marker is back
            for tmp, name in temps:
                os.replace(tmp, os.path.join(path, name))
        except OSError as e:
            for tmp, _ in temps:
                if os.path.exists(tmp):
                    os.unlink(tmp)
            raise _write_error(marker_path, e) from None
    return path


def csv_text(header, columns) -> str:
    """CSV text with a header row and one column per entry of ``columns`` (each (n,)): full-precision
    floats, but a column of integers or booleans (an integer or bool dtype) as whole numbers (booleans 0
    and 1), so a seed or a count reads back as the integer it is."""
    import numpy as np
    cells = []
    for c in columns:
        a = np.asarray(c)
        if a.ndim != 1 or (cells and a.size != len(cells[0])):
            raise ValueError(f"csv_text: every column must be (n,) with one n; got shape {a.shape}")
        whole = a.dtype.kind in "biu"
        cells.append([str(int(v)) for v in a] if whole else [repr(float(v)) for v in a.astype(float)])
    lines = [",".join(header)] + [",".join(row) for row in zip(*cells)]
    return "\n".join(lines) + "\n"


class SavedAsFolder:
    """A result whose ``files()`` ({name: str or bytes}) are what its command's ``--out`` writes,
    ``MARKER`` (a ClassVar) last: ``save`` writes them with ``write_dir``'s guarantees."""

    MARKER: str

    def files(self) -> dict:
        raise NotImplementedError

    def save(self, directory: str) -> str:
        """Write what the command's ``--out DIRECTORY`` writes (``files()``), nothing ever half-written.

        Returns:
            the folder's absolute path.

        Raises:
            InputError: ``directory`` is a non-empty folder mjflap did not make (only the
                ``.mjflap-output`` marker makes it mjflap's), or cannot be written (probed up front with
                the writer's temporary names).
            OutputError: the write failed (a full disk), or another writer held the folder's lock
                too long; nothing was half-written.
        """
        return write_dir(directory, self.files(), marker=self.MARKER)


def claim_dir(path: str, marker: str) -> None:
    """Make the checked output folder ``path`` (``check_out_dir``) an mjflap folder made for
    ``marker``, for a command that writes into it as it goes (a replay, a compare, a design search):
    the folder is created if new and STAMP written, before the first result lands there."""
    os.makedirs(path, exist_ok=True)
    write_text(os.path.join(path, STAMP), stamp_text(marker))


@contextlib.contextmanager
def hold_out_dir(path: str, marker: str, names=()):
    """Hold the output folder ``path`` for a command that writes ``marker`` (its result file), from
    before its first flight to its last write: the folder checked (``check_out_dir``), made if new,
    locked (``locking.folder_lock``, refused at once where another mjflap process holds it) and
    stamped made for ``marker``, all before the body runs. Yields its absolute path.

    A command that took its folder only at write time could fly for minutes and then lose its result
    to another command started at the same moment on the same new folder (or mix the two sets).
    Where the body fails (bad input found late, a diverged flight, a signal), what this call made is
    undone: a stamp it wrote into a folder holding nothing else is removed, and so are the folders
    it made, so a refused command leaves nothing behind. Re-entrant within a process (``write_dir``
    and ``claim_dir`` inside it write into the held folder).

    Raises:
        InputError: ``path`` is refused by ``check_out_dir`` (before or under the lock).
        OutputError: another mjflap process holds the folder.
    """
    from mjflap.output.locking import folder_lock
    path = check_out_dir(path, marker, names)
    made = []                       # the folders this call makes, the deepest last
    d = path
    while not os.path.lexists(d):
        made.insert(0, d)
        d = os.path.dirname(d)
    for d in made:
        try:
            os.mkdir(d)
        except FileExistsError:     # another writer made it first: it is not ours to remove
            made = made[:made.index(d)]
            break
        except OSError as e:
            _remove_empty(made[:made.index(d)])
            raise _write_error(path, e) from None
    try:
        lock = folder_lock(path, wait_s=0.0)
        lock.__enter__()
    except BaseException:
        _remove_empty(made)
        raise
    stamp = os.path.join(path, STAMP)
    had_stamp = os.path.isfile(stamp)
    try:
        check_out_dir(path, marker, names)      # again under the lock: another command may have been first
        if folder_owner(path) != marker or not had_stamp:
            write_text(stamp, stamp_text(marker))
        yield path
    except BaseException:
        try:
            if not had_stamp and os.path.isfile(stamp) and set(os.listdir(path)) <= {STAMP}:
                os.unlink(stamp)
        except OSError:
            pass
        _remove_empty(made)
        lock.__exit__(None, None, None)
        raise
    lock.__exit__(None, None, None)


def _remove_empty(folders) -> None:
    """rmdir each of ``folders`` (the deepest last) that is empty, deepest first."""
    for d in reversed(folders):
        try:
            os.rmdir(d)
        except OSError:
            return
