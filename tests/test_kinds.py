"""The registry of experiment kinds (mjflap/paper/kinds): every kind found by name, a new sweep of the
paper's is one JSON file, a new kind is one module and one registry line (examples/experiment_kind.py,
which the developer docs show, runs here), a kind from an installed package's entry point flies from
the command line, and the replay runs experiments after those they use."""
import json
import os
import shutil
import subprocess
import sys

import pytest

from mjflap.cli import main
from mjflap.errors import InputError
from mjflap.paper import experiments, kinds
from mjflap.paper.experiments import Experiment

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _exp(name, section="", uses=()):
    return Experiment(name=name, title=name, section=section, description="", kind="sweep", re=1.0, cycles=1,
                      fixed={}, grid={}, claims=(), extra={"uses": list(uses)})


def test_every_built_in_kind_is_found_and_names_itself():
    for name in kinds.BUILT_IN:
        assert type(kinds.get_kind(name)).name == name
    for name in experiments.experiment_names():
        kinds.get_kind(experiments.load_experiment(name).kind)


@pytest.mark.parametrize("name", ["nonesuch", "", 3, None])
def test_an_unknown_kind_is_refused_naming_the_kinds(name):
    with pytest.raises(InputError, match="choose one of thorax, budget"):
        kinds.get_kind(name)


def test_register_kind_refuses_what_is_no_kind_or_a_taken_name():
    class Nameless(kinds.ExperimentKind):
        pass

    class Thorax(kinds.ExperimentKind):
        name = "thorax"

    class WithSummary(kinds.ExperimentKind):
        name = "with-summary"
        summary_field = "exp4"
    for bad, said in ((object(), "not an ExperimentKind"), (Nameless(), "sets no name"), (Thorax(), "is taken"),
                      (WithSummary(), "summary_field")):
        with pytest.raises(InputError, match=said):
            kinds.register_kind(bad)


def test_section_key_reads_roman_numerals():
    assert experiments.section_key("II.C") < experiments.section_key("III.A") < experiments.section_key("IV.E") \
        < experiments.section_key("V") < experiments.section_key("IX.A") < experiments.section_key("X")
    assert experiments.section_key("") == experiments.section_key("appendix")[:1] + ("",)


def test_the_replay_runs_each_experiment_after_those_it_uses():
    order = experiments.replay_order([_exp("late", "I", uses=["early"]), _exp("early", "V"), _exp("mine")])
    assert [e.name for e in order] == ["early", "late", "mine"]      # uses first, then sections, own files last
    with pytest.raises(InputError, match="circle"):
        experiments.replay_order([_exp("a", uses=["b"]), _exp("b", uses=["a"])])


def test_a_new_sweep_of_the_papers_is_one_json_file(tmp_path, monkeypatch):
    """A file dropped into experiments/ is one of the paper's experiments: listed in section order,
    replayed, tabulated, with the figure it names drawn."""
    folder = tmp_path / "experiments"
    shutil.copytree(experiments.EXPERIMENTS_DIR, folder)
    (folder / "exp5.json").write_text(json.dumps({
        "name": "exp5", "title": "Experiment 5", "section": "IV.F", "kind": "sweep", "re": 18326, "cycles": 1,
        "fixed": {"alpha_deg": 35}, "grid": {"theta_f_deg": [60, 80]}, "figures": ["fig7"], "claims": []}))
    monkeypatch.setattr(experiments, "EXPERIMENTS_DIR", str(folder))
    experiments._paper_experiments.cache_clear()
    try:
        names = experiments.experiment_names()
        assert names.index("exp4") < names.index("exp5") < names.index("power")
        from mjflap.paper.replay import experiment
        s = experiment("exp5", out=str(tmp_path / "r"), workers=1)
        assert s["experiments"] == ["exp5"]
        assert (tmp_path / "r" / "exp5.csv").is_file() and (tmp_path / "r" / "fig7.png").is_file()
    finally:
        experiments._paper_experiments.cache_clear()


def test_a_paper_file_naming_an_unknown_figure_is_refused(tmp_path, monkeypatch):
    (tmp_path / "x.json").write_text(json.dumps({"kind": "sweep", "fixed": {"alpha_deg": 35}, "figures": ["fig99"]}))
    with pytest.raises(InputError, match="figures"):
        experiments.load_experiment("x", directory=str(tmp_path))


def test_the_worked_example_of_a_new_kind_runs(tmp_path):
    """examples/experiment_kind.py: one module, one registry line; its flights have one seed each and its
    report section the measured spread."""
    r = subprocess.run([sys.executable, os.path.join(ROOT, "examples", "experiment_kind.py"), str(tmp_path)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    table = json.loads((tmp_path / "results" / "repeatability.json").read_text())
    seeds = [p["seed"] for p in table["points"]]
    assert len(seeds) == 3 and len(set(seeds)) == 3
    assert "## Repeatability (repeatability)" in (tmp_path / "results" / "report.md").read_text()
    assert "standard deviation" in r.stdout


class _EntryPoint:
    """An installed package's entry point, as importlib.metadata gives it."""
    def __init__(self, name, value, target):
        self.name, self.value, self._target = name, value, target

    def load(self):
        return self._target


def test_a_kind_from_an_entry_point_flies_from_the_command_line(tmp_path, monkeypatch, capsys):
    from mjflap.paper.kinds.sweep import SweepKind

    class Doubled(SweepKind):
        name = "doubled"

        def report(self, exp, result, entry):
            return "## Doubled\n" if result else ""
    ep = _EntryPoint("doubled", "mine:Doubled", Doubled)
    monkeypatch.setattr(kinds, "_entry_points", lambda: {"doubled": ep})
    monkeypatch.setattr(kinds, "_LOADED", {})
    path = tmp_path / "mine.json"
    path.write_text(json.dumps({"kind": "doubled", "re": 18326, "cycles": 1, "fixed": {"alpha_deg": 35}}))
    assert main(["experiment", str(path), "--workers", "1", "--out", str(tmp_path / "r")]) == 0
    assert "## Doubled" in (tmp_path / "r" / "report.md").read_text()
    assert "doubled" in kinds.kind_names()


def test_a_broken_entry_point_kind_is_refused_in_one_line(tmp_path, monkeypatch, capsys):
    def broken():
        raise RuntimeError("no such thing")
    monkeypatch.setattr(kinds, "_entry_points", lambda: {"broken": _EntryPoint("broken", "mine:Broken", broken)})
    monkeypatch.setattr(kinds, "_LOADED", {})
    path = tmp_path / "mine.json"
    path.write_text(json.dumps({"kind": "broken", "fixed": {"alpha_deg": 35}}))
    assert main(["experiment", str(path), "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "does not load: RuntimeError: no such thing" in err[0]
    assert not (tmp_path / "r").exists()


def test_an_own_file_of_a_paper_kind_or_with_unknown_fields_is_refused(tmp_path):
    for doc, said in (({"kind": "power", "fixed": {"alpha_deg": 35}}, "a file of your own is a sweep"),
                      ({"kind": "sweep", "fixed": {"alpha_deg": 35}, "repeats": 3}, "unknown field")):
        path = tmp_path / "mine.json"
        path.write_text(json.dumps(doc))
        with pytest.raises(InputError, match=said):
            kinds.load(str(path))
