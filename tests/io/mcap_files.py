"""Small MCAP files made on the spot, for the reader tests (no files outside the repo needed)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

STAMPED = (
    "std_msgs/Header header\nfloat64 data\n" + "=" * 80 + "\nMSG: std_msgs/Header\n"
    "builtin_interfaces/Time stamp\nstring frame_id\n" + "=" * 80 + "\n"
    "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"
)
JSON_SCHEMA = json.dumps({"type": "object", "properties": {"data": {"type": "number"}}}).encode()


def json_log(
    path: Path,
    topics: dict[str, tuple[np.ndarray, list]],
    *,
    schema: bool = True,
    summary: bool = True,
    chunked: bool = True,
    chunk_size: int = 1 << 20,
    publish: dict[str, np.ndarray] | None = None,
) -> Path:
    """topics: name → (log times in ns, list of JSON-able messages), written interleaved by time."""
    from mcap.writer import IndexType, Writer

    kw = {}
    if not summary:
        kw = dict(
            index_types=IndexType.NONE,
            repeat_channels=False,
            repeat_schemas=False,
            use_statistics=False,
            use_summary_offsets=False,
        )
    with open(path, "wb") as f:
        w = Writer(f, use_chunking=chunked, chunk_size=chunk_size, **kw)
        w.start("", "fid-tests")
        sid = w.register_schema("Sample", "jsonschema", JSON_SCHEMA) if schema else 0
        events = []
        for name, (times, msgs) in topics.items():
            cid = w.register_channel(name, "json", sid)
            pub = (publish or {}).get(name, times)
            for i, (t, m) in enumerate(zip(times, msgs, strict=True)):
                events.append((int(t), cid, i, int(pub[i]), m))
        events.sort(key=lambda e: (e[0], e[1], e[2]))
        for t, cid, i, p, m in events:
            data = m if isinstance(m, bytes) else json.dumps(m).encode()
            w.add_message(cid, t, data, p, sequence=i)
        w.finish()
    return path


def ros2_log(path: Path, n: int = 200, *, dt_ns: int = 10_000_000, stamps=None) -> Path:
    """/u std_msgs/msg/Float64, /us and /y Float64Stamped (header stamp = ``stamps`` or the
    log time of /u; /y is logged 1 µs after /u)."""
    from mcap_ros2.writer import Writer

    t = np.arange(n, dtype=np.int64) * dt_ns + 1_700_000_000_000_000_000
    stamps = t if stamps is None else stamps
    with open(path, "wb") as f:
        w = Writer(f)
        s1 = w.register_msgdef("std_msgs/msg/Float64", "float64 data")
        s2 = w.register_msgdef("fid_msgs/msg/Float64Stamped", STAMPED)
        for i in range(n):
            u = float(np.sin(0.1 * i))
            w.write_message("/u", s1, {"data": u}, int(t[i]), int(t[i]))
            sec, ns = divmod(int(stamps[i]), 1_000_000_000)
            head = {"stamp": {"sec": sec, "nanosec": ns}, "frame_id": "f"}
            w.write_message("/us", s2, {"header": head, "data": u}, int(t[i]), int(t[i]))
            w.write_message(
                "/y", s2, {"header": head, "data": i**0.5}, int(t[i]) + 1_000, int(t[i])
            )
        w.finish()
    return path


def protobuf_log(path: Path, n: int = 100) -> Path:
    """/pb: fidtest.Sample {double value, int64 count, string name, Vec v {double x},
    repeated double arr}."""
    from google.protobuf import descriptor_pb2, descriptor_pool
    from google.protobuf.message_factory import GetMessageClass
    from mcap_protobuf.writer import Writer

    F = descriptor_pb2.FieldDescriptorProto
    fdp = descriptor_pb2.FileDescriptorProto(
        name="fid_test.proto", package="fidtest", syntax="proto3"
    )
    vec = fdp.message_type.add(name="Vec")
    vec.field.add(name="x", number=1, type=F.TYPE_DOUBLE, label=F.LABEL_OPTIONAL)
    m = fdp.message_type.add(name="Sample")
    m.field.add(name="value", number=1, type=F.TYPE_DOUBLE, label=F.LABEL_OPTIONAL)
    m.field.add(name="count", number=2, type=F.TYPE_INT64, label=F.LABEL_OPTIONAL)
    m.field.add(name="name", number=3, type=F.TYPE_STRING, label=F.LABEL_OPTIONAL)
    m.field.add(
        name="v", number=4, type=F.TYPE_MESSAGE, type_name=".fidtest.Vec", label=F.LABEL_OPTIONAL
    )
    m.field.add(name="arr", number=5, type=F.TYPE_DOUBLE, label=F.LABEL_REPEATED)
    pool = descriptor_pool.DescriptorPool()
    pool.Add(fdp)
    Sample = GetMessageClass(pool.FindMessageTypeByName("fidtest.Sample"))
    with open(path, "wb") as f:
        w = Writer(f)
        for i in range(n):
            s = Sample(value=np.cos(0.2 * i), count=i, name="s", arr=[1.0, float(i)])
            s.v.x = 0.5 * i
            w.write_message("/pb", s, log_time=i * 10_000_000, publish_time=i * 10_000_000)
        w.finish()
    return path


def rebuild_conformance(spec: dict, path: Path) -> Path:
    """An MCAP file holding the records of a conformance JSON, written by mcap's Writer with the
    variant's features (the shipped ``.mcap`` may be Git LFS pointers). Padding is not made."""
    from mcap.writer import CompressionType, IndexType, Writer

    feats = set(spec["meta"]["variant"]["features"])
    index = IndexType.NONE
    for feat, flag in (
        ("chx", IndexType.CHUNK),
        ("mx", IndexType.MESSAGE),
        ("ax", IndexType.ATTACHMENT),
        ("mdx", IndexType.METADATA),
    ):
        if feat in feats:
            index |= flag
    with open(path, "wb") as f:
        w = Writer(
            f,
            compression=CompressionType.NONE,
            index_types=index,
            repeat_channels="rch" in feats,
            repeat_schemas="rsh" in feats,
            use_chunking="ch" in feats,
            use_statistics="st" in feats,
            use_summary_offsets="sum" in feats,
        )
        for rec in spec["records"]:
            kind, fields = rec["type"], dict(rec["fields"])
            if kind == "Header":
                w.start(fields["profile"], fields["library"])
            elif kind == "Schema":
                w.register_schema(fields["name"], fields["encoding"], _bytes(fields["data"]))
            elif kind == "Channel":
                w.register_channel(
                    fields["topic"],
                    fields["message_encoding"],
                    int(fields["schema_id"]),
                    fields["metadata"],
                )
            elif kind == "Message":
                w.add_message(
                    int(fields["channel_id"]),
                    int(fields["log_time"]),
                    _bytes(fields["data"]),
                    int(fields["publish_time"]),
                    int(fields["sequence"]),
                )
            elif kind == "Attachment":
                w.add_attachment(
                    int(fields["create_time"]),
                    int(fields["log_time"]),
                    fields["name"],
                    fields["media_type"],
                    _bytes(fields["data"]),
                )
            elif kind == "Metadata":
                w.add_metadata(fields["name"], fields["metadata"])
            elif kind == "DataEnd":
                break
        w.finish()
    return path


def conformance_messages(spec: dict) -> list[tuple]:
    """(channel_id, log_time, publish_time, sequence, data) of the JSON's messages, in order."""
    out = []
    for rec in spec["records"]:
        if rec["type"] == "Message":
            f = dict(rec["fields"])
            out.append(
                (
                    int(f["channel_id"]),
                    int(f["log_time"]),
                    int(f["publish_time"]),
                    int(f["sequence"]),
                    _bytes(f["data"]),
                )
            )
    return out


def _bytes(values) -> bytes:
    return bytes(int(v) for v in values)
