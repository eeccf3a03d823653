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

__all__ = [
    "atomic_file",
    "atomic_dir",
    "check_writable_target",
    "check_not_input",
    "remove_stale_temporaries",
]

RUN_SCHEMA = "fid.fit/1"  # fit.json's "schema" (fid.report._run.SCHEMA)


def check_writable_target(
    path: Path, *, force: bool, kind: str = "output", inputs=(), run_dir: bool = False
) -> Path:
    """Refuse an existing target without ``force`` and a target whose folder is missing.

    ``inputs``: paths the command reads; the target may be none of them, nor a folder holding
    one (compared resolved, so a symlink to an input counts). ``run_dir``: the target is a run
    directory, which ``force`` may replace only when it is one fid wrote (a folder holding a
    ``fit.json`` of schema fid.fit/1) or an empty folder.
    """
    path = Path(path)
    check_not_input(path, inputs, kind=kind)
    if os.path.lexists(path) and not force:
        raise OutputError(f"{kind} {str(path)!r} exists; pass --force to replace it")
    if run_dir and os.path.lexists(path):
        _check_replaceable_run(path, kind)
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise OutputError(f"{kind} folder {str(parent)!r} does not exist")
    if not os.access(parent, os.W_OK):
        raise OutputError(f"{kind} folder {str(parent)!r} is not writable")
    return path


def check_not_input(path: Path, inputs, *, kind: str = "output") -> None:
    """OutputError when ``path`` is one of ``inputs`` or a folder that holds one."""
    target = Path(os.path.realpath(path))
    for inp in inputs:
        if inp is None:
            continue
        src = Path(os.path.realpath(inp))
        if src == target or target in src.parents:
            what = "is" if src == target else "holds"
            raise OutputError(
                f"{kind} {str(path)!r} {what} the input {str(inp)!r}; writing it would destroy "
                "the input: choose another -o"
            )


def _check_replaceable_run(path: Path, kind: str) -> None:
    """OutputError unless ``path`` is an empty folder or a run directory fid wrote."""
    import json

    if path.is_symlink() or not path.is_dir():
        what = "a symbolic link" if path.is_symlink() else "a file"
        raise OutputError(
            f"{kind} {str(path)!r} exists and is {what}, not a fid run directory; --force "
            "replaces only a run directory (a folder with fid's fit.json) or an empty folder"
        )
    names = sorted(p.name for p in path.iterdir())
    if not names:
        return
    fit = path / "fit.json"
    schema = None
    if fit.is_file() and not fit.is_symlink():
        try:
            with open(fit, "rb") as f:
                doc = json.loads(f.read(1 << 26))
            schema = doc.get("schema") if isinstance(doc, dict) else None
        except (OSError, ValueError, RecursionError):
            schema = None
    if schema != RUN_SCHEMA:
        shown = ", ".join(names[:5]) + (f" and {len(names) - 5} more" if len(names) > 5 else "")
        why = "no fit.json" if "fit.json" not in names else "a fit.json that is not fid's"
        raise OutputError(
            f"{kind} {str(path)!r} is not a fid run directory ({why}; it holds {shown}); "
            "--force replaces only a run directory fid wrote or an empty folder"
        )


@contextlib.contextmanager
def atomic_file(path: Path, *, force: bool, kind: str = "output"):
    """Yield a temporary path in the target's folder; on success rename it onto ``path``."""
    path = check_writable_target(Path(path), force=force, kind=kind)
    remove_stale_temporaries(path)
    fd, tmp_name = tempfile.mkstemp(prefix=_tmp_prefix(path), suffix=".tmp", dir=path.parent or ".")
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        _check_space(tmp)
        if path.exists() and not force:  # appeared meanwhile
            raise OutputError(f"{kind} {str(path)!r} exists; pass --force to replace it")
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; outputs get the usual mode
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        if isinstance(exc, OutputError):
            raise
        raise OutputError(f"cannot write {kind} {str(path)!r}: {exc.strerror or exc}") from None
    except BaseException as exc:
        full = _disk_full(tmp)
        tmp.unlink(missing_ok=True)
        if full and not isinstance(exc, KeyboardInterrupt):  # a writer's own error for ENOSPC
            msg = f"cannot write {kind} {str(path)!r}: No space left on device"
            raise OutputError(msg) from None
        raise


@contextlib.contextmanager
def atomic_dir(path: Path, *, force: bool, kind: str = "run directory"):
    """Yield a temporary folder beside ``path``; on success it replaces ``path``."""
    path = check_writable_target(Path(path), force=force, kind=kind, run_dir=True)
    remove_stale_temporaries(path)
    tmp = Path(tempfile.mkdtemp(prefix=_tmp_prefix(path), suffix=".tmp", dir=path.parent or "."))
    try:
        yield tmp
        _check_space(tmp)
        os.chmod(tmp, 0o777 & ~_umask())
        old = None
        if path.exists():
            if not force:
                raise OutputError(f"{kind} {str(path)!r} exists; pass --force to replace it")
            _check_replaceable_run(path, kind)  # again: it may have changed meanwhile
            old = Path(tempfile.mkdtemp(prefix=_tmp_prefix(path), suffix=".old", dir=path.parent))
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


def _tmp_prefix(path: Path) -> str:
    """``.NAME.PID.``: a later run can tell a temporary whose writer is gone (killed)."""
    return f".{path.name}.{os.getpid()}."


def remove_stale_temporaries(path: Path) -> list[Path]:
    """Remove the temporaries of ``path`` (``.NAME.PID.*.tmp``/``.old``) whose process is gone.

    A writer killed with SIGKILL cannot remove its temporary; the next write of the same output
    does. A temporary of a process that is still running (a concurrent writer) is kept. A
    previous run set aside as ``.old`` goes back to ``path`` when nothing took its place.
    """
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    removed: list[Path] = []
    prefix = f".{path.name}."
    try:
        entries = list(folder.iterdir())
    except OSError:
        return removed
    for p in entries:
        name = p.name
        if not (name.startswith(prefix) and name.endswith((".tmp", ".old"))):
            continue
        pid = name[len(prefix) :].split(".", 1)[0]
        if not pid.isdigit() or _alive(int(pid)):
            continue
        try:
            if name.endswith(".old") and not os.path.lexists(path):
                os.replace(p, path)  # killed between the two renames: the old run comes back
            elif p.is_dir() and not p.is_symlink():
                shutil.rmtree(p)
            else:
                p.unlink()
            removed.append(p)
        except OSError:
            pass
    return removed


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    return True


def _check_space(tmp: Path) -> None:
    """OutputError when the file system is full after writing ``tmp``.

    Some writers do not raise on a full disk (rerun's file sink logs "No space left on device"
    and goes on), which would leave a short file under the final name. A file system with no
    free block left after the write is taken as a failed write.
    """
    if _disk_full(tmp):
        raise OSError(28, "No space left on device")


def _disk_full(path: Path) -> bool:
    try:
        st = os.statvfs(path if os.path.exists(path) else os.path.dirname(path) or ".")
    except OSError:
        return False
    free = st.f_bfree if os.geteuid() == 0 else st.f_bavail
    return bool(st.f_blocks) and free == 0


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
