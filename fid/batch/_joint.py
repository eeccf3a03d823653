"""``fid batch --joint``: one model per group of logs (a unit, or all of them), fitted jointly
beside the per-log runs (docs/batch.md, docs/joint.md)."""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import PurePath

__all__ = ["JOINT_DIR", "Group", "joint_groups"]

#: the folder of the joint runs inside OUT: ``OUT/joint/<group>/``
JOINT_DIR = "joint"


@dataclass(frozen=True)
class Group:
    """One joint run of a batch.

    Attributes
    ----------
    path : tuple of str
        Its logs (absolute), in the batch's order.
    name : str
        Its run name: ``OUT/joint/<name>/`` (the unit, or ``all``).
    """

    path: tuple[str, ...]
    name: str


def _safe(unit: str) -> str:
    """A unit as a folder name: what is not a letter, digit, ``.``, ``_`` or ``-`` becomes _."""
    name = re.sub(r"[^A-Za-z0-9._-]", "_", unit)
    return "_" + name[1:] if name.startswith(".") else name


def joint_groups(found, unit_pattern: str | None) -> tuple[list[Group], list[str]]:
    """The groups of ``found`` (fid.batch's logs) fitted jointly, and what was left out.

    With ``unit_pattern`` (``--unit-pattern``, its group ``unit`` or whole match in the file
    name, else in the run name) one group per unit; without it one group of every log. A group
    of one log is not a joint fit (that log's own run is its model), nor is a log whose name
    names no unit.

    Parameters
    ----------
    found : list of fid.batch.Log
        The logs.
    unit_pattern : str or None
        The regular expression of a log's unit.

    Returns
    -------
    list of Group, list of str
        The groups, in order of their first log; a note per log or group left out.
    """
    from ..fleet._table import _compile, _match

    urx = _compile(unit_pattern, "unit", "--unit-pattern")
    members: dict[str, list[str]] = {}
    notes = []
    for lg in found:
        unit = "all" if urx is None else (_match(urx, PurePath(lg.path).name)
                                          or _match(urx, lg.name))  # fmt: skip
        if unit is None:
            notes.append(f"{lg.name}: its name matches no unit of --unit-pattern; not pooled")
            continue
        members.setdefault(_safe(unit), []).append(lg.path)
    groups = []
    for name, paths in members.items():
        if len(paths) < 2:
            notes.append(f"unit {name}: one log; its own run is its model")
            continue
        groups.append(Group(tuple(paths), name))
    return groups, notes
