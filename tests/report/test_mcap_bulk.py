"""report.mcap's bulk message path (records packed a block at a time into the mcap Writer's
open chunk) writes what ``Writer.add_message`` writes: the same messages, statistics and
message indexes that point at each message. The bulk path uses the Writer's private chunk
builder, so this test is what notices when an mcap release moves it."""

import io

from mcap.reader import make_reader
from mcap.writer import Writer

from fid.report._mcap_common import mcap_writer
from fid.report._mcap_report import _add_messages

N = 7001  # several blocks of 2000 and more than one 4 MiB chunk with the padding below


def _write(bulk: bool) -> bytes:
    f = io.BytesIO()
    w = mcap_writer(f)
    sid = w.register_schema("fid.test", "jsonschema", b"{}")
    ch = w.register_channel("/x", "json", sid)
    other = w.register_channel("/y", "json", sid)
    w.add_message(other, log_time=5, publish_time=5, sequence=0, data=b"{}")
    times = [1000 * k for k in range(N)]
    datas = [b'{"v": %d, "pad": "%s"}' % (k, b"x" * 1000) for k in range(N)]
    if bulk:
        _add_messages(w, ch, times, datas, 0)
    else:
        for k, (t, d) in enumerate(zip(times, datas, strict=True)):
            w.add_message(ch, log_time=t, publish_time=t, sequence=k, data=d)
    w.finish()
    return f.getvalue()


def _indexed(data: bytes):
    """Every (channel, log time) that the message indexes point at, read at their offsets."""
    import struct

    import zstandard

    r = make_reader(io.BytesIO(data))
    summary = r.get_summary()
    out = []
    for ci in summary.chunk_indexes:
        assert ci.message_index_offsets  # message indexes written
        raw = data[ci.chunk_start_offset : ci.chunk_start_offset + ci.chunk_length]
        # chunk record: opcode, length, start, end, uncompressed size, crc, compression, size
        pos = 1 + 8 + 8 + 8 + 8 + 4
        (n,) = struct.unpack_from("<I", raw, pos)
        pos += 4 + n + 8
        records = zstandard.ZstdDecompressor().decompress(
            raw[pos:], max_output_size=ci.uncompressed_size
        )
        for cid, offset in ci.message_index_offsets.items():
            (length,) = struct.unpack_from("<Q", data, offset + 1)
            body = data[offset + 9 : offset + 9 + length]
            (rlen,) = struct.unpack_from("<I", body, 2)
            for k in range(rlen // 16):
                t, off = struct.unpack_from("<QQ", body, 6 + 16 * k)
                assert records[off] == 5  # a Message record starts there
                ch, _, lt = struct.unpack_from("<HIQ", records, off + 9)
                assert (ch, lt) == (cid, t)
                out.append((cid, t))
    return sorted(out)


def test_bulk_path_is_taken_and_matches_add_message():
    assert hasattr(Writer(io.BytesIO()), "_Writer__chunk_builder")  # the bulk path applies
    bulk, plain = _write(True), _write(False)
    rb, rp = make_reader(io.BytesIO(bulk)), make_reader(io.BytesIO(plain))
    mb = [(c.topic, m.log_time, m.sequence, m.data) for _, c, m in rb.iter_messages()]
    mp = [(c.topic, m.log_time, m.sequence, m.data) for _, c, m in rp.iter_messages()]
    assert mb == mp and len(mb) == N + 1
    sb, sp = rb.get_summary().statistics, rp.get_summary().statistics
    assert sb == sp
    assert len(rb.get_summary().chunk_indexes) > 1
    want = sorted([(2, 5)] + [(1, 1000 * k) for k in range(N)])  # channel ids from 1
    assert _indexed(bulk) == _indexed(plain) == want
