"""Typed results that flow between fid's stages.

Array convention (written once, here): time-first. A signal is shape (N,), a set of k signals
sampled together is (N, k); t is in seconds from the first sample; every array held by these
types is read-only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, TypeGuard

import numpy as np

from .errors import SpecError
from .fractional._tf import check_alpha

if TYPE_CHECKING:  # annotations only; types imports only the layers below it (test_layering.py)
    from .fractional import CommensurateTF
    from .validation import ResidualTest

__all__ = [
    "Estimate",
    "FilterSpec",
    "Filtered",
    "Grid",
    "MethodResult",
    "ModelStructure",
    "NoiseModel",
    "ObserverResult",
    "Prefiltered",
    "RecursiveEstimate",
    "Score",
    "Signals",
    "SimulatedTruth",
    "Source",
    "check_alpha",
    "level_name",
    "numerator_names",
    "handover",
    "readonly",
]


def readonly(a) -> np.ndarray:
    """``a`` as a read-only float64 array.

    An array nobody can write to any more — read-only, float64, and its memory owned by
    read-only numpy arrays all the way down (e.g. one a stage handed over with
    :func:`handover`, or another result type's array) — is taken as it is; anything else is
    copied, so the caller's array is never aliased.
    """
    if isinstance(a, np.ndarray) and a.dtype == np.float64 and _frozen(a):
        return a
    arr = np.array(a, dtype=float)
    arr.setflags(write=False)
    return arr


def _frozen(a: np.ndarray) -> bool:
    """Whether ``a`` and every array its memory comes from are read-only numpy arrays."""
    while True:
        if a.flags.writeable:
            return False
        base = a.base
        if base is None:
            return True
        if not isinstance(base, np.ndarray):  # a foreign buffer (bytes, Arrow, mmap): copy
            return False
        a = base


def handover(a: np.ndarray) -> np.ndarray:
    """Make ``a`` (and the numpy arrays its memory comes from) read-only in place and return
    it: the caller hands it over to a result type without a copy (:func:`readonly` keeps it as
    it is). Only for an array the caller made and no one else holds a writable view of.

    Parameters
    ----------
    a : numpy.ndarray
        A float64 array the caller owns.

    Returns
    -------
    numpy.ndarray
        ``a`` itself, now read-only.
    """
    x: object = a
    while isinstance(x, np.ndarray):
        x.setflags(write=False)
        x = x.base
    return a


@dataclass(frozen=True)
class Source:
    """Where signals came from.

    Attributes
    ----------
    path : str
        The file as given.
    sha256 : str
        SHA-256 of the file's bytes (hex).
    format : str
        ``csv``, ``parquet`` or ``mcap``.
    selection : dict
        What was selected in it: for MCAP the topics, fields, encodings, schemas, the time
        source, alignment, resampling, recovery and the reader used; empty for tables.
    """

    path: str
    sha256: str
    format: str
    selection: dict = field(default_factory=dict)


def _is_number(v) -> TypeGuard[float]:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _finite_list(v, most: int = 64) -> TypeGuard[list[float]]:
    return isinstance(v, list) and 0 < len(v) <= most and all(_is_number(x) for x in v)


@dataclass(frozen=True)
class SimulatedTruth:
    """The model that made a simulated log (``fid simulate`` writes it into the file).

    Attributes
    ----------
    num : tuple of float
        b1…bm, highest power of s^α first.
    den : tuple of float
        1, a1…an (monic).
    alpha : float
        The commensurate order.
    x0 : tuple of float or None
        The initial pseudo-state (observable canonical form), None when at rest.
    delay : float
        The dead time τ of u in s (``fid simulate --delay``).
    nums : tuple of tuple of float
        Every input's numerator of a several-input simulation (empty for one input: ``num``).
    """

    num: tuple[float, ...]
    den: tuple[float, ...]
    alpha: float
    x0: tuple[float, ...] | None = None
    nums: tuple[tuple[float, ...], ...] = ()
    delay: float = 0.0

    @classmethod
    def from_meta(cls, meta: dict) -> SimulatedTruth | None:
        """The truth recorded in a file's ``fid`` metadata, or None when it records none.

        Only fid simulate's record is taken: ``model`` with finite ``num`` and ``den`` lists
        (at most 64 entries) and 0 < ``alpha`` ≤ 1, and an optional finite ``x0`` list beside
        it; anything else (another writer's metadata, or hostile) is ignored.
        """
        model = meta.get("model") if isinstance(meta, dict) else None
        if not isinstance(model, dict):
            return None
        num, den, alpha = model.get("num"), model.get("den"), model.get("alpha")
        if not (_finite_list(num) and _finite_list(den) and _is_number(alpha)):
            return None
        if not 0 < alpha <= 1:
            return None
        x0 = meta.get("x0")
        delay = meta.get("delay")
        inputs = model.get("inputs")
        every: tuple[tuple[float, ...], ...] = ()
        if isinstance(inputs, list) and 1 < len(inputs) <= 64:
            nums = [i.get("num") if isinstance(i, dict) else None for i in inputs]
            if all(_finite_list(v) for v in nums):
                every = tuple(tuple(float(x) for x in v) for v in nums)  # type: ignore[union-attr]
        return cls(
            num=tuple(float(v) for v in num),
            den=tuple(float(v) for v in den),
            alpha=float(alpha),
            x0=tuple(float(v) for v in x0) if _finite_list(x0) else None,
            delay=float(delay) if _is_number(delay) and 0 <= delay < math.inf else 0.0,
            nums=every,
        )

    def to_dict(self) -> dict:
        return {
            "num": list(self.num),
            "den": list(self.den),
            "alpha": self.alpha,
            "x0": None if self.x0 is None else list(self.x0),
            "delay": self.delay,
            # several inputs: every input's numerator, as fid simulate's model.inputs
            **({"inputs": [{"num": list(v)} for v in self.nums]} if self.nums else {}),
        }


def _each_input(given) -> tuple:
    """One input (an array, a list of numbers) as a 1-tuple; a sequence of arrays as is."""
    if isinstance(given, (list, tuple)) and given and np.ndim(given[0]) >= 1:
        return tuple(given)
    return (given,)


# Relative spread of the sample intervals below which a grid counts as uniform.
UNIFORM_RTOL = 1e-6


def uniform_dt(t: np.ndarray) -> float | None:
    """The sample interval when t is uniform to ``UNIFORM_RTOL``, else None.

    Parameters
    ----------
    t : numpy.ndarray
        Sample times, strictly increasing, shape (N,).

    Returns
    -------
    float or None
        (t_end − t_0)/(N − 1) when every interval is within ``UNIFORM_RTOL`` (1e-6) of it,
        else None (also for a single sample).
    """
    d = np.diff(t)
    if d.size == 0:
        return None
    # spacing from the end points: exact for t = t0 + k·dt, robust to per-sample rounding
    dt = float((t[-1] - t[0]) / (t.size - 1))
    if np.max(np.abs(d - dt)) <= UNIFORM_RTOL * dt:
        return dt
    return None


@dataclass(frozen=True, init=False)
class Signals:
    """Sampled input/output data.

    Attributes
    ----------
    t : ndarray, shape (N,)
        Seconds from the first sample, strictly increasing.
    inputs : tuple of ndarray, shape (N,) each
        Every input in order (one for a single-input log); ``u`` is the first. Given as
        ``u=`` (an array: one input; a sequence of arrays: every input) or ``inputs=``.
    y : ndarray, shape (N,) or None
        The output (None for an input-only file).
    names : dict
        ``{"t": …, "u": …, "y": …}``: the column (or topic:field) each came from (``u`` the
        first input's).
    source : Source
        The file and what was selected in it.
    dt : float or None
        The sample interval when sampling is uniform (relative spread < 1e-6), else None.
    t0 : float
        Absolute time of the first sample in the source's unit (s), 0 when unknown.
    notes : tuple of str
        What loading did (rows dropped, alignment), for the run record.
    truth : SimulatedTruth or None
        The model that simulated the log, when the file records one.
    input_names : tuple of str
        Every input's column (or topic:field), in order; given empty for one input, it is
        ``(names["u"],)``.
    reference : ndarray, shape (N,) or None
        The reference r of a closed-loop log (the set-point the controller follows; its
        column or topic:field is ``names["r"]``), or None.
    """

    t: np.ndarray
    inputs: tuple[np.ndarray, ...]
    y: np.ndarray | None
    names: dict[str, str | None]
    source: Source
    dt: float | None
    t0: float
    notes: tuple[str, ...]
    truth: SimulatedTruth | None
    input_names: tuple[str, ...]
    reference: np.ndarray | None

    def __init__(
        self, t, u=None, y=None, names=None, source=None, dt=None, t0: float = 0.0,
        notes: tuple[str, ...] = (), truth: SimulatedTruth | None = None,
        input_names: tuple[str, ...] = (), *, inputs=None, reference=None,
    ) -> None:  # fmt: skip
        given = u if inputs is None else inputs
        if given is None:
            raise ValueError("Signals needs its input(s): u= (or inputs=)")
        ins = tuple(readonly(v) for v in _each_input(given))
        names = dict(names or {})
        input_names = tuple(input_names) or (str(names.get("u")),)
        if len(input_names) != len(ins):
            raise ValueError("input_names must have one entry per input")
        if any(v.shape != ins[0].shape for v in ins):
            raise ValueError("every input must have one value per sample, as u")
        if reference is not None:
            reference = readonly(reference)
            if reference.shape != ins[0].shape:
                raise ValueError("the reference must have one value per sample, as u")
        for k, v in (("t", readonly(t)), ("inputs", ins), ("y", None if y is None else
                     readonly(y)), ("names", names), ("source", source), ("dt", dt),
                     ("t0", t0), ("notes", tuple(notes)), ("truth", truth),
                     ("input_names", input_names), ("reference", reference)):  # fmt: skip
            object.__setattr__(self, k, v)

    @property
    def u(self) -> np.ndarray:
        """The first input (one input's u)."""
        return self.inputs[0]

    @property
    def n_samples(self) -> int:
        return int(self.t.size)

    @property
    def n_inputs(self) -> int:
        """The number of inputs."""
        return len(self.inputs)

    def window(self, start: float, end: float) -> Signals:
        """The samples with ``start ≤ t ≤ end`` (s from the first sample) as a log of their own:
        its time from its first sample, ``t0`` moved with it, the window in its source's
        ``selection`` (``window``: [start, end]) and its notes.

        Parameters
        ----------
        start, end : float
            The window, in seconds from this log's first sample.

        Returns
        -------
        Signals

        Raises
        ------
        DataError
            The window holds fewer than two samples (it names the log's span).
        """
        from .errors import DataError

        t = np.asarray(self.t)
        keep = np.flatnonzero((t >= start - 1e-9 * max(abs(start), 1.0))
                              & (t <= end + 1e-9 * max(abs(end), 1.0)))  # fmt: skip
        if keep.size < 2:
            raise DataError(
                f"window {start:g}:{end:g} s holds {keep.size} sample(s); the log spans "
                f"0 … {float(t[-1]):g} s ({t.size} samples)"
            )
        i0, i1 = int(keep[0]), int(keep[-1]) + 1
        cut = slice(i0, i1)
        src = self.source
        if src is not None:
            src = replace(src, selection={**src.selection, "window": [float(start), float(end)]})
        note = f"window {start:g}:{end:g} s: samples {i0 + 1} … {i1} of {t.size}"
        tt = t[cut] - t[i0]
        return Signals(
            tt,
            inputs=tuple(np.asarray(v)[cut] for v in self.inputs),
            y=None if self.y is None else np.asarray(self.y)[cut],
            names=self.names,
            source=src,
            dt=self.dt if self.dt is not None else uniform_dt(tt),  # a piece between gaps
            t0=self.t0 + float(t[i0]),
            notes=(*self.notes, note),
            truth=self.truth,
            input_names=self.input_names,
            reference=None if self.reference is None else np.asarray(self.reference)[cut],
        )


@dataclass(frozen=True, init=False)
class ModelStructure:
    """Commensurate order α and degrees: n denominator coefficients, m numerator (eq. (1)).

    m ≤ n + 1: m = n + 1 is a biproper model, b1 s^{nα} + … over s^{nα} + …, whose direct
    term (feedthrough) is b1 (y follows u within the sample).

    A model of several inputs, y = Σ_i N_i(p^α)/D(p^α) u_i with the common denominator D, has
    one numerator size per input, ``ms`` (one input is the k = 1 case); θ holds the numerators
    in input order, the first input's named b1…bm and input i's (i ≥ 2) ``b1_u{i}`` … (see
    :func:`numerator_names`).

    Parameters
    ----------
    alpha : float
    n : int
    m : int or sequence of int
        One input's numerator size, or every input's (also accepted as ``ms=``).
    """

    alpha: float
    n: int
    ms: tuple[int, ...]

    def __init__(self, alpha: float, n: int, m=None, *, ms=None) -> None:
        from .limits import MAX_INPUTS, MAX_ORDER

        sizes = m if ms is None else ms
        if sizes is None:
            raise SpecError("m must be given: one numerator size, or one per input")
        sizes = (sizes,) if np.ndim(sizes) == 0 else tuple(sizes)
        object.__setattr__(self, "alpha", check_alpha(alpha))
        if int(n) != n or n < 1:
            raise SpecError(f"n must be a positive integer, got {n}")
        object.__setattr__(self, "n", int(n))
        if self.n > MAX_ORDER:
            raise SpecError(
                f"n must be at most {MAX_ORDER} (a denominator of {MAX_ORDER} coefficients in "
                f"s^α: beyond, the regression cannot resolve the coefficients), got {self.n}"
            )
        if not sizes:
            raise SpecError("m must be given for at least one input")
        if len(sizes) > MAX_INPUTS:
            raise SpecError(f"a model has at most {MAX_INPUTS} inputs, got {len(sizes)}")
        checked = []
        for i, v in enumerate(sizes, start=1):
            if int(v) != v or v < 1:
                every = " for every input" if i > 1 else ""
                raise SpecError(f"m must be a positive integer{every}, got {v}")
            if v > self.n + 1:
                where = "" if i == 1 else f" of input {i}"
                raise SpecError(
                    f"m{where} must be ≤ n + 1 (numerator degree m-1 at most n; m = n + 1 is a "
                    f"direct term), got m={int(v)} > n + 1={self.n + 1}"
                )
            checked.append(int(v))
        object.__setattr__(self, "ms", tuple(checked))

    @property
    def m(self) -> int:
        """The first input's numerator size (one input's m)."""
        return self.ms[0]

    @property
    def n_inputs(self) -> int:
        return len(self.ms)

    @property
    def n_params(self) -> int:
        return self.n + sum(self.ms)

    @property
    def biproper(self) -> bool:
        """Some input has a direct term (its m is n + 1)."""
        return max(self.ms) > self.n

    def with_alpha(self, alpha: float) -> ModelStructure:
        """The same degrees at another α."""
        return ModelStructure(alpha, self.n, self.ms)

    def param_names(self, noise: bool = False) -> list[str]:
        names = [f"a{i}" for i in range(1, self.n + 1)] + numerator_names(self.ms)
        if noise:
            names += [f"c{i}" for i in range(1, self.n + 1)]
        return names


def numerator_names(ms) -> list[str]:
    """θ names of the numerators: b1…bm of the first input, ``b{j}_u{i}`` of input i ≥ 2.

    The first input keeps its single-input names, so a one-input run is unchanged.
    """
    names = [f"b{j}" for j in range(1, ms[0] + 1)]
    for i, m in enumerate(ms[1:], start=2):
        names += [f"b{j}_u{i}" for j in range(1, m + 1)]
    return names


def level_name(i: int) -> str:
    """θ name of input ``i``'s rest level (0-based): ``u0`` for the first (a one-input run's
    name), ``u0_u{i+1}`` for the others (like ``b1_u2``)."""
    return "u0" if i == 0 else f"u0_u{i + 1}"


@dataclass(frozen=True)
class FilterSpec:
    """A prefilter: method 1 ``svf`` (F(p^α), monic, degree n) or method 2 ``gpmf``
    (1/H = (p^α + ω)^{-κ}).

    ``coefficients`` are f1…fn of F = p^{nα} + f1 p^{(n-1)α} + … + fn; ``omega`` alone means a
    single root of multiplicity n (svf) or κ (gpmf).
    """

    kind: str
    coefficients: tuple[float, ...] | None = None
    omega: float | None = None
    kappa: int | None = None

    def denominator(self, n: int) -> np.ndarray:
        """Coefficients of F (degree n) or H (degree κ), monic, highest power first."""
        if self.coefficients is not None:
            return np.concatenate([[1.0], np.asarray(self.coefficients, dtype=float)])
        return np.real(np.poly(np.full(self._order(n), -float(self._omega()))))

    def roots(self, n: int) -> list[tuple[complex, int]] | None:
        """Exact roots with multiplicity when the filter is given by ω (else None: use np.roots)."""
        if self.coefficients is not None:
            return None
        return [(complex(-self._omega()), self._order(n))]

    def _omega(self) -> float:
        if self.omega is None:
            raise ValueError("a filter without coefficients needs omega")
        return float(self.omega)

    def _order(self, n: int) -> int:
        if self.kind == "svf":
            return n
        if self.kappa is None:
            raise ValueError("a gpmf filter needs kappa")
        return int(self.kappa)

    def describe(self) -> str:
        if self.kind == "svf":
            if self.coefficients is not None:
                return "svf:" + ",".join(f"{c:g}" for c in self.coefficients)
            return f"svf:omega={self.omega:g}"
        return f"gpmf:omega={self.omega:g},kappa={self.kappa}"

    def to_dict(self) -> dict:
        return {
            "kind": self.kind,
            "spec": self.describe(),
            "coefficients": None if self.coefficients is None else list(self.coefficients),
            "omega": self.omega,
            "kappa": self.kappa,
        }


@dataclass(frozen=True, init=False)
class Grid:
    """u and y on the uniform grid the exact filters run on, and where the samples sit on it.

    For a uniformly sampled log the grid is the samples (``rows`` None). For a non-uniform one
    it is a finer grid of step ``dt`` onto which each sample time is rounded (at most
    ``max_shift`` s): u held (or linear) and y linear between the original samples, exactly;
    ``rows`` are the grid indices of the samples, the only places regressions and fits are
    formed.

    ``inputs``, ``intersamples`` and ``delays`` hold every input's signal, inter-sample
    assumption and dead time τ_i (G_i(s)e^{-τ_i s}: every filter of u_i honours it); ``u``,
    ``intersample`` and ``delay`` are the first input's. Given as one array, one string, one
    number (or ``delay=``), they are a single input's; delays given shorter are 0.

    ``instruments`` (closed-loop logs with a reference r): every input's share from r, û_i on
    the grid (:func:`fid.prefilter.reference_projection`), from which srivc builds its
    instruments instead of from u_i; ``instruments_note`` says how it was fitted.
    """

    dt: float
    inputs: tuple[np.ndarray, ...]
    y: np.ndarray
    intersamples: tuple[str, ...]
    rows: np.ndarray | None
    max_shift: float
    delays: tuple[float, ...]
    instruments: tuple[np.ndarray, ...] | None
    instruments_note: str | None

    def __init__(
        self, dt, inputs, y, intersamples, rows=None, max_shift: float = 0.0, delays=(), *,
        delay=None, instruments=None, instruments_note: str | None = None,
    ) -> None:  # fmt: skip
        ins = tuple(readonly(v) for v in _each_input(inputs))
        hows = (intersamples,) * len(ins) if isinstance(intersamples, str) else tuple(intersamples)
        if len(hows) != len(ins):
            raise ValueError("intersamples must have one entry per input")
        taus = (delays,) if np.ndim(delays) == 0 else tuple(delays)
        if delay is not None:
            taus = (float(delay), *taus[1:])
        if len(taus) > len(ins):
            raise ValueError(f"delays has {len(taus)} entries for {len(ins)} input(s)")
        taus = tuple(float(d) for d in taus) + (0.0,) * (len(ins) - len(taus))
        if rows is not None:
            r = np.array(rows, dtype=np.int64)
            r.setflags(write=False)
            rows = r
        if instruments is not None:
            instruments = tuple(readonly(v) for v in instruments)
            if len(instruments) != len(ins) or any(
                v.shape != w.shape for v, w in zip(instruments, ins, strict=True)
            ):
                raise ValueError("instruments must hold one signal per input, each as u")
        for k, v in (("dt", dt), ("inputs", ins), ("y", readonly(y)), ("intersamples", hows),
                     ("rows", rows), ("max_shift", max_shift), ("delays", taus),
                     ("instruments", instruments),
                     ("instruments_note", instruments_note)):  # fmt: skip
            object.__setattr__(self, k, v)

    @property
    def u(self) -> np.ndarray:
        """The first input on the grid."""
        return self.inputs[0]

    @property
    def intersample(self) -> str:
        """The first input's inter-sample assumption."""
        return self.intersamples[0]

    @property
    def delay(self) -> float:
        """The first input's dead time τ in s."""
        return self.delays[0]

    @property
    def n_inputs(self) -> int:
        return len(self.inputs)

    @property
    def n_grid(self) -> int:
        return int(self.u.size)

    @property
    def n_samples(self) -> int:
        return self.n_grid if self.rows is None else int(self.rows.size)

    def at_samples(self, x: np.ndarray) -> np.ndarray:
        """Rows of a grid array (N_grid, …) at the original samples."""
        return x if self.rows is None else x[self.rows]

    @property
    def y_samples(self) -> np.ndarray:
        return self.at_samples(self.y)

    def head(self, n_samples: int) -> Grid:
        """The grid up to and including the sample ``n_samples - 1`` (an estimation part)."""
        end = int(n_samples) if self.rows is None else int(self.rows[n_samples - 1]) + 1
        rows = None if self.rows is None else self.rows[:n_samples]
        ins = None if self.instruments is None else tuple(v[:end] for v in self.instruments)
        return Grid(self.dt, tuple(v[:end] for v in self.inputs), self.y[:end],
                    self.intersamples, rows, 0.0 if rows is None else self.max_shift,
                    self.delays, instruments=ins,
                    instruments_note=self.instruments_note)  # fmt: skip

    def with_delay(self, delay: float) -> Grid:
        """The same data with u's dead time (the other inputs' kept).

        Parameters
        ----------
        delay : float
            τ in s (every filter of u delays it by τ, exactly).

        Returns
        -------
        Grid
        """
        return self.with_delays((float(delay), *self.delays[1:]))

    def with_delays(self, delays) -> Grid:
        """The same data with every input's dead time.

        Parameters
        ----------
        delays : sequence of float
            τ_i in s, one per input in order (each input's filters delay it by τ_i, exactly).

        Returns
        -------
        Grid
        """
        d = tuple(float(v) for v in delays)
        if len(d) != self.n_inputs:
            raise ValueError(f"delays must have {self.n_inputs} entries, got {len(d)}")
        return Grid(self.dt, self.inputs, self.y, self.intersamples, self.rows, self.max_shift, d,
                    instruments=self.instruments,
                    instruments_note=self.instruments_note)  # fmt: skip


@dataclass(frozen=True)
class Filtered:
    """Prefiltered regression data, eq. (16) (svf) or (19) (gpmf), on a uniform grid.

    Attributes
    ----------
    spec, structure, dt, intersample (of u; y is linear)
    target : (N,) y for svf, ȳ = p^{nα}y/H for gpmf
    y_cols : (N, n) p^{kα}y/F (svf) or -p^{kα}y/H (gpmf), k = n-1 … 0
    input_cols : tuple of (N, m_i) arrays: every input's p^{kα}u_i/F or p^{kα}u_i/H,
        k = m_i-1 … 0, each filtered with its own inter-sample assumption and dead time
        (``u_cols`` the first input's)
    noise_hat : (N, n) hat responses of p^{kα}/F (or /H), k = n-1 … 0: the exact kernels with
        which a noise estimate v̂ (linear between samples) is filtered, Σ_{j≤k} v̂_j H(t_k - t_j)
        plus v̂_0 times ``noise_hat_first`` (the first sample's half hat)
    filter_den : coefficients of F or H
    ic_cols : (N, n) or None: p^{kα}/F·s^{α-1} (k = n-1 … 0), the regressors of an unknown
        initial pseudo-state x(0) (observable canonical form: D y = N u + Σ x0_i p^{(n-i)α}
        s^{α-1})
    rows : grid indices of the samples the regression uses (None: all)
    step_col : (N,) or None: s^{-1}/F, the response of 1/F to a unit step at t0 (with the
        ``ic_cols``, the regressors of a constant rest level y0, u0)
    step_u_cols : tuple of (N, m_i) arrays or None, one per input: that input's columns for a
        unit step at t0 delayed by its dead time τ_i > 0 (u0 estimated with a delay: the
        level's own columns, not y0's); None for an undelayed input, empty without levels
    delays : tuple of float: every input's dead time τ_i the u columns were made with (empty:
        made from Signals, all 0)
    """

    spec: FilterSpec
    structure: ModelStructure
    dt: float
    intersample: str
    target: np.ndarray
    y_cols: np.ndarray
    input_cols: tuple[np.ndarray, ...]
    noise_hat: np.ndarray
    noise_hat_first: np.ndarray
    filter_den: np.ndarray
    ic_cols: np.ndarray | None = None
    rows: np.ndarray | None = None
    step_col: np.ndarray | None = None
    step_u_cols: tuple[np.ndarray | None, ...] = ()
    delays: tuple[float, ...] = ()  # every input's dead time τ_i (s) the columns were made with

    def __post_init__(self) -> None:
        for name in ("target", "y_cols", "noise_hat", "noise_hat_first", "filter_den"):
            object.__setattr__(self, name, readonly(getattr(self, name)))
        if self.ic_cols is not None:
            object.__setattr__(self, "ic_cols", readonly(self.ic_cols))
        object.__setattr__(self, "input_cols", tuple(readonly(c) for c in self.input_cols))

    @property
    def u_cols(self) -> np.ndarray:
        """The first input's columns (one input's p^{kα}u/F)."""
        return self.input_cols[0]

    @property
    def regressors(self) -> np.ndarray:
        """Φ = [y_cols, every input's columns], shape (N, n + Σ m_i)."""
        return np.hstack([self.y_cols, *self.input_cols])

    def design(self, ic: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """(Φ, z) at the regression's samples, with the x(0) columns appended when ``ic``."""
        phi = self.regressors
        if ic:
            if self.ic_cols is None:
                raise ValueError("prefilter was run without ic=True")
            phi = np.hstack([phi, self.ic_cols])
        z = np.asarray(self.target)
        if self.rows is not None:
            phi, z = phi[self.rows], z[self.rows]
        return phi, z


@dataclass(frozen=True)
class Prefiltered:
    """The prefilter a run used and the filtered estimation data.

    Attributes
    ----------
    filtered : Filtered
        The regression columns.
    spec : FilterSpec
        The concrete filter.
    note : str or None
        How it was chosen (None when given).
    """

    filtered: Filtered
    spec: FilterSpec
    note: str | None


@dataclass(frozen=True)
class NoiseModel:
    """A discrete-time ARMA model of the output noise at the samples (see
    :mod:`fid.estimate._noise`): v(t_k) = C(q⁻¹)/D(q⁻¹) e(t_k), e white of variance ``sigma2``.

    Attributes
    ----------
    d : ndarray
        D = [1, d1 … d_p] (stable: its roots inside the unit circle).
    c : ndarray
        C = [1, c1 … c_q] (invertible).
    sigma2 : float
        σ_e², the variance of the innovations e.
    chosen : str
        How the orders were chosen: ``bic`` (the least BIC), ``given``, or ``white``.
    """

    d: np.ndarray
    c: np.ndarray
    sigma2: float
    chosen: str = "bic"

    def __post_init__(self) -> None:
        object.__setattr__(self, "d", readonly(self.d))
        object.__setattr__(self, "c", readonly(self.c))

    @property
    def order(self) -> tuple[int, int]:
        """(p, q): the orders of D and C."""
        return self.d.size - 1, self.c.size - 1

    @property
    def label(self) -> str:
        """``white``, ``AR(p)``, ``MA(q)`` or ``ARMA(p,q)``."""
        p, q = self.order
        if p == q == 0:
            return "white"
        return f"AR({p})" if q == 0 else f"MA({q})" if p == 0 else f"ARMA({p},{q})"


@dataclass(frozen=True)
class Estimate:
    """A parameter estimate with its uncertainty.

    θ is in the estimator's own parameterisation (ls, nc-ls and rls, method 1: [f - a_p; b_p;
    c_p], (26); method 2: [a_p; b_p; c_p], (27); srivc and oe: [a; b; x0; α] as estimated);
    ``a``, ``b`` (and ``c`` when noise columns were used) are the physical ones.

    Attributes
    ----------
    method : str
        The estimator (a name in :data:`fid.methods.METHODS`).
    structure : ModelStructure
        α, n, m of the fit.
    theta : ndarray, shape (p,)
        The estimate in the estimator's parameterisation.
    theta_names : tuple of str
        The name of each entry of ``theta``.
    cov : ndarray, shape (p, p)
        Covariance of ``theta`` (σ̂²(Φ̂ᵀΦ̂)⁻¹ for the regressions; Gauss–Newton for oe).
    sigma2 : float
        σ̂², the residual variance.
    residuals : ndarray, shape (N,)
        The equation (ls, nc-ls, rls, srivc) or output (oe) error at the samples used.
    cond : float
        Condition number of the equilibrated regression (or Jacobian) matrix.
    a, b : ndarray
        a1…an and b1…bm of G(s) = N(s^α)/D(s^α).
    c : ndarray or None
        The noise coefficients c1…cn (nc-ls, rls), else None.
    cov_ab : ndarray, shape (n + m, n + m)
        Covariance of [a; b].
    model : CommensurateTF
        The transfer function the estimate implies (see :meth:`tf`).
    n_iter : int
        Iterations the estimator took (1 for a one-shot regression).
    converged : bool
        Whether the iteration met its stopping rule.
    notes : tuple of str
        What the estimator noticed (stabilised iterates, stalled steps …).
    x0 : ndarray or None
        The estimated initial pseudo-state (observable canonical form), when estimated.
    delays : tuple of float
        Every input's dead time τ_i in s (G_i(s)e^{-τ_i s}): given, or estimated when
        ``"delay"`` (the first input's), ``"delay_u2"`` … are in ``theta_names``; given
        shorter (or empty), the rest are 0. ``delay`` is the first input's.
    y0, u0 : float or None
        The rest levels of y and u (y = y0 + G(p)[u - u0], the plant at rest at (u0, y0)
        before t0): estimated when ``"y0"``/``"u0"`` are in ``theta_names``, else the known
        level the run used (None from an estimator that was not told one: 0). ``u0`` is the
        first input's.
    input_levels : tuple of float
        Every input's rest level in order, ``u0`` first (estimated where ``u0`` / ``u0_u{i}``
        are in ``theta_names``, else the run's known level); empty when only ``u0`` is known
        to the estimate (the others 0). See :attr:`u0s`.
    numerators : tuple of ndarray
        Every input's numerator in order (``structure.ms`` entries each); ``b`` is the first
        input's (one input's numerator).
    covariance : str
        What ``cov`` assumes of the noise: ``white`` (σ̂² times the inverse information),
        ``coloured AR(p)`` (the sandwich over an AR model of residuals the whiteness test
        rejected; srivc and oe) or ``noise model ARMA(p,q)`` (the estimate's own noise model).
    noise : NoiseModel or None
        The discrete noise model the estimate fitted (``--noise``), or the AR model behind a
        ``coloured`` covariance; None with white noise.
    """

    method: str
    structure: ModelStructure
    theta: np.ndarray
    theta_names: tuple[str, ...]
    cov: np.ndarray
    sigma2: float
    residuals: np.ndarray
    cond: float
    a: np.ndarray
    numerators: tuple[np.ndarray, ...]
    c: np.ndarray | None
    cov_ab: np.ndarray
    model: CommensurateTF
    n_iter: int = 1
    converged: bool = True
    notes: tuple[str, ...] = ()
    x0: np.ndarray | None = None
    y0: float | None = None
    u0: float | None = None
    delays: tuple[float, ...] = ()  # every input's dead time (s); parameters when in theta
    input_levels: tuple[float, ...] = ()  # every input's rest level (empty: u0 and zeros)
    covariance: str = "white"
    noise: NoiseModel | None = None

    def __post_init__(self) -> None:
        for name in ("theta", "cov", "residuals", "a", "cov_ab"):
            object.__setattr__(self, name, readonly(getattr(self, name)))
        for name in ("c", "x0"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, readonly(getattr(self, name)))
        nums = (self.numerators,) if isinstance(self.numerators, np.ndarray) else self.numerators
        object.__setattr__(self, "numerators", tuple(readonly(b) for b in nums))
        k = len(self.numerators)
        if len(self.delays) > k:
            raise ValueError(f"delays has {len(self.delays)} entries for {k} input(s)")
        delays = tuple(float(d) for d in self.delays) + (0.0,) * (k - len(self.delays))
        object.__setattr__(self, "delays", delays)
        object.__setattr__(self, "input_levels", tuple(float(v) for v in self.input_levels))
        if self.input_levels and len(self.input_levels) != k:
            raise ValueError("input_levels must be empty or have one entry per input")
        sizes = tuple(b.size for b in self.numerators)
        if self.a.size != self.structure.n or sizes != self.structure.ms:
            raise ValueError(
                f"a and the numerators must have n={self.structure.n} and "
                f"{self.structure.ms} entries, got {self.a.size} and {sizes}"
            )

    @property
    def n_inputs(self) -> int:
        return len(self.numerators)

    @property
    def b(self) -> np.ndarray:
        """The first input's numerator (one input's b1…bm)."""
        return self.numerators[0]

    @property
    def delay(self) -> float:
        """The first input's dead time τ in s (one input's)."""
        return self.delays[0]

    @property
    def b_all(self) -> np.ndarray:
        """Every numerator concatenated in input order (θ's layout after a)."""
        return np.concatenate(self.numerators)

    @property
    def models(self) -> tuple[CommensurateTF, ...]:
        """N_i(s^α)/D(s^α) for every input, ``model`` first (the common denominator)."""
        G = self.model
        return (G, *(type(G)(b, G.den, G.alpha) for b in self.numerators[1:]))

    @property
    def std_numerators(self) -> tuple[np.ndarray, ...]:
        """Standard errors of every input's numerator (``std_b`` first)."""
        names = numerator_names(self.structure.ms)
        out, k = [self.std_b], self.structure.m
        for m in self.structure.ms[1:]:
            s = self._std_of(names[k : k + m])
            out.append(np.full(m, np.nan) if s is None else s)
            k += m
        return tuple(out)

    def _std_of(self, names) -> np.ndarray | None:
        idx = [self.theta_names.index(k) for k in names if k in self.theta_names]
        if len(idx) != len(names):
            return None
        return np.sqrt(np.maximum(np.diag(self.cov)[idx], 0))

    @property
    def std_x0(self) -> np.ndarray | None:
        """Standard errors of ``x0`` (None when x(0) was not estimated)."""
        if self.x0 is None:
            return None
        return self._std_of([f"x0_{i}" for i in range(1, self.structure.n + 1)])

    @property
    def std_y0(self) -> float | None:
        """Standard error of y0 when it was estimated, else None."""
        s = self._std_of(["y0"])
        return None if s is None else float(s[0])

    @property
    def std_u0(self) -> float | None:
        """Standard error of u0 when it was estimated, else None."""
        s = self._std_of(["u0"])
        return None if s is None else float(s[0])

    @property
    def u0s(self) -> tuple[float, ...]:
        """Every input's rest level, ``u0`` first (y = y0 + Σ G_i(p)[u_i − u0_i]):
        ``input_levels``, else ``u0`` (0 when None) and each other input's estimate (0 where
        it was not estimated)."""
        if self.input_levels:
            return self.input_levels
        out = [0.0 if self.u0 is None else float(self.u0)]
        for i in range(1, self.n_inputs):
            name = level_name(i)
            est = name in self.theta_names
            out.append(float(self.theta[self.theta_names.index(name)]) if est else 0.0)
        return tuple(out)

    @property
    def estimated_u0s(self) -> tuple[float | None, ...]:
        """Every input's rest level where θ has it (``u0``, ``u0_u2`` …), else None."""
        levels = self.u0s
        return tuple(
            levels[i] if level_name(i) in self.theta_names else None for i in range(self.n_inputs)
        )

    @property
    def std_u0s(self) -> tuple[float | None, ...]:
        """Every input's rest-level standard error (None where it was not estimated)."""
        out = []
        for i in range(self.n_inputs):
            s = self._std_of([level_name(i)])
            out.append(None if s is None else float(s[0]))
        return tuple(out)

    @property
    def alpha_estimated(self) -> bool:
        """Whether α was estimated jointly with θ (its entry is in ``theta``)."""
        return "alpha" in self.theta_names

    @property
    def std_alpha(self) -> float | None:
        """Standard error of α when it was estimated, else None."""
        s = self._std_of(["alpha"])
        return None if s is None else float(s[0])

    @property
    def std_delay(self) -> float | None:
        """Standard error of the dead time when it was estimated, else None."""
        s = self._std_of(["delay"])
        return None if s is None else float(s[0])

    @property
    def std_delays(self) -> tuple[float | None, ...]:
        """Every input's dead-time standard error (θ names ``delay``, ``delay_u2`` …), None
        where it was not estimated."""
        names = ["delay"] + [f"delay_u{i}" for i in range(2, self.n_inputs + 1)]
        return tuple(None if (s := self._std_of([k])) is None else float(s[0]) for k in names)

    def correlation(self, p: str, q: str) -> float | None:
        """Correlation of two parameters (by θ name) from ``cov``."""
        if p not in self.theta_names or q not in self.theta_names:
            return None
        i, j = self.theta_names.index(p), self.theta_names.index(q)
        d = math.sqrt(max(self.cov[i, i], 0) * max(self.cov[j, j], 0))
        return float(self.cov[i, j] / d) if d > 0 else None

    @property
    def std_a(self) -> np.ndarray:
        """Standard errors of a1…an."""
        return np.sqrt(np.maximum(np.diag(self.cov_ab)[: self.structure.n], 0))

    @property
    def std_b(self) -> np.ndarray:
        """Standard errors of b1…bm."""
        return np.sqrt(np.maximum(np.diag(self.cov_ab)[self.structure.n :], 0))

    @property
    def std_c(self) -> np.ndarray | None:
        """Standard errors of c1…cn (None without noise columns)."""
        if self.c is None:
            return None
        k = self.structure.n + self.structure.m
        return np.sqrt(np.maximum(np.diag(self.cov)[k : k + self.structure.n], 0))

    def tf(self) -> CommensurateTF:
        """The transfer function N(s^α)/D(s^α) this estimate implies."""
        return self.model


@dataclass(frozen=True)
class RecursiveEstimate:
    """An RLS run (25): its final estimate and the whole trajectory.

    Attributes
    ----------
    final : Estimate
        θ̂ at the last sample, with σ̂²·P as its covariance.
    trajectory : ndarray, shape (N, p), or None
        θ̂(t_k) in the regression's parameterisation (None in a run record: see
        :meth:`for_report`).
    trajectory_ab : ndarray, shape (N, n + m)
        [a(t_k); b(t_k)], the physical parameters along the run.
    trajectory_c : ndarray, shape (N, n) or None
        c(t_k) when the noise columns were used.
    p_diag : ndarray, shape (N, p), or None
        diag P(t_k) (None in a run record).
    v_hat : ndarray, shape (N,)
        The noise estimate v̂(t_k) of (25).
    noise_cols : ndarray, shape (N, n) or None
        The v̂ columns p^{kα}v̂/F the recursion used (filtered online), None without noise.
    forgetting : float
        The forgetting factor λ.
    """

    final: Estimate
    trajectory: np.ndarray | None
    trajectory_ab: np.ndarray
    trajectory_c: np.ndarray | None
    p_diag: np.ndarray | None
    v_hat: np.ndarray
    noise_cols: np.ndarray | None
    forgetting: float

    def __post_init__(self) -> None:
        for name in ("trajectory_ab", "v_hat"):
            object.__setattr__(self, name, readonly(getattr(self, name)))
        for name in ("trajectory", "trajectory_c", "p_diag", "noise_cols"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, readonly(getattr(self, name)))
        if self.trajectory_ab.shape[0] != self.v_hat.size:
            raise ValueError("the trajectory and v̂ must have one row per sample")

    def for_report(self) -> RecursiveEstimate:
        """This run without what no report reads: θ̂(t_k) in the regression's terms, diag P
        and the v̂ columns (~110 B per sample for n = m = 2) become None; [a; b](t_k), c(t_k),
        v̂ and the final estimate stay. What :func:`fid.fit_run` keeps in its record.

        Returns
        -------
        RecursiveEstimate
        """
        c = self.trajectory_c
        if c is not None and c.base is not None:  # a view of θ̂(t_k): its own array instead
            c = handover(np.array(c))
        return RecursiveEstimate(
            self.final, None, self.trajectory_ab, c, None, self.v_hat, None, self.forgetting
        )


@dataclass(frozen=True)
class ObserverResult:
    """The adaptive observer (8)+(10).

    Attributes
    ----------
    x_hat : ndarray, shape (N, n)
        The reconstructed pseudo-state x̂(t_k).
    y_hat : ndarray, shape (N,)
        ŷ = C x̂.
    innovation : ndarray, shape (N,)
        y - ŷ.
    ao : ndarray, shape (n,)
        The observer polynomial a_o.
    gains : ndarray, shape (N, n)
        L(t_k) = a_o - â_p(t_k).
    adaptive : bool
        True when the parameters follow the rls trajectory, False for a fixed estimate.
    """

    x_hat: np.ndarray
    y_hat: np.ndarray
    innovation: np.ndarray
    ao: np.ndarray
    gains: np.ndarray
    adaptive: bool

    def __post_init__(self) -> None:
        for name in ("x_hat", "y_hat", "innovation", "ao", "gains"):
            object.__setattr__(self, name, readonly(getattr(self, name)))

    def at_rows(self, rows: np.ndarray | None) -> ObserverResult:
        """The result at the given grid rows (the samples of a non-uniform log)."""
        if rows is None:
            return self
        return ObserverResult(
            self.x_hat[rows],
            self.y_hat[rows],
            self.innovation[rows],
            self.ao,
            self.gains[rows],
            self.adaptive,
        )


@dataclass(frozen=True)
class MethodResult:
    """One estimator's outcome within a run: the estimate and how its model reproduces y.

    Attributes
    ----------
    estimate : Estimate
        The estimate (for rls, the final one).
    y_hat : ndarray or None
        The model simulated from u alone (plus its estimated free response) at the samples;
        None when the model is unstable.
    fit_percent : float or None
        100·(1 - ‖y - ŷ‖/‖y - ȳ‖) on the estimation data.
    residual_rms : float or None
        RMS of y - ŷ on the estimation data.
    stability_margin : float
        Matignon margin min|arg λ| - απ/2 of the denominator (> 0: stable).
    validation_fit_percent : float or None
        The fit on the held-out part or the validation record.
    residual_test : ResidualTest or None
        Whiteness and independence of the residuals (validation data when there are some).
    recursive : RecursiveEstimate or None
        The whole trajectory, for a recursive estimator.
    contributions : tuple of ndarray
        With several inputs, each input's share N_i/D u_i of ŷ at the samples; empty for one.
    """

    estimate: Estimate
    y_hat: np.ndarray | None
    fit_percent: float | None
    residual_rms: float | None
    stability_margin: float
    validation_fit_percent: float | None = None
    residual_test: ResidualTest | None = None
    recursive: RecursiveEstimate | None = None
    contributions: tuple[np.ndarray, ...] = ()


@dataclass(frozen=True)
class Validation:
    """How a run was validated.

    Attributes
    ----------
    kind : str
        ``fraction`` (the end of the log held out) or ``data`` (another record).
    n_estimation, n_validation : int
        Samples used for estimation and for validation.
    fraction : float or None
        The held-out fraction (``fraction``).
    t_start : float or None
        Where the held-out part starts, s (``fraction``).
    path, sha256 : str or None
        The validation record (``data``).
    note : str or None
        What the validation assumes.
    """

    kind: str
    n_estimation: int
    n_validation: int
    fraction: float | None = None
    t_start: float | None = None
    path: str | None = None
    sha256: str | None = None
    note: str | None = None

    def to_dict(self) -> dict:
        """The JSON form (fit.json ``validation``): only the fields of its kind."""
        d: dict = {"kind": self.kind}
        if self.kind == "fraction":
            d.update(fraction=self.fraction, n_estimation=self.n_estimation)
            d.update(n_validation=self.n_validation, t_start=self.t_start)
        else:
            d.update(path=self.path, sha256=self.sha256, n_estimation=self.n_estimation)
            d.update(n_validation=self.n_validation, note=self.note)
        return d  # the keys in fit.json's order (fid.record.ValidationRecord)


@dataclass(frozen=True)
class Score:
    """A stable model's fit to the run's data, each simulation made once.

    Attributes
    ----------
    fit_percent : float
        On the estimation part.
    validation_fit_percent : float or None
        On the held-out part or the validation record (None when not validated).
    sigma2 : float
        Mean square output error on the estimation part.
    y_hat : ndarray, shape (N,)
        The model's output at the log's samples, the whole record.
    y_hat_validation : ndarray or None
        Its output on the validation record.
    contributions : tuple of ndarray, shape (N,)
        With several inputs, each input's share N_i/D u_i of ŷ at the samples (from rest; ŷ
        is their sum plus the free response); empty for one input.
    """

    fit_percent: float
    validation_fit_percent: float | None
    sigma2: float
    y_hat: np.ndarray
    y_hat_validation: np.ndarray | None
    contributions: tuple[np.ndarray, ...] = ()
