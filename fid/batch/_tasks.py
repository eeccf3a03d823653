"""One log's task, run on a Dask worker: hash, skip when unchanged, else fit + report + commit.

The task loads the log itself (nothing but its path travels to the worker) and returns a small
dict: the run's status, its error line and exit code, and a few numbers; never arrays.
"""

from __future__ import annotations

import hashlib
import json
import shutil
import time
import uuid
from pathlib import Path
from typing import Any

__all__ = ["BATCH_SCHEMA", "pipeline_hash", "run_log", "selected_estimate"]

BATCH_SCHEMA = "fid.batch/1"

#: exit codes of a failure that the same log and pipeline would meet again (a bad setting,
#: unusable data, an undeterminable model, no stable model): such a log is not refitted until
#: one changes
_DETERMINISTIC = (3, 4, 6, 7)


def pipeline_hash(spec, *, reports: str | None) -> str:
    """SHA-256 of what decides a log's run: the settings (not where they came from or where
    they run), the reports asked for and fid's version."""
    from .._version import __version__

    settings = {
        k: v for k, v in spec.to_dict().items() if k not in ("source", "description", "scheduler")
    }
    doc = {"settings": settings, "reports": reports, "fid_version": __version__}
    return hashlib.sha256(json.dumps(doc, sort_keys=True, default=str).encode()).hexdigest()


def selected_estimate(record) -> dict | None:
    """The selected estimate's parameter vector (a, b, and α when it was estimated) with its
    full covariance, for the fleet statistics (fit.json keeps only standard errors)."""
    import numpy as np

    from ..pipeline.joint import JointRunRecord
    from ..types import numerator_names

    if isinstance(record, JointRunRecord):  # the common model (its first log's view)
        record = record.logs[0]
    res = record.results.get(record.selected) if record.selected else None
    if res is None:
        return None
    e = res.estimate
    names = [f"a{i + 1}" for i in range(e.a.size)] + [f"b{j + 1}" for j in range(e.b.size)]
    value = list(np.concatenate([e.a, e.b]))
    cov = np.asarray(e.cov_ab, dtype=float)
    tn = list(e.theta_names)
    extra = numerator_names(e.structure.ms)[e.structure.m :]  # several inputs: b1_u2 …
    if extra and all(k in tn for k in extra):
        k = e.structure.n + e.structure.m  # [a; b] lead θ, in cov_ab's order
        idx = list(range(k)) + [tn.index(x) for x in extra]
        names, value = names + extra, value + [float(v) for b in e.numerators[1:] for v in b]
        cov = np.asarray(e.cov, dtype=float)[np.ix_(idx, idx)]
    if "alpha" in tn and all(k in tn for k in names):
        idx = [tn.index(k) for k in names + ["alpha"]]
        names, value = names + ["alpha"], value + [float(e.structure.alpha)]
        cov = np.asarray(e.cov, dtype=float)[np.ix_(idx, idx)]
    if not (np.all(np.isfinite(value)) and np.all(np.isfinite(cov))):
        return None
    return {
        "method": e.method,
        "names": names,
        "value": [float(v) for v in value],
        "cov": [[float(c) for c in row] for row in cov],
    }


def run_log(
    path: str | tuple[str, ...],
    name: str,
    out: str,
    spec,
    *,
    pipeline_sha256: str,
    reports: str | None = "rrd,mcap,html",
    refit: bool = False,
    force: bool = False,
) -> dict:
    """Fit and report one log into ``OUT/<name>/`` unless its last run there is current.

    Parameters
    ----------
    path : str or tuple of str
        The log (absolute), or a group's logs (``fid batch --joint``: one model of them).
    name : str
        Its run name.
    out : str
        The batch output folder (absolute).
    spec : PipelineSpec
        The settings.
    pipeline_sha256 : str
        :func:`pipeline_hash` of ``spec`` (computed once on the client).
    reports : str or None
        The report kinds (``fid report --only``), None for none.
    refit : bool
        Fit even when the content and pipeline hashes match the record.
    force : bool
        Replace a run folder that ``fid batch`` did not write.

    Returns
    -------
    dict
        ``name``, ``log``, ``status`` (``ok`` / ``failed``), ``fitted`` (False when skipped as
        unchanged), ``error``, ``exit_code``, ``fit_percent``, ``seconds`` (the task's wall
        time) and ``fit_seconds`` (load + fit + report).
    """
    import warnings

    # a worker's stderr is the terminal's: a library's warning (numpy's RuntimeWarning) would
    # print there raw, between the progress bar's redraws; the fit's own warnings are in
    # fit.json, the failure in batch.json
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return _run_log(path, name, out, spec, pipeline_sha256, reports, refit, force)


def _run_log(path, name, out, spec, pipeline_sha256, reports, refit, force) -> dict:
    from .._version import __version__
    from ..app.commands import fit_to_dir, report_dir
    from ..errors import FidError
    from ..io import file_sha256, read_batch_record
    from ..report import commit_batch_run, write_failed_batch_run

    t_start = time.perf_counter()
    final = Path(out) / name
    paths = list(path) if isinstance(path, list | tuple) else [path]  # a joint run: several
    if len(paths) > 1:
        path = paths
    base = {"name": name, "log": path, "fitted": False, "error": None, "exit_code": 0}
    try:
        digests = [file_sha256(Path(p)) for p in paths]
        content = digests[0] if len(digests) == 1 else hashlib.sha256(
            "\n".join(digests).encode()).hexdigest()  # fmt: skip
    except OSError as exc:
        content = None
        read_error = f"log {exc.filename!r} cannot be read: {exc.strerror or exc}"
    prev = read_batch_record(final)
    if (
        not refit
        and prev is not None
        and content is not None
        and prev.get("content_sha256") == content
        and prev.get("pipeline_sha256") == pipeline_sha256
        and (prev.get("status") == "ok" or prev.get("exit_code") in _DETERMINISTIC)
    ):
        return base | {
            "status": prev["status"],
            "error": prev.get("error"),
            "exit_code": prev.get("exit_code", 0),
            "fit_percent": prev.get("fit_percent"),
            "seconds": time.perf_counter() - t_start,
            "fit_seconds": 0.0,
        }
    record: dict[str, Any] = {
        "schema": BATCH_SCHEMA,
        "name": name,
        "log": path,
        "content_sha256": content,
        "pipeline_sha256": pipeline_sha256,
        "fid_version": __version__,
        "reports": reports,
    }
    tmp = Path(out) / f".{name}.{uuid.uuid4().hex[:12]}.tmp"
    t_fit = time.perf_counter()
    try:
        if content is None:
            from ..errors import DataError

            raise DataError(read_error)
        rec, doc = fit_to_dir(path, tmp, spec)
        if reports:
            report_dir(tmp, only=reports)
        fit_s = time.perf_counter() - t_fit
        fp = doc.metrics.fit_percent if doc.metrics is not None else None
        record |= {
            "status": "ok",
            "error": None,
            "exit_code": 0,
            "fit_percent": fp,
            "t0": doc.input.t0,
            "estimate": selected_estimate(rec),
            "seconds": fit_s,
        }
        commit_batch_run(tmp, final, record, force=force)
        return base | {
            "status": "ok",
            "fitted": True,
            "fit_percent": fp,
            "seconds": time.perf_counter() - t_start,
            "fit_seconds": fit_s,
        }
    except Exception as exc:  # a FidError, or a bug (exit code 1, fitted again next time)
        shutil.rmtree(tmp, ignore_errors=True)
        code = exc.exit_code if isinstance(exc, FidError) else 1
        msg = " ".join(str(exc).split())
        if not isinstance(exc, FidError):
            msg = f"internal error: {type(exc).__name__}: {msg}"
        record |= {"status": "failed", "error": msg, "exit_code": code}
        try:
            write_failed_batch_run(final, record, force=force)
        except FidError as exc2:  # the failure cannot even be recorded: say both
            msg = f"{msg} (and {' '.join(str(exc2).split())})"
        return base | {
            "status": "failed",
            "fitted": True,
            "error": msg,
            "exit_code": code,
            "fit_percent": None,
            "seconds": time.perf_counter() - t_start,
            "fit_seconds": time.perf_counter() - t_fit,
        }
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
