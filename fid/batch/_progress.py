"""The progress bar of ``fid batch`` on stderr: done, failed, running, ETA."""

from __future__ import annotations

import sys
from typing import Any

__all__ = ["BatchBar"]


class BatchBar:
    """``bar(done, failed, running, total)`` draws a rich bar on stderr when it is a terminal;
    silent when ``quiet``. Transient: cleared when the batch ends."""

    def __init__(self, quiet: bool) -> None:
        self.quiet = quiet
        self._bar: Any = None
        self._task: Any = None

    def __enter__(self):
        if not self.quiet and sys.stderr.isatty():
            from rich.console import Console
            from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

            self._bar = Progress(
                TextColumn("batch"),
                BarColumn(),
                TextColumn("{task.completed}/{task.total} done"),
                TextColumn("{task.fields[failed]} failed, {task.fields[running]} running"),
                TextColumn("ETA"),
                TimeRemainingColumn(),
                console=Console(stderr=True),
                transient=True,
            )
            self._bar.__enter__()
            self._task = self._bar.add_task("batch", total=1, failed=0, running=0)
        return self

    def __call__(self, done: int, failed: int, running: int, total: int) -> None:
        if self._bar is not None:
            self._bar.update(
                self._task, completed=done, total=total, failed=failed, running=running
            )

    def __exit__(self, *exc):
        if self._bar is not None:
            self._bar.__exit__(*exc)
        return False
