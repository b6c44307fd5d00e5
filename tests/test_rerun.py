"""rerun recordings, read back headless with rerun.chunk.RrdReader (no viewer is ever spawned: `view`'s
tests mock the viewer process): a recording cut short by a full disk is never kept, a killed writer's
temporary is removed, and `view` reports a truncated file or a viewer that fails."""
import csv
import io
import json
import math
import os
import subprocess

import numpy as np
import pytest
import rerun as rr
from fault_helpers import DEAD_PID, _cli, _one_line, _truncating_disconnect
from rerun.chunk import RrdReader

from mjflap.cli import main
from mjflap.errors import OutputError
from mjflap.present.recording import record


def _columns(path):
    """{entity: (times (n,), values (n,))} of every Scalars entity, and {entity: rows} of all."""
    series, rows = {}, {}
    for ch in RrdReader(str(path)).stream():
        e = ch.entity_path
        rows[e] = rows.get(e, 0) + ch.num_rows
        b = ch.to_record_batch()
        names = b.schema.names
        if "Scalars:scalars" not in names:
            continue
        tl = [n for n in names if n in ("sim_time", "beat_phase", "sweep_index")][0]
        t = np.array(b.column(tl).cast("int64").to_pylist(), dtype=float)
        v = np.array([x[0] for x in b.column("Scalars:scalars").to_pylist()])
        if e in series:
            t, v = np.concatenate([series[e][0], t]), np.concatenate([series[e][1], v])
        order = np.argsort(t, kind="stable")
        series[e] = (t[order], v[order])
    return series, rows


def _csv(path):
    rows = list(csv.reader(io.StringIO(path.read_text())))
    return rows[0], np.array(rows[1:], dtype=float)


@pytest.fixture(scope="module")
def recorded_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("rr")
    assert main(["run", "--cycles", "2", "--out", str(d / "run"), "--rerun", str(d / "run.rrd"), "--json"]) == 0
    assert main(["run", "--cycles", "2", "--out", str(d / "plain"), "--json"]) == 0
    return d


def test_run_recording_holds_the_runs_own_numbers(recorded_run):
    d = recorded_run
    series, rows = _columns(d / "run.rrd")
    head, enc = _csv(d / "run" / "encoder.csv")
    t, flap = series["/plots/angles/flap/encoder"]
    assert flap.size == enc.shape[0]
    np.testing.assert_allclose(flap, np.degrees(enc[:, head.index("theta_f")]), rtol=0, atol=1e-9)
    np.testing.assert_allclose(series["/plots/angles/rotation/encoder"][1], np.degrees(enc[:, head.index("theta_r")]),
                               rtol=0, atol=1e-9)
    np.testing.assert_allclose(t / 1e9, enc[:, 0], rtol=0, atol=1e-9)     # sim_time: the CSV's own clock
    head, beat = _csv(d / "run" / "cycle.csv")
    for name in ("F_x", "M_y", "L", "D"):
        np.testing.assert_allclose(series[f"/beat/{name}/measured"][1], beat[:, head.index(f"measured_{name}")],
                                   rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(series[f"/beat/{name}/model"][1], beat[:, head.index(f"model_{name}")],
                                   rtol=1e-12, atol=1e-15)
    for e in ("/world/stroke_plane", "/world/stroke_plane/circle", "/world/wing", "/world/wing/planform",
              "/world/wing/leading_edge", "/world/wing/blade_forces", "/world/wing/aero_resultant",
              "/world/wing/sensor", "/world/wing/sensor/wrench", "/plots/F_x/raw", "/plots/F_x/processed",
              "/plots/F_x/model", "/plots/lift/measured", "/plots/drag/model", "/plots/power/measured"):
        assert e in rows, e
    assert rows["/world/wing"] == rows["/world/wing/blade_forces"] >= 200      # ~100 3D frames per beat
    assert rows["/plots/F_x/raw"] == enc.shape[0]


def test_recording_holds_its_blueprint_and_never_changes_a_run(recorded_run):
    d = recorded_run
    assert RrdReader(str(d / "run.rrd")).blueprints()
    a = json.loads((d / "run" / "run.json").read_text())
    b = json.loads((d / "plain" / "run.json").read_text())
    a.pop("wall_s"), b.pop("wall_s")
    assert a == b


def test_thorax_recording(tmp_path):
    assert main(["thorax", "--out", str(tmp_path / "th"), "--rerun", str(tmp_path / "th.rrd")]) == 0
    series, rows = _columns(tmp_path / "th.rrd")
    head, steady = _csv(tmp_path / "th" / "steady.csv")
    np.testing.assert_allclose(series["/plots/angles/theta_f"][1], steady[:, head.index("theta_f_deg")], atol=1e-9)
    np.testing.assert_allclose(series["/plots/M_y/aero"][1], steady[:, head.index("aero_My_Nm")], rtol=1e-12)
    assert "/world/wing/aero_resultant" in rows and RrdReader(str(tmp_path / "th.rrd")).blueprints()


def test_strict_mode_raises_on_malformed_logging(tmp_path):
    from mjflap.output.recorder import abort_recording, open_recording, scalars
    rec = open_recording(str(tmp_path / "x.rrd"))
    assert rr.strict_mode()
    with pytest.raises(ValueError):
        rec.log("bad", rr.Points3D([[0, 0]]), strict=True)           # 2-D points for a 3-D archetype
    with pytest.raises(ValueError, match="values for"):
        scalars(rec, "p", "sim_time", np.arange(3.0), np.arange(4.0))
    abort_recording(rec)
    assert list(tmp_path.iterdir()) == []


def test_a_failed_recording_leaves_nothing_behind(tmp_path):
    from mjflap.output.recorder import save
    from mjflap.present.recording import run_blueprint

    def broken(rec):
        raise RuntimeError("simulated failure while recording")
    with pytest.raises(RuntimeError):
        save(str(tmp_path / "r.rrd"), broken, run_blueprint())
    assert list(tmp_path.iterdir()) == []


def test_bad_rerun_paths_and_view_without_display(tmp_path, capsys, monkeypatch):
    assert main(["run", "--rerun", str(tmp_path / "nope" / "x.rrd")]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert main(["run", "--rerun", str(tmp_path / "x.txt")]) == 2
    assert ".rrd" in capsys.readouterr().err
    assert main(["run", "--rerun", str(tmp_path / ".rrd")]) == 2
    (tmp_path / "d.rrd").mkdir()
    assert main(["run", "--rerun", str(tmp_path / "d.rrd")]) == 2
    assert "is a folder" in capsys.readouterr().err
    assert main(["run", "--rerun", "/proc/x.rrd"]) == 2
    assert "cannot create" in capsys.readouterr().err
    (tmp_path / "junk.rrd").write_bytes(b"not a recording")
    assert main(["view", str(tmp_path / "junk.rrd")]) == 2
    assert "not a rerun recording" in capsys.readouterr().err
    assert main(["view", str(tmp_path / "missing.rrd")]) == 2
    assert "does not exist" in capsys.readouterr().err
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    from mjflap.output.recorder import save
    from mjflap.present.recording import run_blueprint
    f = tmp_path / "r.rrd"
    save(str(f), lambda rec: rec.log("x", rr.Points3D([[0, 0, 0]]), static=True), run_blueprint())
    assert main(["view", str(f)]) == 1
    err = capsys.readouterr().err
    assert "no display" in err and len(err.strip().splitlines()) == 1


def test_recording_properties_name_the_code_that_made_it(recorded_run):
    from mjflap.output.versions import versions
    d = recorded_run
    props = [ch.to_record_batch().to_pylist()[0] for ch in RrdReader(str(d / "run.rrd")).stream()
             if ch.entity_path == "/__properties/versions"]
    assert props and {k: props[0][k][0] for k in versions()} == versions()


def test_a_stateful_air_records_its_wake_without_changing_the_flight():
    """The step loop flown in pieces for the wake's snapshots is the same flight bit for bit, and a
    snapshot's trailing-edge row sits on the lattice's trailing edge at the pose of the last step
    (the thorax records every step, so that pose is in the record)."""
    from mjflap.aero import get_model
    from mjflap.aero.lattice import build_lattice
    from mjflap.geometry.frames import wing_to_world
    from mjflap.thorax.params import ThoraxParams
    from mjflap.thorax.rig import ThoraxRig
    air = get_model("vortex-lattice")
    rig = ThoraxRig(ThoraxParams())
    st = rig.strips(20)
    pieces = rig.advance(1, air, st, 1.2, wake_frames=4)
    whole = ThoraxRig(ThoraxParams()).advance(1, air, st, 1.2)
    assert whole.wake == () and len(pieces.wake) == 4
    for name in ("theta", "dtheta", "aero_force", "aero_moment", "drive_torque"):
        np.testing.assert_array_equal(getattr(pieces, name), getattr(whole, name), err_msg=name)
    times = [fr.t for fr in pieces.wake]
    assert times == sorted(times) and abs(times[-1] - (pieces.t[-1] + pieces.timestep)) < 1e-12
    P, gamma = pieces.wake[-1].sheets["te"]
    assert P.shape[0] == gamma.shape[0] + 1 >= 2 and np.all(np.isfinite(P)) and np.any(gamma != 0)
    lat = build_lattice(st, air.M, air.N, air.spacing, air.span_spacing)
    edge = lat.vertices[air.M] @ wing_to_world(0.0, *pieces.theta[-1]).T
    np.testing.assert_allclose(P[0], edge, rtol=0, atol=1e-12)


@pytest.mark.slow
def test_vortex_lattice_run_recording_draws_the_wake(tmp_path):
    from mjflap.lab.rig import WAKE_FRAMES_PER_BEAT
    from mjflap.lab.runner import RunConfig, run_flapper
    path = tmp_path / "vl.rrd"
    air = "vortex-lattice:M=2,N=4"          # a coarse lattice: the recording is under test, not the air
    argv = ["run", "--physics", air, "--cycles", "1", "--settle-cycles", "1", "--json"]
    assert main(argv + ["--rerun", str(path)]) == 0
    result = run_flapper(config=RunConfig(physics=air, cycles=1, settle_cycles=1),
                         wake_frames=WAKE_FRAMES_PER_BEAT)
    frames = result.trace.wake
    assert len(frames) == WAKE_FRAMES_PER_BEAT
    series, rows = _columns(path)
    assert rows["/world/stroke_plane/wake/te/rings"] == rows["/world/stroke_plane/wake/te/lattice"] == len(frames)
    last = None
    for ch in RrdReader(str(path)).stream():
        if ch.entity_path == "/world/stroke_plane/wake/te/rings":
            last = ch.to_record_batch().column("Points3D:positions").to_pylist()[-1]
    P, gamma = frames[-1].sheets["te"]
    centre = 0.25 * (P[:-1, :-1] + P[1:, :-1] + P[:-1, 1:] + P[1:, 1:])
    np.testing.assert_allclose(np.array(last), centre.reshape(-1, 3), rtol=0, atol=1e-6)   # float32 in the file


@pytest.mark.slow
def test_thorax_in_a_wake_reaches_a_statistical_steady_state_and_records_it(tmp_path, capsys):
    """The thorax in vortex-lattice air: its beats jitter without end (the wake never repeats), so it
    settles statistically (the drift between two 10-beat phase averages within its bound), its
    steady beat is the phase average, and the recording draws the last beat's wake. On a coarse
    lattice (M = 2, N = 4): what is tested is the stopping rule and the recording, which behave at
    the default lattice as here, in about three times the time."""
    from mjflap.thorax.steady_state import DRIFT_SIGMAS, STATEFUL_TOLERANCE_DEG, STATEFUL_WINDOW_BEATS
    path = tmp_path / "th.rrd"
    assert main(["thorax", "--physics", "vortex-lattice:M=2,N=4", "--json", "--out", str(tmp_path / "th"),
                 "--rerun", str(path)]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["averaged_beats"] == STATEFUL_WINDOW_BEATS and d["tolerance_deg"] == STATEFUL_TOLERANCE_DEG
    assert d["change_deg"] < d["bound_deg"] and 2 * STATEFUL_WINDOW_BEATS <= d["cycles"] < 300
    assert d["bound_deg"] == pytest.approx(STATEFUL_TOLERANCE_DEG + DRIFT_SIGMAS * math.sqrt(0.2) * d["jitter_deg"])
    assert d["jitter_deg"] > 0.05                     # a statistical state, not a periodic one
    assert abs(d["energy"]["mismatch"]) < 0.01 and d["metrics"]["CL"] > 0
    series, rows = _columns(path)
    head, steady = _csv(tmp_path / "th" / "steady.csv")
    np.testing.assert_allclose(series["/plots/angles/theta_f"][1], steady[:, head.index("theta_f_deg")], atol=1e-9)
    assert rows["/world/stroke_plane/wake/te/rings"] > 0


@pytest.fixture
def full_disk(tmp_path):
    """A real file system of 200 kB (tmpfs; needs root), unmounted afterwards."""
    import subprocess
    folder = tmp_path / "small"
    folder.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=200k", "tmpfs", str(folder)],
                      capture_output=True).returncode != 0:
        pytest.skip("cannot mount a small tmpfs here (not root)")
    try:
        yield folder
    finally:
        subprocess.run(["umount", str(folder)], capture_output=True)


def test_a_recording_on_a_really_full_disk_is_one_line_and_keeps_the_out_files(tmp_path, full_disk):
    """rerun's core printed three coloured lines of its own before mjflap's; the line said why in
    rerun's words ("Failed to decode frame ...") and twice that nothing was saved."""
    import subprocess
    import sys
    env = {k: v for k, v in os.environ.items() if k != "RUST_LOG"}
    cmd = [sys.executable, "-m", "mjflap", "run", "--cycles", "1", "--settle-cycles", "1", "--out",
           str(tmp_path / "r"), "--rerun", str(full_disk / "r.rrd")]
    done = subprocess.run(cmd, capture_output=True, text=True, env=env)
    err = done.stderr.strip().splitlines()
    assert done.returncode == 1 and len(err) == 1, err
    assert "the disk is full" in err[0] and err[0].count("no recording was saved") == 1, err
    assert os.listdir(full_disk) == [] and (tmp_path / "r" / "run.json").is_file()


def test_a_recording_on_an_already_full_disk_is_one_line_exit_1_and_leaves_nothing(tmp_path, full_disk):
    """A fourth probe: on a disk already full, rerun's own save failed, giving its raw message with
    exit 2 (the bad-input code) and a 0-byte temporary beside the target."""
    import errno
    import subprocess
    import sys
    fd = os.open(full_disk / "filler", os.O_WRONLY | os.O_CREAT)     # fill the disk to its last byte
    try:
        while True:
            os.write(fd, b"x" * 512)
    except OSError as e:
        assert e.errno == errno.ENOSPC
    finally:
        os.close(fd)
    cmd = [sys.executable, "-m", "mjflap", "run", "--cycles", "1", "--settle-cycles", "1", "--out",
           str(tmp_path / "r"), "--rerun", str(full_disk / "r.rrd")]
    done = subprocess.run(cmd, capture_output=True, text=True)
    err = done.stderr.strip().splitlines()
    assert done.returncode in (1, 2) and len(err) == 1 and "Failed to" not in err[0], err   # never rerun's words
    if done.returncode == 1:                                     # the probe of the target may pass or fail
        assert "the disk is full" in err[0], err
    assert os.listdir(full_disk) == ["filler"], os.listdir(full_disk)


def test_rerun_on_a_full_disk_fails_and_keeps_the_out_files(tmp_path, capsys, monkeypatch):
    _truncating_disconnect(monkeypatch, tmp_path)
    out, rrd = tmp_path / "run", tmp_path / "run.rrd"
    code, stdout, err = _cli(capsys, "run", "--cycles", 1, "--settle-cycles", 1, "--out", out, "--rerun", rrd)
    assert code == 1
    assert "not written completely" in _one_line(err)
    assert (out / "run.json").is_file() and (out / "encoder.csv").is_file()
    assert sorted(os.listdir(tmp_path)) == ["run"]           # no recording, no temporary


def test_thorax_recording_on_a_full_disk_leaves_nothing(tmp_path, monkeypatch, thorax_default):
    _truncating_disconnect(monkeypatch, tmp_path)
    with pytest.raises(OutputError, match="not written completely"):
        record(thorax_default, str(tmp_path / "t.rrd"))     # what `thorax --rerun` calls
    assert os.listdir(tmp_path) == []


def _small_rrd(path):
    import rerun as rr
    rec = rr.RecordingStream("mjflap-test")
    rec.save(str(path))
    for i in range(200):
        rec.set_time("t", sequence=i)
        rec.log("a", rr.Scalars([float(i)]))
    rec.disconnect()
    return str(path)


def test_view_on_a_truncated_recording_is_one_line(tmp_path, capsys, monkeypatch):
    path = _small_rrd(tmp_path / "r.rrd")
    with open(path, "r+b") as fh:
        fh.truncate(os.path.getsize(path) - 1)
    monkeypatch.setenv("DISPLAY", ":99")
    monkeypatch.setattr(subprocess, "Popen", lambda *a, **k: pytest.fail("no viewer for a broken file"))
    code, _, err = _cli(capsys, "view", path)
    assert code == 2 and "truncated" in _one_line(err)


class _FakeViewer:
    def __init__(self, cmd, rc, message, **kw):
        self.cmd, self.rc = cmd, rc
        if kw.get("stderr") is not None and message:
            kw["stderr"].write(message.encode())
            kw["stderr"].flush()
        self.returncode = None

    def wait(self, timeout=None):
        if self.rc is None:
            raise subprocess.TimeoutExpired(self.cmd, timeout)
        self.returncode = self.rc
        return self.rc


def _mock_viewer(monkeypatch, rc, message=""):
    started = []

    def popen(cmd, **kw):
        started.append(cmd)
        return _FakeViewer(cmd, rc, message, **kw)
    monkeypatch.setattr(subprocess, "Popen", popen)
    monkeypatch.setenv("DISPLAY", ":99")
    return started


def test_view_reports_a_viewer_that_cannot_open_its_window(tmp_path, capsys, monkeypatch):
    path = _small_rrd(tmp_path / "r.rrd")
    started = _mock_viewer(monkeypatch, 1, "Error: failed to open display ':99'\n")
    code, out, err = _cli(capsys, "view", path)
    assert code == 1 and out == "" and "failed to open display" in _one_line(err)
    assert started


def test_view_starts_a_viewer_bound_to_localhost(tmp_path, capsys, monkeypatch):
    path = _small_rrd(tmp_path / "r.rrd")
    started = _mock_viewer(monkeypatch, None)
    code, out, err = _cli(capsys, "view", path)
    assert code == 0 and "started" in out
    cmd = started[0]
    assert cmd[cmd.index("--bind") + 1] == "127.0.0.1" and "0.0.0.0" not in cmd


def test_a_killed_recordings_temporary_is_removed(tmp_path, thorax_default):
    from mjflap.output.recorder import save
    from mjflap.present.recording import record_thorax, thorax_blueprint
    stale = tmp_path / f".t.rrd.{DEAD_PID}.k1ll3d_x.tmp"
    stale.write_bytes(b"partial")
    save(str(tmp_path / "t.rrd"), lambda rec: record_thorax(thorax_default, rec), thorax_blueprint())
    assert sorted(os.listdir(tmp_path)) == ["t.rrd"]


def _transforms(path, entity):
    """(times s (n,), translations (n, 3)) of an entity's Transform3D column."""
    t, x = [], []
    for ch in RrdReader(str(path)).stream():
        if ch.entity_path != entity:
            continue
        b = ch.to_record_batch()
        if "Transform3D:translation" not in b.schema.names:
            continue
        t += [v / 1e9 for v in b.column("sim_time").cast("int64").to_pylist()]
        x += [row[0] for row in b.column("Transform3D:translation").to_pylist()]
    order = np.argsort(t, kind="stable")
    return np.array(t)[order], np.array(x, dtype=float)[order]


def test_a_hover_recording_draws_the_flight_it_saved(tmp_path):
    assert main(["hover", "--seconds", "0.5", "--out", str(tmp_path / "h"), "--rerun", str(tmp_path / "h.rrd")]) == 0
    rrd = tmp_path / "h.rrd"
    assert RrdReader(str(rrd)).blueprints()
    series, rows = _columns(rrd)
    head, path = _csv(tmp_path / "h" / "path.csv")
    assert head == ["t", "x", "y", "z"]
    # the body's pose at each 3D frame is the saved path's position at that time
    t, body = _transforms(rrd, "/world/body")
    assert 10 <= t.size <= path.shape[0]
    at = np.searchsorted(path[:, 0], t - 1e-12)
    np.testing.assert_allclose(path[at, 0], t, atol=1e-9)
    np.testing.assert_allclose(body, path[at, 1:], rtol=0, atol=1e-6)   # rerun stores float32
    # each wing's base rides on the body at its mount (models/vehicle: 12 mm aside, 30 mm up)
    for side, y in (("left", 0.012), ("right", -0.012)):
        _, wing = _transforms(rrd, f"/world/{side}_wing")
        np.testing.assert_allclose(np.linalg.norm(wing - body, axis=1), math.hypot(y, 0.03), atol=1e-6)
    # the distance plotted is the saved path's distance from the start the record states
    hover = json.loads((tmp_path / "h" / "hover.json").read_text())
    tt, dist = series["/plots/position_error"]
    np.testing.assert_allclose(tt / 1e9, path[:, 0], atol=1e-9)
    assert abs(float(np.sqrt(np.mean(dist ** 2))) - hover["position_rms"]) < 1e-6
    assert len(series["/plots/drive/amplitude"][1]) == hover["beats"]
    # the servo drive's four inputs are plotted, the differential rotation phase within the range hover.json states
    for name in ("amplitude", "offset", "differential", "rotation_phase_differential"):
        assert len(series[f"/plots/drive/{name}"][1]) == hover["beats"]
    phase = series["/plots/drive/rotation_phase_differential"][1]
    np.testing.assert_allclose([phase.min(), phase.max()], hover["rotation_phase_differential_range_deg"], rtol=0,
                               atol=1e-9)
    assert rows.get("/world/body/aero_force", 0) == t.size


@pytest.mark.slow
def test_a_thorax_hover_recording_draws_its_flight_hinges_and_drive(tmp_path, monkeypatch, thorax_orbit,
                                                                    thorax_stability):
    """`mjflap hover --actuation thorax --rerun` (the orbit and its stability from the session's fixtures, a
    0.2 s flight): the body's pose is the saved path, each wing rides on the body at its mount, the thorax
    drive's four inputs are plotted once a beat within the range hover.json states, and the hinges plotted
    are the thorax's six: the passive rotation swings past the clamp angle, as on the orbit."""
    import mjflap.vehicle.hover as hover_module
    from mjflap.vehicle.model import SIDES
    from mjflap.vehicle.stability import THORAX_DRIVE_INPUTS
    rig, orbit = thorax_orbit
    monkeypatch.setattr(hover_module, "trim", lambda rig: orbit)
    monkeypatch.setattr(hover_module, "stability", lambda o, rig: thorax_stability)
    out, rrd = tmp_path / "h", tmp_path / "h.rrd"
    assert main(["hover", "--actuation", "thorax", "--tilt", "0", "--seconds", "0.2", "--out", str(out),
                 "--rerun", str(rrd)]) == 0
    assert RrdReader(str(rrd)).blueprints()
    series, rows = _columns(rrd)
    _, path = _csv(out / "path.csv")
    hover = json.loads((out / "hover.json").read_text())
    assert hover["actuation"] == "thorax" and hover["beats"] == 4
    t, body = _transforms(rrd, "/world/body")
    at = np.searchsorted(path[:, 0], t - 1e-12)
    assert 40 <= t.size <= path.shape[0]
    np.testing.assert_allclose(body, path[at, 1:], rtol=0, atol=1e-6)
    for side, y in (("left", 0.012), ("right", -0.012)):
        _, wing = _transforms(rrd, f"/world/{side}_wing")
        np.testing.assert_allclose(np.linalg.norm(wing - body, axis=1), math.hypot(y, 0.03), atol=1e-6)
    assert rows.get("/world/body/aero_force", 0) == t.size
    for name in THORAX_DRIVE_INPUTS:
        assert len(series[f"/plots/drive/{name.removesuffix('_deg')}"][1]) == hover["beats"]
    amp = series["/plots/drive/amplitude"][1]
    lo, hi = hover["amplitude_range_deg"]
    np.testing.assert_allclose([amp.min(), amp.max()], [lo, hi], rtol=0, atol=1e-9)
    hinges = {e.removeprefix("/plots/hinges/") for e in series if e.startswith("/plots/hinges/")}
    assert hinges == {f"{s}_{j}" for s in SIDES for j in ("excitation", "flap", "rotation")}
    star = rig.vehicle.thorax.theta_r_star_deg
    for side in SIDES:
        rot = series[f"/plots/hinges/{side}_rotation"][1]
        assert len(rot) == path.shape[0] and rot.min() < -star and rot.max() > star


def test_a_thorax_hover_result_without_its_vehicle_is_refused_not_drawn_as_a_servo_one(tmp_path):
    """``HoverResult.vehicle`` is the typed contract the recording reads (it read ``getattr(result, "vehicle",
    None)`` and drew a thorax record left without its vehicle as the servo preset): None is for a servo record
    only; a thorax one is refused in one line and nothing is written."""
    from types import SimpleNamespace

    from mjflap.errors import InputError
    from mjflap.vehicle.hover import HoverRecord, HoverResult
    from mjflap.vehicle.model import Vehicle
    from mjflap.vehicle.rig import FreeFlightRig
    rig = FreeFlightRig(Vehicle("paper-scale"), None)
    n = 4
    flight = SimpleNamespace(t=np.arange(n) * rig.timestep, qpos=np.tile(rig.model.qpos0, (n, 1)),
                             deviation=np.zeros((1, 24)), drive=np.zeros((1, 4)), force=None)
    numbers = dict(latency_ms=5.0, seed=0, seconds=0.05, beats=1, offset_mm=3.0, tilt_deg=3.0, position_rms=0.0,
                   position_max=0.0, final_position_error=0.0, tilt_rms_deg=0.0, estimate_position_rms=math.nan,
                   estimate_attitude_rms_deg=math.nan, amplitude_range_deg=[20.0, 20.0], trim_residual=0.0,
                   wall_s=0.0, versions={})
    thorax = HoverRecord(vehicle="paper-scale", air="paper", controller="lqr", sensors="ideal", actuation="thorax",
                         thorax_design="models/thorax/designed.json", **numbers)
    path = tmp_path / "h.rrd"
    with pytest.raises(InputError, match="its record is of a thorax vehicle") as e:
        record(HoverResult(record=thorax, flight=flight, vehicle=None), str(path))
    assert "\n" not in str(e.value) and not path.exists() and os.listdir(tmp_path) == []
