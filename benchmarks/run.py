"""fid benchmarks: `make bench` prints one table per section.

Every time is the median of repeated runs in this process; baselines are measured in the same
run, so ratios are meaningful on any machine. Nothing here is asserted — tests check correctness,
this measures speed.

    python benchmarks/run.py [--only SECTION ...] [--quick]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

SECTIONS = {}


def section(name):
    def deco(fn):
        SECTIONS[name] = fn
        return fn

    return deco


def median_time(fn, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def table(title, header, rows):
    widths = [max(len(str(h)), *(len(str(r[i])) for r in rows)) for i, h in enumerate(header)]
    print(f"\n{title}")
    print("  ".join(str(h).rjust(w) for h, w in zip(header, widths, strict=True)))
    print("  ".join("-" * w for w in widths))
    for r in rows:
        print("  ".join(str(c).rjust(w) for c, w in zip(r, widths, strict=True)))


def fmt_s(x):
    return f"{x:.3g} s" if x >= 0.01 else f"{x * 1e3:.3g} ms"


@section("simulate")
def bench_simulate(quick):
    """Exact simulation (ML kernels + FFT) vs full-memory Grünwald–Letnikov, the paper's plant."""
    from fid.fractional import CommensurateTF, gl_simulate, simulate

    G = CommensurateTF([1, 2], [1, 5, 10], 0.6)
    sizes = [10**4, 10**5] if quick else [10**4, 10**5, 10**6]
    rows, prev, gl_times = [], None, {}
    for N in sizes:
        u = np.random.default_rng(0).standard_normal(N)
        reps = 5 if N <= 10**5 else 3
        tf = median_time(lambda u=u: simulate(G, u, 0.01, x0=[0.01, 0.01]), reps)
        if N <= 10**5:
            gl = median_time(lambda u=u: gl_simulate(G, u, 0.01), 3 if N <= 10**4 else 1)
            gl_times[N] = gl
            gl_txt, ratio = fmt_s(gl), f"{gl / tf:.0f}x"
        else:
            big = max(gl_times)
            est = gl_times[big] * (N / big) ** 2
            gl_txt, ratio = f"~{est:.0f} s (N² from {big:.0e})", f"~{est / tf:.0f}x"
        growth = f"{tf / prev:.1f}" if prev else "-"
        rows.append([f"{N:.0e}", fmt_s(tf), growth, gl_txt, ratio])
        prev = tf
    table(
        "simulate: paper plant (s^0.6+2)/(s^1.2+5s^0.6+10), x0 != 0, ZOH input",
        ["N", "fid (median)", "x per decade", "Grünwald–Letnikov", "GL / fid"],
        rows,
    )


@section("fit")
def bench_fit(quick):
    """`fid fit` pipeline (prefilter, ls, nc-ls, rls, observers, simulations), paper example 1."""
    from fid.pipeline import fit_run, simulate_run
    from fid.spec import build_spec
    from fid.types import Signals, Source

    spec = build_spec(ROOT / "pipelines" / "paper-example-1.toml")
    sizes = [10**4, 10**5] if quick else [10**4, 10**5, 10**6]
    rows, prev = [], None
    stage_rows = []
    for N in sizes:
        run = simulate_run(
            num=[1, 2],
            den=[1, 5, 10],
            alpha=0.6,
            x0=[0.01, 0.01],
            duration=(N - 1) * 0.01,
            noise_std=0.01,
        )
        c = run.columns
        sig = Signals(
            t=c["t"],
            u=c["u"],
            y=c["y"],
            names={"t": "t", "u": "u", "y": "y"},
            source=Source("bench", "", "memory"),
            dt=0.01,
        )
        reps = 3 if N <= 10**5 else 1
        records = []
        t = median_time(lambda sig=sig, rec=records: rec.append(fit_run(sig, spec)), reps)
        growth = f"{t / prev:.1f}" if prev else "-"
        rows.append([f"{N:.0e}", fmt_s(t), growth, f"{t / N * 1e6:.2f} µs"])
        prev = t
        stage_rows.append([f"{N:.0e}"] + [fmt_s(v) for v in records[-1].timings.values()])
        names = list(records[-1].timings)
    table(
        "fid fit, all methods + both observers (paper example 1, σ = 0.01)",
        ["N", "median", "x per decade", "per sample"],
        rows,
    )
    table("  by stage (last run)", ["N", *names], stage_rows)


@section("estimators")
def bench_estimators(quick):
    """srivc and oe against the ls baseline (prefilter + ls) on the same data, and --alpha auto."""
    from fid.estimate import least_squares, output_error, srivc
    from fid.pipeline import simulate_run
    from fid.prefilter import make_grid, prefilter
    from fid.search import search_alpha
    from fid.types import FilterSpec, ModelStructure, Signals, Source

    st = ModelStructure(0.6, 2, 2)
    spec = FilterSpec("svf", coefficients=(4.0, 4.0))
    rows, alpha_rows = [], []
    for N in [10**4, 10**5] if quick else [10**4, 10**5, 10**6]:
        c = simulate_run(
            num=[1, 2], den=[1, 5, 10], alpha=0.6, duration=(N - 1) * 0.01, noise_std=0.01
        ).columns
        sig = Signals(c["t"], c["u"], c["y"], {}, Source("bench", "", "memory"), 0.01)
        g = make_grid(sig, "zoh")
        reps = 3 if N <= 10**5 else 1
        box = {}

        def run_ls(box=box, g=g):
            box["ls"] = least_squares(prefilter(g, st, spec))

        def run_srivc(box=box, g=g):
            box["srivc"] = srivc(g, st, box["ls"].a, box["ls"].b)

        def run_oe(box=box, g=g):
            box["oe"] = output_error(g, st, box["srivc"].a, box["srivc"].b)

        t_ls = median_time(run_ls, reps)
        t_iv = median_time(run_srivc, reps)
        t_oe = median_time(run_oe, reps)
        rows.append(
            [
                f"{N:.0e}",
                fmt_s(t_ls),
                fmt_s(t_iv),
                f"{box['srivc'].n_iter}",
                f"{t_iv / t_ls:.1f}",
                fmt_s(t_oe),
                f"{box['oe'].n_iter}",
                f"{t_oe / t_ls:.1f}",
            ]
        )
        if N <= 10**5:
            t_a = median_time(lambda g=g, box=box: box.update(a=search_alpha(g, 2, 2)), 1)
            a = box["a"]
            alpha_rows.append(
                [
                    f"{N:.0e}",
                    fmt_s(t_a),
                    f"{len(a.profile)}",
                    f"{t_a / t_iv:.1f}",
                    f"{a.alpha:.4f} ± {a.std:.4f}",
                    f"{a.corr_a1:.3f}",
                ]
            )
    table(
        "srivc (from ls) and oe (from srivc), paper example, σ = 0.01; ratios to ls",
        ["N", "ls", "srivc", "iter", "x ls", "oe", "evals", "x ls"],
        rows,
    )
    table(
        "--alpha auto (scan + Brent, srivc inside, GN std); ratio to one srivc fit",
        ["N", "time", "α points", "x srivc", "α̂ ± std", "corr(α,a1)"],
        alpha_rows,
    )


@section("report")
def bench_report(quick):
    """`fid report`: the three writers on a run of 1e4 / 1e5 samples."""
    import tempfile

    from fid.io import read_run
    from fid.pipeline import fit_run, simulate_run
    from fid.report import write_reports, write_run
    from fid.spec import build_spec
    from fid.types import Signals, Source

    spec = build_spec(ROOT / "pipelines" / "paper-example-1.toml")
    rows = []
    for N in [10**4] if quick else [10**4, 10**5]:
        c = simulate_run(
            num=[1, 2], den=[1, 5, 10], alpha=0.6, duration=(N - 1) * 0.01, noise_std=0.01
        ).columns
        sig = Signals(
            t=c["t"],
            u=c["u"],
            y=c["y"],
            names={"t": "t", "u": "u", "y": "y"},
            source=Source("bench", "0" * 64, "memory"),
            dt=0.01,
        )
        with tempfile.TemporaryDirectory() as d:
            run = f"{d}/run"
            write_run(run, fit_run(sig, spec), force=True, version="bench")
            doc, cols = read_run(run)
            times = []
            for kind in ("rrd", "mcap", "html"):
                kw = {k: None for k in ("rrd", "mcap", "html")}
                kw[kind] = f"{run}/report.{kind}"
                times.append(
                    median_time(
                        lambda kw=kw, run=run, doc=doc, cols=cols: write_reports(
                            run, doc, cols, force=True, **kw
                        ),
                        1,
                    )
                )
        rows.append([f"{N:.0e}", *[fmt_s(t) for t in times]])
    table("fid report (one run each)", ["N", ".rrd", ".mcap", ".html"], rows)


@section("mcap")
def bench_mcap(quick):
    """MCAP loading: the pure-Python reader (reference) against rerun's Rust reader, same file,
    same arrays (checked here), JSON and ROS 2 logs written by fid simulate."""
    import os
    import tempfile

    from fid.io import load_mcap
    from fid.pipeline import simulate_run
    from fid.report import write_signals_mcap

    N = 10**5 if quick else 5 * 10**5
    cols = simulate_run(
        num=[1, 2], den=[1, 5, 10], alpha=0.6, duration=(N - 1) * 0.01, noise_std=0.01
    ).columns
    rows = []
    with tempfile.TemporaryDirectory() as d:
        for enc in ("json", "ros2"):
            path = os.path.join(d, f"log_{enc}.mcap")
            write_signals_mcap(path, cols, encoding=enc, force=True)
            out = {}
            times = {}
            for reader in ("python", "rerun"):
                load_mcap(path, u="/u", y="/y", reader=reader)  # warm (imports, JIT caches)
                times[reader] = median_time(
                    lambda r=reader, p=path, out=out: out.__setitem__(
                        r, load_mcap(p, u="/u", y="/y", reader=r)
                    ),
                    3,
                )
            same = all(
                np.array_equal(
                    np.asarray(getattr(out["python"], k)), np.asarray(getattr(out["rerun"], k))
                )
                for k in "tuy"
            )
            decoded = 2 * N  # the two selected topics
            rows.append(
                [
                    enc,
                    f"{N:.0e}",
                    f"{os.path.getsize(path) / 1e6:.1f} MB",
                    fmt_s(times["python"]),
                    f"{decoded / times['python']:.3g}/s",
                    fmt_s(times["rerun"]),
                    f"{decoded / times['rerun']:.3g}/s",
                    f"{times['python'] / times['rerun']:.1f}x",
                    "identical" if same else "DIFFERENT",
                ]
            )
    table(
        "MCAP load (u and y on two topics, N samples each)",
        ["encoding", "N", "file", "python", "msg/s", "rerun", "msg/s", "speed-up", "arrays"],
        rows,
    )


@section("cli")
def bench_cli(quick):
    """Start-up: `fid --help` (must stay under 0.5 s; heavy modules are imported lazily)."""
    fid = ROOT / ".venv" / "bin" / "fid"
    cmd = [str(fid)] if fid.exists() else [sys.executable, "-m", "fid"]
    t = median_time(lambda: subprocess.run([*cmd, "--help"], capture_output=True, check=True), 7)
    base = median_time(lambda: subprocess.run([sys.executable, "-c", "pass"], check=True), 7)
    table("start-up", ["command", "median", "bare python"], [["fid --help", fmt_s(t), fmt_s(base)]])


def _direct_kernels():
    """Context: rational_response evaluates every kernel point by point (the pre-interpolation
    path), for the before/after comparison."""
    import contextlib

    from fid.fractional import _kernels

    @contextlib.contextmanager
    def ctx():
        old = _kernels._INTERP_MIN
        _kernels._INTERP_MIN = 1 << 62
        try:
            yield
        finally:
            _kernels._INTERP_MIN = old

    return ctx()


@section("kernels")
def bench_kernels(quick):
    """Mittag-Leffler kernels per α: a FilterBank's step + hat kernels (the paper's F, complex
    poles of λ² + 5λ + 10) point by point (Garrappa / series / asymptotic) against the log-t
    interpolation, and one FFT convolution of the same length as the baseline."""
    from fid.fractional import FilterBank, causal_convolve, powers

    N = 10**5
    x = np.random.default_rng(0).standard_normal(N)
    k = np.random.default_rng(1).standard_normal((N, 2))
    fft = median_time(lambda: causal_convolve(x, k), 5)
    rows = []
    for alpha in (0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0):
        out = {}

        def build(alpha=alpha, out=out, key="interp"):
            b = FilterBank(powers(1, 3), [1, 5, 10], alpha, 0.01, N)
            out[key] = np.hstack([b.step, b.hat])

        t_i = median_time(build, 3)
        with _direct_kernels():
            t_d = median_time(lambda b=build: b(key="direct"), 1 if quick else 3)
        d, i = out["direct"], out["interp"]
        err = float(np.max(np.abs(i - d)) / np.max(np.abs(d)))
        rows.append(
            [
                f"{alpha:.1f}",
                fmt_s(t_d),
                fmt_s(t_i),
                f"{t_d / t_i:.0f}x",
                f"{t_d / fft:.0f}",
                f"{t_i / fft:.1f}",
                f"{err:.1e}",
            ]
        )
    table(
        f"ML kernels, step + hat of a 2-root filter, N = {N:.0e}; one FFT convolution "
        f"(N, 2 kernels) = {fmt_s(fft)}",
        ["α", "point by point", "log-t interp", "speed-up", "x FFT before", "x FFT after", "diff"],
        rows,
    )


def _paper_grid(N, noise_std=0.01):
    from fid.pipeline import simulate_run
    from fid.prefilter import make_grid
    from fid.types import Signals, Source

    c = simulate_run(
        num=[1, 2], den=[1, 5, 10], alpha=0.6, duration=(N - 1) * 0.01, noise_std=noise_std
    ).columns
    sig = Signals(c["t"], c["u"], c["y"], {}, Source("bench", "", "memory"), 0.01)
    return make_grid(sig, "zoh")


@section("search")
def bench_search(quick):
    """--alpha auto against one srivc fit (from ls) on the same data, measured in the same run;
    imports warmed first (scipy.signal is imported by the default prefilter)."""
    import scipy.optimize  # noqa: F401
    import scipy.signal  # noqa: F401

    from fid.estimate import least_squares, srivc
    from fid.prefilter import prefilter
    from fid.search import search_alpha
    from fid.types import FilterSpec, ModelStructure

    st = ModelStructure(0.6, 2, 2)
    rows = []
    for N in [10**4] if quick else [10**4, 10**5]:
        g = _paper_grid(N)
        ls = least_squares(prefilter(g, st, FilterSpec("svf", coefficients=(4.0, 4.0))))
        t_iv = median_time(lambda g=g, ls=ls: srivc(g, st, ls.a, ls.b), 3)
        box = {}
        t_a = median_time(lambda g=g, box=box: box.update(a=search_alpha(g, 2, 2)), 1)
        a = box["a"]
        rows.append(
            [
                f"{N:.0e}",
                fmt_s(t_iv),
                fmt_s(t_a),
                f"{t_a / t_iv:.1f}",
                f"{len(a.profile)}",
                f"{a.alpha:.4f} ± {a.std:.4f}",
            ]
        )
    table(
        "--alpha auto vs one srivc fit (paper example, σ = 0.01)",
        ["N", "srivc", "search", "x srivc", "α points", "α̂ ± std"],
        rows,
    )


def _run_process(cmd):
    """Wall time and peak RSS (MB) of one child process."""
    import os

    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode not in (0,):
        raise RuntimeError(f"{cmd[:3]} failed: {proc.stderr.read().decode()[-300:]}")
    return wall, usage.ru_maxrss / 1024


def _fid_cmd():
    fid = ROOT / ".venv" / "bin" / "fid"
    return [str(fid)] if fid.exists() else [sys.executable, "-m", "fid"]


def _paper_log(d, N):
    path = f"{d}/paper_{N}.parquet"
    subprocess.run(
        [
            *_fid_cmd(),
            *("simulate", "-o", path, "--num", "1,2", "--den", "1,5,10", "--alpha", "0.6"),
            *("--x0", "0.01,0.01", "--duration", f"{(N - 1) * 0.01:.2f}", "--noise-std", "0.01"),
        ],
        check=True,
        capture_output=True,
    )
    return path


@section("fit-process")
def bench_fit_process(quick):
    """`fid fit` as a whole process (start-up, load, fit, write) with the paper's methods and
    both observers; baseline: a process that only imports fid's pipeline and loads the log."""
    import tempfile

    rows = []
    with tempfile.TemporaryDirectory() as d:
        for N in [10**5] if quick else [10**5, 10**6]:
            path = _paper_log(d, N)
            base = [
                sys.executable,
                "-c",
                f"import fid.pipeline, fid.io; fid.io.load({path!r})",
            ]
            t_base = statistics.median(_run_process(base)[0] for _ in range(3))
            fit = [
                *_fid_cmd(),
                *("fit", path, "-o", f"{d}/run", "--force", "--alpha", "0.6", "--n", "2"),
                *("--m", "2", "--prefilter", "svf:4,4", "--method", "ls,nc-ls,rls"),
                *("--ao", "6,8"),
            ]
            runs = [_run_process(fit) for _ in range(1 if N >= 10**6 else 3)]
            t = statistics.median(r[0] for r in runs)
            rows.append([f"{N:.0e}", fmt_s(t), fmt_s(t_base), f"{t / t_base:.1f}"])
    table(
        "fid fit process, paper pipeline (ls, nc-ls, rls, both observers)",
        ["N", "wall", "import + load", "x baseline"],
        rows,
    )


@section("memory")
def bench_memory(quick):
    """Peak RSS of `fid fit` with all five methods per N, against a process that imports fid's
    pipeline and loads the same log (the base), and the bytes per sample above it."""
    import tempfile

    rows, prev = [], None
    with tempfile.TemporaryDirectory() as d:
        for N in [10**4, 10**5] if quick else [10**4, 10**5, 10**6]:
            path = _paper_log(d, N)
            _, base = _run_process(
                [sys.executable, "-c", f"import fid.pipeline, fid.io; fid.io.load({path!r})"]
            )
            fit = [
                *_fid_cmd(),
                *("fit", path, "-o", f"{d}/run", "--force", "--alpha", "0.6", "--n", "2"),
                *("--m", "2"),
            ]
            wall, peak = _run_process(fit)
            growth = f"{peak / prev:.2f}" if prev else "-"
            prev = peak
            rows.append(
                [
                    f"{N:.0e}",
                    f"{peak:.0f} MB",
                    growth,
                    f"{base:.0f} MB",
                    f"{(peak - base) * 2**20 / N:.0f} B",
                    fmt_s(wall),
                ]
            )
    table(
        "peak RSS, fid fit with all five methods (paper example, σ = 0.01)",
        ["N", "peak RSS", "x per decade", "base", "per sample", "wall"],
        rows,
    )


def main():
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--only", nargs="*", choices=sorted(SECTIONS))
    p.add_argument("--quick", action="store_true", help="smaller sizes (a smoke run)")
    a = p.parse_args()
    import os

    print(
        f"fid benchmarks — {os.cpu_count()} cores, numpy {np.__version__}, python "
        f"{sys.version.split()[0]}"
    )
    for name in a.only or SECTIONS:
        SECTIONS[name](a.quick)


if __name__ == "__main__":
    main()
