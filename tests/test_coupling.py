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
    assert code == 2 and "air = 'whitney-wood' on the paper-scale vehicle" in line and "stable below 1" in line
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
