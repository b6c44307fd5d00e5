"""``vehicle.stability``'s refusal of a rig the orbit was not trimmed on (the analysis itself: tests/test_trim.py,
tests/test_control.py)."""
from types import SimpleNamespace

import pytest

from mjflap.errors import InputError
from mjflap.thorax.params import load_thorax_params
from mjflap.vehicle.model import THORAX_DESIGN, Vehicle
from mjflap.vehicle.rig import FreeFlightRig
from mjflap.vehicle.stability import check_trimmed_on, stability


def _orbit_of(rig):
    """What ``check_trimmed_on`` reads of a trim made on ``rig`` (its record's fields and ``Trim.thorax``), as
    ``trim.trim`` fills them."""
    v = rig.vehicle
    return SimpleNamespace(record=SimpleNamespace(vehicle=v.preset.name, air=rig.air.name, actuation=v.actuation,
                                                  added_inertia_split=rig.split, **v.kinematics_record()),
                           thorax=v.thorax)


@pytest.mark.parametrize("other, says", [
    (lambda: FreeFlightRig(Vehicle("hummingbird")), "(vehicle not the same"),
    (lambda: FreeFlightRig(Vehicle("paper-scale", actuation="thorax")), "(actuation, kinematics, thorax design"),
])
def test_stability_refuses_a_rig_of_another_vehicle(other, says):
    """``stability(paper-scale orbit, hummingbird rig)`` returned multipliers of neither; now InputError before a
    beat is flown. The rig the orbit was trimmed on (or one built the same), or the same vehicle in another air
    (a diagnostic: tests/test_trim.py flies the beats in an air blind to the body), passes."""
    orbit = _orbit_of(FreeFlightRig(Vehicle("paper-scale")))
    check_trimmed_on(orbit, FreeFlightRig(Vehicle("paper-scale")))
    check_trimmed_on(orbit, FreeFlightRig(Vehicle("paper-scale"), "whitney-wood"))
    with pytest.raises(InputError, match="the orbit was trimmed on another vehicle than this rig's") as e:
        stability(orbit, other())
    assert says in str(e.value) and "\n" not in str(e.value)


def test_a_thorax_orbit_is_checked_against_its_design_by_value():
    a = load_thorax_params(THORAX_DESIGN)
    orbit = _orbit_of(FreeFlightRig(Vehicle("paper-scale", actuation="thorax", thorax=a)))
    check_trimmed_on(orbit, FreeFlightRig(Vehicle("paper-scale", actuation="thorax")))      # the same values, a file
    with pytest.raises(InputError, match=r"\(thorax design not the same"):
        check_trimmed_on(orbit, FreeFlightRig(Vehicle("paper-scale", actuation="thorax", thorax=a.with_(kr1=2e-4))))
