"""Choose the run's model among the methods' results."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..methods import METHOD_NAMES
from ..types import MethodResult

__all__ = ["SELECTION_RULE", "Selection", "select"]

SELECTION_RULE = (
    "among stable estimates whose iteration converged (all stable ones if none did), the one "
    "with the highest validation fit_percent (the model simulated from u alone on the held-out "
    "data) when the run is validated, else the highest fit_percent on the estimation data; "
    f"ties keep the order {', '.join(METHOD_NAMES)}"
)


@dataclass(frozen=True)
class Selection:
    """The selected method and why.

    Attributes
    ----------
    selected : str or None
        None when no method gave a stable model.
    reason : str
        The scores compared, and which methods were left out for not converging.
    warnings : tuple of str
        "nothing is selected" when nothing is.
    """

    selected: str | None
    reason: str
    warnings: tuple[str, ...] = ()


def select(results: dict[str, MethodResult], *, validated: bool) -> Selection:
    """Apply :data:`SELECTION_RULE`.

    Parameters
    ----------
    results : dict of str to MethodResult
        In the order the methods ran (which breaks ties).
    validated : bool
        The run is validated, so the validation fit decides.

    Returns
    -------
    Selection
    """
    stable = [
        m for m, r in results.items() if r.fit_percent is not None and np.isfinite(r.fit_percent)
    ]
    pool = [m for m in stable if results[m].estimate.converged] or stable
    if not pool:
        return Selection(
            None,
            "no method gave a stable model",
            ("no method gave a stable model; nothing is selected",),
        )

    def key(m: str) -> float:
        r = results[m]
        v = r.validation_fit_percent if validated else r.fit_percent
        return v if v is not None and np.isfinite(v) else -np.inf

    sel = max(pool, key=key)
    what = "validation fit" if validated else "fit on the estimation data"
    others = ", ".join(f"{m} {key(m):.2f} %" for m in pool if m != sel)
    reason = f"{sel}: highest {what} ({key(sel):.2f} %)" + (f"; {others}" if others else "")
    left = [m for m in stable if m not in pool]
    if left:
        reason += f"; not converged: {', '.join(left)}"
    return Selection(sel, reason)
