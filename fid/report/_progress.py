"""Progress bars on stderr (rich): transient, drawn only when stderr is a terminal.

One mechanism for every long command (fit's stages, each report as it is written, a batch's
logs): the bar is cleared when the work ends, so the ``wrote`` lines and an error stay the
only output; nothing is drawn with ``--quiet`` or when stderr is a pipe.
"""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Callable, Iterator
from typing import Any

__all__ = ["report_progress", "stage_progress", "terminal_bar"]


@contextlib.contextmanager
def terminal_bar(columns: Callable[[Any], tuple], *, quiet: bool, console=None) -> Iterator[Any]:
    """Yield a transient ``rich.progress.Progress`` on stderr, or None (quiet, or not a tty).

    Parameters
    ----------
    columns : callable
        ``columns(rich.progress)`` → the bar's columns (rich is imported only when drawn).
    quiet : bool
        Draw nothing.
    console : rich.console.Console, optional
        Draw on this console instead of stderr (tests; then the tty check is skipped).
    """
    if quiet or (console is None and not sys.stderr.isatty()):
        yield None
        return
    import rich.progress
    from rich.console import Console

    cols = columns(rich.progress)
    with rich.progress.Progress(
        *cols, console=console or Console(stderr=True), transient=True
    ) as bar:
        yield bar


@contextlib.contextmanager
def stage_progress(*, quiet: bool, console=None) -> Iterator[Callable[[str, int, int], None]]:
    """Yield ``progress(stage, done, total)`` (what :func:`fid.fit_run` calls) drawing one bar."""

    def columns(rp):
        return (
            rp.TextColumn("{task.description:<22}"),
            rp.BarColumn(),
            rp.TextColumn("{task.completed}/{task.total}"),
            rp.TimeElapsedColumn(),
        )

    with terminal_bar(columns, quiet=quiet, console=console) as bar:
        if bar is None:
            yield lambda stage, done, total: None
            return
        task = bar.add_task("fit", total=1)

        def progress(stage: str, done: int, total: int) -> None:
            bar.update(task, completed=done, total=total, description=stage)

        yield progress


@contextlib.contextmanager
def report_progress(kinds=None, *, quiet: bool, console=None):
    """Yield ``tick(kind, done, total)`` drawing one bar per report. ``kinds``: the bars to show
    from the start (others appear with their first tick). ``console``: a rich Console to draw
    on instead (tests)."""

    def columns(rp):
        return (
            rp.TextColumn("writing {task.description:<12}"),
            rp.BarColumn(),
            rp.TaskProgressColumn(),
            rp.TimeElapsedColumn(),
        )

    with terminal_bar(columns, quiet=quiet, console=console) as bar:
        if bar is None:
            yield lambda kind, done, total: None
            return
        tasks = {k: bar.add_task(f"report.{k}", total=1.0) for k in kinds or ()}

        def tick(kind, done, total):
            if kind not in tasks:
                tasks[kind] = bar.add_task(f"report.{kind}", total=1.0)
            if total:
                bar.update(tasks[kind], completed=min(done / total, 1.0))
                bar.refresh()

        yield tick
