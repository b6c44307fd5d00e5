"""Calibration (Sec. III.C) from simulated sensor data, and `mjflap compare`."""
import json
import math
import os

import pytest

from mjflap.cli import main
from mjflap.lab.runner import RunConfig
from mjflap.output.versions import versions
from mjflap.paper.calibration import calibrate


@pytest.fixture(scope="module")
def paper_calibration():
    # The ideal lab (--lab-truth): the sensor chain alone. With the default lab the CAD inertia's
    # errors move C_my (docs/background/measurement-chain.md, "Lab error budget").
    return calibrate("paper", cycles=2, base=RunConfig.ideal_lab())


def test_calibration_recovers_the_papers_coefficients(paper_calibration):
    c = paper_calibration
    assert c.dC1_dalpha == pytest.approx(6 / math.pi, rel=0.03)
    assert c.C2 == pytest.approx(0.65, rel=0.03)
    assert c.C_my == pytest.approx(0.5, rel=0.03)
    # C1 rises monotonically with alpha*, as the paper found
    assert all(b > a for a, b in zip(c.C1, c.C1[1:]))


def test_calibration_finds_no_rotational_term_in_the_truncated_air():
    c = calibrate("paper-truncated", cycles=2, alphas_deg=(20.0, 40.0, 60.0), base=RunConfig.ideal_lab())
    assert c.C2 < 0.05
    assert c.dC1_dalpha == pytest.approx(6 / math.pi, rel=0.03)


@pytest.mark.slow
def test_compare_writes_table_figure_and_calibration(tmp_path, capsys):
    out = tmp_path / "cmp"
    code = main(["compare", "--physics", "paper,whitney-wood", "--cycles", "1", "--workers", "1", "--out", str(out),
                 "--no-calibration"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    assert sorted(os.listdir(out)) == [".mjflap-output", "compare.csv", "compare.json", "compare.png", "points"]
    assert len(os.listdir(out / "points" / "compare")) == 2 * 14           # one point file per flight
    obj = json.loads((out / "compare.json").read_text())
    from test_schemas import validate
    validate("compare", obj)
    assert obj["physics"] == ["paper", "whitney-wood"] and obj["model_name"] == "paper"
    assert obj["versions"] == versions()
    assert len(obj["points"]) == 2 * 14
    paper_nominal = next(p for p in obj["points"] if p["physics"] == "paper" and p["case"] == "nominal")
    assert abs(paper_nominal["model_error"]["CL"]) < 0.01       # the paper model on its own air
    ww = next(p for p in obj["points"] if p["physics"] == "whitney-wood" and p["case"] == "nominal")
    assert abs(ww["model_error"]["CL"]) > 0.1                    # and on someone else's
    assert (out / "compare.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (out / "compare.csv").read_text().splitlines()[0].startswith("physics,case,alpha_deg")
    assert "whitney-wood" in captured.out


def test_compare_refuses_unknown_models(tmp_path, capsys):
    assert main(["compare", "--physics", "paper,warp", "--out", str(tmp_path / "x")]) == 2
    assert "warp" in capsys.readouterr().err
    assert main(["compare", "--physics", ",", "--out", str(tmp_path / "x")]) == 2
    assert "names no model" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_an_interrupted_compare_resumes_flying_only_the_rest(tmp_path, capsys):
    import shutil

    from mjflap.errors import InputError
    from mjflap.paper.compare import compare_models
    kw = dict(physics=["paper"], cycles=1, alphas_deg=(30.0,), with_calibration=False, workers=1)
    full = tmp_path / "full"
    ref = compare_models(out=str(full), **kw)
    pdir = full / "points" / "compare"
    assert sorted(os.listdir(pdir)) == ["paper_exp3_1.json", "paper_nominal_0.json"]
    with pytest.raises(InputError, match="use --resume"):
        compare_models(out=str(full), **kw)                  # finished points are never overwritten unasked
    part = tmp_path / "part"                                 # as a compare killed after its first flight
    shutil.copytree(full, part)
    (part / "points" / "compare" / "paper_exp3_1.json").unlink()
    kept = part / "points" / "compare" / "paper_nominal_0.json"
    text, mtime = kept.read_text(), os.path.getmtime(kept)
    got = compare_models(out=str(part), resume=True, **kw)
    assert [(p.case, p.measured, p.model) for p in got.points] == [(p.case, p.measured, p.model) for p in ref.points]
    assert kept.read_text() == text and os.path.getmtime(kept) == mtime        # read back, not flown again
    assert (part / "points" / "compare" / "paper_exp3_1.json").exists()
    # The CLI's flights are other tasks (all 13 alphas, 3 beats): --resume refuses these points, in one
    # line, before anything flies.
    for extra, said in (([], "use --resume"), (["--resume"], "flown with physics")):
        assert main(["compare", "--physics", "paper", "--no-calibration", "--out", str(part), *extra]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and said in err[0], err


def test_a_model_named_twice_is_refused_before_anything_is_written(tmp_path, capsys):
    """`compare --physics paper,paper` gave a traceback (point ids must be unique) after stamping its folder."""
    assert main(["compare", "--physics", "paper,paper", "--cycles", "1", "--out", str(tmp_path / "c")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["mjflap: error: physics 'paper' is named twice; name each model once"]
    assert not (tmp_path / "c").exists()
