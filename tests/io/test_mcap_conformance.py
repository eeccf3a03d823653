"""The MCAP conformance corpus used as the MCAP project's own runners use it: every real file in
``../shared/corpus/mcap-conformance`` (made by the MCAP project's generator, byte-identical to
the official ones) is read by fid and what fid reports is compared with the records its JSON
twin lists — channels, schemas, message counts per channel, first and last log time,
attachment and metadata counts, and every message (channel, times, sequence, bytes).

Three readers: ``fid inspect --json`` (through the CLI, in-process), the Python reader's scan
(the messages ``load`` decodes from), and the Rust path (rerun's MCAP reader, used by ``load``
for files of 4 MiB or more): its summary, and the raw messages fid's fast path streams, where it
applies (files with statistics; the rest go to the Python reader).

The rebuilt files of ``test_mcap_corpus.py`` stay: they are written by the Python mcap writer,
a case the corpus (the Go/TypeScript generator) lacks.
"""

import json

import numpy as np
import pytest

from tests.conftest import ROOT
from tests.io.mcap_files import conformance_messages

CORPUS = ROOT.parent / "shared" / "corpus" / "mcap-conformance"
PAIRS = (
    sorted((p, p.with_suffix(".json")) for p in CORPUS.rglob("*.mcap")) if CORPUS.is_dir() else []
)
pytestmark = pytest.mark.skipif(not PAIRS, reason=f"no conformance corpus at {CORPUS}")


def _twin(spec: dict) -> dict:
    """What the JSON twin lists, as fid reports it: data-section records only (the summary
    repeats schemas and channels)."""
    schemas, channels, n_att, n_meta = {}, {}, 0, 0
    for rec in spec["records"]:
        kind, f = rec["type"], dict(rec["fields"])
        if kind == "DataEnd":
            break
        if kind == "Schema":
            schemas[int(f["id"])] = (f["name"], f["encoding"])
        elif kind == "Channel":
            channels[int(f["id"])] = (f["topic"], f["message_encoding"], int(f["schema_id"]))
        elif kind == "Attachment":
            n_att += 1
        elif kind == "Metadata":
            n_meta += 1
    messages = conformance_messages(spec)
    per = {}
    for cid, log, _, _, _ in messages:
        c = per.setdefault(cid, [0, log, log])
        c[0], c[1], c[2] = c[0] + 1, min(c[1], log), max(c[2], log)
    logs = [m[1] for m in messages]
    return {
        "schemas": schemas,
        "channels": channels,
        "attachments": n_att,
        "metadata": n_meta,
        "messages": messages,
        "per_channel": per,
        "first": min(logs) if logs else None,
        "last": max(logs) if logs else None,
    }


def _inspect_json(path, capsys) -> dict:
    from fid.cli import main

    capsys.readouterr()
    assert main(["inspect", "--json", str(path)]) == 0
    return json.loads(capsys.readouterr().out)


def test_corpus_is_real():
    assert len(PAIRS) >= 400
    for p, j in PAIRS:
        assert j.is_file(), j
        assert p.read_bytes()[:8] == b"\x89MCAP0\r\n", p  # real files, not LFS pointers


@pytest.mark.parametrize("group", sorted({p.parent.name for p, _ in PAIRS}))
def test_inspect_and_python_scan_agree_with_the_twins(group, capsys):
    from fid.io._mcap_scan import Scan

    for path, twin_path in (pair for pair in PAIRS if pair[0].parent.name == group):
        want = _twin(json.loads(twin_path.read_text()))
        doc = _inspect_json(path, capsys)
        where = path.name
        assert doc["complete"] and doc["error"] is None, where
        assert doc["messages"] == len(want["messages"]), where
        assert doc["schemas"] == len({k for k in want["schemas"] if k}), where
        assert (doc["attachments"], doc["metadata"]) == (want["attachments"], want["metadata"])
        assert (doc["log_time_first_ns"], doc["log_time_last_ns"]) == (
            want["first"],
            want["last"],
        ), where
        got = {c["id"]: c for c in doc["channels"]}
        assert set(got) == set(want["channels"]), where
        for cid, (topic, enc, sid) in want["channels"].items():
            c = got[cid]
            assert (c["topic"], c["message_encoding"]) == (topic, enc), where
            name, s_enc = want["schemas"].get(sid, (None, None))
            assert (c["schema"], c["schema_encoding"]) == (name, s_enc), where
            n, first, last = want["per_channel"].get(cid, [0, None, None])
            assert c["message_count"] == n, where
            if n:
                assert (c["log_time_first_ns"], c["log_time_last_ns"]) == (first, last), where
        # the Python reader: every message, in file order, byte for byte
        scan = Scan(path)
        seen = [
            (m.channel_id, m.log_time, m.publish_time, m.sequence, m.data) for m in scan.messages()
        ]
        assert seen == want["messages"] and scan.complete and scan.error is None, where


@pytest.mark.parametrize("group", sorted({p.parent.name for p, _ in PAIRS}))
def test_rust_reader_agrees_with_the_twins(group):
    """rerun's MCAP reader (fid's fast path): the summary it builds, and the raw messages
    fid streams through it, per topic, on the files that have statistics (fid's condition for
    the fast path)."""
    from fid.io._mcap_rerun import _reader_class, _stream

    McapReader = _reader_class()
    checked = 0
    for path, twin_path in (pair for pair in PAIRS if pair[0].parent.name == group):
        spec = json.loads(twin_path.read_text())
        want, where = _twin(spec), path.name
        try:
            info = McapReader(str(path)).info()
        except ValueError as exc:
            # rerun refuses two legal kinds of file; fid's fast path then declines (read_rerun
            # raises Unsupported) and the Python reader reads them: no summary section, and a
            # summary that repeats channels but not their schemas (those are in the data section)
            records = {r["type"] for r in spec["records"]}
            feats = set(spec["meta"]["variant"]["features"])
            no_summary = "does not contain a summary" in str(exc) and "Statistics" not in records
            no_schema = "unknown schema" in str(exc) and "rch" in feats and "rsh" not in feats
            assert no_summary or no_schema, (where, str(exc))
            continue
        # rerun counts attachments and metadata from the summary's index records (a file
        # without AttachmentIndex records reports 0 although its Statistics say 1); fid's own
        # counts (inspect, above) come from the records themselves
        kinds = [r["type"] for r in spec["records"]]
        assert (info.attachment_count, info.metadata_count) == (
            kinds.count("AttachmentIndex"),
            kinds.count("MetadataIndex"),
        ), where
        if not info.statistics_present:
            continue  # fid sends these to the Python reader
        checked += 1
        assert info.message_count == len(want["messages"]), where
        if want["messages"]:
            assert (info.message_start_time_ns, info.message_end_time_ns) == (
                want["first"],
                want["last"],
            ), where
        # rerun lists the channels the summary repeats (none without "rch": then fid's fast
        # path finds no topic and declines)
        after = kinds[kinds.index("DataEnd") :]
        in_summary = {
            int(dict(r["fields"])["id"])
            for r in spec["records"][len(kinds) - len(after) :]
            if r["type"] == "Channel"
        }
        chans = {ch.id: ch for ch in info.channels}
        assert set(chans) == in_summary, where
        if not in_summary:
            continue
        for cid, (topic, enc, sid) in want["channels"].items():
            ch = chans[cid]
            assert (ch.topic, ch.message_encoding) == (topic, enc), where
            assert (ch.message_count or 0) == want["per_channel"].get(cid, [0])[0], where
            if sid:
                assert (ch.schema.name, ch.schema.encoding) == want["schemas"][sid], where
        topics = sorted({t for t, _, _ in want["channels"].values()})
        if not want["messages"]:
            continue
        cols = _stream(McapReader, path, "raw", topics)
        for cid, (topic, _, _) in want["channels"].items():
            logs = [m[1] for m in want["messages"] if m[0] == cid]
            if logs:
                if topic not in cols:
                    # rerun finds chunks through the chunk index: without one it streams
                    # nothing, fid's fast path reads 0 of the N messages and declines
                    assert "chx" not in set(spec["meta"]["variant"]["features"]), where
                    continue
                np.testing.assert_array_equal(np.sort(cols[topic]["log"]), sorted(logs))
    if group in ("OneMessage", "TenMessages"):
        assert checked > 0  # the fast path is exercised, not skipped everywhere
