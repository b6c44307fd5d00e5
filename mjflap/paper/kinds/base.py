"""An experiment as its file gives it, and the interface of an experiment kind: what the replay
asks of every experiment of that kind.

An experiment file (experiments/NAME.json, or one of one's own) names its ``kind``; the kind
plans its point flights, runs it, writes its tables, gives the summary its entry, draws its
figures and writes its report section. The replay (mjflap/paper/replay.py) knows no kind by name:
it asks the registry (mjflap/paper/kinds/__init__.py) for the experiment's kind and calls these.
"""
from __future__ import annotations

import itertools
import os
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, ClassVar

from mjflap import records

TABLE_KEY = "kinematics"
"""The parameter naming a kinematics table; beside it only beta_deg (the table is the rest)."""


@dataclass(frozen=True)
class Experiment:
    """One experiment file, with its quick variant already applied when asked for.

    Attributes:
        name: file stem and id.
        title, section, description: for the report.
        kind: the name of its kind (``mjflap.paper.kinds.get_kind``).
        re: Reynolds number of every flight (Eq. 20; f Theta_f constant at fixed Re).
        cycles: measured beats per flight.
        fixed: parameters common to every point.
        grid: {key: [values]}, expanded as a Cartesian product in key order.
        claims: claim ids this experiment provides evidence for.
        extra: the kind-specific fields (physics, betas_deg, w2_over_w1, uses, beats, harmonics).
        quick: whether the quick variant was applied.
        tables: {kinematics value: ``KinematicTable.samples()``} of every table the points name,
            read when the file was loaded.
        path: the experiment file.
    """
    name: str
    title: str
    section: str
    description: str
    kind: str
    re: float
    cycles: int
    fixed: dict
    grid: dict
    claims: tuple
    extra: dict = field(default_factory=dict)
    quick: bool = False
    tables: dict = field(default_factory=dict)
    path: str = ""

    def points(self) -> list:
        """[(point_id, {key: value})] in grid order."""
        keys = list(self.grid)
        out = []
        for values in itertools.product(*(self.grid[k] for k in keys)):
            p = {**self.fixed, **dict(zip(keys, values))}
            out.append((point_id(p), p))
        return out


def point_id(p: dict) -> str:
    """A stable file-name-safe id of a point's parameters."""
    short = {"theta_f_deg": "tf", "alpha_deg": "a", "alpha_d_deg": "ad", "alpha_u_deg": "au", "phi_r_deg": "phi",
             "delta_t": "dt", "beta_deg": "b", "physics": ""}
    parts = []
    for k in sorted(p):
        v = p[k]
        if k == TABLE_KEY:       # a table by its file's stem, safe as a file name and on a terminal
            v = re.sub(r"[^A-Za-z0-9_.+-]", "_", os.path.splitext(os.path.basename(v))[0]) or "_"
        parts.append(f"{short.get(k, k)}{v:g}" if isinstance(v, (int, float)) else f"{v}")
    return "_".join(parts).replace("-", "m")


@dataclass(frozen=True)
class RunContext:
    """What an experiment runs with: the replay's settings, its open engine and the results of the
    experiments run before it in the same replay (``results``: {experiment name: result})."""
    out: str
    physics: str
    model: str
    resume: bool
    lab_config: dict | None = None
    workers: int | None = None
    progress: Callable[[int, int, str], None] | None = None
    engine: Any = None
    results: dict = field(default_factory=dict)


class ExperimentKind:
    """One kind of experiment. Subclasses set ``name`` and implement ``run``; the other methods
    have defaults that fit a kind whose result is a table of flight points.

    Class attributes:
        name: the ``kind`` experiment files give.
        own_files: whether an experiment file of one's own (``mjflap experiment FILE.json``) may be
            of this kind (the paper's analyses are not).
        saved: {file name in points/NAME/: whether a JSON value read from it is the result this kind
            reuses on --resume}, for results that are not flight points (the thorax's, an optimum).
        summary_field: the summary.json field this kind's ``summary`` fills, or None.
        summary_empty: that field's value where no experiment of this kind ran into the folder.
        fields: the fields of its own an experiment file of this kind may hold (``Experiment.extra``).
    """
    name: ClassVar[str] = ""
    own_files: ClassVar[bool] = False
    saved: ClassVar[dict[str, Callable[[Any], bool]]] = {}
    summary_field: ClassVar[str | None] = None
    summary_empty: ClassVar[Any] = None
    fields: ClassVar[tuple[str, ...]] = ()

    def plan(self, exp: Experiment, ctx: RunContext) -> list[dict] | None:
        """The point tasks ``exp`` will fly (the sweep engine's task dicts), for the refusals checked
        before anything flies; None where they are not known before it runs or it flies none."""
        return None

    def run(self, exp: Experiment, ctx: RunContext) -> dict:
        """Run ``exp`` into ``ctx.out`` (its points only) and return its result: a JSON-plain dict,
        with ``points`` (the flights' point dicts, in plan order) where it flies any."""
        raise NotImplementedError

    def outputs(self, exp: Experiment, result: dict, *, versions: dict, lab: dict) -> dict[str, str]:
        """{file name in --out: text} of the experiment's tables: NAME.json (a ``TableRecord``) and
        NAME.csv of its points, by default."""
        from mjflap.paper import tables
        if "points" not in result:
            return {}
        table = tables.table_record(result["points"], versions=versions, lab=lab,
                                    calibration=result.get("calibration"), exp4=result.get("exp4"),
                                    optima=result.get("optima"), budget=result.get("budget"))
        return {f"{exp.name}.json": records.dumps(table, indent=1),
                f"{exp.name}.csv": tables.table_csv(result["points"])}

    def summary(self, result: dict) -> Any:
        """The value of ``summary_field`` in summary.json from this run's result."""
        return None

    def figures(self, exp: Experiment, results: dict) -> dict[str, bytes]:
        """{file name: PNG bytes} of the figures ``exp`` draws from ``results`` ({experiment name:
        result} of this run)."""
        return {}

    def report(self, exp: Experiment, result: dict | None, entry: Any) -> str:
        """report.md's section of ``exp`` beyond its claims (markdown, or ""): ``result`` is this run's
        (None when ``exp`` ran into the folder earlier), ``entry`` its summary field's value."""
        return ""


def points_folder(exp: Experiment, out: str) -> str:
    """out/points/NAME: where ``exp``'s flights and saved results live."""
    return os.path.join(out, "points", exp.name)
