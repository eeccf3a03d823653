"""``fid batch``: every log a Dask task, on a LocalCluster or on a scheduler given by address."""

from __future__ import annotations

import logging
import os
import shutil
import time
import uuid
from collections.abc import Callable
from pathlib import Path

from ..errors import FidError, SpecError
from ._discover import discover_logs
from ._tasks import pipeline_hash, run_log

__all__ = ["BatchProgress", "resolve_scheduler", "run_batch"]

#: ``progress(done, failed, running, total)``: called as logs finish (and every half second)
BatchProgress = Callable[[int, int, int, int], None]


def resolve_scheduler(flag: str | None, spec) -> str | None:
    """The scheduler address: ``--scheduler``, else ``FID_SCHEDULER``, else the pipeline's
    ``scheduler`` key, else None (a LocalCluster)."""
    for value in (flag, os.environ.get("FID_SCHEDULER"), getattr(spec, "scheduler", None)):
        if value:
            return str(value)
    return None


def _connect(scheduler: str | None, workers: int | None):
    from distributed import Client, LocalCluster

    if scheduler is None:
        n = workers or os.cpu_count() or 1
        cluster = LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=logging.ERROR,
        )
        return Client(cluster), cluster, n
    try:
        client = Client(scheduler, timeout="15s")
    except (OSError, TimeoutError, ValueError) as exc:
        raise SpecError(f"cannot reach the Dask scheduler {scheduler!r}: {exc}") from None
    try:
        client.wait_for_workers(1, timeout=60)
    except TimeoutError:
        client.close()
        raise SpecError(f"the Dask scheduler {scheduler!r} has no workers after 60 s") from None
    return client, None, len(client.scheduler_info()["workers"])


def _clean_temporaries(out: Path, names) -> None:
    """Remove what attempts of a killed worker left (hidden ``.NAME.*.tmp`` / ``.old``)."""
    prefixes = tuple(f".{n}." for n in names)
    for p in out.iterdir():
        if p.name.startswith(prefixes) and p.name.endswith((".tmp", ".old")):
            shutil.rmtree(p, ignore_errors=True) if p.is_dir() else p.unlink(missing_ok=True)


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
        Replace run folders that ``fid batch`` did not write, and an existing summary table or
        fleet report outside OUT.
    summary : str or Path, optional
        The summary table [default: OUT/summary.csv]; inside OUT it is replaced on every
        batch.
    fleet : dict, optional
        Keyword arguments of :func:`fid.pipeline.commands.summarise_dir` (times, units,
        false-alarm rate, ``html``, ``rrd``).
    progress : callable, optional
        :data:`BatchProgress`.

    Returns
    -------
    dict
        ``logs``, ``ok``, ``failed``, ``fitted`` (attempted this run), ``unchanged``,
        ``workers``, ``scheduler``, ``summary`` (path), ``outliers``, ``drifting``,
        ``seconds`` (``startup``, ``tasks``, ``summary``, ``total``) and ``runs``: per log the
        task's small result dict.

    Raises
    ------
    SpecError
        Bad ``workers``, or a scheduler that cannot be reached or has no workers.
    DataError
        LOGS match no log.
    OutputError
        OUT cannot be made.
    """
    from distributed import as_completed

    from ..errors import OutputError
    from ..pipeline.commands import summarise_dir

    t0 = time.perf_counter()
    if workers is not None and workers < 1:
        raise SpecError(f"--workers must be a positive integer, got {workers}")
    if workers is not None and scheduler is not None:
        raise SpecError("give --workers (a local cluster) or --scheduler, not both")
    from ..pipeline.commands import REPORT_KINDS

    kinds = [k.strip() for k in (reports or "").split(",") if k.strip()]
    if reports is not None and (not kinds or any(k not in REPORT_KINDS for k in kinds)):
        raise SpecError(f"--reports takes {','.join(REPORT_KINDS)} or none, got {reports!r}")
    fa = (fleet or {}).get("false_alarm", 0.01)
    if not 0 < fa < 1:
        raise SpecError(f"--false-alarm must be in (0, 1), got {fa}")
    found = discover_logs(logs)
    out = Path(out).absolute()
    # the summary and fleet reports inside OUT are fid batch's own and are replaced on every
    # batch; one elsewhere is replaced only with --force (checked before any work)
    from ..report import check_writable_target

    for path, kind in ((summary, "summary table"), *(((fleet or {}).get(k), "fleet report")
                                                     for k in ("html", "rrd"))):  # fmt: skip
        if path is not None and not Path(path).absolute().is_relative_to(out):
            check_writable_target(Path(path), force=force, kind=kind)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"cannot make batch folder {str(out)!r}: {exc.strerror}") from None
    phash = pipeline_hash(spec, reports=reports)
    client, cluster, n_workers = _connect(scheduler, workers)
    t_started = time.perf_counter()
    results: dict[str, dict] = {}
    try:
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
        failed = 0
        last = 0.0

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
        for fut in ac:
            lg = futures[fut]
            try:
                res = fut.result()
            except Exception as exc:  # KilledWorker (died allowed-failures times), a lost task
                res = _lost(lg, out, phash, reports, exc, force=force)
            results[lg.name] = res
            failed += res["status"] != "ok"
            now = time.perf_counter()
            if now - last > 0.5 or len(results) == len(found):
                tick()
                last = now
        t_tasks = time.perf_counter()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    _clean_temporaries(out, [lg.name for lg in found])
    summary_path = Path(summary) if summary is not None else out / "summary.csv"
    rows = summarise_dir(out, summary_path, force=True, **(fleet or {}))
    t_end = time.perf_counter()
    runs = [results[lg.name] for lg in found]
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
        "outliers": {r["log"]: r["outlier_params"] for r in rows if r["outlier"]},
        "drifting": sorted(r["log"] for r in rows if r["drift"]),
        "seconds": {
            "startup": t_started - t0,
            "tasks": t_tasks - t_started,
            "summary": t_end - t_tasks,
            "total": t_end - t0,
        },
        "runs": runs,
    }


def _lost(lg, out: Path, phash: str, reports, exc: BaseException, *, force: bool) -> dict:
    """The record of a log whose task Dask gave up on (its workers kept dying)."""
    from .. import __version__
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
