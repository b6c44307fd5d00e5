"""mjflap.lab.encoder_log: a log's rates are held to its angles."""
import math

import numpy as np
import pytest

from mjflap.cli import main


def _log(path, rate_f=None, rate_r=None, beats=4, n=400):
    """theta_f = 1 rad cos(w t), theta_r = 0.5 rad sin(w t); optional logged rates f(t, w)."""
    t = np.arange(beats * n) * 1e-3
    w = 2 * np.pi / (n * 1e-3)
    cols, names = [t, np.cos(w * t), 0.5 * np.sin(w * t)], ["t", "theta_f", "theta_r"]
    for name, rate in (("dtheta_f", rate_f), ("dtheta_r", rate_r)):
        if rate is not None:
            cols.append(rate(t, w))
            names.append(name)
    path.write_text(",".join(names) + "\n" + "\n".join(",".join(repr(float(v)) for v in row)
                                                       for row in np.column_stack(cols)) + "\n")
    return str(path)


def _true_f(t, w):
    return -w * np.sin(w * t)


def _true_r(t, w):
    return 0.5 * w * np.cos(w * t)


@pytest.mark.parametrize("rate_f, rate_r, said", [
    (lambda t, w: np.degrees(_true_f(t, w)), _true_r, "dtheta_f differs"),
    (_true_f, lambda t, w: np.degrees(_true_r(t, w)), "looks like deg/s"),
    (_true_f, lambda t, w: 0 * t, "about zero"),
    (_true_f, lambda t, w: -_true_r(t, w), "opposite sign"),
])
def test_logged_rates_that_are_not_the_angles_rates_are_refused(tmp_path, capsys, rate_f, rate_r, said):
    """Rates in deg/s, all zero or negated gave C_L 3402, 0 and -1.036 (truth 1.036) with exit 0."""
    assert main(["evaluate", _log(tmp_path / "log.csv", rate_f, rate_r), "--json"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and said in err[0] and "rad/s" in err[0], err


def test_logged_rates_of_the_same_motion_give_the_angles_numbers(tmp_path, capsys):
    import json
    assert main(["evaluate", _log(tmp_path / "a.csv"), "--json"]) == 0
    without = json.loads(capsys.readouterr().out)
    assert main(["evaluate", _log(tmp_path / "b.csv", _true_f, _true_r), "--json"]) == 0
    with_rates = json.loads(capsys.readouterr().out)
    assert with_rates["model"]["CL"] == pytest.approx(without["model"]["CL"], rel=1e-6) and without["model"]["CL"] > 0
    assert math.isfinite(with_rates["model"]["P_total"])


@pytest.mark.slow
def test_evaluate_answers_a_signal_within_a_second_on_a_long_log(tmp_path):
    """The analysis model's batch over a long log (a stateful air) runs in pieces of ~0.2 s: SIGTERM took
    37 s to be answered on a 200k-row log."""
    import signal
    import subprocess
    import sys
    import time
    path = _log(tmp_path / "long.csv", beats=4, n=20000)
    proc = subprocess.Popen([sys.executable, "-m", "mjflap", "evaluate", path, "--model", "vortex-lattice", "--json"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    from sweep_helpers import wait_for_handler
    wait_for_handler(proc.pid, signal.SIGTERM)        # the command runs
    time.sleep(1.5)                                   # the log read, the batch under way (~6 s)
    assert proc.poll() is None, proc.stderr.read()
    t = time.perf_counter()
    proc.send_signal(signal.SIGTERM)
    rc = proc.wait(timeout=60)
    from sweep_helpers import SIGNAL_ANSWER_S
    waited = time.perf_counter() - t
    assert (rc, proc.stderr.read().strip()) == (143, "mjflap: terminated") and waited < SIGNAL_ANSWER_S, waited
