"""mjflap.output.atomic: who may write where. One owner per output folder (the command whose result
file its marker names), never a write through a link out of a folder, never into mjflap's own
files, and the stale-temporary cleanup removes only what mjflap made."""
import json
import os

import pytest

from mjflap.cli import main
from mjflap.errors import InputError
from mjflap.output import atomic
from mjflap.resources import MODELS_DIR, PACKAGE_DIR


def _made_for(folder, marker, **files):
    """A finished mjflap folder of the command whose result file is ``marker`` (nothing flown)."""
    folder.mkdir()
    (folder / atomic.STAMP).write_text(atomic.stamp_text(marker))
    (folder / marker).write_text("{}\n")
    for name, text in files.items():
        (folder / name).write_text(text)
    return folder


def _one_error(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


@pytest.mark.parametrize("argv, owner", [
    (["thorax", "--theta-e", "40"], "summary.json"),          # a thorax result into a finished replay
    (["run", "--cycles", "1"], "summary.json"),
    (["experiment", "exp1", "--quick"], "run.json"),           # a replay into a run's folder
    (["revolve"], "thorax.json"),
    (["compare", "--physics", "paper"], "run.json"),
    (["design", "--budget", "2", "--popsize", "2"], "summary.json"),
])
def test_a_command_never_writes_into_another_commands_folder(tmp_path, capsys, argv, owner):
    out = _made_for(tmp_path / "x", owner, **{"thorax.json": "{\"kept\": 1}\n"})
    before = {p: (out / p).read_bytes() for p in os.listdir(out)}
    assert main([*argv, "--out", str(out)]) == 2
    err = _one_error(capsys)
    assert "another command's results" in err and owner in err, err
    assert {p: (out / p).read_bytes() for p in os.listdir(out)} == before       # nothing written


def test_the_same_command_writes_into_its_own_folder_again(tmp_path, capsys):
    out = tmp_path / "r"
    assert main(["run", "--cycles", "1", "--settle-cycles", "1", "--out", str(out)]) == 0
    assert atomic.folder_owner(str(out)) == "run.json"
    assert main(["run", "--cycles", "1", "--settle-cycles", "1", "--theta-f", "60", "--out", str(out)]) == 0
    assert json.loads((out / "run.json").read_text())["params"]["theta_f_deg"] == 60


def test_an_older_empty_marker_is_claimed_by_the_next_writer(tmp_path):
    out = tmp_path / "old"
    out.mkdir()
    (out / atomic.STAMP).write_text("")
    atomic.write_dir(str(out), {"run.json": "{}\n"}, marker="run.json")
    assert atomic.folder_owner(str(out)) == "run.json"


def test_an_older_folder_is_owned_by_the_results_it_holds(tmp_path, capsys):
    """A replay folder of an older mjflap (an empty marker) was claimed by `thorax --out`, which
    replaced its thorax.json beside the replay's summary and report; now its results name its owner."""
    out = tmp_path / "replay"
    out.mkdir()
    (out / atomic.STAMP).write_text("")
    for name in ("summary.json", "thorax.json", "report.md"):
        (out / name).write_text("{}\n")
    before = {f: (out / f).read_bytes() for f in os.listdir(out)}
    assert atomic.folder_owner(str(out)) == "summary.json"
    assert main(["thorax", "--max-cycles", "30", "--out", str(out)]) == 2
    assert "made for summary.json" in capsys.readouterr().err
    assert {f: (out / f).read_bytes() for f in os.listdir(out)} == before
    (out / "summary.json").unlink()
    (out / "thorax.json").unlink()
    (out / "points").mkdir()                    # an interrupted replay's folder
    assert atomic.folder_owner(str(out)) == "summary.json"


@pytest.mark.parametrize("target", [os.path.join(MODELS_DIR, "flapper", "myrun"), os.path.join(PACKAGE_DIR, "x")])
def test_nothing_writes_into_mjflaps_own_files(tmp_path, capsys, target):
    assert main(["run", "--out", target]) == 2
    assert "mjflap's own files" in _one_error(capsys) and not os.path.exists(target)
    scene = os.path.join(MODELS_DIR, "flapper", "scene.xml")
    text = open(scene, "rb").read()
    assert main(["export-model", scene]) == 2
    assert "mjflap's own files" in _one_error(capsys)
    assert open(scene, "rb").read() == text
    with pytest.raises(InputError, match="mjflap's own files"):
        atomic.check_out_file(os.path.join(MODELS_DIR, "thorax", "new.json"), "--x")
    with pytest.raises(InputError, match="mjflap's own files"):
        atomic.check_out_dir(os.path.join(MODELS_DIR, "thorax"), "run.json")


def test_a_link_inside_a_finished_folder_is_refused_before_any_write(tmp_path, capsys):
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    out = _made_for(tmp_path / "r", "summary.json")
    os.symlink(elsewhere, out / "points")
    assert main(["experiment", "exp1", "--quick", "--resume", "--out", str(out)]) == 2
    err = _one_error(capsys)
    assert "symbolic link" in err and "'points'" in err, err
    assert os.listdir(elsewhere) == []
    d = _made_for(tmp_path / "d", "design.json")
    os.symlink(elsewhere, d / "evaluations")
    assert main(["design", "--budget", "2", "--popsize", "2", "--resume", "--out", str(d)]) == 2
    assert "symbolic link" in _one_error(capsys) and os.listdir(elsewhere) == []


def test_the_stale_cleanup_never_removes_a_users_look_alike(tmp_path):
    users = tmp_path / ".res.99999.tmp"               # a user's folder with a temporary-looking name
    users.mkdir()
    (users / "mine.txt").write_text("keep me")
    users_file = tmp_path / ".res.99999.notrandom.tmp"
    users_file.write_text("keep me too")
    dead = 2 ** 22 + 17                                # no such PID
    users_dead = tmp_path / f".res.{dead}.tmp"          # the same with a dead PID: still not ours
    users_dead.write_text("keep me three")
    ours = [tmp_path / f".res.{dead}.zz_9a1b2.tmp", tmp_path / f".res.{dead}.ab_cd123.tmp"]
    ours[0].write_text("recording leftover")
    ours[1].mkdir()
    removed = atomic.remove_stale(str(tmp_path), "res")
    assert sorted(removed) == sorted(str(p) for p in ours)
    assert (users / "mine.txt").read_text() == "keep me" and users_file.exists() and users_dead.exists()
