"""The free-flight loop's one-step-late added mass (mjflap.vehicle.coupling): the measure refuses the vehicle
and air whose flight diverges within a beat, and passes the same air on a wing of more inertia, which flies;
the refusal is one line, exit 2, before anything is written."""
import numpy as np
import pytest
from fault_helpers import _cli, _one_line

from mjflap.errors import InputError, SimulationError
from mjflap.vehicle.coupling import GAIN_LIMIT, check_added_mass_coupling, lagged_acceleration_gain
from mjflap.vehicle.model import Vehicle
from mjflap.vehicle.rig import FreeFlightRig


def _heavier_wings(v: Vehicle) -> Vehicle:
    """The paper-scale vehicle with each hinge's inertia half as large again (MuJoCo's armature)."""
    m = v.spec.compile()
    for side in ("left", "right"):
        for joint in ("flap", "rotation"):
            j = m.joint(f"{side}_{joint}")
            v.spec.joint(f"{side}_{joint}").armature = 0.5 * float(m.dof_M0[j.dofadr[0]])
    return v


def _flies_a_beat(rig: FreeFlightRig) -> bool:
    v = rig.vehicle
    rig.set_state(rig.model.key("rest").qpos, np.zeros(rig.model.nv))
    try:
        rig.fly(v.beat_commands(rig.model, v.nominal_drive()))
    except SimulationError:
        return False
    return True


@pytest.mark.slow
def test_the_measure_refuses_the_air_whose_flight_diverges_and_passes_it_on_heavier_wings():
    refused = FreeFlightRig(Vehicle("paper-scale"), "whitney-wood")
    radius, _ = lagged_acceleration_gain(refused)
    assert radius >= GAIN_LIMIT and not _flies_a_beat(refused)
    with pytest.raises(InputError, match="added mass, applied one physics step late"):
        check_added_mass_coupling(refused)
    heavier = FreeFlightRig(_heavier_wings(Vehicle("paper-scale")), "whitney-wood")
    radius, _ = lagged_acceleration_gain(heavier)
    assert radius < 0.9 * GAIN_LIMIT and _flies_a_beat(heavier)
    for vehicle, air in (("paper-scale", "paper"), ("paper-scale", "sane-dickinson"), ("hummingbird", "whitney-wood")):
        check_added_mass_coupling(FreeFlightRig(Vehicle(vehicle), air))         # passes


@pytest.mark.parametrize("command", ["trim", "hover"])
def test_mjflap_refuses_the_paper_scale_vehicle_in_whitney_wood_air_in_one_line(command, capsys, tmp_path):
    out = tmp_path / "out"
    code, _, err = _cli(capsys, command, "--air", "whitney-wood", "--out", out)
    line = _one_line(err)
    assert code == 2 and "--air = 'whitney-wood' on the paper-scale vehicle" in line and "stable below 1" in line
    assert not out.exists()


def test_a_split_rig_trims_in_an_air_whose_plain_coupling_is_refused(capsys):
    """The split rig's trim starts from the plain coupling's orbit, but an air the plain loop cannot carry has
    none: the split rig, which passes the check on its own, trims from its own first guess instead of being
    refused for the plain rig's coupling."""
    from mjflap.vehicle.trim import trim
    split = FreeFlightRig(Vehicle("paper-scale"), "whitney-wood", split_added_inertia=True)
    assert lagged_acceleration_gain(split)[0] < GAIN_LIMIT
    orbit = trim(rig=split)
    assert orbit.record.residual <= 1e-8 and orbit.record.added_inertia_split == split.split > 0
    code, out, err = _cli(capsys, "trim", "--air", "whitney-wood", "--split-added-inertia")
    assert code == 0 and "residual" in out and err == ""


def test_the_split_is_refused_for_a_thorax_vehicle_in_one_line():
    with pytest.raises(InputError, match="split_added_inertia is for the servo vehicle") as e:
        FreeFlightRig(Vehicle("paper-scale", actuation="thorax"), split_added_inertia=True)
    assert "\n" not in str(e.value)


# --- the iterated coupling (FreeFlightRig(coupling="iterated")) ---

def _beat_from_rest(air: str, coupling: str, beats: int = 1):
    rig = FreeFlightRig(Vehicle("paper-scale"), air, coupling=coupling)
    v = rig.vehicle
    rig.set_state(rig.model.key("rest").qpos, np.zeros(rig.model.nv))
    cmd = v.beat_commands(rig.model, v.nominal_drive())
    return rig, [rig.fly(cmd, every=1) for _ in range(beats)]


def test_the_iterated_coupling_flies_the_air_the_explicit_one_cannot():
    """Whitney & Wood's air on the paper-scale wing: its added inertia about the rotation hinge exceeds the
    hinge's own, so the one-step-late loop diverges within a beat (the measure refuses it, test above); the
    iterated coupling takes the added mass in the step it accelerates and flies two beats, every step to
    its tolerance, in a few evaluations a step, without the step-rate ringing (the rotation hinge's
    acceleration's second difference stays below its own RMS: a step-rate alternation of amplitude A gives
    a second difference of 4 A)."""
    from mjflap.vehicle.rig import ITERATION_RTOL, MAX_ITERATIONS
    assert not _flies_a_beat(FreeFlightRig(Vehicle("paper-scale"), "whitney-wood"))
    rig, recs = _beat_from_rest("whitney-wood", "iterated", beats=2)
    check_added_mass_coupling(rig)                  # the iterated rig is not refused
    counts = rig.coupling_counts()
    assert counts.steps == 2 * rig.vehicle.steps_per_beat and counts.unconverged == 0
    assert counts.worst_residual <= ITERATION_RTOL and 1.0 < counts.mean < 8.0 and counts.most <= MAX_ITERATIONS
    _, jv = rig.joint_indices()
    a = np.diff(np.concatenate([r.qvel[:, jv[1]] for r in recs])) / rig.timestep
    a = a[rig.vehicle.steps_per_beat:]              # the second beat: the start from rest is behind
    assert np.sqrt(np.mean(np.diff(a, 2) ** 2)) < np.sqrt(np.mean(a ** 2))


def test_the_iterated_and_explicit_couplings_agree_where_both_are_stable():
    """Paul's quasi-steady air (paper), whose lagged added mass the explicit loop carries: the two couplings
    are two first-order discretisations of one flight (the iterated one evaluates the air at the step's end),
    so they differ by O(dt) per step. Over the second beat from rest, the wing joints' angles agree to 1 % of
    their range and the beat's mean force to 3 % of the weight (docs/background/free-flight.md gives the
    figures). Not an independent check of either: both fly the same air and vehicle."""
    out = {}
    for coupling in ("explicit", "iterated"):
        rig, recs = _beat_from_rest("paper", coupling, beats=2)
        out[coupling] = recs[1]
    a, b = out["explicit"], out["iterated"]
    span = np.ptp(a.qpos[:, 7:], axis=0)
    assert np.all(np.abs(a.qpos[:, 7:] - b.qpos[:, 7:]).max(axis=0) <= 0.01 * span)
    assert np.abs(a.mean_force - b.mean_force).max() <= 0.03 * rig.weight
    assert out["explicit"].qpos.shape == out["iterated"].qpos.shape


def test_the_iterated_coupling_is_deterministic_and_starts_from_the_same_state():
    _, (x,) = _beat_from_rest("paper", "iterated")
    _, (y,) = _beat_from_rest("paper", "iterated")
    for field in ("qpos", "qvel", "aero", "force"):
        np.testing.assert_array_equal(getattr(x, field), getattr(y, field))


@pytest.mark.parametrize("loop", ["compiled", "python"])
def test_an_iterated_rig_refuses_a_loop_of_the_explicit_coupling(loop):
    """``fly(loop=...)`` picks one of the explicit coupling's two loops; the iterated rig flew its own whichever
    was given, so a caller asking for the plain reference got another loop without a word. Now InputError naming
    the value, before a step is flown; the default (None) flies the rig's own loop on either coupling."""
    rig = FreeFlightRig(Vehicle("paper-scale"), "paper", coupling="iterated")
    rig.set_state(rig.model.key("rest").qpos, np.zeros(rig.model.nv))
    cmd = rig.vehicle.beat_commands(rig.model, rig.vehicle.nominal_drive())[:3]
    with pytest.raises(InputError, match=f"loop = '{loop}' is a loop of the explicit coupling") as e:
        rig.fly(cmd, loop=loop)
    assert "\n" not in str(e.value) and rig.coupling_counts().steps == 0
    assert rig.fly(cmd).qpos.shape[0] == 3 and rig.coupling_counts().steps == 3
    explicit = FreeFlightRig(Vehicle("paper-scale"), "paper")
    explicit.set_state(explicit.model.key("rest").qpos, np.zeros(explicit.model.nv))
    assert explicit.fly(cmd, loop=loop).qpos.shape[0] == 3
    with pytest.raises(InputError, match="loop = 'native' must be None, 'compiled' or 'python'"):
        explicit.fly(cmd, loop="native")


@pytest.mark.slow
def test_the_iterated_coupling_takes_the_lattices_ringing_away():
    """The vortex lattice, 150 steps from rest into a 60 deg beat (as test_vehicle's split test): the
    explicit coupling's rotation hinge rings at the step rate (its acceleration's second difference larger
    than the acceleration); on the iterated one that measure falls by more than half, as with the split
    (what is left is the beat's own start from rest and the lattice's own step-to-step roughness, its wake
    steps being events; docs/background/free-flight.md gives the figures)."""
    from mjflap.vehicle.model import WingDrive
    ringing = {}
    for coupling in ("explicit", "iterated"):
        rig = FreeFlightRig(Vehicle("paper-scale"), "vortex-lattice", coupling=coupling)
        _, jv = rig.joint_indices()
        rig.set_state(rig.model.key("rest").qpos, np.zeros(rig.model.nv))
        rec = rig.fly(rig.vehicle.beat_commands(rig.model, WingDrive(60.0))[:150])
        a = np.diff(rec.qvel[:, jv[1]]) / rig.timestep
        ringing[coupling] = np.sqrt(np.mean(np.diff(a, 2) ** 2)) / np.sqrt(np.mean(a ** 2))
    counts = rig.coupling_counts()
    assert counts.steps == 150 and counts.evaluations > 150
    assert ringing["explicit"] > 1.0 and ringing["iterated"] < 0.5 * ringing["explicit"]


@pytest.mark.parametrize("kwargs, match", [
    (dict(coupling="implicit"), "coupling = 'implicit' must be one of explicit, iterated"),
    (dict(coupling="iterated", split_added_inertia=True), "not both"),
])
def test_a_bad_coupling_is_refused_in_one_line(kwargs, match):
    with pytest.raises(InputError, match=match) as e:
        FreeFlightRig(Vehicle("paper-scale"), **kwargs)
    assert "\n" not in str(e.value)


@pytest.mark.parametrize("flags, match", [
    (["--coupling", "implicit"], "--coupling = 'implicit' must be one of"),
    (["--set-point", "beat"], "--set-point = 'beat' must be one of orbit, wake"),
    (["--set-point", "wake"], "keeps no wake"),
    (["--set-point", "wake", "--air", "vortex-lattice", "--controller", "pid"],
     "--controller = 'pid' flies about the orbit"),
])
def test_mjflap_hover_refuses_a_bad_coupling_or_set_point_in_one_line(flags, match, capsys, tmp_path):
    out = tmp_path / "out"
    code, _, err = _cli(capsys, "hover", *flags, "--out", out)
    assert code == 2 and match in _one_line(err)
    assert not out.exists()


@pytest.mark.slow
def test_a_hover_on_the_iterated_coupling_records_its_sub_iterations():
    """hover(coupling="iterated") trims, designs and flies on the iterated rig and says so in hover.json: the
    coupling, more than one air evaluation a step, none above the tolerance; and it holds the kicked vehicle as
    the explicit hover does (the same controller design on a slightly different orbit: within 1 mm RMS)."""
    from mjflap.vehicle.hover import hover
    runs = {c: hover("paper-scale", "paper", seconds=0.2, coupling=c).record for c in ("explicit", "iterated")}
    it, ex = runs["iterated"], runs["explicit"]
    assert ex.coupling == "explicit" and ex.sub_iterations_mean == 1.0 and ex.sub_iterations_max == 1
    assert it.coupling == "iterated" and it.sub_iterations_mean > 1.0 and it.unconverged_steps == 0
    assert it.set_point == ex.set_point == "orbit"
    assert abs(it.position_rms - ex.position_rms) <= 1e-3
