"""Typed records: frozen dataclasses that are mjflap's output files, with one path to and from JSON
and a JSON Schema generated from each.

A record's fields are plain data: ``float``, ``int``, ``str``, ``bool``, ``None``, ``list[T]``,
``tuple[T, ...]``, ``dict[str, T]``, ``X | None``, another record (a nested object), or ``dict``
(a free-form JSON object). Each field may carry ``quantity(unit, meaning)`` metadata; the unit
and meaning go into the schema's ``description``. A float field declared ``nullable`` holds NaN
in Python (an undefined ratio) and null in JSON; no other float may be non-finite.

A top-level record (a subclass of ``Record``) names its schema (``SCHEMA``) and is written with
``schema_version`` (``SCHEMA_VERSION``) as its first key. ``load`` refuses a file of another
schema version in one line. ``schema(cls)`` is what ``mjflap schema NAME`` prints.
"""
from __future__ import annotations

import dataclasses
import json
import math
import types
import typing
from typing import Any, ClassVar

import numpy as np

from mjflap.errors import InputError

SCHEMA_VERSION = 1
"""The version of every record's layout: raised whenever a field is renamed, removed or changes
meaning (an added optional field keeps it)."""

JSON_SCHEMA_DIALECT = "https://json-schema.org/draft/2020-12/schema"


def quantity(unit: str, meaning: str = "", *, nullable: bool = False, default: Any = dataclasses.MISSING,
             default_factory: Any = dataclasses.MISSING) -> Any:
    """A record field with its unit (``"-"`` for a ratio, ``""`` for a count or a name) and meaning.
    ``nullable``: a float that may be undefined (NaN in Python, null in JSON)."""
    meta = {"unit": unit, "meaning": meaning, "nullable": nullable}
    if default_factory is not dataclasses.MISSING:
        return dataclasses.field(default_factory=default_factory, metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


@dataclasses.dataclass(frozen=True)
class Record:
    """A top-level output record. Subclasses set ``SCHEMA`` (the name ``mjflap schema`` knows it
    by) and ``TITLE`` (one line on what the file is)."""
    SCHEMA: ClassVar[str] = ""
    TITLE: ClassVar[str] = ""


# ---------------------------------------------------------------- to JSON
def to_json(value: Any) -> Any:
    """A record (or any value a record's field may hold) as JSON data: a dataclass as an object of
    its fields in order (a ``Record`` with ``schema_version`` first), arrays and tuples as lists,
    numpy scalars as Python numbers, NaN as null. Raises ValueError on an infinity."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        out = {"schema_version": SCHEMA_VERSION} if isinstance(value, Record) else {}
        for f in dataclasses.fields(value):
            if f.name.startswith("_"):
                continue
            out[f.name] = to_json(getattr(value, f.name))
        return out
    if isinstance(value, dict):
        return {str(k): to_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_json(v) for v in value]
    if isinstance(value, np.ndarray):
        return [to_json(v) for v in value.tolist()]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        if math.isnan(v):
            return None
        if math.isinf(v):
            raise ValueError("an infinite number cannot be written to JSON")
        return v
    return value


def dumps(record: Any, indent: int | None = 2) -> str:
    """The JSON text of ``record`` (``to_json``), ending in a newline: the one way mjflap writes its
    JSON outputs."""
    return json.dumps(to_json(record), indent=indent, allow_nan=False) + "\n"


def other_version(doc: Any) -> str | None:
    """None when the JSON object ``doc`` is of this schema version; else what to say of it
    ("has schema_version 2, made by another mjflap (this one reads 1)", or that it has none)."""
    if not isinstance(doc, dict) or _is_this_version(doc.get("schema_version")):
        return None
    if "schema_version" not in doc:
        return f"has no schema_version, made by an mjflap older than typed records (this one reads {SCHEMA_VERSION})"
    return (f"has schema_version {_short(doc['schema_version'])}, made by another mjflap (this one reads "
            f"{SCHEMA_VERSION})")


def _is_this_version(version: Any) -> bool:
    """Whether ``version`` is this mjflap's schema version: an integer (true and 1.0 are not)."""
    return type(version) is int and version == SCHEMA_VERSION


# ---------------------------------------------------------------- from JSON
def _hints(cls) -> dict:
    return typing.get_type_hints(cls)


def _fail(where: str, message: str):
    raise InputError(f"{where}: {message}")


def _parse(tp, value, where: str, nullable: bool = False):
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if tp is Any:
        return value
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        rest = [a for a in args if a is not type(None)]
        if len(rest) == 1:
            return _parse(rest[0], value, where, nullable)
        for a in rest:
            try:
                return _parse(a, value, where, nullable)
            except InputError:
                continue
        _fail(where, f"{_short(value)} is none of {' | '.join(_type_name(a) for a in args)}")
    if dataclasses.is_dataclass(tp):
        return from_json(tp, value, where)
    if tp is float:
        if value is None and nullable:
            return math.nan
        try:                     # an integer of 400 digits overflows a float: not a number a record holds
            finite = not isinstance(value, bool) and isinstance(value, (int, float)) and math.isfinite(value)
        except OverflowError:
            finite = False
        if not finite:
            _fail(where, f"{_short(value)} is not a finite number")
        return float(value)
    if tp is int:
        # JSON Schema counts 2.0 as an integer; so does the reader
        if isinstance(value, float) and value.is_integer():
            return int(value)
        if isinstance(value, bool) or not isinstance(value, int):
            _fail(where, f"{_short(value)} is not an integer")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            _fail(where, f"{_short(value)} is not true or false")
        return value
    if tp is str:
        if not isinstance(value, str):
            _fail(where, f"{_short(value)} is not a string")
        return value
    if tp is dict or origin is dict:
        if not isinstance(value, dict):
            _fail(where, f"{_short(value)} is not an object")
        if origin is dict:
            return {k: _parse(args[1], v, f"{where}.{k}") for k, v in value.items()}
        return value
    if origin in (list, tuple):
        if not isinstance(value, list):
            _fail(where, f"{_short(value)} is not a list")
        item = args[0] if args else Any
        parsed = [_parse(item, v, f"{where}[{i}]") for i, v in enumerate(value)]
        return tuple(parsed) if origin is tuple else parsed
    raise TypeError(f"records cannot hold a {tp!r} ({where})")


def from_json(cls, data: Any, where: str | None = None):
    """The record ``cls`` from JSON data, every field checked against its type; a ``Record``'s
    ``schema_version`` must be this mjflap's. Raises InputError naming the first field that does not
    fit (``where``, default the class name, prefixes it)."""
    where = where or cls.__name__
    if not isinstance(data, dict):
        _fail(where, f"{_short(data)} is not an object")
    data = dict(data)
    if issubclass(cls, Record):
        if "schema_version" not in data:
            _fail(where, f"no schema_version: not a {cls.SCHEMA} file, or one of an mjflap older than typed "
                         "records (make it again with this one)")
        version = data.pop("schema_version", None)
        if not _is_this_version(version):
            _fail(where, f"schema_version {_short(version)} of {cls.SCHEMA}; this mjflap reads version "
                         f"{SCHEMA_VERSION} (made by another mjflap: read it with that one, or make it again)")
    hints = _hints(cls)
    kwargs = {}
    names = set()
    for f in dataclasses.fields(cls):
        if f.name.startswith("_"):
            continue
        names.add(f.name)
        if f.name not in data:
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                _fail(where, f"field {f.name!r} is missing")
            continue
        kwargs[f.name] = _parse(hints[f.name], data[f.name], f"{where}.{f.name}", f.metadata.get("nullable", False))
    unknown = sorted(set(data) - names)
    if unknown:
        _fail(where, f"unknown field(s) {', '.join(repr(k) for k in unknown[:5])}")
    return cls(**kwargs)


def parses(cls, data: Any) -> bool:
    """Whether ``data`` reads as the record ``cls`` (``from_json`` raises nothing)."""
    try:
        from_json(cls, data)
    except InputError:
        return False
    return True


def checked(record: Any) -> Any:
    """``record`` read back from its own JSON: the same record with every field of its declared type
    (a field built from a dict of the wrong layout raises InputError here, not in the next reader)."""
    return from_json(type(record), to_json(record))


def load(cls, path: str):
    """Read the record ``cls`` from the JSON file ``path``. Raises InputError (one line) for a file
    that is unreadable, not JSON, or not a ``cls`` of this schema version."""
    from mjflap.input_files import read_json_object
    if not (isinstance(cls, type) and dataclasses.is_dataclass(cls)):
        raise InputError(f"records.load: {_short(cls)} is not a record class; give one (e.g. "
                         "mjflap.schemas.record_type(\"run\") for the schema named run)")
    return from_json(cls, read_json_object(path, cls.SCHEMA or cls.__name__), where=path)


# ---------------------------------------------------------------- JSON Schema
def _type_name(tp) -> str:
    return getattr(tp, "__name__", str(tp))


def _schema_of(tp, defs: dict, nullable: bool = False) -> dict:
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if tp is Any:
        return {}
    if origin in (typing.Union, types.UnionType):
        options = [_schema_of(a, defs, nullable) for a in args if a is not type(None)]
        if type(None) in args:
            options.append({"type": "null"})
        return options[0] if len(options) == 1 else {"anyOf": options}
    if dataclasses.is_dataclass(tp):
        name = tp.__name__
        if name not in defs:
            defs[name] = {}                       # reserved first: a record may nest itself
            defs[name] = _object_schema(tp, defs)
        return {"$ref": f"#/$defs/{name}"}
    if tp is float:
        return {"type": ["number", "null"]} if nullable else {"type": "number"}
    if tp is int:
        return {"type": "integer"}
    if tp is bool:
        return {"type": "boolean"}
    if tp is str:
        return {"type": "string"}
    if tp is dict:
        return {"type": "object"}
    if origin is dict:
        return {"type": "object", "additionalProperties": _schema_of(args[1], defs)}
    if origin in (list, tuple):
        item = args[0] if args else Any
        return {"type": "array", "items": _schema_of(item, defs)}
    raise TypeError(f"records cannot hold a {tp!r}")


def _object_schema(cls, defs: dict) -> dict:
    hints = _hints(cls)
    props, required = {}, []
    if issubclass(cls, Record):
        props["schema_version"] = {"const": SCHEMA_VERSION, "description": "the layout's version"}
        required.append("schema_version")
    for f in dataclasses.fields(cls):
        if f.name.startswith("_"):
            continue
        s = dict(_schema_of(hints[f.name], defs, f.metadata.get("nullable", False)))
        unit, meaning = f.metadata.get("unit"), f.metadata.get("meaning")
        text = "; ".join(x for x in (meaning, f"unit: {unit}" if unit else "") if x)
        if text:
            s["description"] = text
        props[f.name] = s
        if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
            required.append(f.name)       # a field with a default may be absent (an older file of this version)
    doc = (cls.__doc__ or "").strip().split("\n\n")[0].replace("\n", " ")
    out = {"type": "object", "properties": props, "required": required, "additionalProperties": False}
    if doc:
        out["description"] = doc
    return out


def schema(cls) -> dict:
    """The JSON Schema (draft 2020-12) of the record ``cls``: every field without a default required,
    no other field allowed, units and meanings in the descriptions."""
    defs: dict = {}
    body = _object_schema(cls, defs)
    out = {"$schema": JSON_SCHEMA_DIALECT, "$id": f"mjflap:{cls.SCHEMA}/v{SCHEMA_VERSION}",
           "title": cls.TITLE or cls.__name__, **body}
    if defs:
        out["$defs"] = defs
    return out


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."
