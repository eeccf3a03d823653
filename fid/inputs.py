"""Several inputs: y = Σ_i N_i(p^α)/D(p^α) u_i with one common denominator D.

The convention, written once: the first input is ``u`` everywhere (``Signals.u``, ``Grid.u``,
``Estimate.b``, ``ModelStructure.m``), so single-input code never sees the others; the second,
third … inputs are the ``*_extra`` tuples beside them (``Signals.u_extra``, ``Grid.u_extra``,
``Estimate.b_extra``, ``ModelStructure.m_extra``). Settings that have one value per input
(``--u-col a,b``, ``--m 2,1``, ``--intersample foh,zoh``) are comma-separated lists; one value
applies to every input. This module parses them; no I/O and no numerics beyond the sum.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .errors import SpecError

__all__ = ["contributions", "per_input", "split_list"]


def split_list(value) -> tuple[str, ...]:
    """``"a,b"``, ``["a", "b"]`` or ``"a"`` → a tuple of the non-empty, stripped items.

    Parameters
    ----------
    value : str or sequence of str
        A comma-separated string or a list (a pipeline file's TOML list).

    Returns
    -------
    tuple of str
    """
    if isinstance(value, str):
        items = value.split(",")
    else:
        items = [str(v) for v in value]
    return tuple(v.strip() for v in items if v.strip())


def per_input(value, k: int, name: str = "intersample") -> tuple[str, ...]:
    """One setting per input: a single value applies to all ``k`` inputs.

    Parameters
    ----------
    value : str or sequence of str
        ``"foh"``, ``"foh,zoh"`` or a list.
    k : int
        The number of inputs.
    name : str
        How an error names the setting.

    Returns
    -------
    tuple of str
        ``k`` values.

    Raises
    ------
    SpecError
        Neither one value nor one per input.
    """
    items = split_list(value)
    if len(items) == 1:
        return items * k
    if len(items) != k:
        raise SpecError(
            f"{name} must be one value or one per input ({k} input{'s' if k > 1 else ''}), "
            f"got {len(items)}: {','.join(items)}"
        )
    return items


def contributions(models: Sequence, inputs: Sequence, dt: float, intersamples: Sequence[str]):
    """Each input's share of ŷ: N_i(p^α)/D(p^α) u_i simulated exactly from rest.

    Parameters
    ----------
    models : sequence of CommensurateTF
        One stable model per input (``Estimate.models``).
    inputs : sequence of ndarray, shape (N,)
        The inputs on the uniform grid (``Grid.inputs``).
    dt : float
        The grid step.
    intersamples : sequence of str
        Each input's inter-sample assumption (``Grid.intersamples``).

    Returns
    -------
    list of ndarray, shape (N,)
        One series per input; their sum plus the free response is ŷ.
    """
    from .fractional import simulate

    return [
        np.asarray(simulate(G, u, dt, intersample=how).y)
        for G, u, how in zip(models, inputs, intersamples, strict=True)
    ]
