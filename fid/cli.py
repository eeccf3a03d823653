"""fid's command line. Thin: parse, call one library function, let ``main`` turn errors into a
line on stderr and an exit code (see :mod:`fid.errors` for the table)."""

from __future__ import annotations

import inspect
import os
import sys
from pathlib import Path
from typing import Annotated

import typer

from .errors import FidError, NoModelError, SpecError, printable, printable_tree
from .settings import cli_settings

app = typer.Typer(
    name="fid",
    help=(
        "Identify commensurate fractional-order systems from logged input/output data.\n\n"
        "Exit codes: 0 ok, 1 internal error, 2 usage, 3 invalid model or setting, "
        "4 unusable input data, 5 output exists or cannot be written, "
        "6 data cannot determine the model, 7 run written but no stable model, "
        "130 interrupted (docs/cli.md)."
    ),
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
    context_settings={"help_option_names": ["-h", "--help"]},
)


def _inputs(values: list[str] | None) -> str | tuple[str, ...] | None:
    """Repeated ``--u``: one signal as a string, several as a tuple (docs/several-inputs.md)."""
    if not values:
        return None
    return values[0] if len(values) == 1 else tuple(values)


def _numerators(values: list[str]) -> list[float] | list[list[float]]:
    """Repeated ``--num``: one numerator as a list, several as a list of lists."""
    nums = [_floats(v, "--num") or [] for v in values]
    return nums[0] if len(nums) == 1 else nums


def _floats(text: str | None, name: str) -> list[float] | None:
    if text is None:
        return None
    try:
        values = [float(v) for v in text.split(",") if v.strip() != ""]
    except ValueError:
        raise SpecError(f"{name} must be comma-separated numbers, got {text!r}") from None
    if not values:
        raise SpecError(f"{name} must list at least one number, got {text!r}")
    return values


#: what Typer parses for each kind of setting (fid.settings.Setting.cli)
_CLI_TYPES: dict = {
    str: str | None,
    int: int | None,
    float: float | None,
    "path": Path | None,
    "numbers": str | None,
    list: list[str] | None,
}


def _setting_option(s) -> inspect.Parameter:
    """The Typer option of a setting of fid.settings: its flag, help with its default, metavar;
    None (a flag: False) when it is not given, so the pipeline file's value stands."""
    kw = {"help": s.option_help(), **({"metavar": s.metavar} if s.metavar else {})}
    if s.cli is bool:
        kind, default = bool, False
    else:
        kind, default = _CLI_TYPES[s.cli], None
    return inspect.Parameter(
        s.parameter,
        inspect.Parameter.KEYWORD_ONLY,
        default=default,
        annotation=Annotated[kind, typer.Option(s.flag, **kw)],
    )


def with_settings(command: str):
    """Give a command function the options of every setting of ``command`` (fid.settings),
    after its own parameters; they reach it as ``**options``."""

    def decorate(f):
        sig = inspect.signature(f)
        own = [p for p in sig.parameters.values() if p.kind is not inspect.Parameter.VAR_KEYWORD]
        extra = [_setting_option(s) for s in cli_settings(command)]
        f.__signature__ = sig.replace(parameters=own + extra)
        return f

    return decorate


def setting_values(command: str, options: dict) -> dict:
    """The pipeline settings the command line gave (None: not given), from ``options`` of
    :func:`with_settings`, each as fid.spec reads it."""
    out = {}
    for s in cli_settings(command):
        v = options[s.parameter]
        if s.cli is bool:
            v = v or None  # an absent flag leaves the pipeline file's value
        elif v is not None and s.cli == "numbers":
            v = _floats(v, s.flag or s.key)
        elif v is not None and s.cli == "path":
            v = str(v)
        elif s.cli is list:
            v = _inputs(v)
        out[s.key] = v
    return out


def _version(value: bool) -> None:
    if value:
        from ._version import __version__

        print(f"fid {__version__}")
        raise typer.Exit(0)


@app.callback()
def _root(
    version: Annotated[
        bool,
        typer.Option("--version", callback=_version, is_eager=True, help="Print the version."),
    ] = False,
) -> None:
    """Identify commensurate fractional-order systems from logged input/output data."""


@app.command()
def simulate(
    out: Annotated[Path, typer.Option("-o", "--out", help="Output file: .csv, .parquet or .mcap.")],
    num: Annotated[
        list[str],
        typer.Option(
            help="Numerator b1,…,bm in powers of s^α, highest first, m ≤ n + 1 (n + 1: a "
            "direct term); repeat it for several inputs (one numerator each over the common "
            "--den)."
        ),
    ],
    den: Annotated[str, typer.Option(help="Denominator 1,a1,…,an (normalised to monic).")],
    alpha: Annotated[float, typer.Option(help="Commensurate order α in (0, 1].")],
    x0: Annotated[
        str | None, typer.Option(help="Initial pseudo-state x1,…,xn (observable canonical form).")
    ] = None,
    input: Annotated[
        list[str] | None,
        typer.Option(
            "--input",
            help="step | multisine | prbs | chirp | FILE.csv (t,u); one for every input or "
            "repeated, one per input [default: multisine].",
        ),
    ] = None,
    dt: Annotated[float | None, typer.Option(help="Sample interval in s [default: 0.01].")] = None,
    duration: Annotated[
        float | None, typer.Option(help="Record length in s [default: 100].")
    ] = None,
    noise_std: Annotated[float, typer.Option(help="Std of white noise added to y.")] = 0.0,
    seed: Annotated[int, typer.Option(help="Seed of the input and noise generators.")] = 0,
    intersample: Annotated[
        str,
        typer.Option(
            help="How u moves between samples: zoh (held) or foh (linear); one per input: zoh,foh."
        ),
    ] = "zoh",
    delay: Annotated[
        str,
        typer.Option(
            help="Dead time τ of u in s: G(s)e^{-τs}, any τ ≥ 0 (exact); one per input: 0.2,0.5."
        ),
    ] = "0",
    u0: Annotated[
        float,
        typer.Option(
            "--u0",
            help="Rest level of u before t0: a generated input is u0 + the excitation "
            "[default: 0].",
            show_default=False,
        ),
    ] = 0.0,
    y0: Annotated[
        float,
        typer.Option(
            "--y0", help="Rest level of y: y = y0 + G(p)[u − u0] [default: 0].", show_default=False
        ),
    ] = 0.0,
    force: Annotated[bool, typer.Option("--force", help="Replace an existing output.")] = False,
    encoding: Annotated[
        str | None,
        typer.Option(help="MCAP message encoding: json or ros2 (CDR) [default: json]."),
    ] = None,
) -> None:
    """Simulate a commensurate fractional system exactly; write t, u, y, y_clean, x1..xn."""
    from .app.commands import simulate_to_file

    run = simulate_to_file(
        out,
        force=force,
        encoding=encoding,
        num=_numerators(num),
        den=_floats(den, "--den"),
        alpha=alpha,
        x0=_floats(x0, "--x0"),
        input="multisine" if not input else (input[0] if len(input) == 1 else input),
        dt=dt,
        duration=duration,
        noise_std=noise_std,
        seed=seed,
        intersample=intersample,
        delay=delay,
        u0=u0,
        y0=y0,
    )
    n = run.meta["n_samples"]
    print(f"wrote {out} ({n} samples, model {run.describe()})", file=sys.stderr)


@app.command("inspect")
def inspect_cmd(
    log: Annotated[Path, typer.Argument(help="MCAP log to describe.")],
    json_out: Annotated[bool, typer.Option("--json", help="Print it as JSON.")] = False,
    recover: Annotated[
        bool,
        typer.Option("--recover", help="Describe what can be read of a truncated/corrupt file."),
    ] = False,
) -> None:
    """List an MCAP log's channels: schema, encoding, count, time range, rate, numeric fields."""
    from .io import format_inspect, inspect_mcap

    doc = inspect_mcap(log, recover=recover)
    if json_out:
        import json

        print(json.dumps(doc, indent=2))
    else:
        print(format_inspect(doc))


@app.command()
@with_settings("fit")
def fit(
    out: Annotated[Path, typer.Option("-o", "--out", help="Run directory to write.")],
    data: Annotated[
        list[Path] | None,
        typer.Argument(
            metavar="LOG...",
            show_default=False,
            help="Log to fit: .csv/.parquet with t, u, y, or .mcap (--u, --y); several: one "
            "model fitted to all of them jointly (docs/joint.md) [default: the pipeline "
            "file's logs].",
        ),
    ] = None,
    pipeline: Annotated[
        Path | None,
        typer.Option(help="pipelines/NAME.toml with any of these settings; flags override it."),
    ] = None,
    force: Annotated[
        bool,
        typer.Option("--force", help="Replace an existing RUN_DIR if every file in it is fid's."),
    ] = False,
    quiet: Annotated[
        bool, typer.Option("--quiet", "-q", help="No progress bar, warnings or tables on stderr.")
    ] = False,
    json_out: Annotated[bool, typer.Option("--json", help="Print fit.json to stdout.")] = False,
    **options,
) -> None:
    """Identify the model from a log: prefilter, estimate (ls, nc-ls, rls, srivc, oe), validate,
    adaptive observer (the methods are listed with --method). Several logs, --window or
    --split-gaps: one model of them all, each log with its own levels and start (docs/joint.md).

    Writes RUN_DIR/fit.json and RUN_DIR/signals.parquet (schemas in docs/formats.md).
    """
    import json

    from .app.commands import fit_to_dir
    from .report import fit_summary_line, stage_progress
    from .spec import build_spec

    flags = setting_values("fit", options)
    spec = build_spec(pipeline, **flags)
    explicit = {k for k, v in flags.items() if v is not None}
    logs: list = list(data or [])  # none: the pipeline file's (fit_to_dir)
    failure = None
    with stage_progress(quiet=quiet) as bar:
        try:
            record, doc = fit_to_dir(logs, out, spec, force=force, explicit=explicit, progress=bar)
        except NoModelError as exc:  # written, but no model: the tables first, then the error
            failure = exc
            record, doc = exc.record, exc.doc
    if not quiet:
        if record.order_search is not None:
            print(record.order_search.format(), file=sys.stderr)
        for w in doc.warnings:  # fit.json's warnings (a joint run's: every log's too)
            print(f"fid: warning: {printable(w)}", file=sys.stderr)
    if json_out:
        print(json.dumps(doc.to_json(), indent=2))
    elif not quiet and failure is None:
        if doc.joint:
            from .report import print_logs_table

            print_logs_table(doc, sys.stderr)
        print(fit_summary_line(doc, out), file=sys.stderr)
    if failure is not None:
        raise failure


@app.command()
def report(
    run_dir: Annotated[Path, typer.Argument(help="Run directory written by fid fit.")],
    rrd: Annotated[
        Path | None, typer.Option(help="Rerun recording to write [default: RUN_DIR/report.rrd].")
    ] = None,
    mcap: Annotated[
        Path | None, typer.Option(help="MCAP report to write [default: RUN_DIR/report.mcap].")
    ] = None,
    html: Annotated[
        Path | None, typer.Option(help="Static HTML report [default: RUN_DIR/report.html].")
    ] = None,
    only: Annotated[
        str | None,
        typer.Option(help="Write only these, comma-separated: rrd,mcap,html [default: all]."),
    ] = None,
    open_viewer: Annotated[
        bool,
        typer.Option("--open", help="Open the recording in the Rerun viewer (needs a display)."),
    ] = False,
    force: Annotated[
        bool, typer.Option("--force", help="Replace existing reports written outside RUN_DIR.")
    ] = False,
    quiet: Annotated[
        bool, typer.Option("--quiet", "-q", help="No progress bars, no summary table.")
    ] = False,
    zoom: Annotated[
        str | None,
        typer.Option(
            metavar="START:END",
            help="The HTML report's zoomed window, in s from the log's start "
            "[default: the last few time constants].",
        ),
    ] = None,
) -> None:
    """Write a run's reports (Rerun .rrd, MCAP, HTML) and print its summary table."""
    from .app.commands import report_dir
    from .record import FitRecord
    from .report import print_summary, report_progress

    with report_progress(None, quiet=quiet) as bar:  # one bar per report, as it is written
        doc, written = report_dir(
            run_dir, only=only, rrd=rrd, mcap=mcap, html=html, force=force, progress=bar, zoom=zoom
        )
    if not quiet:
        # fit.json's strings came from files: escaped
        print_summary(FitRecord.from_json(printable_tree(doc.to_json())))
    for path in written.values():
        print(f"wrote {path}", file=sys.stderr)
    if open_viewer and "rrd" in written:
        _open_viewer(written["rrd"])


_TIME_HELP = (
    "Regular expression finding each log's time in its file name (group t): "
    "20260115T083000, ISO 8601 or seconds [default: fit.json input.t0, when every log has one]."
)
_UNIT_HELP = "Regular expression finding each log's unit in its file name (group unit)."
_FA_HELP = "Family-wise false-alarm rate of the outlier and drift tests."


@app.command()
def summary(
    out_dir: Annotated[Path, typer.Argument(help="Folder of run directories (make batch's OUT).")],
    out: Annotated[Path, typer.Option("-o", "--out", help="Summary table: .csv or .parquet.")],
    html: Annotated[Path | None, typer.Option(help="Fleet report (HTML) to write.")] = None,
    rrd: Annotated[Path | None, typer.Option(help="Fleet report (Rerun .rrd) to write.")] = None,
    time_pattern: Annotated[str | None, typer.Option(help=_TIME_HELP)] = None,
    unit_pattern: Annotated[str | None, typer.Option(help=_UNIT_HELP)] = None,
    false_alarm: Annotated[float, typer.Option(help=_FA_HELP)] = 0.01,
    force: Annotated[bool, typer.Option("--force", help="Replace an existing table.")] = False,
) -> None:
    """Tabulate a batch of runs: one row per log (selected method, parameters, fit %, warnings,
    or the error of a log that failed), with the fleet's outlier and drift flags
    (docs/batch.md); --html/--rrd write the fleet report."""
    from .app.commands import summarise_dir

    runs = summarise_dir(
        out_dir,
        out,
        force=force,
        time_pattern=time_pattern,
        unit_pattern=unit_pattern,
        false_alarm=false_alarm,
        html=html,
        rrd=rrd,
    )
    failed = sum(1 for r in runs if r.error)
    flagged = sum(1 for r in runs if r.fleet["outlier"])
    drifting = sum(1 for r in runs if r.fleet["drift"])
    print(
        f"wrote {out}: {len(runs)} logs, {failed} failed, {flagged} outliers, "
        f"{drifting} in a drifting series",
        file=sys.stderr,
    )


@app.command()
@with_settings("batch")
def batch(
    logs: Annotated[list[str], typer.Argument(help="Logs: files, folders and globs.")],
    out: Annotated[Path, typer.Option("-o", "--out", help="Batch folder: OUT/<name>/ per log.")],
    pipeline: Annotated[Path, typer.Option(help="pipelines/NAME.toml: the settings.")],
    workers: Annotated[
        int | None, typer.Option(help="Local worker processes [default: the cores].")
    ] = None,
    reports: Annotated[
        str, typer.Option(help="Reports per log: rrd,mcap,html, or none.")
    ] = "rrd,mcap,html",
    refit: Annotated[
        bool, typer.Option("--refit", help="Fit every log, even those that did not change.")
    ] = False,
    summary_out: Annotated[
        Path | None, typer.Option("--summary", help="Summary table [default: OUT/summary.csv].")
    ] = None,
    html: Annotated[Path | None, typer.Option(help="Fleet report (HTML) to write.")] = None,
    rrd: Annotated[Path | None, typer.Option(help="Fleet report (Rerun .rrd) to write.")] = None,
    time_pattern: Annotated[str | None, typer.Option(help=_TIME_HELP)] = None,
    unit_pattern: Annotated[str | None, typer.Option(help=_UNIT_HELP)] = None,
    false_alarm: Annotated[float, typer.Option(help=_FA_HELP)] = 0.01,
    force: Annotated[
        bool,
        typer.Option(
            "--force",
            help="Also replace run folders fid fit wrote (never one holding a file fid did not "
            "write).",
        ),
    ] = False,
    joint: Annotated[
        bool,
        typer.Option(
            "--joint",
            help="Also fit one model to each unit's logs (--unit-pattern; else to all logs) "
            "jointly, into OUT/joint/UNIT/ (docs/joint.md).",
        ),
    ] = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress bar or line.")] = False,
    json_out: Annotated[
        bool, typer.Option("--json", help="Print the batch summary (JSON).")
    ] = False,
    **options,
) -> None:
    """Fit and report every log as a Dask task (a local cluster, or --scheduler), redoing only
    logs whose content or pipeline changed; then write OUT/summary.csv with the fleet flags
    (docs/batch.md)."""
    import json

    from .batch import resolve_scheduler, run_batch
    from .batch._progress import batch_progress
    from .spec import build_spec

    spec = build_spec(pipeline)
    fleet = dict(
        time_pattern=time_pattern,
        unit_pattern=unit_pattern,
        false_alarm=false_alarm,
        html=html,
        rrd=rrd,
    )
    with batch_progress(quiet=quiet) as bar:
        result = run_batch(
            logs,
            out,
            spec,
            workers=workers,
            scheduler=resolve_scheduler(setting_values("batch", options)["scheduler"], spec),
            reports=None if reports.strip().lower() == "none" else reports,
            refit=refit,
            force=force,
            summary=summary_out,
            fleet=fleet,
            progress=bar,
            joint=joint,
        )
    if json_out:
        print(json.dumps(result, indent=2, default=str))
    if not quiet:
        print(
            f"batch: {result['logs']} logs, {result['ok']} ok, {result['failed']} failed "
            f"({result['fitted']} run, {result['unchanged']} unchanged) on {result['workers']} "
            f"workers; {len(result['outliers'])} outliers, {len(result['drifting'])} in a "
            f"drifting series -> {result['summary']}",
            file=sys.stderr,
        )
        for note in result["joint_notes"]:
            print(f"fid: joint: {printable(note)}", file=sys.stderr)
        for r in result["joint"]:
            n = len(r["log"]) if isinstance(r["log"], list) else 1
            what = (f"fit {r['fit_percent']:.2f} %" if r["status"] == "ok" and r["fit_percent"]
                    is not None else printable(str(r["error"])))  # fmt: skip
            what += "" if r["fitted"] else ", unchanged"
            print(f"joint {printable(r['name'])}: one model of {n} logs, {r['status']} ({what}) "
                  f"-> {printable(str(Path(result['out']) / 'joint' / r['name']))}",
                  file=sys.stderr)  # fmt: skip


@app.command()
@with_settings("predict")
def predict(
    run_dir: Annotated[Path, typer.Argument(help="Run directory written by fid fit.")],
    data: Annotated[
        Path, typer.Argument(help="Log to predict: .csv/.parquet with t, u (y optional), or .mcap.")
    ],
    out: Annotated[
        Path, typer.Option("-o", "--out", help="Output: .csv, .parquet or .mcap (t, u, y_hat …).")
    ],
    method: Annotated[
        str | None, typer.Option("--method", help="The run's estimate to use [default: selected].")
    ] = None,
    ic: Annotated[
        bool,
        typer.Option("--ic", help="Estimate the log's x(0) with θ fixed [default: from rest]."),
    ] = False,
    encoding: Annotated[
        str | None,
        typer.Option(help="MCAP message encoding: json or ros2 (CDR) [default: json]."),
    ] = None,
    force: Annotated[bool, typer.Option("--force", help="Replace an existing output.")] = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="Print nothing.")] = False,
    **options,
) -> None:
    """Simulate a run's model on another log's input; print the fit % against its y.

    Writes t, u, y_hat (and y, residual when the log has y), from rest unless --ic.
    """
    from .app.commands import predict_to_file

    pred = predict_to_file(
        run_dir,
        data,
        out,
        method=method,
        ic=ic,
        force=force,
        encoding=encoding,
        **setting_values("predict", options),
    )
    if not quiet:
        fp = "" if pred.fit_percent is None else f"; fit {pred.fit_percent:.2f} %"
        x0 = "" if pred.x0 is None else f"; x(0) = {[float(f'{v:.6g}') for v in pred.x0]}"
        print(f"wrote {printable(str(out))} ({printable(pred.method)}{fp}{x0})", file=sys.stderr)


@app.command()
def export(
    run_dir: Annotated[Path, typer.Argument(help="Run directory written by fid fit.")],
    out: Annotated[Path, typer.Option("-o", "--out", help="Model document to write (.json).")],
    band: Annotated[
        str | None,
        typer.Option(help="LO,HI rad/s of the rational approximation [default: the run's grid]."),
    ] = None,
    order: Annotated[int, typer.Option(help="Oustaloup order N (degree n(2N+1)).")] = 6,
    method: Annotated[
        str | None, typer.Option("--method", help="The run's estimate [default: selected].")
    ] = None,
    matlab: Annotated[
        Path | None, typer.Option(help="Also write a MATLAB script (FOMCON fotf + zpk).")
    ] = None,
    force: Annotated[bool, typer.Option("--force", help="Replace existing outputs.")] = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="Print nothing.")] = False,
) -> None:
    """Export a run's model, its uncertainty and a rational approximation (schema fid.model/1)."""
    from .app.commands import export_to_file

    lohi = _floats(band, "--band")
    if lohi is not None and len(lohi) != 2:
        raise SpecError(f"--band must be LO,HI in rad/s, got {band!r}")
    doc = export_to_file(
        run_dir,
        out,
        band=None if lohi is None else (lohi[0], lohi[1]),
        order=order,
        method=method,
        matlab=matlab,
        force=force,
    )
    if not quiet:
        r = doc["rational"]
        print(
            f"wrote {printable(str(out))} ({printable(doc['method'])}; rational of degree "
            f"{len(r['poles'])} over {r['band'][0]:g}…{r['band'][1]:g} rad/s: max error "
            f"{r['max_magnitude_error_db']:.3g} dB, {r['max_phase_error_deg']:.3g}°)",
            file=sys.stderr,
        )


def _open_viewer(path: Path) -> None:
    import shutil
    import subprocess

    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        print(
            f"no display here: open the recording with `rerun {path}` on a machine with one "
            "(pip install rerun-sdk)",
            file=sys.stderr,
        )
        return
    exe = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))
    subprocess.Popen([exe, str(path)], start_new_session=True)


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """A library's warning (numpy's ``RuntimeWarning: overflow …``) as one ``fid: warning:``
    line naming where it arose, never the raw two-line form with a source line."""
    path = Path(str(filename))
    parts = path.parts
    where = "/".join(parts[parts.index("fid") :]) if "fid" in parts else path.name
    text = " ".join(str(message).split())[:300]
    # fid's own warnings say what they mean; a library's names where it arose
    ours = category.__module__.split(".")[0] == "fid"
    origin = "" if ours else f" ({category.__name__} in {where}:{lineno})"
    print(f"fid: warning: {printable(text + origin)}", file=sys.stderr)


def _error_line(exc: FidError) -> str:
    """The one error line: escaped (names come from files) and cut at MAX_MESSAGE characters
    (a message quoting a file's content must not flood the terminal)."""
    from .limits import MAX_MESSAGE

    text = printable(str(exc))
    if len(text) > MAX_MESSAGE:
        text = f"{text[: MAX_MESSAGE - 40]}… ({len(text)} characters in all)"
    return f"fid: error: {text}"


# the usage line names arguments as a man page does, `fid fit [OPTIONS] LOG` (typer writes a
# required argument as `{data}`); LOG for a log, else the parameter's name in capitals
_USAGE_NAMES = {"data": "LOG"}


class _Command(typer.core.TyperCommand):
    def collect_usage_pieces(self, ctx) -> list[str]:
        pieces = [self.options_metavar] if self.options_metavar else []
        for param in self.get_params(ctx):
            if isinstance(param, typer.core.TyperArgument):
                name = _USAGE_NAMES.get(str(param.name), str(param.name).upper())
                name = name if param.required else f"[{name}]"
                pieces.append(name + ("..." if param.nargs != 1 else ""))
        return pieces


for _info in app.registered_commands:  # every command above, without touching its decorator
    _info.cls = _Command


def main(argv: list[str] | None = None) -> int:
    """Run the CLI; every FidError becomes one line on stderr and its exit code; a library's
    warning becomes one ``fid: warning:`` line (none with ``-q``/``--quiet``)."""
    import warnings

    args = _bare_ic(sys.argv[1:] if argv is None else argv)
    quiet = any(a in ("-q", "--quiet") for a in args)
    with warnings.catch_warnings():
        if quiet:
            warnings.simplefilter("ignore")
        else:  # the filters stay the process's (each warning once per place; no deprecations)
            warnings.showwarning = _show_warning
        return _main(args)


def _main(args: list[str]) -> int:
    try:
        rv = app(args=args, prog_name="fid", standalone_mode=False)
        if isinstance(rv, int) and rv:
            # not standalone, typer returns an Exit's code instead of raising it: Ctrl-C is
            # Exit(130), which read as 0 made an interrupted run look like a success
            if rv == 130:
                print("fid: interrupted", file=sys.stderr)
            return rv
    except FidError as exc:
        print(_error_line(exc), file=sys.stderr)
        return exc.exit_code
    except typer.Exit as exc:
        return exc.exit_code
    except typer.Abort:
        print("fid: aborted", file=sys.stderr)
        return 130
    except typer.TyperException as exc:  # usage errors: unknown option, bad value type …
        msg = " ".join(exc.format_message().split())
        print(f"fid: error: {printable(msg)} (see fid --help)", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("fid: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # a bug: say so in one line, keep the traceback on request
        if os.environ.get("FID_DEBUG"):
            raise
        print(
            f"fid: internal error: {type(exc).__name__}: {printable(' '.join(str(exc).split()))} "
            "(this is a bug; rerun with FID_DEBUG=1 for a traceback)",
            file=sys.stderr,
        )
        return 1
    return 0


def _bare_ic(argv: list[str]) -> list[str]:
    """``fid fit … --ic`` without a mode (last, or before another option) means ``--ic on``
    (the flag before --ic auto|on|off): spelled out, so that the option after it is never
    taken as its value."""
    args = [str(a) for a in argv]
    if "fit" not in args[:1]:
        return args
    out = []
    for i, a in enumerate(args):
        nxt = args[i + 1] if i + 1 < len(args) else None
        out.append("--ic=on" if a == "--ic" and (nxt is None or nxt.startswith("-")) else a)
    return out


def entry() -> None:
    sys.exit(main())
