"""Atomic output: write to a temporary name beside the target, then rename.

Nothing is left behind on failure, and an existing output is replaced only with ``force``.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from pathlib import Path

from ..errors import OutputError

__all__ = ["atomic_file", "atomic_dir", "check_writable_target"]


def check_writable_target(path: Path, *, force: bool, kind: str = "output") -> Path:
    """Refuse an existing target without ``force`` and a target whose folder is missing."""
    path = Path(path)
    if path.exists() and not force:
        raise OutputError(f"{kind} {str(path)!r} exists; pass --force to replace it")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise OutputError(f"{kind} folder {str(parent)!r} does not exist")
    if not os.access(parent, os.W_OK):
        raise OutputError(f"{kind} folder {str(parent)!r} is not writable")
    return path


@contextlib.contextmanager
def atomic_file(path: Path, *, force: bool, kind: str = "output"):
    """Yield a temporary path in the target's folder; on success rename it onto ``path``."""
    path = check_writable_target(Path(path), force=force, kind=kind)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent or ".")
    os.close(fd)
    tmp = Path(tmp)
    try:
        yield tmp
        if path.exists() and not force:  # appeared meanwhile
            raise OutputError(f"{kind} {str(path)!r} exists; pass --force to replace it")
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; outputs get the usual mode
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        if isinstance(exc, OutputError):
            raise
        raise OutputError(f"cannot write {kind} {str(path)!r}: {exc.strerror or exc}") from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


@contextlib.contextmanager
def atomic_dir(path: Path, *, force: bool, kind: str = "run directory"):
    """Yield a temporary folder beside ``path``; on success it replaces ``path``."""
    path = check_writable_target(Path(path), force=force, kind=kind)
    tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent or "."))
    try:
        yield tmp
        os.chmod(tmp, 0o777 & ~_umask())
        old = None
        if path.exists():
            if not force:
                raise OutputError(f"{kind} {str(path)!r} exists; pass --force to replace it")
            old = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=".old", dir=path.parent))
            old.rmdir()
            os.replace(path, old)
        os.replace(tmp, path)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True) if old.is_dir() else old.unlink()
    except BaseException as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        if isinstance(exc, OSError) and not isinstance(exc, OutputError):
            raise OutputError(f"cannot write {kind} {str(path)!r}: {exc.strerror or exc}") from None
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
