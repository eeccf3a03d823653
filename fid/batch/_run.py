"""``fid batch``: every log a Dask task, on a LocalCluster or on a scheduler given by address."""

from __future__ import annotations

import os
import re
import shutil
import time
import uuid
from collections.abc import Callable
from pathlib import Path

from ..errors import FidError, SpecError
from ._cluster import WORKER_TIMEOUT, check_scheduler_address, connect, resolve_scheduler
from ._discover import discover_logs
from ._joint import JOINT_DIR, joint_groups
from ._tasks import pipeline_hash, run_log

__all__ = ["BatchProgress", "resolve_scheduler", "run_batch"]

#: ``progress(done, failed, running, total)``: called as logs finish (and every half second)
BatchProgress = Callable[[int, int, int, int], None]


#: s to fetch a finished task's result before it is waited for again (its worker may be gone)
RESULT_TIMEOUT = 2.0

#: the exact names of fid's temporaries in OUT (group ``name``: the log's run name)
_TEMPORARIES = tuple(
    re.compile(p)
    for p in (
        r"\.(?P<name>.+)\.[0-9a-f]{12}\.tmp",  # a task's folder (fid.batch._tasks)
        r"\.\.(?P<name>.+)\.[0-9a-f]{12}\.tmp\.\d+\.[a-z0-9_]{8}\.(?:tmp|old)",  # its run's writer
        r"\.(?P<name>.+)\.\d+\.[a-z0-9_]{8}\.(?P<old>tmp|old)",  # a failure record's writer
        r"\.(?P<name>.+)\.[a-z0-9_]{8}\.(?P<old>old)",  # a run set aside by a commit
    )
)


def _clean_temporaries(out: Path, names) -> None:
    """Remove what attempts of a killed worker or a killed batch left in OUT — only that, by
    the exact names fid gives its temporaries (:data:`_TEMPORARIES`): a run set aside as
    ``.NAME[.PID].XXXXXXXX.old`` goes back to ``OUT/NAME`` when nothing took its place. Only
    between batches (two batches into one OUT at once are not supported)."""
    names = set(names)
    for p in sorted(out.iterdir()):
        m = next((m for rx in _TEMPORARIES if (m := rx.fullmatch(p.name))), None)
        if m is None or m["name"] not in names:
            continue
        final = out / m["name"]
        if p.name.endswith(".old") and not os.path.lexists(final):
            os.replace(p, final)  # killed between the two renames of a commit: the old run
            continue
        shutil.rmtree(p, ignore_errors=True) if p.is_dir() else p.unlink(missing_ok=True)


def _check_settings(workers, scheduler, reports, summary, fleet: dict) -> None:
    """Every setting of a batch, before any log is looked at or fitted (SpecError)."""
    from ..app.commands import REPORT_KINDS
    from ..fleet._table import _compile
    from ..limits import MAX_WORKERS_PER_CORE
    from ..report import TABLE_FORMATS, table_format

    if workers is not None:
        most = MAX_WORKERS_PER_CORE * (os.cpu_count() or 1)
        if isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= most:
            raise SpecError(
                f"--workers must be an integer from 1 to {most} ({MAX_WORKERS_PER_CORE} per "
                f"core; each worker is a process of ~0.3 GB), got {workers}"
            )
        if scheduler is not None:
            raise SpecError("give --workers (a local cluster) or --scheduler, not both")
    if scheduler is not None:
        check_scheduler_address(scheduler)
    kinds = [k.strip() for k in (reports or "").split(",") if k.strip()]
    if reports is not None and (not kinds or any(k not in REPORT_KINDS for k in kinds)):
        raise SpecError(f"--reports takes {','.join(REPORT_KINDS)} or none, got {reports!r}")
    fa = fleet.get("false_alarm", 0.01)
    if not 0 < fa < 1:
        raise SpecError(f"--false-alarm must be in (0, 1), got {fa}")
    if summary is not None:
        table_format(Path(summary), TABLE_FORMATS)
    for key, suffix in (("html", ".html"), ("rrd", ".rrd")):
        path = fleet.get(key)
        if path is not None and Path(path).suffix.lower() != suffix:
            raise SpecError(f"--{key} must name a {suffix} file, got {str(path)!r}")
    _compile(fleet.get("time_pattern"), "t", "--time-pattern")
    _compile(fleet.get("unit_pattern"), "unit", "--unit-pattern")


def _is_summary(path: Path) -> bool:
    """Whether ``path`` is a summary table fid wrote (its header starts ``log,status,``)."""
    try:
        with open(path, "rb") as f:
            return f.read(64).startswith(b"log,status,")
    except OSError:
        return False


def _reserved(out: Path, own) -> set[str]:
    """Run names OUT already uses for something other than a run folder: its files (with
    OUT = LOGS, the logs) and the batch's own outputs inside it."""
    names = {Path(p).absolute().name for p in own if Path(p).absolute().parent == out}
    if out.is_dir():
        names |= {p.name for p in out.iterdir() if not p.is_dir() or p.is_symlink()}
    return names


def run_batch(
    logs,
    out,
    spec,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    reports: str | None = "rrd,mcap,html",
    refit: bool = False,
    force: bool = False,
    summary=None,
    fleet: dict | None = None,
    progress: BatchProgress | None = None,
    joint: bool = False,
) -> dict:
    """Fit and report every log as a Dask task, then write the fleet summary.

    Parameters
    ----------
    logs : iterable of str or Path
        Files, folders and globs (:func:`fid.batch.discover_logs`).
    out : str or Path
        The batch output folder (created when missing): ``OUT/<name>/`` per log.
    spec : PipelineSpec
        The settings of every fit.
    workers : int, optional
        Worker processes of the LocalCluster [default: the cores]; not with ``scheduler``.
    scheduler : str, optional
        ``tcp://HOST:PORT`` of a running Dask scheduler (its workers must see the same paths
        and have fid installed).
    reports : str or None
        The reports of each run (``fid report --only``), None for none.
    refit : bool
        Fit every log, even those whose run is current.
    force : bool
        Replace run folders that ``fid fit`` wrote (not ``fid batch``), and an existing summary
        table or fleet report outside OUT. A folder holding anything fid did not write is never
        replaced, nor is a log.
    summary : str or Path, optional
        The summary table [default: OUT/summary.csv]; inside OUT it is replaced on every
        batch.
    fleet : dict, optional
        Keyword arguments of :func:`fid.app.commands.summarise_dir` (times, units,
        false-alarm rate, ``html``, ``rrd``).
    progress : callable, optional
        :data:`BatchProgress`.
    joint : bool
        Also fit one model per group of logs (a unit of ``fleet["unit_pattern"]``, else all
        the logs) jointly into ``OUT/joint/<group>/`` (:func:`fid.batch.joint_groups`), after
        the per-log runs; redone when a member log or the pipeline changed.

    Returns
    -------
    dict
        ``logs``, ``ok``, ``failed``, ``fitted`` (attempted this run), ``unchanged``,
        ``joint`` (with ``joint``: per group its task's result dict, and ``joint_notes``, what
        was not pooled),
        ``workers``, ``scheduler``, ``summary`` (path), ``outliers``, ``drifting``,
        ``seconds`` (``startup``, ``tasks``, ``summary``, ``total``) and ``runs``: per log the
        task's small result dict.

    Raises
    ------
    SpecError
        A bad setting (``workers``, ``reports``, the summary's suffix, a pattern, the
        false-alarm rate, the scheduler's address), all checked before any log is fitted; a
        scheduler that cannot be reached or has no workers.
    DataError
        LOGS match no log.
    OutputError
        OUT cannot be made, the summary or a fleet report exists outside OUT (without
        ``force``) or is a log, or the summary cannot be written (a full disk).
    """
    from ..app.commands import summarise_dir
    from ..errors import OutputError
    from ..report import check_writable_target
    from ..report._atomic import check_not_input

    t0 = time.perf_counter()
    fleet = dict(fleet or {})
    _check_settings(workers, scheduler, reports, summary, fleet)
    out = Path(out).absolute()
    summary_path = Path(summary) if summary is not None else out / "summary.csv"
    own = [(summary_path, "summary table")]
    own += [(Path(fleet[k]), "fleet report") for k in ("html", "rrd") if fleet.get(k) is not None]
    # with OUT = LOGS an earlier batch's summary.csv is among the logs: it is not one
    mine = [summary_path] if summary is None and _is_summary(summary_path) else []
    reserved = _reserved(out, [p for p, _ in own]) | ({JOINT_DIR} if joint else set())
    found = discover_logs(logs, exclude=mine, reserved=reserved)
    groups, joint_notes = joint_groups(found, fleet.get("unit_pattern")) if joint else ([], [])
    # the summary and fleet reports inside OUT are fid batch's own and are replaced on every
    # batch; one elsewhere only with --force; none may be a log (checked before any work)
    inputs = [lg.path for lg in found]
    for path, kind in own:
        if path.absolute().is_relative_to(out):
            check_not_input(path, inputs, kind=kind)
        else:
            check_writable_target(path, force=force, kind=kind, inputs=inputs)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"cannot make batch folder {str(out)!r}: {exc.strerror}") from None
    _clean_temporaries(out, [lg.name for lg in found])  # what a killed batch left
    phash = pipeline_hash(spec, reports=reports)
    client, cluster, n_workers = connect(scheduler, workers)
    t_started = time.perf_counter()
    try:
        results = _run_tasks(
            client, cluster, found, out, spec, phash, reports, refit, force, progress
        )
        joint_results: dict[str, dict] = {}
        if groups:  # one model per group, once every log's own run is done
            out_j = out / JOINT_DIR
            try:
                out_j.mkdir(exist_ok=True)
            except OSError as exc:
                raise OutputError(f"cannot make {str(out_j)!r}: {exc.strerror}") from None
            _clean_temporaries(out_j, [g.name for g in groups])
            joint_results = _run_tasks(
                client, cluster, groups, out_j, spec, phash, reports, refit, force, progress
            )
        t_tasks = time.perf_counter()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    _clean_temporaries(out, [lg.name for lg in found])
    runs = [results[lg.name] for lg in found]
    rows = summarise_dir(
        out,
        summary_path,
        force=True,
        logs={r["name"]: (None if r["status"] == "ok" else r["error"]) for r in runs},
        **fleet,
    )
    t_end = time.perf_counter()
    return {
        "out": str(out),
        "logs": len(runs),
        "ok": sum(r["status"] == "ok" for r in runs),
        "failed": sum(r["status"] != "ok" for r in runs),
        "fitted": sum(bool(r["fitted"]) for r in runs),
        "unchanged": sum(not r["fitted"] for r in runs),
        "workers": n_workers,
        "scheduler": scheduler or "local",
        "summary": str(summary_path),
        "outliers": {r.log: r.fleet["outlier_params"] for r in rows if r.fleet["outlier"]},
        "drifting": sorted(r.log for r in rows if r.fleet["drift"]),
        "seconds": {
            "startup": t_started - t0,
            "tasks": t_tasks - t_started,
            "summary": t_end - t_tasks,
            "total": t_end - t0,
        },
        "runs": runs,
        "joint": [joint_results[g.name] for g in groups],
        "joint_notes": joint_notes,
    }


def _workers_now(client, cluster) -> int | None:
    """0 when the cluster has no worker now, else a positive count (None when it cannot be
    asked); a remote scheduler is asked for one worker's record, not a thousand."""
    try:
        if cluster is not None:
            return len(cluster.scheduler.workers)
        return len(client.scheduler_info(n_workers=1)["workers"])
    except Exception:  # the scheduler is busy or gone: unknown, not zero
        return None


def _run_tasks(client, cluster, found, out, spec, phash, reports, refit, force, progress):
    """Submit a task per log and collect every result; a log whose task Dask gave up on (its
    workers kept dying), or that waited :data:`WORKER_TIMEOUT` s with no worker in the
    cluster, is recorded as failed, so the batch always ends."""
    from distributed import as_completed

    token = uuid.uuid4().hex[:8]
    futures = {}
    for lg in found:
        fut = client.submit(
            run_log,
            lg.path,
            lg.name,
            str(out),
            spec,
            pipeline_sha256=phash,
            reports=reports,
            refit=refit,
            force=force,
            key=f"fid-batch-{token}-{lg.name}",
            retries=2,
            pure=False,
        )
        futures[fut] = lg
    results: dict[str, dict] = {}
    failed = 0

    def tick() -> None:
        if progress is None:
            return
        try:
            running = sum(len(v) for v in client.processing().values())
        except Exception:  # the scheduler is busy or a worker is leaving: draw without it
            running = 0
        left = len(found) - len(results)
        progress(len(results), failed, min(running, left), len(found))

    tick()
    ac = as_completed(list(futures), with_results=False)
    last_tick = last_look = time.perf_counter()
    no_worker_since: float | None = None
    abandoned: set = set()
    while not ac.is_empty():
        batch = ac.next_batch(block=False)
        if not batch:
            time.sleep(0.1)
        for fut in batch:
            lg = futures[fut]
            if lg.name in results:
                continue
            try:
                # a finished task's result lives on its worker: when that worker dies before
                # it is fetched, the key is computed again, and result() would wait for a
                # worker that may never come (a cluster left without workers): bounded, and
                # the task waited for again, the no-worker timeout below ending the wait
                res = fut.result(timeout=RESULT_TIMEOUT)
            except TimeoutError:
                ac.add(fut)
                continue
            except Exception as exc:  # KilledWorker (died allowed-failures times), a lost task
                res = _lost(lg, out, phash, reports, exc, force=force)
            results[lg.name] = res
            failed += res["status"] != "ok"
        now = time.perf_counter()
        if now - last_look > 1.0:
            last_look = now
            n = _workers_now(client, cluster)
            no_worker_since = (no_worker_since or now) if n == 0 else None
            if no_worker_since is not None and now - no_worker_since > WORKER_TIMEOUT:
                why = TimeoutError(f"the cluster had no worker for {WORKER_TIMEOUT:g} s")
                for fut, lg in futures.items():
                    if lg.name not in results and fut not in abandoned:
                        abandoned.add(fut)
                        results[lg.name] = _lost(lg, out, phash, reports, why, force=force)
                        failed += 1
                        fut.cancel()
                break
        if now - last_tick > 0.5 or len(results) == len(found):
            tick()
            last_tick = now
    tick()
    return results


def _lost(lg, out: Path, phash: str, reports, exc: BaseException, *, force: bool) -> dict:
    """The record of a log whose task Dask gave up on (its workers kept dying)."""
    from .._version import __version__
    from ..report import write_failed_batch_run

    msg = f"the task failed on the cluster: {type(exc).__name__}: {' '.join(str(exc).split())}"
    record = {
        "schema": "fid.batch/1",
        "name": lg.name,
        "log": lg.path,
        "content_sha256": None,
        "pipeline_sha256": phash,
        "fid_version": __version__,
        "reports": reports,
        "status": "failed",
        "error": msg,
        "exit_code": 1,
    }
    try:
        write_failed_batch_run(out / lg.name, record, force=force)
    except FidError:
        pass
    return {
        "name": lg.name,
        "log": lg.path,
        "status": "failed",
        "fitted": True,
        "error": msg,
        "exit_code": 1,
        "fit_percent": None,
        "seconds": None,
        "fit_seconds": None,
    }
