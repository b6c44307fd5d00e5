"""Recordings for the rerun viewer (rerun-sdk 0.41): runs, the thorax and the replay's sweeps.

Everything is sent in batched columns (``send_columns``), never one ``log`` call per sample, and
in strict mode, so a malformed call raises instead of being dropped with a warning. A recording
only reads finished results: it cannot change a run's numbers.

Entities (world frame z up, SI units, angles in deg in the plots):
    world/stroke_plane            static: the stroke plane (circle of radius R) and flap axis z_s
    world/wing                    the wing's pose (Transform3D per frame, 3D_FRAMES_PER_BEAT a beat)
    world/wing/planform           static mesh of the planform, wing frame
    world/wing/leading_edge       static: the leading edge = rotation axis y_w
    world/wing/blade_forces       per-strip aerodynamic force arrows at each strip's own load point
                                  (the physics model on the true angles and rates)
    world/wing/aero_resultant     the applied resultant at the force-weighted centroid of the strip loads
    world/wing/sensor             static: the F/T sensor site; .../sensor/wrench the measured force
    world/stroke_plane/wake/{te,le}/rings   a stateful air's shed sheets (trailing edge; leading edge
                                  where shed): a point per wake ring at its centre, coloured by the
                                  ring's circulation (red > 0, blue < 0, white 0; scale in world/legend),
                                  WAKE_FRAMES_PER_BEAT frames a beat, stroke-plane frame
    world/stroke_plane/wake/{te,le}/lattice the sheets' ring edges as line strips (spanwise rows and
                                  streamwise lines)
    plots/angles/{flap,rotation}/{reference,encoder}             deg, sim_time
    plots/{F_x,M_y,M_z}/{raw,processed,model}                    N or N m, wing frame, sim_time
    plots/{lift,drag,power}/{measured,model}                     N, W, sim_time
    beat/{F_x,F_z,M_y,M_z,L,D}/{measured,model}                  the averaged beat, beat_phase
    sweeps/NAME/{CL,CD,L_over_D}/{measured,model}                one row per point, sweep_index
    sweeps/NAME/points                                           the points' parameters (text)
    sweeps/NAME/beats/ID/{L,D,F_x}/{measured,model}              each point's averaged beat, beat_phase
    sweeps/thorax/{theta_f,theta_r,theta_e}_deg                  the thorax's steady beat, beat_phase
The thorax recording uses world/... as above and plots/angles/{theta_e,theta_f,theta_r} (deg),
plots/{F_x,M_y,M_z}/aero (N, N m) and plots/power/drive (W) on sim_time.
Timelines: ``sim_time`` (duration, s of simulated time, as in the CSV outputs), ``beat_phase``
(duration in which 1 s stands for one beat, i.e. t/T), ``sweep_index`` (sequence).
Blueprints: runs and the thorax open with a 3D view beside the time series; a replay with a
grid of its sweeps.
"""
from __future__ import annotations

import errno
import math
import os
import shutil
import subprocess
import sys
import tempfile

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from scipy.spatial.transform import Rotation

from mjflap.errors import InputError, OutputError, UnavailableError
from mjflap.geometry.frames import rot_y, wing_to_world
from mjflap.input_files import check_input_file
from mjflap.output.atomic import remove_stale, temp_prefix
from mjflap.output.versions import versions

APP_ID = "mjflap"
FRAMES_PER_BEAT = 100
"""3D frames per beat (the time series keep every DAQ sample)."""
ARROW_LENGTH = 0.15
"""m, drawn length of the largest resultant aerodynamic force of a recording."""
MOUNT = np.array([0.0, 0.0, 0.6])
"""m, the flapper's wing base B in the world (models/flapper: body mount)."""
SIM_TIME, BEAT_PHASE, SWEEP_INDEX = "sim_time", "beat_phase", "sweep_index"


def _scalars(rec, path, timeline, t, values):
    values = np.asarray(values, dtype=float)
    if values.shape != np.shape(t):
        raise ValueError(f"{path}: {values.shape} values for {np.shape(t)} times")
    rec.send_columns(path, indexes=[rr.TimeColumn(timeline, duration=np.asarray(t, dtype=float))],
                     columns=rr.Scalars.columns(scalars=values), strict=True)


def _sequence_scalars(rec, path, index, values):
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


def _quaternions(R):
    return Rotation.from_matrix(R).as_quat()        # (n, 4) x, y, z, w, as rerun expects


def _static_geometry(rec, planform, beta, sensor_pos=None):
    Rs = rot_y(np.array(beta))
    rec.log("world/stroke_plane", rr.Transform3D(translation=MOUNT, quaternion=_quaternions(Rs[None])[0]),
            static=True, strict=True)
    R = planform.length
    a = np.linspace(0, 2 * math.pi, 97)
    rec.log("world/stroke_plane/circle", rr.LineStrips3D([np.stack([R * np.cos(a), R * np.sin(a), 0 * a], 1)],
                                                         colors=[[120, 120, 120]]), static=True, strict=True)
    rec.log("world/stroke_plane/flap_axis", rr.Arrows3D(origins=[[0, 0, -0.05]], vectors=[[0, 0, 0.15]],
                                                        colors=[[60, 60, 200]]), static=True, strict=True)
    r, c = planform.r, planform.c
    verts = np.concatenate([np.stack([0 * r, r, 0 * r], 1), np.stack([0 * r, r, -c], 1)])
    n = r.size
    tris = [[i, i + 1, n + i] for i in range(n - 1)] + [[i + 1, n + i + 1, n + i] for i in range(n - 1)]
    rec.log("world/wing/planform", rr.Mesh3D(vertex_positions=verts, triangle_indices=tris,
                                             vertex_colors=np.tile([190, 215, 240], (2 * n, 1))),
            static=True, strict=True)
    rec.log("world/wing/leading_edge", rr.LineStrips3D([[[0, 0, 0], [0, R, 0]]], colors=[[20, 20, 20]], radii=0.002),
            static=True, strict=True)
    if sensor_pos is not None:
        rec.log("world/wing/sensor", rr.Points3D([sensor_pos], radii=0.008, colors=[[200, 150, 50]]),
                static=True, strict=True)


def _pose_columns(rec, t, beta, theta_f, theta_r):
    R = wing_to_world(beta, theta_f, theta_r)
    rec.send_columns("world/wing", indexes=[rr.TimeColumn(SIM_TIME, duration=t)],
                     columns=rr.Transform3D.columns(translation=np.tile(MOUNT, (t.size, 1)),
                                                    quaternion=_quaternions(R)),
                     strict=True)


def _strip_loads(model, strips, rho, theta_r, dthf, dthr, ddthf, ddthr):
    """Per-strip loads of ``model``: (frames, N, 3) N force and (frames, N, 3) m application
    points, wing frame. A strip's point is where its own force gives its own moment about B:
    (0, r_i, -x_i) with x_i = -M_y / F_x (every model's strip force has F_y = 0 and acts on the
    chord line x_w = 0, so M_y = -x_i F_x whatever F_z is)."""
    from mjflap.geometry.wing import Strips
    n = theta_r.size
    force, point = np.zeros((n, strips.n, 3)), np.zeros((n, strips.n, 3))
    for i in range(strips.n):
        one = Strips(r=strips.r[i:i + 1].copy(), c=strips.c[i:i + 1].copy(), dr=strips.dr[i:i + 1].copy())
        w = model.wrench(one, rho, theta_r, dthf, dthr, ddthf, ddthr)
        force[:, i, :] = w.force
        fx = w.force[:, 0]
        x = np.where(np.abs(fx) > 1e-15, -w.moment[:, 1] / np.where(fx == 0, 1.0, fx), 0.5 * strips.c[i])
        point[:, i, 1] = strips.r[i]
        point[:, i, 2] = -np.clip(x, 0.0, strips.c[i])
    return force, point


def _resultant_point(force, moment, strips):
    """(frames, 3) m, wing frame: where a resultant normal force gives its moment about B,
    (0, -M_z / F_x, M_y / F_x), clipped to the wing; for a stateful air (a vortex lattice),
    which has no strips to draw."""
    fx = force[:, 0]
    ok = np.abs(fx) > 1e-12
    safe = np.where(ok, fx, 1.0)
    out = np.zeros((fx.size, 3))
    out[:, 1] = np.clip(np.where(ok, -moment[:, 2] / safe, 0.5 * strips.length), 0.0, strips.length)
    out[:, 2] = np.clip(np.where(ok, moment[:, 1] / safe, -0.5 * strips.mean_chord), -float(np.max(strips.c)), 0.0)
    return out


def _arrows(rec, path, t, origins, vectors, color):
    """Arrows3D per frame: origins/vectors (frames, k, 3)."""
    k = origins.shape[1]
    cols = rr.Arrows3D.columns(origins=origins.reshape(-1, 3), vectors=vectors.reshape(-1, 3),
                               colors=np.tile(color, (origins.shape[0] * k, 1))).partition([k] * origins.shape[0])
    rec.send_columns(path, indexes=[rr.TimeColumn(SIM_TIME, duration=t)], columns=cols, strict=True)


def _circulation_colors(gamma, scale):
    """(n, 3) uint8: red for gamma > 0, blue for gamma < 0, white at 0, full colour at |gamma| >= scale."""
    x = np.clip(np.asarray(gamma, float) / scale, -1.0, 1.0)
    rgb = np.stack([1.0 - np.clip(-x, 0, 1), 1.0 - np.abs(x), 1.0 - np.clip(x, 0, 1)], axis=1)
    return (255 * rgb).round().astype(np.uint8)


def _wake_columns(rec, frames) -> str:
    """The shed sheets of ``frames`` (``lab.step_loop.WakeFrame``s) under world/stroke_plane/wake; returns
    the colour scale's legend line."""
    if not frames:
        return ""
    peak = max((float(np.max(np.abs(g))) for fr in frames for _, g in fr.sheets.values() if g.size), default=0.0)
    scale = peak if peak > 0 else 1.0
    t = np.array([fr.t for fr in frames])
    for name in sorted({k for fr in frames for k in fr.sheets}):
        pts, cols, counts, strips, strip_counts = [], [], [], [], []
        for fr in frames:
            P, g = fr.sheets.get(name, (np.zeros((1, 1, 3)), np.zeros((0, 0))))
            if g.size:
                centre = 0.25 * (P[:-1, :-1] + P[1:, :-1] + P[:-1, 1:] + P[1:, 1:])
                pts.append(centre.reshape(-1, 3))
                cols.append(_circulation_colors(g.reshape(-1), scale))
                lines = [P[k] for k in range(P.shape[0])] + [P[:, j] for j in range(P.shape[1])]
            else:
                lines = []
            counts.append(int(g.size))
            strips.extend(lines)
            strip_counts.append(len(lines))
        index = [rr.TimeColumn(SIM_TIME, duration=t)]
        empty3 = np.zeros((0, 3))
        rec.send_columns(f"world/stroke_plane/wake/{name}/rings", indexes=index, strict=True,
                         columns=rr.Points3D.columns(
                             positions=np.concatenate(pts) if pts else empty3,
                             colors=np.concatenate(cols) if cols else np.zeros((0, 3), np.uint8),
                             radii=np.full(sum(counts), 0.002, np.float32)).partition(counts))
        rec.send_columns(f"world/stroke_plane/wake/{name}/lattice", indexes=index, strict=True,
                         columns=rr.LineStrips3D.columns(strips=strips,
                                                         colors=np.tile([150, 150, 150], (len(strips), 1)),
                                                         radii=np.full(len(strips), 0.0004, np.float32)
                                                         ).partition(strip_counts))
    return (f" Wake (world/stroke_plane/wake): a point per shed ring, red > 0, blue < 0, full colour at "
            f"|Gamma| = {scale:.3g} m^2/s.")


def _centre_of_pressure(strip_force, strip_point):
    """(frames, 3) the centre of pressure drawn for the resultant: the centroid of the strips'
    load points weighted by their force magnitudes (defined even when the resultant's normal
    component passes through zero, where -M/F_x is not)."""
    w = np.linalg.norm(strip_force, axis=2)
    tot = np.sum(w, axis=1, keepdims=True)
    return np.sum(strip_point * w[:, :, None], axis=1) / np.where(tot > 0, tot, 1.0)


def record_run(result, rec: rr.RecordingStream) -> None:
    """A flapper run (RunResult) into ``rec``."""
    from mjflap.aero import get_model, model_label
    from mjflap.geometry.wing import load_planform
    tr = result.trace
    if tr is None:
        raise ValueError("the run holds no trace to record")
    planform = load_planform(result.config.planform)
    beta = result.params.beta
    t = tr.t                                   # simulation time, as in encoder.csv
    _static_geometry(rec, planform, beta, tr.sensor_pos)
    # 3D frames, decimated
    N = result.beat.t_over_T.size
    step = max(1, N // FRAMES_PER_BEAT)
    k = np.arange(0, t.size, step)
    e = result.encoder
    _pose_columns(rec, t[k], beta, tr.theta[k, 0], tr.theta[k, 1])
    model = get_model(result.config.physics)
    strips = tr.strips
    F = tr.truth.force[k]
    scale = ARROW_LENGTH / max(float(np.max(np.linalg.norm(F, axis=1))), 1e-12)
    if model.stateful:
        cop = _resultant_point(F, tr.truth.moment[k], strips)
    else:
        # true angles and rates; accelerations (added mass only) from the encoder pipeline
        dF, pts = _strip_loads(model, strips, result.config.rho, tr.theta[k, 1], tr.dtheta[k, 0], tr.dtheta[k, 1],
                               e.ddtheta_f[k], e.ddtheta_r[k])
        _arrows(rec, "world/wing/blade_forces", t[k], pts, dF * scale, [230, 80, 40])
        cop = _centre_of_pressure(dF, pts)
    _arrows(rec, "world/wing/aero_resultant", t[k], cop[:, None, :], (F * scale)[:, None, :], [200, 0, 0])
    meas = tr.measured.force[k]
    _arrows(rec, "world/wing/sensor/wrench", t[k], np.broadcast_to(tr.sensor_pos, meas.shape)[:, None, :],
            (meas * scale)[:, None, :], [200, 150, 50])
    wake_legend = _wake_columns(rec, tr.wake)
    rec.log("world/legend", rr.TextDocument(
        f"Arrows: {scale:.3g} m per N. Blade forces and resultant: the '{model_label(result.config.physics)}' air on "
        f"the true state; sensor arrow: the processed measurement.{wake_legend}"), static=True, strict=True)
    # time series, every DAQ sample
    deg = np.degrees
    for j, name in enumerate(("flap", "rotation")):
        _scalars(rec, f"plots/angles/{name}/reference", SIM_TIME, t, deg(tr.reference[:, j]))
        _scalars(rec, f"plots/angles/{name}/encoder", SIM_TIME, t, deg(result.encoder_angles[:, j]))
    raw = tr.raw_in_wing_frame
    for name, idx, kind in (("F_x", 0, "force"), ("M_y", 1, "moment"), ("M_z", 2, "moment")):
        get = (lambda w, i=idx: w.force[:, i]) if kind == "force" else (lambda w, i=idx: w.moment[:, i])
        _scalars(rec, f"plots/{name}/raw", SIM_TIME, t, get(raw))
        _scalars(rec, f"plots/{name}/processed", SIM_TIME, t, get(tr.measured))
        _scalars(rec, f"plots/{name}/model", SIM_TIME, t, get(tr.model))
    for side, s in (("measured", tr.series_measured), ("model", tr.series_model)):
        _scalars(rec, f"plots/lift/{side}", SIM_TIME, t, s.L)
        _scalars(rec, f"plots/drag/{side}", SIM_TIME, t, s.D)
        _scalars(rec, f"plots/power/{side}", SIM_TIME, t, s.P_rot + s.P_flap)
    ph = result.beat.t_over_T
    for name in result.beat.measured:
        for side in ("measured", "model"):
            _scalars(rec, f"beat/{name}/{side}", BEAT_PHASE, ph, getattr(result.beat, side)[name])


def run_blueprint() -> rrb.Blueprint:
    return rrb.Blueprint(rrb.Horizontal(
        rrb.Spatial3DView(origin="/world", name="wing"),
        rrb.Vertical(rrb.TimeSeriesView(origin="/plots/angles", name="angles (deg)"),
                     rrb.TimeSeriesView(origin="/plots/F_x", name="F_x (N): raw, processed, model"),
                     rrb.TimeSeriesView(origin="/plots/lift", name="lift (N)"),
                     rrb.TimeSeriesView(origin="/beat", name="averaged beat (t/T)")),
        column_shares=[1, 1]))


def record_thorax(result, rec: rr.RecordingStream) -> None:
    """The thorax model's steady beat (ThoraxResult) into ``rec``."""
    from mjflap.aero import get_model
    s = result.steady
    t = s.t                                    # simulation time of the steady beat
    _static_geometry(rec, _planform_of(result), math.radians(result.params.beta_deg))
    step = max(1, s.t.size // FRAMES_PER_BEAT)
    k = np.arange(0, t.size, step)
    _pose_columns(rec, t[k], math.radians(result.params.beta_deg), s.theta[k, 0], s.theta[k, 1])
    F = s.aero_force[k]
    scale = ARROW_LENGTH / max(float(np.max(np.linalg.norm(F, axis=1))), 1e-12)
    if result.physics == "none":
        cop = np.zeros((k.size, 3))
    elif get_model(result.physics).stateful:
        cop = _resultant_point(F, s.aero_moment[k], result.strips)
    else:
        z = np.zeros(k.size)
        dF, pts = _strip_loads(get_model(result.physics), result.strips, 1.2, s.theta[k, 1], s.dtheta[k, 0],
                               s.dtheta[k, 1], z, z)
        cop = _centre_of_pressure(dF, pts)
    _arrows(rec, "world/wing/aero_resultant", t[k], cop[:, None, :], (F * scale)[:, None, :], [200, 0, 0])
    wake_legend = _wake_columns(rec, s.wake)
    if wake_legend:
        rec.log("world/legend", rr.TextDocument(f"Arrows: {scale:.3g} m per N.{wake_legend}"), static=True,
                strict=True)
    for name, v in (("theta_e", s.theta_e), ("theta_f", s.theta[:, 0]), ("theta_r", s.theta[:, 1])):
        _scalars(rec, f"plots/angles/{name}", SIM_TIME, t, np.degrees(v))
    _scalars(rec, "plots/F_x/aero", SIM_TIME, t, s.aero_force[:, 0])
    _scalars(rec, "plots/M_y/aero", SIM_TIME, t, s.aero_moment[:, 1])
    _scalars(rec, "plots/M_z/aero", SIM_TIME, t, s.aero_moment[:, 2])
    _scalars(rec, "plots/power/drive", SIM_TIME, t, s.drive_torque * s.dtheta_e)


def _planform_of(result):
    """The thorax wing's outline from its strips (the scaled planform)."""
    from mjflap.geometry.wing import Planform
    st = result.strips
    edges = np.concatenate([[0.0], np.cumsum(st.dr)])
    c = np.concatenate([[st.c[0]], 0.5 * (st.c[1:] + st.c[:-1]), [st.c[-1]]])
    return Planform(r=edges, c=c, source="thorax strips")


def thorax_blueprint() -> rrb.Blueprint:
    return rrb.Blueprint(rrb.Horizontal(rrb.Spatial3DView(origin="/world", name="thorax wing"),
                                        rrb.Vertical(rrb.TimeSeriesView(origin="/plots/angles", name="angles (deg)"),
                                                     rrb.TimeSeriesView(origin="/plots/F_x", name="F_x (N)"),
                                                     rrb.TimeSeriesView(origin="/plots/power",
                                                                        name="drive power (W)"))))


def record_replay(results: dict, rec: rr.RecordingStream) -> list:
    """The sweeps of a replay (replay.run_experiments' results) into ``rec``; returns the names."""
    names = []
    for name, r in results.items():
        pts = r.get("points")
        if not pts:
            continue
        names.append(name)
        idx = np.arange(len(pts))
        for key in ("CL", "CD", "L_over_D"):
            for side in ("measured", "model"):
                vals = [np.nan if pt[side][key] is None else pt[side][key] for pt in pts]
                _sequence_scalars(rec, f"sweeps/{name}/{key}/{side}", idx, vals)
        text = [f"{i}: {pt['id']} (physics {pt['physics']})" for i, pt in enumerate(pts)]
        rec.log(f"sweeps/{name}/points", rr.TextDocument("\n".join(text)), static=True, strict=True)
        for pt in pts:
            b = pt.get("beat") or pt.get("beat_coarse")
            if b is None:
                continue
            for side in ("measured", "model"):
                for sig in ("L", "D", "F_x"):
                    _scalars(rec, f"sweeps/{name}/beats/{pt['id']}/{sig}/{side}", BEAT_PHASE, b["t_over_T"],
                             b[side][sig])
    if "thorax" in results:
        names.append("thorax")
        th = results["thorax"]
        st = th["steady"]
        for key in ("theta_f_deg", "theta_r_deg", "theta_e_deg"):
            _scalars(rec, f"sweeps/thorax/{key}", BEAT_PHASE, st["t_over_T"], st[key])
    return names


def replay_blueprint(names) -> rrb.Blueprint:
    views = [rrb.TimeSeriesView(origin=f"/sweeps/{n}", name=n) for n in names]
    return rrb.Blueprint(rrb.Grid(*views))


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
