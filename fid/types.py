"""Typed results that flow between fid's stages.

Array convention (written once, here): time-first. A signal is shape (N,), a set of k signals
sampled together is (N, k); t is in seconds from the first sample; every array held by these
types is read-only.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["Source", "Signals", "readonly"]


def readonly(a) -> np.ndarray:
    """A read-only float64 copy of ``a`` (a copy, so the caller's array is never aliased)."""
    arr = np.array(a, dtype=float)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True)
class Source:
    """Where signals came from: file path, its SHA-256, the format and what was selected."""

    path: str
    sha256: str
    format: str
    selection: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Signals:
    """Sampled input/output data.

    Attributes
    ----------
    t : (N,) seconds from the first sample, strictly increasing
    u, y : (N,) input and output
    names : {"t": …, "u": …, "y": …} the column (or topic:field) each came from
    source : Source
    dt : the sample interval when sampling is uniform (relative spread < 1e-6), else None
    t0 : absolute time of the first sample in the source's unit (s), 0 when unknown
    notes : what loading did (rows dropped, alignment), for the run record
    """

    t: np.ndarray
    u: np.ndarray
    y: np.ndarray | None
    names: dict
    source: Source
    dt: float | None
    t0: float = 0.0
    notes: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        for name in ("t", "u", "y"):
            v = getattr(self, name)
            if v is not None:
                object.__setattr__(self, name, readonly(v))

    @property
    def n_samples(self) -> int:
        return int(self.t.size)
