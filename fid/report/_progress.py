"""A progress bar on stderr while ``fid report`` writes (rich; nothing when quiet)."""

from __future__ import annotations

import contextlib
import sys

__all__ = ["report_progress"]


@contextlib.contextmanager
def report_progress(kinds=None, *, quiet: bool, console=None):
    """Yield ``tick(kind, done, total)`` drawing one bar per report on stderr when stderr is a
    terminal (like ``fid fit``'s: transient, so the ``wrote`` lines and an error stay the only
    output); a no-op when ``quiet`` or when stderr is a pipe. ``kinds``: the bars to show from
    the start (others appear with their first tick). ``console``: a rich Console to draw on
    instead (tests)."""
    if quiet or (console is None and not sys.stderr.isatty()):
        yield lambda kind, done, total: None
        return
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TaskProgressColumn, TextColumn, TimeElapsedColumn

    columns = (
        TextColumn("writing {task.description:<12}"),
        BarColumn(),
        TaskProgressColumn(),
        TimeElapsedColumn(),
    )
    console = console or Console(stderr=True)
    with Progress(*columns, console=console, transient=True) as bar:
        tasks = {k: bar.add_task(f"report.{k}", total=1.0) for k in kinds or ()}

        def tick(kind, done, total):
            if kind not in tasks:
                tasks[kind] = bar.add_task(f"report.{kind}", total=1.0)
            if total:
                bar.update(tasks[kind], completed=min(done / total, 1.0))
                bar.refresh()

        yield tick
