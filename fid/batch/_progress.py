"""The progress bar of ``fid batch`` on stderr: done, failed, running, ETA."""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator

from ..report._progress import terminal_bar

__all__ = ["batch_progress"]


@contextlib.contextmanager
def batch_progress(*, quiet: bool, console=None) -> Iterator[Callable[[int, int, int, int], None]]:
    """Yield ``bar(done, failed, running, total)`` drawing the batch's bar (see
    :func:`fid.report._progress.terminal_bar`: transient, a terminal only, none when quiet)."""

    def columns(rp):
        return (
            rp.TextColumn("batch"),
            rp.BarColumn(),
            rp.TextColumn("{task.completed}/{task.total} done"),
            rp.TextColumn("{task.fields[failed]} failed, {task.fields[running]} running"),
            rp.TextColumn("ETA"),
            rp.TimeRemainingColumn(),
        )

    with terminal_bar(columns, quiet=quiet, console=console) as bar:
        if bar is None:
            yield lambda done, failed, running, total: None
            return
        task = bar.add_task("batch", total=1, failed=0, running=0)

        def update(done: int, failed: int, running: int, total: int) -> None:
            bar.update(task, completed=done, total=total, failed=failed, running=running)

        yield update
