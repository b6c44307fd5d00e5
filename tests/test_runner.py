
import pytest

from mjflap import InputError, KinematicParams, RunConfig, records
from mjflap.lab.runner import run_flapper


@pytest.mark.parametrize("which", ["nominal_run", "wide_run"])
def test_measured_matches_the_model_within_2_percent(which, request):
    r = request.getfixturevalue(which)
    for k in ("CL", "CD", "L_over_D"):
        assert getattr(r.measured, k) == pytest.approx(getattr(r.model, k), rel=0.02), k


def test_nominal_run_reports_the_papers_scaling(nominal_run, wide_run):
    assert nominal_run.Re == pytest.approx(18326, rel=1e-9)
    assert wide_run.K == pytest.approx(0.0385, rel=0.005)
    # f Theta_f is what Re fixes: f scales inversely with Theta_f.
    assert nominal_run.f * 70 == pytest.approx(wide_run.f * 90, rel=1e-12)
    # Hovering at beta = 0 with alpha_u = alpha_d: lift up, net horizontal force ~ 0.
    assert nominal_run.measured.Fv > 0
    assert abs(nominal_run.model.Fh) < 1e-3 * nominal_run.model.Fv
    assert nominal_run.measured.CL > 0 and nominal_run.measured.P_total > 0


def test_same_seed_same_numbers_other_seed_other_noise():
    # The ideal lab (--lab-truth): the seed drives the F/T noise alone. With the default lab it also
    # draws the sensor's offset and drift and the tare's noise (tests/test_lab.py).
    p, c = KinematicParams(), RunConfig.ideal_lab(cycles=2, seed=7)
    a, b = (records.to_json(run_flapper(p, config=c).record()) for _ in range(2))
    a.pop("wall_s"), b.pop("wall_s")
    assert a == b
    other = records.to_json(run_flapper(p, config=RunConfig.ideal_lab(cycles=2, seed=8)).record())
    # The seed drives the F/T noise only; encoders are noise-free quantisers, so the model side is unchanged.
    assert other["measured"] != a["measured"] and other["model"] == a["model"]
    assert other["measured"]["CL"] == pytest.approx(a["measured"]["CL"], rel=0.01)


def test_truncated_model_misses_the_rotational_peaks(nominal_run):
    """At Theta_f = 70 deg the rotational term F2 changes the beat; C1 F1 alone differs."""
    t = run_flapper(KinematicParams(), config=RunConfig(cycles=2, model="paper-truncated"))
    assert abs(t.model.CD / nominal_run.model.CD - 1) > 0.01


@pytest.mark.parametrize("kw, match", [({"cycles": 0}, "cycles"), ({"re": -1}, "re"), ({"rho": float("nan")}, "rho"),
                                       ({"strips": 0}, "strips"), ({"physics": "nope"}, "unknown"),
                                       ({"seed": -1}, "seed"), ({"planform": "/nonexistent.csv"}, "does not exist")])
def test_bad_run_configuration(kw, match):
    with pytest.raises(InputError, match=match):
        c = RunConfig(**kw)
        run_flapper(KinematicParams(), config=c)
