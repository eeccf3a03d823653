"""Starts that rescue a structure: oe from other starts before a structure is called unstable.

On measured data srivc's iteration often converges to an unstable model (its instruments are
built from the current, wrong, model), or its α search finds no stable point, although a stable
model of that structure fits well. Before a structure is declared unstable, oe — a descent on
the output error itself, which starts stable and stays stable — is tried from

1. ls at the structure (its poles reflected into the stable region: ``stabilise``);
2. srivc's own last iterate, reflected the same way;
3. the next-lower order's model padded to this structure: D·(λ + c), N·(λ + c) (the same
   transfer function, a cancelling pole–zero pair at λ = −c) or, when the numerator has no room,
   N·c over D·(λ + c) (the same gain, one pole ten times faster than the fastest).

The stable, finite-cost result of lowest output-error mean square is kept. With α searched, oe
refines α jointly from the start's α.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import CANDIDATE_ERRORS, failure_reason
from ..estimate import OE_MAX_NFEV
from ..types import Estimate, Grid, ModelStructure

__all__ = [
    "FINISH_MAX_NFEV",
    "RESCUE_MAX_NFEV",
    "Rescue",
    "Start",
    "finish_rescue",
    "oe_fit",
    "pad",
    "rescue_structure",
]

#: oe's model evaluations per start: a start that has not found a stable basin by then is not
#: the one (oe from srivc, in a run's oe row, converges in 5–15 on the reference logs)
RESCUE_MAX_NFEV = 30
#: a rescued structure that could be chosen is finished with the rest of oe's own budget
#: (OE_MAX_NFEV in all: what an oe row gets); one that has not converged by then is too flat
#: a valley to choose (TCLab's n = 3 rows: 0.1 % of cost in 60 more evaluations)
FINISH_MAX_NFEV = OE_MAX_NFEV - RESCUE_MAX_NFEV


@dataclass(frozen=True)
class Start:
    """A start of oe: where it comes from, α, a, every input's numerator b (concatenated)."""

    label: str
    alpha: float
    a: np.ndarray
    b: np.ndarray


@dataclass(frozen=True)
class Rescue:
    """The outcome of :func:`rescue_structure`.

    Attributes
    ----------
    estimate : Estimate or None
        The best stable oe fit, or None when every start failed.
    start : str or None
        The label of the start it came from.
    tried : tuple of str
        Every start with its outcome (mean square, unstable, or why it failed).
    """

    estimate: Estimate | None
    start: str | None
    tried: tuple[str, ...]

    @property
    def note(self) -> str:
        """One line: which start rescued the structure, or that none did."""
        if self.estimate is None:
            return "no start rescued it (" + "; ".join(self.tried) + ")"
        return f"rescued by oe from {self.start}"


def pad(est: Estimate, structure: ModelStructure) -> Start | None:
    """The lower-order model ``est`` as a start of the larger ``structure`` (module docstring).

    Parameters
    ----------
    est : Estimate
        A stable fit of a structure with fewer poles (n' < n) and numerators no longer than
        the target's.
    structure : ModelStructure
        The structure to start (n, m and the other inputs' m).

    Returns
    -------
    Start or None
        None when ``est`` does not fit inside ``structure``.
    """
    low = est.structure
    k = structure.n - low.n
    if k < 1 or low.n_inputs != structure.n_inputs:
        return None
    den = np.concatenate([[1.0], np.asarray(est.a, dtype=float)])
    roots = np.roots(den)
    c = 10.0 * float(np.max(np.abs(roots))) if roots.size else 1.0
    c = c if math.isfinite(c) and c > 0 else 1.0
    extra = np.poly(np.full(k, -c))  # (λ + c)^k
    nums = []
    for b, m in zip(est.numerators, structure.ms, strict=True):
        b = np.asarray(b, dtype=float)
        if b.size + k <= m:  # room: a cancelling pole–zero pair, the same response
            num = np.polymul(b, extra)
        else:  # the same static gain, k fast poles
            num = b * c**k
        if num.size > m:
            return None
        nums.append(np.concatenate([np.zeros(m - num.size), num]))
    return Start(f"n={low.n} padded", low.alpha, np.polymul(den, extra)[1:], np.concatenate(nums))


def rescue_structure(
    grid: Grid,
    structure: ModelStructure,
    starts: list[Start],
    *,
    ic: bool,
    levels: tuple[bool, bool] = (False, False),
    alpha_free: bool = False,
) -> Rescue:
    """oe from every start (reflected to stability first); the best stable fit.

    Parameters
    ----------
    grid : Grid
        The estimation data.
    structure : ModelStructure
        n, m (and the other inputs' m); α is each start's.
    starts : list of Start
        Where to start from.
    ic : bool
        Estimate x(0) too.
    levels : (bool, bool)
        Estimate the rest levels (u0, y0) too.
    alpha_free : bool
        Refine α jointly (α was searched).

    Returns
    -------
    Rescue
    """
    from ..estimate import stabilise

    best: tuple[float, Estimate, str] | None = None
    tried = []
    for s in starts:
        st = ModelStructure(s.alpha, structure.n, structure.ms)
        try:
            a0, _ = stabilise(s.a, s.alpha)
            e = oe_fit(grid, st, a0, s.b, ic=ic, levels=levels, alpha_free=alpha_free,
                    max_nfev=RESCUE_MAX_NFEV)  # fmt: skip
            margin = e.tf().stability_margin()
            cost = float(np.mean(e.residuals**2))
        except CANDIDATE_ERRORS as exc:
            tried.append(f"{s.label}: {failure_reason(exc).split(';')[0]}")
            continue
        if not (margin > 0 and math.isfinite(cost)):
            tried.append(f"{s.label}: unstable")
            continue
        tried.append(f"{s.label}: mean square {cost:.4g}")
        if best is None or cost < best[0]:
            best = (cost, e, s.label)
    if best is None:
        return Rescue(None, None, tuple(tried))
    return Rescue(best[1], best[2], tuple(tried))


def finish_rescue(
    grid: Grid,
    est: Estimate,
    *,
    ic: bool,
    levels: tuple[bool, bool] = (False, False),
    alpha_free: bool = False,
) -> Estimate | None:
    """A rescued fit that stopped at its evaluation budget (RESCUE_MAX_NFEV) taken on to oe's
    own stopping rule from where it got to, within the rest of oe's budget (FINISH_MAX_NFEV);
    None when that fails or ends unstable or worse. The order search does this only for a
    rescued structure that could be chosen."""
    try:
        done = oe_fit(grid, est.structure, est.a, est.b_all, ic=ic, levels=levels,
                   alpha_free=alpha_free, x0_start=est.x0, offsets_start=(est.u0s, est.y0),
                   max_nfev=FINISH_MAX_NFEV)  # fmt: skip
    except CANDIDATE_ERRORS:
        return None
    worse = float(np.mean(done.residuals**2)) > float(np.mean(est.residuals**2))
    if not done.tf().stability_margin() > 0 or worse:
        return None
    return done


def oe_fit(grid: Grid, st: ModelStructure, a0, b0, *, ic: bool, levels, alpha_free: bool, **kw):
    """oe ("oe" its name) with the levels (u0, y0) said as one pair."""
    from ..estimate import output_error

    u0, y0 = levels
    return output_error(grid, st, a0, b0, ic=ic, y0=y0, u0=u0, alpha_free=alpha_free,
                        method="oe", **kw)  # fmt: skip
