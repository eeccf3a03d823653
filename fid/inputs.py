"""Several inputs: y = Σ_i N_i(p^α)/D(p^α) u_i with one common denominator D.

The convention, written once: every per-input quantity is one tuple in input order
(``Signals.inputs``, ``Grid.inputs``/``intersamples``/``delays``, ``Estimate.numerators``/
``delays``, ``ModelStructure.ms``, ``Filtered.input_cols``); one input is the k = 1 case, and
``u``, ``b``, ``m``, ``delay`` name the first input's for single-input code. Settings that
have one value per input (``--u-col a,b``, ``--m 2,1``, ``--intersample foh,zoh``) are
comma-separated lists; one value applies to every input. This module parses them; no I/O
and no numerics beyond the sum.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .errors import SpecError

__all__ = [
    "check_delay",
    "contributions",
    "normalise_spec_inputs",
    "per_input",
    "per_input_delays",
    "split_list",
]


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


def per_input_delays(value, k: int) -> tuple[float, ...]:
    """One dead time per input: a single value applies to all ``k`` inputs (like
    ``intersample``).

    Parameters
    ----------
    value : float, str or sequence
        ``0.3``, ``"0.3,0.5"`` or a list of seconds (a pipeline file's TOML list).
    k : int
        The number of inputs.

    Returns
    -------
    tuple of float
        ``k`` dead times in s, each finite and ≥ 0.

    Raises
    ------
    SpecError
        A value that is not a number ≥ 0, or neither one value nor one per input.
    """
    import math

    from .errors import describe_value

    bad = "delay must be a number of seconds ≥ 0 (or auto, for fid fit), got"
    if isinstance(value, bool) or not isinstance(value, int | float | str | list | tuple):
        raise SpecError(f"{bad} {describe_value(value)}")
    items = [value] if isinstance(value, (int, float)) else list(split_list(value))
    out = []
    for v in items:
        try:
            if isinstance(v, bool):
                raise TypeError
            d = float(v)
        except (TypeError, ValueError):
            raise SpecError(f"{bad} {describe_value(v)}") from None
        if not (math.isfinite(d) and d >= 0):
            raise SpecError(f"delay must be a finite number of seconds ≥ 0, got {d:g}")
        out.append(d)
    if len(out) == 1:
        return tuple(out) * k
    if len(out) != k:
        raise SpecError(
            f"delay must be one value or one per input ({k} input{'s' if k > 1 else ''}), "
            f"got {len(out)}: {','.join(f'{d:g}' for d in out)}"
        )
    return tuple(out)


def contributions(
    models: Sequence, inputs: Sequence, dt: float, intersamples: Sequence[str], delays=None
):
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
    delays : sequence of float, optional
        Each input's dead time τ_i in s (``Estimate.delays``) [default: none].

    Returns
    -------
    list of ndarray, shape (N,)
        One series per input; their sum plus the free response is ŷ.
    """
    from .fractional import simulate

    return [
        np.asarray(simulate(G, u, dt, intersample=how, delay=tau).y)
        for G, u, how, tau in zip(
            models, inputs, intersamples, delays or (0.0,) * len(models), strict=True
        )
    ]


def normalise_spec_inputs(spec) -> None:
    """Normalise a PipelineSpec's per-input settings in place (its ``__post_init__``):
    ``u_col`` and ``intersample`` as comma-separated strings, ``u`` a string or a tuple of
    several, ``m`` an int, "auto" or a tuple of one m per input.

    Parameters
    ----------
    spec : PipelineSpec
        The settings being built.

    Raises
    ------
    SpecError
        An input named twice, or ``m``/``u``/``u_col``/``intersample`` of the wrong type.
    """
    from .errors import describe_value

    for name in ("u_col", "intersample"):
        v = getattr(spec, name)
        if isinstance(v, (list, tuple)):
            if not all(isinstance(x, str) for x in v):
                raise SpecError(
                    f"{name} must be a string or a list of strings, got {describe_value(v)}"
                )
            object.__setattr__(spec, name, ",".join(split_list(v)))
    from .limits import MAX_INPUTS

    u_cols = split_list(spec.u_col) if isinstance(spec.u_col, str) else ()
    many = len(u_cols) if len(u_cols) > MAX_INPUTS else 0
    if isinstance(spec.u, (list, tuple)) and len(spec.u) > MAX_INPUTS:
        many = len(spec.u)
    if many:
        raise SpecError(f"a model has at most {MAX_INPUTS} inputs; {many} are named")
    twice = next((c for i, c in enumerate(u_cols) if c in u_cols[:i]), None)
    if twice is not None:
        raise SpecError(f"input {twice!r} is named twice in --u-col {spec.u_col}: each input once")
    if isinstance(spec.u, (list, tuple)):
        if not all(isinstance(x, str) for x in spec.u) or not spec.u:
            raise SpecError(
                f"u must be TOPIC[:FIELD] or a list of them, got {describe_value(spec.u)}"
            )
        us = tuple(spec.u)
        twice = next((c for i, c in enumerate(us) if c in us[:i]), None)
        if twice is not None:
            raise SpecError(f"input {twice!r} is named twice in --u: each input once")
        object.__setattr__(spec, "u", us[0] if len(us) == 1 else us)
    m: object = spec.m
    if isinstance(m, str) and "," in m:
        m = tuple(v.strip() for v in m.split(",") if v.strip())
    if isinstance(m, list):
        m = tuple(m)
    if isinstance(m, tuple):
        try:
            if any(isinstance(v, bool) for v in m):
                raise TypeError
            ms = tuple(int(v) for v in m)
            if any(float(v) != int(v) for v in m):
                raise ValueError
        except (TypeError, ValueError):
            raise SpecError(
                f"m must be integers, one per input, got {describe_value(spec.m)}"
            ) from None
        if not ms:
            raise SpecError("m must list at least one value")
        object.__setattr__(spec, "m", ms[0] if len(ms) == 1 else ms)


def check_delay(delay: float, duration: float, what: str = "delay") -> None:
    """Refuse a dead time the record cannot show: τ ≥ the record's duration.

    Parameters
    ----------
    delay : float
        τ in s.
    duration : float
        The record's duration t_{N-1} − t_0 in s.
    what : str
        The option's name in the message.

    Raises
    ------
    SpecError
        τ is not shorter than the record.
    """
    if not delay < duration:
        raise SpecError(
            f"{what} must be shorter than the record ({duration:g} s), got {delay:g} s: no "
            "sample would see the input"
        )
