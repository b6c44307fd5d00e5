"""benchmarks/uvlm_crosscheck.py's bookkeeping (no PteraSoftware, no lattice flown): ``evidence`` reports an mjflap
flight that stops, its default's included, in its rows and its table instead of failing on the missing numbers.
The cross-check's figures themselves are the benchmark's printed output (docs/validation-uvlm.md)."""
import importlib.util
import os

import numpy as np
import pytest

from mjflap.errors import SimulationError

HERE = os.path.dirname(os.path.abspath(__file__))


@pytest.fixture(scope="module")
def crosscheck():
    spec = importlib.util.spec_from_file_location(
        "uvlm_crosscheck", os.path.join(HERE, "..", "benchmarks", "uvlm_crosscheck.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _series(c, lift):
    """(t, L, D, Dopp): BEATS beats of constant lift ``lift`` and drag 0.5 N, 100 samples a beat."""
    t = np.arange(100 * c.BEATS) * c.PERIOD / 100
    return t, np.full(t.size, lift), np.full(t.size, 0.5), np.full(t.size, 0.5)


def test_evidence_reports_a_stopped_default_flight_in_its_table(crosscheck, monkeypatch, capsys):
    """The default flight blowing up raised KeyError ('mjflap default') after the other variants had flown."""
    c = crosscheck

    def fly(pc, spec=c.MJ_DEFAULT, samples_per_beat=None, **kw):
        if spec == c.MJ_DEFAULT and samples_per_beat == c.MJ_SAMPLES_PER_BEAT:
            raise SimulationError("the wake blew up at step 7")
        return (*_series(c, 1.0), 0.1)
    monkeypatch.setattr(c, "fly_mjflap", fly)
    monkeypatch.setattr(c, "run_ptera", lambda pc, fresh=False: {"wall_s": 0.2})
    monkeypatch.setattr(c, "ptera_series", lambda pc, res: (*_series(c, 2.0), 0.0))
    rows = c.evidence(["A"])
    out = capsys.readouterr().out
    (row,) = rows
    assert row["stopped"] == {"mjflap default": "the wake blew up at step 7"}
    assert "mjflap default" not in row["mjflap"] and row["mjflap"]["mjflap physics step / 2"]["L"] == 1.0
    assert len(row["ptera"]) == 2 * len(c.EVIDENCE_STEPS)          # PteraSoftware still flown and reported
    assert "A   mjflap default stopped: the wake blew up at step 7" in out
    assert "mjflap / it: none (mjflap's default stopped)" in out


def test_evidence_table_states_the_ratios_when_the_default_flies(crosscheck, monkeypatch, capsys):
    """The same bookkeeping with nothing stopped: the table's line holds mjflap / PteraSoftware."""
    c = crosscheck
    monkeypatch.setattr(c, "fly_mjflap", lambda pc, spec=c.MJ_DEFAULT, samples_per_beat=None, **kw:
                        (*_series(c, 1.0), 0.1))
    monkeypatch.setattr(c, "run_ptera", lambda pc, fresh=False: {"wall_s": 0.2})
    monkeypatch.setattr(c, "ptera_series", lambda pc, res: (*_series(c, 2.0), 0.0))
    (row,) = c.evidence(["A"])
    out = capsys.readouterr().out
    assert row["stopped"] == {} and "mjflap / Ptera 80: 0.500, 1.000" in out
