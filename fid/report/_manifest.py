"""The manifest of a folder fid wrote: which files are fid's, so that ``--force`` replaces
only those.

Every run directory (``fid fit``, ``fid batch``) holds ``manifest.json`` (schema
``fid.manifest/1``): the name, size and SHA-256 of each file fid wrote there. A report written
into the folder later (``fid report``) is added to it. Before anything replaces the folder or a
file in it, every entry of the folder must be in the manifest with the size and digest recorded
— a file a user added (``notes.txt``), a file changed after fid wrote it, a sub-folder, or a
folder without a manifest are not fid's, and fid refuses to delete them, with or without
``--force``.

While a file is being replaced the manifest accepts both its old and its new digest, so a
process killed between the rename and the manifest's update leaves a folder that is still
fid's.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import tempfile
from pathlib import Path

__all__ = ["MANIFEST", "MANIFEST_SCHEMA", "foreign_entries", "read_manifest", "write_manifest"]

MANIFEST = "manifest.json"
MANIFEST_SCHEMA = "fid.manifest/1"
_MAX_BYTES = 1 << 20  # a manifest lists a few files: a larger one is not fid's


def file_digest(path: Path) -> str:
    """The SHA-256 of a file's bytes (hex), read in 1 MiB blocks."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def read_manifest(folder: Path) -> dict[str, dict] | None:
    """``{name: {"bytes": int, "sha256": [digest, …]}}`` of ``folder``'s manifest, or None
    when it has none (or one fid did not write)."""
    path = Path(folder) / MANIFEST
    try:
        if path.is_symlink() or not path.is_file() or path.stat().st_size > _MAX_BYTES:
            return None
        doc = json.loads(path.read_bytes())
    except (OSError, ValueError, RecursionError):
        return None
    files = doc.get("files") if isinstance(doc, dict) else None
    if doc.get("schema") != MANIFEST_SCHEMA or not isinstance(files, dict):
        return None
    out = {}
    for name, rec in files.items():
        if not isinstance(rec, dict) or not isinstance(rec.get("bytes"), int):
            return None
        sha = rec.get("sha256")
        digests = [sha] if isinstance(sha, str) else sha
        if not (isinstance(digests, list) and all(isinstance(d, str) for d in digests)):
            return None
        out[name] = {"bytes": rec["bytes"], "sha256": digests}
    return out


def _save(folder: Path, files: dict[str, dict]) -> None:
    """Write ``folder``/manifest.json atomically (a temporary beside it, then a rename)."""
    doc = {
        "schema": MANIFEST_SCHEMA,
        "note": "the files fid wrote in this folder; --force replaces only these",
        "files": {
            k: {
                "bytes": v["bytes"],
                "sha256": v["sha256"][0] if len(v["sha256"]) == 1 else v["sha256"],
            }
            for k, v in sorted(files.items())
        },
    }
    fd, name = tempfile.mkstemp(prefix=f".{MANIFEST}.{os.getpid()}.", suffix=".tmp", dir=folder)
    os.close(fd)
    tmp = Path(name)
    try:
        tmp.write_text(json.dumps(doc, indent=2) + "\n")

        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, Path(folder) / MANIFEST)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_manifest(folder: Path) -> None:
    """List every file of ``folder`` (a folder fid is writing, not yet renamed into place) in
    its manifest.

    Raises
    ------
    OSError
        The manifest cannot be written.
    """
    folder = Path(folder)
    files = {}
    for p in sorted(folder.iterdir()):
        if p.name == MANIFEST or _temporary(p.name) or not p.is_file() or p.is_symlink():
            continue
        files[p.name] = {"bytes": p.stat().st_size, "sha256": [file_digest(p)]}
    _save(folder, files)


def replacing(target: Path, new: Path) -> dict | None:
    """Before ``new`` is renamed onto ``target`` in a folder with a manifest: accept both the
    old and the new digest of ``target``. Returns the entry to :func:`replaced` (None when the
    folder has no manifest)."""
    folder = Path(target).parent
    files = read_manifest(folder)
    if files is None:
        return None
    digest = file_digest(Path(new))
    entry = {"bytes": Path(new).stat().st_size, "sha256": [digest]}
    old = files.get(Path(target).name)
    both = dict(entry, sha256=[digest, *(old["sha256"] if old else [])])
    _save(folder, files | {Path(target).name: both})
    return entry


def replaced(target: Path, entry: dict | None) -> None:
    """After the rename: the manifest lists only ``target``'s new digest."""
    if entry is None:
        return
    folder = Path(target).parent
    files = read_manifest(folder)
    if files is not None:
        _save(folder, files | {Path(target).name: entry})


def foreign_entries(folder: Path, only: str | None = None) -> list[str]:
    """The entries of ``folder`` fid did not write (empty: every one is fid's).

    Each is named, with the reason when it is not simply absent from the manifest
    (``fit.json (changed after fid wrote it)``). A folder without a manifest has only foreign
    entries, unless it is a run fid wrote before it kept manifests (:func:`_legacy_foreign`).
    ``only``: check that one entry alone (a file about to be replaced in the folder).
    Temporaries of fid's writers whose process is gone are fid's.
    """

    folder = Path(folder)
    files = read_manifest(folder)
    if files is None:
        legacy = _legacy_foreign(folder)
        if legacy is not None:
            return [n for n in legacy if only is None or n == only]
    names = [only] if only is not None else sorted(p.name for p in folder.iterdir())
    out = []
    for name in names:
        p = folder / name
        if name == MANIFEST and files is not None:
            continue
        pid = _temporary(name)
        if pid is not None:
            if _alive(pid):
                out.append(f"{name} (being written by process {pid})")
            continue
        rec = None if files is None else files.get(name)
        if rec is None or p.is_symlink() or not p.is_file():
            out.append(name)
        elif p.stat().st_size != rec["bytes"] or file_digest(p) not in rec["sha256"]:
            out.append(f"{name} (changed after fid wrote it)")
    return out


#: what a run folder of fid before manifests held (fid fit, fid report, fid batch)
_LEGACY = {"fit.json", "signals.parquet", "report.rrd", "report.mcap", "report.html", "batch.json"}
_LEGACY_BATCH = {"batch.json", "status"}


def _legacy_foreign(folder: Path) -> list[str] | None:
    """For a run folder fid wrote before it kept manifests — a fit.json that is a whole
    fid.fit/1 record (not merely ``{"schema": "fid.fit/1"}``), or for a failed log of fid batch
    a fid.batch/1 record beside its status — the entries that are not fid's names or not plain
    files; None when the folder is no such run (then every entry is foreign)."""
    entries = sorted(folder.iterdir())
    names = {p.name for p in entries}
    keys = ("input", "structure", "estimates", "selected", "model", "pipeline")
    if "fit.json" in names:
        if not _record(folder / "fit.json", "fid.fit/1", keys):
            return None
        allowed = _LEGACY | {"status"}
    elif "batch.json" in names and _record(folder / "batch.json", "fid.batch/1", ()):
        allowed = _LEGACY_BATCH
    else:
        return None
    return [p.name for p in entries if p.name not in allowed or p.is_symlink() or not p.is_file()]


def _record(path: Path, schema: str, keys) -> bool:
    try:
        if path.stat().st_size > 64 << 20:
            return False
        doc = json.loads(path.read_bytes())
    except (OSError, ValueError, RecursionError):
        return False
    return isinstance(doc, dict) and doc.get("schema") == schema and all(k in doc for k in keys)


_TEMPORARY = re.compile(r"\.(?P<name>.+)\.(?P<pid>\d+)\.[a-z0-9_]{8}\.(?:tmp|old)")


def _temporary(name: str) -> int | None:
    """The writer's pid of one of fid's temporaries, ``.NAME.PID.XXXXXXXX.tmp`` (or ``.old``;
    :mod:`fid.report._atomic`), else None."""
    m = _TEMPORARY.fullmatch(name)
    return None if m is None else int(m["pid"])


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


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
