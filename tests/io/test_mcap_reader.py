"""``fid.io.load_mcap`` and ``inspect_mcap``: fields, time sources, alignment, both readers, and
every kind of bad input ending in one clear DataError.

Tolerances: arrays read by the two readers, and times, are compared for exact equality — both
keep integer nanoseconds and decode the same float64 values, so any difference is a bug.
Interpolated values are checked against numpy's ``interp`` on the same points, exactly.
"""

import json

import numpy as np
import pytest

from fid.errors import DataError, SpecError
from fid.io import inspect_mcap, load_mcap
from tests.io.mcap_files import json_log, protobuf_log, ros2_log

MS = 1_000_000


def _topics(n=50, dt=10 * MS, t0=5 * MS, u_shift=0, y_msgs=None):
    tu = t0 + u_shift + dt * np.arange(n)
    ty = t0 + dt * np.arange(n)
    u = [{"data": float(np.sin(0.3 * i)), "s": "x", "nested": {"a": i}} for i in range(n)]
    y = y_msgs or [{"data": float(np.cos(0.2 * i)) + i} for i in range(n)]
    return {"/cmd": (tu, u), "/out": (ty, y)}


def _same(a, b):
    for k in ("t", "u", "y"):
        np.testing.assert_array_equal(getattr(a, k), getattr(b, k))
    assert a.dt == b.dt and a.t0 == b.t0 and a.notes == b.notes


@pytest.fixture
def log(tmp_path):
    return json_log(tmp_path / "log.mcap", _topics())


# --- reading --------------------------------------------------------------------------------


def test_inspect_lists_channels_fields_counts_rates(log):
    doc = inspect_mcap(log)
    assert doc["messages"] == 100 and doc["summary"] and doc["complete"]
    ch = {c["topic"]: c for c in doc["channels"]}
    assert ch["/cmd"]["numeric_fields"] == ["data", "nested.a"]
    assert ch["/out"]["numeric_fields"] == ["data"]
    assert ch["/cmd"]["message_count"] == 50
    assert ch["/out"]["log_time_first_ns"] == 5 * MS
    assert ch["/out"]["log_time_last_ns"] == 5 * MS + 49 * 10 * MS
    assert ch["/out"]["rate_hz"] == pytest.approx(100.0, rel=1e-12)
    assert ch["/out"]["schema"] == "Sample" and ch["/out"]["message_encoding"] == "json"
    json.dumps(doc)  # JSON-ready


def test_inspect_without_summary_or_chunks(tmp_path):
    for chunked in (True, False):
        p = json_log(tmp_path / f"s{chunked}.mcap", _topics(), summary=False, chunked=chunked)
        doc = inspect_mcap(p)
        assert not doc["summary"] and doc["messages"] == 100
        s = load_mcap(p, u="/cmd:data", y="/out")
        assert s.n_samples == 50


def test_load_json_both_readers_identical(log):
    a = load_mcap(log, u="/cmd:data", y="/out", reader="python")
    b = load_mcap(log, u="/cmd:data", y="/out", reader="rerun")
    _same(a, b)
    assert a.source.selection["reader"] == "python" and b.source.selection["reader"] == "rerun"
    assert a.names == {"t": "log time", "u": "/cmd:data", "y": "/out:data"}
    assert a.dt == pytest.approx(0.01, rel=1e-12) and a.t0 == 5e-3
    np.testing.assert_array_equal(a.u, np.sin(0.3 * np.arange(50)))
    sel = a.source.selection
    assert sel["u"]["topic"] == "/cmd" and sel["y"]["field"] == "data" and sel["time"] == "log"
    assert a.source.format == "mcap" and len(a.source.sha256) == 64


def test_load_ros2_and_header_time_both_readers(tmp_path):
    p = ros2_log(tmp_path / "r.mcap")
    for time in ("log", "publish", "header"):
        u = "/us" if time == "header" else "/u"
        a = load_mcap(p, u=u, y="/y", time=time, reader="python")
        b = load_mcap(p, u=u, y="/y", time=time, reader="rerun")
        _same(a, b)
        assert a.dt == pytest.approx(0.01, rel=1e-12)
        np.testing.assert_array_equal(a.u, np.sin(0.1 * np.arange(200)))
    # header stamps are the u log times exactly: t0 to the nanosecond
    s = load_mcap(p, u="/us", y="/y", time="header")
    assert s.t0 == 1_700_000_000.0 and s.names["t"] == "header stamp"
    np.testing.assert_array_equal(s.y, np.arange(200) ** 0.5)


def test_load_protobuf_both_readers(tmp_path):
    p = protobuf_log(tmp_path / "pb.mcap")
    a = load_mcap(p, u="/pb:arr[1]", y="/pb:v.x", reader="python")
    b = load_mcap(p, u="/pb:arr[1]", y="/pb:v.x", reader="rerun")
    _same(a, b)
    np.testing.assert_array_equal(a.y, 0.5 * np.arange(100))
    assert inspect_mcap(p)["channels"][0]["numeric_fields"] == [
        "value",
        "count",
        "v.x",
        "arr[0]",
        "arr[1]",
    ]


def test_schemaless_json_and_nested_arrays(tmp_path):
    n = 30
    t = 10 * MS * np.arange(n)
    msgs = [
        {"twist": {"linear": {"x": 0.1 * i, "y": 1.0}}, "values": [i, -i, 2.5]} for i in range(n)
    ]
    p = json_log(tmp_path / "a.mcap", {"/tw": (t, msgs)}, schema=False)
    doc = inspect_mcap(p)
    assert doc["channels"][0]["numeric_fields"] == [
        "twist.linear.x",
        "twist.linear.y",
        "values[0]",
        "values[1]",
        "values[2]",
    ]
    for reader in ("python", "rerun"):
        s = load_mcap(p, u="/tw:values[1]", y="/tw:twist.linear.x", reader=reader)
        np.testing.assert_array_equal(s.u, -np.arange(n, dtype=float))
        np.testing.assert_array_equal(s.y, 0.1 * np.arange(n))


def test_out_of_order_log_times_are_sorted(tmp_path):
    from mcap.writer import Writer

    p = tmp_path / "o.mcap"
    order = [3, 0, 2, 1, 5, 4, 7, 6, 9, 8]
    with open(p, "wb") as f:
        w = Writer(f, chunk_size=64)
        w.start("", "t")
        cu, cy = w.register_channel("/u", "json", 0), w.register_channel("/y", "json", 0)
        for k in order:
            t = k * 10 * MS
            w.add_message(cu, t, json.dumps({"data": float(k % 3)}).encode(), t)
            w.add_message(cy, t, json.dumps({"data": float(k * k)}).encode(), t)
        w.finish()
    for reader in ("python", "rerun"):
        s = load_mcap(p, u="/u", y="/y", reader=reader)
        np.testing.assert_array_equal(s.y, np.arange(10.0) ** 2)
        np.testing.assert_array_equal(s.u, np.arange(10) % 3)


# --- alignment -------------------------------------------------------------------------------


def test_zoh_alignment_last_u_at_or_before_y_and_drops_early_y(tmp_path):
    # u at 20 ms steps from 25 ms after y's start to 85 ms before its end, y every 10 ms
    n = 60
    tu = 5 * MS + 25 * MS + 20 * MS * np.arange(25)
    u = [{"data": float(i)} for i in range(25)]
    ty = 5 * MS + 10 * MS * np.arange(n)
    y = [{"data": float(np.sin(i))} for i in range(n)]
    p = json_log(tmp_path / "z.mcap", {"/u": (tu, u), "/y": (ty, y)})
    s = load_mcap(p, u="/u", y="/y")
    keep = ty >= tu[0]
    assert s.n_samples == keep.sum() and s.t0 == ty[keep][0] / 1e9
    expect = np.searchsorted(tu, ty[keep], side="right") - 1
    np.testing.assert_array_equal(s.u, expect.astype(float))
    assert any("dropped 3 y samples before the first u" in n for n in s.notes)
    lin = load_mcap(p, u="/u", y="/y", align="linear")
    inside = (ty >= tu[0]) & (ty <= tu[-1])
    np.testing.assert_array_equal(
        lin.u,
        np.interp((ty[inside] - tu[0]).astype(float), (tu - tu[0]).astype(float), np.arange(25.0)),
    )
    assert any("after the last u" in n for n in lin.notes)


def test_resample_puts_both_on_a_uniform_grid(tmp_path):
    rng = np.random.default_rng(1)
    n = 400
    ty = 1_000 * MS + np.cumsum(rng.integers(8 * MS, 12 * MS, n))  # jittered y stamps
    tu = 1_000 * MS + np.cumsum(rng.integers(15 * MS, 25 * MS, n // 2))
    y = [{"data": float(np.sin(1e-9 * t))} for t in ty]
    u = [{"data": float(np.cos(3e-9 * t))} for t in tu]
    p = json_log(tmp_path / "j.mcap", {"/u": (tu, u), "/y": (ty, y)})
    s = load_mcap(p, u="/u", y="/y")
    assert s.dt is None  # jitter: not uniform, and the notes say what to do
    assert any("--resample" in n for n in s.notes)
    r = load_mcap(p, u="/u", y="/y", resample=0.01)
    assert r.dt == pytest.approx(0.01, rel=1e-9)
    start = max(tu[0], ty[0])
    grid = start + 10 * MS * np.arange(r.n_samples)
    assert grid[-1] <= min(tu[-1], ty[-1]) < grid[-1] + 10 * MS
    x = (grid - start).astype(float)
    np.testing.assert_array_equal(
        r.y, np.interp(x, (ty - start).astype(float), [m["data"] for m in y])
    )
    np.testing.assert_array_equal(
        r.u, np.interp(x, (tu - start).astype(float), [m["data"] for m in u])
    )
    assert r.source.selection["resample"] == 0.01 and r.source.selection["align"] is None


def test_nonuniform_fit_refusal_suggests_resample(tmp_path):
    from fid.prefilter._filters import require_uniform

    rng = np.random.default_rng(2)
    ty = np.cumsum(rng.integers(9 * MS, 11 * MS, 100))
    p = json_log(
        tmp_path / "j.mcap",
        {
            "/u": (ty, [{"data": float(i % 7)} for i in range(100)]),
            "/y": (ty, [{"data": float(i % 5)} for i in range(100)]),
        },
    )
    s = load_mcap(p, u="/u", y="/y")
    with pytest.raises(DataError, match=r"pass --resample DT"):
        require_uniform(s)


def test_repeated_u_times_keep_the_last(tmp_path):
    tu = np.array([0, 10, 10, 20, 30]) * MS
    u = [{"data": v} for v in (1.0, 2.0, 3.0, 4.0, 5.0)]
    ty = np.array([0, 10, 20, 30]) * MS
    y = [{"data": v} for v in (0.0, 1.0, 4.0, 9.0)]
    p = json_log(tmp_path / "d.mcap", {"/u": (tu, u), "/y": (ty, y)})
    s = load_mcap(p, u="/u", y="/y")  # auto: a small file goes to the python reader
    np.testing.assert_array_equal(s.u, [1.0, 3.0, 4.0, 5.0])
    assert any("kept the last" in n for n in s.notes)


# --- errors: one DataError line naming the quantity, expected and found ----------------------


def _err(exc_info) -> str:
    msg = str(exc_info.value)
    assert "\n" not in msg
    return msg


def test_missing_topic(log):
    with pytest.raises(DataError) as e:
        load_mcap(log, u="/u", y="/out")
    assert _err(e) == "topic '/u' not in log.mcap; found: /cmd, /out"


def test_missing_field_lists_numeric_fields(log):
    with pytest.raises(DataError) as e:
        load_mcap(log, u="/cmd:speed", y="/out")
    assert "field 'speed' not in topic '/cmd'" in _err(e)
    assert "numeric fields: data, nested.a" in _err(e)


def test_ambiguous_field_lists_numeric_fields(log):
    with pytest.raises(
        DataError, match=r"has 2 numeric fields; name one as /cmd:FIELD .* data, nested.a"
    ):
        load_mcap(log, u="/cmd", y="/out")


def test_non_numeric_field(log):
    with pytest.raises(DataError) as e:
        load_mcap(log, u="/cmd:s", y="/out")
    assert "field 's' of topic '/cmd' in log.mcap is not numeric (it holds text 'x')" in _err(e)
    assert "numeric fields: data, nested.a" in _err(e)


def test_non_numeric_value_later(tmp_path):
    y = [{"data": float(i)} for i in range(20)]
    y[7] = {"data": "oops"}
    p = json_log(tmp_path / "n.mcap", _topics(20, y_msgs=y))
    with pytest.raises(
        DataError, match=r"field 'data' of topic '/out' .* not numeric in message 8"
    ):
        load_mcap(p, u="/cmd:data", y="/out")


def test_empty_topic_and_single_message(tmp_path):
    one = (np.array([0]), [{"data": 1.0}])
    p = json_log(tmp_path / "e.mcap", {"/u": one, "/y": (np.array([], int), [])})
    with pytest.raises(DataError, match=r"topic '/y' in e.mcap has no messages"):
        load_mcap(p, u="/u", y="/y")
    many = (10 * MS * np.arange(5), [{"data": float(i)} for i in range(5)])
    p = json_log(tmp_path / "s.mcap", {"/u": many, "/y": one})
    with pytest.raises(DataError, match=r"topic '/y' in s.mcap has a single message"):
        load_mcap(p, u="/u", y="/y")


def test_header_time_going_backwards(tmp_path):
    stamps = 1_700_000_000_000_000_000 + np.arange(200, dtype=np.int64) * 10 * MS
    stamps[50] -= 100 * MS
    p = ros2_log(tmp_path / "b.mcap", stamps=stamps)
    with pytest.raises(
        DataError, match=r"header stamp of topic '/us' .* goes backwards at message 51"
    ):
        load_mcap(p, u="/us", y="/y", time="header")
    load_mcap(p, u="/u", y="/y", time="log")  # the log time is fine


def test_header_time_without_header(log):
    with pytest.raises(DataError, match=r"topic '/cmd' .* has no header stamp"):
        load_mcap(log, u="/cmd:data", y="/out", time="header")


def test_repeated_y_times(tmp_path):
    t = np.array([0, 10, 10, 20]) * MS
    p = json_log(
        tmp_path / "r.mcap",
        {
            "/u": (t, [{"data": float(i)} for i in range(4)]),
            "/y": (t, [{"data": float(i * i)} for i in range(4)]),
        },
    )
    with pytest.raises(DataError, match=r"log times of /y:data .* repeat at message 3"):
        load_mcap(p, u="/u", y="/y")


def test_constant_signals(tmp_path):
    n = 20
    t = 10 * MS * np.arange(n)
    p = json_log(
        tmp_path / "c.mcap",
        {"/u": (t, [{"data": 2.0}] * n), "/y": (t, [{"data": float(i)} for i in range(n)])},
    )
    with pytest.raises(
        DataError, match=r"input /u:data in c.mcap is constant \(2 in all 20 samples\)"
    ):
        load_mcap(p, u="/u", y="/y")
    with pytest.raises(DataError, match=r"output /u:data .* is constant"):
        load_mcap(p, u="/y", y="/u")


def test_non_finite_values(tmp_path):
    n = 20
    t = 10 * MS * np.arange(n)
    y = [{"data": float(i)} for i in range(n)]
    y[4] = b'{"data": NaN}'
    p = json_log(
        tmp_path / "f.mcap", {"/u": (t, [{"data": float(i % 3)} for i in range(n)]), "/y": (t, y)}
    )
    with pytest.raises(
        DataError, match=r"/y:data in f.mcap holds nan at message 5 .* --drop-nonfinite"
    ):
        load_mcap(p, u="/u", y="/y")
    s = load_mcap(p, u="/u", y="/y", drop_nonfinite=True)
    assert s.n_samples == n - 1 and any("dropped 1 non-finite" in x for x in s.notes)


def test_unknown_encoding(tmp_path):
    from mcap.writer import Writer

    p = tmp_path / "w.mcap"
    with open(p, "wb") as f:
        w = Writer(f)
        w.start("", "t")
        c = w.register_channel("/u", "wrong_format", 0)
        for i in range(3):
            w.add_message(c, i, b"\x00\x01", i)
        w.finish()
    with pytest.raises(
        DataError,
        match=r"topic '/u' in w.mcap cannot be decoded: message encoding 'wrong_format' is not",
    ):
        load_mcap(p, u="/u", y="/u:x")
    assert "wrong_format" in inspect_mcap(p)["channels"][0]["decode_error"]
    with pytest.raises(DataError, match=r"the rerun reader cannot read w.mcap"):
        load_mcap(p, u="/u", y="/u:x", reader="rerun")


def test_not_an_mcap_file(tmp_path):
    for name, content in (
        ("e.mcap", b""),
        ("c.mcap", b"t,u,y\n0,1,2\n"),
        ("l.mcap", b"version https://git-lfs.github.com/spec/v1\noid sha256:0\n"),
    ):
        p = tmp_path / name
        p.write_bytes(content)
        with pytest.raises(DataError, match=rf"{name} is not an MCAP file"):
            inspect_mcap(p)
        with pytest.raises(DataError, match=rf"{name} is not an MCAP file"):
            load_mcap(p, u="/u", y="/y")
    with pytest.raises(DataError, match="does not exist"):
        inspect_mcap(tmp_path / "missing.mcap")


def _cut(src, dst, fraction=None, flip=None):
    data = bytearray(src.read_bytes())
    if fraction is not None:
        data = data[: int(len(data) * fraction)]
    if flip is not None:
        a, b = int(len(data) * flip[0]), int(len(data) * flip[1])
        for i in range(a, b):
            data[i] ^= 0x5A
    dst.write_bytes(bytes(data))
    return dst


@pytest.fixture
def big_log(tmp_path):
    # several chunks (4 kB each), so that a cut keeps some whole chunks
    return json_log(tmp_path / "big.mcap", _topics(2000), chunk_size=4096)


@pytest.mark.parametrize("fraction", [0.5, 0.9, 0.999])
def test_truncated_file_offers_recover(big_log, tmp_path, fraction):
    p = _cut(big_log, tmp_path / "cut.mcap", fraction=fraction)
    for fn in (
        lambda **k: inspect_mcap(p, **k),
        lambda **k: load_mcap(p, u="/cmd:data", y="/out", **k),
    ):
        with pytest.raises(
            DataError, match=r"cut.mcap is truncated or corrupt: .*; pass --recover"
        ):
            fn()
    doc = inspect_mcap(p, recover=True)
    assert doc["recovered"] and 0 < doc["messages"] <= 4000
    s = load_mcap(p, u="/cmd:data", y="/out", recover=True)
    assert s.notes[0].startswith("--recover: cut.mcap is truncated or corrupt")
    assert f"read {doc['messages']} messages" in s.notes[0]
    full = load_mcap(big_log, u="/cmd:data", y="/out")
    np.testing.assert_array_equal(s.u, full.u[: s.n_samples])  # what was read is right


def test_corrupt_chunk_is_skipped_with_recover(big_log, tmp_path):
    p = _cut(big_log, tmp_path / "bad.mcap", flip=(0.4, 0.41))
    with pytest.raises(DataError, match=r"bad.mcap is truncated or corrupt: .*pass --recover"):
        load_mcap(p, u="/cmd:data", y="/out")
    s = load_mcap(p, u="/cmd:data", y="/out", recover=True)
    full = load_mcap(big_log, u="/cmd:data", y="/out")
    assert 0 < s.n_samples < full.n_samples
    assert "skipped" in s.notes[0] or "read" in s.notes[0]
    # every sample read is a true sample of the log
    idx = np.searchsorted(full.t + full.t0, s.t + s.t0)
    np.testing.assert_array_equal(full.u[idx], s.u)


@pytest.mark.parametrize(
    "kw, match",
    [
        (dict(u="", y="/y"), "--u must be TOPIC or TOPIC:FIELD"),
        (dict(u="/u:", y="/y"), "--u must be TOPIC or TOPIC:FIELD"),
        (dict(u="/u", y="/y", time="wall"), "time must be one of log, publish, header"),
        (dict(u="/u", y="/y", align="cubic"), "align must be one of zoh, linear"),
        (dict(u="/u", y="/y", resample=0), "resample interval must be a finite number"),
        (dict(u="/u", y="/y", reader="c"), "reader must be one of auto, python, rerun"),
        (dict(u="/u", y="/u"), "u and y must be different signals"),
    ],
)
def test_bad_settings_are_spec_errors(log, kw, match):
    with pytest.raises(SpecError, match=match):
        load_mcap(log, **kw)


def test_auto_uses_rerun_for_big_files_and_falls_back(tmp_path, monkeypatch):
    import fid.io._mcap as m

    monkeypatch.setattr(m, "AUTO_RERUN_BYTES", 0)  # every file counts as big
    p = json_log(tmp_path / "a.mcap", _topics())
    s = load_mcap(p, u="/cmd:data", y="/out")
    assert s.source.selection["reader"] == "rerun"
    _same(s, load_mcap(p, u="/cmd:data", y="/out", reader="python"))
    # repeated log times: rerun's row order could differ, so auto falls back to python
    t = np.array([0, 10, 10, 20, 30]) * MS
    q = json_log(
        tmp_path / "d.mcap",
        {
            "/u": (t, [{"data": float(i)} for i in range(5)]),
            "/y": (t + 1, [{"data": float(i * i)} for i in range(5)]),
        },
    )
    with pytest.raises(DataError, match="log times of /y:data .* repeat"):
        load_mcap(q, u="/u", y="/y")
    with pytest.raises(
        DataError, match="the rerun reader cannot read d.mcap: .*repeated log times"
    ):
        load_mcap(q, u="/u", y="/y", reader="rerun")
    # recover always reads with python
    assert (
        load_mcap(p, u="/cmd:data", y="/out", recover=True).source.selection["reader"] == "python"
    )


def test_table_loader_points_to_load_mcap(log):
    from fid.io import load_table

    with pytest.raises(DataError, match="log.mcap is an MCAP log, not a table: read it with"):
        load_table(log)


def test_load_dispatches_on_the_suffix(log, tmp_path):
    # fid.load is the one entry point: an MCAP log by topics, a table by columns, and an
    # option of the other kind refused with its flag's name
    from fid.errors import SpecError
    from fid.io import load

    with pytest.raises(SpecError, match="--u and --y TOPIC"):
        load(log)
    with pytest.raises(SpecError, match="--t-col apply to tables"):
        load(log, u="/cmd:data", y="/out", t_col="t")
    s = load(log, u="/cmd:data", y="/out")
    assert s.source.format == "mcap" and s.source.selection["u"]["topic"] == "/cmd"
    csv = tmp_path / "x.csv"
    csv.write_text("t,u,y\n0,0,0\n0.1,1,0.5\n0.2,0,0.2\n")
    with pytest.raises(SpecError, match="--u, --time apply to .mcap logs"):
        load(csv, u="/u", time="log")
    t = load(csv)
    assert t.source.format == "csv" and t.n_samples == 3 and t.truth is None
