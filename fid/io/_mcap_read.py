"""Reading numeric series out of MCAP topics with the pure-Python reader (the reference).

A :class:`Series` holds one topic's field with its log, publish and (optionally) header-stamp
times as exact integer nanoseconds, in the order the reader met the messages; :mod:`fid.io._mcap`
orders, checks and aligns them.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import DataError
from ._mcap_decode import (
    Unsupported,
    compile_getter,
    header_stamp_paths,
    make_decoder,
    resolve_field,
)
from ._mcap_scan import Scan

__all__ = ["Request", "Series", "read_python", "missing_topic", "as_float"]

_BLOCK = 1 << 16  # messages decoded at a time (bounds the memory of decoded objects)
_NUMBER_TYPES = (bool, int, float, np.integer, np.floating)


@dataclass(frozen=True)
class Request:
    """One signal to read: topic and field (None: the topic's one numeric field)."""

    topic: str
    field: str | None


@dataclass
class Series:
    topic: str
    field: str
    encoding: str
    schema: str | None
    log_ns: np.ndarray  # int64, reader order
    pub_ns: np.ndarray
    hdr_ns: np.ndarray | None
    values: np.ndarray  # float64


def missing_topic(topic: str, where: str, topics) -> DataError:
    found = ", ".join(sorted(set(topics))) or "no topics"
    return DataError(f"topic {topic!r} not in {where}; found: {found}")


def as_int64(values: list, what: str) -> np.ndarray:
    try:
        return np.array(values, dtype=np.int64)
    except OverflowError:
        raise DataError(f"{what} do not fit in signed 64-bit nanoseconds") from None


def as_float(values: list, topic: str, field: str, log_ns, where: str) -> np.ndarray:
    """float64 array of decoded field values; DataError naming the first non-number."""
    kinds = set(map(type, values))
    if all(issubclass(k, _NUMBER_TYPES) for k in kinds):
        return np.array(values, dtype=float)
    for i, v in enumerate(values):
        if not isinstance(v, _NUMBER_TYPES):
            shown = repr(v) if not isinstance(v, (bytes, list, tuple)) else type(v).__name__
            raise DataError(
                f"field {field!r} of topic {topic!r} in {where} is not numeric in message "
                f"{i + 1} (log time {int(log_ns[i])} ns): it holds {shown[:40]}"
            )
    raise AssertionError("unreachable")  # pragma: no cover


def read_python(path: Path, requests: list[Request], *, header: bool, recover: bool):
    """The series for ``requests`` (one per request) and the scan (for notes)."""
    topics = {r.topic for r in requests}
    where = path.name
    scan = Scan(path, recover=recover)
    chan_topic: dict[int, str | None] = {}
    raw: dict[str, tuple[list, list, list, list]] = {t: ([], [], [], []) for t in topics}
    orphans: dict[int, list] = {}  # messages met before their channel (a damaged file)
    for m in scan.messages():
        cid = m.channel_id
        try:
            topic = chan_topic[cid]
        except KeyError:  # the first message of this channel
            ch = scan.channels.get(cid)
            if ch is None:
                orphans.setdefault(cid, []).append(m)
                continue
            topic = chan_topic[cid] = ch.topic if ch.topic in topics else None
        if topic is None:
            continue
        cids, logs, pubs, datas = raw[topic]
        cids.append(cid)
        logs.append(m.log_time)
        pubs.append(m.publish_time)
        datas.append(m.data)
    scan.raise_unless_recovering()
    for cid, msgs in orphans.items():  # channels the summary declared after all
        ch = scan.channels.get(cid)
        if ch is not None and ch.topic in topics:
            cids, logs, pubs, datas = raw[ch.topic]
            for m in msgs:
                cids.append(cid)
                logs.append(m.log_time)
                pubs.append(m.publish_time)
                datas.append(m.data)
    all_topics = [c.topic for c in scan.channels.values()]
    out = []
    for req in requests:
        if req.topic not in all_topics:
            raise missing_topic(req.topic, where, all_topics)
        cids, logs, pubs, datas = raw[req.topic]
        if not datas:
            raise DataError(f"topic {req.topic!r} in {where} has no messages")
        out.append(_decode_topic(scan, req, cids, logs, pubs, datas, header, where))
    return out, scan


def _decode_topic(scan, req, cids, logs, pubs, datas, header, where) -> Series:
    log_ns = as_int64(logs, f"log times of {req.topic!r}")
    pub_ns = as_int64(pubs, f"publish times of {req.topic!r}")
    decoders, getters = {}, {}
    first = int(np.argsort(log_ns, kind="stable")[0])  # the probe: the first by log time
    encodings = set()
    for cid in dict.fromkeys(cids):
        ch = scan.channels[cid]
        schema = scan.schema_of(ch)
        encodings.add(ch.message_encoding)
        try:
            decoders[cid] = make_decoder(ch, schema)
        except Unsupported as exc:
            raise DataError(f"topic {req.topic!r} in {where} cannot be decoded: {exc}") from None
    probe = _decode_one(decoders[cids[first]], datas[first], req.topic, first, log_ns, where)
    field = resolve_field(req.topic, req.field, probe, where)
    stamp = None
    if header:
        stamp = header_stamp_paths(probe)
        if stamp is None:
            raise DataError(
                f"topic {req.topic!r} in {where} has no header stamp (header.stamp.sec and "
                "header.stamp.nanosec); use --time log or --time publish"
            )
    for cid in decoders:
        dicts = scan.channels[cid].message_encoding == "json"
        getters[cid] = [(p, compile_getter(p, dicts)) for p in (field, *(stamp or ()))]
    values, secs, nsecs = [], [], []
    single = len(decoders) == 1
    for start in range(0, len(datas), _BLOCK):
        block = range(start, min(start + _BLOCK, len(datas)))
        try:
            if single:
                dec = decoders[cids[0]]
                objs = [dec(datas[i]) for i in block]
                gets = getters[cids[0]]
                parts = [list(map(g, objs)) for _, g in gets]
            else:
                objs = [decoders[cids[i]](datas[i]) for i in block]
                parts = [
                    [getters[cids[i]][j][1](o) for i, o in zip(block, objs, strict=True)]
                    for j in range(len(getters[cids[0]]))
                ]
        except Exception:
            parts = _slow_block(decoders, getters, cids, datas, block, req.topic, log_ns, where)
        values.extend(parts[0])
        if header:
            secs.extend(parts[1])
            nsecs.extend(parts[2])
    vals = as_float(values, req.topic, field, log_ns, where)
    hdr = None
    if header:
        s = as_int64(secs, f"header stamps of {req.topic!r}")
        n = as_int64(nsecs, f"header stamps of {req.topic!r}")
        hdr = s * 1_000_000_000 + n
    schema = scan.schema_of(scan.channels[cids[0]])
    return Series(
        topic=req.topic,
        field=field,
        encoding=", ".join(sorted(encodings)),
        schema=schema.name if schema is not None else None,
        log_ns=log_ns,
        pub_ns=pub_ns,
        hdr_ns=hdr,
        values=vals,
    )


def _decode_one(dec, data, topic, i, log_ns, where):
    try:
        return dec(data)
    except Exception as exc:
        text = " ".join(str(exc).split())[:80] or type(exc).__name__
        raise DataError(
            f"message {i + 1} of topic {topic!r} in {where} (log time {int(log_ns[i])} ns) "
            f"cannot be decoded: {text}"
        ) from None


def _slow_block(decoders, getters, cids, datas, block, topic, log_ns, where):
    """Redo a block message by message to name the one that fails."""
    parts: list[list] = [[] for _ in getters[cids[block[0]]]]
    for i in block:
        obj = _decode_one(decoders[cids[i]], datas[i], topic, i, log_ns, where)
        for j, (path, g) in enumerate(getters[cids[i]]):
            try:
                parts[j].append(g(obj))
            except (KeyError, IndexError, AttributeError, TypeError):
                raise DataError(
                    f"message {i + 1} of topic {topic!r} in {where} (log time "
                    f"{int(log_ns[i])} ns) has no field {path!r} (the first message has it)"
                ) from None
    return parts
