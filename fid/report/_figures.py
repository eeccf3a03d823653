"""The report's figures (matplotlib, rendered to base64 PNG): time panels, parameter
convergence, residual correlations and the α profile."""

from __future__ import annotations

import base64
import io
from typing import TYPE_CHECKING

import numpy as np

from ._doc import (
    SEARCHES,
    contribution_series,
    extra_input_series,
    input_names,
    param_key,
    param_rows,
    recursive_method,
    residual_summary,
    search_info,
    tested_input,
)

if TYPE_CHECKING:
    from ..record import FitRecord

__all__ = [
    "alpha_panel",
    "parse_zoom",
    "png",
    "profile_panel",
    "residual_panel",
    "split_time",
    "time_panels",
    "zoom_window",
]

DPI = 110  # CSS pixels per inch of a figure: a 10-inch figure is 1100 px wide on the page
SCALE = 2  # PNGs are rendered at SCALE × DPI, sharp on high-density screens


def _columns(fig, share: float = 1.0) -> int:
    """An upper bound on the pixel columns of an axes that takes ``share`` of the figure's
    width, in the PNG (SCALE × DPI): the whole width, margins not subtracted, so that the
    envelope is never coarser than a pixel."""
    return max(1, int(np.ceil(fig.get_figwidth() * DPI * SCALE * share)))


def _column_starts(t: np.ndarray, columns: int) -> np.ndarray:
    """Index of the first sample of each non-empty one of ``columns`` equal spans of t."""
    edges = np.linspace(t[0], t[-1], columns + 1)
    start = np.searchsorted(t, edges[:-1], side="left")  # t is sorted
    return start[start < np.r_[start[1:], t.size]]


def m4(t, y, columns: int) -> np.ndarray:
    """The indices of the first, last, minimum and maximum sample of each pixel column, in
    time order (M4, Jugel et al. 2014, "M4: a visualization-oriented time series data
    aggregation", PVLDB 7(10)): a line through them draws the pixels of the line through all
    samples (a continuous line covers each column from its min to its max, and enters and
    leaves it at the first and last sample)."""
    starts = _column_starts(t, columns)
    ends = np.r_[starts[1:], t.size]
    counts = ends - starts
    keep = [starts, ends - 1]
    for extreme in (np.fmin, np.fmax):  # fmin/fmax skip NaN
        value = np.repeat(extreme.reduceat(y, starts), counts)
        hits = np.flatnonzero(y == value)  # never for a column of NaN only
        first = np.searchsorted(hits, starts)
        ok = first < hits.size
        at = hits[first[ok]]
        keep.append(at[at < ends[ok]])
    return np.unique(np.concatenate(keep))


def band(t, y, columns: int):
    """(tc, lo, hi): each pixel column's centre, minimum and maximum (NaN skipped; columns
    without a finite sample dropped)."""
    starts = _column_starts(t, columns)
    lo = np.fmin.reduceat(y, starts)
    hi = np.fmax.reduceat(y, starts)
    ends = np.r_[starts[1:], t.size] - 1
    tc = 0.5 * (t[starts] + t[ends])
    ok = np.isfinite(lo) & np.isfinite(hi)
    return tc[ok], lo[ok], hi[ok]


def trace(ax, t, y, style: str, *, columns: int, label=None, color=None, lw: float = 1.0):
    """Draw ``y(t)`` as ``ax.plot(t, y, style)`` would, at a fraction of the cost when there
    are more than 4 samples per pixel column.

    A smooth series (a column's span is about the step to the next column) or a dashed one
    is drawn through its M4 samples (:func:`m4`), pixel for pixel the full line. A noisy
    solid one is drawn as the filled min–max band of its columns with the edge stroked at
    ``lw``: the pixels a continuous line of width lw covers in each column (from the min to
    the max, widened by lw/2), for half the time of drawing its zigzag.
    ``tests/report/test_figures_envelope.py`` compares the PNGs with the full line's.
    """
    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    if t.size <= 4 * columns or not t[-1] > t[0]:
        return ax.plot(t, y, style, label=label, color=color, lw=lw)[0]
    (line,) = ax.plot([], [], style, label=label, color=color, lw=lw)
    tc, lo, hi = band(t, y, columns)
    # noise fills its columns: their spans dwarf the steps between neighbouring columns; a
    # smooth series' span is its step (a band would draw it as thick as one step)
    steps = np.abs(np.diff(0.5 * (lo + hi)))
    noisy = steps.size > 0 and float(np.median(hi - lo)) > 3 * float(np.median(steps))
    if line.get_linestyle() == "-" and noisy:
        c = line.get_color()
        ax.fill_between(tc, lo, hi, facecolor=c, edgecolor=c, lw=lw, zorder=line.get_zorder())
    else:
        keep = m4(t, y, columns)
        line.set_data(t[keep], y[keep])
        # set_data does not touch the axes' data limits (plot() had added an empty line):
        # without this the axes autoscale to ±0.05 around 0, as if the line were not there
        pts = np.column_stack([t[keep], y[keep]])
        ax.update_datalim(pts[np.isfinite(pts).all(axis=1)])
        ax.autoscale_view()
    return line


def png(fig) -> tuple[str, int]:
    """The figure as base64 PNG at SCALE × DPI, and its width in CSS pixels (the page shows it
    at that width: 2 image pixels per CSS pixel).

    Drawn by Agg as ``savefig`` does, and encoded as RGB (the figures are opaque) at zlib
    level 3: 40 % less encoding time than matplotlib's RGBA at level 6, for a page about
    10 % larger.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from PIL import Image

    # every figure is tight_layout-ed already: bbox_inches="tight" would draw it twice
    dpi = fig.get_dpi()
    canvas = fig.canvas if isinstance(fig.canvas, FigureCanvasAgg) else FigureCanvasAgg(fig)
    try:
        fig.set_dpi(DPI * SCALE)
        canvas.draw()
        rgba = np.asarray(canvas.buffer_rgba())
    finally:
        fig.set_dpi(dpi)
    buf = io.BytesIO()
    Image.fromarray(rgba[..., :3]).save(buf, format="png", compress_level=3)
    width = rgba.shape[1]
    return base64.b64encode(buf.getvalue()).decode(), max(1, round(width / SCALE))


def parse_zoom(text: str) -> tuple[float, float]:
    """``--zoom START:END`` (seconds on the plots' time axis, from the log's start) as a pair.

    Raises
    ------
    SpecError
        Not two finite numbers with START < END.
    """
    import math

    from ..errors import SpecError, printable

    parts = str(text).split(":")
    try:
        if len(parts) != 2:
            raise ValueError
        lo, hi = float(parts[0]), float(parts[1])
    except ValueError:
        raise SpecError(
            f"--zoom must be START:END in seconds (e.g. 90:100), got '{printable(str(text))}'"
        ) from None
    if not (math.isfinite(lo) and math.isfinite(hi)) or not lo < hi:
        raise SpecError(f"--zoom START:END needs finite START < END, got {lo:g}:{hi:g}")
    return lo, hi


def zoom_window(
    doc: FitRecord, t: np.ndarray, span: tuple[float, float] | None = None
) -> tuple[float, float] | None:
    """The zoomed window of the time panels.

    ``span`` (``fid report --zoom START:END``) when given: it must hold 2 samples or more.
    Otherwise the last few time constants of the record: [t_end − 25 τ, t_end], τ =
    |λ|^(−1/α) of the slowest root λ of the selected model's denominator in s^α (at least 50
    samples, at most a fifth of the record); None when the record is short enough to read
    whole.

    Raises
    ------
    SpecError
        ``span`` holds fewer than 2 samples of the record.
    """
    n = t.size
    if span is not None:
        from ..errors import SpecError

        inside = int(np.count_nonzero((t >= span[0]) & (t <= span[1])))
        if inside < 2:
            raise SpecError(
                f"--zoom {span[0]:g}:{span[1]:g} must hold 2 samples or more, holds {inside}: "
                f"the record runs from t = {t[0]:g} s to {t[-1]:g} s"
            )
        return float(span[0]), float(span[1])
    if n < 1000:
        return None
    model = doc.model
    alpha = (model.alpha if model is not None else None) or doc.structure.alpha
    tau = None
    den = model.den if model is not None else ()
    if den and len(den) > 1 and alpha:
        roots = np.roots(np.asarray(den, dtype=float))
        mags = np.abs(roots[np.abs(roots) > 0])
        if mags.size:
            tau = float(np.max(mags ** (-1.0 / alpha)))
    dt = float(np.median(np.diff(t[: min(n, 1000)])))
    width = 25 * tau if tau and np.isfinite(tau) else 0.05 * (t[-1] - t[0])
    width = float(np.clip(width, 50 * dt, 0.2 * (t[-1] - t[0])))
    return float(t[-1] - width), float(t[-1])


def time_panels(
    doc: FitRecord, cols: dict, *, zoom: tuple[float, float] | None = None
) -> list[tuple[str, tuple[str, int]]]:
    """The time-series figures of report.html; ``zoom`` a user-set zoomed window (see
    :func:`zoom_window`)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = np.asarray(cols["t"])
    out = []
    t_split = split_time(doc)

    def mark_split(ax, label=True):
        # the estimation / validation split of --validate FRACTION
        if t_split is None:
            return
        ax.axvspan(t_split, t[-1], color="C4", alpha=0.07, lw=0, zorder=0)
        ax.axvline(t_split, color="C4", lw=1.2, ls="-.", label="validation from here")
        if label:
            for text, ha in (("estimation ← ", "right"), (" → validation", "left")):
                ax.text(
                    t_split,
                    0.04,
                    text,
                    transform=ax.get_xaxis_transform(),
                    ha=ha,
                    va="bottom",
                    fontsize=8,
                    color="C4",
                    bbox={"facecolor": "white", "alpha": 0.7, "lw": 0, "pad": 1},
                )

    user_zoom = zoom is not None
    zoom = zoom_window(doc, t, zoom)

    def draw(ax, series, columns, rng=None, colors=None):
        for k, (label, y, style) in enumerate(series):
            y = np.asarray(y, dtype=float)
            tt, yy = (t, y) if rng is None else (t[rng], y[rng])
            color = f"C{k}" if colors is None else colors[k]
            trace(ax, tt, yy, style, columns=columns, label=label, color=color)
        ax.grid(alpha=0.3)

    def panel(title, series, ylabel="", *, zoomed=True):
        """The whole record, and beside it (wider) the zoom window, when there is one."""
        win = zoom if zoomed else None
        if win is None:
            fig, ax = plt.subplots(figsize=(10, 3.2))
            axes = [ax]
        else:
            fig, axes = plt.subplots(
                1, 2, figsize=(10, 3.2), gridspec_kw={"width_ratios": [1, 1.4]}
            )
        shares = [1.0] if win is None else [1 / 2.4, 1.4 / 2.4]
        draw(axes[0], series, _columns(fig, shares[0]))
        mark_split(axes[0], label=len(axes) == 1)
        axes[0].set_title(title if len(axes) == 1 else f"{title}: whole record", fontsize=10)
        if win is not None:
            rng = (t >= win[0]) & (t <= win[1])
            draw(axes[1], series, _columns(fig, shares[1]), rng)
            axes[1].set_title(
                f"t = {win[0]:g} … {win[1]:g} s" if user_zoom else f"last {win[1] - win[0]:.3g} s",
                fontsize=10,
            )
            if user_zoom:
                axes[1].set_xlim(*win)
        for ax in axes:
            ax.set_xlabel("t [s]")
            ax.set_ylabel(ylabel)
        axes[-1].legend(loc="upper right", fontsize=8, ncol=4)
        fig.tight_layout()
        out.append((title, png(fig)))
        plt.close(fig)

    def stacked(title, series):
        """One row per series on a shared t axis, each with its own y scale."""
        rows = len(series)
        fig, axes = plt.subplots(
            rows, 1, figsize=(10, 1.2 + 1.3 * rows), sharex=True, squeeze=False
        )
        for k, (ax, (label, y, _)) in enumerate(zip(axes[:, 0], series, strict=True)):
            draw(ax, [(label, y, "-")], _columns(fig), colors=[f"C{k}"])
            mark_split(ax, label=False)
            ax.set_ylabel(label, fontsize=8)
            ax.axhline(0, color="k", lw=0.5)
        axes[0, 0].set_title(title, fontsize=10)
        axes[-1, 0].set_xlabel("t [s]")
        fig.tight_layout()
        out.append((title, png(fig)))
        plt.close(fig)

    more = extra_input_series(doc, cols)  # several inputs: u2 … beside u
    first = input_names(doc)[0] if more else "u"
    panel(
        "Input" if not more else "Inputs",
        [(first, cols["u"], "-")] + [(n, cols[c], "-") for n, c in more],
        "u",
        zoomed=False,
    )
    fits = [("y (measured)", cols["y"], "-")]
    fits += [
        (f"ŷ {m}", cols[f"y_hat_{m.replace('-', '_')}"], "--")
        for m in doc.estimates
        if f"y_hat_{m.replace('-', '_')}" in cols
    ]
    panel("Output and model fits (simulated from u)", fits, "y")
    parts = contribution_series(doc, cols)
    if parts:  # each input's share of the selected ŷ
        panel(
            "Each input's contribution N_i/D u_i to ŷ",
            [(n, cols[c], "-") for n, c in parts],
            "y",
        )
    rows = param_rows(doc)
    recursive = recursive_method(doc)
    names = sorted({r["name"] for r in rows}, key=param_key)
    if any(f"theta_{n}" in cols for n in names):
        fig, axes = plt.subplots(1, len(names), figsize=(10, 2.8), squeeze=False)
        for ax, name in zip(axes[0], names, strict=True):
            if f"theta_{name}" in cols:
                share = 1 / len(names)
                th = cols[f"theta_{name}"]
                trace(ax, t, th, "-", columns=_columns(fig, share), label=str(recursive))
            for r in rows:
                if r["name"] == name and r["method"] != recursive:
                    ax.axhline(
                        r["value"],
                        ls="--",
                        lw=1,
                        label=r["method"],
                        color=f"C{1 + list(doc.estimates).index(r['method']) % 9}",
                    )
                if (
                    r["name"] == name
                    and r["truth"] is not None
                    and r["method"] == rows[0]["method"]
                ):
                    ax.axhline(r["truth"], color="k", lw=1, alpha=0.5, label="truth")
            mark_split(ax, label=False)
            ax.set_title(name)
            ax.grid(alpha=0.3)
            ax.set_xlabel("t [s]")
            lo, hi = np.percentile(cols.get(f"theta_{name}", [0.0]), [5, 100])
            ref = [r["value"] for r in rows if r["name"] == name]
            span = max(abs(max(ref)), 1e-3)
            ax.set_ylim(min(lo, min(ref)) - 0.5 * span, max(hi, max(ref)) + 0.5 * span)
        axes[0][0].legend(fontsize=7)
        fig.tight_layout()
        out.append(("Parameter convergence", png(fig)))
        plt.close(fig)
    states = [(f"x̂{i}", cols[f"x_hat{i}"], "-") for i in range(1, 10) if f"x_hat{i}" in cols]
    if states:
        obs = doc.observer
        mode = (
            "adaptive observer, rls trajectory"
            if obs is not None and obs.mode == "adaptive"
            else f"observer with the fixed {(obs.parameters_from if obs else None) or ''} estimate"
        )
        panel(f"Reconstructed pseudo-state ({mode})", states, "x̂", zoomed=False)
    res = [
        (f"y − ŷ {m}", cols["y"] - cols[f"y_hat_{m.replace('-', '_')}"], "-")
        for m in doc.estimates
        if f"y_hat_{m.replace('-', '_')}" in cols
    ]
    if "innovation" in cols:
        res.append(("innovation y − Cx̂", cols["innovation"], "-"))
    if res:
        stacked("Residuals and innovation", res)
    return out


def split_time(doc: FitRecord) -> float | None:
    v = doc.validation
    if v is not None and v.kind == "fraction" and v.t_start is not None:
        return float(v.t_start)
    return None


def residual_panel(doc: FitRecord) -> tuple[str, int] | None:
    """Autocorrelation of the selected estimate's residuals (lags 0..M) and their
    cross-correlation with u (−M..M; the first input of several, named), with the per-lag
    (solid) and peak (dashed) bounds."""
    rs = residual_summary(doc)
    sel = doc.selected
    rt = doc.estimate.residual_test if doc.estimate is not None else None
    if not rs or not rt or not rt.auto or not rt.cross:
        return None
    import matplotlib.pyplot as plt

    on = rs[1].on
    auto = np.asarray([np.nan if v is None else v for v in rt.auto], dtype=float)
    cross = np.asarray([np.nan if v is None else v for v in rt.cross], dtype=float)
    lags = np.arange(auto.size)
    xl = np.asarray(rt.cross_lags or np.arange(cross.size) - (cross.size - 1) // 2)
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.4), gridspec_kw={"width_ratios": [1, 1.6]})
    for ax, x, y, bound, peak, ok, title, outside, total, skip0 in (
        (
            axes[0],
            lags,
            auto,
            rt.auto_bound,
            rt.auto_peak_bound,
            rt.white,
            "autocorrelation of e = y − ŷ",
            rt.auto_outside,
            auto.size - 1,
            True,
        ),
        (
            axes[1],
            xl,
            cross,
            rt.cross_bound,
            rt.cross_peak_bound,
            rt.independent,
            f"cross-correlation of e with {tested_input(doc)}",
            rt.cross_outside,
            cross.size,
            False,
        ),
    ):
        body = y[1:] if skip0 else y
        out = np.abs(y) > (bound if bound is not None else np.inf)
        if skip0:
            out[0] = False
        colors = np.where(out, "C3", "C0")
        ax.vlines(x, 0, y, colors=colors, lw=1.5)
        ax.scatter(x, y, s=12, c=colors, zorder=3)
        ax.axhline(0, color="k", lw=0.6)
        if bound is not None:
            for sgn in (1, -1):
                ax.axhline(
                    sgn * bound,
                    color="C2",
                    lw=1,
                    label=f"±{100 * (rt.level if rt.level is not None else 0.99):g} % bound"
                    if sgn > 0
                    else None,
                )
        if peak is not None:
            for sgn in (1, -1):
                ax.axhline(
                    sgn * peak,
                    color="C1",
                    lw=1,
                    ls="--",
                    label="± peak bound (Bonferroni)" if sgn > 0 else None,
                )
        lim = max(
            1.5 * max(v for v in (peak, bound, 1e-12) if v is not None),
            1.15 * float(np.nanmax(np.abs(body))) if body.size else 0.0,
        )
        ax.set_ylim(-lim, lim)
        if skip0 and lim < 1:
            ax.annotate(
                "ρ(0) = 1",
                (0, lim),
                xytext=(4, -12),
                textcoords="offset points",
                fontsize=8,
                arrowprops={"arrowstyle": "-"},
            )
        verdict = "PASS" if ok else "FAIL"
        what = "white" if skip0 else f"independent of {tested_input(doc)}"
        ax.set_title(
            f"{title}\n{what}: {verdict} ({outside} of {total} lags outside)",
            color="C2" if ok else "C3",
            fontsize=10,
        )
        ax.set_xlabel("lag [samples]" + ("" if skip0 else "  (> 0: e lags u)"))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="lower right")
    passed = rs[1].passed
    fig.suptitle(
        f"Residual test of {sel} on the {on} data "
        f"({rt.n_samples if rt.n_samples is not None else '?'} samples): "
        + ("PASSED" if passed else "FAILED"),
        color="C2" if passed else "C3",
        fontweight="bold",
    )
    fig.tight_layout()
    out = png(fig)
    plt.close(fig)
    return out


def alpha_panel(doc: FitRecord) -> tuple[str, int] | None:
    """The α search's profile (:func:`profile_panel`)."""
    return profile_panel(doc, "alpha")


def profile_zoom(values, est: float, std: float | None, key: str) -> tuple[float, float] | None:
    """The zoom panel's span around a search's estimate: ±5 σ, wide enough for the 5
    evaluations nearest the estimate (α: at least ±0.02), and at most a quarter of the
    evaluated range, so the zoom is narrower than the whole profile (a floor of 2 samples
    made a τ zoom of 0.417–0.457 s over a 0.42–0.44 s profile). None without evaluations."""
    v = np.asarray(values, dtype=float)
    if v.size == 0:
        return None
    near = np.sort(np.abs(v - est))
    w = max(5 * std if std else 0.0, float(near[min(4, near.size - 1)]))
    if key == "alpha":
        w = max(w, 0.02)
    if v.size > 1:
        w = min(w, 0.25 * float(np.ptp(v)))
    return (est - w, est + w) if w > 0 else None


def profile_panel(doc: FitRecord, key: str = "alpha") -> tuple[str, int] | None:
    """The profile of a search (``key``: ``alpha`` or ``delay``, :data:`SEARCHES`):
    output-error mean square vs the searched value (log y), its estimate and 95 % interval;
    the right panel zooms on the estimate."""
    a = search_info(doc, key)
    sym, unit = SEARCHES[key]
    prof = [p for p in a.profile or [] if p and len(p) == 2]
    if a.mode != "auto" or not prof:
        return None
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    al = np.asarray([p[0] for p in prof], dtype=float)
    cost = np.asarray([np.nan if p[1] is None else p[1] for p in prof], dtype=float)
    order = np.argsort(al)
    al, cost = al[order], cost[order]
    ok = np.isfinite(cost) & (cost > 0)
    est, std, ci = a.estimate, a.std, a.ci95
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.4))
    span = profile_zoom(al[ok], est, std, key) if est is not None else None
    for k, ax in enumerate(axes):
        sub = ok if k == 0 else ok & (al >= span[0]) & (al <= span[1]) if span else ok
        if k == 1 and (span is None or sub.sum() < 2):
            ax.set_axis_off()
            ax.text(0.5, 0.5, f"too few evaluations near {sym}̂ to zoom", ha="center", va="center")
            continue
        ax.plot(al[sub], cost[sub], "-", color="C0", lw=1, alpha=0.6)
        conv = a.profile_converged or ()
        done = (
            np.asarray(conv, dtype=bool)[order]
            if len(conv) == len(prof)
            else np.ones(al.size, dtype=bool)
        )
        ax.plot(
            al[sub & done],
            cost[sub & done],
            "o",
            color="C0",
            ms=4,
            label=f"srivc at {sym}, converged",
        )
        if (sub & ~done).any():
            ax.plot(
                al[sub & ~done],
                cost[sub & ~done],
                "o",
                mfc="none",
                color="C0",
                ms=4,
                label="scan point (a few iterations: ranks only)",
            )
        bad = ~ok if k == 0 else np.zeros_like(ok)
        if bad.any():
            top = np.nanmax(cost[ok]) if ok.any() else 1.0
            ax.plot(al[bad], [top] * int(bad.sum()), "x", color="C3", label="failed")
        if ci:
            ax.axvspan(ci[0], ci[1], color="C3", alpha=0.12, lw=0, label="95 % interval")
        if est is not None:
            ax.axvline(est, color="C3", lw=1.2, label=f"{sym}̂ = {est:.4f}{unit}")
        if k == 0:
            ax.set_yscale("log")
            ax.set_title(f"output-error mean square vs {sym} (log scale)", fontsize=10)
        else:
            assert span is not None  # invariant: panel 1 without a span was skipped above
            ax.set_xlim(*span)
            ax.set_yscale("log")
            ax.set_title(f"zoom on {sym}̂ ± {(span[1] - span[0]) / 2:.3g}{unit}", fontsize=10)
        # a few ticks, full values (no offset): 0.4368, not 0.4200 0.4225 … run together
        ax.xaxis.set_major_locator(MaxNLocator(nbins=5))
        ax.ticklabel_format(axis="x", style="plain", useOffset=False)
        ax.set_xlabel(f"{sym}{' (s)' if unit else ''}")
        ax.set_ylabel("mean square of y − ŷ")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
    title = f"{sym} profile"
    if a.hit_bound:
        title += f" — the search hit the {a.hit_bound} bound"
    fig.suptitle(title, color="C3" if a.hit_bound else "k")
    fig.tight_layout()
    out = png(fig)
    plt.close(fig)
    return out
