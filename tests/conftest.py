"""Shared fixtures: ``fid`` runs the command line in this process (``fid.cli.main(argv)``) as a
process would see it; ``fid_process`` spawns the real ``python -m fid`` for the few tests that
need a process (an entry point, a kill, the import cost of ``--help``)."""

import io
import os
import shutil
import subprocess
import sys
import tempfile
import warnings
from contextlib import ExitStack, contextmanager
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

# the suite already runs a test file per core (pytest-xdist): a fit's search candidates run
# one after another here, and in the processes the tests spawn (FID_JOBS is inherited);
# tests/unit/pipeline/test_parallel.py runs them side by side in processes of its own
os.environ.setdefault("FID_JOBS", "1")


@pytest.fixture(autouse=True)
def _open_loop_logs_never_look_closed(request, monkeypatch):
    """Issue 22: the closed-loop advice never fires on an open-loop log of the suite. Every
    feedback verdict the residual test reaches in this process is seen here; a test whose logs
    are closed-loop on purpose says so with ``@pytest.mark.closed_loop``."""
    if request.node.get_closest_marker("closed_loop"):
        yield
        return
    import fid.validation as validation

    real, fired = validation._feedback, []

    def seen(*args, **kwargs):
        out = real(*args, **kwargs)
        if out[0]:
            fired.append(out)
        return out

    monkeypatch.setattr(validation, "_feedback", seen)
    yield
    if fired:
        _, lag, peak, ratio = fired[0]
        pytest.fail(
            f"the feedback test fired on an open-loop log ({len(fired)}×; lag {lag:+d} at "
            f"{peak:.1f}× the bound, {ratio:.1f}× any later lag); mark a closed-loop test "
            "@pytest.mark.closed_loop"
        )


class Result:
    """What a run of the command line left: exit code, stdout, stderr."""

    def __init__(self, rc: int, out: str, err: str):
        self.rc, self.out, self.err = rc, out, err

    @classmethod
    def of_process(cls, p: subprocess.CompletedProcess) -> "Result":
        return cls(p.returncode, p.stdout, p.stderr)

    def assert_clean_error(self, code, *needles):
        """One line on stderr, the documented exit code, no traceback, the named quantity."""
        assert self.rc == code, (self.rc, self.err)
        lines = [ln for ln in self.err.splitlines() if ln.strip()]
        assert len(lines) == 1, self.err
        assert "Traceback" not in self.err
        assert lines[0].startswith("fid: error: "), lines[0]
        for n in needles:
            assert n in lines[0], (n, lines[0])
        return lines[0]


# Python's own warning filters at start-up (``python -W`` unset, a release build): what a fresh
# `python -m fid` shows. pytest records warnings itself; a run here must print them to stderr as
# the process would, or a check "nothing but fid's lines on stderr" could not fail.
_PROCESS_FILTERS = (
    ("default", DeprecationWarning, "__main__"),
    ("ignore", DeprecationWarning, None),
    ("ignore", PendingDeprecationWarning, None),
    ("ignore", ImportWarning, None),
    ("ignore", ResourceWarning, None),
)


@contextmanager
def process_warnings():
    with warnings.catch_warnings():
        warnings.resetwarnings()
        for action, category, module in reversed(_PROCESS_FILTERS):
            warnings.filterwarnings(action, category=category, module=module or "")

        def show(message, category, filename, lineno, file=None, line=None):
            sys.stderr.write(warnings.formatwarning(message, category, filename, lineno, line))

        warnings.showwarning = show  # not pytest's recorder
        yield


@contextmanager
def _fd_stream(fd: int):
    """Point file descriptor ``fd`` at a temporary file for the duration, and yield a text stream
    writing to it: Python-level writes (print, rich, click) and native ones (Rust, C libraries
    writing to fd 1/2) land in one file in the order they were made, as in a pipe."""
    buf = tempfile.TemporaryFile()
    saved = os.dup(fd)
    try:
        os.dup2(buf.fileno(), fd)
        stream = io.TextIOWrapper(
            open(os.dup(fd), "wb", buffering=0), encoding="utf-8", write_through=True
        )
        try:
            yield stream, buf
        finally:
            stream.flush()
            stream.close()
    finally:
        os.dup2(saved, fd)
        os.close(saved)


def _read(buf) -> str:
    buf.seek(0)
    text = buf.read().decode("utf-8")
    buf.close()
    return text


def run_in_process(*args, cwd=None, input=None) -> Result:
    """``fid ARGS…`` through ``fid.cli.main`` in this process, isolated like a process: its own
    stdin (``input``), stdout and stderr (file descriptors 1 and 2 included), working directory
    ``cwd``, no ``FID_DEBUG``, Python's default warning filters; all restored afterwards."""
    from fid import cli

    argv = [str(a) for a in args]
    saved_streams = sys.stdin, sys.stdout, sys.stderr
    saved_cwd = os.getcwd()
    saved_debug = os.environ.pop("FID_DEBUG", None)
    for s in (sys.stdout, sys.stderr):
        s.flush()
    with ExitStack() as stack:
        out, out_buf = stack.enter_context(_fd_stream(1))
        err, err_buf = stack.enter_context(_fd_stream(2))
        try:
            if cwd is not None:
                os.chdir(cwd)
            sys.stdin, sys.stdout, sys.stderr = io.StringIO(input or ""), out, err
            with process_warnings():
                try:
                    rc = cli.main(argv)
                except SystemExit as exc:  # what the process would exit with (entry() does)
                    rc = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
        finally:
            sys.stdin, sys.stdout, sys.stderr = saved_streams
            os.chdir(saved_cwd)
            if saved_debug is not None:
                os.environ["FID_DEBUG"] = saved_debug
    return Result(rc, _read(out_buf), _read(err_buf))


def run_process(*args, module="fid", cwd=ROOT, input=None, timeout=600) -> Result:
    """``python -m fid ARGS…`` in a real process (FID_DEBUG unset)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    env.pop("FID_DEBUG", None)
    p = subprocess.run(
        [sys.executable, "-m", module, *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd,
        env=env,
        input=input,
        timeout=timeout,
    )
    return Result.of_process(p)


@pytest.fixture
def fid():
    """Run the command line in this process: ``fid(*args, cwd=None, input=None) -> Result``."""
    return run_in_process


@pytest.fixture
def fid_process():
    """Run the real command line (``python -m fid``) in a subprocess; for smoke tests only."""
    return run_process


def rerun_cli() -> str | None:
    """The ``rerun`` executable of this environment (next to the Python running the tests, else
    on PATH), or None."""
    exe = Path(sys.executable).parent / "rerun"
    if exe.is_file() and os.access(exe, os.X_OK):
        return str(exe)
    return shutil.which("rerun")
