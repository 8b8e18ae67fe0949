"""The machinery of typed results (``jaxdsmc.results``): fields with a description, construction that checks
every value against its type, strict JSON data, the null values of what a run could not measure, CSV columns
and JSON Schemas, all derived from the dataclass declarations."""

from __future__ import annotations

import dataclasses
import numbers
import types
import typing
from collections.abc import Iterator, Mapping
from typing import Any, ClassVar


def field(doc: str, *, measured: bool = False, csv: bool | str = False, default: Any = dataclasses.MISSING) -> Any:
    """A result field: ``doc`` becomes its JSON Schema description; ``measured`` fields are null when the run
    cannot give them (``Result.unmeasured``); ``csv`` fields are the CSV columns, in declaration order, then
    those with ``csv="end"`` (columns added after the published ones, so that a reader by position keeps
    working)."""
    meta = {"doc": doc, "measured": measured, "csv": csv}
    return dataclasses.field(default=default, metadata=meta)


class Result(Mapping):
    """Base of the typed results: a frozen dataclass that also reads as the mapping of its JSON keys
    (``r["eta_star"]`` is ``r.eta_star``), so that scripts written for the former dicts keep working.

    Construction checks every value against its declared type (a missing or unknown key, a string where a
    number belongs: ``TypeError`` naming the field). A result with "warnings" is built as its JSON reads:
    ``build`` (and ``replace``) makes every value that is not finite null and says which in one warning
    (``NULLED``), so that the library's result and the command's file hold the same values and warnings."""

    #: The command (or file) whose JSON this is: the name of its schema under docs/schema/.
    SCHEMA: ClassVar[str] = ""

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            _check(getattr(self, f.name), _hints(type(self))[f.name], f"{type(self).__name__}.{f.name}")

    # the mapping of the JSON keys
    def __getitem__(self, key: str) -> Any:
        if key not in _names(type(self)):
            raise KeyError(key)
        return getattr(self, key)

    def __iter__(self) -> Iterator[str]:
        return iter(_names(type(self)))

    def __len__(self) -> int:
        return len(_names(type(self)))

    @classmethod
    def build(cls, data: Mapping) -> Result:
        """The result from its JSON-ready mapping ``data`` (nested mappings become their declared results);
        every declared key must be there unless it has a default, and no other."""
        names = _names(cls)
        required = {f.name for f in dataclasses.fields(cls) if _required(f)}
        missing, unknown = sorted(required - set(data)), sorted(set(data) - set(names))
        if missing or unknown:
            raise TypeError(f"{cls.__name__}: missing keys {missing}, unknown keys {unknown}")
        hints = _hints(cls)
        if "warnings" in names:
            data = _nulls_noted(data)
        return cls(**{k: _convert(v, hints[k]) for k, v in data.items()})

    @classmethod
    def read(cls, data: Mapping) -> Result:
        """``build`` for a file that an earlier layout may have written: a declared key it lacks is null where
        its type allows null (a value added to the results later); any other difference still fails."""
        hints = _hints(cls)
        absent = {
            f.name: None
            for f in dataclasses.fields(cls)
            if f.name not in data and _is_union(hints[f.name]) and type(None) in typing.get_args(hints[f.name])
        }
        return cls.build({**absent, **data})

    @classmethod
    def unmeasured(cls) -> dict[str, None]:
        """Every measured key of this result, null: what a run that cannot measure them reports."""
        return {f.name: None for f in dataclasses.fields(cls) if f.metadata.get("measured")}

    @classmethod
    def csv_columns(cls) -> tuple[str, ...]:
        """The CSV columns of this result, in declaration order."""
        fields = dataclasses.fields(cls)
        return tuple(f.name for f in fields if f.metadata.get("csv") is True) + tuple(
            f.name for f in fields if f.metadata.get("csv") == "end"
        )

    @classmethod
    def csv_text(cls, rows) -> str:
        """The CSV file of ``rows`` (results or their strict JSON data): the ``csv_columns``, numbers with six
        significant digits, null as an empty cell (all cells are numbers: no quoting, so no csv module)."""
        keys = cls.csv_columns()
        lines = [",".join(keys)] + [",".join("" if r[k] is None else f"{r[k]:.6g}" for k in keys) for r in rows]
        return "\n".join(lines) + "\n"

    def replace(self, **changes) -> Result:
        """A copy with ``changes``, built as by ``build`` (checked, values that are not finite made null)."""
        return type(self).build({**self.to_data(), **changes})

    def to_data(self) -> dict:
        """The JSON-ready dict of this result (nested results as dicts, in declaration order)."""
        return {f.name: _data(getattr(self, f.name)) for f in dataclasses.fields(self)}

    @classmethod
    def json_schema(cls) -> dict:
        """The JSON Schema (draft 2020-12) of this result's file, with the versions every file carries."""
        from jaxdsmc import _io

        body = _object_schema(cls)
        versions = {
            "schema_version": {"const": _io.SCHEMA_VERSION, "description": "the layout version of the result files"},
            "jaxdsmc_version": {"type": "string", "description": "the version of jaxdsmc that wrote the file"},
        }
        body["properties"] = versions | body["properties"]
        body["required"] = [*versions, *body["required"]]
        return {"$schema": "https://json-schema.org/draft/2020-12/schema", "title": cls.SCHEMA or cls.__name__, **body}


#: The warning of a result whose values that are not finite (NaN, infinite) were made null, after their count.
NULLED = "values that could not be measured are null: "


def _nulls_noted(data: Mapping) -> dict:
    """``data`` as strict JSON data (``jaxdsmc._io.to_strict``: NumPy values plain, every value that is not
    finite None), one more warning saying which values it made null (``NULLED``; none if none: an earlier
    build's note stays, and its values are already null)."""
    from jaxdsmc import _io

    if not isinstance(data["warnings"], (list, tuple)):
        return dict(data)  # not a list: the type check says so
    nulled: list[str] = []
    out = _io.to_strict({k: v for k, v in data.items() if k != "warnings"}, nulled=nulled)
    warnings = list(data["warnings"])
    if nulled:
        shown = ", ".join(nulled[:5]) + (f" and {len(nulled) - 5} more" if len(nulled) > 5 else "")
        warnings.append(f"{len(nulled)} {NULLED}{shown}")
    return {**out, "warnings": warnings}


def _required(f: dataclasses.Field) -> bool:
    return f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING


_HINTS: dict[type, dict[str, Any]] = {}


def _hints(cls: type) -> dict[str, Any]:
    if cls not in _HINTS:
        _HINTS[cls] = typing.get_type_hints(cls)
    return _HINTS[cls]


def _names(cls: type) -> tuple[str, ...]:
    return tuple(f.name for f in dataclasses.fields(cls))


def _args(hint) -> tuple:
    return typing.get_args(hint)


def _is_union(hint) -> bool:
    return typing.get_origin(hint) in (typing.Union, types.UnionType)


def _check(value, hint, where: str) -> None:
    """Raise TypeError unless ``value`` is of the type ``hint`` (float takes any real number but bool)."""
    if hint is Any:
        return
    if _is_union(hint):
        for h in _args(hint):
            try:
                return _check(value, h, where)
            except TypeError:
                continue
        raise TypeError(f"{where}: {value!r:.60} is none of {hint}")
    origin = typing.get_origin(hint)
    if hint is type(None):
        ok = value is None
    elif hint is float:
        ok = isinstance(value, numbers.Real) and not isinstance(value, bool)
    elif hint is int:
        ok = isinstance(value, numbers.Integral) and not isinstance(value, bool)
    elif hint in (bool, str):
        ok = isinstance(value, hint)
    elif origin is list:
        if not isinstance(value, (list, tuple)):
            raise TypeError(f"{where}: expected a list, got {type(value).__name__}")
        for i, v in enumerate(value):
            _check(v, _args(hint)[0], f"{where}[{i}]")
        return
    elif origin is dict:
        if not isinstance(value, Mapping):
            raise TypeError(f"{where}: expected a mapping, got {type(value).__name__}")
        for k, v in value.items():
            _check(v, _args(hint)[1], f"{where}.{k}")
        return
    elif isinstance(hint, type) and issubclass(hint, Result):
        ok = isinstance(value, hint)
    else:
        raise TypeError(f"{where}: unsupported type {hint}")
    if not ok:
        got = f"{type(value).__name__} {value!r:.60}"
        raise TypeError(f"{where}: expected {getattr(hint, '__name__', hint)}, got {got}")


def _convert(value, hint):
    """``value`` with the mappings that the type ``hint`` declares as results built as such (of a union of
    results, the first that builds; none: the TypeError of each)."""
    if isinstance(value, Mapping) and not isinstance(value, Result):
        failed: list[TypeError] = []
        for h in _args(hint) if _is_union(hint) else (hint,):
            if isinstance(h, type) and issubclass(h, Result):
                try:
                    return h.build(value)
                except TypeError as exc:
                    failed.append(exc)
                    continue
            if typing.get_origin(h) is dict:
                return {k: _convert(v, _args(h)[1]) for k, v in value.items()}
        if len(failed) == 1:
            raise failed[0]
        if failed:
            raise TypeError("; or ".join(str(e) for e in failed))
    if isinstance(value, (list, tuple)):
        for h in _args(hint) if _is_union(hint) else (hint,):
            if typing.get_origin(h) is list:
                return [_convert(v, _args(h)[0]) for v in value]
    return value


def _data(value):
    if isinstance(value, Result):
        return value.to_data()
    if isinstance(value, Mapping):
        return {k: _data(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_data(v) for v in value]
    return value


def _object_schema(cls: type[Result]) -> dict:
    hints = _hints(cls)
    props = {}
    for f in dataclasses.fields(cls):
        props[f.name] = _schema(hints[f.name]) | {"description": f.metadata["doc"]}
    doc = (cls.__doc__ or "").strip().split("\n\n")[0].replace("\n", " ")
    return {
        "description": doc,
        "type": "object",
        "properties": props,
        "required": list(props),
        "additionalProperties": False,
    }


def _schema(hint) -> dict:
    """The JSON Schema of a type hint."""
    if hint is Any:
        return {}
    if _is_union(hint):
        return {"anyOf": [_schema(h) for h in _args(hint)]}
    origin = typing.get_origin(hint)
    simple = {type(None): "null", float: "number", int: "integer", bool: "boolean", str: "string"}
    if hint in simple:
        return {"type": simple[hint]}
    if origin is list:
        return {"type": "array", "items": _schema(_args(hint)[0])}
    if origin is dict:
        return {"type": "object", "additionalProperties": _schema(_args(hint)[1])}
    if isinstance(hint, type) and issubclass(hint, Result):
        return _object_schema(hint)
    raise TypeError(f"no JSON Schema for {hint}")
