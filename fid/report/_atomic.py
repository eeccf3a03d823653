"""Atomic output: write to a temporary name beside the target, then rename.

Nothing is left behind on failure, and an existing output is replaced only with ``force``.
"""

from __future__ import annotations

import contextlib
import contextvars
import os
import shutil
import tempfile
from pathlib import Path

from ..errors import OutputError
from ._manifest import _alive, _umask, file_digest, replaced, replacing, write_manifest

__all__ = [
    "atomic_file",
    "atomic_dir",
    "check_writable_target",
    "check_not_input",
    "remove_stale_temporaries",
    "run_writer",
]


def check_writable_target(
    path: Path,
    *,
    force: bool,
    kind: str = "output",
    inputs=(),
    run_dir: bool = False,
    inside=(),
    digests=(),
) -> Path:
    """Refuse an existing target without ``force`` and a target whose folder is missing.

    ``inputs``: paths the command reads; the target may be none of them, nor a folder holding
    one (compared resolved, so a symlink to an input counts); ``inside``: run directories the
    command reads, which the target may not be in (nor be); ``digests``: SHA-256s of files
    the command's inputs were made from (a run's log), which an existing target may not have.
    ``run_dir``: the target is a run
    directory, which ``force`` may replace only when it is an empty folder or every entry in it
    is a file fid wrote (its manifest.json lists them, unchanged). A file in a folder fid wrote
    is replaced only when it is one of fid's files there, with or without ``force``.
    """
    path = Path(path)
    check_not_input(path, inputs, kind=kind, inside=inside, digests=digests)
    if os.path.lexists(path) and not force:
        raise OutputError(f"{kind} {str(path)!r} exists; pass --force to replace it")
    if run_dir and os.path.lexists(path):
        _check_replaceable_run(path, kind)
    elif os.path.lexists(path):
        _check_fid_file(path, kind)
    parent = path.parent if str(path.parent) else Path(".")
    try:
        os.stat(path.parent)
        if len(path.name.encode()) > os.pathconf(parent, "PC_NAME_MAX"):
            raise OSError(36, "File name too long")
    except FileNotFoundError:
        raise OutputError(f"{kind} folder {str(parent)!r} does not exist") from None
    except (OSError, ValueError) as exc:
        raise OutputError(f"cannot write {kind} {str(path)!r}: {_why(exc)}") from None
    if not parent.is_dir():
        raise OutputError(f"{kind} folder {str(parent)!r} does not exist")
    if not os.access(parent, os.W_OK):
        raise OutputError(f"{kind} folder {str(parent)!r} is not writable")
    return path


def check_not_input(path: Path, inputs, *, kind: str = "output", inside=(), digests=()) -> None:
    """OutputError when ``path`` is one of ``inputs`` or a folder that holds one, is in one of
    the folders ``inside`` (run directories being read; a fit.json names its folder), or is an
    existing file whose SHA-256 is among ``digests`` (the log a run being read was fitted to,
    wherever it is now).

    Paths are compared resolved (``..`` and symbolic links followed), so no spelling of an
    input gets past."""
    target = Path(os.path.realpath(path))
    wanted = {d for d in digests if isinstance(d, str)}
    if wanted and target.is_file() and file_digest(target) in wanted:
        raise OutputError(
            f"{kind} {str(path)!r} is the log the run was fitted to (its SHA-256 is fit.json's "
            "input.sha256); writing it would destroy the input: choose another -o"
        )
    for folder in inside:
        if folder is None:
            continue
        run = Path(os.path.realpath(folder))
        run = run.parent if run.is_file() else run
        if target == run or run in target.parents:
            raise OutputError(
                f"{kind} {str(path)!r} is inside the run directory {str(folder)!r} being read; "
                "writing there would change the run: choose another -o"
            )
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


def _why(exc: BaseException) -> str:
    return getattr(exc, "strerror", None) or str(exc)


def _check_replaceable_run(path: Path, kind: str) -> None:
    """OutputError unless ``path`` is an empty folder or one whose every entry fid wrote (its
    manifest.json lists them, unchanged: fid.report._manifest)."""
    from ._manifest import MANIFEST, foreign_entries

    if path.is_symlink() or not path.is_dir():
        what = "a symbolic link" if path.is_symlink() else "a file"
        raise OutputError(
            f"{kind} {str(path)!r} exists and is {what}, not a fid run directory; --force "
            "replaces only a run directory (a folder with fid's fit.json) or an empty folder"
        )
    names = sorted(p.name for p in path.iterdir())
    if not names:
        return
    foreign = foreign_entries(path)
    if not foreign:
        return
    shown = _shown(foreign)
    if MANIFEST not in names and len(foreign) == len(names):  # nothing in it is fid's
        why = "no fit.json" if "fit.json" not in names else "a fit.json that is not fid's"
        raise OutputError(
            f"{kind} {str(path)!r} is not a fid run directory ({why}, no {MANIFEST}; it holds "
            f"{_shown(names)}); --force replaces only a run directory fid wrote or an empty folder"
        )
    raise OutputError(
        f"{kind} {str(path)!r} holds {shown}, which fid did not write; --force replaces only "
        f"what fid wrote (listed in its {MANIFEST}): move {'it' if len(foreign) == 1 else 'them'} "
        "out of the folder or choose another -o"
    )


def _shown(names: list[str]) -> str:
    return ", ".join(names[:5]) + (f" and {len(names) - 5} more" if len(names) > 5 else "")


#: the run directory whose own files the current writes replace (``fid report`` writing
#: RUN/report.*): :func:`run_writer`
_RUN_WRITER: contextvars.ContextVar[str | None] = contextvars.ContextVar("run_writer", default=None)


@contextlib.contextmanager
def run_writer(run_dir: Path):
    """Writes inside this block may replace ``run_dir``'s own files (those its manifest lists)
    and are added to its manifest; any other write refuses to replace a run's file."""
    token = _RUN_WRITER.set(os.path.realpath(run_dir))
    try:
        yield
    finally:
        _RUN_WRITER.reset(token)


def _writing_run(path: Path) -> bool:
    return _RUN_WRITER.get() == os.path.realpath(path.parent)


def _check_fid_file(path: Path, kind: str) -> None:
    """OutputError when ``path`` is a file of a folder fid wrote (one with a manifest) that
    this write may not replace: a run's own files are replaced only by the run's writer
    (:func:`run_writer`), and that writer replaces only files fid wrote there, unchanged."""
    from ._manifest import foreign_entries, read_manifest

    if not os.path.lexists(path):
        return
    files = read_manifest(path.parent)
    if files is None:
        return
    if not _writing_run(path):
        if path.name in files:
            raise OutputError(
                f"{kind} {str(path)!r} is a file of the fid run directory "
                f"{str(path.parent)!r}; only the command that writes the run replaces it: "
                "choose another -o"
            )
        return
    foreign = foreign_entries(path.parent, only=path.name)
    if foreign:
        raise OutputError(
            f"{kind} {str(path)!r} exists in the run directory but fid did not write it "
            f"({foreign[0]}); fid replaces only its own files: move it away or choose another name"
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
        _check_fid_file(path, kind)  # again: it may have changed meanwhile
        in_run = _writing_run(path)  # a run's writer lists the file (both digests meanwhile)
        entry = replacing(path, tmp) if in_run else None
        os.replace(tmp, path)
        replaced(path, entry)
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
        write_manifest(tmp)  # what fid wrote here: --force may replace these, and only these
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
