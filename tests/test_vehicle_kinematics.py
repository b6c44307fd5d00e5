"""A vehicle's servos track a kinematics table of one's own: a table of the preset's own Eqs. 17-18 beat
gives the preset's references and its orbit, the trim scales a table's flap to the amplitude that hovers,
outputs record the table as flown, and bad tables and flags are refused in one line before any write."""
import dataclasses
import json
import math

import numpy as np
import pytest

from mjflap.cli import main
from mjflap.errors import InputError
from mjflap.geometry.kinematic_table import KinematicTable
from mjflap.vehicle.model import Vehicle, WingDrive
from mjflap.vehicle.rig import FreeFlightRig
from mjflap.vehicle.trim import trim


def _own_beat_table(amplitude_deg: float, name: str = "paper-scale") -> KinematicTable:
    """The preset's Eqs. 17-18 beat at ``amplitude_deg`` (left wing, no offset), sampled on the vehicle's
    own physics grid and closed by its first row: interpolated (harmonics=None), it is exact there."""
    v = Vehicle(name)
    th, _, _ = v.beat_references(WingDrive(amplitude_deg=amplitude_deg))
    N = v.steps_per_beat
    t = np.arange(N + 1) / (v.f * N)
    return KinematicTable(t=t, theta_f=np.append(th[:, 0], th[0, 0]), theta_r=np.append(th[:, 1], th[0, 1]),
                          harmonics=None, source="own-beat")


def test_a_table_of_the_presets_own_beat_gives_its_references_at_any_drive():
    plain = Vehicle("paper-scale")
    drive = WingDrive(amplitude_deg=70.0, offset_deg=5.0, differential_deg=4.0)
    tabled = Vehicle("paper-scale", kinematics=_own_beat_table(50.0))
    (q0, v0, a0), (q1, v1, a1) = plain.beat_references(drive), tabled.beat_references(drive)
    flap, rot = [0, 2], [1, 3]
    # the angles, and the flap's rates and accelerations (scaled from the table's), are the preset's
    assert np.abs(q1 - q0).max() < 1e-12
    assert np.abs(v1[:, flap] - v0[:, flap]).max() < 1e-10 * np.abs(v0).max()
    assert np.abs(a1[:, flap] - a0[:, flap]).max() < 1e-10 * np.abs(a0).max()
    # Eq. 18's rotation is not band-limited at the 400 samples: the preset's rates are its closed form's,
    # the table's its series', which differ by what lies above the samples' Nyquist frequency
    assert np.abs(v1[:, rot] - v0[:, rot]).max() < 1e-4 * np.abs(v0[:, rot]).max()
    assert np.abs(a1[:, rot] - a0[:, rot]).max() < 1e-2 * np.abs(a0[:, rot]).max()
    # the shape is flown, not the table's period: one recorded 10 times slower flies the same beat
    slow = _own_beat_table(50.0)
    slow = dataclasses.replace(slow, t=10.0 * np.asarray(slow.t))
    for a, b in zip(tabled.beat_references(drive), Vehicle("paper-scale", kinematics=slow).beat_references(drive)):
        assert np.abs(a - b).max() < 1e-9 * np.abs(a).max()
    assert tabled.nominal_drive().amplitude_deg == pytest.approx(50.0, rel=1e-9)


@pytest.fixture(scope="module")
def preset_orbit():
    return trim(rig=FreeFlightRig(Vehicle("paper-scale")))


def test_the_trim_scales_a_tables_flap_to_the_amplitude_that_hovers(preset_orbit):
    o = trim(rig=FreeFlightRig(Vehicle("paper-scale", kinematics=_own_beat_table(50.0))))
    assert o.record.residual <= 1e-8 and abs(o.record.vertical_force_over_weight - 1.0) < 1e-3
    # the preset's orbit, but for the rotation's feed-forward (the test above)
    assert o.record.amplitude_deg == pytest.approx(preset_orbit.record.amplitude_deg, abs=1e-5)
    assert o.record.pitch_deg == pytest.approx(preset_orbit.record.pitch_deg, abs=1e-4)
    k = o.record.kinematics
    assert o.record.params is None and k["source"] == "own-beat"
    assert k["frequency_hz"] == pytest.approx(o.record.f, rel=1e-12)     # described as flown
    assert k["theta_f_amplitude_deg"] == pytest.approx(50.0, rel=1e-9)
    assert preset_orbit.record.kinematics is None and preset_orbit.record.params.theta_f_deg > 0


def test_bad_vehicle_kinematics_are_refused_in_one_line():
    table = _own_beat_table(50.0)
    cases = [(dict(actuation="thorax", kinematics=table), "drive only actuation = 'servo'"),
             (dict(kinematics=dataclasses.replace(table, beta_deg=30.0)), "must be 0"),
             (dict(kinematics=dataclasses.replace(table, theta_f=2.2 * np.asarray(table.theta_f))),
              "outside the allowed range (0, 90] deg"),
             (dict(kinematics="table.csv"), "must be a KinematicParams or a KinematicTable"),
             (dict(kinematics=dataclasses.replace(_own_beat_table(50.0), harmonics=None, t=np.linspace(0, 1, 1001),
                                                  theta_f=0.8 * np.cos(np.linspace(0, 2 * np.pi, 1001)),
                                                  theta_r=np.zeros(1001))),
              "harmonics = 500 is outside the allowed range [1, 399]")]
    for kwargs, says in cases:
        with pytest.raises(InputError, match=None) as e:
            Vehicle("paper-scale", **kwargs)
        assert says in str(e.value) and "\n" not in str(e.value)


def _write(table: KinematicTable, path) -> str:
    rows = np.column_stack([table.t, table.theta_f, table.theta_r])
    np.savetxt(path, rows, delimiter=",", header="t,theta_f,theta_r", comments="")
    return str(path)


def test_mjflap_hover_and_trim_fly_a_table_and_record_it(tmp_path, capsys):
    csv = _write(_own_beat_table(50.0), tmp_path / "beat.csv")
    assert main(["hover", "--kinematics", csv, "--seconds", "0.2", "--strips", "20", "--out",
                 str(tmp_path / "h"), "--json"]) == 0
    h = json.loads(capsys.readouterr().out)
    assert h["kinematics"]["source"] == csv and h["params"] is None
    assert h["position_max"] < 5e-3
    saved = json.loads((tmp_path / "h" / "hover.json").read_text())
    assert saved["kinematics"] == h["kinematics"]
    assert main(["trim", "--kinematics", csv]) == 0
    assert f"the servos tracking {csv}" in capsys.readouterr().out


@pytest.mark.parametrize("argv, says", [
    (["trim", "--harmonics", "5"], "--harmonics applies to --kinematics only"),
    (["hover", "--kinematics", "no-such-table.csv"], "no-such-table.csv"),
    (["trim", "--kinematics", "TABLE", "--actuation", "thorax"], "drive only --actuation servo"),
])
def test_mjflap_refuses_bad_kinematics_flags_before_any_write(tmp_path, capsys, argv, says):
    csv = _write(_own_beat_table(50.0), tmp_path / "beat.csv")
    out = tmp_path / "never"
    argv = [csv if a == "TABLE" else a for a in argv]
    assert main([*argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert says in err and err.count("\n") == 1 and "Traceback" not in err
    assert not out.exists()


def test_hovers_strips_flag_reaches_the_vehicle():
    from mjflap.cli import build_parser
    from mjflap.cli.arguments import vehicle_from
    a = build_parser().parse_args(["hover", "--strips", "7"])
    assert vehicle_from(a).strips.r.size == 7
    assert math.isclose(vehicle_from(a).f, Vehicle("paper-scale").f)
