"""Smoke tests through real processes — the only ones besides ``make demo``/``make batch``.

Everything else runs the command line in-process (``tests/conftest.py``: ``fid.cli.main``); these
check what only a process can show: the installed entry point, ``python -m fid``, an exit code
and the one stderr line as the operating system sees them, the import cost of the CLI, and
that the in-process harness writes what a real process writes.
"""

import json
import os
import shutil
import sys
from pathlib import Path

import pytest

from tests.conftest import ROOT, Result, run_in_process, run_process

SAMPLE = ROOT / "sample_data" / "paper_example.csv"
PAPER = ["--num", "1,2", "--den", "1,5,10", "--alpha", "0.6"]


def _entry_point() -> str | None:
    exe = Path(sys.executable).parent / "fid"
    if exe.is_file() and os.access(exe, os.X_OK):
        return str(exe)
    return shutil.which("fid")


def test_smoke_installed_entry_point(tmp_path):
    import subprocess

    exe = _entry_point()
    if exe is None:
        pytest.skip("no installed `fid` entry point (pip install -e . makes one)")
    env = dict(os.environ)
    env.pop("FID_DEBUG", None)
    p = subprocess.run([exe, "--version"], capture_output=True, text=True, env=env)
    assert p.returncode == 0 and p.stdout.startswith("fid "), p.stdout + p.stderr
    # an error: the documented code as the process's exit status, one line, no traceback
    p = subprocess.run(
        [exe, "simulate", "-o", str(tmp_path / "out.txt"), *PAPER],
        capture_output=True,
        text=True,
        env=env,
    )
    line = Result.of_process(p).assert_clean_error(3, ".txt")
    assert line.startswith("fid: error: output ")
    assert list(tmp_path.iterdir()) == []
    # a usage error is exit 2
    p = subprocess.run([exe, "fit", "--bogus"], capture_output=True, text=True, env=env)
    Result.of_process(p).assert_clean_error(2, "--bogus")


def test_smoke_python_m_fid_help_lists_commands():
    r = run_process("--help")
    assert r.rc == 0
    assert "simulate" in r.out and "Exit codes" in r.out


def test_smoke_cli_import_is_light():
    # `fid --help` must not pay for numerics: importing the CLI loads no numpy/scipy/pandas.
    # Only a fresh interpreter can tell (this one has them all loaded).
    import subprocess

    code = (
        "import sys, fid.cli; bad=[m for m in ('numpy','scipy','pandas','pyarrow','rerun') "
        "if m in sys.modules]; print(bad)"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert res.stdout.strip() == "[]", res.stdout + res.stderr


def test_smoke_process_and_in_process_runs_agree(tmp_path):
    """The same ``fid fit`` in a real process and through ``cli.main`` here: the same exit code,
    stderr and fit.json (but the timings) — so the in-process tests test what users run."""
    args = ["--alpha", "0.6", "--n", "2", "--m", "2", "--method", "ls,rls", "--validate", "0.3"]
    a = run_process("fit", SAMPLE, "-o", tmp_path / "a", *args)
    b = run_in_process("fit", SAMPLE, "-o", tmp_path / "b", *args)
    assert a.rc == b.rc == 0, (a.err, b.err)
    assert a.out == b.out
    assert a.err.replace(str(tmp_path / "a"), "RUN") == b.err.replace(str(tmp_path / "b"), "RUN")
    da, db = (json.loads((tmp_path / d / "fit.json").read_text()) for d in "ab")
    da.pop("timings_s"), db.pop("timings_s")
    assert da == db
    # an error path, in both
    bad = ["fit", SAMPLE, "-o", tmp_path / "c", "--alpha", "1.5", "--n", "2", "--m", "2"]
    a, b = run_process(*bad), run_in_process(*bad)
    assert (a.rc, a.err) == (b.rc, b.err) and a.rc == 3
