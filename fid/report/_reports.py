"""``fid report``: the Rerun recording, the MCAP report and the HTML page of a run directory."""

from __future__ import annotations

import contextlib
import hashlib
import os
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ..record import FitRecord

__all__ = ["default_report_paths", "write_reports"]


def default_report_paths(run_dir: Path) -> dict[str, Path]:
    run_dir = Path(run_dir)
    return {
        "rrd": run_dir / "report.rrd",
        "mcap": run_dir / "report.mcap",
        "html": run_dir / "report.html",
    }


def write_reports(
    run_dir: Path,
    doc: FitRecord,
    cols: dict,
    *,
    rrd: Path | None,
    mcap: Path | None,
    html: Path | None,
    force: bool,
    progress=None,
    zoom: tuple[float, float] | None = None,
    inputs=(),
    digests=(),
) -> dict[str, Path]:
    """Write the requested reports (each atomically) and return their paths.

    Reports inside RUN_DIR are derived from it and are regenerated in place (only files fid
    wrote there are replaced, and the run's manifest lists each new one); a report written
    elsewhere replaces an existing file only with ``force``. ``progress(kind, done, total)``,
    when given, is called as each report is written (``report_progress`` draws it). ``zoom``
    (START, END) in seconds is report.html's zoomed window; it is checked against the record
    before anything is written. No report is written onto the run's own record (fit.json,
    signals.parquet, manifest.json, batch.json, status) nor onto ``inputs`` (the logs the run
    was fitted to) or a file whose SHA-256 is among ``digests``.
    """
    from ._atomic import check_not_input, run_writer
    from ._figures import zoom_window
    from ._html import write_html
    from ._manifest import MANIFEST
    from ._mcap_report import write_report_mcap
    from ._rerun import write_rrd

    if zoom is not None and html is not None:
        import numpy as np

        zoom_window(doc, np.asarray(cols["t"], dtype=float), zoom)  # SpecError when outside
    step = progress or (lambda kind, done, total: None)
    run_dir = Path(run_dir).resolve()
    # a report is never written onto the run's record or onto the log it was fitted to
    record = [
        run_dir / n for n in ("fit.json", "signals.parquet", MANIFEST, "batch.json", "status")
    ]
    logs = list(inputs)
    written = {}
    series = cols  # what the recordings plot: a joint run's logs one after another in time
    if doc.joint and (rrd is not None or mcap is not None):
        from ._joint_text import joined_columns

        series = joined_columns(cols)
    # a stable recording id per run: the same run directory content gives the same id
    rid = "fid-" + hashlib.sha256((doc.input.sha256 + repr(doc.pipeline)).encode()).hexdigest()[:16]
    for kind, path, writer in (
        ("rrd", rrd, write_rrd),
        ("mcap", mcap, write_report_mcap),
        ("html", html, write_html),
    ):
        if path is None:
            continue
        path = Path(path)
        check_not_input(path, record + logs, kind="report", digests=digests)
        inside = path.resolve().parent == run_dir
        kw: dict = {"recording_id": rid} if kind == "rrd" else {}
        if kind == "html" and zoom is not None:
            kw["zoom"] = zoom

        def tick(done, total, kind=kind):
            step(kind, done, total)

        data = cols if kind == "html" else series
        in_run = run_writer(run_dir) if inside else contextlib.nullcontext()
        with in_run, _quiet_rust() if kind == "rrd" else contextlib.nullcontext():
            written[kind] = writer(path, doc, data, force=force or inside, progress=tick, **kw)
        tick(1, 1)
    return written


@contextlib.contextmanager
def _quiet_rust():
    """No log lines from rerun's Rust side (e.g. its file sink on a full disk): the failure is
    raised as OutputError by the atomic writer and printed as one line by the CLI."""
    given = "RUST_LOG" in os.environ
    if not given:
        os.environ["RUST_LOG"] = "off"
    try:
        yield
    finally:
        if not given:
            os.environ.pop("RUST_LOG", None)
