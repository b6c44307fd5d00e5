"""Hover trim and its stability: the orbit is periodic to 1e-8 within a minute of CPU, its mean lift is the
weight (the momentum over a periodic beat cannot change), the same every time; its monodromy matrix has
the four multipliers of 1 that the still air's symmetries demand, predicts a perturbed beat, and its
damping derivatives oppose the motion with the longitudinal and lateral motions uncoupled."""
import json
import math

import numba
import numpy as np
import pytest

from mjflap import records
from mjflap.aero.whitney_wood import WhitneyWoodModel, whitney_wood_kernel
from mjflap.errors import InputError
from mjflap.vehicle import damping
from mjflap.vehicle.model import PRESETS, Vehicle
from mjflap.vehicle.rig import FreeFlightRig
from mjflap.vehicle.stability import (
    COORDINATES,
    DRIVE_INPUTS,
    StabilityRecord,
    compare_damping,
    perturbed_state,
    stability,
)
from mjflap.vehicle.trim import TrimRecord, periodicity_error, trim
from tests.test_schemas import validate

_ORBITS = {}


def _orbit(name):
    if name not in _ORBITS:
        rig = FreeFlightRig(Vehicle(name))
        _ORBITS[name] = (rig, trim(rig=rig))
    return _ORBITS[name]


@pytest.mark.parametrize("name", PRESETS)
def test_the_hover_orbit_is_periodic_and_lifts_the_weight(name):
    rig, o = _orbit(name)
    r = o.record
    assert r.converged and r.residual <= 1e-8 and r.cpu_s < 60.0
    assert abs(r.vertical_force_over_weight - 1.0) < 1e-3
    assert np.abs(r.mean_force[:2]).max() < 1e-3 * r.weight
    assert r.drift < 1e-8 * rig.vehicle.strips.length
    assert 0.0 < r.amplitude_deg <= 90.0
    # flown again from its start, the beat ends where it began (the whole state, lateral parts included)
    s0 = (o.qpos, o.qvel, o.joint_acc)
    rig.set_state(*s0)
    rig.fly(rig.vehicle.beat_commands(rig.model, o.drive))
    e = periodicity_error(s0, rig.flight_state()) / o.scales
    assert np.abs(e).max() <= 1e-8
    # ... and flown on without a stop, the next beats stay on it (their start is the state the first left)
    rig.fly(np.tile(rig.vehicle.beat_commands(rig.model, o.drive), (3, 1)))
    e = periodicity_error(s0, rig.flight_state()) / o.scales
    assert np.abs(e).max() <= 1e-5
    # a record that round-trips through its JSON and validates against its published schema
    validate("trim", json.loads(records.dumps(r)))
    back = records.from_json(TrimRecord, json.loads(records.dumps(r)))
    assert back.amplitude_deg == r.amplitude_deg and back.qpos == r.qpos


def test_trim_is_deterministic():
    rig, o = _orbit("hummingbird")
    again = trim(rig=FreeFlightRig(Vehicle("hummingbird")))
    for f in ("amplitude_deg", "offset_deg", "pitch_deg", "qpos", "qvel", "residual", "beat_maps", "mean_force"):
        assert getattr(again.record, f) == getattr(o.record, f), f


def test_a_vehicle_with_no_air_has_no_orbit():
    with pytest.raises(InputError, match="air = none"):
        trim(rig=FreeFlightRig(Vehicle("hummingbird"), None))


@pytest.mark.parametrize("name", PRESETS)
def test_the_orbit_stability_respects_the_symmetries_of_still_air(name):
    rig, o = _orbit(name)
    s = stability(o, rig)
    Phi, D = s.monodromy, s.derivatives
    # moving the vehicle anywhere changes nothing but its place: those columns are the identity
    scaled = Phi * o.scales[None, :] / o.scales[:, None]          # in units of each coordinate's scale
    np.testing.assert_allclose(scaled[:, :3], np.eye(len(COORDINATES))[:, :3], atol=1e-6)
    assert np.sum(np.abs(s.multipliers - 1.0) < 1e-5) >= 4        # x, y, z and the turn about the vertical
    # the damping derivatives oppose the motion (flapping counter-force and counter-torque)
    for i in range(6):
        assert D[i, i] < 0.0, (i, D[i, i])
    # mirror symmetry: the longitudinal forces (X, Z, M) do not feel v, p, r, nor the lateral ones u, w, q
    scale = np.abs(D).max()
    for row, cols in (((0, 2, 4), (1, 3, 5)), ((1, 3, 5), (0, 2, 4))):
        assert np.abs(D[np.ix_(row, cols)]).max() < 1e-6 * scale
    # and a mirror-symmetric input (amplitude, offset) moves only the longitudinal coordinates, a differential one
    # (amplitude, rotation phase) only the lateral ones (y, roll, yaw, vy, p, r; the wings' joints either way)
    assert s.record.drive_inputs == list(DRIVE_INPUTS)
    B = s.drive / o.scales[:, None]
    longitudinal = [COORDINATES.index(c) for c in ("x", "z", "pitch", "vx", "vz", "q")]
    lateral = [COORDINATES.index(c) for c in ("y", "roll", "yaw", "vy", "p", "r")]
    for cols, rows in (((0, 1), lateral), ((2, 3), longitudinal)):
        for j in cols:
            assert np.abs(B[rows, j]).max() < 1e-6 * np.abs(B[:, j]).max(), (DRIVE_INPUTS[j], B[rows, j])
    validate("stability", json.loads(records.dumps(s.record)))
    back = records.from_json(StabilityRecord, json.loads(records.dumps(s.record)))
    assert back.unstable == s.record.unstable and len(back.multipliers) == len(COORDINATES)


@pytest.mark.parametrize("rig_kwargs", [dict(split_added_inertia=True),
                                        pytest.param(dict(coupling="iterated"), marks=pytest.mark.slow)],
                         ids=["split", "iterated"])
def test_stability_json_records_the_coupling_of_the_rig_that_flew_it(rig_kwargs):
    """The beat maps of the plain orbit flown on a split or an iterated rig (the vehicle's own orbit: the
    coupling may differ, ``check_trimmed_on``): stability.json says which rig flew them, as trim.json does,
    and validates; the plain rig's says explicit and 0."""
    rig, o = _orbit("hummingbird")
    other = FreeFlightRig(rig.vehicle, **rig_kwargs)
    r = stability(o, other).record
    assert (r.coupling, r.added_inertia_split) == (other.coupling, other.split)
    assert r.coupling == rig_kwargs.get("coupling", "explicit")
    assert (r.added_inertia_split > 0) == ("split_added_inertia" in rig_kwargs)
    doc = json.loads(records.dumps(r))
    validate("stability", doc)
    assert doc["coupling"] == other.coupling and doc["added_inertia_split"] == other.split
    plain = stability(o, rig).record
    assert (plain.coupling, plain.added_inertia_split) == ("explicit", 0.0)


def test_the_monodromy_matrix_predicts_a_perturbed_beat():
    """A small random perturbation d flown for one beat ends at Phi d, to second order in d."""
    rig, o = _orbit("paper-scale")
    s = stability(o, rig)
    rng = np.random.default_rng(3)
    d = rng.normal(size=len(COORDINATES)) * o.scales * 1e-5
    s0 = (o.qpos, o.qvel, o.joint_acc)
    rig.set_state(*perturbed_state(s0, d))
    rig.fly(rig.vehicle.beat_commands(rig.model, o.drive))
    got = periodicity_error(s0, rig.flight_state())
    predicted = s.monodromy @ d
    err = np.abs(got - predicted) / o.scales
    assert err.max() < 1e-3 * (np.abs(d) / o.scales).max()
    assert math.isfinite(s.record.cpu_s)


def test_mjflap_trim_writes_its_folder_and_prints_trim_json(tmp_path, capsys):
    from mjflap.cli import main
    out = tmp_path / "trim"
    assert main(["trim", "--vehicle", "hummingbird", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "residual" in printed and "Floquet" in printed
    doc = json.loads((out / "trim.json").read_text())
    validate("trim", doc)
    validate("stability", json.loads((out / "stability.json").read_text()))
    assert (out / "stability.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rows = (out / "orbit.csv").read_text().splitlines()
    assert rows[0].startswith("t,x,y,z,qw") and len(rows) == 1 + doc["steps_per_beat"]
    assert doc["residual"] <= 1e-8 and doc["vehicle"] == "hummingbird" and doc["air"] == "whitney-wood"
    assert main(["trim", "--air", "sane-dickinson", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["air"] == "sane-dickinson" and doc["vehicle"] == "paper-scale" and doc["residual"] <= 1e-8


def test_a_vehicle_its_air_cannot_lift_is_reported_in_one_line(capsys):
    """The paper's normal-force coefficients lift the 12.45 g hummingbird only past Theta_f = 90 deg."""
    from mjflap.cli import main
    assert main(["trim", "--vehicle", "hummingbird", "--air", "paper"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "found no hover orbit of hummingbird in paper" in err[0]
    assert "reached its 90 deg bound" in err[0]


@pytest.mark.parametrize("argv, says", [
    (["--vehicle", "bat"], "vehicle = 'bat' must be one of paper-scale, hummingbird"),
    (["--air", "vortex-lattice:M=0"], "vortex-lattice option M = '0' is outside the allowed range [1, 50]"),
    (["--strips", "0"], "strips = 0 is outside the allowed range [1, 10000]"),
])
def test_mjflap_trim_refuses_bad_input_in_one_line(capsys, argv, says):
    from mjflap.cli import main
    assert main(["trim", *argv]) == 2
    captured = capsys.readouterr()
    err = captured.err.strip().splitlines()
    assert len(err) == 1 and says in err[0] and "Traceback" not in captured.err


@pytest.mark.parametrize("kw, says", [
    (dict(tolerance=math.nan), "tolerance = nan must be a finite number"),
    (dict(tolerance=-1.0), "tolerance = -1.0 is outside the allowed range (0, 1]"),
    (dict(tolerance="1e-8"), "tolerance = '1e-8' is not a number"),
    (dict(rig="paper-scale"), "rig = 'paper-scale' must be a FreeFlightRig or None"),
])
def test_trim_refuses_a_bad_tolerance_or_rig_before_any_beat_map(kw, says, monkeypatch):
    """A NaN or negative tolerance was found out only after the whole trim (a SimulationError), a string or a rig
    of the wrong type as a TypeError or AttributeError; now InputError before a beat is flown."""
    from mjflap.vehicle import trim as trim_module

    def no_shooting(rig):
        raise AssertionError("a beat map was flown")
    monkeypatch.setattr(trim_module, "_Shooting", no_shooting)
    with pytest.raises(InputError) as e:
        trim(**kw)
    assert says in str(e.value) and "\n" not in str(e.value)


@numba.njit(cache=False)
def _blind_kernel(state, r, c, dr, rho, coeffs, out):
    """Whitney & Wood's kernel with the body's motion hidden from it (a negative control)."""
    s = state.copy()
    s[7:] = 0.0
    whitney_wood_kernel(s, r, c, dr, rho, coeffs, out)


class _BodyBlindAir(WhitneyWoodModel):
    name = "whitney-wood-blind"

    @staticmethod
    def kernel():
        return _blind_kernel


@pytest.mark.parametrize("name", PRESETS)
def test_the_damping_derivatives_agree_with_cheng_and_dengs_within_the_stated_tolerance(name):
    """mjflap's finite differences per unit beat-averaged motion against the analytic flapping counter-force
    and counter-torque (mjflap.vehicle.damping, no flight) on the orbit's kinematics, within
    damping.TOLERANCES (docs/background/free-flight.md gives the reasons)."""
    rig, o = _orbit(name)
    s = stability(o, rig)
    got = {c.derivative: c for c in s.record.damping}
    assert set(got) == set(damping.DERIVATIVES)
    for d, tol in damping.TOLERANCES.items():
        assert got[d].agrees and abs(got[d].ratio - 1.0) <= tol, (d, got[d].ratio)
    assert np.allclose(s.analytic, damping.orbit_damping(o, rig))


def test_the_damping_comparison_fails_for_an_air_blind_to_the_body():
    """The same beats in an air that does not see the body move: no translational damping is left, so the
    comparison that the test above passes fails here."""
    rig, o = _orbit("hummingbird")
    blind = FreeFlightRig(rig.vehicle, _BodyBlindAir())
    s = stability(o, blind)
    assert s.analytic is None and s.record.damping == []        # an air damping.py has no coefficients of
    ratios = {c.derivative: c for c in compare_damping(s.aero_derivatives, s.derivatives,
                                                       damping.orbit_damping(o, rig))}
    for d in ("X_u", "Y_v", "Z_w"):
        assert not ratios[d].agrees and abs(ratios[d].ratio) < 0.2, (d, ratios[d].ratio)


@pytest.mark.parametrize("argv", [["--air", "nonsense"], ["--actuation", "thorax", "--split-added-inertia"],
                                  ["--air", "whitney-wood"]])
def test_mjflap_trim_checks_its_air_and_split_before_it_takes_its_out(argv, tmp_path, monkeypatch, capsys):
    """The rig (its air, its split) is built before ``--out`` is made (it was built inside the hold: the
    folder made, stamped, then removed again)."""
    from mjflap.cli import commands, main

    def no_hold(out, marker):
        raise AssertionError("--out was taken before the checks")
    monkeypatch.setattr(commands, "held", no_hold)
    assert main(["trim", *argv, "--out", str(tmp_path / "out")]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1 and not (tmp_path / "out").exists()


def _tagged_paper(tag=0):
    """The paper air under another name, with one option that changes nothing: a spec with options."""
    from mjflap.aero import PaperModel
    return PaperModel()


def test_the_trim_record_names_its_air_with_the_options_given():
    """The records name the air by its spec as given (``rig.air_label``): `vortex-lattice:wake_chords=20`
    was recorded as `vortex-lattice`, so a hover.json could not say which lattice it flew in."""
    from mjflap.aero import register_model
    from mjflap.aero.registry import _REGISTERED, ModelOption
    register_model("paper-tagged", _tagged_paper, options=[ModelOption("tag", int, 0, 0, 10)], replace=True)
    try:
        rig = FreeFlightRig(Vehicle("paper-scale"), "paper-tagged:tag=3")
        assert rig.air_label == "paper-tagged:tag=3"
        assert trim(rig=rig).record.air == "paper-tagged:tag=3"
    finally:
        _REGISTERED.pop("paper-tagged", None)
    assert FreeFlightRig(Vehicle("paper-scale")).air_label == "paper"
