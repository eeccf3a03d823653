"""The fast path: rerun-sdk's Rust MCAP reader (``rerun.chunk.McapReader``).

rerun 0.41 decodes ROS 2 CDR and protobuf messages itself (decoders ``ros2_reflection`` and
``protobuf``: an Arrow struct column per topic, ``<package>.msg.<Type>:message``, with
``message_log_time`` and ``message_publish_time`` timelines as ``timestamp[ns]``); for JSON it
hands back each message's bytes (decoder ``raw``), which are parsed here in one go by pyarrow's
JSON reader with an explicit schema of just the wanted fields: no Python runs per message.

It is used only where it gives exactly what the Python reader gives: the field is resolved with
the same code on the same first message, and anything unusual — a file without statistics, a
count that differs from them, repeated log times (whose order could differ), nulls, a value
pyarrow will not take as the schema's type, an encoding other than these three, a chunk that
fails (or has no) CRC, see :mod:`fid.io._mcap_verify` — raises
:class:`Unsupported`, and ``load_mcap(reader="auto")`` then uses the Python reader (which also
gives the canonical error for bad input).
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

import numpy as np

from ._mcap_decode import header_stamp_paths, parse_path, resolve_field
from ._mcap_read import Request, Series

__all__ = ["Unsupported", "read_rerun"]


class Unsupported(Exception):
    """The rerun reader cannot (or cannot be trusted to) read this; the message says why."""


def _reader_class():
    try:
        quiet = "RUST_LOG" not in os.environ
        if quiet:  # rerun logs warnings (e.g. schemaless channels) to stderr
            os.environ["RUST_LOG"] = "error"
        try:
            from rerun.chunk import McapReader
        finally:
            if quiet:
                os.environ.pop("RUST_LOG", None)
    except ImportError:
        raise Unsupported("rerun-sdk is not installed") from None
    return McapReader


def read_rerun(path: Path, requests: list[Request], *, header: bool) -> list[Series]:
    """The series for ``requests``, read by rerun (or :class:`Unsupported`)."""
    from ._mcap_verify import verify_mcap

    damage = verify_mcap(path)  # rerun neither stops on bad CRCs nor always on bad chunks
    if damage is not None:
        raise Unsupported(damage)
    McapReader = _reader_class()
    try:
        info = McapReader(str(path)).info()
    except Exception as exc:  # rerun raises ValueError for a missing/corrupt summary, …
        raise Unsupported(_line(exc)) from None
    if not info.statistics_present:
        raise Unsupported("the file has no statistics to check the messages read against")
    by_topic: dict[str, list] = {}
    for ch in info.channels:
        by_topic.setdefault(ch.topic, []).append(ch)
    groups: dict[str, list[str]] = {}
    for req in requests:
        chans = by_topic.get(req.topic)
        if not chans:
            raise Unsupported(f"topic {req.topic!r} not in {path.name}")
        kinds = {_decoder_for(ch) for ch in chans}
        if len(kinds) != 1:
            raise Unsupported(f"topic {req.topic!r} mixes encodings")
        groups.setdefault(kinds.pop(), []).append(req.topic)
    columns: dict[str, dict] = {}
    for decoder, topics in groups.items():
        columns.update(_stream(McapReader, path, decoder, sorted(set(topics))))
    out = []
    for req in requests:
        expected = sum(ch.message_count or 0 for ch in by_topic[req.topic])
        cols = columns.get(req.topic)
        n = 0 if cols is None else len(cols["log"])
        if cols is None or n != expected or n == 0:
            raise Unsupported(f"read {n} of the {expected} messages of {req.topic!r}")
        chans = by_topic[req.topic]
        out.append(_series(req, cols, chans, header, path.name))
    return out


def _decoder_for(ch) -> str:
    enc, schema = ch.message_encoding, ch.schema
    if enc == "json":
        return "raw"
    if enc == "cdr" and schema is not None and schema.encoding == "ros2msg":
        return "ros2_reflection"
    if enc == "protobuf" and schema is not None and schema.encoding == "protobuf":
        return "protobuf"
    raise Unsupported(f"message encoding {enc!r} of {ch.topic!r} is read by the Python reader")


def _stream(McapReader, path: Path, decoder: str, topics: list[str]) -> dict[str, dict]:
    import pyarrow as pa

    regex = [f"^{re.escape(t)}$" for t in topics]
    reader = McapReader(str(path), decoders=[decoder, "schema"], include_topic_regex=regex)
    entity_topic: dict[str, str] = {}
    parts: dict[str, dict[str, list]] = {}
    try:
        for chunk in reader.stream():
            rb = chunk.to_record_batch()
            names = rb.schema.names
            if "McapChannel:topic" in names:
                for row in rb.column("McapChannel:topic").to_pylist():
                    if row:
                        entity_topic[chunk.entity_path] = row[0]
                continue
            if "message_log_time" not in names:
                continue
            data = [n for n in names if n == "McapMessage:data" or n.endswith(":message")]
            if len(data) != 1:
                raise Unsupported(f"rerun gave no decoded column for {chunk.entity_path!r}")
            p = parts.setdefault(chunk.entity_path, {"log": [], "pub": [], "data": []})
            p["log"].append(rb.column("message_log_time"))
            p["pub"].append(rb.column("message_publish_time"))
            p["data"].append(rb.column(data[0]))
    except Unsupported:
        raise
    except Exception as exc:
        raise Unsupported(_line(exc)) from None
    out = {}
    for entity, p in parts.items():
        topic = entity_topic.get(entity)
        if topic is None or topic not in topics:
            raise Unsupported(f"cannot tell which topic rerun's entity {entity!r} is")
        if topic in out:
            raise Unsupported(f"topic {topic!r} came as more than one entity")
        out[topic] = {
            "log": _ns(pa.chunked_array(p["log"])),
            "pub": _ns(pa.chunked_array(p["pub"])),
            "data": pa.chunked_array(p["data"]).combine_chunks(),
            "decoder": decoder,
        }
    return out


def _ns(col) -> np.ndarray:
    import pyarrow as pa

    if col.null_count:
        raise Unsupported("rerun gave null times")
    return col.cast(pa.int64()).to_numpy()


def _series(req: Request, cols: dict, chans: list, header: bool, where: str) -> Series:
    import pyarrow.compute as pc

    log, pub, data = cols["log"], cols["pub"], cols["data"]
    if np.any(np.diff(np.sort(log)) == 0):
        raise Unsupported(f"{req.topic!r} has repeated log times (their order may differ)")
    if data.null_count or pc.min(pc.list_value_length(data)).as_py() != 1:
        raise Unsupported(f"rerun gave other than one message per row for {req.topic!r}")
    rows = pc.list_flatten(data)
    first = int(np.argsort(log, kind="stable")[0])
    json_rows = cols["decoder"] == "raw"
    if json_rows:
        probe = _json_probe(rows, first)
    else:
        probe = rows[first].as_py()
    try:
        field = resolve_field(req.topic, req.field, probe, where)
    except Exception as exc:  # the Python reader gives the canonical error
        raise Unsupported(_line(exc)) from None
    stamp = header_stamp_paths(probe) if header else None
    if header and stamp is None:
        raise Unsupported(f"{req.topic!r} has no header stamp")
    wanted = [field, *(stamp or ())]
    if json_rows:
        rows = _parse_json(rows, wanted)
    leaves = [_leaf(rows, p) for p in wanted]
    values = _to_numpy(leaves[0], "float64")
    hdr = None
    if header:
        hdr = _to_numpy(leaves[1], "int64") * 1_000_000_000 + _to_numpy(leaves[2], "int64")
    schema = chans[0].schema
    return Series(
        topic=req.topic,
        field=field,
        encoding=", ".join(sorted({ch.message_encoding for ch in chans})),
        schema=schema.name if schema is not None else None,
        log_ns=log,
        pub_ns=pub,
        hdr_ns=hdr,
        values=values,
    )


def _binary_parts(rows):
    """(relative offsets, bytes) of a list<uint8> array: each row one message."""
    offs = rows.offsets.to_numpy()
    vals = rows.values.to_numpy(zero_copy_only=False)
    return offs - offs[0], vals[offs[0] : offs[-1]]


def _json_probe(rows, i: int):
    offs, vals = _binary_parts(rows)
    try:
        return json.loads(vals[offs[i] : offs[i + 1]].tobytes())
    except ValueError as exc:
        raise Unsupported(f"first message is not JSON: {_line(exc)}") from None


def _parse_json(rows, paths: list[str]):
    """Parse all messages at once (newline-delimited JSON) keeping only ``paths``."""
    import pyarrow as pa
    import pyarrow.json as pj

    offs, vals = _binary_parts(rows)
    vals = vals.copy()
    vals[(vals == 10) | (vals == 13)] = 32  # raw newlines in JSON can only be whitespace
    ndjson = np.insert(vals, offs[1:], 10)
    schema = _arrow_schema(paths)
    try:
        table = pj.read_json(
            pa.BufferReader(pa.py_buffer(ndjson)),
            read_options=pj.ReadOptions(block_size=1 << 24),
            parse_options=pj.ParseOptions(
                explicit_schema=schema, unexpected_field_behavior="ignore"
            ),
        )
    except Exception as exc:  # pyarrow.lib.ArrowInvalid for values of another type, …
        raise Unsupported(f"pyarrow cannot parse the JSON messages: {_line(exc)}") from None
    if table.num_rows != len(offs) - 1:
        raise Unsupported("pyarrow parsed a different number of JSON messages")
    return pa.StructArray.from_arrays(
        [c.combine_chunks() for c in table.columns], names=table.column_names
    )


def _arrow_schema(paths: list[str]):
    """An explicit schema holding just ``paths``: the value as float64, stamps as int64."""
    import pyarrow as pa

    tree: dict = {}
    for j, p in enumerate(paths):
        node, steps = tree, parse_path(p)
        for n, (kind, k) in enumerate(steps):
            last = n == len(steps) - 1
            key = ("idx", None) if kind == "idx" else ("key", k)
            if last:
                node[key] = pa.float64() if j == 0 else pa.int64()
            else:
                node = node.setdefault(key, {})
                if not isinstance(node, dict):
                    raise Unsupported(f"field {p!r} conflicts with another")

    def build(node) -> pa.DataType:
        if not isinstance(node, dict):
            return node
        if ("idx", None) in node:
            if len(node) != 1:
                raise Unsupported("a field is both a list and a record")
            return pa.list_(build(node[("idx", None)]))
        return pa.struct([pa.field(k, build(v)) for (_, k), v in node.items()])

    return pa.schema(build(tree))


def _leaf(arr, path: str):
    import pyarrow.compute as pc

    try:
        for kind, k in parse_path(path):
            if arr.null_count:
                raise Unsupported(f"nulls on the way to {path!r}")
            arr = pc.list_element(arr, k) if kind == "idx" else pc.struct_field(arr, [k])
    except Unsupported:
        raise
    except Exception as exc:  # index out of bounds, a field of another type, …
        raise Unsupported(f"cannot take {path!r}: {_line(exc)}") from None
    if arr.null_count:
        raise Unsupported(f"{path!r} is missing in some messages")
    return arr


def _to_numpy(arr, dtype: str) -> np.ndarray:
    import pyarrow as pa
    import pyarrow.types as pt

    t = arr.type
    if dtype == "int64":
        if not pt.is_integer(t):
            raise Unsupported(f"a header stamp field has type {t}")
        return arr.cast(pa.int64()).to_numpy(zero_copy_only=False)
    if not (pt.is_integer(t) or pt.is_floating(t) or pt.is_boolean(t)):
        raise Unsupported(f"the field has type {t}")
    return arr.cast(pa.float64(), safe=False).to_numpy(zero_copy_only=False)


def _line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return text[:160] if text else type(exc).__name__
