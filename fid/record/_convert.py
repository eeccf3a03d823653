"""JSON ↔ the record's frozen dataclasses, driven by their type hints.

One rule each way, so fit.json and :class:`~fid.record.FitRecord` cannot drift:

* **reading** (:func:`from_json`): every key of a JSON object becomes the field of the same name;
  lists become tuples and objects read-only mappings; an absent key takes the field's default
  and is named in the record's ``absent`` (a document written by an older fid, or a key fid
  writes only in some runs); a value of the wrong type raises :class:`~fid.errors.DataError`
  naming its path (``estimates.ls.a[1]: expected a number, found 'x'``). A key no field
  declares is kept in the record's ``unknown`` (a document written by a newer fid).
* **writing** (:func:`to_json`): fields in declaration order, tuples as lists, ``unknown``'s keys
  after them; a key of ``absent`` is left out while its field still holds the default.

So ``to_json(from_json(cls, doc)) == doc`` for every document fid writes, key order included
(tests/unit/test_fit_record.py).
"""

from __future__ import annotations

import dataclasses
import functools
import types
import typing
from collections.abc import Mapping
from typing import Any, TypeVar, Union, get_args, get_origin, get_type_hints

from ..errors import DataError

__all__ = ["from_json", "to_json"]

T = TypeVar("T")


@functools.cache
def _fields(cls) -> tuple[tuple[str, Any, Any], ...]:
    """(name, type hint, default) of each field of ``cls`` but ``unknown`` and ``absent``."""
    hints = get_type_hints(cls)
    out = []
    for f in dataclasses.fields(cls):
        if f.name in ("unknown", "absent"):
            continue
        if f.default is not dataclasses.MISSING:
            default = f.default
        elif f.default_factory is not dataclasses.MISSING:
            default = f.default_factory()
        else:
            default = dataclasses.MISSING
        out.append((f.name, hints[f.name], default))
    return tuple(out)


def _describe(v) -> str:
    if isinstance(v, Mapping):
        return "an object"
    if isinstance(v, list):
        return "a list"
    text = repr(v)
    return text if len(text) <= 40 else text[:37] + "…"


def _bad(where: str, expected: str, v) -> DataError:
    return DataError(f"fit.json {where}: expected {expected}, found {_describe(v)}")


def from_json(cls: type[T], doc, where: str = "") -> T:
    """The record ``cls`` of the JSON object ``doc`` (see the module).

    Raises
    ------
    DataError
        A value has the wrong type (its path named), or a required key is absent.
    """
    if not isinstance(doc, Mapping):
        raise _bad(where or "document", "an object", doc)
    kwargs: dict[str, Any] = {}
    absent: list[str] = []
    for name, hint, default in _fields(cls):  # type: ignore[arg-type]
        path = f"{where}.{name}" if where else name
        if name not in doc:
            if default is dataclasses.MISSING:
                raise DataError(f"fit.json {path}: required, but absent")
            absent.append(name)
            continue
        kwargs[name] = _value(hint, doc[name], path)
    names = _names(cls)  # type: ignore[arg-type]
    unknown = {k: _frozen(v) for k, v in doc.items() if k not in names}
    if unknown:
        kwargs["unknown"] = types.MappingProxyType(unknown)
    if absent:
        kwargs["absent"] = frozenset(absent)
    return cls(**kwargs)


@functools.cache
def _names(cls) -> frozenset[str]:
    return frozenset(name for name, _, _ in _fields(cls))


def _value(hint, v, where: str):
    """``v`` read as the type ``hint``."""
    origin = get_origin(hint)
    if origin in (Union, types.UnionType):
        args = get_args(hint)
        if v is None and type(None) in args:
            return None
        rest = [a for a in args if a is not type(None)]
        if len(rest) == 1:
            return _value(rest[0], v, where)
        for a in rest:  # a union of scalars (str | float): the first that takes v
            try:
                return _value(a, v, where)
            except DataError:
                continue
        raise _bad(where, " or ".join(_name(a) for a in rest), v)
    if hint is Any:
        return _frozen(v)
    if origin is tuple:
        if not isinstance(v, list):
            raise _bad(where, "a list", v)
        args = get_args(hint)
        if len(args) != 2 or args[1] is not Ellipsis:
            raise TypeError(f"{where}: a record holds tuple[X, ...] only, not {hint!r}")
        return tuple(_value(args[0], x, f"{where}[{i}]") for i, x in enumerate(v))
    if origin in (dict, Mapping, typing.Mapping):
        if not isinstance(v, Mapping):
            raise _bad(where, "an object", v)
        _, vt = get_args(hint)
        return types.MappingProxyType({k: _value(vt, x, f"{where}.{k}") for k, x in v.items()})
    if dataclasses.is_dataclass(hint):
        return from_json(hint, v, where)  # type: ignore[arg-type]
    if hint is bool:
        if isinstance(v, bool):
            return v
        raise _bad(where, "true or false", v)
    if hint is int:
        if isinstance(v, int) and not isinstance(v, bool):
            return v
        raise _bad(where, "an integer", v)
    if hint is float:
        # an integer stays an int: fit.json is written back as it was read
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            return v
        raise _bad(where, "a number", v)
    if hint is str:
        if isinstance(v, str):
            return v
        raise _bad(where, "a string", v)
    raise TypeError(f"{where}: no JSON reading for the type {hint!r}")  # a bug in the record


def _name(hint) -> str:
    return {bool: "true or false", int: "an integer", float: "a number", str: "a string"}.get(
        hint, getattr(hint, "__name__", str(hint))
    )


def _frozen(v):
    """A JSON value kept as it is (``Any``), with its lists as tuples and objects read-only."""
    if isinstance(v, list):
        return tuple(_frozen(x) for x in v)
    if isinstance(v, Mapping):
        return types.MappingProxyType({k: _frozen(x) for k, x in v.items()})
    return v


def to_json(obj) -> Any:
    """The JSON value of a record, a tuple, a mapping or a scalar (see the module)."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        out: dict[str, Any] = {}
        absent: frozenset[str] = getattr(obj, "absent", frozenset())
        for name, _, default in _fields(type(obj)):
            v = getattr(obj, name)
            if name in absent and v == default:  # left out as it was read
                continue
            out[name] = to_json(v)
        out.update({k: to_json(v) for k, v in getattr(obj, "unknown", {}).items()})
        return out
    if isinstance(obj, (tuple, list)):
        return [to_json(x) for x in obj]
    if isinstance(obj, Mapping):
        return {k: to_json(v) for k, v in obj.items()}
    return obj
