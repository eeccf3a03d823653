"""Independent candidates of a search, fitted side by side in forked processes.

The searches try candidates that do not depend on one another: every structure's srivc fit
in the order search (a rescue of one of them needs the order below, so the rescues of one
order wait for it), the structures whose α scans are refined, the coarse α of the α–τ
search, oe's joint starts. Each is a function of data already
in memory, so :func:`map_candidates` forks worker processes that inherit that memory (nothing
is copied or pickled on the way in) and sends back only the results, pickled. The results are
those of the same calls one after another, in the same order: each candidate runs the same
code on the same inputs (the kernels' caches are exact memos, so what another candidate
left in them changes no digit) — tests/unit/pipeline/test_parallel.py compares a whole
automatic fit both ways.

Serial (in this process) where that is better or unsafe:

- ``FID_JOBS=1`` (``FID_JOBS=N`` sets the number of processes; default: the cores this
  process may use, at most :data:`MAX_JOBS`);
- inside a worker process (a ``fid batch`` or Dask worker already runs one fit per core, and a
  candidate's own candidates run in its worker);
- in a process that runs other threads (a Dask worker without a nanny, a test runner): a fork
  copies only the calling thread, and a lock another thread held would stay locked in the
  child;
- where ``fork`` is not available (Windows; macOS, where forking a process that has loaded
  system frameworks is not safe);
- one candidate.
"""

from __future__ import annotations

import multiprocessing
import os
import pickle
import signal
import sys
import threading
from collections.abc import Callable, Sequence
from typing import Any, TypeVar

from ..errors import SpecError

__all__ = ["MAX_JOBS", "in_worker", "jobs", "map_candidates"]

T = TypeVar("T")
R = TypeVar("R")

#: the most processes a search forks (its candidates are few: 2–5 at a time)
MAX_JOBS = 4

# what the forked workers run: set before the pool forks, read by the children
_TASK: tuple[Callable[[Any], Any], Sequence[Any]] | None = None
_IN_WORKER = False


def jobs() -> int:
    """How many candidates run at once here (1: serially, in this process).

    Raises
    ------
    SpecError
        ``FID_JOBS`` is set but is not a whole number ≥ 1.
    """
    raw = os.environ.get("FID_JOBS", "").strip()
    if raw:
        try:
            asked = int(raw)
        except ValueError:
            asked = 0
        if asked < 1:
            raise SpecError(f"FID_JOBS must be a whole number ≥ 1, got {raw!r}")
    if (
        in_worker()
        or multiprocessing.parent_process() is not None
        or threading.active_count() > 1
        or not _can_fork()
    ):
        return 1
    if raw:
        return asked
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux (no fork there either)
        cores = os.cpu_count() or 1
    return max(1, min(MAX_JOBS, cores))


def in_worker() -> bool:
    """True in a worker of :func:`map_candidates` (its progress is not shown: the parent
    reports the candidates as it hands them out)."""
    return _IN_WORKER


def _can_fork() -> bool:
    return sys.platform.startswith("linux") and "fork" in multiprocessing.get_all_start_methods()


def _mark_worker() -> None:
    global _IN_WORKER
    _IN_WORKER = True
    # Ctrl-C reaches the whole process group: the parent stops the workers itself (an idle
    # worker interrupted would print multiprocessing's traceback on the way out)
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _run(i: int) -> tuple[bool, Any]:
    """Candidate i in a worker: (True, result) or (False, the exception), both pickled; an
    exception that cannot be pickled comes back as a RuntimeError naming it."""
    assert _TASK is not None  # set by map_candidates before the fork
    fn, items = _TASK
    try:
        out = fn(items[i])
    except BaseException as exc:  # noqa: BLE001 - handed to the parent, which raises it
        try:
            pickle.dumps(exc)
        except Exception:  # noqa: BLE001
            exc = RuntimeError(f"{type(exc).__name__}: {exc}")
        return False, exc
    return True, out


def map_candidates(fn: Callable[[T], R], items: Sequence[T]) -> list[R]:
    """``[fn(x) for x in items]``, the calls spread over :func:`jobs` forked processes.

    Parameters
    ----------
    fn : callable
        One candidate's fit; it may be a closure (the workers are forked, not spawned). Its
        result must pickle; it should catch the failures a candidate may have (a search
        records them) — an exception it raises is raised here, the first in item order.
    items : sequence
        The candidates.

    Returns
    -------
    list
        The results in the order of ``items``.
    """
    global _TASK
    items = list(items)
    k = min(jobs(), len(items))
    if k <= 1:
        return [fn(x) for x in items]
    from concurrent.futures import ProcessPoolExecutor

    _TASK = (fn, items)
    pool = ProcessPoolExecutor(
        k, mp_context=multiprocessing.get_context("fork"), initializer=_mark_worker
    )
    try:
        done = [f.result() for f in [pool.submit(_run, i) for i in range(len(items))]]
    except BaseException:
        # an interrupt (Ctrl-C) or a broken pool: the workers go now, nothing queued starts
        for proc in list((getattr(pool, "_processes", None) or {}).values()):
            proc.terminate()
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
        _TASK = None
    out = []
    for ok, value in done:
        if not ok:
            raise value
        out.append(value)
    return out
