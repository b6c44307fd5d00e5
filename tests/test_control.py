"""The per-beat LQR about a hover orbit: its closed loop is stable on the linear beat map, and on the
nonlinear vehicle it brings a perturbed hover back to the orbit that, open loop, it leaves."""
import numpy as np
import pytest

from mjflap.errors import InputError
from mjflap.vehicle.control import beat_lqr, fly_hover, heading_orbit
from mjflap.vehicle.model import PRESETS, Vehicle
from mjflap.vehicle.rig import FreeFlightRig
from mjflap.vehicle.stability import COORDINATES, perturbed_state, stability
from mjflap.vehicle.trim import periodicity_error, trim

_SETUPS = {}


def _setup(name):
    if name not in _SETUPS:
        rig = FreeFlightRig(Vehicle(name))
        o = trim(rig=rig)
        _SETUPS[name] = (rig, o, beat_lqr(o, stability(o, rig)))
    return _SETUPS[name]


def _kicked(o):
    """The orbit's start moved 3 mm in x, -2 mm in y, 2 mm up, rolled and pitched 3 deg, at 5 cm/s forward."""
    d = np.zeros(len(COORDINATES))
    d[:3] = 0.003, -0.002, 0.002
    d[3], d[4], d[10] = np.radians(3.0), np.radians(-3.0), 0.05
    return perturbed_state((o.qpos, o.qvel, o.joint_acc), d)


@pytest.mark.parametrize("name", PRESETS)
def test_the_lqr_returns_a_kicked_hover_to_its_orbit(name):
    rig, o, lqr = _setup(name)
    assert np.abs(lqr.closed_loop).max() < 1.0
    start = _kicked(o)
    held = fly_hover(o, rig, start, 80, lqr)
    assert held.position_error[0] > 4e-3
    assert held.position_error[-1] < 1e-4                         # back within 0.1 mm
    tilt = np.linalg.norm(held.deviation[-1, 3:5])                # roll and pitch; the heading is not held
    assert tilt < np.radians(0.05)
    assert np.all(np.abs(held.drive[:, 0] - o.drive.amplitude_deg) < 30)
    free = fly_hover(o, rig, start, 40, None)
    assert free.position_error[-1] > 0.05                         # open loop the orbit is left
    again = fly_hover(o, rig, start, 80, lqr)
    assert np.array_equal(again.deviation, held.deviation)        # the same flight, bit for bit


def test_the_orbit_turned_to_any_heading_is_the_same_hover():
    """heading_orbit(orbit, q) is the orbit's start turned about the vertical: flown for a beat, it returns to
    itself as the orbit does."""
    rig, o, _ = _setup("hummingbird")
    q = np.array([np.cos(0.35), 0.0, 0.0, np.sin(0.35)])            # 40 deg of heading
    turned = heading_orbit(o, q)
    rig.set_state(*turned)
    rig.fly(rig.vehicle.beat_commands(rig.model, o.drive))
    e = periodicity_error(turned, rig.flight_state()) / o.scales
    assert np.abs(e).max() < 1e-8
    assert not np.allclose(turned[1][:2], o.qvel[:2])


def test_bad_hover_input_is_refused():
    rig, o, lqr = _setup("hummingbird")
    with pytest.raises(InputError, match=r"beats = 0 is outside the allowed range \[1, 100000\]"):
        fly_hover(o, rig, (o.qpos, o.qvel, o.joint_acc), 0, lqr)


def test_mjflap_hover_writes_its_folder_and_holds_the_kicked_vehicle(tmp_path, capsys):
    import json

    from mjflap import records
    from mjflap.cli import main
    from mjflap.vehicle.hover import HoverRecord
    from tests.test_schemas import validate
    out = tmp_path / "hover"
    assert main(["hover", "--vehicle", "hummingbird", "--seconds", "1", "--out", str(out)]) == 0
    assert "position error" in capsys.readouterr().out
    doc = json.loads((out / "hover.json").read_text())
    validate("hover", doc)
    h = records.from_json(HoverRecord, doc)
    assert h.beats == 34 and h.controller == "lqr" and h.trim_residual <= 1e-8
    assert h.position_max >= 3e-3 and h.final_position_error < 1e-4        # kicked 3 mm, and back
    rows = (out / "path.csv").read_text().splitlines()
    assert rows[0] == "t,x,y,z" and len(rows) == 1 + 34 * 400 // 10
    assert main(["hover", "--vehicle", "hummingbird", "--seconds", "1", "--controller", "none", "--json"]) == 0
    free = json.loads(capsys.readouterr().out)
    assert free["final_position_error"] > 10 * h.final_position_error


@pytest.mark.parametrize("argv, says", [
    (["--seconds", "0"], "seconds = 0.0 s is outside the allowed range (0, 600] s"),
    (["--tilt", "31"], "tilt = 31.0 deg is outside the allowed range [0, 30] deg"),
    (["--offset", "-1"], "offset = -1.0 mm is outside the allowed range [0, 50] mm"),
    (["--controller", "pid"], "controller = 'pid' must be one of lqr, none"),
])
def test_mjflap_hover_refuses_bad_input_in_one_line(capsys, argv, says):
    from mjflap.cli import main
    assert main(["hover", *argv]) == 2
    captured = capsys.readouterr()
    err = captured.err.strip().splitlines()
    assert len(err) == 1 and says in err[0] and "Traceback" not in captured.err
