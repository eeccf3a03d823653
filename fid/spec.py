"""Pipeline specifications: ``pipelines/*.toml`` and command-line flags -> a validated PipelineSpec.

A pipeline file is flat TOML whose keys are the ``fid fit`` options (``alpha``, ``n``, ``m``,
``prefilter``, ``methods``, …). Flags override the file; unknown keys are errors.
"""

from __future__ import annotations

import math
import re
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

from .errors import SpecError
from .methods import METHOD_NAMES as METHODS
from .methods import METHODS as METHOD_ROWS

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
    delay : float, tuple of float or "auto"
        The dead time τ of u in s (G(s)e^{-τs}), one per input (a single value applies to
        every input), or estimated (docs/delay.md).
    max_delay : float or None
        The largest τ ``delay = "auto"`` tries [default: a quarter of the record].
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
    prefilter: str = "auto"
    methods: tuple[str, ...] = METHODS
    intersample: str = "zoh"
    ao: tuple[float, ...] | None = None
    theta0: float | tuple[float, ...] = 0.1
    p0: float = 1e4
    v0: float = 0.0
    forgetting: float = 1.0
    nc_tol: float = 1e-8
    nc_max_iter: int = 20
    t_col: str = "t"
    u_col: str = "u"
    y_col: str = "y"
    dt: float | None = None  # a table without a time column: samples dt s apart
    drop_nonfinite: bool = False
    # MCAP logs: the signals as TOPIC[:FIELD], the time stamps, how u meets y's stamps
    u: str | None = None
    y: str | None = None
    time: str = "log"
    align: str = "zoh"
    resample: float | None = None
    recover: bool = False
    # beyond the paper: x(0), validation, structure search
    ic: str = "auto"
    u0: float | str | tuple[float | str, ...] = "auto"  # or one per input
    y0: float | str = "auto"
    validate: float | None = None
    validate_data: str | None = None
    max_order: int = 3
    srivc_tol: float = 1e-9
    srivc_max_iter: int = 30
    delay: float | str | tuple[float, ...] = 0.0  # or "auto", or one per input
    max_delay: float | None = None
    scheduler: str | None = None
    description: str = ""
    source: str | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        from .inputs import normalise_spec_inputs
        from .types import ModelStructure

        normalise_spec_inputs(self)
        _check_types(self)
        _check_offsets(self)
        if int(self.max_order) != self.max_order or not 1 <= self.max_order <= 6:
            raise SpecError(f"max-order must be an integer from 1 to 6, got {self.max_order}")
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
        if self.validate is not None and not (0 < self.validate < 1):
            raise SpecError(
                f"validate must be the fraction of the record held out, in (0, 1), got "
                f"{self.validate}"
            )
        if self.validate is not None and self.validate_data is not None:
            raise SpecError("give --validate FRACTION or --validate-data FILE, not both")
        if not (isinstance(self.srivc_tol, (int, float)) and 0 < self.srivc_tol < 1):
            raise SpecError(f"srivc_tol must be in (0, 1), got {self.srivc_tol!r}")
        if int(self.srivc_max_iter) != self.srivc_max_iter or self.srivc_max_iter < 1:
            raise SpecError(f"srivc_max_iter must be a positive integer, got {self.srivc_max_iter}")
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
        for name in ("p0", "nc_tol"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise SpecError(f"{name} must be a positive number, got {v!r}")
        if self.time not in ("log", "publish", "header"):
            raise SpecError(f"time source must be one of log, publish, header, got {self.time!r}")
        if self.align not in ("zoh", "linear"):
            raise SpecError(f"alignment must be one of zoh, linear, got {self.align!r}")
        if int(self.nc_max_iter) != self.nc_max_iter or not 1 <= self.nc_max_iter <= MAX_ITER:
            raise SpecError(
                f"nc_max_iter must be an integer from 1 to {MAX_ITER}, got {self.nc_max_iter:g}"
            )
        if self.srivc_max_iter > MAX_ITER:
            raise SpecError(
                f"srivc_max_iter must be an integer from 1 to {MAX_ITER}, got "
                f"{self.srivc_max_iter:g}"
            )
        _check_rls(self)
        _check_unused(self)
        _check_delay(self)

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


KEYS = tuple(f.name for f in fields(PipelineSpec) if f.name != "source")

#: the largest iteration count of nc-ls and srivc (their default is 20 and 30)
MAX_ITER = 1000
#: the most θ̂(t1) values: p = n + m (+ n with --ic) is at most 18 with max-order 6
MAX_THETA0 = 18
#: RLS bounds: P(t1) = p0·I beyond 1e12 loses every digit of θ̂ in the first update, and with
#: λ < 0.5 the memory is under two samples (P grows as λ^-k where u does not excite)
P0_MAX, FORGETTING_MIN = 1e12, 0.5
_NUMBERS = ("p0", "v0", "forgetting", "nc_tol", "srivc_tol")
_INTEGERS = ("max_order", "nc_max_iter", "srivc_max_iter")
_FLAGS = ("drop_nonfinite", "recover")
_STRINGS = ("prefilter", "intersample", "t_col", "u_col", "y_col", "time", "align", "description")
_OPTIONAL_STRINGS = ("u", "y", "validate_data")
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
    for name in _NUMBERS:
        v = getattr(spec, name)
        if not is_num(v):
            raise SpecError(f"{name} must be a number, got {describe_value(v)}")
        if not math.isfinite(v):
            raise SpecError(f"{name} must be a finite number, got {describe_value(v)}")
    for name in _INTEGERS:
        v = getattr(spec, name)
        if not is_num(v) or not math.isfinite(v) or v != int(v):
            raise SpecError(f"{name} must be an integer, got {describe_value(v)}")
    for name in ("validate", "resample", "dt"):
        v = getattr(spec, name)
        if v is not None and not is_num(v):
            raise SpecError(f"{name} must be a number, got {describe_value(v)}")
    for name in _FLAGS:
        v = getattr(spec, name)
        if not isinstance(v, bool):
            raise SpecError(f"{name} must be true or false, got {describe_value(v)}")
    from .limits import MAX_TEXT

    for name in _STRINGS:
        v = getattr(spec, name)
        if not isinstance(v, str):
            raise SpecError(f"{name} must be a string, got {describe_value(v)}")
        if len(v) > MAX_TEXT:
            raise SpecError(f"{name} has {len(v)} characters; at most {MAX_TEXT}")
    for name in _OPTIONAL_STRINGS:
        v = getattr(spec, name)
        if name == "u" and isinstance(v, tuple):  # several inputs (_several_inputs)
            continue
        if v is not None and not isinstance(v, str):
            raise SpecError(f"{name} must be a string, got {describe_value(v)}")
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
    """delay: a number of seconds ≥ 0 or "auto"; max_delay > 0, only with "auto"."""
    from .errors import describe_value

    v = spec.delay
    if isinstance(v, (list, tuple)) or (isinstance(v, str) and "," in v):  # one per input
        from .inputs import per_input_delays, split_list

        d = per_input_delays(v, len(split_list(v)))
        v = d[0] if len(d) == 1 else d
        object.__setattr__(spec, "delay", v)
    if isinstance(v, str) and v != "auto":
        try:
            v = float(v)
        except ValueError:
            raise SpecError(f"delay must be a number of seconds or 'auto', got {v!r}") from None
        object.__setattr__(spec, "delay", v)
    if not isinstance(v, (str, tuple)):
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise SpecError(f"delay must be a number of seconds or 'auto', got {describe_value(v)}")
        if not (math.isfinite(v) and v >= 0):
            raise SpecError(f"delay must be a finite number of seconds ≥ 0, got {v:g}")
        object.__setattr__(spec, "delay", float(v))
    md = spec.max_delay
    if md is not None:
        if isinstance(md, bool) or not isinstance(md, (int, float)):
            raise SpecError(f"max_delay must be a number of seconds, got {describe_value(md)}")
        if not (math.isfinite(md) and md > 0):
            raise SpecError(f"max_delay must be a positive number of seconds, got {md:g}")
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


def _check_rls(spec: PipelineSpec) -> None:
    if not FORGETTING_MIN <= spec.forgetting <= 1:
        raise SpecError(
            f"forgetting factor must be in [{FORGETTING_MIN}, 1], got {spec.forgetting:g}"
        )
    if spec.p0 > P0_MAX:
        raise SpecError(f"p0 must be a positive number ≤ {P0_MAX:g}, got {spec.p0:g}")


def _check_unused(spec: PipelineSpec) -> None:
    """A setting of an estimator that does not run is an error, not silently dropped."""
    defaults = {f.name: f.default for f in fields(PipelineSpec)}
    for name, method in _USED_BY.items():
        if method not in spec.methods and getattr(spec, name) != defaults[name]:
            raise SpecError(
                f"{name} is a setting of {method}, which is not among the methods run "
                f"({', '.join(spec.methods)}): drop it or add {method}"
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
