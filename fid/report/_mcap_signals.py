"""Signals to MCAP (``fid simulate -o FILE.mcap``), written atomically.

Each column but ``t`` becomes a topic ``/NAME`` (``/u``, ``/y``, ``/y_clean``); the state
columns ``x1 … xn`` go together on ``/x``. Log and publish times are exact integer nanoseconds,
``round(t·1e9)``. ``encoding="json"``: JSON messages with jsonschema schemas (``{"data": v}``;
``/x`` is ``{"x1": …, "xn": …}``). ``encoding="ros2"``: CDR, ``std_msgs/msg/Float64`` on the
scalar topics, ``std_msgs/msg/Float64MultiArray`` on ``/x``, and ``/u_stamped``, ``/y_stamped``
as ``fid_msgs/msg/Float64Stamped`` (a ``std_msgs/Header`` whose stamp is the sample time, and
``float64 data``) for ``--time header``.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np

from ..errors import SpecError
from ._atomic import atomic_file
from ._mcap_common import JSON_SCHEMA_DRAFT, mcap_writer

__all__ = ["MCAP_ENCODINGS", "write_signals_mcap"]

MCAP_ENCODINGS = ("json", "ros2")
_STATE = re.compile(r"^x\d+$")
_SEP = "=" * 80  # between the definitions of a ros2msg schema, as rosbag2 writes them

FLOAT64 = "# std_msgs/msg/Float64\nfloat64 data\n"
FLOAT64_STAMPED = (
    "# fid_msgs/msg/Float64Stamped: a float64 with the time it was sampled\n"
    "std_msgs/Header header\n"
    "float64 data\n"
    f"{_SEP}\nMSG: std_msgs/Header\n"
    "builtin_interfaces/Time stamp\n"
    "string frame_id\n"
    f"{_SEP}\nMSG: builtin_interfaces/Time\n"
    "int32 sec\n"
    "uint32 nanosec\n"
)
FLOAT64_MULTI_ARRAY = (
    "std_msgs/MultiArrayLayout layout\n"
    "float64[] data\n"
    f"{_SEP}\nMSG: std_msgs/MultiArrayLayout\n"
    "std_msgs/MultiArrayDimension[] dim\n"
    "uint32 data_offset\n"
    f"{_SEP}\nMSG: std_msgs/MultiArrayDimension\n"
    "string label\n"
    "uint32 size\n"
    "uint32 stride\n"
)


def _json_schema(title: str, props: list[str], description: str) -> bytes:
    doc = {
        "$schema": JSON_SCHEMA_DRAFT,
        "title": title,
        "description": description,
        "type": "object",
        "properties": {p: {"type": "number"} for p in props},
        "required": props,
    }
    return json.dumps(doc, separators=(",", ":")).encode()


def _times_ns(t: np.ndarray) -> np.ndarray:
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size == 0 or not np.all(np.isfinite(t)):
        raise SpecError("column t must be a non-empty 1-D array of finite seconds")
    if t[0] < 0:
        raise SpecError(f"MCAP times are unsigned nanoseconds; t must start at ≥ 0, got {t[0]:g}")
    ns = np.rint(t * 1e9)
    if ns[-1] >= 2.0**63:
        raise SpecError(f"t = {t[-1]:g} s is beyond the range of nanosecond times")
    ns = ns.astype(np.int64)
    if np.any(np.diff(ns) <= 0):
        raise SpecError("t must be strictly increasing at nanosecond resolution")
    return ns


def write_signals_mcap(
    path,
    columns: dict[str, np.ndarray],
    *,
    encoding: str = "json",
    force: bool,
    metadata: dict | None = None,
) -> Path:
    """Write ``columns`` (``t`` in seconds plus signals) to an MCAP file, atomically.

    ``metadata`` (str → str) becomes one MCAP metadata record named ``fid``.
    """
    if encoding not in MCAP_ENCODINGS:
        raise SpecError(f"MCAP encoding must be json or ros2, got {encoding!r}")
    if "t" not in columns:
        raise SpecError("columns must include t")
    ns = _times_ns(columns["t"])
    scalars = {k: np.asarray(v, dtype=float) for k, v in columns.items() if k != "t"}
    states = sorted((k for k in scalars if _STATE.match(k)), key=lambda k: int(k[1:]))
    for k in states:
        scalars.pop(k)
    state = None
    checked = list(scalars.items())
    if states:
        state = np.column_stack([np.asarray(columns[k], dtype=float) for k in states])
        checked.append(("x", state))
    for k, v in checked:
        if v.shape[0] != ns.size:
            raise SpecError(f"column {k} has {v.shape[0]} values for {ns.size} times")
    meta = {str(k): str(v) for k, v in (metadata or {}).items()}
    with atomic_file(Path(path), force=force) as tmp, open(tmp, "wb") as f:
        if encoding == "json":
            _write_json(f, ns, scalars, states, state, meta)
        else:
            _write_ros2(f, ns, scalars, states, state, meta)
    return Path(path)


def _writer(f, profile: str):
    return mcap_writer(f, profile=profile)


def _write_json(f, ns, scalars, states, state, meta) -> None:
    w = _writer(f, "")
    sid = w.register_schema(
        "fid.Float64", "jsonschema", _json_schema("fid.Float64", ["data"], "one sampled value")
    )
    channels = [(w.register_channel(f"/{k}", "json", sid), v) for k, v in scalars.items()]
    cx = None
    if state is not None:
        sx = w.register_schema(
            "fid.State", "jsonschema", _json_schema("fid.State", states, "the pseudo-state x")
        )
        cx = w.register_channel("/x", "json", sx)
    dumps = json.dumps
    for i in range(ns.size):
        t = int(ns[i])
        for cid, v in channels:
            w.add_message(cid, t, dumps({"data": float(v[i])}).encode(), t, sequence=i)
        if cx is not None:
            row = {k: float(x) for k, x in zip(states, state[i], strict=True)}
            w.add_message(cx, t, dumps(row).encode(), t, sequence=i)
    if meta:
        w.add_metadata("fid", meta)
    w.finish()


def _ros2_type(w, name: str, text: str):
    """Register a ros2msg schema; its CDR encoder from mcap-ros2-support (as its writer does)."""
    from mcap_ros2._dynamic import serialize_dynamic

    sid = w.register_schema(name, "ros2msg", text.encode())
    return sid, serialize_dynamic(name, text)[name]


def _write_ros2(f, ns, scalars, states, state, meta) -> None:
    w = _writer(f, "ros2")
    sid, plain = _ros2_type(w, "std_msgs/msg/Float64", FLOAT64)
    channels = [(w.register_channel(f"/{k}", "cdr", sid), v) for k, v in scalars.items()]
    stamped = []
    if any(k in scalars for k in ("u", "y")):
        sid_s, enc_s = _ros2_type(w, "fid_msgs/msg/Float64Stamped", FLOAT64_STAMPED)
        for k in ("u", "y"):
            if k in scalars:
                stamped.append((w.register_channel(f"/{k}_stamped", "cdr", sid_s), scalars[k]))
    cx = None
    if state is not None:
        sid_x, enc_x = _ros2_type(w, "std_msgs/msg/Float64MultiArray", FLOAT64_MULTI_ARRAY)
        cx = w.register_channel("/x", "cdr", sid_x)
        n_state = len(states)
        layout = {"dim": [{"label": "x", "size": n_state, "stride": n_state}], "data_offset": 0}
    for i in range(ns.size):
        t = int(ns[i])
        for cid, v in channels:
            w.add_message(cid, t, plain({"data": float(v[i])}), t, sequence=i)
        if stamped:
            sec, nsec = divmod(t, 1_000_000_000)
            head = {"stamp": {"sec": sec, "nanosec": nsec}, "frame_id": ""}
            for cid, v in stamped:
                msg = enc_s({"header": head, "data": float(v[i])})
                w.add_message(cid, t, msg, t, sequence=i)
        if cx is not None:
            msg = enc_x({"layout": layout, "data": [float(x) for x in state[i]]})
            w.add_message(cx, t, msg, t, sequence=i)
    if meta:
        w.add_metadata("fid", meta)
    w.finish()
