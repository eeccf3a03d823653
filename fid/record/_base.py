"""What every record of fit.json has: the keys no field declares, and the keys it left out."""

from __future__ import annotations

import dataclasses
import types
from collections.abc import Mapping
from typing import Any, dataclass_transform

__all__ = ["EMPTY", "Record", "empty", "record"]

#: an empty read-only mapping (the default of ``unknown``)
EMPTY: Mapping[str, Any] = types.MappingProxyType({})


def empty() -> Any:
    """A field whose default is :data:`EMPTY` (a mapping the document may leave out)."""
    return dataclasses.field(default_factory=lambda: EMPTY)


@dataclass_transform(kw_only_default=True, frozen_default=True)
def record(cls):
    """A frozen, keyword-only dataclass: fields follow the document's key order, whatever
    their defaults."""
    return dataclasses.dataclass(frozen=True, kw_only=True)(cls)


@record
class Record:
    """The base of fit.json's records.

    Attributes
    ----------
    unknown : Mapping
        The object's keys no field declares (a document written by a newer fid), kept and
        written back.
    absent : frozenset of str
        The keys the document did not have (an older fid, or a key fid writes only in some
        runs: an rls estimate's ``forgetting``): they read as the field's default and are left
        out again when it still holds it. Not compared.
    """

    def __reduce__(self):
        # pickled as its JSON (a read-only mapping does not pickle): fid batch's workers
        from ._convert import from_json, to_json

        return (from_json, (type(self), to_json(self)))

    def to_json(self) -> Any:
        """The record's JSON value (plain dicts and lists: :func:`fid.record._convert.to_json`)."""
        from ._convert import to_json

        return to_json(self)

    unknown: Mapping[str, Any] = dataclasses.field(
        default_factory=lambda: EMPTY, repr=False, compare=True
    )
    absent: frozenset[str] = dataclasses.field(default=frozenset(), repr=False, compare=False)
