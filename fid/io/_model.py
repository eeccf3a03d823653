"""Reading a run directory back as a :class:`~fid.model.FittedRun` (``fid.load_run``)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..errors import DataError

if TYPE_CHECKING:
    from ..model import FittedRun

__all__ = ["load_run", "run_from_doc"]


def _matrix(v) -> np.ndarray | None:
    if v is None:
        return None
    a = np.array([[np.nan if x is None else x for x in row] for row in v], dtype=float)
    return a if a.ndim == 2 and a.shape[0] == a.shape[1] else None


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


def _delay(v) -> float:
    """An estimate's recorded dead time: a finite number ≥ 0 (null: 0)."""
    if v is None:
        return 0.0
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not (0 <= v < float("inf")):
        raise ValueError(f"delay must be a number of seconds ≥ 0, got {v!r}")
    return float(v)


def run_from_doc(doc: dict, path: str = "") -> FittedRun:
    """A :class:`~fid.model.FittedRun` from a fit.json document (validated as
    :func:`load_run` validates a file).

    Raises
    ------
    DataError
        ``doc`` is not a valid fid.fit/1 document.
    """
    from ._fit_json import check_fit_doc

    return _from_valid_doc(check_fit_doc(doc), path)


def _from_valid_doc(doc: dict, path: str) -> FittedRun:
    """The FittedRun of a validated document (fid.io._fit_json): every size agrees, every
    number is finite; an estimate with a coefficient fid could not compute (null) is kept out
    of ``estimates`` and named in ``unusable``."""
    from ..errors import FidError
    from ..fractional import CommensurateTF
    from ..model import FittedRun, ModelEstimate

    estimates, unusable = {}, {}
    try:
        # the other inputs' rest levels: each estimate's own (estimates.*.inputs[i].u0, known
        # or estimated), else the run's known ones (fit.json before they were written there)
        levels = (doc.get("operating_point") or {}).get("u0_inputs") or []
        run_others = tuple(float(v.get("value") or 0.0) for v in levels[1:])
        for m, e in doc["estimates"].items():
            inputs = e.get("inputs") or []
            own = [i.get("u0") for i in inputs[1:]]
            others = (
                tuple(float(v) for v in own)
                if own and all(v is not None for v in own)
                else run_others
            )
            nums = [e["b"], e["a"], *(i["num"] for i in inputs[1:])]
            if any(v is None for c in nums for v in c):
                unusable[m] = "its coefficients are not all finite (null in fit.json)"
                continue
            den = [1.0, *e["a"]]
            models = (CommensurateTF(e["b"], den, e["alpha"]),) + tuple(
                CommensurateTF(i["num"], den, e["alpha"]) for i in inputs[1:]
            )
            x0 = e.get("x0")
            estimates[m] = ModelEstimate(
                method=m,
                models=models,
                cov_ab=_matrix(e.get("cov_ab")),
                cov=_matrix(e.get("cov")),
                theta_names=tuple(e.get("theta_names") or ()),
                x0=None if x0 is None else np.array([np.nan if v is None else v for v in x0]),
                stable=bool(e.get("stable", True)),
                fit_percent=e.get("fit_percent"),
                validation_fit_percent=e.get("validation_fit_percent"),
                delays=(
                    _delay(e.get("delay", 0.0)),
                    *(_delay(i.get("delay", 0.0)) for i in inputs[1:]),
                ),
                u0s=(float(e.get("u0") or 0.0), *others),
                y0=float(e.get("y0") or 0.0),
            )
    except (KeyError, TypeError, ValueError, FidError) as exc:
        raise DataError(f"{path!r}: fit.json estimates are damaged ({exc})") from None
    band = (doc.get("frequency_response") or {}).get("band")
    return FittedRun(
        path=path,
        selected=doc["selected"],
        estimates=estimates,
        metrics=dict(doc.get("metrics") or {}),
        intersample=doc["intersample"]["u"],
        band=None if not band else (float(band[0]), float(band[1])),
        doc=doc,
        unusable=unusable,
    )
