"""Bode plots of a run: fit.json's ``frequency_response`` and its figures in the three reports.

Kept apart from the report writers so that each of them needs one line to show it:
:func:`frequency_json` (fit.json), :func:`bode_section` (report.html), :func:`log_bode_rerun`
(report.rrd), :func:`bode_messages` (report.mcap).
"""

from __future__ import annotations

import html

import numpy as np

from ._json import json_num as _num

__all__ = [
    "FREQUENCY_SCHEMA",
    "bode_messages",
    "bode_png",
    "bode_section",
    "frequency_json",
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


def bode_png(doc: dict) -> tuple[str, int] | None:
    """The Bode figure of a fit.json as base64 PNG and its CSS width (2 image pixels per CSS
    pixel, like every figure of the page); None when it has no frequency response.

    Magnitude and phase of each estimate with its 95 % band (the selected one bold), the data's
    estimate as dots whose opacity is the coherence, the truth dashed, the excited band shaded,
    and the coherence underneath.
    """
    fr = doc.get("frequency_response")
    if not fr:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ._figures import png

    sel = doc.get("selected")
    w = _arr(fr["omega"])
    lines = [r for r in fr["methods"].values()] + ([fr["truth"]] if fr.get("truth") else [])
    ref = next(iter(fr["methods"].values()), None) if sel not in fr["methods"] else None
    fig, axes = plt.subplots(
        3, 1, figsize=(9, 8), sharex=True, gridspec_kw={"height_ratios": [3, 3, 1.2]}
    )
    data = fr.get("data")
    lo, hi = fr.get("band") or (None, None)
    for i, (key, ax) in enumerate(zip(("magnitude_db", "phase_deg"), axes[:2], strict=True)):
        if lo is not None:
            ax.axvspan(
                lo, hi, color="C7", alpha=0.08, lw=0, label="excited band" if i == 0 else None
            )
        for k, (m, r) in enumerate(fr["methods"].items()):
            c = f"C{k}"
            bold = m == sel
            ax.semilogx(w, _arr(r[key]), color=c, lw=2.2 if bold else 1.0, label=m)
            if r.get(f"{key}_lo") is not None:
                ax.fill_between(
                    w,
                    _arr(r[f"{key}_lo"]),
                    _arr(r[f"{key}_hi"]),
                    color=c,
                    alpha=0.25 if bold else 0.1,
                    lw=0,
                )
        if fr.get("truth"):
            ax.semilogx(w, _arr(fr["truth"][key]), "k--", lw=1.2, label="truth")
        vals = np.concatenate([_arr(r[key]) for r in lines]) if lines else np.zeros(1)
        vmin, vmax = np.nanmin(vals), np.nanmax(vals)
        pad = max(0.15 * (vmax - vmin), 5.0 if i == 0 else 15.0)
        if data:
            dw, dv, coh = _arr(data["omega"]), _arr(data[key]), _arr(data["coherence"])
            keep = (dw >= w[0]) & (dw <= w[-1]) & (coh >= COHERENCE_SHOWN)
            dv = dv[keep]
            if key == "phase_deg" and lines:  # the 360° branch nearest the model
                r0 = fr["methods"].get(sel) or ref or lines[0]
                near = np.interp(np.log(dw[keep]), np.log(w), _arr(r0[key]))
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
        dw, coh = _arr(data["omega"]), _arr(data["coherence"])
        keep = (dw >= w[0]) & (dw <= w[-1])
        axes[2].semilogx(dw[keep], coh[keep], "k.", ms=3)
    axes[2].set_ylim(0, 1.05)
    axes[2].set_ylabel("coherence")
    axes[2].set_xlabel("ω (rad/s)")
    axes[2].grid(True, which="both", alpha=0.3)
    fig.suptitle("Bode plot: models with 95 % band (delta method), data estimate, truth")
    out = png(fig)
    plt.close(fig)
    return out


def bode_section(doc: dict) -> str:
    """The report.html section of the Bode plot ('' without a frequency response)."""
    png = bode_png(doc)
    if png is None:
        return ""
    img, width = png
    fr = doc["frequency_response"]
    lo, hi = fr.get("band") or (float("nan"), float("nan"))
    data = fr.get("data") or {}
    k = data.get("max_bins_per_point") or 1
    summed = (
        f" (segments of {data.get('nperseg')} samples; up to {int(k)} bins summed in each "
        "log-spaced band)"
        if isinstance(k, int | float) and k > 1
        else ""
    )
    return (
        "<h2 id='bode'>Frequency response</h2>"
        f"<p>Excited band {lo:.3g}…{hi:.3g} rad/s (shaded). Bands: "
        f"{html.escape(fr.get('band_method', ''))}. Dots: the data's Welch estimate{summed}, "
        "opacity = "
        f"coherence, drawn where γ² ≥ {COHERENCE_SHOWN} (below it the data do not support any "
        "model); the bottom panel is the coherence itself.</p>"
        f"<img alt='Bode plot' width='{width}' src='data:image/png;base64,{img}'>"
    )


def _series(fr: dict):
    """(path, ω, values) of every Bode line in a frequency_response."""
    w = _arr(fr["omega"])
    for m, r in fr["methods"].items():
        for key in ("magnitude_db", "phase_deg", *BOUNDS):
            if r.get(key) is not None:
                yield f"{m}/{key}", w, _arr(r[key])
    if fr.get("truth"):
        for key in ("magnitude_db", "phase_deg"):
            yield f"truth/{key}", w, _arr(fr["truth"][key])
    d = fr.get("data")
    if d:
        for key in ("magnitude_db", "phase_deg", "coherence"):
            yield f"data/{key}", _arr(d["omega"]), _arr(d[key])


def log_bode_rerun(rec, rr, doc: dict) -> bool:
    """Log the Bode lines under ``bode/{magnitude,phase,coherence}/…`` on their own timeline
    ``log10_omega`` (log10 of ω in rad/s, as a sequence of 1e-6 steps: Rerun's axes are linear
    and integer). Returns False when there is nothing to log."""
    fr = doc.get("frequency_response")
    if not fr:
        return False
    for path, w, v in _series(fr):
        ok = np.isfinite(v) & (w > 0)
        if not ok.any():
            continue
        key = path.split("/")[1]
        panel = next(p for p in ("phase", "coherence", "magnitude") if key.startswith(p))
        rec.send_columns(
            f"bode/{panel}/{path}",
            indexes=[rr.TimeColumn("log10_omega", sequence=np.round(1e6 * np.log10(w[ok])))],
            columns=rr.Scalars.columns(scalars=v[ok]),
        )
    return True


def rerun_bode_views(rrb) -> list:
    """Blueprint views of the Bode plot (magnitude, phase, coherence against log10 ω)."""
    return [
        rrb.TimeSeriesView(origin="/bode/magnitude", name="Bode magnitude (dB)"),
        rrb.TimeSeriesView(origin="/bode/phase", name="Bode phase (deg)"),
        rrb.TimeSeriesView(origin="/bode/coherence", name="Coherence"),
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


def bode_messages(doc: dict) -> dict | None:
    """The JSON message of ``/fid/frequency_response`` in report.mcap: fit.json's block."""
    fr = doc.get("frequency_response")
    return fr or None
