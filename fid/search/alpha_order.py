"""Unknown α and unknown order: searches that run srivc inside and score the output error.

``search_alpha``: a coarse scan of α over 0.2 … 1 (0.1 on demand), the best point converged,
then safeguarded parabolic interpolation in its bracket, each point a srivc fit warm-started
from the line through its two nearest fits, scored by the output-error mean square; the
uncertainty of α (jointly with θ) is the Gauss–Newton covariance at the final estimate.
``search_order``: srivc for every (n, m) up to a maximum, compared by BIC (and shown with AIC
and the validation fit).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import CANDIDATE_ERRORS, IdentifiabilityError, failure_reason
from ..prefilter import prefilter_grid
from ..search_results import AlphaSearch, OrderSearch
from ..types import Estimate, Grid, ModelStructure
from .parallel import jobs, map_candidates

if TYPE_CHECKING:
    from ..types import Score

__all__ = ["AlphaSearch", "OrderSearch", "ORDER_RULE", "search_alpha", "search_order"]

COARSE = (0.2, 0.4, 0.6, 0.8, 1.0)  # 0.1 only when 0.2 is the best
XATOL = 5e-4
# srivc inside the search: the cost is the output error of the last iterate, whose error is
# second order in that of θ, so a looser tolerance and fewer iterations lose nothing
SEARCH_TOL, SEARCH_MAX_ITER = 1e-6, 12
COARSE_MAX_ITER = 2  # the scan only has to rank the points
# the refinement: safeguarded successive parabolic interpolation on converged points; the
# profile is smooth and close to quadratic near its minimum, so a few steps reach XATOL
REFINE_MAX = 10
# the best scan point is converged (SEARCH_MAX_ITER), then two points this far either side of
# it start the parabola (the scan's neighbours, few iterations, only bracket it); they only seed
# its first step, which lands between them and is converged, so they take a few steps only
# (2, like the scan: 34 srivc iterations instead of 49 on the paper example at N = 1e5, α̂
# within XATOL/3 of the search with converged ±NEAR points)
NEAR = 0.05
NEAR_MAX_ITER = 2


def _ls_start(
    grid: Grid, st: ModelStructure, prefilter: str, ic: bool, levels=(False, False)
) -> Estimate:
    """ls on the run's prefilter at this structure (the data's default filter when the given
    one is not stable at this α): the start of srivc where no stable warm start exists."""
    from ..estimate import least_squares

    u0, y0 = levels
    f = prefilter_grid(grid, st, prefilter, ic=ic, fallback=True, offsets=u0 or y0).filtered
    return least_squares(f, ic=ic, u0=u0, y0=y0)


def srivc_at(
    grid: Grid,
    st: ModelStructure,
    *,
    ic: bool,
    prefilter: str,
    start=None,
    tol: float = 1e-9,
    max_iter: int = 30,
    levels=(False, False),
) -> Estimate:
    """srivc at a fixed structure, started from ``start`` (a, b, x0[, (u0, y0)]) when it is
    stable at this α, else from ``ls`` with ``prefilter``; ``levels`` = (u0, y0) says which
    rest levels are parameters (started from the start's levels when it has them)."""
    from ..estimate import srivc
    from ..fractional import stability_margin

    if start is not None and stability_margin(np.concatenate([[1.0], start[0]]), st.alpha)[0] > 0:
        a0, b0, x0_start, *more = start
        offsets: tuple[Any, float | None] = more[0] if more else (None, None)
    else:
        e = _ls_start(grid, st, prefilter, ic, levels)
        a0, b0, x0_start, offsets = e.a, e.b_all, e.x0, (e.u0s, e.y0)
    u0, y0 = levels
    return srivc(
        grid, st, a0, b0, x0_start=x0_start, ic=ic, u0=u0, y0=y0, offsets_start=offsets,
        tol=tol, max_iter=max_iter,
    )  # fmt: skip


class _Profile:
    """The output-error cost of srivc at each value of one searched quantity (α, or the dead
    time τ with ``alpha`` fixed), with the fits behind it.

    ``cost(x)`` fits srivc at x once (again on request, to convergence) from the best warm
    start the fits so far give, and keeps the fit, its cost and whether it went beyond the
    scan's few steps.
    """

    def __init__(
        self,
        grid: Grid,
        n: int,
        m: int | tuple[int, ...],
        *,
        ic: bool,
        prefilter: str,
        progress,
        alpha: float | None = None,
        max_iter: int = SEARCH_MAX_ITER,
        levels=(False, False),
    ):
        # m: one input's numerator size, or every input's (a tuple)
        self.ms = (int(m),) if isinstance(m, (int, np.integer)) else tuple(int(v) for v in m)
        self.grid, self.n, self.m, self.ic, self.prefilter = grid, n, self.ms[0], ic, prefilter
        self.levels = levels
        self.progress = progress
        # what is searched: α (alpha None) or the delay of u at this fixed α
        self.alpha = alpha
        self.label = "α" if alpha is None else "τ"
        self.max_iter = max_iter  # srivc's iterations at a profile point
        self.fits: dict[float, Estimate | None] = {}
        self.costs: dict[float, float] = {}
        self.errors: list[str] = []
        self.full: set[float] = set()  # the α whose srivc went beyond the scan's few steps

    def warm_start(self, alpha: float) -> tuple | None:
        """(a, b, x0, (u0, y0)) to start srivc at ``alpha`` from, or None (the levels the
        nearest fit's: srivc's one-column y0 correction needs a start near it)."""
        near = sorted((abs(a - alpha), a) for a, e in self.fits.items() if e is not None)
        if not near:
            return None
        # this α's own iterate when refining it, else the nearest α's
        e = self.fits[near[0][1]]
        assert e is not None  # near holds only the α with a fit
        lv = (e.u0s, e.y0)
        start = (e.a, e.b_all, e.x0, lv)
        if len(near) >= 2 and near[0][0] > 0:
            # θ moves smoothly with α: the line through the two nearest fits, when it is
            # close (within twice their spacing) — reuse across nearby α
            (_, a1), (_, a2) = near[:2]
            e1, e2 = self.fits[a1], self.fits[a2]
            if e1 is not None and e2 is not None and a1 != a2:
                if abs(alpha - a1) <= 2 * abs(a2 - a1):
                    w = (alpha - a1) / (a2 - a1)
                    lin = [
                        None if (u is None or v is None) else u + w * (v - u)
                        for u, v in ((e1.a, e2.a), (e1.b_all, e2.b_all), (e1.x0, e2.x0))
                    ]
                    if lin[0] is not None and lin[1] is not None:
                        start = (lin[0], lin[1], lin[2], lv)
        return start

    def at(self, x: float) -> tuple[Grid, ModelStructure]:
        """The data and structure of srivc at the searched value x."""
        if self.alpha is None:
            return self.grid, ModelStructure(x, self.n, self.ms)
        return self.grid.with_delay(x), ModelStructure(self.alpha, self.n, self.ms)

    def cost(self, alpha: float, max_iter: int | None = None, again: bool = False) -> float:
        alpha = float(alpha)  # the searched value (α, or τ)
        max_iter = self.max_iter if max_iter is None else max_iter
        if alpha in self.costs and not again:
            return self.costs[alpha]
        if self.progress:
            self.progress(f"{self.label} = {alpha:.4f}")
        e: Estimate | None
        try:
            grid, st = self.at(alpha)
            e = srivc_at(
                grid,
                st,
                ic=self.ic,
                prefilter=self.prefilter,
                start=self.warm_start(alpha),
                levels=self.levels,
                tol=SEARCH_TOL,
                max_iter=max_iter,
            )
            margin = e.tf().stability_margin()
            c = float(np.mean(e.residuals**2)) if margin > 0 else math.inf
            if not margin > 0:
                self.errors.append(f"{self.label}={alpha:.3g}: unstable (margin {margin:.3g} rad)")
        except CANDIDATE_ERRORS as exc:  # this point fails; the search goes on
            e, c = None, math.inf
            self.errors.append(f"{self.label}={alpha:.3g}: {failure_reason(exc)}")
        if not math.isfinite(c):
            c = math.inf
        self.fits[alpha], self.costs[alpha] = e, c
        if max_iter >= self.max_iter or (e is not None and e.converged):
            self.full.add(alpha)
        return c

    def best(self, within: tuple[float, float] | None = None) -> float:
        """The α of the lowest finite cost (in the bracket ``within`` when given).

        Raises
        ------
        IdentifiabilityError
            No point has a finite cost (every fit failed or was unstable).
        """
        finite = [a for a in self.costs if math.isfinite(self.costs[a])]
        if within is not None:  # the bracket the scan chose (by validation, it may not hold
            lo, hi = within  # the lowest estimation cost of all the points)
            finite = [a for a in finite if lo <= a <= hi] or finite
        if not finite:
            raise self.nothing_stable(sorted(self.costs))
        # a converged point where there is one: a few-step fit's cost is not the profile's
        done = [a for a in finite if a in self.full] or finite
        return min(done, key=lambda a: self.costs[a])

    def nothing_stable(self, points, converged: bool = False) -> IdentifiabilityError:
        """The error of a search none of whose ``points`` gave a stable model: the range
        tried and the first reason."""
        lo, hi = min(points), max(points)
        where = f"α in {lo:g}…{hi:g}" if self.alpha is None else f"τ in {lo:g}…{hi:g} s"
        what = "no stable converged model" if converged else "no stable model"
        why = self.errors[0] if self.errors else "unstable everywhere"
        return IdentifiabilityError(
            f"{self.label} search: srivc found {what} at any {where} ({why}); check n/m and "
            "the input"
        )


def search_alpha(
    grid: Grid,
    n: int,
    m: int | tuple[int, ...],
    *,
    ic: bool = False,
    prefilter: str = "auto",
    tol: float = 1e-9,
    max_iter: int = 30,
    progress: Callable[[str], None] | None = None,
    near: float | None = None,
    levels=(False, False),
    validate: Callable[[Estimate], float | None] | None = None,
    seed: Estimate | None = None,
) -> AlphaSearch:
    """Estimate α in [ALPHA_MIN, 1] with the coefficients (see the module docstring).

    Parameters
    ----------
    grid : Grid
        The estimation data on the filters' grid.
    n : int
        The denominator's degree.
    m : int or tuple of int
        The numerator size, or every input's (a several-input grid).
    ic : bool
        Estimate x(0) in every srivc fit.
    prefilter : str
        The prefilter of ls, srivc's start where no warm start exists.
    tol, max_iter : float, int
        The stopping rule of the final srivc fit at α̂.
    progress : callable, optional
        ``progress(label)`` at every srivc fit.
    near : float, optional
        Search only around this α (its ±0.1, a local minimum: e.g. the joint minimum of α
        and a dead time) instead of the coarse scan of the whole range.
    levels : (bool, bool)
        Estimate the rest levels (u0, y0) in every srivc fit.
    validate : callable, optional
        ``validate(est)``: the validation fit % of a stable estimate (the run is validated).
        The scan's bracket is then the one of the best validation fit (a spurious minimum of
        the estimation cost that does not generalise is passed over); α̂ is the estimation
        cost's minimum inside it.
    seed : Estimate, optional
        A stable fit of this structure on these data at its own α (oe's joint minimum of α
        and τ): the warm start of the scan's points (srivc's iterations start there, not
        from ls, whose regression can be singular at a point).

    Returns
    -------
    AlphaSearch

    Raises
    ------
    IdentifiabilityError
        srivc fails at every α tried.
    """
    scan = scan_alpha(grid, n, m, ic=ic, prefilter=prefilter, progress=progress, near=near,
                      levels=levels, validate=validate, seed=seed)  # fmt: skip
    return finish_alpha(scan, tol=tol, max_iter=max_iter)


@dataclass
class AlphaScan:
    """An α search after its scan (the bracket found), before its refinement: the order
    search refines only its most promising structures (:data:`REFINE_TOP`)."""

    prof: _Profile
    grid_pts: list[float]
    j: int
    validated: bool

    @property
    def estimate(self) -> Estimate:
        """The converged srivc fit at the best scan point."""
        e = self.prof.fits[self.grid_pts[self.j]]
        assert e is not None  # the best scan point has a finite cost: it has a fit
        return e


def scan_alpha(
    grid: Grid,
    n: int,
    m: int | tuple[int, ...],
    *,
    ic: bool = False,
    prefilter: str = "auto",
    progress: Callable[[str], None] | None = None,
    near: float | None = None,
    levels=(False, False),
    validate: Callable[[Estimate], float | None] | None = None,
    seed: Estimate | None = None,
) -> AlphaScan:
    """The scan of :func:`search_alpha` (its parameters): the bracket of α, its best point
    converged.

    Raises
    ------
    IdentifiabilityError
        srivc fails at every α of the scan.
    """
    from ..estimate import ALPHA_MIN

    prof = _Profile(grid, n, m, ic=ic, prefilter=prefilter, progress=progress, levels=levels)
    if seed is not None:  # a warm start only: a fit without a cost is no profile point
        prof.fits[float(seed.structure.alpha)] = seed
    if near is None:
        grid_pts, j = _scan(prof, validate=validate)
    else:
        local = (max(near - 2 * NEAR, ALPHA_MIN), near, min(near + 2 * NEAR, 1.0))
        grid_pts, j = _scan(prof, tuple(sorted(set(local))), below=None, validate=validate)
    return AlphaScan(prof, grid_pts, j, validate is not None)


def finish_alpha(scan: AlphaScan, *, tol: float = 1e-9, max_iter: int = 30) -> AlphaSearch:
    """The refinement of :func:`search_alpha` from its scan: safeguarded parabolic
    interpolation in the bracket, srivc converged at α̂ with the joint covariance."""
    prof, grid_pts, j = scan.prof, scan.grid_pts, scan.j
    lo, hi = _refine(prof, grid_pts, j)
    alpha = prof.best(within=(lo, hi))
    est, std, corr = _final_estimate(prof, alpha, tol=tol, max_iter=max_iter)
    hit = _bound_hit(alpha)
    costs, fits = prof.costs, prof.fits
    profile = tuple(sorted((a, costs[a]) for a in costs))
    done = tuple(bool((f := fits[a]) is not None and f.converged) for a, _ in profile)
    note = _note(grid_pts, lo, hi, hit, validated=scan.validated)
    return AlphaSearch(
        alpha=alpha, std=std, corr_a1=corr, profile=profile, hit_bound=hit, estimate=est,
        note=note, profile_converged=done,
    )  # fmt: skip


def _scan(
    prof: _Profile,
    points: tuple[float, ...] = COARSE,
    below: float | None = 0.1,
    validate: Callable[[Estimate], float | None] | None = None,
) -> tuple[list[float], int]:
    """The coarse scan of ``points`` (its few iterations rank well where the profile is
    steep; ``below`` is tried too when the first point is the best), then the best scan point
    converged until it is a converged one (a flat profile: a weak input). With ``validate``
    the best is the one of the highest validation fit. Returns the scan's points and the index
    of the best."""
    costs = prof.costs
    vfit: dict[float, tuple[object, float]] = {}

    def validation(a: float) -> float:
        """-(validation fit %) of point a (lower is better, like the cost), or inf."""
        e = prof.fits[a]
        if not math.isfinite(costs[a]) or e is None or validate is None:
            return math.inf
        if a not in vfit or vfit[a][0] is not e:  # a refit's own score counts
            try:
                v = validate(e)
            except CANDIDATE_ERRORS:
                v = None
            vfit[a] = (e, -v if v is not None and math.isfinite(v) else math.inf)
        return vfit[a][1]

    grid_pts = list(points)
    for a in points:
        prof.cost(a, COARSE_MAX_ITER)
    if below is not None and min(points, key=lambda a: costs[a]) == points[0]:
        grid_pts.insert(0, below)  # the low end is costly (no asymptotic fast path): on demand
        prof.cost(below, COARSE_MAX_ITER)

    def best_of(pts, converged=False):
        ok = [a for a in pts if math.isfinite(costs[a])]
        if not ok:  # every point failed, or (converged) every refit turned unstable
            raise prof.nothing_stable(grid_pts, converged)
        if validate is not None:
            scored = [a for a in ok if math.isfinite(validation(a))]
            if scored:
                return grid_pts.index(min(scored, key=lambda a: (validation(a), costs[a])))
        return grid_pts.index(min(ok, key=lambda a: costs[a]))

    j = best_of(grid_pts)
    for _ in range(len(grid_pts)):  # until the best scan point is a converged one
        if grid_pts[j] in prof.full:
            break
        # converged, a point may turn unstable (inf): the next best is tried then
        prof.cost(grid_pts[j], again=True)
        j = best_of(grid_pts, converged=True)
    return grid_pts, j


def _refine(
    prof: _Profile,
    grid_pts: list[float],
    j: int,
    *,
    bounds: tuple[float, float] | None = None,
    xatol: float = XATOL,
    near: float | None = NEAR,
) -> tuple[float, float]:
    """Safeguarded successive parabolic interpolation in the scan's bracket [lo, hi] of its
    best point (returned): each step inside the bracket, at least xatol/2 from its points; a
    best point at a bracket end (a bound of the range, [ALPHA_MIN, 1] for α) is confirmed by
    its neighbour xatol inside, else approached by halving; it stops when the parabola's step
    is ≤ xatol and the costs at x̂ ± xatol confirm the minimum. ``near`` None: the parabola
    starts from the bracket itself."""
    from ..estimate import ALPHA_MIN

    low, high = (ALPHA_MIN, 1.0) if bounds is None else bounds
    lo = grid_pts[j - 1] if j > 0 else low
    hi = grid_pts[j + 1] if j + 1 < len(grid_pts) else high
    # the scan's neighbours only bracket: the parabola starts from converged points at ±near
    near_pts = (
        [] if near is None else [v for v in (grid_pts[j] - near, grid_pts[j] + near) if lo < v < hi]
    )
    with warnings.catch_warnings():  # inf costs (unstable fits) in the parabola's arithmetic
        warnings.simplefilter("ignore", RuntimeWarning)
        pts = {a: prof.cost(a) for a in {lo, grid_pts[j], hi}}
        # the ±NEAR points only seed the parabola (its steps land between them): a few steps
        pts.update({a: prof.cost(a, NEAR_MAX_ITER) for a in near_pts})
        for _ in range(REFINE_MAX):
            kind, x, side = _parabola_step(pts, xatol)
            if kind in ("stop", "verify") and x not in prof.full:
                # the best is a seed's few-step fit (its cost is not yet the converged one,
                # and may be below it): converged first, then the step is taken again
                pts[x] = prof.cost(x, again=True)
                continue
            if kind == "stop":
                break
            if kind == "verify":
                # the parabola puts the minimum at the best point b: verify it at b ± xatol;
                # done when both are worse, else the refinement goes on from there
                for v in side:
                    pts[v] = prof.cost(v)
                if min(pts, key=lambda v: pts[v]) == x:
                    break
                continue
            pts[x] = prof.cost(x)  # every point is kept: the best's neighbours bracket the next
    return lo, hi


def _parabola_step(pts: dict[float, float], xatol: float = XATOL) -> tuple[str, float, list[float]]:
    """The next step of :func:`_refine` from the costs so far: ("point", x, []) to evaluate x,
    ("verify", b, [b ± xatol not yet known]) when the parabola's minimum is the best point b,
    or ("stop", b, []) when a best point at the bracket's end is within xatol of its neighbour
    or its neighbour xatol inside (probed first) is worse."""
    xs = sorted(pts)
    k = min(range(len(xs)), key=lambda i: pts[xs[i]])
    b = xs[k]
    if k in (0, len(xs) - 1):
        other = xs[1] if k == 0 else xs[-2]
        if abs(b - other) < xatol:
            return "stop", b, []
        # the best is the bracket's end (α = 1 on integer-order data, a direct term's τ
        # just past a multiple of dt): its neighbour xatol inside first. Worse there, the
        # profile (unimodal, as the halving assumes) has its minimum within xatol of the end:
        # one point instead of ~log2(bracket/xatol) halvings that would all come back worse
        probe = b + xatol if k == 0 else b - xatol
        if probe not in pts:
            return "point", probe, []
        if probe == other:
            return "stop", b, []
        return "point", 0.5 * (b + other), []
    a, c = xs[k - 1], xs[k + 1]  # the bracket
    # the parabola through b and its two nearest points (either side: once b ± xatol are known
    # it is local and jumps to the minimum instead of creeping towards it)
    p1, p2 = sorted((v for v in xs if v != b), key=lambda v: abs(v - b))[:2]
    f1, fb, f2 = pts[p1], pts[b], pts[p2]
    p = (b - p1) ** 2 * (fb - f2) - (b - p2) ** 2 * (fb - f1)
    q = (b - p1) * (fb - f2) - (b - p2) * (fb - f1)
    u, v, w = sorted((p1, b, p2))
    curv = ((pts[w] - pts[v]) / (w - v) - (pts[v] - pts[u]) / (v - u)) / (w - u)
    ok = q != 0 and math.isfinite(f1 + f2) and curv > 0  # a minimum, not a maximum
    x = b - 0.5 * p / q if ok else math.nan
    if not a < x < c:  # no finite parabola through the three: bisect the larger side
        x = 0.5 * (b + (a if b - a > c - b else c))
    if abs(x - b) <= xatol:
        return "verify", b, [v for v in (b - xatol, b + xatol) if a < v < c and v not in pts]
    return "point", min(max(x, a + xatol / 2), c - xatol / 2), []


def _final_estimate(
    prof: _Profile, alpha: float, *, tol: float, max_iter: int, alpha_free: bool = True
) -> tuple[Estimate, float | None, float | None]:
    """srivc at the searched value x̂ (``alpha``: α̂, or τ̂ for a delay profile) to full
    convergence from the search's iterate, carrying the joint (θ, x) Gauss–Newton covariance
    (with α too when ``alpha_free``: both searched); with the std of x and its correlation
    with a1."""
    from ..estimate import gauss_newton_covariance

    e = prof.fits[alpha]
    assert e is not None  # x̂ has the lowest finite cost: it has a fit
    grid, st = prof.at(alpha)
    delay_free = prof.alpha is not None
    try:
        est = srivc_at(
            grid,
            st,
            ic=prof.ic,
            prefilter=prof.prefilter,
            start=(e.a, e.b_all, e.x0, (e.u0s, e.y0)),
            tol=tol,
            max_iter=max_iter,
            levels=prof.levels,
        )
    except CANDIDATE_ERRORS:  # the search's own fit at x̂ stands, without a joint covariance
        return e, None, None
    if not est.tf().is_stable():
        return e, None, None
    alpha_free = alpha_free or not delay_free
    try:
        names, cov, _ = gauss_newton_covariance(
            grid,
            st,
            est.a,
            est.b_all,
            x0=est.x0,
            alpha_free=alpha_free,
            delay_free=delay_free,
            u0=est.u0 if est.n_inputs == 1 else est.estimated_u0s,
            y0=est.y0,
        )
    except CANDIDATE_ERRORS:
        return est, None, None
    i = names.index("delay" if delay_free else "alpha")
    std = float(math.sqrt(max(cov[i, i], 0.0)))
    d = math.sqrt(max(cov[0, 0], 0) * max(cov[i, i], 0))
    corr = float(cov[0, i] / d) if d > 0 else None
    # the srivc estimate carries the joint covariance: its a, b standard errors include the
    # uncertainty of α (at fixed α̂ they would cover the truth far too rarely: a1 and α are
    # correlated at ~0.99)
    k = st.n_params
    extra = ([st.alpha] if alpha_free else []) + ([grid.delay] if delay_free else [])
    est = replace(
        est,
        theta=np.concatenate([est.theta, extra]),
        theta_names=tuple(names),
        cov=cov,
        cov_ab=cov[:k, :k],
    )
    return est, std, corr


def _bound_hit(alpha: float) -> str | None:
    from ..estimate import ALPHA_MIN

    if alpha >= 1.0 - 2 * XATOL:
        return "upper"
    if alpha <= ALPHA_MIN + 2 * XATOL:
        return "lower"
    return None


def _note(
    grid_pts: list[float], lo: float, hi: float, hit: str | None, *, validated: bool = False
) -> str:
    from ..estimate import ALPHA_MIN

    bracket = " (the bracket of the scan point of best validation fit)" if validated else ""
    note = (
        f"α from a scan of {', '.join(f'{a:g}' for a in grid_pts)} and safeguarded parabolic "
        f"interpolation on [{lo:g}, {hi:g}]{bracket} (tolerance {XATOL:g}), srivc at each α "
        "(warm-started from the line through its two nearest fits) scored by the output-error "
        "mean square; std and correlation with a1 from the Gauss–Newton covariance of (θ, α)"
    )
    if hit == "upper":
        note += (
            "; the search hit the upper bound α = 1: the data may be integer-order or need "
            "a higher n"
        )
    elif hit == "lower":
        note += (
            f"; the search hit the lower bound α = {ALPHA_MIN}: try a higher n or check the input"
        )
    return note


#: a validated order search refines by oe (from each one's srivc fit, α jointly when it is
#: searched) the structures whose validation fit is within this many points of the best, and
#: chooses by the better of each one's two: the run's model is oe's, and srivc's ranking of
#: close structures need not be oe's (the buck converter: n = 1, m = 1 leads n = 2, m = 1 by
#: 0.7 point with srivc; oe from both reverses it)
OE_CLOSE = 1.5
#: … at most this many of them (the best by srivc's validation fit), each with this many of
#: oe's evaluations at its α (from srivc, oe takes most of its way in the first few: the
#: converter's n = 2, m = 2 from 48.1 % to 53.9 %)
OE_CLOSE_MAX = 3
OE_CLOSE_NFEV = 10


ORDER_RULE = (
    "among structures whose srivc estimate is stable and converged, the lowest BIC = "
    "N·ln σ̂² + p·ln N (σ̂² the output-error mean square on the estimation data, p the number of "
    "estimated parameters); the validation fit and AIC are shown for reference"
)
ORDER_RULE_VALIDATED = (
    "the run is validated: among structures whose estimate is stable and converged, the highest "
    "validation fit (the model simulated on the held-out data; for the best "
    f"{OE_CLOSE_MAX} structures within {OE_CLOSE:g} points of the best, the better of srivc's "
    "and of oe's refinement from it at its α; "
    "ties: the lower BIC); each "
    "structure's α search brackets the scan point of best validation fit; BIC = N·ln σ̂² + "
    "p·ln N and AIC are shown for reference"
)
#: a structure this many validation points better than the chosen one is named in a warning
VALIDATION_GAP = 5.0


def search_order(
    grid: Grid,
    *,
    alpha: float | str,
    n_values,
    m_values,
    ic: bool,
    prefilter: str,
    score: Callable[[Estimate], Score],
    tol: float = 1e-9,
    max_iter: int = 30,
    progress: Callable[[str], None] | None = None,
    ms_of: Callable[[int], tuple[int, ...]] | None = None,
    levels=(False, False),
    validated: bool = False,
) -> OrderSearch:
    """srivc for every (n, m) with m ≤ n + 1 (m = n + 1: a direct term), chosen by BIC or,
    ``validated``, by the validation fit (:data:`ORDER_RULE_VALIDATED`); ``score(est)`` gives
    the :class:`Score` (fit %, validation fit %, σ̂²) of a stable estimate. ``ms_of(m)`` gives
    every input's numerator size of a several-input grid for a first-input m (a structure
    where one of them exceeds n + 1 is skipped).

    Raises
    ------
    IdentifiabilityError
        No structure gives a stable, converged model.
    """
    cands = [
        (n, m, ms)
        for n in n_values
        for m, ms in ((m, ms_of(m) if ms_of is not None else (m,)) for m in m_values)
        if all(v <= n + 1 for v in ms)
    ]  # fmt: skip
    if progress:
        for n, m, _ in cands:
            progress(f"order n={n}, m={m}")
    fits = dict(alpha=alpha, ic=ic, prefilter=prefilter, score=score, levels=levels)
    rows, scans, estimates, rescued = _scan_rows(grid, cands, n_values, tol=tol,
                                                 max_iter=max_iter, validated=validated,
                                                 fits=fits)  # fmt: skip
    searches = _refine_top(rows, scans, estimates, grid, tol=tol, max_iter=max_iter,
                           score=score, validated=validated, progress=progress)  # fmt: skip
    _converge_rest(rows, scans, searches, estimates, grid, tol=tol, max_iter=max_iter,
                   **fits)  # fmt: skip
    _finish_rescued(rows, rescued, grid, ic=ic, levels=levels, alpha=alpha, score=score)
    if validated:
        _oe_decides_close(rows, estimates, grid, ic=ic, levels=levels, alpha=alpha, score=score)
    ok = [r for r in rows if r["stable"] and r["converged"] and r["bic"] is not None]
    if not ok:
        raise IdentifiabilityError(
            "order search: no structure gave a stable, converged model ("
            + "; ".join(f"n={r['n']},m={r['m']}: {r['note'] or 'no fit'}" for r in rows)
            + "); try a richer input, a given α, or another --max-order"
        )
    best, rule, warnings = _choose(rows, ok)
    chosen = (best["n"], best["m"])
    return OrderSearch(
        tuple(rows), chosen, best["alpha"], searches, estimates, rule=rule, rescued=rescued,
        warnings=warnings, chosen_scan=None if chosen in searches else scans.get(chosen),
    )  # fmt: skip


def _scan_rows(grid, cands, n_values, *, tol, max_iter, validated, fits):
    """Every structure's row and srivc fit (its α scan), side by side; the rescues of those
    srivc could not fit after the next-lower n's fits (a start to pad): rows, scans, the
    estimates and the rescued ones, by (n, m)."""
    rows: list[dict] = []
    scans: dict[tuple[int, int], AlphaScan] = {}
    estimates: dict[tuple[int, int], Estimate] = {}
    rescued: dict[tuple[int, int], Estimate] = {}
    first = map_candidates(
        lambda c: _order_row(
            grid,
            c[0],
            c[2],
            tol=tol,
            max_iter=max_iter,
            validated=validated,
            **fits,
        ),  # fmt: skip
        cands,
    )
    for n in n_values:
        mine = [(c, r) for c, r in zip(cands, first, strict=True) if c[0] == n]
        lower = _best_below(rows, {**estimates, **rescued}, n)
        pending = [r for _, r in mine if isinstance(r, _Pending)]

        def rescue(p: _Pending, lower=lower):
            return _rescue_row(grid, p, lower=lower, **fits)

        saved = dict(zip(map(id, pending), map_candidates(rescue, pending), strict=True))
        for c, r in mine:
            row, est, search = saved[id(r)] if isinstance(r, _Pending) else r
            m = c[1]
            rows.append(row)
            if est is not None and row.get("rescued"):
                rescued[(n, m)] = est
            elif est is not None:
                estimates[(n, m)] = est
            if search is not None:
                scans[(n, m)] = search
    return rows, scans, estimates, rescued


def _refine_top(rows, scans, estimates, grid, *, tol, max_iter, score, validated, progress):
    """The α searches refined where they can win: the most promising structures by the
    scan's own criterion (the rest keep their scan point's α, said in their note); the
    refined searches by (n, m), their rows and estimates updated."""
    searches: dict[tuple[int, int], AlphaSearch] = {}
    top = _most_promising(rows, scans, validated)
    if progress:
        for row in top:
            progress(f"refine α of n={row['n']}, m={row['m']}")

    def refine(row):
        try:
            return finish_alpha(scans[(row["n"], row["m"])], tol=tol, max_iter=max_iter)
        except CANDIDATE_ERRORS as exc:
            return f"α refinement failed: {failure_reason(exc).split(';')[0]}"

    for row, refined in zip(top, map_candidates(refine, top), strict=True):
        if isinstance(refined, str):
            row["note"] = refined
            continue
        key = (row["n"], row["m"])
        searches[key] = refined
        estimates[key] = refined.estimate
        _fill_row(row, refined.estimate, score, grid.n_samples)
    return searches


def _converge_rest(rows, scans, searches, estimates, grid, *, tol, max_iter, alpha, ic,
                   prefilter, score, levels) -> None:  # fmt: skip
    """The scanned rows not refined converged to the run's tolerance at their scan's α (a
    few warm steps), so that their "converged" means what the refined rows' does."""
    rest = [
        r for r in rows if (r["n"], r["m"]) in scans and (r["n"], r["m"]) not in searches
        and r["stable"]
    ]  # fmt: skip

    def converge(row):
        e = scans[(row["n"], row["m"])].estimate
        try:
            full = srivc_at(grid, e.structure, ic=ic, prefilter=prefilter,
                            start=(e.a, e.b_all, e.x0, (e.u0s, e.y0)), tol=tol,
                            max_iter=max_iter, levels=levels)  # fmt: skip
        except CANDIDATE_ERRORS:
            return None
        return full if full.tf().is_stable() else None

    for row, full in zip(rest, map_candidates(converge, rest), strict=True):
        if full is not None:
            estimates[(row["n"], row["m"])] = full
            _fill_row(row, full, score, grid.n_samples)
        row["note"] = (row["note"] + "; " if row["note"] else "") + (
            f"α from the scan (not refined: not among the {REFINE_TOP} best structures of the scan)"
        )


#: the order search refines the α of this many structures: those of the best criterion at
#: their α scan's best point (BIC, or the validation fit when validated)
REFINE_TOP = 3


def _most_promising(rows: list[dict], scans: dict, validated: bool) -> list[dict]:
    """The rows (with an α scan) whose α the order search refines: REFINE_TOP of them."""
    able = [r for r in rows if (r["n"], r["m"]) in scans and r["stable"] and r["bic"] is not None]
    if validated and any(math.isfinite(_validation(r)) for r in able):
        able.sort(key=lambda r: (-_validation(r), r["bic"]))
    else:
        able.sort(key=lambda r: r["bic"])
    return able[:REFINE_TOP]


def _validation(r: dict) -> float:
    """A row's validation fit % (its oe refinement's when that is higher: OE_CLOSE), -inf
    when it has none."""
    vals = [r["validation_fit_percent"], r.get("oe_validation_fit_percent")]
    ok = [float(v) for v in vals if v is not None and math.isfinite(v)]
    return max(ok) if ok else -math.inf


def _oe_decides_close(rows, estimates, grid, *, ic, levels, alpha, score) -> None:
    """oe's validation fit (``oe_validation_fit_percent``) for the converged rows within
    OE_CLOSE of the best validation fit, when there are two or more of them (side by side)."""
    from .rescue import oe_fit

    scored = [
        r for r in rows
        if r["stable"] and r["converged"] and math.isfinite(_validation(r))
        and (r["n"], r["m"]) in estimates
    ]  # fmt: skip
    if not scored:
        return
    top = max(_validation(r) for r in scored)
    close = sorted(scored, key=_validation, reverse=True)[:OE_CLOSE_MAX]
    close = [r for r in close if _validation(r) >= top - OE_CLOSE]
    if len(close) < 2:  # nothing to decide
        return

    def refine(r) -> float | None:
        # at the row's α (its search's), a few evaluations: oe only has to say how far it
        # takes each structure; the chosen one's α, τ and oe are searched in full next
        e = estimates[(r["n"], r["m"])]
        try:
            # oe ends at a stable model or raises (its penalty keeps every iterate stable)
            fit = oe_fit(grid, e.structure, e.a, e.b_all, ic=ic, levels=levels, alpha_free=False,
                      x0_start=e.x0, offsets_start=(e.u0s, e.y0),
                      max_nfev=OE_CLOSE_NFEV)  # fmt: skip
            return score(fit).validation_fit_percent
        except CANDIDATE_ERRORS:
            return None

    for r, v in zip(close, map_candidates(refine, close), strict=True):
        r["oe_validation_fit_percent"] = v
        said = f"oe from it validates at {v:.1f} %" if v is not None else "oe from it failed"
        r["note"] = (r["note"] + "; " if r["note"] else "") + said


def _choose(rows: list[dict], ok: list[dict]) -> tuple[dict, str, tuple[str, ...]]:
    """The chosen row, the rule it was chosen by, and the warning when another stable
    structure is more than VALIDATION_GAP points better on validation."""
    scored = [r for r in ok if math.isfinite(_validation(r))]
    if scored:  # validated: the highest validation fit, ties to the lower BIC
        best = max(scored, key=lambda r: (_validation(r), -r["bic"]))
        rule = ORDER_RULE_VALIDATED
    else:
        best, rule = min(ok, key=lambda r: r["bic"]), ORDER_RULE
    warnings = []
    mine = _validation(best)
    better = [r for r in rows if r["stable"] and _validation(r) > mine + VALIDATION_GAP]
    if math.isfinite(mine) and better:
        top = max(better, key=_validation)
        why = top["note"] or ("not converged" if not top["converged"] else "not chosen")
        warnings.append(
            f"order: the chosen n={best['n']}, m={best['m']} validates at {mine:.1f} %, "
            f"n={top['n']}, m={top['m']} at {_validation(top):.1f} % ({why}): its structure "
            "may generalise better"
        )
    return best, rule, tuple(warnings)


def _finish_rescued(rows, rescued, grid, *, ic, levels, alpha, score) -> None:
    """Rescued structures whose oe stopped at its budget, taken on to convergence — only those
    that could be chosen: better, by the order search's criterion (the validation fit when
    validated, else BIC), than every converged row. Best first; each that finishes raises
    the bar for the next."""
    from .rescue import finish_rescue

    def key(r):  # larger is better
        v = _validation(r)
        return v if math.isfinite(v) else -r["bic"]

    def done_ok():
        return [r for r in rows if r["stable"] and r["converged"] and r["bic"] is not None]

    todo = [
        r for r in rows
        if r.get("rescued") and not r["converged"] and r["stable"] and r["bic"] is not None
    ]  # fmt: skip
    todo.sort(key=key, reverse=True)

    def finish(r):
        k = (r["n"], r["m"])
        return finish_rescue(grid, rescued[k], ic=ic, levels=levels, alpha_free=alpha == "auto")

    # side by side, every one that could win now is finished at once (a finish raising the
    # bar may make the next one's unneeded: it is then not used); one by one, only as needed
    bar0 = max((key(o) for o in done_ok()), default=-math.inf)
    could = [r for r in todo if key(r) > bar0]
    ahead = dict(zip(map(id, could), map_candidates(finish, could), strict=True)) if (
        jobs() > 1 and len(could) > 1) else {}  # fmt: skip
    for r in todo:
        bar = max((key(o) for o in done_ok()), default=-math.inf)
        if key(r) <= bar:
            continue
        est = ahead[id(r)] if id(r) in ahead else finish(r)
        if est is not None:
            rescued[(r["n"], r["m"])] = est
            _fill_row(r, est, score, grid.n_samples)


def _n_levels(levels) -> int:
    """The rest levels ``levels`` = (u0, y0) make parameters (u0 one flag, or one per input)."""
    u0, y0 = levels
    return (sum(map(bool, u0)) if isinstance(u0, tuple) else int(bool(u0))) + int(bool(y0))


def _order_row(
    grid: Grid,
    n: int,
    ms: tuple[int, ...],
    *,
    alpha: float | str,
    ic: bool,
    prefilter: str,
    score: Callable[[Estimate], Score],
    tol: float,
    max_iter: int,
    levels=(False, False),
    validated: bool = False,
) -> tuple[dict, Estimate | None, AlphaScan | None] | _Pending:
    """One structure of the order search: its table row, its srivc fit (with α searched, at
    the best point of the α scan) and the α scan to refine; or, when srivc gives no stable
    model, a :class:`_Pending` for :func:`_rescue_row` (oe from the starts of
    :mod:`.rescue`, once the next-lower n's fits are known). ``ms``: every input's m."""
    m = ms[0]
    row: dict = {
        "n": n,
        "m": m,
        "alpha": None,
        "p": n + sum(ms) + (n if ic else 0) + _n_levels(levels) + (1 if alpha == "auto" else 0),
        "fit_percent": None,
        "validation_fit_percent": None,
        "sigma2": None,
        "aic": None,
        "bic": None,
        "stable": False,
        "converged": False,
        "note": "",
        "rescued": False,
    }
    search = None
    est: Estimate | None = None
    failed = ""
    if isinstance(levels[0], tuple):  # several inputs' levels: can this structure tell them?
        from ..estimate import check_levels

        try:
            st = ModelStructure(0.5, n, ms)
            check_levels(st, levels[0], grid.delays, ic=ic, y0=bool(levels[1]))
        except IdentifiabilityError as exc:  # whatever α: no scan, no rescue
            row["note"] = str(exc).split(";")[0]
            return row, None, None
    try:
        if alpha == "auto":
            search = scan_alpha(
                grid, n, ms, ic=ic, prefilter=prefilter, levels=levels,
                validate=(lambda e: score(e).validation_fit_percent) if validated else None,
            )  # fmt: skip
            est = search.estimate
        else:
            st = ModelStructure(float(alpha), n, ms)
            est = srivc_at(
                grid, st, ic=ic, prefilter=prefilter, tol=tol, max_iter=max_iter, levels=levels
            )
    except CANDIDATE_ERRORS as exc:  # this structure fails; the search goes on
        failed = failure_reason(exc).split(";")[0]
    if est is None or not est.tf().is_stable():
        # before the structure is called unstable: oe from other starts (rescue.py)
        return _Pending(row, n, ms, est, failed)
    if not _fill_row(row, est, score, grid.n_samples):
        return row, None, None
    return row, est, search


@dataclass(frozen=True)
class _Pending:
    """A structure srivc gave no stable model of, waiting for its rescue: its row so far,
    n, every input's m, srivc's last iterate (or None) and why it failed."""

    row: dict
    n: int
    ms: tuple[int, ...]
    est: Estimate | None
    failed: str


def _rescue_row(
    grid: Grid, p: _Pending, *, alpha, ic, prefilter, score, levels, lower
) -> tuple[dict, Estimate | None, None]:
    """oe from the starts of :mod:`.rescue` for a structure srivc could not fit (``lower``:
    the best model of the next-lower n); the row, and its estimate when one was stable."""
    from .rescue import rescue_structure

    row, n, est = p.row, p.n, p.est
    st = ModelStructure(0.5 if alpha == "auto" else float(alpha), n, p.ms)
    rescued = rescue_structure(
        grid, st, _rescue_starts(grid, st, est, lower, ic=ic, prefilter=prefilter,
                                 levels=levels, alpha_auto=alpha == "auto"),
        ic=ic, levels=levels, alpha_free=alpha == "auto",
    )  # fmt: skip
    why = p.failed or ("srivc unstable" if est is not None else "srivc failed")
    row["note"] = f"{why}; {rescued.note}"
    if rescued.estimate is None:
        return row, None, None
    row["rescued"] = True
    if not _fill_row(row, rescued.estimate, score, grid.n_samples):
        return row, None, None
    return row, rescued.estimate, None


def _fill_row(row: dict, est: Estimate, score, N: int) -> bool:
    """The row's α, stability, convergence, scores and criteria from ``est``; False when its
    simulation fails (the row says why)."""
    row["alpha"] = est.structure.alpha
    row["converged"] = bool(est.converged)
    row["stable"] = bool(est.tf().is_stable())
    if row["stable"]:
        try:
            sc = score(est)
        except CANDIDATE_ERRORS as exc:
            row["stable"] = False
            row["note"] = f"not simulated: {failure_reason(exc)}"
            return False
        s2 = sc.sigma2
        row["fit_percent"] = sc.fit_percent
        row["validation_fit_percent"] = sc.validation_fit_percent
        row["sigma2"] = s2
        if s2 > 0 and math.isfinite(s2):
            row["aic"] = N * math.log(s2) + 2 * row["p"]
            row["bic"] = N * math.log(s2) + row["p"] * math.log(N)
    if not row["note"] or row["note"] in ("unstable", "did not converge"):
        row["note"] = (
            ""
            if row["stable"] and row["converged"]
            else ("unstable" if not row["stable"] else "did not converge")
        )
    return True


def _best_below(rows: list[dict], estimates: dict, n: int) -> Estimate | None:
    """The stable model of lowest BIC among the structures with n − 1 poles (a start to pad)."""
    ok = [r for r in rows if r["n"] == n - 1 and r["bic"] is not None and r["stable"]]
    ok = [r for r in ok if (r["n"], r["m"]) in estimates]
    if not ok:
        return None
    best = min(ok, key=lambda r: r["bic"])
    return estimates[(best["n"], best["m"])]


def _rescue_starts(
    grid: Grid,
    st: ModelStructure,
    last: Estimate | None,
    lower: Estimate | None,
    *,
    ic: bool,
    prefilter: str,
    levels,
    alpha_auto: bool,
):
    """The starts of :func:`.rescue.rescue_structure` for a structure srivc could not fit: the
    lower-order model padded (its α when α is searched), ls at that α, srivc's last iterate."""
    from .rescue import Start, pad

    starts = []
    alpha0 = st.alpha
    if lower is not None:
        padded = pad(lower, st)
        if padded is not None:
            starts.append(padded)
            alpha0 = padded.alpha if alpha_auto else st.alpha
    try:
        ls = _ls_start(grid, st.with_alpha(alpha0), prefilter, ic, levels)
        starts.append(Start(f"ls at α={alpha0:g}", alpha0, ls.a, ls.b_all))
    except CANDIDATE_ERRORS:
        pass
    if last is not None:
        starts.append(Start("srivc reflected", last.structure.alpha, last.a, last.b_all))
    return starts
