"""The searches' results: the α search, the order search and the dead-time search.

They sit on the floor beside :mod:`fid.types`, the other stage results, so that the run's record
(:class:`fid.pipeline.record.RunRecord`) and the writers name them without reaching up into
:mod:`fid.search`, which computes them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .types import Estimate

__all__ = ["AlphaSearch", "DelaySearch", "OrderSearch"]


@dataclass(frozen=True, kw_only=True)
class _Profiled:
    """What a search along one quantity (α or the dead time τ) found: its standard error and
    correlation with a1, the profile of the output-error cost, and the fit there."""

    std: float | None
    corr_a1: float | None
    profile: tuple[tuple[float, float], ...]  # (value, mean square output error), sorted
    hit_bound: str | None
    estimate: Estimate  # srivc at the estimate (with the joint covariance)
    note: str
    profile_converged: tuple[bool, ...] = ()  # per profile point: srivc converged there

    def _json(self, value: float, upper: float) -> dict:
        """fit.json's ``alpha``/``delay``: the estimate, its 95 % interval within [0, upper]."""
        ci = None
        if self.std is not None and math.isfinite(self.std):
            ci = [max(value - 1.96 * self.std, 0.0), min(value + 1.96 * self.std, upper)]
        return {
            "mode": "auto",
            "estimate": value,
            "std": self.std,
            "ci95": ci,
            "corr_a1": self.corr_a1,
            "hit_bound": self.hit_bound,
            "evaluations": len(self.profile),
            "profile": [[a, c if math.isfinite(c) else None] for a, c in self.profile],
            "profile_converged": list(self.profile_converged),
            "note": self.note,
        }


@dataclass(frozen=True, kw_only=True)
class AlphaSearch(_Profiled):
    """The α search: α̂, its uncertainty and the profile of the output-error cost."""

    alpha: float

    def to_dict(self) -> dict:
        return self._json(self.alpha, 1.0)


@dataclass(frozen=True)
class OrderSearch:
    """The order search: every structure tried (a row each, fit.json's
    ``structure_search.table``), the one chosen, and each structure's fits."""

    rows: tuple[dict, ...]
    chosen: tuple[int, int]
    alpha: float
    alpha_searches: dict[tuple[int, int], AlphaSearch]  # when α was searched too
    estimates: dict[tuple[int, int], Estimate]  # the srivc fit of each structure tried
    rule: str = ""  # how the structure was chosen (fid.search.alpha_order.ORDER_RULE …)
    # oe's fit of each structure srivc gave no stable model of (rescue.py)
    rescued: dict[tuple[int, int], Estimate] = field(default_factory=dict)
    warnings: tuple[str, ...] = ()  # a structure far better on validation than the chosen
    # the chosen structure's α scan when its α was not refined here (not among REFINE_TOP):
    # the α search of that structure on the same data finishes it instead of scanning again
    # (the same result: the scan is the search's first half); let go once used
    chosen_scan: Any = field(default=None, repr=False, compare=False)  # search.AlphaScan

    def to_dict(self) -> dict:
        return {
            "rule": self.rule,
            "chosen": {"n": self.chosen[0], "m": self.chosen[1]},
            "table": list(self.rows),
        }

    def format(self) -> str:
        head = (
            f"{'n':>2} {'m':>2} {'α':>7} {'p':>3} {'fit %':>8} {'val fit %':>9} "
            f"{'AIC':>11} {'BIC':>11}  note"
        )
        lines = [head]
        for r in self.rows:
            mark = " ←" if (r["n"], r["m"]) == self.chosen else ""

            def f(v, fmt):
                return format(v, fmt) if isinstance(v, (int, float)) and v is not None else "—"

            lines.append(
                f"{r['n']:>2} {r['m']:>2} {f(r['alpha'], '7.4f'):>7} {f(r['p'], 'd'):>3} "
                f"{f(r['fit_percent'], '8.2f'):>8} {f(r['validation_fit_percent'], '9.2f'):>9} "
                f"{f(r['aic'], '11.1f'):>11} {f(r['bic'], '11.1f'):>11}  {r['note']}{mark}"
            )
        return "\n".join(lines)


@dataclass(frozen=True, kw_only=True)
class DelaySearch(_Profiled):
    """The dead-time search: τ̂, its uncertainty and the profile of the output-error cost."""

    delay: float
    max_delay: float
    scan_lag: float  # the best whole-sample lag of the ls scan, s
    # several inputs (input_delays.search_input_delays): every input's τ̂_i and std
    delays: tuple[float, ...] = ()
    stds: tuple[float | None, ...] = ()

    def to_dict(self) -> dict:
        out = self._json(self.delay, math.inf)
        out.update(max_delay=self.max_delay, scan_lag=self.scan_lag)
        if self.delays:
            out.update(delays=list(self.delays), stds=list(self.stds))
        return out
