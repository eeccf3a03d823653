"""Every setting of a fit, declared once: its pipeline-file key, default, what it takes, its
range, its help, its command-line option and the commands that have it.

From :data:`SETTINGS` come ``fid fit``'s options (and the ones ``fid predict`` and
``fid batch`` share; built in ``fid/cli.py``, the one module that imports Typer), the keys a
pipeline file may hold (:data:`KEYS`), :class:`~fid.spec.PipelineSpec`'s defaults, the checks of
a single value with their one error message (:func:`check`), the JSON Schema of a pipeline file
(``pipelines/pipeline.schema.json``, :func:`pipeline_schema`) and the option table of
docs/cli.md (:func:`markdown_table`). tests/unit/test_settings.py checks that the command line,
the schema file and the document agree with this table.

A check here is of one value on its own (its type, its range); what ties settings together (a
validation fraction or a validation log, ``ao``'s length and n, a setting of an estimator that
does not run) is :class:`~fid.spec.PipelineSpec`'s.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from .errors import SpecError
from .methods import METHOD_NAMES, names_where

__all__ = [
    "DEFAULTS",
    "KEYS",
    "SETTING",
    "SETTINGS",
    "Setting",
    "check",
    "cli_settings",
    "markdown_table",
    "pipeline_schema",
]

#: the largest iteration count of nc-ls and srivc (their default is 20 and 30)
MAX_ITER = 1000
#: RLS bounds: P(t1) = p0·I beyond 1e12 loses every digit of θ̂ in the first update, and with
#: λ < 0.5 the memory is under two samples (P grows as λ^-k where u does not excite)
P0_MAX, FORGETTING_MIN = 1e12, 0.5


@dataclass(frozen=True)
class Rule:
    """What one value must be, as a check, the words of its error message and a JSON Schema.

    Attributes
    ----------
    expected : str
        How the message says it: ``an integer from 1 to 6`` (``max-order must be an integer
        from 1 to 6, got 7``).
    schema : Mapping
        The JSON Schema of the value in a pipeline file.
    test : callable or None
        ``test(value) -> bool``; None: the value is checked where it is parsed (the settings
        with a grammar of their own: α, n, m, the rest levels, the dead time …).
    convert : callable or None
        The value as the run keeps it, once it passed (an integral float n → int).
    """

    expected: str
    schema: Mapping[str, Any]
    test: Callable[[Any], bool] | None = None
    convert: Callable[[Any], Any] | None = None


def _is_num(v) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def number(
    lo: float | None = None,
    hi: float | None = None,
    *,
    open_lo: bool = False,
    open_hi: bool = False,
    optional: bool = False,
    words: str | None = None,
) -> Rule:
    """A finite number in [lo, hi] (either end open, or absent); ``optional``: or not given."""
    lo_ok = (lambda v: True) if lo is None else (lambda v: v > lo if open_lo else v >= lo)
    hi_ok = (lambda v: True) if hi is None else (lambda v: v < hi if open_hi else v <= hi)

    def test(v) -> bool:
        if v is None:
            return optional
        return _is_num(v) and math.isfinite(v) and lo_ok(v) and hi_ok(v)

    if words is None:
        if lo is None and hi is None:
            words = "a finite number"
        elif hi is None:
            words = f"a number {'>' if open_lo else '≥'} {lo:g}"
        else:
            words = (
                f"in {'(' if open_lo else '['}{lo:g}, {hi:g}{')' if open_hi else ']'}"
                if lo is not None
                else f"a number {'<' if open_hi else '≤'} {hi:g}"
            )
    schema: dict[str, Any] = {"type": "number"}
    if lo is not None:
        schema["exclusiveMinimum" if open_lo else "minimum"] = lo
    if hi is not None:
        schema["exclusiveMaximum" if open_hi else "maximum"] = hi
    return Rule(words, schema, test)


def integer(lo: int, hi: int) -> Rule:
    """A whole number from lo to hi (a TOML float with no fraction counts)."""

    def test(v) -> bool:
        return _is_num(v) and math.isfinite(v) and v == int(v) and lo <= v <= hi

    schema = {"type": "integer", "minimum": lo, "maximum": hi}
    return Rule(f"an integer from {lo} to {hi}", schema, test, int)


def flag() -> Rule:
    return Rule("true or false", {"type": "boolean"}, lambda v: isinstance(v, bool))


def text(
    optional: bool = False, schema: Mapping[str, Any] | None = None, words: str | None = None
) -> Rule:
    """A string (at most :data:`~fid.limits.MAX_TEXT` characters); ``schema`` where a pipeline
    file may give a list that is joined into one (``u_col = ["a", "b"]``)."""
    from .limits import MAX_TEXT

    def test(v) -> bool:
        return (optional and v is None) or (isinstance(v, str) and len(v) <= MAX_TEXT)

    words = words or f"a string of at most {MAX_TEXT} characters"
    return Rule(words, schema or {"type": "string", "maxLength": MAX_TEXT}, test)


def choice(*options: str) -> Rule:
    return Rule(
        f"one of {', '.join(options)}",
        {"enum": list(options)},
        lambda v: isinstance(v, str) and v in options,
    )


def parsed(expected: str, schema: Mapping[str, Any]) -> Rule:
    """A value with a grammar of its own, checked where it is parsed (fid.spec, fid.inputs)."""
    return Rule(expected, schema)


def past_input() -> Rule:
    """``--past``: none, auto or a positive number of seconds (a string of one on the command
    line), kept as "none", "auto" or the float."""
    positive = r"0*[1-9][0-9]*(\.[0-9]*)?|0*\.[0-9]*[1-9][0-9]*"

    def value(v):
        if v in ("none", "auto"):
            return v
        if isinstance(v, bool) or (isinstance(v, str) and not re.fullmatch(positive, v)):
            return None
        try:
            x = float(v)
        except (TypeError, ValueError):
            return None
        return x if math.isfinite(x) and x > 0 else None

    # a string: none, auto or a positive decimal (the command line's text of one)
    schema = {"type": ["number", "string"], "exclusiveMinimum": 0,
              "pattern": f"^(none|auto|{positive})$"}  # fmt: skip
    return Rule("none, auto or a positive number of seconds", schema,
                lambda v: value(v) is not None, value)  # fmt: skip


def windows() -> Rule:
    """``--window START:END`` (repeatable): seconds from the log's first sample, START < END,
    kept as a tuple of (START, END) pairs."""

    def pair(v):
        if isinstance(v, str):
            parts = v.split(":")
            if len(parts) != 2:
                return None
            v = parts
        if not isinstance(v, list | tuple) or len(v) != 2 or any(isinstance(x, bool) for x in v):
            return None
        try:
            a, b = float(v[0]), float(v[1])
        except (TypeError, ValueError):
            return None
        return (a, b) if math.isfinite(a) and math.isfinite(b) and 0 <= a < b else None

    def value(v):
        items = [v] if isinstance(v, str) else v
        if not isinstance(items, list | tuple) or not items:
            return None
        pairs = [pair(x) for x in items]
        return None if any(p is None for p in pairs) else tuple(pairs)

    num = r"\s*([0-9]+\.?[0-9]*|\.[0-9]+)([eE][-+]?[0-9]+)?\s*"
    one = {"type": ["string", "array"], "pattern": f"^{num}:{num}$", "minItems": 2,
            "maxItems": 2, "items": {"type": "number", "minimum": 0}}  # fmt: skip
    schema = {"type": ["string", "array"], "pattern": f"^{num}:{num}$", "items": one}
    return Rule("START:END in seconds from the log's start, 0 ≤ START < END (repeatable)",
                schema, lambda v: v is None or value(v) is not None,
                lambda v: None if v is None else value(v))  # fmt: skip


def paths() -> Rule:
    """A list of file paths (a pipeline file's ``logs``), kept as a tuple."""
    from .limits import MAX_TEXT

    def test(v) -> bool:
        if v is None:
            return True
        items = [v] if isinstance(v, str) else v
        return isinstance(items, list | tuple) and all(
            isinstance(x, str) and 0 < len(x) <= MAX_TEXT for x in items
        )

    def convert(v):
        if v is None:
            return None
        return (v,) if isinstance(v, str) else tuple(v)

    return Rule("a list of file paths", {"type": ["string", "array"], "items": {"type": "string"}},
                test, convert)  # fmt: skip


def noise_model() -> Rule:
    """A noise model setting (fid.estimate.noise_orders reads it), kept as ``--noise`` spells
    it: white, auto or arma:P,Q."""

    def test(v) -> bool:  # the estimators imported when a value is checked, not at start-up
        from .estimate import noise_orders

        try:
            noise_orders(v)
        except SpecError:
            return False
        return True

    def spelled(v) -> str:
        from .estimate import noise_text

        return noise_text(v)

    orders = "(10|[0-9])"
    pattern = f"^(white|auto|arma:{orders},{orders}|ar:{orders}|ma:{orders})$"
    return Rule("white, auto, arma:P,Q, ar:P or ma:Q (orders 0 to 10)",
                {"type": "string", "pattern": pattern}, test, spelled)  # fmt: skip


# the schemas of the values with a grammar of their own, in the subset of JSON Schema that
# fid.io._schema reads (a string is "auto", or a list written "a,b")
_NUM_OR_AUTO = {"type": ["number", "string"]}
_NUMS = {"type": ["string", "array"], "items": {"type": "number"}}
_STRS = {"type": ["string", "array"], "items": {"type": "string"}}
_LEVEL = {"type": ["number", "string"]}
_NUMBER_S = {"type": ["number", "string", "array"], "items": {"type": "number"}}


@dataclass(frozen=True)
class Setting:
    """One setting: a pipeline-file key, a :class:`~fid.spec.PipelineSpec` field and, when it
    has one, a command-line option.

    Attributes
    ----------
    key : str
        The pipeline-file key and PipelineSpec field (``max_order``).
    default : object
        Its value when neither the file nor the command line gives it (:data:`DEFAULTS`).
    rule : Rule
        What a value must be (:func:`check`; the schema of the pipeline file).
    help : str
        What it sets, one sentence without its default (the option's help, the docs' table).
    group : str
        Where docs/cli.md's table lists it.
    flag : str or None
        Its option (``--max-order``); None: a pipeline-file key only.
    cli : type or str
        What the command line parses: str, int, float, bool, ``"path"``, ``"numbers"`` (a
        comma-separated list of numbers) or list (a repeated option).
    metavar : str or None
        The option's value placeholder in ``--help``.
    param : str or None
        The command function's parameter name, where it is not ``key`` (``--method`` feeds
        ``methods``, ``--u`` ``mcap_u``).
    commands : tuple of str
        The commands that have the option (``fit``; the loading options ``fit`` and
        ``predict``; ``scheduler`` ``batch``).
    default_text : str or None
        The default as ``--help`` shows it, where the value does not say it (a computed
        default: "a quarter of the record"); "" shows none.
    """

    key: str
    default: Any
    rule: Rule
    help: str
    group: str
    flag: str | None = None
    cli: Any = str
    metavar: str | None = None
    param: str | None = None
    commands: tuple[str, ...] = ("fit",)
    default_text: str | None = None

    @property
    def name(self) -> str:
        """How messages name it: the option without its dashes, else the key."""
        return self.flag.removeprefix("--") if self.flag else self.key

    @property
    def parameter(self) -> str:
        """The command function's parameter that receives it."""
        return self.param or self.key

    def shown_default(self) -> str:
        """The default as ``--help`` and the docs show it ("" when there is none to show)."""
        if self.default_text is not None:
            return self.default_text
        v = self.default
        if v is None or v is False or v == "":
            return ""
        if self.key == "methods":
            return "all"
        return f"{v:g}" if isinstance(v, float) else str(v)

    def option_help(self) -> str:
        """The option's ``--help`` text: its help and, when it has one to show, its default."""
        d = self.shown_default()
        return f"{self.help} [default: {d}]." if d else f"{self.help}."


_LOAD = ("fit", "predict")  # the options that read a log: fit and predict share them


def _settings() -> tuple[Setting, ...]:
    x0_methods = ", ".join(names_where(METHOD_NAMES, "estimates_x0"))
    level_methods = ", ".join(names_where(METHOD_NAMES, "estimates_offsets"))
    S = Setting
    return (
        # --- the model -------------------------------------------------------------------
        S("alpha", None, parsed("a number in (0, 1] or auto", _NUM_OR_AUTO),
          "Commensurate order α in (0, 1], or auto (estimated with θ)", "model", "--alpha"),
        S("n", None, parsed("an integer from 1 to 20 or auto", _NUM_OR_AUTO),
          "Denominator degree n (in s^α), or auto (order search)", "model", "--n"),
        S("m", None, parsed("an integer ≤ n + 1, one per input, or auto",
                            {"type": ["number", "string", "array"],
                             "items": {"type": "integer"}}),
          "Numerator coefficients m ≤ n + 1 (n + 1: a direct term), or auto (implied by --n "
          "auto); one per input: 2,1", "model", "--m"),
        S("max_order", 3, integer(1, 6), "Largest n tried by --n/--m auto", "model",
          "--max-order", int),
        S("delay", 0.0, parsed("a number of seconds ≥ 0 (one per input) or auto",
                               {"type": ["number", "string", "array"], "minimum": 0,
                                "items": {"type": "number", "minimum": 0}}),
          "Dead time τ of u in s (G(s)e^{-τs}, any τ), one per input (0.2,0.5), or auto "
          "(estimated)", "model", "--delay", default_text="0"),
        S("max_delay", None, number(0, open_lo=True, optional=True,
                                    words="a positive number of seconds"),
          "Largest τ tried by --delay auto, s", "model", "--max-delay", float,
          default_text="a quarter of the record"),
        S("intersample", "zoh", text(schema=_STRS, words="zoh or foh, or one per input"),
          "How u moves between samples: zoh (held) or foh (linear), one per input: foh,zoh; "
          "y is always linear", "model", "--intersample"),
        # --- the operating point and x(0) --------------------------------------------------
        S("ic", "auto", parsed("auto, on or off (true/false: on/off)",
                               {"enum": ["auto", "on", "off", True, False]}),
          f"The initial pseudo-state x(0) ({x0_methods}): auto (estimated when BIC supports "
          "it), on (a bare --ic) or off", "levels", "--ic", metavar="[auto|on|off]"),
        S("u0", "auto", parsed("a number, auto, first or estimate, one per input",
                               {"type": ["number", "string", "array"], "items": _LEVEL}),
          "Rest level of u before t0 (y = y0 + G(p)[u − u0]), one or one per input "
          "(0,auto): auto (from the log: its steady start, 0 when it starts near zero, else "
          f"estimated), a value, first (u's first sample) or estimate ({level_methods}; per "
          "input with several, where the data tell them apart)", "levels", "--u0",
          metavar="auto|VALUE|first|estimate"),
        S("y0", "auto", parsed("a number, auto, first or estimate", _LEVEL),
          "Rest level of y: auto (as --u0), a value, first (the mean of y before u first "
          "changes) or estimate", "levels", "--y0", metavar="auto|VALUE|first|estimate"),
        # --- the estimators ------------------------------------------------------------------
        S("prefilter", "auto", text(),
          "svf:F1,..,Fn | svf:omega=W | gpmf:omega=W,kappa=K | auto (svf, ω from the data)",
          "estimators", "--prefilter"),
        S("methods", METHOD_NAMES, parsed(f"among {', '.join(METHOD_NAMES)}", _STRS),
          f"Estimators, comma-separated: {','.join(METHOD_NAMES)}", "estimators", "--method",
          param="method"),
        S("nc_tol", 1e-8, number(0, open_lo=True, words="a positive number"),
          "nc-ls: the relative step of a, b at which it stops", "estimators"),
        S("nc_max_iter", 20, integer(1, MAX_ITER), "nc-ls: the most iterations", "estimators"),
        S("srivc_tol", 1e-9, number(0, 1, open_lo=True, open_hi=True),
          "srivc: the relative step of θ at which it stops", "estimators"),
        S("srivc_max_iter", 30, integer(1, MAX_ITER), "srivc: the most iterations",
          "estimators"),
        S("noise", "white", noise_model(),
          "Noise model of srivc and oe: white (when the residuals are not, their standard "
          "errors are the coloured-noise ones), auto (an ARMA at the samples, orders by BIC: "
          "RIVC and Box–Jenkins) or arma:P,Q", "estimators", "--noise"),
        S("ao", None, parsed("finite numbers, n of them", _NUMS),
          "Observer polynomial a_o1,..,a_on", "estimators", "--ao", "numbers",
          default_text="every root at -max|λ̂|"),
        S("theta0", 0.1, parsed("one number or p of them", _NUMBER_S),
          "RLS θ̂(t1): one value or p values", "rls", "--theta0", "numbers"),
        S("p0", 1e4, number(0, P0_MAX, open_lo=True, words=f"a positive number ≤ {P0_MAX:g}"),
          "RLS P(t1) = p0·I", "rls", "--p0", float),
        S("v0", 0.0, number(), "RLS v̂(t1)", "rls", "--v0", float),
        S("forgetting", 1.0, number(FORGETTING_MIN, 1), "RLS forgetting factor λ",
          "rls", "--forgetting", float),
        # --- several logs: one model (docs/joint.md) -------------------------------------------
        S("logs", None, paths(),
          "The logs to fit when the command line names none, relative to the pipeline file; "
          "several: one model fitted to all of them jointly", "joint"),
        S("window", None, windows(),
          "Fit the window START:END (s from the log's start) of each log; repeat it for "
          "several windows, fitted jointly as one model", "joint", "--window", list,
          metavar="START:END"),
        S("split_gaps", False, flag(),
          "Split each log at its gaps in time (an interval over 10 median intervals) and fit "
          "the pieces jointly as one model", "joint", "--split-gaps", bool),
        S("past", "none", past_input(),
          "A log that starts while the plant moves: the unknown input before t0 held at a "
          "constant for SECONDS (auto: searched), estimated with the model, instead of x(0) "
          "(one-input models)", "joint", "--past", metavar="none|auto|SECONDS"),
        # --- validation ----------------------------------------------------------------------
        S("validate", None, number(0, 1, open_lo=True, open_hi=True, optional=True,
                                   words="the fraction of the record held out, in (0, 1)"),
          "Hold out this fraction at the end of the log for validation", "validation",
          "--validate", float),
        S("validate_data", None, text(optional=True),
          "Validate on this log instead (same columns or topics)", "validation",
          "--validate-data", "path"),
        # --- reading the log -------------------------------------------------------------------
        S("t_col", "t", text(), "Time column", "data", "--t-col", commands=_LOAD),
        S("dt", None, number(0, open_lo=True, optional=True, words="a positive number of seconds"),
          "A table without a time column: its samples are SECONDS apart (t = k·dt)", "data",
          "--dt", float, metavar="SECONDS", commands=_LOAD),
        S("u_col", "u", text(schema=_STRS, words="a column name, or one per input"),
          "Input column, or several: a,b", "data", "--u-col", commands=_LOAD),
        S("y_col", "y", text(), "Output column (fid predict: when the log has it)", "data",
          "--y-col", commands=_LOAD),
        S("r", None, text(optional=True, words="a column name or TOPIC[:FIELD]"),
          "Closed-loop log: its reference (set-point) column, or MCAP TOPIC[:FIELD]; srivc "
          "builds its instruments from the share of u it explains", "data", "--r",
          commands=("fit",)),
        S("drop_nonfinite", False, flag(), "Skip rows holding NaN/inf instead of refusing them",
          "data", "--drop-nonfinite", bool, commands=_LOAD),
        S("u", None, parsed("TOPIC[:FIELD], or one per input", _STRS),
          "MCAP input signal TOPIC[:FIELD]; repeat it for several inputs", "mcap", "--u",
          list, param="mcap_u", commands=_LOAD),
        S("y", None, text(optional=True), "MCAP output signal TOPIC[:FIELD]", "mcap", "--y",
          param="mcap_y", commands=_LOAD),
        S("time", "log", choice("log", "publish", "header"),
          "MCAP time stamps: log | publish | header", "mcap", "--time", param="time_source",
          commands=_LOAD),
        S("align", "zoh", choice("zoh", "linear"),
          "MCAP: u at y's stamps by zoh (last u) or linear", "mcap", "--align", commands=_LOAD),
        S("resample", None, number(0, open_lo=True, optional=True,
                                   words="a positive number of seconds"),
          "MCAP: interpolate u and y linearly onto a uniform grid of DT s", "mcap",
          "--resample", float, commands=_LOAD),
        S("recover", False, flag(), "MCAP: use what can be read of a damaged file", "mcap",
          "--recover", bool, commands=_LOAD),
        # --- fid batch, and the file itself -------------------------------------------------------
        S("scheduler", None, text(optional=True),
          "A running Dask scheduler tcp://HOST:PORT (fid batch)", "batch", "--scheduler",
          commands=("batch",), default_text="$FID_SCHEDULER, the pipeline's scheduler key, "
          "else a local cluster"),
        S("description", "", text(), "Free text about the pipeline", "file"),
    )  # fmt: skip


SETTINGS: tuple[Setting, ...] = _settings()
#: the settings by key
SETTING: dict[str, Setting] = {s.key: s for s in SETTINGS}
#: every key a pipeline file may hold, in the table's order
KEYS: tuple[str, ...] = tuple(SETTING)
#: each setting's default
DEFAULTS: dict[str, Any] = {s.key: s.default for s in SETTINGS}


def cli_settings(command: str) -> tuple[Setting, ...]:
    """The settings that are options of ``command`` (``fit``, ``predict``, ``batch``)."""
    return tuple(s for s in SETTINGS if s.flag and command in s.commands)


def check(key: str, value):
    """``value`` of setting ``key`` as the run keeps it, or SpecError with the setting's one
    message: ``{name} must be {expected}, got {value}``.

    A setting whose rule has no test (a grammar of its own) is returned as it is: fid.spec and
    fid.inputs parse it.
    """
    from .errors import describe_value

    s = SETTING[key]
    rule = s.rule
    if rule.test is None:
        return value
    if not rule.test(value):
        long = isinstance(value, str) and len(value) > 60  # say its size, not its text
        found = f"{len(value)} characters" if long else describe_value(value)
        raise SpecError(f"{s.name} must be {rule.expected}, got {found}")
    return value if value is None or rule.convert is None else rule.convert(value)


def pipeline_schema() -> dict:
    """The JSON Schema of a pipeline file (``pipelines/pipeline.schema.json``: editors such as
    Taplo read it through ``#:schema`` to complete and check the keys)."""
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "fid pipeline",
        "description": "pipelines/*.toml: the settings of fid fit (docs/cli.md, 'Pipeline "
        "files'); generated from fid/settings.py (python -m fid.settings --schema).",
        "type": "object",
        "additionalProperties": False,
        "properties": {
            s.key: {"description": s.option_help(), **dict(s.rule.schema)} for s in SETTINGS
        },
    }


_GROUPS = {
    "model": "the model",
    "levels": "rest levels and x(0)",
    "estimators": "the estimators",
    "rls": "rls",
    "joint": "several logs, windows and a start not at rest",
    "validation": "validation",
    "data": "reading a table",
    "mcap": "reading an MCAP log",
    "batch": "fid batch",
    "file": "the file",
}


def markdown_table() -> str:
    """docs/cli.md's table of every setting: key, option, what it takes, default, what it
    sets (between its ``<!-- settings -->`` markers)."""
    lines = [
        "| for | key | option | value | default | what it sets |",
        "|---|---|---|---|---|---|",
    ]
    for group, title in _GROUPS.items():
        for s in (s for s in SETTINGS if s.group == group):
            option = f"`{s.flag}`" if s.flag else "—"
            if s.flag and s.commands != ("fit",):
                option += f" ({', '.join(s.commands)})"
            shown = s.shown_default() or "—"
            lines.append(
                f"| {title} | `{s.key}` | {option} | {s.rule.expected} | {shown} | "
                f"{s.help.replace('|', '&#124;')} |"
            )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """``python -m fid.settings --schema`` / ``--markdown``: print what this table generates."""
    import json
    import sys

    args = sys.argv[1:] if argv is None else argv
    if args == ["--schema"]:
        print(json.dumps(pipeline_schema(), indent=2, ensure_ascii=False))
    elif args == ["--markdown"]:
        print(markdown_table())
    else:
        print("usage: python -m fid.settings --schema | --markdown", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
