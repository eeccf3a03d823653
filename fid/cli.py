"""fid's command line. Thin: parse, call one library function, let ``main`` turn errors into a
line on stderr and an exit code (see :mod:`fid.errors` for the table)."""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Annotated

import typer

from .errors import FidError, SpecError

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
    out: Annotated[Path, typer.Option("-o", "--out", help="Output file: .csv or .parquet.")],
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
) -> None:
    """Simulate a commensurate fractional system exactly; write t, u, y, y_clean, x1..xn."""
    from .pipeline import simulate_run
    from .report import check_writable_target, table_format, write_table

    table_format(out)
    check_writable_target(out, force=force)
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

    write_table(out, run.columns, force=force, metadata={"fid": json.dumps(run.meta)})
    n = run.meta["n_samples"]
    print(f"wrote {out} ({n} samples, model {run.model})", file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    """Run the CLI; every FidError becomes one line on stderr and its exit code."""
    try:
        app(args=argv, prog_name="fid", standalone_mode=False)
    except FidError as exc:
        print(f"fid: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except typer.Exit as exc:
        return exc.exit_code
    except typer.Abort:
        print("fid: aborted", file=sys.stderr)
        return 130
    except typer.TyperException as exc:  # usage errors: unknown option, bad value type …
        msg = " ".join(exc.format_message().split())
        print(f"fid: error: {msg} (see fid --help)", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("fid: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # a bug: say so in one line, keep the traceback on request
        if os.environ.get("FID_DEBUG"):
            raise
        print(
            f"fid: internal error: {type(exc).__name__}: {exc} "
            "(this is a bug; rerun with FID_DEBUG=1 for a traceback)",
            file=sys.stderr,
        )
        return 1
    return 0


def entry() -> None:
    sys.exit(main())
