"""One unknown dead time per input (``--delay auto`` with several inputs).

y = Σ_i N_i(p^α)/D(p^α) u_i(t − τ_i). The search is coordinate-wise, then joint:

1. **Each input's whole-sample lag**, coordinate-wise, by the lag scan of :mod:`.delay`
   (``best_lag``: the output error of a fixed-pole B/F u_i(t − q·dt) for every lag q·dt in
   [0, max delay], all at once) with the other inputs' B_j/F u_j at their current lags as
   regressors that are not shifted (SWEEPS sweeps over the inputs, from lags 0).
2. **srivc at those lags** (known delays, exact filters), then **oe with θ and every τ_i
   free** from it: one exact column ∂ŷ/∂τ_i = −N_i/D u̇_i(t − τ_i) per input
   (``FilterBank.rate``), bounded to [0, max delay]. Its Gauss–Newton covariance gives every
   τ_i's standard error jointly with θ.
3. srivc at the τ̂_i is the prior of the run's methods; oe there refines the τ_i again.

There is no τ profile: the single-input search's profile over one τ has no counterpart
here (a profile over k dead times would be a k-dimensional grid of srivc fits).
"""

from __future__ import annotations

from collections.abc import Callable

from ..errors import FidError, IdentifiabilityError
from ..search_results import DelaySearch
from ..types import Grid, ModelStructure
from .delay import best_lag

__all__ = ["SWEEPS", "search_input_delays"]

#: coordinate sweeps of the lag scan over the inputs
SWEEPS = 3


def search_input_delays(
    grid: Grid,
    structure: ModelStructure,
    *,
    max_delay: float,
    ic: bool = False,
    prefilter: str = "auto",
    tol: float = 1e-9,
    max_iter: int = 30,
    progress: Callable[[str], None] | None = None,
) -> tuple[DelaySearch, tuple[float, ...]]:
    """Every input's dead time τ_i in [0, max_delay] at the structure (module docstring).

    Parameters
    ----------
    grid : Grid
        The estimation data, several inputs (their own delays are replaced).
    structure : ModelStructure
        α, n and one m per input.
    max_delay : float
        The largest τ_i, s.
    ic : bool
        Estimate x(0) in every fit.
    prefilter : str
        The lag scan's and ls's prefilter.
    tol, max_iter : float, int
        srivc's stopping rule.
    progress : callable, optional
        ``progress(label)`` at every fit.

    Returns
    -------
    DelaySearch, tuple of float
        The search (``delay`` the first input's τ̂ with its std, ``delays``/``stds`` every
        input's; ``estimate`` srivc at the τ̂_i) and the τ̂_i.

    Raises
    ------
    IdentifiabilityError
        The lag scan is singular, or srivc or oe fail at the lags found.
    """
    from ..estimate import output_error, stabilise
    from .alpha_order import srivc_at

    dt, k = grid.dt, grid.n_inputs
    lags = [0] * k
    ins = list(zip(grid.inputs, grid.intersamples, strict=True))
    for _ in range(SWEEPS):
        for i in range(k):
            gi = Grid(dt, ins[i][0], grid.y, ins[i][1], grid.rows, grid.max_shift)
            st_i = ModelStructure(structure.alpha, structure.n, structure.ms[i])
            others = tuple((u, how, lags[j] * dt) for j, (u, how) in enumerate(ins) if j != i)
            lags[i] = best_lag(gi, [st_i], prefilter=prefilter, ic=ic, max_delay=max_delay,
                               others=others)  # fmt: skip
    g = grid.with_delays(tuple(q * dt for q in lags))
    if progress:
        progress(f"srivc at lags {', '.join(f'{q * dt:g}' for q in lags)} s")
    est = srivc_at(g, structure, ic=ic, prefilter=prefilter, tol=tol, max_iter=max_iter)
    if progress:
        progress("oe with every τ_i free")
    try:
        a0, _ = stabilise(est.a, structure.alpha)
        joint = output_error(g, structure, a0, est.b_all, x0_start=est.x0, ic=ic,
                             delay_free=True, max_delay=max_delay)  # fmt: skip
    except FidError as exc:
        raise IdentifiabilityError(
            f"delay search: oe with every input's τ free failed: {exc}"
        ) from None
    taus = joint.delays
    stds = joint.std_delays
    g = grid.with_delays(taus)
    prior = srivc_at(g, structure, ic=ic, prefilter=prefilter, start=(joint.a, joint.b_all,
                     joint.x0), tol=tol, max_iter=max_iter)  # fmt: skip
    xatol = 1e-3 * dt
    hit = "upper" if any(t >= max_delay - 2 * xatol for t in taus) else None
    if hit is None and all(t <= 2 * xatol for t in taus):
        hit = "lower"
    note = (
        f"each input's τ from the ls cost of every lag 0…{max_delay:g} s ({SWEEPS} coordinate "
        f"sweeps, the other inputs at their lags: best {', '.join(f'{q * dt:g}' for q in lags)}"
        " s), then oe with θ and every τ_i free from srivc there; std from oe's Gauss–Newton "
        "covariance of (θ, τ_1 … τ_k)"
    )
    if hit == "upper":
        note += f"; the search hit --max-delay {max_delay:g} s: raise it"
    search = DelaySearch(
        delay=taus[0],
        std=stds[0],
        corr_a1=joint.correlation("delay", "a1"),
        profile=(),
        hit_bound=hit,
        estimate=prior,
        note=note,
        max_delay=float(max_delay),
        scan_lag=lags[0] * dt,
        delays=taus,
        stds=stds,
    )
    return search, taus
