"""A small JSON Schema validator for the subset ``fit.schema.json`` and
``pipelines/pipeline.schema.json`` use.

Keywords: ``type`` (one or a list; a bool is not a number or an integer, as in JSON Schema),
``const``, ``enum``, ``minimum``, ``exclusiveMinimum``, ``maximum``, ``exclusiveMaximum``,
``required``, ``properties``, ``additionalProperties`` (a schema, or false), ``items``,
``minItems``, ``maxItems``, ``maxLength``, ``pattern`` and local ``$ref`` (``#/$defs/NAME``, ``#``).
Written here
rather than depending on ``jsonschema`` (and its three dependencies) for two documents: the
subset is small, and an error names the path of the first value that does not fit, e.g.
``estimates.ls.a[1] must be a number or null, got a string``.
"""

from __future__ import annotations

import json
from functools import cache
from pathlib import Path

__all__ = ["fit_schema", "first_violation"]

_NAMES = {
    "object": "an object",
    "array": "an array",
    "string": "a string",
    "number": "a number",
    "integer": "an integer",
    "boolean": "true or false",
    "null": "null",
}


@cache
def fit_schema() -> dict:
    """fid.fit/1's schema (fid/io/fit.schema.json)."""
    return json.loads((Path(__file__).with_name("fit.schema.json")).read_text())


def first_violation(value, schema: dict, root: dict | None = None, where: str = "") -> str | None:
    """None when ``value`` fits ``schema``, else one line naming the first value that does not."""
    root = schema if root is None else root
    if "$ref" in schema:
        if schema["$ref"] == "#":  # the whole document again (a joint run's logs)
            return first_violation(value, root, root, where)
        name = schema["$ref"].removeprefix("#/$defs/")
        return first_violation(value, root["$defs"][name], root, where)
    at = where or "the document"
    if "type" in schema:
        types = schema["type"] if isinstance(schema["type"], list) else [schema["type"]]
        if not any(_is(value, t) for t in types):
            want = " or ".join(_NAMES[t] for t in types)
            return f"{at} must be {want}, got {_kind(value)}"
    if "const" in schema and value != schema["const"]:
        return f"{at} must be {schema['const']!r}, got {_shown(value)}"
    if "enum" in schema and value not in schema["enum"]:
        return f"{at} must be one of {', '.join(map(str, schema['enum']))}, got {_shown(value)}"
    if _is(value, "number"):
        if "minimum" in schema and value < schema["minimum"]:
            return f"{at} must be at least {schema['minimum']}, got {value!r}"
        if "exclusiveMinimum" in schema and value <= schema["exclusiveMinimum"]:
            return f"{at} must be above {schema['exclusiveMinimum']}, got {value!r}"
        if "maximum" in schema and value > schema["maximum"]:
            return f"{at} must be at most {schema['maximum']}, got {value!r}"
        if "exclusiveMaximum" in schema and value >= schema["exclusiveMaximum"]:
            return f"{at} must be below {schema['exclusiveMaximum']}, got {value!r}"
    if isinstance(value, str) and "maxLength" in schema and len(value) > schema["maxLength"]:
        return f"{at} has {len(value)} characters; at most {schema['maxLength']} allowed"
    if isinstance(value, str) and "pattern" in schema:  # JSON Schema's: a search, unanchored
        import re

        if re.search(schema["pattern"], value) is None:
            return f"{at} must match {schema['pattern']}, got {_shown(value)}"
    if isinstance(value, dict):
        props = schema.get("properties", {})
        extra = schema.get("additionalProperties")
        for k, v in value.items():
            if extra is False and k not in props:
                return f"{where + '.' if where else ''}{k} is not a known key"
            sub = props.get(k, extra if isinstance(extra, dict) else None)
            if sub is not None:
                bad = first_violation(v, sub, root, f"{where}.{k}" if where else str(k))
                if bad:
                    return bad
        missing = [k for k in schema.get("required", ()) if k not in value]
        if missing:  # after the values present, so a wrong "schema" is named first
            return f"{at} lacks {', '.join(repr(k) for k in missing)}"
    if isinstance(value, list):
        if "maxItems" in schema and len(value) > schema["maxItems"]:
            return f"{at} has {len(value)} items; at most {schema['maxItems']} allowed"
        if "minItems" in schema and len(value) < schema["minItems"]:
            return f"{at} has {len(value)} items; at least {schema['minItems']} needed"
        if "items" in schema:
            for i, v in enumerate(value):
                bad = first_violation(v, schema["items"], root, f"{where}[{i}]")
                if bad:
                    return bad
    return None


def _is(value, t: str) -> bool:
    if t == "null":
        return value is None
    if t == "boolean":
        return isinstance(value, bool)
    if t == "integer":
        return isinstance(value, int) and not isinstance(value, bool)
    if t == "number":
        return isinstance(value, (int, float)) and not isinstance(value, bool)
    if t == "string":
        return isinstance(value, str)
    if t == "array":
        return isinstance(value, list)
    return isinstance(value, dict)


def _kind(value) -> str:
    for t in ("null", "boolean", "integer", "number", "string", "array", "object"):
        if _is(value, t):
            return _NAMES[t]
    return type(value).__name__  # pragma: no cover - json gives only the types above


def _shown(value) -> str:
    text = json.dumps(value)
    return text if len(text) <= 40 else text[:40] + "…"
