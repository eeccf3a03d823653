"""Bode plots of a run: fit.json's ``frequency_response`` and its figures in the three reports.

Kept apart from the report writers so that each of them needs one line to show it:
:func:`frequency_json` (fit.json), :func:`bode_section` (report.html), :func:`log_bode_rerun`
(report.rrd: static x–y plots, :func:`bode_plots`), :func:`bode_messages` (report.mcap).
"""

from __future__ import annotations

import html
from typing import TYPE_CHECKING

import numpy as np

from ._json import json_num as _num

if TYPE_CHECKING:
    from ..record import FitRecord, FrequencyRecord

__all__ = [
    "FREQUENCY_SCHEMA",
    "bode_messages",
    "bode_png",
    "bode_section",
    "frequency_json",
    "bode_plots",
    "log_bode_rerun",
    "rerun_bode_views",
]

# the data's estimate is drawn where its coherence reaches this (elsewhere it is noise)
COHERENCE_SHOWN = 0.5
BOUNDS = ("magnitude_db_lo", "magnitude_db_hi", "phase_deg_lo", "phase_deg_hi")


def _model_json(r) -> dict:
    d = {"magnitude_db": _num(r.magnitude_db), "phase_deg": _num(r.phase_deg)}
    d.update({k: _num(v) for k, v in r.bounds().items()})
    return d


def frequency_json(freq) -> dict | None:
    """fit.json's ``frequency_response`` (layout documented in docs/model.md).

    Parameters
    ----------
    freq : FrequencyResponses or None

    Returns
    -------
    dict or None
        ``omega``, ``band``, ``band_method``, ``methods.<m>`` (``magnitude_db``, ``phase_deg``,
        ``magnitude_db_lo/_hi``, ``phase_deg_lo/_hi``), ``data`` (``omega``, ``magnitude_db``,
        ``phase_deg``, ``coherence``, ``nperseg``, ``max_bins_per_point``, ``method``) and
        ``truth``.
    """
    if freq is None:
        return None
    d = freq.data
    return {
        "omega": _num(freq.grid.omega),
        "band": list(freq.grid.band),
        "band_method": "delta method, 95 % (±1.96 σ), covariance of a, b (and α when estimated)",
        "methods": {m: _model_json(r) for m, r in freq.methods.items()},
        "data": None
        if d is None
        else {
            "omega": _num(d.omega),
            "magnitude_db": _num(d.magnitude_db),
            "phase_deg": _num(d.phase_deg),
            "coherence": _num(d.coherence),
            "nperseg": d.nperseg,
            "max_bins_per_point": d.max_bins_per_point,
            "method": "welch S_uy/S_uu, divided by the hold's response"
            + ("" if d.max_bins_per_point == 1 else "; bins summed in log-spaced bands"),
        },
        "truth": None
        if freq.truth is None
        else {
            "magnitude_db": _num(freq.truth.magnitude_db),
            "phase_deg": _num(freq.truth.phase_deg),
        },
    }


def _arr(v):
    return np.array([np.nan if x is None else x for x in v], dtype=float)


def bode_png(doc: FitRecord) -> tuple[str, int] | None:
    """The Bode figure of a fit.json as base64 PNG and its CSS width (2 image pixels per CSS
    pixel, like every figure of the page); None when it has no frequency response.

    Magnitude and phase of each estimate with its 95 % band (the selected one bold), the data's
    estimate as dots whose opacity is the coherence, the truth dashed, the excited band shaded,
    and the coherence underneath; the data's estimate and its coherence panel only when the
    run has one (a step test has none), the truth only when it is known.
    """
    fr = doc.frequency_response
    if not fr:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ._figures import png

    sel = doc.selected
    w = _arr(fr.omega)
    lines = [r for r in fr.methods.values()] + ([fr.truth] if fr.truth else [])
    ref = next(iter(fr.methods.values()), None) if sel not in fr.methods else None
    data = fr.data
    ratios = [3, 3, 1.2] if data else [3, 3]
    fig, axes = plt.subplots(
        len(ratios), 1, figsize=(9, 8 if data else 6.6), sharex=True,
        gridspec_kw={"height_ratios": ratios},
    )  # fmt: skip
    lo, hi = fr.band or (None, None)
    for i, (key, ax) in enumerate(zip(("magnitude_db", "phase_deg"), axes[:2], strict=True)):
        if lo is not None:
            ax.axvspan(
                lo, hi, color="C7", alpha=0.08, lw=0, label="excited band" if i == 0 else None
            )
        for k, (m, r) in enumerate(fr.methods.items()):
            c = f"C{k}"
            bold = m == sel
            ax.semilogx(w, _arr(getattr(r, key)), color=c, lw=2.2 if bold else 1.0, label=m)
            if getattr(r, f"{key}_lo") is not None:
                ax.fill_between(
                    w,
                    _arr(getattr(r, f"{key}_lo")),
                    _arr(getattr(r, f"{key}_hi")),
                    color=c,
                    alpha=0.25 if bold else 0.1,
                    lw=0,
                )
        if fr.truth:
            ax.semilogx(w, _arr(getattr(fr.truth, key)), "k--", lw=1.2, label="truth")
        vals = np.concatenate([_arr(getattr(r, key)) for r in lines]) if lines else np.zeros(1)
        vmin, vmax = np.nanmin(vals), np.nanmax(vals)
        pad = max(0.15 * (vmax - vmin), 5.0 if i == 0 else 15.0)
        if data:
            dw, dv, coh = _arr(data.omega), _arr(getattr(data, key)), _arr(data.coherence)
            keep = (dw >= w[0]) & (dw <= w[-1]) & (coh >= COHERENCE_SHOWN)
            dv = dv[keep]
            if key == "phase_deg" and lines:  # the 360° branch nearest the model
                r0 = (fr.methods.get(sel) if sel else None) or ref or lines[0]
                near = np.interp(np.log(dw[keep]), np.log(w), _arr(getattr(r0, key)))
                dv = dv + 360.0 * np.round((near - dv) / 360.0)
            colors = np.zeros((keep.sum(), 4))
            colors[:, 3] = np.clip(coh[keep], 0.05, 1.0)
            ax.scatter(dw[keep], dv, s=8, c=colors, label=f"data (Welch, γ² ≥ {COHERENCE_SHOWN})")
        if lines:
            ax.set_ylim(vmin - pad, vmax + pad)
        ax.set_ylabel("magnitude (dB)" if i == 0 else "phase (deg)")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=8, ncol=3)
    if data:
        dw, coh = _arr(data.omega), _arr(data.coherence)
        keep = (dw >= w[0]) & (dw <= w[-1])
        axes[2].semilogx(dw[keep], coh[keep], "k.", ms=3)
        axes[2].set_ylim(0, 1.05)
        axes[2].set_ylabel("coherence")
        axes[2].grid(True, which="both", alpha=0.3)
    axes[-1].set_xlabel("ω (rad/s)")
    fig.suptitle(bode_title(fr))
    out = png(fig)
    plt.close(fig)
    return out


def bode_title(fr: FrequencyRecord) -> str:
    """The Bode figure's title: what it draws, the data's estimate and the truth only when
    they are there."""
    parts = ["models with 95 % band (delta method)"]
    if fr.data:
        parts.append("data estimate")
    if fr.truth:
        parts.append("truth")
    return "Bode plot: " + ", ".join(parts)


def bode_section(doc: FitRecord) -> str:
    """The report.html section of the Bode plot ('' without a frequency response)."""
    png = bode_png(doc)
    if png is None:
        return ""
    img, width = png
    fr = doc.frequency_response
    if fr is None:
        return ""
    lo, hi = fr.band or (float("nan"), float("nan"))
    data = fr.data
    k = (data.max_bins_per_point if data is not None else None) or 1
    summed = (
        f" (segments of {data.nperseg if data else None} samples; up to {int(k)} bins summed "
        "in each "
        "log-spaced band)"
        if isinstance(k, int | float) and k > 1
        else ""
    )
    if fr.data:
        dots = (
            f" Dots: the data's Welch estimate{summed}, opacity = coherence, drawn where "
            f"γ² ≥ {COHERENCE_SHOWN} (below it the data do not support any model); the bottom "
            "panel is the coherence itself."
        )
    else:
        dots = (
            " The data have no spectral estimate here (the input does not excite a band of "
            "frequencies: a step test, say), so the models are drawn alone."
        )
    truth = " Dashed: the truth." if fr.truth else ""
    return (
        "<h2 id='bode'>Frequency response</h2>"
        f"<p>Excited band {lo:.3g}…{hi:.3g} rad/s (shaded). Bands: "
        f"{html.escape(fr.band_method)}.{dots}{truth}</p>"
        f"<img alt='Bode plot' width='{width}' src='data:image/png;base64,{img}'>"
    )


# matplotlib's first colours (the HTML figure's), RGB
PALETTE = ([31, 119, 180], [255, 127, 14], [44, 160, 44], [214, 39, 40], [148, 103, 189],
           [140, 86, 75], [227, 119, 194])  # fmt: skip
BAND_EDGE, TRUTH, DOT = [120, 160, 220, 160], [110, 110, 110], [100, 100, 100]


def _data_phase(fr: FrequencyRecord, sel: str | None, dw, dv):
    """The data's phase on the 360° branch nearest the selected model's (as in the figure)."""
    w = _arr(fr.omega)
    ref = (fr.methods.get(sel) if sel else None) or next(iter(fr.methods.values()), None)
    if ref is None:
        return dv
    near = np.interp(np.log(dw), np.log(w), _arr(ref.phase_deg))
    return dv + 360.0 * np.round((near - dv) / 360.0)


def _range(values: list, pad_min: float) -> tuple[float, float]:
    v = np.concatenate([np.asarray(x, dtype=float) for x in values])
    v = v[np.isfinite(v)]
    if v.size == 0:
        return -1.0, 1.0
    lo, hi = float(v.min()), float(v.max())
    pad = max(0.15 * (hi - lo), pad_min)
    return lo - pad, hi + pad


def bode_plots(doc: FitRecord) -> dict:
    """The Bode plot as x–y plots (``_rerun_xy.XYPlot``) keyed ``magnitude``, ``phase`` and,
    when the data's Welch estimate exists, ``coherence``; {} without a frequency response.

    Each model with its 95 % band edges (the selected one bold), the truth when it is known,
    the data's estimate as dots whose opacity is the coherence (where γ² ≥ 0.5), the edges of
    the excited band.
    """
    from ._rerun_xy import XYPlot

    fr = doc.frequency_response
    if not fr or not fr.methods:
        return {}
    sel = doc.selected
    w = _arr(fr.omega)
    ok = w > 0
    x_lo, x_hi = float(np.log10(w[ok][0])), float(np.log10(w[ok][-1]))
    data = fr.data
    plots = {}
    for key, pad in (("magnitude_db", 5.0), ("phase_deg", 15.0)):
        lines = [_arr(getattr(r, key)) for r in fr.methods.values()]
        if fr.truth:
            lines.append(_arr(getattr(fr.truth, key)))
        plot = XYPlot(x_lo, x_hi, *_range(lines, pad), height=35.0)
        lo, hi = fr.band or (None, None)
        if lo is not None and hi is not None:  # its two edges, one line split by a NaN
            ys = [plot.y_lo, plot.y_hi, np.nan, plot.y_lo, plot.y_hi]
            plot.line("excited band", [lo, lo, np.nan, hi, hi], ys, BAND_EDGE, 0.75)
        for k, (m, r) in enumerate(fr.methods.items()):
            c = PALETTE[k % len(PALETTE)]
            if getattr(r, f"{key}_lo") is not None:
                for b in ("lo", "hi"):
                    plot.line(
                        f"{m} {b}", w, _arr(getattr(r, f"{key}_{b}")), c + [110], 0.6, legend=False
                    )
            plot.line(m, w, _arr(getattr(r, key)), c + [255], 2.2 if m == sel else 1.0)
        if fr.truth:
            plot.line("truth", w, _arr(getattr(fr.truth, key)), TRUTH + [255], 1.2)
        if data:
            dw, dv, coh = _arr(data.omega), _arr(getattr(data, key)), _arr(data.coherence)
            keep = (dw >= w[0]) & (dw <= w[-1]) & (coh >= COHERENCE_SHOWN)
            dv = dv[keep]
            if key == "phase_deg":
                dv = _data_phase(fr, sel, dw[keep], dv)
            colors = np.zeros((int(keep.sum()), 4), dtype=np.uint8)
            colors[:, :3] = DOT
            colors[:, 3] = np.round(255 * np.clip(coh[keep], 0.05, 1.0))
            plot.points("data", dw[keep], dv, colors, 2.0, label=f"data, γ² ≥ {COHERENCE_SHOWN}")
        plots[key.split("_")[0]] = plot
    if data:
        dw, coh = _arr(data.omega), _arr(data.coherence)
        keep = (dw >= w[0]) & (dw <= w[-1])
        plot = XYPlot(x_lo, x_hi, 0.0, 1.05, height=20.0)
        colors = np.tile(np.array(DOT + [255], dtype=np.uint8), (int(keep.sum()), 1))
        plot.points("coherence", dw[keep], coh[keep], colors, 1.5)
        plots["coherence"] = plot
    return plots


BODE_VIEWS = {
    "magnitude": ("Bode magnitude (dB) against ω (rad/s)", "magnitude (dB)"),
    "phase": ("Bode phase (deg) against ω (rad/s)", "phase (deg)"),
    "coherence": ("Coherence γ² of the data's estimate", "γ²"),
}


def log_bode_rerun(rec, rr, doc: FitRecord) -> list[tuple[str, str, tuple]]:
    """Log the Bode plot as static x–y plots under ``bode/magnitude``, ``bode/phase`` and
    (with the data's estimate) ``bode/coherence``; returns the views to show as (origin, name,
    (x range, y range) of the view), only those with data."""
    views = []
    for key, plot in bode_plots(doc).items():
        name, y_label = BODE_VIEWS[key]
        plot.log(rec, rr, f"bode/{key}", x_label="ω (rad/s)", y_label=y_label)
        views.append((f"/bode/{key}", name, plot.bounds()))
    return views


def rerun_bode_views(rrb, views: list[tuple[str, str, tuple]]) -> list:
    """Blueprint views of the Bode plot: a 2D view per plot, framed on its box."""
    return [
        rrb.Spatial2DView(
            origin=origin,
            name=name,
            visual_bounds=rrb.VisualBounds2D(x_range=xr, y_range=yr),
        )
        for origin, name, (xr, yr) in views
    ]


FREQUENCY_SCHEMA = {
    "$schema": "http://json-schema.org/draft-07/schema#",
    "title": "/fid/frequency_response",
    "description": "fit.json's frequency_response: omega (rad/s), the excited band, per method "
    "magnitude_db, phase_deg and their 95 % bounds (delta method), the data's Welch estimate "
    "with its coherence, the truth when known",
    "type": "object",
    "properties": {
        "omega": {"type": "array", "items": {"type": ["number", "null"]}},
        "band": {"type": "array", "items": {"type": "number"}},
        "methods": {"type": "object"},
        "data": {"type": ["object", "null"]},
        "truth": {"type": ["object", "null"]},
    },
    "required": ["omega", "methods"],
}


def bode_messages(doc: FitRecord) -> dict | None:
    """The JSON message of ``/fid/frequency_response`` in report.mcap: fit.json's block."""
    fr = doc.frequency_response
    return fr.to_json() if fr else None
