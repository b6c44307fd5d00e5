"""``vehicle.hover.hover``'s refusals of bad input: what the command line refuses, the Python API refuses with
InputError (one line, the value and its range) before any trim, whatever the type it is given; what it accepts
(numpy integers included) passes. The flights themselves: tests/test_control.py."""
import numpy as np
import pytest

from mjflap.errors import InputError
from mjflap.vehicle import hover as H


class _Checked(Exception):
    """Raised where the trim would begin: every check has passed."""


@pytest.fixture
def no_trim(monkeypatch):
    def stop(*args, **kwargs):
        raise _Checked()
    monkeypatch.setattr(H, "FreeFlightRig", stop)
    monkeypatch.setattr(H, "trim", stop)


@pytest.mark.parametrize("kw, says", [
    (dict(seconds="1"), "seconds = '1' is not a number"),
    (dict(seconds=None), "seconds = None is not a number"),
    (dict(seconds=True), "seconds = True is not a number"),
    (dict(offset_mm="3"), "offset_mm = '3' is not a number"),
    (dict(tilt_deg=[3.0]), "tilt_deg = [3.0] is not a number"),
    (dict(latency_ms="5"), "latency_ms = '5' is not a number"),
    (dict(latency_ms=float("inf")), "latency_ms = inf must be a finite number"),
    (dict(seed=True), "seed = True is outside the allowed range [0, 9223372036854775807] (an integer)"),
    (dict(seed=1.0), "seed = 1.0 is outside the allowed range"),
    (dict(controller=["lqr"]), "controller = ['lqr'] must be one of lqr, lqr-limited, pid, none"),
    (dict(split_added_inertia="no"), "split_added_inertia = 'no' must be True or False"),
    (dict(vehicle=["paper-scale"]), "vehicle = ['paper-scale'] must be one of paper-scale, hummingbird"),
    (dict(actuation="thorax", thorax=3), "thorax = 3 must be a thorax design file's path, a ThoraxParams or None"),
])
def test_hover_refuses_a_value_of_the_wrong_type_with_input_error_before_any_trim(no_trim, kw, says):
    """Each was a TypeError, a bool taken for a number, or (split_added_inertia="no") a split rig."""
    with pytest.raises(InputError) as e:
        H.hover(**kw)
    assert says in str(e.value) and "\n" not in str(e.value)


def test_hover_takes_numpy_numbers_as_the_cli_takes_numbers(no_trim):
    """A numpy seed (refused before) and numpy floats pass the checks."""
    with pytest.raises(_Checked):
        H.hover(seconds=np.float64(0.5), offset_mm=np.float32(1.0), latency_ms=np.float64(5.0), seed=np.int64(3),
                sensors="noisy")


@pytest.mark.parametrize("argv", [["--seconds", "0"], ["--controller", "mpc"], ["--air", "nonsense"],
                                  ["--actuation", "thorax", "--controller", "pid"],
                                  ["--actuation", "thorax", "--split-added-inertia"], ["--air", "whitney-wood"]])
def test_mjflap_hover_checks_everything_before_it_takes_its_out(argv, tmp_path, monkeypatch, capsys):
    """Every refusal comes before ``--out`` is made (the folder was made, stamped and removed again when
    ``hover`` refused a range, a controller or an air inside the hold): ``check_hover`` runs first."""
    from mjflap.cli import commands, main

    def no_hold(out, marker):
        raise AssertionError("--out was taken before the checks")
    monkeypatch.setattr(commands, "held", no_hold)
    assert main(["hover", *argv, "--out", str(tmp_path / "out")]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1 and not (tmp_path / "out").exists()


@pytest.mark.parametrize("air, controller, actuation, expected", [
    ("vortex-lattice", "lqr", "servo", "wake"), ("vortex-lattice-attached", "lqr", "servo", "wake"),
    ("vortex-lattice", "lqr", "thorax", "wake"), ("vortex-lattice", "lqr-limited", "servo", "orbit"),
    ("vortex-lattice", "pid", "servo", "orbit"), ("vortex-lattice", "none", "servo", "orbit"),
    ("", "lqr", "servo", "orbit"), ("paper", "lqr", "servo", "orbit")])
def test_the_default_set_point_is_the_wake_s_for_the_lqr_in_a_stateful_air_only(air, controller, actuation,
                                                                                 expected):
    """``set_point=None`` resolves to "wake" for the LQR in an air that keeps a wake, else "orbit"; the rig
    is built, nothing flown."""
    rig, chosen = H._checked("paper-scale", air, seconds=1.0, offset_mm=3.0, tilt_deg=3.0, controller=controller,
                             sensors="ideal", latency_ms=5.0, seed=0, actuation=actuation, thorax=None,
                             split_added_inertia=False, coupling="explicit", set_point=None)
    assert chosen == expected


def test_an_air_whose_added_mass_the_loop_cannot_carry_is_refused_by_check_hover_naming_the_remedy():
    with pytest.raises(InputError) as e:
        H.check_hover("paper-scale", "whitney-wood")
    assert "(coupling = 'iterated')" in str(e.value) and "--" not in str(e.value) and "\n" not in str(e.value)


@pytest.mark.parametrize("kw, argv, api_says, cli_says", [
    (dict(set_point="beat"), ["--set-point", "beat"], "set_point = 'beat' must be one of orbit, wake",
     "--set-point = 'beat' must be one of orbit, wake"),
    (dict(set_point="wake"), ["--set-point", "wake"], "fly set_point = 'orbit'", "fly --set-point orbit"),
    (dict(coupling="implicit"), ["--coupling", "implicit"], "coupling = 'implicit' must be one of explicit, iterated",
     "--coupling = 'implicit' must be one of explicit, iterated"),
    (dict(coupling="iterated", split_added_inertia=True), ["--coupling", "iterated", "--split-added-inertia"],
     "coupling = 'iterated' takes the air's added mass in full at every step; the added inertia split "
     "(split_added_inertia)", "--coupling = 'iterated' takes the air's added mass in full at every step; the added "
                              "inertia split (--split-added-inertia)"),
    (dict(actuation="thorax", split_added_inertia=True), ["--actuation", "thorax", "--split-added-inertia"],
     "split_added_inertia is for the servo vehicle", "--split-added-inertia is for the servo vehicle"),
    (dict(offset_mm=60.0), ["--offset", "60"], "offset_mm = 60.0 mm is outside the allowed range [0, 50] mm",
     "--offset = 60.0 mm is outside the allowed range [0, 50] mm"),
    (dict(air="whitney-wood"), ["--air", "whitney-wood"], "iterated coupling (coupling = 'iterated')",
     "iterated coupling (--coupling iterated)"),
    (dict(set_point="wake", controller="pid"), ["--set-point", "wake", "--controller", "pid"],
     "(give controller = 'lqr', or set_point = 'orbit')", "(give --controller lqr, or --set-point orbit)"),
], ids=["set-point", "wake-set-point", "coupling", "coupling-and-split", "split", "offset", "added-mass",
        "wake-with-pid"])
def test_a_refusal_names_the_api_argument_in_python_and_the_flag_on_the_command_line(kw, argv, api_says, cli_says,
                                                                                     capsys):
    """``check_hover`` (which ``hover`` and ``mjflap hover`` both make) names the argument the Python API takes
    (``set_point``); the command line's one line names the flag the user typed (``--set-point``) instead, and
    only that line: exit 2, no traceback. Was: the command line named ``set_point`` and ``split_added_inertia``,
    and the Python API ``--coupling iterated``."""
    from fault_helpers import _cli, _one_line

    from mjflap.cli.arguments import FREE_FLIGHT_FLAGS
    kw = {"air": "", **kw}
    with pytest.raises(InputError) as e:
        H.check_hover("paper-scale", **kw)
    api = str(e.value)
    assert api_says in api and "--" not in api and "\n" not in api
    code, _, err = _cli(capsys, "hover", *argv)
    line = _one_line(err)
    assert code == 2 and cli_says in line
    bare = line
    for flag in FREE_FLIGHT_FLAGS.values():
        bare = bare.replace(flag, "")
    assert not any(name in bare for name in ("set_point", "split_added_inertia", "offset_mm", "coupling ="))
