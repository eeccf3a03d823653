"""fid benchmarks: `make bench` prints one table per section.

Every time is the median of repeated runs in this process; baselines are measured in the same
run, so ratios are meaningful on any machine. Nothing here is asserted — tests check correctness,
this measures speed.

    python benchmarks/run.py [--only SECTION ...] [--quick] [--markdown FILE]

``--markdown FILE`` also writes every table as Markdown, headed by the date, the commit and the
machine's load: ``make bench`` writes docs/performance-figures.md, the one place for fid's
current figures (docs/performance.md explains them).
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
#: every table printed in this run, as (section, title, header, rows), for --markdown
TABLES: list[tuple[str, str, list, list]] = []
_CURRENT = [""]  # the section running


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


def median_times(fn, repeats):
    """(median wall time, median CPU time) of ``fn``; CPU is this process's user + system time,
    all threads (the FFTs use both cores), steadier than wall time on a shared machine."""
    walls, cpus = [], []
    for _ in range(repeats):
        c0, t0 = time.process_time(), time.perf_counter()
        fn()
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    return statistics.median(walls), statistics.median(cpus)


def load_note():
    import os

    return f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores"


def table(title, header, rows):
    TABLES.append(
        (_CURRENT[0], title, [str(h) for h in header], [[str(c) for c in r] for r in rows])
    )
    widths = [max(len(str(h)), *(len(str(r[i])) for r in rows)) for i, h in enumerate(header)]
    print(f"\n{title}")
    print("  ".join(str(h).rjust(w) for h, w in zip(header, widths, strict=True)))
    print("  ".join("-" * w for w in widths))
    for r in rows:
        print("  ".join(str(c).rjust(w) for c, w in zip(r, widths, strict=True)))


def fmt_s(x):
    return f"{x:.3g} s" if x >= 0.01 else f"{x * 1e3:.3g} ms"


def _paper_signals(N, noise_std=0.01, x0=None):
    """The paper's plant simulated over N samples (dt = 0.01 s, multisine input) as Signals."""
    from fid.pipeline import simulate_run
    from fid.types import Signals, Source

    c = simulate_run(
        num=[1, 2], den=[1, 5, 10], alpha=0.6, x0=x0, duration=(N - 1) * 0.01,
        noise_std=noise_std,
    ).columns  # fmt: skip
    names = {"t": "t", "u": "u", "y": "y"}
    return Signals(c["t"], c["u"], c["y"], names, Source("bench", "0" * 64, "memory"), 0.01)


def _paper_grid(N, noise_std=0.01):
    from fid.prefilter import make_grid

    return make_grid(_paper_signals(N, noise_std), "zoh")


@section("noise")
def bench_noise(quick):
    """Coloured noise: srivc on it (its extra iterations, and the whiteness test + AR sandwich
    step by itself), RIVC and Box–Jenkins (--noise auto) against srivc and oe on the same data;
    srivc on white noise beside it."""
    from scipy.signal import lfilter

    from fid.estimate import least_squares, output_error, srivc
    from fid.estimate._noise import coloured_covariance
    from fid.prefilter import make_grid, prefilter
    from fid.types import FilterSpec, ModelStructure, Signals

    st = ModelStructure(0.6, 2, 2)
    spec = FilterSpec("svf", coefficients=(4.0, 4.0))
    rows = []
    for N in [10**4, 10**5] if quick else [10**4, 10**5, 10**6]:
        clean = _paper_signals(N, noise_std=0.0)
        rng = np.random.default_rng(0)
        a = np.exp(-0.5 * 0.01)  # white through 0.5/(s + 0.5), ~25 dB
        v = lfilter([1 - a], [1, -a], rng.standard_normal(N))
        v *= np.std(clean.y) / np.std(v) / 10**1.25
        sig = Signals(clean.t, clean.u, clean.y + v, clean.names, clean.source, 0.01)
        g = make_grid(sig, "zoh")
        white = make_grid(_paper_signals(N), "zoh")  # white noise: no sandwich
        reps = 3 if N <= 10**5 else 1
        ls = least_squares(prefilter(g, st, spec))
        lw = least_squares(prefilter(white, st, spec))
        box: dict = {}
        Z = rng.standard_normal((N, st.n_params))  # the step's arrays: (N, p) like srivc's

        def fits(box=box, g=g, white=white, ls=ls, lw=lw, Z=Z):
            return {
                "w": lambda: box.update(w=srivc(white, st, lw.a, lw.b)),
                "c": lambda: box.update(c=srivc(g, st, ls.a, ls.b)),
                "step": lambda: coloured_covariance(Z, Z, box["c"].residuals),
                "r": lambda: box.update(r=srivc(g, st, ls.a, ls.b, noise="auto")),
                "oe": lambda: output_error(g, st, box["c"].a, box["c"].b),
                "bj": lambda: output_error(g, st, box["r"].a, box["r"].b, noise="auto"),
            }

        t_w, t_c, t_s, t_r, t_oe, t_bj = (median_time(f, reps) for f in fits().values())
        rows.append([
            f"{N:.0e}", f"{fmt_s(t_w)} ({box['w'].n_iter})", f"{fmt_s(t_c)} ({box['c'].n_iter})",
            box["c"].covariance, fmt_s(t_s), f"{100 * t_s / t_c:.1f} %", fmt_s(t_r),
            f"{t_r / t_c:.1f}", box["r"].covariance, fmt_s(t_oe), fmt_s(t_bj),
            f"{t_bj / t_oe:.1f}",
        ])  # fmt: skip
    table(
        "coloured noise (paper plant, white through 0.5/(s+0.5) at 25 dB): srivc on white and "
        "on coloured noise (iterations), the coloured-covariance step alone, RIVC and BJ "
        "(--noise auto) against srivc and oe on the same coloured data",
        ["N", "srivc white (it)", "srivc coloured (it)", "its covariance", "cov. step",
         "of srivc", "RIVC", "x srivc", "RIVC covariance", "oe", "BJ", "x oe"],
        rows,
    )  # fmt: skip


@section("joint")
def bench_joint(quick):
    """One model from three logs (fid fit LOG LOG LOG, docs/joint.md) against the three logs
    fitted alone in the same run (its baseline: a joint run fits each log alone first), the
    joint step by itself, and its growth per decade of N."""
    from fid.pipeline import fit_run
    from fid.spec import build_spec
    from fid.types import Signals

    spec = build_spec(alpha=0.6, n=2, m=2, methods="srivc,oe")
    rows, prev = [], None
    for N in [10**3, 10**4] if quick else [10**3, 10**4, 10**5]:
        logs = []
        for k, level in enumerate((0.0, 1.5, -0.7)):  # three runs, three rest levels of y
            s = _paper_signals(N, noise_std=0.01 * (k + 1))
            logs.append(Signals(s.t, s.u, np.asarray(s.y) + level, s.names, s.source, s.dt))
        reps = 3 if N <= 10**4 else 1
        alone = median_time(lambda logs=logs: [fit_run(s, spec) for s in logs], reps)
        box: dict = {}
        both = median_time(lambda logs=logs, box=box: box.update(r=fit_run(logs, spec)), reps)
        step = box["r"].timings["joint"]
        growth = f"{both / prev:.1f}" if prev else "-"
        rows.append([f"{N:.0e}", fmt_s(alone), fmt_s(both), f"{both / alone:.2f}", fmt_s(step),
                     f"{100 * step / both:.0f} %", growth])  # fmt: skip
        prev = both
    table(
        "joint fit: three logs of the paper plant (N samples each, three levels and noise "
        f"levels), α, n, m given, srivc and oe; {load_note()}",
        ["N per log", "3 logs alone", "joint run", "x alone", "joint step", "of the run",
         "x per decade"],
        rows,
    )  # fmt: skip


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
    from fid.pipeline import fit_run
    from fid.spec import build_spec

    spec = build_spec(ROOT / "pipelines" / "paper-example-1.toml")
    sizes = [10**4, 10**5] if quick else [10**4, 10**5, 10**6]
    rows, prev = [], None
    stage_rows = []
    for N in sizes:
        sig = _paper_signals(N, x0=[0.01, 0.01])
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
    from fid.pipeline import search_alpha
    from fid.prefilter import make_grid, prefilter
    from fid.types import FilterSpec, ModelStructure

    st = ModelStructure(0.6, 2, 2)
    spec = FilterSpec("svf", coefficients=(4.0, 4.0))
    rows, alpha_rows = [], []
    for N in [10**4, 10**5] if quick else [10**4, 10**5, 10**6]:
        sig = _paper_signals(N)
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
        "--alpha auto (scan + parabolic refinement, srivc inside, GN std); ratio to one srivc fit",
        ["N", "time", "α points", "x srivc", "α̂ ± std", "corr(α,a1)"],
        alpha_rows,
    )


@section("report")
def bench_report(quick):
    """`fid report`: the three writers on a run of 1e4 / 1e5 samples."""
    import tempfile

    from fid.io import read_run
    from fid.pipeline import fit_run
    from fid.report import write_reports, write_run
    from fid.spec import build_spec

    spec = build_spec(ROOT / "pipelines" / "paper-example-1.toml")
    rows = []
    for N in [10**4] if quick else [10**4, 10**5]:
        sig = _paper_signals(N)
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
    """MCAP writing and loading: fid simulate's writer (one message per sample and topic)
    against Parquet of the same columns, then the pure-Python reader (reference) against
    rerun's Rust reader, same file, same arrays (checked here), JSON and ROS 2 logs."""
    import os
    import tempfile

    from fid.io import load_mcap
    from fid.pipeline import simulate_run
    from fid.report import write_signals_mcap
    from fid.report._tables import write_table

    N = 10**5 if quick else 5 * 10**5
    cols = simulate_run(
        num=[1, 2], den=[1, 5, 10], alpha=0.6, duration=(N - 1) * 0.01, noise_std=0.01
    ).columns
    rows = []
    with tempfile.TemporaryDirectory() as d:
        pq = os.path.join(d, "log.parquet")
        t_pq = median_time(lambda: write_table(pq, cols, force=True), 3)
        for enc in ("json", "ros2"):
            path = os.path.join(d, f"log_{enc}.mcap")
            t_w = median_time(
                lambda p=path, e=enc: write_signals_mcap(p, cols, encoding=e, force=True), 3
            )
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
                    f"{fmt_s(t_w)} ({fmt_s(t_pq)})",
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
        ["encoding", "N", "file", "write (parquet)", "python", "msg/s", "rerun", "msg/s"]
        + ["speed-up", "arrays"],
        rows,
    )


@section("frequency")
def bench_frequency(quick):
    """The frequency-response step (grid, every estimate's G(jω) with its delta-method band,
    the data's Welch estimate) against the whole `fid fit` it is part of (issue 11: ≤ ~10 %)."""
    from fid.frequency import data_response, frequency_grid, model_response
    from fid.pipeline import fit_run
    from fid.spec import build_spec

    spec = build_spec(None, alpha=0.6, n=2, m=2)  # every method, as `fid fit` by default
    rows = []
    for N in [10**4, 10**5]:
        sig = _paper_signals(N)
        recs = []
        t_fit = median_time(
            lambda sig=sig, recs=recs: recs.append(fit_run(sig, spec)), 1 if quick else 3
        )
        rec = recs[-1]

        def step(rec=rec, sig=sig):
            u, y = np.asarray(sig.u), np.asarray(sig.y)
            g = frequency_grid(u, 0.01)
            for r in rec.results.values():
                model_response(r.estimate, g.omega)
            data_response(u, y, 0.01)

        t_f = median_time(step, 5)
        rows.append(
            [
                f"{N:.0e}",
                str(len(rec.results)),
                fmt_s(t_fit),
                fmt_s(t_f),
                f"{100 * t_f / t_fit:.1f} %",
            ]
        )
    table(
        "frequency response + band (5 estimates) vs the fid fit holding it, paper plant",
        ["N", "methods", "fit_run (median)", "frequency step", "share"],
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


def _median_wall_cpu(fn, repeats):
    """(median wall time, median CPU time of this process, all threads) of fn()."""
    walls, cpus = [], []
    for _ in range(repeats):
        w0, c0 = time.perf_counter(), time.process_time()
        fn()
        walls.append(time.perf_counter() - w0)
        cpus.append(time.process_time() - c0)
    return statistics.median(walls), statistics.median(cpus)


@section("report-files")
def bench_report_files(quick):
    """`fid report` at 1e4 / 1e5 samples: each writer's time (median of 3, wall and CPU) and
    file size, their total, against the data itself in the same run: the signals' float64
    bytes, written as Parquet (pyarrow, snappy). CPU time is the steadier figure on a shared
    machine; the targets at 1e5 are report.mcap <= 1.5x its raw float64 payload (one message
    per sample: 8 bytes per field and sample) and all three within ~3 s."""
    import os
    import tempfile

    import pyarrow as pa
    import pyarrow.parquet as pq

    from fid.io import read_run
    from fid.pipeline import fit_run
    from fid.report import write_reports, write_run
    from fid.report._mcap_samples import signal_fields
    from fid.spec import build_spec

    spec = build_spec(ROOT / "pipelines" / "paper-example-1.toml")
    rows = []
    for N in [10**4] if quick else [10**4, 10**5]:
        sig = _paper_signals(N)
        with tempfile.TemporaryDirectory() as d:
            run = f"{d}/run"
            write_run(run, fit_run(sig, spec), force=True, version="bench")
            doc, cols = read_run(run)
            raw = sum(np.asarray(v).nbytes for v in cols.values())
            table_ = pa.table(cols)
            wall, cpu = _median_wall_cpu(
                lambda t=table_, d=d: pq.write_table(t, f"{d}/b.parquet"), 3
            )
            size = os.path.getsize(f"{d}/b.parquet")
            base = [f"{N:.0e}", "parquet (baseline)", fmt_s(wall), fmt_s(cpu)]
            base.append(f"{size / 1e6:.2f} MB (float64: {raw / 1e6:.1f} MB)")
            total_w = total_c = 0.0
            for kind in ("rrd", "mcap", "html"):
                kw = {k: None for k in ("rrd", "mcap", "html")}
                kw[kind] = f"{run}/report.{kind}"
                wall, cpu = _median_wall_cpu(
                    lambda kw=kw, run=run, doc=doc, cols=cols: write_reports(
                        run, doc, cols, force=True, **kw
                    ),
                    3,
                )
                total_w, total_c = total_w + wall, total_c + cpu
                size = os.path.getsize(f"{run}/report.{kind}") / 1e6
                cell = [fmt_s(wall), fmt_s(cpu), f"{size:.2f} MB"]
                if kind == "mcap":  # against /fid/signals' float64 payload
                    payload = 8 * len(signal_fields(doc, cols)) * N / 1e6
                    cell[-1] += f" ({size / payload:.2f}x {payload:.1f} MB of float64)"
                rows.append([f"{N:.0e}", f"report.{kind}", *cell])
            rows.append([f"{N:.0e}", "all three", fmt_s(total_w), fmt_s(total_c), ""])
            rows.append(base)
    table(
        "fid report files: time (median of 3) and size",
        ["N", "file", "wall", "cpu", "size"],
        rows,
    )
    print(f"load average during the run: {os.getloadavg()[0]:.1f} ({os.cpu_count()} cores)")


def _peak_rss(cmd) -> tuple[float, float]:
    """(peak resident set in MB, wall time in s) of one child process (:func:`_measure`)."""
    rss, wall, _ = _measure(cmd)
    return rss, wall


def _measure(cmd) -> tuple[float, float, float]:
    """(peak resident set in MB, wall time in s, CPU time user + system in s) of one child
    process.

    A child forked from this (large) benchmark process inherits its resident high-water mark
    across exec, so its own rusage over-reports; GNU time, a small process, forks the command
    itself and reports the command's peak alone. Without /usr/bin/time the rusage is used (and
    is then a bound from above)."""
    import os
    import shutil

    gnu_time = shutil.which("time") or (
        "/usr/bin/time" if os.path.exists("/usr/bin/time") else None
    )
    t0 = time.perf_counter()
    if gnu_time:
        p = subprocess.run(
            [gnu_time, "-f", "fid-bench-maxrss %M %U %S", *map(str, cmd)],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
        )
        wall = time.perf_counter() - t0
        if p.returncode != 0:
            raise RuntimeError(f"{' '.join(map(str, cmd))} exited {p.returncode}: {p.stderr}")
        line = [ln for ln in p.stderr.splitlines() if ln.startswith("fid-bench-maxrss ")][-1]
        kib, user, sys_ = line.split()[1:4]
        return int(kib) / 1024, wall, float(user) + float(sys_)
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, ru = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    err = proc.stderr.read().decode()
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(map(str, cmd))} exited {proc.returncode}: {err}")
    return ru.ru_maxrss / 1024, wall, ru.ru_utime + ru.ru_stime  # Linux reports KiB


@section("resources")
def bench_resources(quick):
    """Peak memory (RSS) of `fid fit` with all five methods at 1e4/1e5/1e6 samples and of
    `fid inspect` on a 1e6-message MCAP, each in a child process (os.wait4's rusage of that
    child alone). The baseline is `fid --version` (the interpreter and fid's imports)."""
    import tempfile

    fid = ROOT / ".venv" / "bin" / "fid"
    cmd = [str(fid)] if fid.exists() else [sys.executable, "-m", "fid"]
    sim = ["--num", "1,2", "--den", "1,5,10", "--alpha", "0.6", "--noise-std", "0.01"]
    sizes = (10_000, 100_000) if quick else (10_000, 100_000, 1_000_000)
    base, _ = _peak_rss([*cmd, "--version"])
    rows = [["fid --version (baseline)", "-", f"{base:.0f} MB", "-", "-"]]
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        fits = []
        for n in sizes:
            data = d / f"n{n}.parquet"
            dur = (n - 1) * 0.01
            subprocess.run(
                [*cmd, "simulate", "-o", data, *sim, "--duration", f"{dur:.2f}"],
                check=True,
                capture_output=True,
            )
            args = ["fit", data, "-o", d / f"run{n}", "--alpha", "0.6", "--n", "2", "--m", "2"]
            rss, wall = _peak_rss([*cmd, *args, "-q"])
            fits.append((n, rss))
            per = f"{(rss - base) * 1e6 / n:.0f} B" if n >= 100_000 else "-"
            rows.append(["fid fit (5 methods)", f"{n:.0e}", f"{rss:.0f} MB", per, fmt_s(wall)])
        n_msg = 250_000 if not quick else 25_000  # 4 channels: 1e6 messages (1e5 with --quick)
        log = d / "inspect.mcap"
        subprocess.run(
            [*cmd, "simulate", "-o", log, *sim, "--duration", f"{(n_msg - 1) * 0.01:.2f}"],
            check=True,
            capture_output=True,
        )
        rss, wall = _peak_rss([*cmd, "inspect", log])
        rows.append(["fid inspect", f"{4 * n_msg:.0e} msgs", f"{rss:.0f} MB", "-", fmt_s(wall)])
    if len(fits) >= 2:
        (n0, r0), (n1, r1) = fits[0], fits[-1]
        slope = (r1 - r0) * 1e6 / (n1 - n0)
        rows.append([f"fit slope {n0:.0e}→{n1:.0e}", "-", "-", f"{slope:.0f} B", "-"])
    table(
        "resources: peak RSS of one process (B/sample: above the baseline)",
        ["command", "N", "peak RSS", "per sample", "wall"],
        rows,
    )


@section("batch")
def bench_batch(quick):
    """fid batch --workers 2 against a serial `fid fit` loop on the same logs, and the per-log
    overhead of a Dask task against a plain in-process fit."""
    import os
    import shutil
    import tempfile

    from fid import build_spec
    from fid.app.commands import fit_to_dir, simulate_to_file
    from fid.batch import run_batch

    n_logs = 6 if quick else 20
    duration = 200.0 if quick else 1000.0  # N = 4001 or 20001 samples (dt 0.05 s)
    n_samples = int(round(duration / 0.05)) + 1
    fid = ROOT / ".venv" / "bin" / "fid"
    cmd = [str(fid)] if fid.exists() else [sys.executable, "-m", "fid"]
    work = Path(tempfile.mkdtemp(prefix="fid-bench-batch-"))
    try:
        logs = work / "logs"
        logs.mkdir()
        for i in range(n_logs):  # the paper's plant, srivc at known α
            simulate_to_file(
                logs / f"log{i:02d}.csv", num=[1, 2], den=[1, 5, 10], alpha=0.6, dt=0.05,
                duration=duration, noise_std=0.01, seed=i, input="multisine", force=True,
            )  # fmt: skip
        pipe = work / "p.toml"
        pipe.write_text('alpha = 0.6\nn = 2\nm = 2\nmethods = "ls,srivc"\n')
        files = sorted(logs.iterdir())
        load = os.getloadavg()[0]

        def serial_cli():
            for f in files:
                subprocess.run(
                    [*cmd, "fit", str(f), "-o", str(work / "serial" / f.stem), "--pipeline",
                     str(pipe), "--force", "--quiet"],
                    check=True,
                )  # fmt: skip

        (work / "serial").mkdir()
        t_serial = median_time(serial_cli, 1)
        spec = build_spec(pipe)
        fit_times = []

        def serial_lib():
            fit_times.clear()
            for f in files:
                t0 = time.perf_counter()
                fit_to_dir(f, work / "lib" / f.stem, spec, force=True)
                fit_times.append(time.perf_counter() - t0)

        (work / "lib").mkdir()
        serial_lib()  # warm: imports and JIT, as a worker's first log pays them
        t_lib = median_time(serial_lib, 1)

        def batch_cli(workers):
            subprocess.run(
                [*cmd, "batch", str(logs), "-o", str(work / f"b{workers}"), "--pipeline",
                 str(pipe), "--workers", str(workers), "--reports", "none", "--refit", "--quiet"],
                check=True,
            )  # fmt: skip

        t_batch2 = median_time(lambda: batch_cli(2), 1)
        r1 = run_batch([logs], work / "in1", spec, workers=1, reports=None, refit=True)
        load_end = os.getloadavg()[0]
    finally:
        shutil.rmtree(work, ignore_errors=True)
    per_fit = statistics.median(fit_times)
    inside = statistics.median(r["seconds"] - r["fit_seconds"] for r in r1["runs"])
    task_fit = statistics.median(r["fit_seconds"] for r in r1["runs"])
    sched = (r1["seconds"]["tasks"] - sum(r["seconds"] for r in r1["runs"])) / n_logs
    table(
        f"batch: {n_logs} logs (N = {n_samples}, ls+srivc, known α, no reports); load average "
        f"{load:.1f} at the start, {load_end:.1f} at the end ({os.cpu_count()} cores)",
        ["run", "wall", "per log", "vs serial fid fit", "vs in-process loop"],
        [
            ["serial `fid fit` loop (a process per log)", fmt_s(t_serial),
             fmt_s(t_serial / n_logs), "1.00×", f"{t_lib / t_serial:.2f}×"],
            ["in-process fit_to_dir loop (warm)", fmt_s(t_lib), fmt_s(t_lib / n_logs),
             f"{t_serial / t_lib:.2f}×", "1.00×"],
            ["fid batch --workers 1 (in this process)", fmt_s(r1["seconds"]["total"]),
             fmt_s(r1["seconds"]["total"] / n_logs), f"{t_serial / r1['seconds']['total']:.2f}×",
             f"{t_lib / r1['seconds']['total']:.2f}×"],
            ["fid batch --workers 2 (a process: start, cluster, summary)", fmt_s(t_batch2),
             fmt_s(t_batch2 / n_logs), f"{t_serial / t_batch2:.2f}×", f"{t_lib / t_batch2:.2f}×"],
        ],
    )  # fmt: skip
    table(
        "batch: per-log overhead of a Dask task (fid batch --workers 1, in this process)",
        ["quantity", "median"],
        [
            ["plain in-process fit (fit_to_dir, warm)", fmt_s(per_fit)],
            ["the same fit inside the task", fmt_s(task_fit)],
            ["task work around the fit (hash, record, rename)", fmt_s(inside)],
            ["scheduler round-trip per log (tasks wall − Σ task time) / N", fmt_s(sched)],
            ["local cluster start-up (once)", fmt_s(r1["seconds"]["startup"])],
            ["summary + fleet statistics (once)", fmt_s(r1["seconds"]["summary"])],
        ],
    )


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


def _per_point_ml():
    """Context: every Mittag-Leffler value point by point, as before the contour quadrature
    (series near 0, closed form at α = 1, asymptotic expansion, pymittagleffler's Garrappa
    algorithm): fid.fractional._mittag_leffler keeps that path for what the quadrature does not
    cover, and the benchmark routes everything to it."""
    import contextlib

    from fid.fractional import _mittag_leffler

    @contextlib.contextmanager
    def ctx():
        old = _mittag_leffler._contour_applies
        _mittag_leffler._contour_applies = lambda alpha, beta, k: False
        try:
            yield
        finally:
            _mittag_leffler._contour_applies = old

    return ctx()


def _alternate(before, after, repeats):
    """Medians of (wall, CPU) of ``before`` (inside :func:`_per_point_ml`) and ``after``,
    run alternately so that both see the same load."""
    wb, cb, wa, ca = [], [], [], []
    before(), after()  # warm caches and imports
    for _ in range(repeats):
        with _per_point_ml():
            c0, t0 = time.process_time(), time.perf_counter()
            before()
            wb.append(time.perf_counter() - t0)
            cb.append(time.process_time() - c0)
        c0, t0 = time.process_time(), time.perf_counter()
        after()
        wa.append(time.perf_counter() - t0)
        ca.append(time.process_time() - c0)
    med = statistics.median
    return med(wb), med(cb), med(wa), med(ca)


@section("ml")
def bench_ml(quick):
    """Mittag-Leffler kernels, point by point (before) against the contour quadrature (after),
    alternated in the same minutes; and one srivc and one oe fit at N = 1e3 on the paper's
    plant, before and after."""
    from fid.estimate import least_squares, output_error, srivc
    from fid.fractional import FilterBank, powers
    from fid.prefilter import make_grid, prefilter
    from fid.types import FilterSpec, ModelStructure

    with _per_point_ml():  # the per-point path's imports, before anything is timed
        _ = FilterBank(powers(1, 3), [1, 5, 10], 0.6, 0.01, 1000).hat
    rows = []
    for N in [10**3, 10**4] if quick else [10**3, 10**4, 10**5]:
        for alpha in (0.3, 0.6, 0.9, 1.0):

            def build(alpha=alpha, N=N):
                b = FilterBank(powers(1, 3), [1, 5, 10], alpha, 0.01, N)
                return b.step, b.hat

            reps = 7 if N <= 10**4 else 3
            wb, cb, wa, ca = _alternate(build, build, reps)
            rows.append(
                [
                    f"{N:.0e}",
                    f"{alpha:.1f}",
                    f"{fmt_s(wb / 2)} / {fmt_s(cb / 2)}",
                    f"{fmt_s(wa / 2)} / {fmt_s(ca / 2)}",
                    f"{wb / wa:.1f}",
                    f"{cb / ca:.1f}",
                ]
            )
    table(
        "ML kernels per kernel (the step and ramp kernels of the paper's plant, one complex pair "
        f"of λ² + 5λ + 10, halved), wall / CPU; {load_note()}",
        ["N", "α", "before", "after", "x wall", "x CPU"],
        rows,
    )
    sig = _paper_signals(10**3)
    g = make_grid(sig, "zoh")
    st = ModelStructure(0.6, 2, 2)
    ls = least_squares(prefilter(g, st, FilterSpec("svf", coefficients=(4.0, 4.0))))
    iv = srivc(g, st, ls.a, ls.b)
    fit_rows = []
    for name, fit in (
        ("srivc (from ls)", lambda: srivc(g, st, ls.a, ls.b)),
        ("oe (from srivc)", lambda: output_error(g, st, iv.a, iv.b)),
    ):
        wb, cb, wa, ca = _alternate(fit, fit, 3 if quick else 5)
        fit_rows.append(
            [
                name,
                f"{fmt_s(wb)} / {fmt_s(cb)}",
                f"{fmt_s(wa)} / {fmt_s(ca)}",
                f"{wb / wa:.1f}",
                f"{cb / ca:.1f}",
            ]
        )
    table(
        f"one fit at N = 1e3, paper plant (α = 0.6, n = m = 2, σ = 0.01), wall / CPU; "
        f"{load_note()}",
        ["fit", "before", "after", "x wall", "x CPU"],
        fit_rows,
    )


@section("search")
def bench_search(quick):
    """--alpha auto against one srivc fit (from ls) on the same data, measured in the same run;
    imports warmed first (scipy.optimize: the searches' covariance)."""
    import scipy.optimize  # noqa: F401

    from fid.estimate import least_squares, srivc
    from fid.pipeline import search_alpha
    from fid.prefilter import prefilter
    from fid.types import FilterSpec, ModelStructure

    st = ModelStructure(0.6, 2, 2)
    rows = []
    for N in [10**4] if quick else [10**4, 10**5]:
        g = _paper_grid(N)
        ls = least_squares(prefilter(g, st, FilterSpec("svf", coefficients=(4.0, 4.0))))
        t_iv, c_iv = median_times(lambda g=g, ls=ls: srivc(g, st, ls.a, ls.b), 3)
        box = {}
        t_a, c_a = median_times(lambda g=g, box=box: box.update(a=search_alpha(g, 2, 2)), 1)
        a = box["a"]
        rows.append(
            [
                f"{N:.0e}",
                f"{fmt_s(t_iv)} / {fmt_s(c_iv)}",
                f"{fmt_s(t_a)} / {fmt_s(c_a)}",
                f"{t_a / t_iv:.1f}",
                f"{c_a / c_iv:.1f}",
                f"{len(a.profile)}",
                f"{a.alpha:.4f} ± {a.std:.4f}",
            ]
        )
    table(
        f"--alpha auto vs one srivc fit (paper example, σ = 0.01); wall / CPU; {load_note()}",
        ["N", "srivc", "search", "x srivc", "x srivc CPU", "α points", "α̂ ± std"],
        rows,
    )
    _bench_delay_search(quick)


def _bench_delay_search(quick):
    """--delay auto (α given) against one srivc fit with τ known, on the same delayed record
    (the paper's plant with τ = 0.37 s, σ = 0.01), measured in the same run; imports warmed
    first (scipy.optimize: oe)."""
    import scipy.optimize  # noqa: F401

    from fid.estimate import least_squares, srivc
    from fid.pipeline.simulate import simulate_run
    from fid.prefilter import make_grid, prefilter
    from fid.search.delay import best_lag, default_max_delay, search_delay
    from fid.types import FilterSpec, ModelStructure, Signals, Source

    st, tau = ModelStructure(0.6, 2, 2), 0.37
    rows = []
    for N in [10**4] if quick else [10**4, 10**5]:
        c = simulate_run(
            num=[1, 2], den=[1, 5, 10], alpha=0.6, duration=(N - 1) * 0.01, noise_std=0.01,
            delay=tau,
        ).columns  # fmt: skip
        sig = Signals(c["t"], c["u"], c["y"], {"t": "t", "u": "u", "y": "y"},
                      Source("bench", "0" * 64, "memory"), 0.01)  # fmt: skip
        g = make_grid(sig, "zoh")
        gk = g.with_delay(tau)
        ls = least_squares(prefilter(gk, st, FilterSpec("svf", coefficients=(4.0, 4.0))))
        t_iv = median_time(lambda gk=gk, ls=ls: srivc(gk, st, ls.a, ls.b), 3)
        box = {}
        md = default_max_delay(g)

        def run(g=g, box=box, md=md):
            lag = best_lag(g, [st], prefilter="auto", ic=False, max_delay=md)
            box["d"] = search_delay(g, 2, 2, 0.6, lag=lag, max_delay=md)

        t_d = median_time(run, 1)
        d = box["d"]
        rows.append(
            [
                f"{N:.0e}",
                fmt_s(t_iv),
                fmt_s(t_d),
                f"{t_d / t_iv:.1f}",
                f"{len(d.profile)}",
                f"{md:g} s",
                f"{d.delay:.5f} ± {d.std:.2g}",
            ]
        )
    table(
        "--delay auto (α given) vs one srivc fit with τ known (paper plant, τ = 0.37 s, σ = 0.01)",
        ["N", "srivc", "search", "x srivc", "τ points", "max delay", "τ̂ ± std"],
        rows,
    )


def _run_process(cmd):
    """Wall time, peak RSS (MB) and CPU time (user + system) of one child process (see
    :func:`_measure`)."""
    rss, wall, cpu = _measure(cmd)
    return wall, rss, cpu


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
            base_runs = [_run_process(base) for _ in range(3)]
            t_base = statistics.median(r[0] for r in base_runs)
            c_base = statistics.median(r[2] for r in base_runs)
            fit = [
                *_fid_cmd(),
                *("fit", path, "-o", f"{d}/run", "--force", "--alpha", "0.6", "--n", "2"),
                *("--m", "2", "--prefilter", "svf:4,4", "--method", "ls,nc-ls,rls"),
                *("--ao", "6,8"),
            ]
            runs = [_run_process(fit) for _ in range(3)]  # the median of three, also at 1e6
            t = statistics.median(r[0] for r in runs)
            c = statistics.median(r[2] for r in runs)
            rss = statistics.median(r[1] for r in runs)
            rows.append(
                [
                    f"{N:.0e}",
                    fmt_s(t),
                    fmt_s(c),
                    f"{rss:.0f} MB",
                    f"{fmt_s(t_base)} / {fmt_s(c_base)}",
                    f"{t / t_base:.1f}",
                    f"{c / c_base:.1f}",
                ]
            )
    table(
        "fid fit process, paper pipeline (ls, nc-ls, rls, both observers); CPU = user + system "
        f"(both cores); {load_note()}",
        ["N", "wall", "CPU", "peak RSS", "import + load (wall / CPU)", "x base", "x base CPU"],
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
            _, base, _ = _run_process(
                [sys.executable, "-c", f"import fid.pipeline, fid.io; fid.io.load({path!r})"]
            )
            fit = [
                *_fid_cmd(),
                *("fit", path, "-o", f"{d}/run", "--force", "--alpha", "0.6", "--n", "2"),
                *("--m", "2"),
            ]
            wall, peak, _ = _run_process(fit)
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


@section("initial-state")
def bench_initial_state(quick):
    """``--ic auto`` (the default) against ``--ic off`` and ``on``: what deciding x(0) costs."""
    from fid.pipeline import fit_run
    from fid.spec import build_spec

    sizes = [10**4] if quick else [10**4, 10**5]
    rows = []
    for label, x0 in (("at rest", None), ("x(0) = [1, -1]", [1.0, -1.0])):
        for N in sizes:
            sig = _paper_signals(N, x0=x0)
            for what, kw in (("α given", dict(alpha=0.6)), ("α auto", dict(alpha="auto"))):
                if what == "α auto" and N > 10**4 and quick:
                    continue
                reps = 5 if N <= 10**4 else 1
                t, kept = {}, None
                for ic in ("off", "on", "auto"):
                    spec = build_spec(n=2, m=2, methods="ls,srivc,oe", ic=ic, **kw)
                    recs: list = []
                    t[ic] = median_time(lambda s=sig, sp=spec, r=recs: r.append(fit_run(s, sp)),
                                        reps)  # fmt: skip
                    if ic == "auto":
                        kept = recs[-1].initial_state.estimated
                rows.append([label, f"{N:.0e}", what, fmt_s(t["off"]), fmt_s(t["on"]),
                             fmt_s(t["auto"]), f"{t['auto'] / t['off']:.2f}",
                             "on" if kept else "off"])  # fmt: skip
    table(
        "fid fit ls,srivc,oe (paper plant, σ = 0.01): --ic off / on / auto, median wall",
        ["log", "N", "α", "off", "on", "auto", "auto/off", "auto chose"],
        rows,
    )


@section("inputs")
def bench_inputs(quick):
    """Several inputs: srivc and oe with 1, 2 and 3 inputs through one denominator (N = 1e5),
    per fit and per iteration; the cost should grow linearly with the inputs (each input is
    filtered once per iteration), ratios against the one-input fit of this run."""
    from fid.estimate import least_squares, output_error, srivc
    from fid.excitation import excitation
    from fid.fractional import CommensurateTF, simulate
    from fid.prefilter import make_grid, prefilter
    from fid.types import FilterSpec, ModelStructure, Signals, Source

    N = 2 * 10**4 if quick else 10**5
    dt, alpha, den = 0.01, 0.7, [1.0, 3.0, 2.5]
    nums = [[1.0, 2.0], [0.5], [1.0, -0.5]]
    t = dt * np.arange(N)
    wb = CommensurateTF(nums[0], den, alpha).bandwidth()
    us = [excitation(k, t, wb, seed=i) for i, k in enumerate(("prbs", "multisine", "chirp"))]
    hows = ["zoh", "foh", "zoh"]
    spec = FilterSpec("svf", omega=2.0)
    rows, base = [], None
    for k in (1, 2, 3):
        y = sum(
            simulate(CommensurateTF(nums[i], den, alpha), us[i], dt, intersample=hows[i]).y
            for i in range(k)
        )
        y = y + 0.01 * np.random.default_rng(0).standard_normal(N)
        sig = Signals(
            t=t, u=tuple(us[:k]), y=y, names={"t": "t", "u": "u1", "y": "y"},
            source=Source("bench", "", "csv"), dt=dt,
            input_names=tuple(f"u{i + 1}" for i in range(k)),
        )  # fmt: skip
        g = make_grid(sig, ",".join(hows[:k]))
        st = ModelStructure(alpha, 2, (2, *(len(b) for b in nums[1:k])))
        box: dict = {}

        def run_ls(g=g, st=st, box=box):
            box["ls"] = least_squares(prefilter(g, st, spec))

        def run_iv(g=g, st=st, box=box):
            box["iv"] = srivc(g, st, box["ls"].a, box["ls"].b_all)

        def run_oe(g=g, st=st, box=box):
            box["oe"] = output_error(g, st, box["iv"].a, box["iv"].b_all)

        t_ls, t_iv, t_oe = median_time(run_ls, 5), median_time(run_iv, 5), median_time(run_oe, 3)
        per_iv, per_oe = t_iv / box["iv"].n_iter, t_oe / box["oe"].n_iter
        base = base or (t_ls, per_iv, per_oe)
        rows.append(
            [
                k,
                fmt_s(t_ls),
                f"{t_ls / base[0]:.2f}",
                fmt_s(t_iv),
                box["iv"].n_iter,
                f"{per_iv / base[1]:.2f}",
                fmt_s(t_oe),
                box["oe"].n_iter,
                f"{per_oe / base[2]:.2f}",
            ]
        )
    table(
        f"several inputs, N = {N:.0e}: ls, srivc, oe; 'x 1' = time (per iteration for srivc "
        "and oe) against one input",
        ["inputs", "ls", "x 1", "srivc", "iter", "x 1 /iter", "oe", "evals", "x 1 /eval"],
        rows,
    )


@section("real-logs")
def bench_real_logs(quick):
    """Automatic fit on real logs: wall time of fid's fully automatic command as a whole
    process (``--alpha auto --n auto --m auto``, ``--delay auto`` where a dead time is
    plausible, validated on the log's validation part) against the integer-order reference
    (ARX → OE, orders by BIC) on the same data, one run each (a fid run is seconds to minutes);
    benchmarks/real_logs.py is the same with the fit figures (``make bench-accuracy
    ACCURACY_ARGS=--real``)."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from real_logs import LOGS, run_fid, run_reference

    timeout = 120.0 if quick else 300.0
    rows = []
    for log in LOGS[:1] if quick else LOGS:
        f = run_fid(log, timeout)
        ref = run_reference(log)
        status = "timeout" if f["exit"] is None else f"exit {f['exit']}"
        n4 = ref.get("n4sid")
        rows.append(
            [
                log.name,
                f"{log.n_est}/{log.n_val}",
                status,
                fmt_s(f["seconds"]),
                fmt_s(ref["seconds"]),
                f"{f['seconds'] / ref['seconds']:.0f}",
                fmt_s(n4["seconds"]) if n4 else "-",
            ]
        )
    table(
        f"automatic fit on real logs: fid fit (whole process, limit {timeout:g} s) vs the "
        f"integer-order reference (in process); {load_note()}",
        ["log", "N est/val", "fid", "fid wall", "ARX→OE wall", "x ref", "N4SID wall"],
        rows,
    )


def main():
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--only", nargs="*", choices=sorted(SECTIONS))
    p.add_argument("--quick", action="store_true", help="smaller sizes (a smoke run)")
    p.add_argument("--markdown", type=Path, help="also write every table to this Markdown file")
    a = p.parse_args()
    import os

    machine = f"{os.cpu_count()} cores, numpy {np.__version__}, python {sys.version.split()[0]}"
    print(f"fid benchmarks — {machine}")
    started = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    load0 = os.getloadavg()[0]
    for name in a.only or SECTIONS:
        _CURRENT[0] = name
        SECTIONS[name](a.quick)
    if a.markdown is not None:
        write_markdown(a.markdown, machine, started, load0, a.quick)


def write_markdown(path: Path, machine: str, started: str, load0: float, quick: bool) -> None:
    """Every table of this run as Markdown, with when, where and on what it was measured."""
    import os

    commit = subprocess.run(
        ["git", "-C", str(ROOT), "describe", "--always", "--dirty"],
        capture_output=True, text=True, check=False,
    ).stdout.strip() or "unknown"  # fmt: skip
    lines = [
        "# Performance figures (generated by `make bench`)",
        "",
        "Written by `benchmarks/run.py --markdown` — do not edit: run `make bench` to renew it.",
        "Every time is a median of repeated runs, each beside a baseline measured in the same run,",
        "so its ratio holds on another machine; absolute times vary ±30 % with the load. What the",
        "figures mean and why they are what they are: [performance.md](performance.md).",
        "",
        f"- measured {started}, commit `{commit}`{' (--quick: smaller sizes)' if quick else ''}",
        f"- {machine}; load average {load0:.1f} at the start, {os.getloadavg()[0]:.1f} at the end",
    ]
    section = None
    for name, title, header, rows in TABLES:
        if name != section:
            lines += ["", f"## {name}"]
            section = name
        lines += ["", f"**{title.strip()}**", ""]
        lines.append("| " + " | ".join(h.replace("|", "\\|") for h in header) + " |")
        lines.append("|" + "---|" * len(header))
        for r in rows:
            lines.append("| " + " | ".join(c.replace("|", "\\|") for c in r) + " |")
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text("\n".join(lines) + "\n")
    tmp.replace(path)
    print(f"\nwrote {path}")


if __name__ == "__main__":
    main()
