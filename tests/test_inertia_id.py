"""The identification flight (mjflap/lab/inertia_id.py): its fit, its flight, and the targets it
exists for (issue 27): in the default lab and paper air the diagonal of the inertia about B within
1 %, the nominal P_rot within 1 mW of the ideal lab's, the calibration's C_my within 3 % and the
phi_r where P_rot turns positive within 1 deg of the ideal lab's; each target is also shown missed by
the lab that keeps the CAD inertia (``inertia_id=False``), so the tests can fail."""
import json
import math

import numpy as np
import pytest

from mjflap import KinematicParams, RunConfig, records
from mjflap.geometry.kinematics import WingMotion
from mjflap.lab import inertia_id as ii
from mjflap.lab.runner import run_flapper
from mjflap.paper.calibration import calibrate


def _motion(n=4000, seed=3):
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 1e-4
    cols = {k: rng.standard_normal(n) for k in ("theta_f", "dtheta_f", "ddtheta_f", "dtheta_r", "ddtheta_r")}
    return WingMotion(t=t, theta_r=0.5 * rng.standard_normal(n), f=1.0, beta=0.0, **cols)


def test_the_fit_recovers_a_known_tensor_exactly_and_reports_its_conditioning():
    J = np.array([[2.3e-4, 1e-6, -2e-6], [1e-6, 1.6e-5, 4.3e-5], [-2e-6, 4.3e-5, 2.1e-4]])
    m = _motion()
    Phi = ii.regressor(m)
    # the regressor is the derivative of J dw + w x J w: the moment of any J is Phi @ its terms
    w = np.stack([-m.dtheta_f * np.sin(m.theta_r), m.dtheta_r, m.dtheta_f * np.cos(m.theta_r)], -1)
    from mjflap.geometry.frames import wing_angular_acceleration
    dw = wing_angular_acceleration(m.theta_r, m.dtheta_f, m.dtheta_r, m.ddtheta_f, m.ddtheta_r)
    y = dw @ J.T + np.cross(w, w @ J.T)
    x, se, rms, ratio, cond = ii.fit(Phi, y)
    assert np.allclose(ii._tensor(x), J, rtol=1e-10, atol=1e-16)
    assert rms < 1e-15 and ratio < 1e-10 and 1.0 <= cond < 10.0
    assert np.all(se < 1e-12)


def test_the_multisine_peaks_at_its_amplitude_and_its_derivatives_are_its_own():
    T = 0.1
    t = np.linspace(0.0, T, 20001)
    v, dv, ddv = ii.multisine((2, 3, 5), 0.04, t, T)
    assert np.max(np.abs(v)) == pytest.approx(0.04, rel=1e-3)
    assert np.allclose(np.gradient(v, t), dv, atol=1e-3 * np.max(np.abs(dv)))
    assert np.allclose(np.gradient(dv, t), ddv, atol=2e-3 * np.max(np.abs(ddv)))


@pytest.fixture(scope="module")
def labs():
    """The nominal point flown by the default lab, the lab with the CAD inertia and the ideal lab."""
    p = KinematicParams()
    return {"lab": run_flapper(p, config=RunConfig(cycles=3)),
            "cad": run_flapper(p, config=RunConfig(cycles=3, inertia_id=False)),
            "ideal": run_flapper(p, config=RunConfig.ideal_lab(cycles=3))}


def test_the_default_lab_identifies_the_diagonal_within_one_percent_and_cad_does_not(labs):
    assert max(abs(e) for e in labs["lab"].lab.inertia_error()) < 0.01
    assert max(abs(e) for e in labs["cad"].lab.inertia_error()) > 0.02
    d = records.to_json(labs["lab"].record())["lab"]
    found = d["inertia_id"]
    assert np.allclose(d["mass_properties"]["inertia_about_B_kg_m2"], found["inertia_about_B_kg_m2"])
    assert found["diagonal_error"] == pytest.approx(d["inertia_error"], abs=1e-12)
    assert max(abs(e) for e in found["diagonal_error"]) < 0.01
    assert 0 < found["residual_ratio"] < 0.05 and 1 <= found["condition"] < 10
    assert found["duration_s"] > 0 and found["amplitude_deg"] == ii.ID_AMPLITUDE_DEG
    assert records.to_json(labs["cad"].record())["lab"]["inertia_id"] is None
    cad = labs["cad"].record().lab
    assert cad.cad.inertia_about_B_kg_m2 == cad.mass_properties.inertia_about_B_kg_m2


def test_the_nominal_p_rot_is_within_one_milliwatt_of_the_ideal_labs_and_cads_is_not(labs):
    ideal = labs["ideal"].measured.P_rot
    assert abs(labs["lab"].measured.P_rot - ideal) < 1e-3
    assert abs(labs["cad"].measured.P_rot - ideal) > 1e-3


@pytest.mark.slow
def test_the_calibrations_c_my_is_within_three_percent_and_cads_is_not():
    alphas = (20.0, 40.0, 60.0)
    lab = calibrate("paper", cycles=2, alphas_deg=alphas)
    cad = calibrate("paper", cycles=2, alphas_deg=alphas, base=RunConfig(inertia_id=False))
    assert lab.C_my == pytest.approx(0.5, rel=0.03)
    assert abs(cad.C_my / 0.5 - 1) > 0.03


def _crossing(phis, y):
    for i in range(len(phis) - 1):
        if y[i] < 0 <= y[i + 1]:
            return phis[i] - y[i] * (phis[i + 1] - phis[i]) / (y[i + 1] - y[i])
    return math.nan


@pytest.mark.slow
def test_the_phi_r_where_p_rot_turns_positive_is_within_one_degree_of_the_ideal_labs_and_cads_is_not():
    """Exp. 2's evidence for the power claims (Theta_f = 90 deg, nominal flip), on the bracket of
    phi_r where the ideal lab's P_rot turns positive."""
    phis = (5.0, 10.0)

    def cross(config):
        y = [run_flapper(KinematicParams(theta_f_deg=90.0, phi_r_deg=p), config=config).measured.P_rot for p in phis]
        return _crossing(phis, y)
    ideal = cross(RunConfig.ideal_lab(cycles=2))
    assert 5.0 < ideal < 10.0
    assert abs(cross(RunConfig(cycles=2)) - ideal) < 1.0
    assert not abs(cross(RunConfig(cycles=2, inertia_id=False)) - ideal) < 1.0      # nan (no crossing) or > 1 deg


def test_the_flight_recovers_the_inertia_in_vacuum_and_the_air_leaks_little():
    """With the true mass and COM and no offset, in vacuum the fit's error is the lab's own (encoders,
    noise, the integrator); in paper air the leak is what the air adds, small at the default amplitude."""
    from mjflap.aero import get_model
    from mjflap.geometry.wing import DEFAULT_PLANFORM, load_planform
    from mjflap.lab import imperfections
    from mjflap.lab.rig import FlapperRig, timing_for
    planform = load_planform(DEFAULT_PLANFORM)
    strips = planform.strips(RunConfig().strips)
    timing = timing_for(3.72)
    rig = FlapperRig(0.0, timestep=timing.timestep, planform=planform)
    truth = rig.wing_mass_properties()
    T = np.diag(truth.inertia_about_origin())
    bias = imperfections.FTBias(0, enabled=False)
    out = {}
    for name, air, amp in (("vacuum", None, ii.ID_AMPLITUDE_DEG), ("paper", get_model("paper"), ii.ID_AMPLITUDE_DEG),
                           ("vacuum 4", None, 4.0), ("paper 4", get_model("paper"), 4.0)):
        out[name] = ii.identify(rig, air, strips, 1.2, timing.substeps, bias, np.zeros(6), truth.mass, truth.com,
                                0, 0.0, excitation=ii.Excitation(amplitude_deg=amp))
    for name in out:
        assert np.max(np.abs(np.diag(out[name].inertia_B) / T - 1)) < 1e-3, name
    # at the default amplitude the air hides below the noise floor of the residual; at 4 deg it shows
    assert out["paper"].residual_ratio == pytest.approx(out["vacuum"].residual_ratio, rel=0.1)
    assert out["paper 4"].residual_ratio > 2 * out["vacuum 4"].residual_ratio


def test_cli_no_inertia_id_keeps_cad_inertia(capsys):
    from mjflap.cli import main
    assert main(["run", "--cycles", "1", "--settle-cycles", "1", "--no-inertia-id", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["config"]["inertia_id"] is False and d["lab"]["inertia_id"] is None
    assert d["lab"]["mass_properties"]["inertia_about_B_kg_m2"] == d["lab"]["cad"]["inertia_about_B_kg_m2"]
    assert main(["run", "--cycles", "1", "--settle-cycles", "1", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["config"]["inertia_id"] is True and d["lab"]["inertia_id"]["condition"] >= 1


def test_a_bad_inertia_id_keyword_is_refused_in_one_line():
    from mjflap import InputError
    with pytest.raises(InputError, match="inertia_id = 'yes' must be true or false"):
        RunConfig(inertia_id="yes")


def test_the_identification_works_on_an_inclined_stroke_plane():
    r = run_flapper(KinematicParams(beta_deg=60.0), config=RunConfig(cycles=1, settle_cycles=1))
    assert max(abs(e) for e in r.lab.inertia_error()) < 0.01
