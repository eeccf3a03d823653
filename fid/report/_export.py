"""``fid export``'s files: the model document (schema ``fid.model/1``) and a MATLAB script."""

from __future__ import annotations

import json
import math
from pathlib import Path

from ..errors import DataError, OutputError
from ._atomic import atomic_file, check_writable_target

__all__ = ["MODEL_SCHEMA", "check_model_targets", "matlab_script", "write_model"]

MODEL_SCHEMA = "fid.model/1"


def _vec(v) -> str:
    return "[" + " ".join(repr(float(x)) for x in v) + "]"


def matlab_script(exported: dict) -> str:
    """A MATLAB script that builds the model as a FOMCON ``fotf`` and the rational one as
    ``zpk`` (Control System Toolbox), each with its dead time (``fotf``'s ioDelay, ``zpk``'s
    InputDelay); a several-input model gives ``G1 … Gk`` and ``H1 … Hk``, one per input, and
    ``G = [G1 … Gk]``-style rows are left to the user (FOMCON's fotf is single-input).

    Parameters
    ----------
    exported : dict
        A ``fid.model/1`` document.

    Returns
    -------
    str
    """
    m = exported["model"]
    a = float(m["alpha"])
    den = m["den"]
    na = [a * (len(den) - 1 - i) for i in range(len(den))]
    inputs = m.get("inputs")
    lines = [
        f"% {exported['method']} model of fid run {exported['source']['run']} "
        f"(fid {exported['fid_version']}, {MODEL_SCHEMA})",
        f"% G(s) = N(s^alpha)/D(s^alpha), alpha = {a!r}",
        "% FOMCON: fotf(a, na, b, nb, ioDelay) with denominator a, na and numerator b, nb",
    ]
    if not inputs:
        parts = [("", m["num"], m.get("delay") or 0.0, exported.get("rational"))]
    else:
        lines.append(
            f"% {len(inputs)} inputs over the common denominator: y = y0 + sum_i Gi(s)[u_i - u0_i]"
        )
        parts = [
            (str(i), inp["num"], inp.get("delay") or 0.0, inp.get("rational"))
            for i, inp in enumerate(inputs, start=1)
        ]
    for k, num, tau, r in parts:
        nb = [a * (len(num) - 1 - i) for i in range(len(num))]
        delay = f", {float(tau)!r}" if tau else ""
        if inputs:
            lines.append(f"% input {k}: {inputs[int(k) - 1].get('name')}")
        lines.append(f"G{k} = fotf({_vec(den)}, {_vec(na)}, {_vec(num)}, {_vec(nb)}{delay});")
        if r:
            z = [complex(x, y) for x, y in r["zeros"]]
            p = [complex(x, y) for x, y in r["poles"]]

            def cvec(v):
                return "[" + "; ".join(f"{c.real!r}{c.imag:+.17g}i" for c in v) + "]"

            lag = f", 'InputDelay', {float(tau)!r}" if tau else ""
            lines += [
                f"% rational (Oustaloup N = {r['order']}) over {r['band'][0]:g}..{r['band'][1]:g}"
                f" rad/s: max error {r['max_magnitude_error_db']:.3g} dB, "
                f"{r['max_phase_error_deg']:.3g} deg",
                f"H{k} = zpk({cvec(z)}, {cvec(p)}, {r['gain']!r}{lag});",
            ]
    return "\n".join(lines) + "\n"


def check_model_targets(targets, *, force: bool, inside=(), inputs=(), digests=()) -> None:
    """Check ``fid export``'s outputs before any work: writable, not in the run being read
    (``inside``), not its log (``inputs``, ``digests``), and not the same file twice.

    Raises
    ------
    OutputError
        A target exists (without ``force``), is in the run, or is named twice.
    """
    import os

    seen: dict[str, Path] = {}
    for t in targets:
        check_writable_target(Path(t), force=force, inside=inside, inputs=inputs, digests=digests)
        real = os.path.realpath(t)
        if real in seen:
            raise OutputError(
                f"--matlab {str(t)!r} is the model document -o {str(seen[real])!r}: give each "
                "its own file"
            )
        seen[real] = Path(t)


def _first_non_finite(value, where: str = "") -> str | None:
    """The path of the first NaN or infinity in a JSON-like value, else None."""
    if isinstance(value, float):
        return None if math.isfinite(value) else where or "the document"
    if isinstance(value, dict):
        items: list = list(value.items())
    elif isinstance(value, (list, tuple)):
        items = [(f"[{i}]", v) for i, v in enumerate(value)]
    else:
        return None
    for k, v in items:
        at = f"{where}{k}" if str(k).startswith("[") else f"{where}.{k}" if where else str(k)
        bad = _first_non_finite(v, at)
        if bad:
            return bad
    return None


def write_model(
    path: Path, exported: dict, *, matlab: Path | None = None, force: bool
) -> list[Path]:
    """Write the model document (and the MATLAB script) atomically.

    Raises
    ------
    DataError
        The document holds a value that is not finite (the model overflows a double).
    OutputError
        A target exists (without ``force``) or cannot be written.
    """
    targets = [Path(path)] + ([Path(matlab)] if matlab is not None else [])
    check_model_targets(targets, force=force)
    bad = _first_non_finite(exported)
    if bad:
        raise DataError(
            f"the exported model's {bad} is not finite: the {exported.get('method')} model "
            "overflows "
            "a double there (a smaller --order or a narrower --band may not)"
        )
    with atomic_file(Path(path), force=force) as tmp:
        Path(tmp).write_text(json.dumps(exported, indent=2, allow_nan=False) + "\n")
    if matlab is not None:
        with atomic_file(Path(matlab), force=force) as tmp:
            Path(tmp).write_text(matlab_script(exported))
    return targets
