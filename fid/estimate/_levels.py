"""Rest levels of several inputs: which are parameters, whether the data determine them, and
how they are read off the free coefficients of their step columns.

The model is y = y0 + Σ_i N_i(p)/D(p) e^{−τ_i p}[u_i − u0_i] (fid's signals are zero before
t0, so each u_i − u0_i held from t0 carries the step −u0_i·H(t − τ_i)). Filtered by 1/Q (the
prefilter F, or srivc's Â), the levels' terms are

    y0·D(p)[H]/Q − Σ_i u0_i·N_i(p)[H(t − τ_i)]/Q = Σ_k c_k s^{kα−1}/Q  +  Σ_g Σ_k d_{g,k} …

one set of step columns per distinct dead time g (τ = 0: the undelayed s^{kα−1}/Q, which y0's
term spans too), with c_k = y0·D_k − Σ_{i∈g0} u0_i·N_{i,k} and d_{g,k} = −Σ_{i∈g} u0_i·N_{i,k}
(D_k, N_{i,k} the coefficients of λ^k). Bilinear in (a, b) and the levels, so each column gets
a free coefficient (linear and exact) and the levels are solved from them once a, b are known
(:func:`solve_levels`). Two inputs with the same dead time whose numerators have one
coefficient each (m = 1) share one step column: only Σ b_i·u0_i is determined, not each level
(:func:`check_levels` says so before anything is fitted).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..errors import IdentifiabilityError
from ..types import ModelStructure, level_name

__all__ = [
    "check_levels",
    "delay_groups",
    "level_inputs",
    "level_names",
    "only_first",
    "solve_levels",
    "start_levels",
]


def level_inputs(u0, n_inputs: int) -> tuple[bool, ...]:
    """Which inputs' rest levels are parameters, one flag per input.

    Parameters
    ----------
    u0 : bool or sequence of bool
        True: the first input's (a one-input run's u0, as before several inputs had levels);
        a sequence: one flag per input.
    n_inputs : int
    """
    if isinstance(u0, (tuple, list)):
        flags = tuple(bool(v) for v in u0)
        if len(flags) != n_inputs:
            raise ValueError(f"u0 flags: {len(flags)} for {n_inputs} input(s)")
        return flags
    return (bool(u0),) + (False,) * (n_inputs - 1)


def only_first(flags: Sequence[bool]) -> bool:
    """At most the first input's level is a parameter (the one-level code paths)."""
    return not any(flags[1:])


def level_names(flags: Sequence[bool]) -> tuple[str, ...]:
    """θ names of the estimated levels, in input order (``u0``, ``u0_u2`` …)."""
    return tuple(level_name(i) for i, f in enumerate(flags) if f)


def start_levels(u0, n_inputs: int) -> tuple[float, ...]:
    """Every input's starting level from ``offsets_start``'s u0: a number (or None) for the
    first input (the others 0), or one per input."""
    if isinstance(u0, (tuple, list, np.ndarray)):
        out = tuple(0.0 if v is None else float(v) for v in u0)
        return out + (0.0,) * (n_inputs - len(out))
    return (0.0 if u0 is None else float(u0),) + (0.0,) * (n_inputs - 1)


def delay_groups(flags: Sequence[bool], delays: Sequence[float]) -> list[list[int]]:
    """The estimated inputs grouped by dead time (each group one set of step columns), the
    undelayed group first when there is one; inputs in input order within a group."""
    groups: dict[float, list[int]] = {}
    for i, f in enumerate(flags):
        if f:
            groups.setdefault(float(delays[i]), []).append(i)
    return [groups[k] for k in sorted(groups)]


def _matched(limits: Sequence[int]) -> bool:
    """Generic full column rank of a matrix whose column j may be non-zero in its first
    ``limits[j]`` rows only: every column finds its own row (greedy, smallest first)."""
    return all(lim >= j + 1 for j, lim in enumerate(sorted(limits)))


def check_levels(
    structure: ModelStructure,
    flags: Sequence[bool],
    delays: Sequence[float],
    *,
    ic: bool,
    y0: bool,
    input_names: Sequence[str] | None = None,
) -> None:
    """Raise when the data cannot determine the estimated levels apart (whatever the noise).

    Each group of equal dead time determines as many levels as its numerators have
    independent coefficients: input i's step column is Σ_{k<m_i} N_{i,k} s^{kα−1}, so the
    group's matrix [N_{i,k}] needs full column rank (generically: the inputs sorted by m_i,
    the j-th has m_i ≥ j). y0 joins the undelayed group with its n + 1 columns.

    Parameters
    ----------
    structure : ModelStructure
        n and every input's m.
    flags : sequence of bool
        Which inputs' levels are estimated, one per input.
    delays : sequence of float
        Every input's dead time τ_i (s); equal ones share their step columns.
    ic : bool
        x(0) is estimated too.
    y0 : bool
        y0 is estimated too.
    input_names : sequence of str, optional
        The inputs' names for the message [default: ``input 1``, ``input 2`` …].

    Raises
    ------
    IdentifiabilityError
        Several levels with x(0) estimated (only c_0 = y0·a_n − Σ u0_i·b_{i,m} is new), or a
        group whose levels share their step columns.
    """
    names = list(input_names or [f"input {i + 1}" for i in range(len(flags))])
    which = [i for i, f in enumerate(flags) if f]
    if ic and (len(which) > 1 or (which and which[0] != 0)):
        raise IdentifiabilityError(
            "with x(0) estimated, only the first input's rest level is estimated (x(0)'s "
            "columns leave one level term, y0·a_n − Σ u0_i·b_i,m): give the other inputs' "
            "u0 as values, or --ic off"
        )
    ms = structure.ms
    for g in delay_groups(flags, delays):
        limits = [ms[i] for i in g]
        with_y0 = float(delays[g[0]]) == 0.0 and y0
        if with_y0:
            limits.append(structure.n + 1)
        if not _matched(limits):
            tau = float(delays[g[0]])
            shared = "no dead time" if tau == 0 else f"the same dead time {tau:g} s"
            listed = ", ".join(repr(names[i]) for i in g)
            raise IdentifiabilityError(
                f"the rest levels of inputs {listed} are not determined apart: with {shared} "
                f"their steps at t0 share the model's step columns (m = "
                f"{', '.join(str(ms[i]) for i in g)}"
                f"{f', and y0 with n = {structure.n}' if with_y0 else ''}), so only "
                "Σ b_i·u0_i is; give all but one as a value (--u0 estimate,0), or fit a "
                "larger m for them"
            )


def solve_levels(a, bs, flags, delays, c0, keep0, ds, *, y0: bool):
    """y0 and the estimated levels from the physical a, b_i and the level columns'
    coefficients (see the module docstring).

    Parameters
    ----------
    a : array_like, shape (n,)
    bs : sequence of array_like
        Every input's numerator (highest power first).
    flags, delays : sequences, one entry per input
        Which levels are estimated, and each input's dead time.
    c0 : array_like
        The coefficients of the undelayed columns s^{kα−1}/Q, k in ``keep0``.
    keep0 : sequence of int
        Those k.
    ds : sequence of array_like
        For each delayed group (:func:`delay_groups` order, the undelayed one left out), the
        coefficients of its step columns λ^{m_g−1} … λ^0 (m_g its widest numerator).
    y0 : bool
        y0 is estimated (c_k holds y0·D_k).

    Returns
    -------
    y0 : float
        c_n when no undelayed estimated input has a direct term (D_n = 1, N_{i,n} = 0, as for
        one input); else solved with the levels.
    u0 : ndarray
        The estimated levels in input order (least squares over their equations).
    """
    a = np.asarray(a, dtype=float)
    n = a.size
    D = np.concatenate([[1.0], a])[::-1]  # D[k]: coefficient of λ^k
    Ns = []
    for b in bs:
        N = np.zeros(n + 1)
        b = np.asarray(b, dtype=float)
        N[: b.size] = b[::-1]
        Ns.append(N)
    which = [i for i, f in enumerate(flags) if f]
    col = {i: j for j, i in enumerate(which)}
    groups = delay_groups(flags, delays)
    g0 = groups[0] if groups and float(delays[groups[0][0]]) == 0.0 else []
    delayed = groups[1:] if g0 else groups
    c = np.zeros(n + 1)
    c[list(keep0)] = np.asarray(c0, dtype=float)
    joint = y0 and any(Ns[i][n] != 0 for i in g0)  # a direct term: c_n holds u0's too
    yy = float(c[n]) if (y0 and not joint) else 0.0
    rows, rhs = [], []
    for k in keep0:  # c_k − y0·D_k = −Σ_{g0} u0_i N_{i,k}  (with y0 a column when joint)
        if y0 and not joint and k == n:
            continue
        r = np.zeros(len(which) + (1 if joint else 0))
        for i in g0:
            r[col[i]] = -Ns[i][k]
        if joint:
            r[-1] = D[k]
        rows.append(r)
        rhs.append(c[k] - yy * D[k])
    for g, d in zip(delayed, ds, strict=True):
        d = np.asarray(d, dtype=float)
        mg = d.size
        for j in range(mg):  # column j is λ^{m_g−1−j}
            k = mg - 1 - j
            r = np.zeros(len(which) + (1 if joint else 0))
            for i in g:
                r[col[i]] = -Ns[i][k]
            rows.append(r)
            rhs.append(d[j])
    sol = np.linalg.lstsq(np.array(rows), np.array(rhs), rcond=None)[0]
    if joint:
        yy = float(sol[-1])
        sol = sol[:-1]
    return yy, sol
