"""Interrupted and concurrent runs: kill -9 during fit and report, two --force writers at once,
and the temporaries a killed writer leaves behind (removed by the next write)."""

import json
import shutil
import signal
import subprocess
import sys
import time

import pytest

from fid import cli
from fid.io._run import read_run

from .conftest import STRUCT, leftovers, spawn


def _complete(run) -> bool:
    """A run directory that reads back as a valid fid.fit/1 run (schema and signals)."""
    doc, cols = read_run(run)
    return doc.schema == "fid.fit/1" and cols["t"].size == doc.input.n_samples


@pytest.mark.parametrize("delay", [1.5, 3.0])
def test_kill_during_fit_keeps_the_old_run_or_a_complete_new_one(logs, tmp_path, delay):
    out = tmp_path / "run"
    assert (
        cli.main(["fit", str(logs / "s.csv"), "-o", str(out), *STRUCT, "--method", "ls", "-q"]) == 0
    )
    old = (out / "fit.json").read_bytes()
    p = spawn("fit", logs / "s.csv", "-o", out, *STRUCT, "--alpha", "auto", "--force", "-q")
    time.sleep(delay)
    p.send_signal(signal.SIGKILL)
    p.communicate(timeout=30)
    assert _complete(out)  # never a partial run under the final name
    new = (out / "fit.json").read_bytes()
    assert new == old or json.loads(new)["alpha"]["mode"] != json.loads(old)["alpha"]["mode"]
    # the next run removes what the killed one left, and succeeds
    assert (
        cli.main(
            ["fit", str(logs / "s.csv"), "-o", str(out), *STRUCT, "--method", "ls", "-q", "--force"]
        )
        == 0
    )
    assert leftovers(tmp_path) == []


@pytest.mark.parametrize("delay", [2.0])
def test_kill_during_report_leaves_no_partial_report_and_no_lasting_temporary(
    clean_run, tmp_path, delay
):
    run = tmp_path / "run"
    shutil.copytree(clean_run, run)
    p = spawn("report", run, "-q")
    time.sleep(delay)
    p.send_signal(signal.SIGKILL)
    p.communicate(timeout=30)
    html = run / "report.html"
    if html.exists():
        assert html.read_text().rstrip().endswith("</html>")
    mcap = run / "report.mcap"
    if mcap.exists():
        assert mcap.read_bytes()[-8:] == b"\x89MCAP0\r\n"
    assert cli.main(["report", str(run), "-q"]) == 0
    assert leftovers(run) == []  # a later run removes a killed run's temporaries


def test_stale_temporaries_of_dead_writers_are_removed_live_ones_kept(clean_run, tmp_path):
    run = tmp_path / "run"
    shutil.copytree(clean_run, run)
    dead = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"],
        capture_output=True,
        text=True,
        check=True,
    )
    dead_pid = int(dead.stdout)
    live = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        stale = run / f".report.mcap.{dead_pid}.abc123.tmp"
        stale.write_bytes(b"x" * 1000)
        busy = run / f".report.mcap.{live.pid}.def456.tmp"
        busy.write_bytes(b"y")
        assert cli.main(["report", str(run), "-q", "--only", "mcap"]) == 0
        assert not stale.exists()  # its writer is gone
        assert busy.exists()  # a concurrent writer's temporary is left alone
    finally:
        live.kill()
        live.wait()


def test_old_run_set_aside_comes_back_when_the_writer_died_between_renames(logs, tmp_path):
    from fid.report._atomic import remove_stale_temporaries

    out = tmp_path / "run"
    assert (
        cli.main(["fit", str(logs / "s.csv"), "-o", str(out), *STRUCT, "--method", "ls", "-q"]) == 0
    )
    dead = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"],
        capture_output=True,
        text=True,
        check=True,
    )
    aside = tmp_path / f".run.{int(dead.stdout)}.xyz.old"
    out.rename(aside)  # as a kill between "run -> .old" and ".tmp -> run" leaves it
    remove_stale_temporaries(out)
    assert _complete(out) and not aside.exists()


def test_two_force_writers_at_once(logs, tmp_path):
    out = tmp_path / "run"
    assert (
        cli.main(["fit", str(logs / "s.csv"), "-o", str(out), *STRUCT, "--method", "ls", "-q"]) == 0
    )
    for _ in range(1):
        procs = [
            spawn("fit", logs / "s.csv", "-o", out, *STRUCT, "--method", m, "--force", "-q")
            for m in ("ls", "nc-ls")
        ]
        results = [(p.wait(timeout=120), p.stderr.read()) for p in procs]
        for rc, err in results:
            assert rc in (0, 5), err
            if rc == 5:
                lines = err.strip().splitlines()
                assert len(lines) == 1 and lines[0].startswith("fid: error: "), err
        assert any(rc == 0 for rc, _ in results), results
        assert _complete(out)
        assert leftovers(tmp_path) == []


@pytest.mark.parametrize("jobs", ["1", "2"])
def test_ctrl_c_during_a_search_exits_130_and_leaves_nothing(tmp_path, jobs):
    """Ctrl-C (SIGINT to the foreground group: fid and the workers of its searches) ends the
    run with one line and exit 130 — typer hands back Ctrl-C as an exit code, which fid once
    read as 0 — and leaves no run, no temporary and no worker process."""
    import os

    from tests.conftest import ROOT

    log = ROOT / "benchmarks" / "data" / "real" / "tclab_step" / "step_test_data.csv"
    out = tmp_path / "run"
    env_jobs = dict(os.environ, FID_JOBS=jobs)
    p = subprocess.Popen(
        [sys.executable, "-m", "fid", "fit", str(log), "-o", str(out), "--alpha", "auto",
         "--n", "auto", "--m", "auto", "--delay", "auto", "--validate", "0.3",
         "--t-col", "Time", "--u-col", "Q1", "--y-col", "T1", "-q"],
        env={**env_jobs, "PYTHONPATH": str(ROOT)}, stdout=subprocess.PIPE,
        stderr=subprocess.PIPE, text=True, start_new_session=True,
    )  # fmt: skip
    time.sleep(4.0)  # the order search (about 5 s of a 10 s run)
    assert p.poll() is None, p.communicate()
    os.killpg(p.pid, signal.SIGINT)
    _, err = p.communicate(timeout=30)
    assert p.returncode == 130, err
    assert err.strip().splitlines() == ["fid: interrupted"]
    assert not out.exists() and leftovers(tmp_path) == []
    time.sleep(0.5)
    with pytest.raises(ProcessLookupError):  # the group is gone: no worker outlived fid
        os.killpg(p.pid, 0)
