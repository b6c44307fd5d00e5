"""The paper's experiments as data: one declarative JSON file per experiment under experiments/.

A file names the experiment, its kind (one of the registry's, mjflap/paper/kinds), the grid (a
Cartesian product of parameter lists), the fixed parameters, Re, the beats per flight, a coarser
``quick`` variant for regression tests, and the ids of the claims it checks (``claims.py``
computes them). This module reads and checks
those files and expands a grid into flight points; it runs nothing.

Grid and fixed keys: theta_f_deg, alpha_deg (sets alpha_d = alpha_u), alpha_d_deg, alpha_u_deg,
phi_r_deg, delta_t, beta_deg; and kinematics: a measured beat's CSV table (``KinematicTable``; a path
relative to the experiment file) flown in place of Eqs. 17-18, with only beta_deg beside it.

An experiment file of your own (``load_experiment(PATH)``, ``mjflap experiment PATH.json``) is a
``sweep`` (or of a kind registered with ``own_files``): every point flown and tabulated with its
measured and model metrics; it lists no claims (those are the paper's) and its name (the file's
stem) is none of the paper's experiments'.

Every JSON file in experiments/ is one of the paper's experiments; a replay runs them each after
those it ``uses``, and otherwise in the order of the paper's sections (``replay_order``).
"""
from __future__ import annotations

import collections
import dataclasses
import functools
import itertools
import math
import os
import re
from dataclasses import dataclass, field

from mjflap.errors import InputError, require_int, shown
from mjflap.geometry.kinematics import KinematicParams
from mjflap.input_files import read_json_object
from mjflap.resources import EXPERIMENTS_DIR

PARAM_KEYS = ("theta_f_deg", "alpha_deg", "alpha_d_deg", "alpha_u_deg", "phi_r_deg", "delta_t", "beta_deg",
              "kinematics")
MAX_POINTS = 100_000
"""The most points a sweep's grid may expand to (a sweep of 1e5 flights is days of flying already)."""
FIELDS = ("name", "title", "section", "description", "kind", "re", "cycles", "fixed", "grid", "claims", "quick")
"""The fields every experiment file may hold; the rest are its kind's (``Experiment.extra``)."""
MAX_ID_BYTES = 200
"""The longest point id or experiment name (bytes): each names a file of results (ID.json, NAME.json),
with room left for the writer's temporary names under the usual 255-byte limit."""
RESERVED_NAMES = ("summary", "report", "points")
"""Stems an experiment file of one's own may not have: its table NAME.json would be taken for them."""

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
        own: whether it is an experiment file of one's own (not one of the paper's).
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
    own: bool = False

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
        parts.append(f"{short.get(k, k)}{_number(v)}" if isinstance(v, (int, float)) else f"{v}")
    return "_".join(parts).replace("-", "m")


def _number(v) -> str:
    # Six significant digits name every value of the paper's grids; a value they do not name exactly
    # (30.0000001 beside 30.0000002) gets its shortest exact form, so distinct points never share an id.
    short = f"{v:g}"
    return short if float(short) == v else repr(float(v)) if isinstance(v, float) else str(v)


def kinematics(p: dict) -> KinematicParams:
    """KinematicParams of a point (alpha_deg sets both angles of attack); a point of a kinematics
    table has none (``TABLE_KEY``)."""
    a = p.get("alpha_deg", 35.0)
    return KinematicParams(theta_f_deg=p.get("theta_f_deg", 70.0), alpha_d_deg=p.get("alpha_d_deg", a),
                           alpha_u_deg=p.get("alpha_u_deg", a), phi_r_deg=p.get("phi_r_deg", 0.0),
                           delta_t=p.get("delta_t", 150.0), beta_deg=p.get("beta_deg", 0.0))


_ROMAN = {"I": 1, "V": 5, "X": 10, "L": 50}


def section_key(section: str) -> tuple:
    """A sort key of a paper section such as "IV.B": (4, "B"); a section that is no Roman numeral
    (or none) sorts last."""
    head, _, rest = (section or "").partition(".")
    values = [_ROMAN.get(c) for c in head]
    if not head or None in values:
        return (math.inf, section or "")
    n = sum(-v if i + 1 < len(values) and v < values[i + 1] else v for i, v in enumerate(values))
    return (n, rest)


def replay_order(exps: list[Experiment]) -> list[Experiment]:
    """``exps`` in the order a replay runs them: each after the experiments among them it ``uses``,
    otherwise by the paper's section (``section_key``), then by name."""
    names = {e.name for e in exps}
    pending = sorted(exps, key=lambda e: (section_key(e.section), e.name))
    done, out = set(), []
    while pending:
        ready = next((e for e in pending if all(u in done or u not in names for u in e.extra.get("uses", []))), None)
        if ready is None:
            raise InputError("experiments " + ", ".join(e.name for e in pending) + " use each other in a circle")
        pending.remove(ready)
        done.add(ready.name)
        out.append(ready)
    return out


@functools.lru_cache(maxsize=1)
def _paper_experiments() -> tuple:
    files = sorted(f[:-len(".json")] for f in os.listdir(EXPERIMENTS_DIR) if f.endswith(".json"))
    return tuple(e.name for e in replay_order([load_experiment(n) for n in files]))


def experiment_names() -> list[str]:
    """The paper's experiments (every file in experiments/), in the replay's order."""
    return list(_paper_experiments())


def is_experiment_file(name: str) -> bool:
    """Whether ``name`` is the path of an experiment file of one's own (an existing ``.json`` file)
    rather than the name of one of the paper's."""
    return isinstance(name, str) and name.endswith(".json") and os.path.isfile(name)


def check_experiment_name(name: str) -> None:
    """InputError (one line) unless ``name`` is one of the paper's experiments or the path of an
    experiment file of one's own."""
    if name not in experiment_names() and not is_experiment_file(name):
        raise InputError(f"experiment {shown(name)} is unknown; choose one of {', '.join(experiment_names())}, or "
                         "give the path of an experiment file of your own (NAME.json)")


TEXT_LIMITS = {"title": 200, "section": 100, "description": 5000}
"""Characters allowed in an experiment file's texts, which report.md and the printed tables carry."""


def _check_text(text: str, key: str, path) -> None:
    # Written as they are into report.md and the terminal: an escape sequence would act there, and a
    # newline in a title would break the report's headings (a description may run over lines).
    allowed_newline = key == "description"
    bad = [ch for ch in text if (ord(ch) < 32 and not (allowed_newline and ch == "\n")) or 127 <= ord(ch) < 160]
    if bad:
        raise InputError(f"experiment file {path!r}: {key} = {shown(text)} holds the control character "
                         f"{bad[0]!r}; give printable text" + (" (newlines are allowed)" if allowed_newline else ""))
    if len(text) > TEXT_LIMITS[key]:
        raise InputError(f"experiment file {path!r}: {key} has {len(text):,} characters, over the "
                         f"{TEXT_LIMITS[key]:,} allowed")


def load_experiment(name: str, *, quick: bool = False, directory: str | None = None) -> Experiment:
    """Read experiments/NAME.json, or the experiment file ``name`` of one's own (a path ending in
    .json; module docstring), and apply its ``quick`` block when asked.

    Returns:
        the experiment: its grid, fixed parameters, Re, beats per flight, claims and tables.

    Raises:
        InputError: an unknown name, or a file that is not valid JSON, names unknown parameters or a
            kinematics table that cannot be flown.
    """
    own = is_experiment_file(name)
    if own:
        path = os.path.abspath(name)
        name = os.path.splitext(os.path.basename(path))[0]
        if name in experiment_names():
            raise InputError(f"experiment file {path!r} is named like the paper's experiment {name!r}: rename it "
                             "(its tables and points would be taken for the paper's)")
        if name.lower() in RESERVED_NAMES or not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_-]*", name):
            raise InputError(f"experiment file {path!r}: its name {shown(name)} (the file's stem, which names its "
                             "table NAME.json in --out) must be letters, digits, '_' and '-', and none of "
                             f"{', '.join(RESERVED_NAMES)}")
    else:
        path = os.path.join(directory or EXPERIMENTS_DIR, f"{name}.json")
    if not os.path.isfile(path):
        raise InputError(f"experiment {shown(name)} is unknown; choose one of {', '.join(experiment_names())}, "
                         "or give the path of an experiment file of your own (NAME.json)")
    d = read_json_object(path, "experiment file")
    if not isinstance(d, dict):
        raise InputError(f"experiment file {path!r} must hold a JSON object")
    if quick:
        if not isinstance(d.get("quick", {}), dict):
            raise InputError(f"experiment file {path!r}: quick must be an object of the fields it changes")
        d = {**d, **d.get("quick", {})}
    kind = d.get("kind")
    if not isinstance(kind, str) or not kind:
        raise InputError(f"experiment file {path!r}: kind {shown(kind)} must name an experiment kind (e.g. \"sweep\")")
    if own and d.get("claims"):
        raise InputError(f"experiment file {path!r} lists claims; they are the paper's (mjflap/paper/claims.py), "
                         "so a file of your own lists none")
    grid, fixed = d.get("grid", {}), d.get("fixed", {})
    if not isinstance(grid, dict) or not isinstance(fixed, dict):
        raise InputError(f"experiment file {path!r}: grid and fixed must be objects of parameter: value(s)")
    for k in list(grid) + list(fixed):
        if k not in PARAM_KEYS:
            raise InputError(f"experiment file {path!r}: unknown parameter {shown(k)}; allowed: "
                             f"{', '.join(PARAM_KEYS)}")
    for k, v in grid.items():
        kind_of = str if k == TABLE_KEY else (int, float)
        if not isinstance(v, list) or not v or not all(isinstance(x, kind_of) and not isinstance(x, bool) for x in v):
            what = "file names (strings)" if k == TABLE_KEY else "numbers"
            raise InputError(f"experiment file {path!r}: grid {k!r} must be a non-empty list of {what}")
    for k, v in fixed.items():
        if not isinstance(v, str if k == TABLE_KEY else (int, float)) or isinstance(v, bool):
            raise InputError(f"experiment file {path!r}: fixed {k!r} = {shown(v)} must be "
                             + ("a file name (a string)" if k == TABLE_KEY else "a number"))
    if TABLE_KEY in grid or TABLE_KEY in fixed:
        besides = sorted(k for k in list(grid) + list(fixed) if k not in (TABLE_KEY, "beta_deg"))
        if besides:
            raise InputError(f"experiment file {path!r}: a kinematics table takes no parameter but beta_deg beside "
                             f"it (the table is the kinematics): remove {', '.join(besides)}")
    if TABLE_KEY in grid and TABLE_KEY in fixed:
        raise InputError(f"experiment file {path!r}: kinematics is in both grid and fixed; give it in one")
    for k in ("title", "section", "description"):
        if k in d and not isinstance(d[k], str):
            raise InputError(f"experiment file {path!r}: {k} = {shown(d[k])} must be a string")
        _check_text(d.get(k, ""), k, path)
    both = sorted(k for k in ("alpha_d_deg", "alpha_u_deg") if k in grid or k in fixed)
    if both and ("alpha_deg" in grid or "alpha_deg" in fixed):
        raise InputError(f"experiment file {path!r}: alpha_deg sets both angles of attack, so it does not go with "
                         f"{', '.join(both)}: give alpha_deg, or alpha_d_deg and alpha_u_deg")
    if "harmonics" in d and TABLE_KEY not in grid and TABLE_KEY not in fixed:
        raise InputError(f"experiment file {path!r}: harmonics fits kinematics tables, and its points name none")
    known = set(FIELDS)
    if own:
        if not grid and not fixed:
            raise InputError(f"experiment file {path!r} has neither grid nor fixed parameters: it names no point")
    re_, cycles = d.get("re", 18326.0), d.get("cycles", 10)
    if isinstance(re_, bool) or not isinstance(re_, (int, float)) or not 0 < re_ <= 1e7:
        raise InputError(f"experiment file {path!r}: re = {shown(re_)} must be a number in (0, 1e7]")
    try:
        require_int("cycles", cycles, 1, 1000)
    except InputError as e:
        raise InputError(f"experiment file {path!r}: {e}") from None
    n_points = math.prod(len(v) for v in grid.values())
    if n_points > MAX_POINTS:
        raise InputError(f"experiment file {path!r}: its grid has {n_points:.3g} points, over the {MAX_POINTS:,} "
                         "a sweep may hold; split it into several files")
    figures = d.get("figures", [])
    if figures:
        from mjflap.paper.figures import SWEEP_FIGURES
        if kind != "sweep" or not isinstance(figures, list) or not all(isinstance(f, str) and f in SWEEP_FIGURES
                                                                          for f in figures):
            raise InputError(f"experiment file {path!r}: figures = {shown(figures)} must be a list of the sweep "
                             f"figures {', '.join(SWEEP_FIGURES)} (in a sweep's file)")
    plain = {k: v for k, v in fixed.items() if k != TABLE_KEY}
    exp = Experiment(name=name if own else d.get("name", name), title=d.get("title", name),
                     section=d.get("section", ""), description=d.get("description", ""), kind=kind,
                     re=float(re_), cycles=cycles,
                     fixed={**{k: float(v) for k, v in plain.items()},
                            **({TABLE_KEY: fixed[TABLE_KEY]} if TABLE_KEY in fixed else {})},
                     grid={k: (list(v) if k == TABLE_KEY else [float(x) for x in v]) for k, v in grid.items()},
                     claims=tuple(d.get("claims", ())), extra={k: v for k, v in d.items() if k not in known},
                     quick=quick, path=path, own=own)
    tables = _read_tables(exp, os.path.dirname(path))
    exp = dataclasses.replace(exp, tables=tables)
    long = next((pid for pid, _ in exp.points() if len(pid.encode()) > MAX_ID_BYTES), None)
    if long is not None or len(exp.name.encode()) > MAX_ID_BYTES:
        what = f"point {long[:40]!r}..." if long is not None else f"its name {exp.name[:40]!r}..."
        raise InputError(f"experiment file {path!r}: {what} is longer than the {MAX_ID_BYTES} bytes a file name "
                         "of its results may have: give its tables (or the file) shorter names")
    twice = sorted(i for i, n in collections.Counter(pid for pid, _ in exp.points()).items() if n > 1)
    if twice:
        raise InputError(f"experiment file {path!r}: points {', '.join(twice[:3])} come out twice: a value listed "
                         "twice in the grid, or kinematics tables of the same file name in different folders; give "
                         "each point once and each table its own name")
    for _, p in exp.points():
        if TABLE_KEY not in p:
            kinematics(p)          # every point must be valid kinematics (raises InputError)
    return exp


def _read_tables(exp: Experiment, folder: str) -> dict:
    """{kinematics value: samples} of every table the points of ``exp`` name, each read (relative to
    ``folder``) and checked as ``mjflap run --kinematics`` checks it."""
    from mjflap.geometry.kinematic_table import DEFAULT_HARMONICS, read_kinematics_table
    names = list(exp.grid.get(TABLE_KEY, [])) + ([exp.fixed[TABLE_KEY]] if TABLE_KEY in exp.fixed else [])
    harmonics = exp.extra.get("harmonics", DEFAULT_HARMONICS)
    if harmonics is not None and (isinstance(harmonics, bool) or not isinstance(harmonics, int)):
        raise InputError(f"experiment file {exp.path!r}: harmonics = {shown(harmonics)} must be an integer or null")
    tables = {}
    for name in names:
        path = name if os.path.isabs(name) else os.path.join(folder, name)
        # the name as the file gives it, not where it lies: a folder moved keeps its finished points
        tables[name] = {**read_kinematics_table(path, harmonics=harmonics).samples(), "source": name}
    return tables
