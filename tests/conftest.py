import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


class Result:
    def __init__(self, p):
        self.rc, self.out, self.err = p.returncode, p.stdout, p.stderr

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


@pytest.fixture
def fid():
    """Run the real command line (``python -m fid``) in a subprocess."""

    def run(*args, cwd=None, input=None):
        env = dict(os.environ, PYTHONPATH=str(ROOT))
        env.pop("FID_DEBUG", None)
        p = subprocess.run(
            [sys.executable, "-m", "fid", *map(str, args)],
            capture_output=True,
            text=True,
            cwd=cwd,
            env=env,
            input=input,
            timeout=600,
        )
        return Result(p)

    return run
