"""Pipeline specifications: ``pipelines/*.toml`` and command-line flags -> a validated PipelineSpec.

A pipeline file is flat TOML whose keys are the ``fid fit`` options (``alpha``, ``n``, ``m``,
``prefilter``, ``methods``, …), each declared once in :mod:`fid.settings` (its default, range,
help and option). Flags override the file; unknown keys are errors. Each value's own type and
range is checked by its setting's rule; what is checked here is what a setting's own rule
cannot see: α, n, m and the rest levels' grammar, methods, one value per input, and what ties
settings together.
"""

from __future__ import annotations

import math
import re
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

from .errors import SpecError
from .methods import METHOD_NAMES as METHODS
from .methods import METHODS as METHOD_ROWS
from .settings import DEFAULTS as _D
from .settings import KEYS as _KEYS
from .settings import SETTINGS, check

__all__ = ["PipelineSpec", "load_pipeline", "build_spec", "METHODS"]


@dataclass(frozen=True)
class PipelineSpec:
    """Everything ``fid fit`` needs besides the data; each field is a ``fid fit`` option and a
    pipeline-file key (docs/cli.md, "Pipeline files").

    Attributes
    ----------
    alpha : float or "auto"
        The commensurate order, or estimated.
    n, m : int or "auto"
        Denominator and numerator coefficients (m ≤ n + 1; m = n + 1 is a direct term), or
        searched up to ``max_order`` (m up to n + 1); with
        several inputs ``m`` may list one value per input (a tuple; one value applies to all).
    prefilter : str
        ``auto``, ``svf:F1,..,Fn``, ``svf:omega=W`` or ``gpmf:omega=W,kappa=K``.
    methods : tuple of str
        The estimators to run (names of :data:`fid.methods.METHODS`).
    intersample : str
        How u moves between samples: ``zoh`` or ``foh`` (y is always linear); with several
        inputs one value for all or one per input, comma-separated (``foh,zoh``).
    ao : tuple of float or None
        The observer polynomial a_o (None: every root at -max|λ̂|).
    theta0, p0, v0, forgetting : float
        RLS θ̂(t1) (one value or p values), P(t1) = p0·I, v̂(t1), forgetting factor λ.
    nc_tol, nc_max_iter : float, int
        nc-ls stopping rule.
    t_col, u_col, y_col : str
        Table columns; ``u_col`` may name several inputs, comma-separated (``a,b``).
    dt : float or None
        A table without a time column: its samples are ``dt`` seconds apart (``--dt``).
    drop_nonfinite : bool
        Skip non-finite rows instead of refusing them.
    u, y : str or None
        MCAP signals ``TOPIC[:FIELD]``; ``u`` a tuple of them for several inputs.
    time, align, resample, recover
        MCAP time source, alignment of u to y, resampling step, recovery of damaged files.
    ic : str
        x(0) with the methods that can: ``auto`` (estimated and kept when BIC says so, see
        docs/step-tests.md), ``on`` or ``off`` (a TOML bool means on/off).
    u0, y0 : float or str
        The rest levels of u and y (the plant at rest at (u0, y0) before t0): ``auto``
        (decided from the log: its steady start, zero, or estimated; the default), a value,
        ``first`` (the log's first samples) or ``estimate`` (a parameter of ls, srivc, oe);
        ``u0`` may list one level per input.
    validate : float or None
        Fraction held out at the end of the log.
    validate_data : str or None
        Another log to validate on.
    max_order : int
        Largest n of the order search.
    srivc_tol, srivc_max_iter : float, int
        srivc stopping rule.
    noise : str
        srivc's and oe's noise model: ``white`` (the default; coloured residuals get the
        coloured-noise standard errors), ``auto`` or ``arma:P,Q`` (RIVC and Box–Jenkins,
        docs/noise.md), normalised to ``white``, ``auto`` or ``arma:P,Q``.
    r : str or None
        A closed-loop log's reference: a table column, or an MCAP ``TOPIC[:FIELD]``; srivc's
        instruments are built from the share of u it explains.
    delay : float, tuple of float or "auto"
        The dead time τ of u in s (G(s)e^{-τs}), one per input (a single value applies to
        every input), or estimated (docs/delay.md).
    max_delay : float or None
        The largest τ ``delay = "auto"`` tries [default: a quarter of the record].
    logs : tuple of str or None
        A pipeline file's logs, fitted when the command line names none (relative to the
        file; several: one model fitted jointly, docs/joint.md).
    window : tuple of (float, float) or None
        ``--window START:END`` (repeatable): the windows of each log fitted, jointly when
        several.
    split_gaps : bool
        Split each log at its gaps in time and fit the pieces jointly.
    past : float or str
        ``none``, ``auto`` or seconds: the held past input of a log that does not start at rest
        (a joint fit's alternative to x(0)).
    scheduler : str or None
        ``fid batch``: the Dask scheduler ``tcp://HOST:PORT`` (not part of a fit).
    description : str
        Free text of the pipeline file.
    source : str or None
        The pipeline file the settings came from.
    """

    alpha: float | str  # or "auto"
    n: int | str  # or "auto"
    m: int | str | tuple[int, ...]  # or "auto", or one per input
    prefilter: str = _D["prefilter"]
    methods: tuple[str, ...] = _D["methods"]
    intersample: str = _D["intersample"]
    ao: tuple[float, ...] | None = _D["ao"]
    theta0: float | tuple[float, ...] = _D["theta0"]
    p0: float = _D["p0"]
    v0: float = _D["v0"]
    forgetting: float = _D["forgetting"]
    nc_tol: float = _D["nc_tol"]
    nc_max_iter: int = _D["nc_max_iter"]
    t_col: str = _D["t_col"]
    u_col: str = _D["u_col"]
    y_col: str = _D["y_col"]
    dt: float | None = _D["dt"]  # a table without a time column: samples dt s apart
    drop_nonfinite: bool = _D["drop_nonfinite"]
    # MCAP logs: the signals as TOPIC[:FIELD], the time stamps, how u meets y's stamps
    u: str | None = _D["u"]
    y: str | None = _D["y"]
    time: str = _D["time"]
    align: str = _D["align"]
    resample: float | None = _D["resample"]
    recover: bool = _D["recover"]
    # beyond the paper: x(0), validation, structure search
    ic: str = _D["ic"]
    u0: float | str | tuple[float | str, ...] = _D["u0"]  # or one per input
    y0: float | str = _D["y0"]
    validate: float | None = _D["validate"]
    validate_data: str | None = _D["validate_data"]
    max_order: int = _D["max_order"]
    srivc_tol: float = _D["srivc_tol"]
    srivc_max_iter: int = _D["srivc_max_iter"]
    noise: str = _D["noise"]
    r: str | None = _D["r"]
    delay: float | str | tuple[float, ...] = _D["delay"]  # or "auto", or one per input
    max_delay: float | None = _D["max_delay"]
    # several logs, windows of one, a start that is not at rest (fid.pipeline.joint)
    logs: tuple[str, ...] | None = _D["logs"]
    window: tuple[tuple[float, float], ...] | None = _D["window"]
    split_gaps: bool = _D["split_gaps"]
    past: float | str = _D["past"]
    scheduler: str | None = _D["scheduler"]
    description: str = _D["description"]
    source: str | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        from .inputs import normalise_spec_inputs
        from .types import ModelStructure

        normalise_spec_inputs(self)
        _check_types(self)
        for s in SETTINGS:  # each setting's own type and range (fid.settings), one message each
            if s.rule.test is not None:
                object.__setattr__(self, s.key, check(s.key, getattr(self, s.key)))
        _check_offsets(self)
        for name in ("alpha", "n", "m"):
            v = getattr(self, name)
            if isinstance(v, tuple):  # m per input, checked by _several_inputs
                continue
            if isinstance(v, str) and v != "auto":
                try:
                    object.__setattr__(self, name, (float if name == "alpha" else int)(v))
                except ValueError:
                    raise SpecError(f"{name} must be a number or 'auto', got {v!r}") from None
        # each of α, n, m is now a number or "auto" (the only string left); m may be one per input
        alpha, n, m = self.alpha, self.n, self.m_first
        # a given m beyond the orders the search may try says so (before the structure check,
        # which would word it as m > n with n = max-order standing in for "auto")
        if isinstance(n, str) and not isinstance(m, str) and m > self.max_order + 1:
            raise SpecError(
                f"m={self.m} exceeds --max-order {self.max_order} + 1 (the largest n tried, "
                "with a direct term)"
            )
        # validates α, n, m where they are given ("auto" stands in as 0.5 / max-order)
        first = (1 if isinstance(n, str) else n) if isinstance(m, str) else self.m_first
        ModelStructure(
            0.5 if isinstance(alpha, str) else alpha,
            self.max_order if isinstance(n, str) else n,
            (first, *(self.m[1:] if isinstance(self.m, tuple) else ())),
        )
        if self.validate is not None and self.validate_data is not None:
            raise SpecError("give --validate FRACTION or --validate-data FILE, not both")
        bad = [m for m in self.methods if m not in METHODS]
        if bad or not self.methods:
            raise SpecError(
                f"method must be among {', '.join(METHODS)}, got {_few(self.methods) or 'none'}"
            )
        if len(set(self.methods)) != len(self.methods):
            raise SpecError(f"methods are listed twice: {_few(self.methods)}")
        bad_is = [v for v in self.intersample.split(",") if v not in ("zoh", "foh")]
        if bad_is or not self.intersample:
            raise SpecError(
                f"intersample must be zoh or foh, got {self.intersample!r} (one value, or one "
                "per input: foh,zoh)"
            )
        if self.ao is not None and not all(math.isfinite(a) for a in self.ao):
            raise SpecError(f"ao must be finite numbers, got {', '.join(map(repr, self.ao))}")
        if self.ao is not None and self.n != "auto" and len(self.ao) != self.n:
            raise SpecError(f"ao must have n={self.n} coefficients, got {len(self.ao)}")
        _check_unused(self)
        _check_delay(self)
        _check_noise(self)

    @property
    def m_first(self) -> int | str:
        """m of the first input (``m`` itself unless it lists one per input)."""
        return self.m[0] if isinstance(self.m, tuple) else self.m

    def m_per_input(self, k: int) -> tuple[int, ...]:
        """m of each of ``k`` inputs (one given m applies to all); m must not be "auto".

        Parameters
        ----------
        k : int
            The number of inputs.

        Returns
        -------
        tuple of int

        Raises
        ------
        SpecError
            ``m`` lists a number of values other than 1 or ``k``.
        """
        ms = self.m if isinstance(self.m, tuple) else (self.m,)
        if len(ms) == 1:
            return tuple(int(ms[0]) for _ in range(k))
        if len(ms) != k:
            raise SpecError(
                f"m must be one value or one per input ({k} inputs), got {len(ms)}: "
                f"{','.join(map(str, ms))}"
            )
        return tuple(int(v) for v in ms)

    def to_dict(self) -> dict:
        d = asdict(self)
        d["methods"] = list(self.methods)
        if self.ao is not None:
            d["ao"] = list(self.ao)
        if isinstance(self.theta0, tuple):
            d["theta0"] = list(self.theta0)
        return d


#: every pipeline-file key (fid.settings: one declaration each; PipelineSpec's fields)
KEYS = _KEYS

#: the most θ̂(t1) values: p = n + m (+ n with --ic) is at most 18 with max-order 6
MAX_THETA0 = 18
# settings that only one estimator reads (the method table's ``settings``): given while it
# does not run, they are refused
_USED_BY = {name: row.name for row in METHOD_ROWS for name in row.settings}


def _few(items, k: int = 8) -> str:
    """At most ``k`` items of a list for a message (a list from a file may be huge)."""
    from .errors import printable

    shown = ", ".join(printable(str(v)[:40]) for v in list(items)[:k])
    return shown + (f" … ({len(items)} in all)" if len(items) > k else "")


def _check_types(spec: PipelineSpec) -> None:
    """Strict types: a TOML bool is not a number, a number is not a string."""
    from .errors import describe_value

    def is_num(v) -> bool:
        return isinstance(v, (int, float)) and not isinstance(v, bool)

    for name in ("alpha", "n", "m"):
        v = getattr(spec, name)
        if name == "m" and isinstance(v, tuple):
            continue
        if not (isinstance(v, str) or is_num(v)):
            raise SpecError(f"{name} must be a number or 'auto', got {describe_value(v)}")
    for name in ("n", "m"):
        v = getattr(spec, name)
        if isinstance(v, float):
            if not (math.isfinite(v) and v == int(v)):
                raise SpecError(f"{name} must be an integer, got {describe_value(v)}")
            object.__setattr__(spec, name, int(v))
    if spec.u is not None and not isinstance(spec.u, str | tuple):  # a tuple: several inputs
        raise SpecError(f"u must be TOPIC[:FIELD] or a list of them, got {describe_value(spec.u)}")
    if not all(isinstance(m, str) for m in spec.methods):
        raise SpecError(f"methods must be names, got {describe_value(list(spec.methods))}")
    if len(spec.methods) > 2 * len(METHODS):
        raise SpecError(
            f"methods lists {len(spec.methods)} names; there are {len(METHODS)} methods: "
            f"{', '.join(METHODS)}"
        )
    th = spec.theta0 if isinstance(spec.theta0, tuple) else (spec.theta0,)
    if len(th) > MAX_THETA0:
        raise SpecError(f"theta0 must be one value or p ≤ {MAX_THETA0} values, got {len(th)}")
    if not all(is_num(v) and math.isfinite(v) for v in th):
        bad = next(v for v in th if not (is_num(v) and math.isfinite(v)))
        raise SpecError(f"theta0 must be finite numbers, got {describe_value(bad)}")


def _check_delay(spec: PipelineSpec) -> None:
    """delay: a number of seconds ≥ 0 (one per input) or "auto"; max_delay, only with "auto"."""
    from .inputs import per_input_delays, split_list

    v = spec.delay
    if v != "auto":  # parsed and checked where every dead time is: fid.inputs.per_input_delays
        many = isinstance(v, str | list | tuple)
        d = per_input_delays(v, max(1, len(split_list(v))) if many else 1)
        object.__setattr__(spec, "delay", d[0] if len(d) == 1 else d)
    if spec.max_delay is not None:  # a positive number (fid.settings)
        if spec.delay != "auto":
            raise SpecError("max-delay is the range of --delay auto: give --delay auto with it")


IC_MODES = ("auto", "on", "off")
OFFSET_MODES = ("auto", "first", "estimate")


def _level(name: str, v):
    """One rest level: a finite float, or one of OFFSET_MODES."""
    from .errors import describe_value

    if isinstance(v, str) and v not in OFFSET_MODES:
        try:
            v = float(v)
        except ValueError:
            raise SpecError(
                f"{name} must be a number, auto, first or estimate, got {v!r}"
            ) from None
    if isinstance(v, bool) or not isinstance(v, (int, float, str)):
        raise SpecError(
            f"{name} must be a number, auto, first or estimate, got {describe_value(v)}"
        )
    if not isinstance(v, str):
        if not math.isfinite(v):
            raise SpecError(f"{name} must be a finite number, got {v}")
        v = float(v)
    return v


def _check_offsets(spec: PipelineSpec) -> None:
    """``ic`` is auto|on|off (a bool is on/off); ``y0`` a number, auto, first or estimate;
    ``u0`` one such level or one per input (a list, or ``a,b``)."""
    from .errors import describe_value

    ic = spec.ic
    if isinstance(ic, bool):
        object.__setattr__(spec, "ic", "on" if ic else "off")
    elif ic not in IC_MODES:
        raise SpecError(f"ic must be one of {', '.join(IC_MODES)}, got {describe_value(ic)}")
    object.__setattr__(spec, "y0", _level("y0", spec.y0))
    u0 = spec.u0
    if isinstance(u0, str) and "," in u0:
        u0 = tuple(x.strip() for x in u0.split(","))
    if isinstance(u0, list | tuple):
        if not u0:
            raise SpecError("u0 must list one level per input, got an empty list")
        levels = tuple(_level("u0", v) for v in u0)
        object.__setattr__(spec, "u0", levels[0] if len(levels) == 1 else levels)
    else:
        object.__setattr__(spec, "u0", _level("u0", u0))


def _check_unused(spec: PipelineSpec) -> None:
    """A setting of an estimator that does not run is an error, not silently dropped."""
    defaults = {f.name: f.default for f in fields(PipelineSpec)}
    for name, method in _USED_BY.items():
        if method not in spec.methods and getattr(spec, name) != defaults[name]:
            raise SpecError(
                f"{name} is a setting of {method}, which is not among the methods run "
                f"({', '.join(spec.methods)}): drop it or add {method}"
            )


def _check_noise(spec: PipelineSpec) -> None:
    """``noise`` and ``r`` need a method that reads them (srivc or oe)."""
    from .methods import METHOD_NAMES, names_where

    able = names_where(METHOD_NAMES, "noise_model")
    for key, given in (("noise", spec.noise != "white"), ("r", spec.r is not None)):
        if given and not names_where(spec.methods, "noise_model"):
            raise SpecError(
                f"{key} is a setting of {' and '.join(able)}, none of which is among the "
                f"methods run ({', '.join(spec.methods)}): drop it or add {' or '.join(able)}"
            )


def load_pipeline(path) -> dict:
    """Read a pipeline TOML file into a dict of known keys (unknown keys are an error).

    Parameters
    ----------
    path : str or Path
        The TOML file.

    Returns
    -------
    dict
        Its keys and values, unvalidated (:func:`build_spec` validates them).

    Raises
    ------
    SpecError
        A missing or invalid file, or an unknown key.
    """
    import tomllib

    from .limits import MAX_PIPELINE_BYTES

    path = Path(path)
    if not path.is_file():
        raise SpecError(f"pipeline file {str(path)!r} does not exist")
    try:
        size = path.stat().st_size
        if size > MAX_PIPELINE_BYTES:
            raise SpecError(
                f"pipeline file {path.name} holds {size} bytes; at most "
                f"{MAX_PIPELINE_BYTES >> 20} MiB (a pipeline is a few hundred bytes of settings)"
            )
        text = path.read_text(encoding="utf-8")
        _check_key_depth(text, path.name)
        data = tomllib.loads(text)
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise SpecError(f"pipeline file {path.name} is not valid TOML: {exc}") from None
    except RecursionError:
        raise SpecError(f"pipeline file {path.name} is nested too deeply") from None
    except OSError as exc:
        raise SpecError(f"cannot read pipeline file {str(path)!r}: {exc.strerror or exc}") from None
    unknown = sorted(set(data) - set(KEYS))
    if unknown:
        raise SpecError(f"unknown key {unknown[0]!r} in {path.name}; allowed: {', '.join(KEYS)}")
    return data


_STRING = re.compile(r'"""[\s\S]*?"""|\'\'\'[\s\S]*?\'\'\'|"(?:[^"\\\n]|\\.)*"|\'[^\'\n]*\'')
_KEY = re.compile(
    r"[A-Za-z0-9_-]+(?:[ \t]*\.[ \t]*[A-Za-z0-9_-]+)*[ \t]*=|^[ \t]*\[+[^\]\n]*\]", re.M
)


def _check_key_depth(text: str, name: str) -> None:
    """SpecError when a dotted key (``a.b.c = 1``, also in an inline table) or a table header
    is nested deeper than MAX_KEY_DEPTH — checked before parsing, as Python's TOML parser
    takes quadratic time in the depth. Strings are blanked first (their dots are text); a
    quoted key segment then counts as empty, which only lowers the count."""
    from .limits import MAX_KEY_DEPTH

    bare = _STRING.sub('""', text)
    for m in _KEY.finditer(bare):
        depth = m.group().count(".") + 1
        if depth > MAX_KEY_DEPTH:
            lineno = bare.count("\n", 0, m.start()) + 1
            raise SpecError(
                f"pipeline file {name}: the key on line {lineno} is nested {depth} levels deep; "
                f"at most {MAX_KEY_DEPTH} (fid's settings are flat keys: alpha = 0.6)"
            )


def _as_tuple(value, name, conv=float):
    if value is None:
        return None
    if isinstance(value, str):
        items = [v.strip() for v in value.split(",") if v.strip()]
    elif isinstance(value, (list, tuple)):
        items = list(value)
    else:
        items = [value]
    try:
        if any(isinstance(v, bool) for v in items):  # a TOML bool is not a number
            raise TypeError
        return tuple(conv(v) for v in items)
    except (TypeError, ValueError, OverflowError):
        import json

        shown = json.dumps(value, default=str)[:60] if not isinstance(value, str) else repr(value)
        raise SpecError(f"{name} must be a list of numbers, got {shown}") from None


def build_spec(pipeline: str | Path | None = None, **flags) -> PipelineSpec:
    """Merge a pipeline file (if any) with flags (flags win; None means "not given").

    When ``--method`` overrides the file's methods, the file's settings of an estimator that no
    longer runs (rls, nc-ls) are dropped, as a preset's; given as flags they are refused.

    Parameters
    ----------
    pipeline : str or Path, optional
        A pipeline TOML file (``pipelines/NAME.toml``).
    **flags
        Any :class:`PipelineSpec` field; ``methods``, ``ao`` and ``theta0`` may be
        comma-separated strings.

    Returns
    -------
    PipelineSpec

    Raises
    ------
    SpecError
        A missing α/n/m, an unknown key, or a setting out of range.

    Examples
    --------
    >>> import fid
    >>> fid.build_spec(alpha=0.6, n=2, m=2, methods="ls,srivc").methods
    ('ls', 'srivc')
    """
    values: dict = {}
    given = {k: v for k, v in flags.items() if v is not None}
    if pipeline is not None:
        values.update(load_pipeline(pipeline))
    values.update(given)
    if values.get("n") == "auto" and "m" not in values:  # the order search: m with n
        values["m"] = "auto"
    for req in ("alpha", "n", "m"):
        if req not in values:
            raise SpecError(f"--{req} is required (on the command line or in a pipeline file)")
    if "methods" in values:
        values["methods"] = _as_tuple(values["methods"], "methods", str)
        if "methods" in given:
            for name, method in _USED_BY.items():
                if method not in values["methods"] and name not in given:
                    values.pop(name, None)
    if "ao" in values:
        values["ao"] = _as_tuple(values["ao"], "ao")
    if "theta0" in values and not isinstance(values["theta0"], (int, float)):
        th = _as_tuple(values["theta0"], "theta0")
        values["theta0"] = th[0] if len(th) == 1 else th
    try:
        return PipelineSpec(**values, source=None if pipeline is None else str(pipeline))
    except (TypeError, ValueError, OverflowError) as exc:  # wrong value types from TOML
        if isinstance(exc, SpecError):
            raise
        raise SpecError(f"invalid pipeline settings: {' '.join(str(exc).split())}") from None
