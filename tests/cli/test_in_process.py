"""The in-process harness (tests/conftest.py ``fid``) sees what a process would: stdout and
stderr at the Python and the file-descriptor level, warnings under a fresh process's filters,
its own working directory and stdin, no FID_DEBUG — and leaves nothing behind."""

import json
import os
import sys
import warnings

from tests.conftest import ROOT, run_in_process

SAMPLE = ROOT / "sample_data" / "paper_example.csv"


def _fake_inspect(monkeypatch, body):
    import fid.io

    monkeypatch.setattr(fid.io, "inspect_mcap", lambda log, recover=False: body(log))
    monkeypatch.setattr(fid.io, "format_inspect", lambda doc: doc)


def test_warnings_and_native_writes_reach_the_captured_stderr(fid, monkeypatch, tmp_path):
    def body(log):
        warnings.warn("a RuntimeWarning a process would print", RuntimeWarning, stacklevel=1)
        warnings.warn("a DeprecationWarning a process hides", DeprecationWarning, stacklevel=1)
        os.write(2, b"native stderr\n")  # as a C or Rust library writes
        os.write(1, b"native stdout\n")
        return "listing"

    _fake_inspect(monkeypatch, body)
    r = fid("inspect", tmp_path / "x.mcap")
    assert r.rc == 0
    assert "a RuntimeWarning a process would print" in r.err and "native stderr" in r.err
    assert "DeprecationWarning" not in r.err
    assert r.out.splitlines() == ["native stdout", "listing"]  # in the order written


def test_cwd_stdin_and_environment_are_the_runs_own_and_restored(fid, monkeypatch, tmp_path):
    seen = {}

    def body(log):
        seen.update(cwd=os.getcwd(), stdin=sys.stdin.read(), debug=os.environ.get("FID_DEBUG"))
        raise RuntimeError("boom")  # a bug: one line, exit 1 — not a traceback (FID_DEBUG unset)

    _fake_inspect(monkeypatch, body)
    monkeypatch.setenv("FID_DEBUG", "1")
    before = (os.getcwd(), sys.stdin, sys.stdout, sys.stderr)
    r = fid("inspect", "x.mcap", cwd=tmp_path, input="from stdin")
    assert seen == {"cwd": str(tmp_path), "stdin": "from stdin", "debug": None}
    assert r.rc == 1 and r.err.startswith("fid: internal error: RuntimeError: boom")
    assert (os.getcwd(), sys.stdin, sys.stdout, sys.stderr) == before
    assert os.environ["FID_DEBUG"] == "1"


def test_a_run_after_other_runs_writes_the_same(tmp_path):
    # no state carried between in-process runs: the same fit twice, with others in between
    args = ["--alpha", "0.6", "--n", "2", "--m", "2", "--method", "ls,rls", "-q"]
    docs = []
    for i in range(2):
        r = run_in_process("fit", SAMPLE, "-o", tmp_path / f"r{i}", *args)
        assert r.rc == 0, r.err
        assert run_in_process("fit", SAMPLE, "-o", tmp_path / "x", "--alpha", "2").rc == 3
        doc = json.loads((tmp_path / f"r{i}" / "fit.json").read_text())
        doc.pop("timings_s")
        docs.append(doc)
    assert docs[0] == docs[1]
