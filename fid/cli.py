"""fid's command line. Thin: parse, call one library function, let ``main`` turn errors into a
line on stderr and an exit code (see :mod:`fid.errors` for the table)."""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Annotated

import typer

from .errors import FidError, SpecError, printable, printable_tree

app = typer.Typer(
    name="fid",
    help=(
        "Identify commensurate fractional-order systems from logged input/output data.\n\n"
        "Exit codes: 0 ok, 1 internal error, 2 usage, 3 invalid model or setting, "
        "4 unusable input data, 5 output exists or cannot be written, "
        "6 data cannot determine the model."
    ),
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
    context_settings={"help_option_names": ["-h", "--help"]},
)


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


def _version(value: bool) -> None:
    if value:
        from . import __version__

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
    num: Annotated[str, typer.Option(help="Numerator b1,…,bm in powers of s^α, highest first.")],
    den: Annotated[str, typer.Option(help="Denominator 1,a1,…,an (normalised to monic).")],
    alpha: Annotated[float, typer.Option(help="Commensurate order α in (0, 1].")],
    x0: Annotated[
        str | None, typer.Option(help="Initial pseudo-state x1,…,xn (observable canonical form).")
    ] = None,
    input: Annotated[
        str, typer.Option("--input", help="step | multisine | prbs | chirp | FILE.csv (t,u).")
    ] = "multisine",
    dt: Annotated[float | None, typer.Option(help="Sample interval in s [default: 0.01].")] = None,
    duration: Annotated[
        float | None, typer.Option(help="Record length in s [default: 100].")
    ] = None,
    noise_std: Annotated[float, typer.Option(help="Std of white noise added to y.")] = 0.0,
    seed: Annotated[int, typer.Option(help="Seed of the input and noise generators.")] = 0,
    intersample: Annotated[
        str, typer.Option(help="How u moves between samples: zoh (held) or foh (linear).")
    ] = "zoh",
    force: Annotated[bool, typer.Option("--force", help="Replace an existing output.")] = False,
    encoding: Annotated[
        str | None,
        typer.Option(help="MCAP message encoding: json or ros2 (CDR) [default: json]."),
    ] = None,
) -> None:
    """Simulate a commensurate fractional system exactly; write t, u, y, y_clean, x1..xn."""
    from .pipeline import simulate_run
    from .report import TABLE_FORMATS, check_writable_target, table_format, write_table

    mcap = table_format(out, {**TABLE_FORMATS, ".mcap": "mcap"}) == "mcap"
    if encoding is not None and not mcap:
        raise SpecError(f"--encoding applies to .mcap outputs, got {str(out)!r}")
    check_writable_target(out, force=force, inputs=[input] if os.path.exists(input) else [])
    run = simulate_run(
        num=_floats(num, "--num"),
        den=_floats(den, "--den"),
        alpha=alpha,
        x0=_floats(x0, "--x0"),
        input=input,
        dt=dt,
        duration=duration,
        noise_std=noise_std,
        seed=seed,
        intersample=intersample,
    )
    import json

    meta = {"fid": json.dumps(run.meta)}
    if mcap:
        from .report import write_signals_mcap

        write_signals_mcap(
            out, run.columns, encoding=encoding or "json", force=force, metadata=meta
        )
    else:
        write_table(out, run.columns, force=force, metadata=meta)
    n = run.meta["n_samples"]
    print(f"wrote {out} ({n} samples, model {run.model})", file=sys.stderr)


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


class _Progress:
    """A stage progress bar on stderr (rich) when stderr is a terminal; silent with --quiet.

    Transient: it is cleared when the run ends, so an error is the only line left.
    """

    def __init__(self, total: int, quiet: bool) -> None:
        self.quiet, self.total, self._bar, self._task, self._n = quiet, total, None, None, 0

    def __enter__(self):
        if not self.quiet and sys.stderr.isatty():
            from rich.console import Console
            from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

            self._bar = Progress(
                TextColumn("{task.description:<22}"),
                BarColumn(),
                TextColumn("{task.completed}/{task.total}"),
                TimeElapsedColumn(),
                console=Console(stderr=True),
                transient=True,
            )
            self._bar.__enter__()
            self._task = self._bar.add_task("fit", total=self.total)
        return self

    def __call__(self, stage: str) -> None:
        if self._bar is not None:
            if self._n:
                self._bar.advance(self._task)
            self._n += 1
            self._bar.update(self._task, description=stage)

    def done(self, stage: str = "done") -> None:
        if self._bar is not None:
            self._bar.update(self._task, completed=self.total, description=stage)

    def __exit__(self, *exc):
        if self._bar is not None:
            self._bar.__exit__(*exc)
        return False


@app.command()
def fit(
    data: Annotated[
        Path, typer.Argument(help="Log to fit: .csv/.parquet with t, u, y, or .mcap (--u, --y).")
    ],
    out: Annotated[Path, typer.Option("-o", "--out", help="Run directory to write.")],
    alpha: Annotated[
        str | None,
        typer.Option(help="Commensurate order α in (0, 1], or auto (estimated with θ)."),
    ] = None,
    n: Annotated[
        str | None,
        typer.Option("--n", help="Denominator degree n (in s^α), or auto (order search)."),
    ] = None,
    m: Annotated[
        str | None, typer.Option("--m", help="Numerator coefficients m ≤ n, or auto.")
    ] = None,
    max_order: Annotated[
        int | None, typer.Option(help="Largest n tried by --n/--m auto [default: 3].")
    ] = None,
    ic: Annotated[
        bool,
        typer.Option("--ic", help="Estimate the initial pseudo-state x(0) too (ls, srivc, oe)."),
    ] = False,
    validate: Annotated[
        float | None,
        typer.Option(help="Hold out this fraction at the end of the log for validation."),
    ] = None,
    validate_data: Annotated[
        Path | None,
        typer.Option(help="Validate on this log instead (same columns or topics)."),
    ] = None,
    prefilter: Annotated[
        str | None,
        typer.Option(
            help="svf:F1,..,Fn | svf:omega=W | gpmf:omega=W,kappa=K | auto (svf, ω from the data) "
            "[default: auto]."
        ),
    ] = None,
    method: Annotated[
        str | None,
        typer.Option(
            "--method",
            help="Estimators, comma-separated: ls,nc-ls,rls,srivc,oe [default: all].",
        ),
    ] = None,
    intersample: Annotated[
        str | None,
        typer.Option(
            help="How u moves between samples: zoh (held) or foh (linear) [default: zoh]; y is "
            "always linear."
        ),
    ] = None,
    ao: Annotated[
        str | None,
        typer.Option(help="Observer polynomial a_o1,..,a_on [default: every root at -max|λ̂|]."),
    ] = None,
    theta0: Annotated[
        str | None, typer.Option(help="RLS θ̂(t1): one value or p values [default: 0.1].")
    ] = None,
    p0: Annotated[float | None, typer.Option(help="RLS P(t1) = p0·I [default: 1e4].")] = None,
    v0: Annotated[float | None, typer.Option(help="RLS v̂(t1) [default: 0].")] = None,
    forgetting: Annotated[
        float | None, typer.Option(help="RLS forgetting factor λ in (0, 1] [default: 1].")
    ] = None,
    t_col: Annotated[str | None, typer.Option(help="Time column [default: t].")] = None,
    u_col: Annotated[str | None, typer.Option(help="Input column [default: u].")] = None,
    y_col: Annotated[str | None, typer.Option(help="Output column [default: y].")] = None,
    pipeline: Annotated[
        Path | None,
        typer.Option(help="pipelines/NAME.toml with any of these settings; flags override it."),
    ] = None,
    drop_nonfinite: Annotated[
        bool,
        typer.Option(
            "--drop-nonfinite", help="Skip rows holding NaN/inf instead of refusing them."
        ),
    ] = False,
    force: Annotated[bool, typer.Option("--force", help="Replace an existing RUN_DIR.")] = False,
    quiet: Annotated[
        bool, typer.Option("--quiet", "-q", help="No progress bar, warnings or tables on stderr.")
    ] = False,
    json_out: Annotated[bool, typer.Option("--json", help="Print fit.json to stdout.")] = False,
    mcap_u: Annotated[
        str | None, typer.Option("--u", help="MCAP input signal TOPIC[:FIELD].")
    ] = None,
    mcap_y: Annotated[
        str | None, typer.Option("--y", help="MCAP output signal TOPIC[:FIELD].")
    ] = None,
    time_source: Annotated[
        str | None,
        typer.Option("--time", help="MCAP time stamps: log | publish | header [default: log]."),
    ] = None,
    align: Annotated[
        str | None,
        typer.Option(help="MCAP: u at y's stamps by zoh (last u) or linear [default: zoh]."),
    ] = None,
    resample: Annotated[
        float | None,
        typer.Option(help="MCAP: interpolate u and y linearly onto a uniform grid of DT s."),
    ] = None,
    recover: Annotated[
        bool, typer.Option("--recover", help="MCAP: use what can be read of a damaged file.")
    ] = False,
) -> None:
    """Identify the model from a log: prefilter, estimate (ls, nc-ls, rls, srivc, oe), validate,
    adaptive observer.

    Writes RUN_DIR/fit.json and RUN_DIR/signals.parquet (schemas in the README).
    """
    import json

    from . import __version__
    from .pipeline import fit_run
    from .report import check_writable_target, write_run
    from .spec import build_spec

    spec = build_spec(
        pipeline,
        alpha=alpha,
        n=n,
        m=m,
        prefilter=prefilter,
        methods=method,
        intersample=intersample,
        ao=_floats(ao, "--ao"),
        theta0=_floats(theta0, "--theta0"),
        p0=p0,
        v0=v0,
        forgetting=forgetting,
        t_col=t_col,
        u_col=u_col,
        y_col=y_col,
        drop_nonfinite=drop_nonfinite or None,
        u=mcap_u,
        y=mcap_y,
        time=time_source,
        align=align,
        resample=resample,
        recover=recover or None,
        max_order=max_order,
        ic=ic or None,
        validate=validate,
        validate_data=None if validate_data is None else str(validate_data),
    )
    check_writable_target(
        out,
        force=force,
        kind="run directory",
        inputs=[data, spec.validate_data, pipeline],
        run_dir=True,
    )
    mcap_flags = {
        "--u": mcap_u,
        "--y": mcap_y,
        "--time": time_source,
        "--align": align,
        "--resample": resample,
        "--recover": recover or None,
    }
    signals = _load_signals(data, spec, mcap_flags, (t_col, u_col, y_col))
    validation = None
    if spec.validate_data is not None:
        validation = _load_signals(
            Path(spec.validate_data), spec, mcap_flags, (t_col, u_col, y_col)
        )
    total = 1 + 2 * len(spec.methods) + 2
    total += 20 if spec.alpha == "auto" else 0
    total += 6 * (20 if spec.alpha == "auto" else 1) if "auto" in (spec.n, spec.m) else 0
    with _Progress(total, quiet) as bar:
        record = fit_run(signals, spec, validation=validation, progress=bar)
        bar("write")
        doc = write_run(out, record, force=force, version=__version__)
        bar.done()
    if not quiet:
        if record.order_search is not None:
            print(record.order_search.format(), file=sys.stderr)
        for w in record.warnings:  # also in fit.json's warnings
            print(f"fid: warning: {printable(w)}", file=sys.stderr)
    if json_out:
        print(json.dumps(doc, indent=2))
    elif not quiet:
        sel = doc["selected"]
        mt = doc["metrics"]
        fp, vfp = mt["fit_percent"], mt["validation_fit_percent"]
        rt = mt["residual_test"]
        print(
            f"wrote {out}/fit.json and signals.parquet; selected {sel}"
            + (f" (fit {fp:.2f} %" if fp is not None else "")
            + (f", validation {vfp:.2f} %" if vfp is not None else "")
            + (")" if fp is not None else "")
            + (f"; {rt['summary']}" if rt else ""),
            file=sys.stderr,
        )


def _load_signals(data: Path, spec, mcap_flags: dict, table_cols: tuple):
    """The log's Signals by the spec's selection (MCAP topics or table columns)."""
    from .io import load

    if data.suffix.lower() == ".mcap":
        from .io import load_mcap

        _mcap_only_checks(spec.u, spec.y, *table_cols)
        return load_mcap(
            data,
            u=spec.u,
            y=spec.y,
            time=spec.time,
            align=spec.align,
            resample=spec.resample,
            recover=spec.recover,
            drop_nonfinite=spec.drop_nonfinite,
        )
    # MCAP settings from a pipeline file are ignored for tables; given as flags, refused
    given = [k for k, v in mcap_flags.items() if v is not None]
    if given:
        raise SpecError(f"{', '.join(given)} apply to .mcap logs, got {str(data)!r}")
    return load(
        data,
        t_col=spec.t_col,
        u_col=spec.u_col,
        y_col=spec.y_col,
        drop_nonfinite=spec.drop_nonfinite,
    )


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
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No summary table.")] = False,
) -> None:
    """Write a run's reports (Rerun .rrd, MCAP, HTML) and print its summary table."""
    from .io import read_run
    from .report import default_report_paths, print_summary, write_reports

    kinds = ("rrd", "mcap", "html")
    wanted = kinds if only is None else tuple(k.strip() for k in only.split(",") if k.strip())
    bad = [k for k in wanted if k not in kinds]
    if bad or not wanted:
        raise SpecError(f"--only takes rrd, mcap, html, got {only!r}")
    doc, cols = read_run(run_dir)
    paths = default_report_paths(run_dir)
    given = {"rrd": rrd, "mcap": mcap, "html": html}
    targets = {k: (given[k] or paths[k]) if k in wanted else None for k in kinds}
    written = write_reports(run_dir, doc, cols, force=force, **targets)
    if not quiet:
        print_summary(printable_tree(doc))  # fit.json's strings came from files: escaped
    for path in written.values():
        print(f"wrote {path}", file=sys.stderr)
    if open_viewer and "rrd" in written:
        _open_viewer(written["rrd"])


@app.command()
def summary(
    out_dir: Annotated[Path, typer.Argument(help="Folder of run directories (make batch's OUT).")],
    out: Annotated[Path, typer.Option("-o", "--out", help="Summary table: .csv or .parquet.")],
    force: Annotated[bool, typer.Option("--force", help="Replace an existing table.")] = False,
) -> None:
    """Tabulate a batch of runs: one row per log (selected method, parameters, fit %, warnings,
    or the error of a log that failed)."""
    from .io import collect_runs
    from .report import write_summary

    runs = collect_runs(out_dir)
    write_summary(out, runs, force=force)
    failed = sum(1 for r in runs if r["error"])
    print(f"wrote {out}: {len(runs)} logs, {failed} failed", file=sys.stderr)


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


def _mcap_only_checks(u, y, t_col, u_col, y_col) -> None:
    missing = [k for k, v in (("--u", u), ("--y", y)) if v is None]
    if missing:
        raise SpecError(
            f"{' and '.join(missing)} TOPIC[:FIELD] must be given for an MCAP log "
            "(as flags or u/y in the pipeline file)"
        )
    cols = [k for k, v in (("--t-col", t_col), ("--u-col", u_col), ("--y-col", y_col)) if v]
    if cols:
        raise SpecError(f"{', '.join(cols)} name table columns; for an MCAP log use --u and --y")


def main(argv: list[str] | None = None) -> int:
    """Run the CLI; every FidError becomes one line on stderr and its exit code."""
    try:
        app(args=argv, prog_name="fid", standalone_mode=False)
    except FidError as exc:
        print(f"fid: error: {printable(exc)}", file=sys.stderr)  # names from files: escaped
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


def entry() -> None:
    sys.exit(main())
