"""mkdocs hooks (mkdocs.yml `hooks:`): the reference pages generated from the code at every `make docs`.

Nothing here is copied by hand, so none of it can drift from what mjflap does:

- reference/cli.md: every subcommand's `--help`, from the argument parser `mjflap.cli` builds;
- reference/api.md: one mkdocstrings block per public name of `mjflap.__all__` (where each lives is read
  from the package's own export table, so a name that moves is followed);
- reference/outputs.md: every output file's fields and units, from the published JSON Schemas
  (`mjflap.schemas`, i.e. `mjflap schema NAME`);
- reference/models.md: the aero-model catalogue, from `mjflap models --json`;
- paper/claims.md: the claim table of the quick replay whose summary.json `make figures` stores in
  docs/assets/replay/ (regenerated with the figures, never by hand).
"""
from __future__ import annotations

import contextlib
import io
import json
import os

from mkdocs.structure.files import File

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


# -- the command line ------------------------------------------------------------------------------

class _Captured(Exception):
    def __init__(self, parser):
        super().__init__("parser captured")
        self.parser = parser


def cli_parser():
    """The `mjflap` argument parser with every command's arguments (`mjflap.cli.build_parser()`)."""
    from mjflap import cli
    return cli.build_parser()


def _help(parser) -> str:
    parser.formatter_class = _wide_formatter()
    with contextlib.redirect_stdout(io.StringIO()):
        return parser.format_help()


def _wide_formatter():
    import argparse

    class Wide(argparse.HelpFormatter):
        def __init__(self, prog):
            super().__init__(prog, width=100, max_help_position=32)
    return Wide


def cli_page() -> str:
    import argparse
    parser = cli_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    helps = {c.dest: c.help for c in sub._choices_actions}
    out = ["# Command line\n",
           "Generated from `mjflap`'s argument parser (`mjflap.cli`) when the site is built; the same text as "
           "`mjflap COMMAND --help`. Every command exits 0 on success, 2 for bad input (one line on stderr, "
           "nothing written), 1 for a failed run or write, 130 on Ctrl-C and 143 on SIGTERM "
           "([reliability](../reliability.md)).\n",
           "| command | what |", "| --- | --- |"]
    out += [f"| [`mjflap {name}`](#mjflap-{name}) | {helps.get(name, '')} |" for name in sub.choices]
    out += ["", "## mjflap\n", "```text", _help(parser).rstrip(), "```", ""]
    for name, p in sub.choices.items():
        out += [f"## mjflap {name}\n", "```text", _help(p).rstrip(), "```", ""]
    return "\n".join(out)


# -- the Python API --------------------------------------------------------------------------------

def api_page() -> str:
    import mjflap
    out = ["# Python API\n",
           "The names of `mjflap.__all__` are the stable API; everything else is internal and may change between "
           "releases. Each is imported when first used (`import mjflap` loads neither numba nor MuJoCo). This page "
           "is generated from the docstrings when the site is built. Configuration is keyword-only; units are SI "
           "unless a name ends in `_deg`.\n"]
    groups = [("The verbs", ["run", "evaluate", "revolve", "thorax", "replay", "experiment", "compare", "design",
                             "export_model"]),
              ("Inputs and results", None), ("Aero models", ["AeroModel", "ModelOption", "register_model",
                                                             "get_model", "model_names"]),
              ("Errors", ["InputError", "SimulationError", "UnavailableError", "OutputError"])]
    exports = mjflap._EXPORTS
    named = {n for _, names in groups if names for n in names}
    for title, names in groups:
        names = names if names is not None else [n for n in exports if n not in named]
        out.append(f"## {title}\n")
        for name in names:
            module, attr = exports[name]
            out += [f"### `mjflap.{name}`\n",
                    f"`mjflap.{name}` is `{module}.{attr}`.\n",
                    f"::: {module}.{attr}",
                    "    options:",
                    "      show_root_heading: false",
                    "      heading_level: 4", ""]
    return "\n".join(out)


# -- output files ------------------------------------------------------------------------------------

FILES = {   # schema name: the files and outputs that follow it
    "run": "`run.json` of `mjflap run --out`, and `mjflap run --json`",
    "evaluate": "`mjflap evaluate --json`",
    "thorax": "`thorax.json` of `mjflap thorax --out`, and `mjflap thorax --json`",
    "replay-thorax": "a replay's `thorax.json` and `points/thorax/result.json`",
    "summary": "a replay's `summary.json`, and `mjflap replay --json`",
    "table": "an experiment's table `NAME.json` (calibration, exp1 ... exp4, a sweep of your own)",
    "optimum": "Exp. 4's `points/exp4/optimum.json`",
    "point": "every other sweep point file `points/NAME/ID.json`",
    "design": "`design.json` of `mjflap design --out`, and `mjflap design --json`",
    "evaluation": "a design search's `evaluations/gGGGG-KK.json`",
    "search": "a design search's `search.json`",
    "revolve": "`revolve.json` of `mjflap revolve --out`, and `mjflap revolve --json`",
    "compare": "`compare.json` of `mjflap compare`",
}


def _type(prop: dict) -> str:
    if "$ref" in prop:
        name = prop["$ref"].rsplit("/", 1)[-1]
        return f"[{name}](#{name.lower()})"
    if "anyOf" in prop:
        return " or ".join(_type(p) for p in prop["anyOf"])
    if "const" in prop:
        return f"`{json.dumps(prop['const'])}`"
    if "enum" in prop:
        return " / ".join(f"`{json.dumps(v)}`" for v in prop["enum"])
    t = prop.get("type", "any")
    if t == "array" and "items" in prop:
        return f"list of {_type(prop['items'])}"
    if t == "object" and isinstance(prop.get("additionalProperties"), dict):
        return f"map of {_type(prop['additionalProperties'])}"
    return t if isinstance(t, str) else " or ".join(t)


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def _fields(schema: dict) -> list[str]:
    required = set(schema.get("required", []))
    rows = ["| field | type | unit | meaning |", "| --- | --- | --- | --- |"]
    for name, prop in schema.get("properties", {}).items():
        meaning, _, unit = prop.get("description", "").partition("; unit: ")
        optional = "" if name in required else " (optional)"
        rows.append(f"| `{name}` | {_cell(_type(prop))} | {_cell(unit) or ''} | {_cell(meaning)}{optional} |")
    return rows


def outputs_page() -> str:
    from mjflap.schemas import json_schema, schema_names
    out = ["# Output files\n",
           "Every JSON file mjflap writes is a typed record, starting with `schema_version`. This page is generated "
           "from the published schemas when the site is built: `mjflap schema` lists them and `mjflap schema NAME` "
           "prints one as a JSON Schema (draft 2020-12), generated from the record that writes the file, so it "
           "cannot drift. A unit of `-` is dimensionless. The CSV files and folder layout are described in "
           "[outputs at a glance](outputs-at-a-glance.md).\n"]
    for name in schema_names():
        s = json_schema(name)
        out += [f"## {name}\n", f"**{_cell(s.get('title', name))}** — {FILES.get(name, '')}. "
                f"`mjflap schema {name}`; id `{s.get('$id', '')}`.\n", _cell(s.get("description", "")) + "\n"]
        out += _fields(s) + [""]
        for def_name, sub in s.get("$defs", {}).items():
            out += [f"### {def_name}\n"]
            if sub.get("description"):
                out.append(_cell(sub["description"]) + "\n")
            out += _fields(sub) + [""]
    return "\n".join(out)


# -- aero models -----------------------------------------------------------------------------------

def models_page() -> str:
    from mjflap import cli
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = cli.main(["models", "--json"])
    if code:
        raise RuntimeError(f"mjflap models --json exited {code}")
    models = json.loads(buf.getvalue())
    out = ["# Aerodynamic models\n",
           "Generated from `mjflap models --json` when the site is built (the models registered in this build: "
           "built-in ones, and any plugin installed in the docs environment). Each model is one numba kernel "
           "behind `mjflap.AeroModel`, used unchanged as the rig's air (`--physics`) and as the analysis model "
           "(`--model`). Options go after a colon: `NAME:key=value,key=value`. How each model compares with "
           "published data: [validation](../validation.md).\n",
           "| name | origin | source |", "| --- | --- | --- |"]
    out += [f"| [`{m['name']}`](#{m['name']}) | {m.get('origin', '')} | {_cell(m.get('source', ''))} |"
            for m in models]
    out.append("")
    for m in models:
        out += [f"## {m['name']}\n", f"**Source:** {_cell(m.get('source', ''))}\n"]
        if m.get("notes"):
            out.append(f"**Choices and notes:** {_cell(m['notes'])}\n")
        if m.get("coefficients"):
            out += ["| coefficient | value |", "| --- | --- |"]
            out += [f"| `{k}` | {_cell(json.dumps(v))} |" for k, v in m["coefficients"].items()]
            out.append("")
        if m.get("options"):
            keys = sorted({k for o in m["options"] for k in o})
            keys = ["name"] + [k for k in keys if k != "name"]
            out += ["Options:\n", "| " + " | ".join(keys) + " |", "|" + " --- |" * len(keys)]
            out += ["| " + " | ".join(_cell(json.dumps(o.get(k)) if k != "name" else f"`{o['name']}`")
                                      for k in keys) + " |" for o in m["options"]]
            out.append("")
    return "\n".join(out)


# -- the paper's claims ----------------------------------------------------------------------------

def claims_page() -> str:
    path = os.path.join(ROOT, "docs", "assets", "replay", "summary.json")
    with open(path, encoding="utf-8") as fh:
        s = json.load(fh)
    counts = {}
    for c in s["claims"]:
        counts[c["verdict"]] = counts.get(c["verdict"], 0) + 1
    t = s.get("timings_s", {})
    out = ["# The paper's claims\n",
           f"Every quantitative claim and each of the nine conclusions of Sec. VI, judged by a quick replay "
           f"(`mjflap replay --quick`, physics `{s['physics']}`, analysis model `{s['model_name']}`, the default "
           f"honest lab; mjflap {s['versions'].get('mjflap', '')}, mujoco {s['versions'].get('mujoco', '')}). "
           f"This table is generated from the replay's `summary.json`, which `make figures` stores in "
           f"`docs/assets/replay/` with the [figures](figures.md). The full replay (`mjflap replay`, more points "
           f"and 10 beats a flight) writes the same table to its own `report.md`.\n",
           "**Verdicts:** " + ", ".join(f"{n} {v}" for v, n in sorted(counts.items(), key=lambda kv: -kv[1]))
           + f" (of {len(s['claims'])}).\n",
           "Time per experiment in that replay (s): " + ", ".join(f"{k} {v:.1f}" for k, v in t.items()) + ".\n",
           "| claim | verdict | the paper says | evidence from the replay |", "| --- | --- | --- | --- |"]
    for c in s["claims"]:
        out.append(f"| `{c['id']}` | **{c['verdict']}** | {_cell(c.get('text', ''))} ({_cell(c.get('source', ''))})"
                   f" | {_cell(c.get('evidence', ''))} |")
    return "\n".join(out) + "\n"


PAGES = {
    "reference/cli.md": cli_page,
    "reference/api.md": api_page,
    "reference/outputs.md": outputs_page,
    "reference/models.md": models_page,
    "paper/claims.md": claims_page,
}


COPIED = {   # site path: repository file shown in the docs, served from where it lives (never copied by hand)
    "assets/designed.png": "models/thorax/designed.png",
}


def on_files(files, config):
    for uri, make in PAGES.items():
        files.append(File.generated(config, uri, content=make()))
    for uri, path in COPIED.items():
        files.append(File.generated(config, uri, abs_src_path=os.path.join(ROOT, path)))
    return files
