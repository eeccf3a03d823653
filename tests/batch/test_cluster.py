"""``fid batch`` on a real Dask cluster: a ``dask scheduler`` and two ``dask worker`` processes on
127.0.0.1. One worker is killed (SIGKILL, by its pid) while it runs a log: every log must still be
in the summary exactly once, the good ones fitted, the broken ones with their error and exit
code, nothing half-written; a second run fits nothing; changing one log refits that one."""

import csv
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from fid import build_spec
from fid.batch import run_batch
from tests.batch.logs import broken_logs, good_log, write_pipeline

DASK = Path(sys.executable).parent / "dask"
N_GOOD = 8


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _stop(procs):
    for p in procs:
        if p.poll() is None:
            p.terminate()
    for p in procs:
        try:
            p.wait(timeout=3)
        except subprocess.TimeoutExpired:  # a worker still closing its connections
            p.kill()
            p.wait(timeout=10)


@pytest.fixture
def cluster(tmp_path):
    """A scheduler and two single-threaded workers (no nanny: a worker's pid is the worker)."""
    if not DASK.is_file():
        pytest.skip(f"the dask command is not installed next to {sys.executable}")
    port = _free_port()
    addr = f"tcp://127.0.0.1:{port}"
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[2]))
    log = open(tmp_path / "cluster.log", "w")  # noqa: SIM115 (closed in finally)
    common = dict(stdout=log, stderr=subprocess.STDOUT, env=env, cwd=tmp_path)
    procs = [
        subprocess.Popen(
            [str(DASK), "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
            **common,
        )
    ]
    try:
        for _ in range(2):
            procs.append(
                subprocess.Popen(
                    [
                        str(DASK),
                        "worker",
                        addr,
                        "--nthreads",
                        "1",
                        "--no-dashboard",
                        "--no-nanny",
                        "--host",
                        "127.0.0.1",
                    ],
                    **common,
                )  # fmt: skip
            )
        from distributed import Client

        with Client(addr, timeout="30s") as c:
            c.wait_for_workers(2, timeout=60)
        yield addr, procs
    finally:
        _stop(procs)
        log.close()


def _rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


@pytest.mark.slow  # > 5 s: worker processes / 30 fits
def test_a_killed_worker_loses_and_duplicates_nothing_and_reruns_are_incremental(tmp_path, cluster):
    addr, procs = cluster
    logs = tmp_path / "logs"
    logs.mkdir()
    for i in range(N_GOOD):
        good_log(logs / f"good{i:02d}.csv", seed=i)
    broken = broken_logs(logs)
    spec = build_spec(write_pipeline(tmp_path))
    out = tmp_path / "out"
    worker_pids = {p.pid for p in procs[1:]}

    result: dict = {}

    def batch():
        try:
            result["r"] = run_batch([logs], out, spec, scheduler=addr, reports="html")
        except BaseException as exc:  # re-raised in the test's thread
            result["exc"] = exc

    from distributed import Client

    killed = None
    with Client(addr, timeout="30s") as c:
        pid_of = c.run(os.getpid)  # worker address -> its process id
        assert set(pid_of.values()) == worker_pids
        th = threading.Thread(target=batch)
        th.start()
        deadline = time.monotonic() + 60
        while killed is None and time.monotonic() < deadline and th.is_alive():
            done = list(out.glob("*/batch.json")) if out.is_dir() else []
            if done:  # mid-run: some logs finished, kill a worker that is running one
                busy = [w for w, keys in c.processing().items() if keys and w in pid_of]
                pids = [pid_of[w] for w in busy]
                if pids:
                    killed = pids[0]
                    os.kill(killed, signal.SIGKILL)
            time.sleep(0.02)
    th.join(timeout=120)
    assert not th.is_alive(), "the batch did not finish in 120 s"
    if "exc" in result:
        raise result["exc"]
    assert killed is not None, "no worker was seen running a log: nothing was killed"
    killed_proc = next(p for p in procs if p.pid == killed)
    assert killed_proc.wait(timeout=10) == -signal.SIGKILL

    r = result["r"]
    names = [f"good{i:02d}" for i in range(N_GOOD)] + sorted(broken)
    assert r["logs"] == len(names) and r["ok"] == N_GOOD and r["failed"] == len(broken)
    rows = _rows(out / "summary.csv")
    assert sorted(row["log"] for row in rows) == sorted(names)  # each exactly once
    by = {row["log"]: row for row in rows}
    for i in range(N_GOOD):
        row = by[f"good{i:02d}"]
        assert row["status"] == "ok" and float(row["fit_percent"]) > 90, row
        assert (out / f"good{i:02d}" / "report.html").is_file()
    runs = {x["name"]: x for x in r["runs"]}
    for name, code in broken.items():
        assert by[name]["status"] == "failed" and by[name]["error"].startswith("fid: error: ")
        assert runs[name]["exit_code"] == code, runs[name]
    # nothing half-written: no temporary or displaced folders left, one folder per log
    assert sorted(p.name for p in out.iterdir() if p.is_dir()) == sorted(names)
    assert not [p for p in out.iterdir() if p.name.startswith(".")]

    # nothing changed: nothing is fitted (the failures that would recur are not retried)
    r2 = run_batch([logs], out, spec, scheduler=addr, reports="html")
    assert r2["fitted"] == 0 and r2["unchanged"] == len(names)
    assert r2["ok"] == N_GOOD and r2["failed"] == len(broken)
    before = (out / "good03" / "fit.json").read_bytes()

    # one log changed: only that one is refitted
    good_log(logs / "good03.csv", seed=1000, a1=5.5)
    r3 = run_batch([logs], out, spec, scheduler=addr, reports="html")
    assert [x["name"] for x in r3["runs"] if x["fitted"]] == ["good03"]
    assert (out / "good03" / "fit.json").read_bytes() != before
    assert len(_rows(out / "summary.csv")) == len(names)
