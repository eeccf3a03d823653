"""The searches' candidates side by side (fid/search/parallel.py): the same results as one
after another, failures raised as they were, serial where forking is not safe.

Each check runs in a fresh single-threaded process (``FID_JOBS=2``): the suite itself runs
with ``FID_JOBS=1`` (tests/conftest.py), and a fork from a test runner could copy a lock
another of its threads holds."""

import json
import os
import subprocess
import sys
import textwrap

import pytest

from tests.conftest import ROOT

CHECKS = textwrap.dedent(
    """
    import os, threading
    from fid.errors import IdentifiabilityError, SpecError
    from fid.search import parallel

    assert parallel.jobs() == 2, parallel.jobs()
    # results in item order, computed in other processes
    out = parallel.map_candidates(lambda x: (x * x, os.getpid()), range(5))
    assert [v for v, _ in out] == [0, 1, 4, 9, 16], out
    assert os.getpid() not in {p for _, p in out}, out
    # a candidate's own candidates run in its worker, serially
    assert parallel.map_candidates(lambda _: parallel.jobs(), [0, 1]) == [1, 1]

    def fail(x):
        if x == 2:
            raise IdentifiabilityError("candidate 2 is singular")
        return x

    try:
        parallel.map_candidates(fail, range(4))
    except IdentifiabilityError as exc:
        assert str(exc) == "candidate 2 is singular", exc
    else:
        raise AssertionError("the worker's error was not raised")

    class Odd(Exception):
        def __init__(self):
            super().__init__("odd")
            self.f = lambda: None  # cannot be pickled

    def odd(x):
        raise Odd()

    try:
        parallel.map_candidates(odd, [0, 1])
    except RuntimeError as exc:
        assert "Odd: odd" in str(exc), exc
    else:
        raise AssertionError("an unpicklable error was not reported")

    # another thread running: no fork
    stop = threading.Event()
    t = threading.Thread(target=stop.wait)
    t.start()
    try:
        assert parallel.jobs() == 1
    finally:
        stop.set()
        t.join()
    os.environ["FID_JOBS"] = "0"
    try:
        parallel.jobs()
    except SpecError as exc:
        assert "FID_JOBS" in str(exc) and "'0'" in str(exc), exc
    else:
        raise AssertionError("FID_JOBS=0 accepted")
    print("ok")
    """
)


def _env(jobs: int) -> dict:
    return {**os.environ, "FID_JOBS": str(jobs), "PYTHONPATH": str(ROOT)}


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="candidates fork only on Linux")
def test_map_candidates_in_a_single_threaded_process():
    p = subprocess.run([sys.executable, "-c", CHECKS], env=_env(2), capture_output=True,
                       text=True, timeout=120, cwd=ROOT)  # fmt: skip
    assert p.returncode == 0 and p.stdout.strip() == "ok", p.stderr


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="candidates fork only on Linux")
def test_an_automatic_fit_is_the_same_side_by_side_and_one_by_one(tmp_path):
    """α, n, m and τ searched (every map of the order and α–τ searches): fit.json is the same
    to the last digit with FID_JOBS=1 and 2 (one machine, the same code on the same inputs),
    but for the timings."""
    log = tmp_path / "log.csv"
    sim = [sys.executable, "-m", "fid", "simulate", "-o", str(log), "--num", "1,2",
           "--den", "1,5,10", "--alpha", "0.6", "--delay", "0.3", "--duration", "6",
           "--dt", "0.02", "--noise-std", "0.01", "--seed", "3"]  # fmt: skip
    p = subprocess.run(sim, env=_env(1), capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert p.returncode == 0, p.stderr
    docs = []
    for jobs in (1, 2):
        out = tmp_path / f"run{jobs}"
        argv = [sys.executable, "-m", "fid", "fit", str(log), "-o", str(out), "--alpha", "auto",
                "--n", "auto", "--max-order", "2", "--delay", "auto", "--validate", "0.3",
                "--quiet"]  # fmt: skip
        p = subprocess.run(argv, env=_env(jobs), capture_output=True, text=True, timeout=300,
                           cwd=ROOT)  # fmt: skip
        assert p.returncode == 0, p.stderr
        doc = json.loads((out / "fit.json").read_text())
        doc.pop("timings_s")
        docs.append(doc)
    assert docs[0]["structure_search"]["table"], "no order search ran"
    assert docs[0]["delay"]["mode"] == "auto" and docs[0]["alpha"]["mode"] == "auto"
    a, b = (json.dumps(d, sort_keys=True) for d in docs)
    assert a == b


def test_a_bad_fid_jobs_is_refused_before_the_run(fid, tmp_path, monkeypatch):
    """One line, exit 3, nothing written, whatever the run would search."""
    monkeypatch.setenv("FID_JOBS", "two")
    log = ROOT / "benchmarks" / "data" / "real" / "cascaded_tanks" / "est.csv"
    out = tmp_path / "run"
    r = fid("fit", log, "-o", out, "--alpha", "1", "--n", "1", "--m", "1", "--t-col", "t",
            "--u-col", "u", "--y-col", "y", "--quiet")  # fmt: skip
    r.assert_clean_error(3, "FID_JOBS must be a whole number ≥ 1, got 'two'")
    assert not out.exists()
