"""The prefilter a run resolves for a structure, and its filtered estimation data.

``prefilter_grid`` turns the run's ``--prefilter`` setting (``auto``, ``svf:…``, ``gpmf:…``)
into a concrete :class:`~fid.types.FilterSpec` for a structure on a grid (the data's default
ω when ``auto``, or when the given filter is not stable at this α and ``fallback``) and filters
the grid once: the searches, the x(0) decision and the run's prefilter step all call it.
"""

from __future__ import annotations

from ..types import Grid, ModelStructure, Prefiltered

__all__ = ["Prefiltered", "prefilter_grid"]


def prefilter_grid(
    grid: Grid,
    structure: ModelStructure,
    prefilter: str,
    *,
    ic: bool,
    fallback: bool = False,
    offsets: bool = False,
) -> Prefiltered:
    """Resolve ``prefilter`` for ``structure`` on ``grid`` and filter it.

    Parameters
    ----------
    grid : Grid
        The data on the filters' grid.
    structure : ModelStructure
        α, n, m.
    prefilter : str
        ``auto``, ``svf:…`` or ``gpmf:…`` (see ``fid fit --prefilter``).
    ic : bool
        Compute the x(0) regressors too.
    offsets : bool
        Compute the rest-level regressors too (``--u0/--y0 estimate``).
    fallback : bool
        When the given filter is not stable at this α, use the data's default instead of
        raising (the α search tries α values the user's filter was not meant for).

    Returns
    -------
    Prefiltered
    """
    from ..errors import FidError
    from ._filters import prefilter as run_prefilter
    from ._filters import resolve_filter
    from ._spec import parse_filter

    try:
        fspec, note = resolve_filter(parse_filter(prefilter), grid, structure)
    except FidError:
        if not fallback:
            raise
        fspec, note = resolve_filter("auto", grid, structure)
    filt = run_prefilter(
        grid, structure, fspec, intersample=grid.intersample, ic=ic, offsets=offsets
    )
    return Prefiltered(filt, fspec, note)
