"""Reading the record ``fid batch`` keeps in each run folder (``batch.json``)."""

from __future__ import annotations

import json
from pathlib import Path

__all__ = ["BATCH_RECORD", "read_batch_record"]

#: The file name of the record in ``OUT/<name>/`` (schema ``fid.batch/1``, docs/batch.md).
BATCH_RECORD = "batch.json"


def read_batch_record(run_dir) -> dict | None:
    """``OUT/<name>/batch.json`` as a dict, or None when there is none or it is unreadable.

    An unreadable record counts as absent, so the log is simply fitted again.

    Parameters
    ----------
    run_dir : str or os.PathLike
        A run folder of a batch.

    Returns
    -------
    dict or None
    """
    path = Path(run_dir) / BATCH_RECORD
    try:
        doc = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return None
    return doc if isinstance(doc, dict) and doc.get("schema") == "fid.batch/1" else None
