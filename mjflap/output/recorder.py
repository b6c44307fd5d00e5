"""The .rrd files of rerun recordings (rerun-sdk 0.41): a recording is written under a temporary
name, read back whole and renamed, so a .rrd is either complete or absent; and the rerun viewer.
What a recording holds is drawn by mjflap/present/recording.py.

Everything is sent in batched columns (``send_columns``, ``scalars``), never one ``log`` call per
sample, and in strict mode, so a malformed call raises instead of being dropped with a warning.
Timelines: ``sim_time`` (duration, s of simulated time), ``beat_phase`` (duration in which 1 s stands
for one beat, i.e. t/T), ``sweep_index`` (sequence).
"""
from __future__ import annotations

import errno
import os
import shutil
import subprocess
import sys
import tempfile

import numpy as np
import rerun as rr

from mjflap.errors import InputError, OutputError, UnavailableError
from mjflap.input_files import check_input_file
from mjflap.output.atomic import remove_stale, temp_prefix
from mjflap.output.versions import versions

APP_ID = "mjflap"


SIM_TIME, BEAT_PHASE, SWEEP_INDEX = "sim_time", "beat_phase", "sweep_index"


def scalars(rec, path, timeline, t, values):
    values = np.asarray(values, dtype=float)
    if values.shape != np.shape(t):
        raise ValueError(f"{path}: {values.shape} values for {np.shape(t)} times")
    rec.send_columns(path, indexes=[rr.TimeColumn(timeline, duration=np.asarray(t, dtype=float))],
                     columns=rr.Scalars.columns(scalars=values), strict=True)


def sequence_scalars(rec, path, index, values):
    rec.send_columns(path, indexes=[rr.TimeColumn(SWEEP_INDEX, sequence=np.asarray(index, dtype=np.int64))],
                     columns=rr.Scalars.columns(scalars=np.asarray(values, dtype=float)), strict=True)


_PENDING = {}
"""recording id -> (temporary file, final path): a recording is written under a temporary name
and renamed when closed, so a .rrd is either complete or absent."""


def check_rrd_path(path: str) -> str:
    """Validate a --rerun target before any work: a .rrd name with a stem, in an existing folder
    where a file can really be created, and not a folder itself. Returns the absolute path."""
    name = os.path.basename(path)
    if not name.endswith(".rrd") or name == ".rrd":
        raise InputError(f"--rerun {path!r} must name a .rrd file (e.g. run.rrd)")
    full = os.path.abspath(path)
    folder = os.path.dirname(full)
    if not os.path.isdir(folder):
        raise InputError(f"--rerun {path!r}: folder {folder!r} does not exist")
    from mjflap.output.atomic import check_not_package
    check_not_package(full, "--rerun")
    if os.path.isdir(full):
        raise InputError(f"--rerun {path!r} is a folder")
    if os.path.islink(full) and not os.path.exists(full):
        raise InputError(f"--rerun {path!r} is a symlink to {os.readlink(full)!r}, which does not exist")
    try:
        # os.access says yes to root everywhere; only creating the writer's own temporary name
        # tells the truth (a name can be too long only once padded).
        probe = _temporary_name(full)
        fd = os.open(probe, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        os.close(fd)
        os.unlink(probe)
    except FileExistsError:
        pass                              # this process's own recording in progress
    except OSError as e:
        why = "the name is too long for its temporary" if e.errno == errno.ENAMETOOLONG else e.strerror
        raise InputError(f"--rerun {path!r}: cannot create files in {folder!r} ({why})") from None
    return full


def _temporary_name(final: str) -> str:
    """``.NAME.PID.XXXXXXXX.tmp`` beside ``final``, the pattern of every mjflap temporary
    (``atomic.remove_stale``); a fresh random part at each call."""
    import secrets
    import string
    folder, name = os.path.split(final)
    letters = string.ascii_lowercase + string.digits + "_"
    return os.path.join(folder, f"{temp_prefix(name)}{''.join(secrets.choice(letters) for _ in range(8))}.tmp")


def open_recording(path: str) -> rr.RecordingStream:
    """A recording stream for ``path``, written under a temporary name until it closes."""
    final = check_rrd_path(path)
    previous = rr.strict_mode()
    # Strict mode: a malformed archetype or log call raises instead of warning and dropping data.
    rr.set_strict_mode(True)
    rec = rr.RecordingStream(APP_ID)
    folder, name = os.path.split(final)
    remove_stale(folder, name)        # leftovers of a killed writer (dead PID, or a day old)
    tmp = _temporary_name(final)
    try:
        rec.save(tmp)
    except RuntimeError as e:
        rr.set_strict_mode(previous)
        if os.path.exists(tmp):
            os.unlink(tmp)            # rerun may have made it before the write failed
        if _disk_full(folder):        # a fault of the machine, not of the input: exit 1, in mjflap's words
            raise OutputError(f"--rerun {path!r} cannot be written: the disk is full; no recording was saved") from None
        raise InputError(f"--rerun {path!r}: {str(e).splitlines()[0]}") from None
    _PENDING[rec.get_recording_id()] = (tmp, final, previous)
    # The recording's properties say which code made it (as every output file's "versions").
    rec.send_property("versions", rr.AnyValues(**versions()))
    return rec


def _disk_full(folder: str) -> bool:
    """Whether the file system of ``folder`` has no room left for an unprivileged write."""
    try:
        st = os.statvfs(folder)
    except OSError:
        return False
    return st.f_bavail * st.f_frsize < (1 << 16)


def close_recording(rec: rr.RecordingStream, blueprint) -> None:
    """Send the default blueprint, write the file's footer (rerun writes it on disconnect) and
    move the finished file into place; on failure the temporary file is removed."""
    tmp, final, previous = _PENDING.pop(rec.get_recording_id())
    try:
        rec.send_blueprint(blueprint)
        rec.disconnect()
        # rerun writes on its own thread and only logs a failed write (a full disk): read the
        # file back, footer included, before it may take the final name.
        why = rrd_incomplete(tmp)
        if why is not None:
            if _disk_full(os.path.dirname(final)):
                why = "the disk is full"
            raise OutputError(f"--rerun {final!r} was not written completely ({why}); no recording was saved")
        os.replace(tmp, final)
    except OutputError:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    except OSError as e:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise OutputError(f"--rerun {final!r} could not be written ({e.strerror or e}); "
                          "no recording was saved") from None
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    finally:
        rr.set_strict_mode(previous)


def abort_recording(rec: rr.RecordingStream) -> None:
    """Drop an unfinished recording (its temporary file)."""
    rec.disconnect()
    tmp, _, previous = _PENDING.pop(rec.get_recording_id(), (None, None, rr.strict_mode()))
    rr.set_strict_mode(previous)
    if tmp and os.path.exists(tmp):
        os.unlink(tmp)


def rrd_incomplete(path: str):
    """Why the .rrd at ``path`` is not a complete recording (None when it is): it must read back
    with rerun's own reader, hold a recording, and end in its footer (a truncated file reads
    back without one, with a RerunWarning)."""
    import warnings
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            from rerun.chunk import RrdReader
            recordings = RrdReader(path).recordings()
    except Exception as e:
        text = str(e).splitlines()[0] if str(e) else e.__class__.__name__
        return text.replace(f"Failed to read RRD file at {path}: ", "")[:200]
    for w in caught:
        if "footer" in str(w.message):
            return "it ends without rerun's footer: truncated"
    if not recordings:
        return "it holds no recording"
    return None


def save(path: str, write, blueprint) -> None:
    """Open ``path``, call ``write(rec)``, close; on any failure nothing is left behind."""
    rec = open_recording(path)
    try:
        write(rec)
    except BaseException:
        abort_recording(rec)
        raise
    close_recording(rec, blueprint)


def has_display() -> bool:
    if sys.platform.startswith("linux"):
        return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    return True


VIEWER_START_S = 3.0
"""s, how long ``view`` watches the viewer start: a viewer that cannot open its window (an
unusable DISPLAY) exits within this time, and its failure is reported instead of success."""


def view(path: str, wait_s: float = VIEWER_START_S) -> None:
    """Open ``path`` in the rerun viewer, or explain why not (one line). Never starts a viewer
    headless. The viewer's server listens on localhost only (rerun's default is 0.0.0.0, every
    interface). Raises UnavailableError when the viewer exits with an error within ``wait_s``."""
    check_input_file(path, "recording")
    why = rrd_incomplete(path)
    if why is not None:
        raise InputError(f"{path!r} is not a rerun recording (.rrd written by rerun-sdk 0.41), or not a complete one: "
                         f"{why}")
    if not has_display():
        raise UnavailableError(f"no display here (DISPLAY and WAYLAND_DISPLAY are unset): copy {path!r} "
                               "to a machine with one and open it there with `rerun FILE.rrd` (rerun-sdk 0.41.0)")
    exe = shutil.which("rerun")
    cmd = ([exe] if exe else [sys.executable, "-m", "rerun"]) + ["--bind", "127.0.0.1", path]
    # stderr to a file, not a pipe: the viewer outlives this process and must not die of EPIPE.
    log = tempfile.TemporaryFile()
    try:
        proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=log)
    except OSError as e:
        raise UnavailableError(f"the rerun viewer could not be started ({e.strerror or e})") from None
    try:
        proc.wait(timeout=wait_s)
    except subprocess.TimeoutExpired:
        return                      # still running: the viewer is up
    log.seek(0)
    text = log.read().decode("utf-8", "replace").strip().splitlines()
    if proc.returncode != 0:
        last = text[-1][:200] if text else "no message"
        raise UnavailableError(f"the rerun viewer failed on {path!r} (exit {proc.returncode}: {last}); "
                               f"is the display {os.environ.get('DISPLAY') or os.environ.get('WAYLAND_DISPLAY')!r} "
                               "usable?")
