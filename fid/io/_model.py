"""Reading a run directory back as a :class:`~fid.model.FittedRun` (``fid.load_run``)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import DataError

if TYPE_CHECKING:
    from ..model import FittedRun
    from ..record import FitRecord

__all__ = ["load_run", "run_from_doc"]


def load_run(run_dir) -> FittedRun:
    """A run directory written by ``fid fit`` as a typed :class:`~fid.model.FittedRun`.

    Parameters
    ----------
    run_dir : str or Path
        The run directory (its fit.json is read; signals.parquet is not needed).

    Returns
    -------
    FittedRun

    Raises
    ------
    DataError
        The directory has no readable fit.json, or it is not a fid run.

    Examples
    --------
    >>> import fid
    >>> run = fid.load_run("runs/paper")                       # doctest: +SKIP
    >>> sys = run.to_control(band=(1e-2, 1e2), order=6)        # doctest: +SKIP
    """
    from ._fit_json import read_fit_json

    path = Path(run_dir)
    fj = path / "fit.json" if path.is_dir() else path
    if not fj.is_file():
        raise DataError(f"{str(run_dir)!r} is not a fid run directory: fit.json is missing")
    return _from_valid_doc(read_fit_json(fj), str(run_dir))


def run_from_doc(doc: dict, path: str = "") -> FittedRun:
    """A :class:`~fid.model.FittedRun` from a fit.json document (parsed JSON, validated as
    :func:`load_run` validates a file).

    Raises
    ------
    DataError
        ``doc`` is not a valid fid.fit/1 document.
    """
    from ._fit_json import check_fit_doc

    return _from_valid_doc(check_fit_doc(doc), path)


def _from_valid_doc(doc: FitRecord, path: str) -> FittedRun:
    """The FittedRun of a validated record (fid.io._fit_json): every size agrees, every number
    is finite; an estimate with a coefficient fid could not compute (null) is kept out of
    ``estimates`` and named in ``unusable``."""
    from ..model import FittedRun

    estimates = {m: e for m, e in doc.estimates.items() if e.usable}
    unusable = {
        m: "its coefficients are not all finite (null in fit.json)"
        for m, e in doc.estimates.items()
        if not e.usable
    }
    fr = doc.frequency_response
    band = fr.band if fr is not None and fr.band else None
    return FittedRun(
        path=path,
        record=doc,
        estimates=estimates,
        band=None if band is None else (float(band[0]), float(band[1])),  # type: ignore[arg-type]
        unusable=unusable,
    )
