"""MCAP logs in, :class:`~fid.types.Signals` out: pick u and y by topic and field, order them by
time, align u to y's time stamps (or resample both), and say what was done.

Times stay integer nanoseconds until the last step, where they become float seconds relative
to the first sample (``Signals.t0`` keeps the absolute start in seconds).
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from ..errors import DataError, SpecError
from ..types import Signals, Source
from ._mcap_read import Request, Series, read_python
from ._mcap_scan import check_mcap_file
from ._signals import uniform_dt
from ._tables import file_sha256

__all__ = ["load_mcap", "parse_signal", "TIME_SOURCES", "ALIGNMENTS", "READERS"]

TIME_SOURCES = ("log", "publish", "header")
ALIGNMENTS = ("zoh", "linear")
READERS = ("auto", "python", "rerun")
#: reader="auto" uses the rerun reader from this file size on (importing rerun costs ~1 s,
#: about what the Python reader needs for 1e5 messages).
AUTO_RERUN_BYTES = 4 << 20
_TIME_NAMES = {"log": "log time", "publish": "publish time", "header": "header stamp"}


def parse_signal(spec: str, name: str) -> Request:
    """``TOPIC[:FIELD]`` → Request (SpecError when malformed).

    Parameters
    ----------
    spec : str
        ``TOPIC`` or ``TOPIC:FIELD`` (the last ``:`` splits; FIELD a dot path such as
        ``twist.linear.x`` or ``values[3]``).
    name : str
        The option it came from (``--u``, ``--y``), for the message.

    Returns
    -------
    Request
        The topic and the field (None when left out).

    Raises
    ------
    SpecError
        An empty spec, an empty topic, or an empty field after ``:``.
    """
    if not isinstance(spec, str) or not spec.strip():
        raise SpecError(f"{name} must be TOPIC or TOPIC:FIELD, got {spec!r}")
    text = spec.strip()
    quoted = text.find('["')  # a quoted key (fid inspect's ["a:b"]) may hold a colon
    cut = text.rfind(":", 0, quoted if quoted >= 0 else len(text))
    topic, field = (text[:cut], text[cut + 1 :]) if cut >= 0 else (text, None)
    sep = cut >= 0
    if not topic or (sep and not field):
        raise SpecError(f"{name} must be TOPIC or TOPIC:FIELD, got {spec!r}")
    return Request(topic, field)


def _check_settings(time, align, resample, reader) -> float | None:
    # load_mcap's own arguments (a library call needs no PipelineSpec), in fid.settings' words
    if time not in TIME_SOURCES:
        raise SpecError(f"time must be one of {', '.join(TIME_SOURCES)}, got {time!r}")
    if align not in ALIGNMENTS:
        raise SpecError(f"align must be one of {', '.join(ALIGNMENTS)}, got {align!r}")
    if reader not in READERS:
        raise SpecError(f"reader must be one of {', '.join(READERS)}, got {reader!r}")
    if resample is None:
        return None
    try:
        dt = float(resample)
    except (TypeError, ValueError):
        raise SpecError(
            f"resample interval must be a number of seconds, got {resample!r}"
        ) from None
    if not (math.isfinite(dt) and dt > 0):
        raise SpecError(f"resample interval must be a finite number of seconds > 0, got {dt:g}")
    if round(dt * 1e9) < 1:
        raise SpecError(f"resample interval must be at least 1 ns, got {dt:g} s")
    return dt


def load_mcap(
    path,
    *,
    u: str | list[str] | tuple[str, ...],
    y: str,
    time: str = "log",
    align: str = "zoh",
    resample: float | None = None,
    recover: bool = False,
    drop_nonfinite: bool = False,
    reader: str = "auto",
) -> Signals:
    """Load u and y from an MCAP log.

    ``u``/``y`` are ``TOPIC[:FIELD]``; the field may be left out when the topic has one numeric
    field outside its ``header``. ``time``: ``log`` (the recorder's clock, default), ``publish``
    or ``header`` (the message's ``header.stamp``). Without ``resample``, u is sampled at y's
    times — ``zoh``: the last u at or before each y time, ``linear``: interpolated — and y samples
    before the first u (and, for ``linear``, after the last) are dropped. With ``resample=DT``
    both are interpolated linearly onto a uniform grid of step DT over the span they share.
    ``recover`` reads what it can of a truncated or corrupt file. ``reader``: ``python`` (the
    reference), ``rerun`` (rerun-sdk's Rust reader: JSON, ROS 2 and protobuf; DataError when it
    cannot reproduce the Python reader exactly) or ``auto`` (rerun for files of 4 MiB or more
    when it can, else python). ``recover`` always uses the Python reader.

    Parameters
    ----------
    path : str or os.PathLike
        The MCAP file.
    u, y : str
        The input and output signals, ``TOPIC[:FIELD]``; they must differ. ``u`` may be a
        list of several inputs (repeated ``--u``), each aligned to y's stamps as one is; the
        y samples kept are those every input covers.
    time : str, optional
        The time stamp: ``log``, ``publish`` or ``header``.
    align : str, optional
        How u is sampled at y's stamps: ``zoh`` (last u at or before) or ``linear``.
    resample : float, optional
        DT in s: interpolate u and y linearly onto a uniform grid of this step instead of
        aligning (at least 1 ns).
    recover : bool, optional
        Use every message that can be read of a truncated or corrupt file.
    drop_nonfinite : bool, optional
        Drop NaN/inf samples instead of refusing them.
    reader : str, optional
        ``auto``, ``python`` or ``rerun``.

    Returns
    -------
    Signals
        t in s from the first sample (``t0`` the absolute start), u and y as ``TOPIC:FIELD``,
        ``dt`` (None when y's stamps are not uniform), the source (format ``mcap``, the
        selection: topics, fields, time source, reader) and notes (message counts, rates,
        jitter, samples dropped, alignment or resampling, recovery).

    Raises
    ------
    SpecError
        A malformed ``u``/``y``, u equal to y, an unknown ``time``/``align``/``reader``, or
        ``resample`` not a positive number of seconds.
    DataError
        Not an MCAP file, truncated or corrupt (without ``recover``), a topic or field
        missing or not numeric, too few messages, a time source going backwards, repeated y
        stamps, non-finite values, a constant u or y, or u and y not overlapping.
    """
    from ._signals import input_columns

    path = Path(path)
    dt_resample = _check_settings(time, align, resample, reader)
    wanted = [u] if isinstance(u, str) else list(input_columns(u, "--u"))
    req_us = [parse_signal(v, "--u") for v in wanted]
    req_y = parse_signal(y, "--y")
    if len(set(req_us)) != len(req_us):
        twice = next(r for i, r in enumerate(req_us) if r in req_us[:i])
        raise SpecError(f"input {twice!r} is named twice in --u: each input once")
    if req_y in req_us:
        raise SpecError(f"u and y must be different signals, both are {y!r}")
    check_mcap_file(path)
    header = time == "header"
    series, used, notes = None, "python", []
    if reader != "python" and not recover:
        big = os.path.getsize(path) >= AUTO_RERUN_BYTES
        if reader == "rerun" or big:
            from ._mcap_rerun import Unsupported, read_rerun

            try:
                series, used = read_rerun(path, [*req_us, req_y], header=header), "rerun"
            except (DataError, SpecError):
                raise
            except Exception as exc:  # Unsupported, or anything rerun/pyarrow raise: a fast path
                reason = str(exc)
                if not isinstance(exc, Unsupported):
                    reason = f"{type(exc).__name__}: {' '.join(reason.split())[:120]}"
                if reader == "rerun":
                    raise DataError(f"the rerun reader cannot read {path.name}: {reason}") from None
    if series is None:
        series, scan = read_python(path, [*req_us, req_y], header=header, recover=recover)
        if scan.recovery_note():
            notes.append(scan.recovery_note())
    *sus, sy = series
    su = sus[0]
    prepared = [_prepare(si, time, path.name, drop_nonfinite, is_input=True) for si in sus]
    ty, vy, ny = _prepare(sy, time, path.name, drop_nonfinite, is_input=False)
    tu, vu, _ = prepared[0]
    notes += [n for p in prepared for n in p[2]] + ny
    if len(sus) > 1:
        t_ns, uus, yy, note = _align_inputs(prepared, sus, ty, vy, sy, align, dt_resample, time)
        uu = uus[0]
    elif dt_resample is None:
        t_ns, uu, yy, note = _align(tu, vu, ty, vy, align, su, sy, time)
        uus = [uu]
    else:
        t_ns, uu, yy, note = _resample(tu, vu, ty, vy, dt_resample, su, sy, time)
        uus = [uu]
    notes.append(note)
    name_u, name_y = f"{su.topic}:{su.field}", f"{sy.topic}:{sy.field}"
    names_u = [f"{si.topic}:{si.field}" for si in sus]
    if t_ns.size < 2:
        raise DataError(
            f"{name_u} and {name_y} in {path.name} share {t_ns.size} sample(s) after alignment; "
            "need at least 2"
        )
    checks = [("input", nm, v) for nm, v in zip(names_u, uus, strict=True)]
    for what, name, v in checks + [("output", name_y, yy)]:
        if np.ptp(v) == 0:
            raise DataError(
                f"{what} {name} in {path.name} is constant ({v[0]:g} in all {v.size} samples); "
                + (
                    "a constant input does not excite the model"
                    if what == "input"
                    else "a constant output carries no information about the model"
                )
            )
    rel = (t_ns - t_ns[0]) / 1e9
    dt = uniform_dt(rel)
    if dt is None:
        d = np.diff(rel)
        notes.append(
            f"{name_y}'s {_TIME_NAMES[time]}s are not uniform (intervals {d.min():.6g} to "
            f"{d.max():.6g} s); fid's estimators need a uniform grid: pass --resample DT"
        )
    selection = {
        "u": {"topic": su.topic, "field": su.field, "encoding": su.encoding, "schema": su.schema},
        **(
            {
                "inputs": [  # every input (``u`` is the first's)
                    {
                        "topic": si.topic,
                        "field": si.field,
                        "encoding": si.encoding,
                        "schema": si.schema,
                    }
                    for si in sus
                ]
            }
            if len(sus) > 1
            else {}
        ),  # fmt: skip
        "y": {"topic": sy.topic, "field": sy.field, "encoding": sy.encoding, "schema": sy.schema},
        "time": time,
        "align": None if dt_resample is not None else align,
        "resample": dt_resample,
        "recover": bool(recover),
        "reader": used,
    }
    return Signals(
        t=rel,
        u=tuple(uus) if len(uus) > 1 else uu,
        y=yy,
        names={"t": _TIME_NAMES[time], "u": name_u, "y": name_y},
        source=Source(str(path), file_sha256(path), "mcap", selection),
        dt=dt,
        t0=float(t_ns[0]) / 1e9,
        notes=tuple(notes),
        input_names=tuple(names_u),
    )


def _align_inputs(prepared, sus, ty, vy, sy, align, dt_resample, time):
    """Several inputs, each aligned to y's stamps (or resampled) as one input is; the y
    samples kept are those every input covers (resampling: the span all share)."""
    if dt_resample is not None:
        starts = [t[0] for t, _, _ in prepared] + [ty[0]]
        ends = [t[-1] for t, _, _ in prepared] + [ty[-1]]
        start, end = max(starts), min(ends)
        step = round(dt_resample * 1e9)
        if end - start < step:
            raise DataError(
                f"the inputs and y share less than one resampling interval ({dt_resample:g} s)"
            )
        n = int((end - start) // step) + 1
        grid = start + step * np.arange(n, dtype=np.int64)
        x = (grid - start).astype(float)
        uus = [np.interp(x, (t - start).astype(float), v) for t, v, _ in prepared]
        yy = np.interp(x, (ty - start).astype(float), vy)
        note = (
            f"{len(sus)} inputs and y interpolated linearly onto a uniform grid of "
            f"{dt_resample:g} s ({n} samples) over the {_TIME_NAMES[time]} span they all share"
        )
        return grid, uus, yy, note
    aligned = [
        _align(t, v, ty, vy, align, si, sy, time)
        for (t, v, _), si in zip(prepared, sus, strict=True)
    ]
    common = aligned[0][0]
    for t_ns, *_ in aligned[1:]:
        common = np.intersect1d(common, t_ns, assume_unique=True)
    if common.size == 0:
        raise DataError(f"no {sy.topic}:{sy.field} sample lies within the span of every input")
    uus = [uu[np.isin(t_ns, common, assume_unique=True)] for t_ns, uu, _, _ in aligned]
    keep = np.isin(ty, common, assume_unique=True)
    dropped = int(ty.size - common.size)
    note = f"{len(sus)} inputs, each sampled at y's {_TIME_NAMES[time]}s by {align}; " + (
        f"dropped {dropped} y samples outside some input's span"
        if dropped
        else "no y samples dropped"
    )
    return ty[keep], uus, vy[keep], note


def _prepare(s: Series, time: str, where: str, drop_nonfinite: bool, is_input: bool):
    """Order by log time, pick the time source, check it, drop non-finite values and repeats.

    Returns (t_ns, values, notes).
    """
    order = np.argsort(s.log_ns, kind="stable")
    stamps = {"log": s.log_ns, "publish": s.pub_ns, "header": s.hdr_ns}[time]
    # internal invariant: both readers fill hdr_ns when asked for header stamps (time "header")
    assert stamps is not None
    t = stamps[order]
    v = s.values[order]
    name = f"{s.topic}:{s.field}"
    tname = _TIME_NAMES[time]
    notes = []
    if time != "log":
        back = np.flatnonzero(np.diff(t) < 0)
        if back.size:
            i = int(back[0])
            raise DataError(
                f"{tname} of topic {s.topic!r} in {where} goes backwards at message {i + 2} "
                f"(in log-time order): {int(t[i])} ns then {int(t[i + 1])} ns; "
                f"{back.size} backward steps in all — use --time log"
            )
    bad = ~np.isfinite(v)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        if not drop_nonfinite:
            raise DataError(
                f"{name} in {where} holds {float(v[i])!r} at message {i + 1} ({tname} "
                f"{int(t[i])} ns; {int(bad.sum())} non-finite values in all); pass "
                "--drop-nonfinite to skip them"
            )
        t, v = t[~bad], v[~bad]
        notes.append(f"{name}: dropped {int(bad.sum())} non-finite values")
    if t.size == 0:
        raise DataError(f"topic {s.topic!r} in {where} has no usable messages")
    if t.size == 1 and not is_input:
        raise DataError(
            f"topic {s.topic!r} in {where} has a single message; {name} needs at least 2 samples"
        )
    rep = np.flatnonzero(np.diff(t) == 0)
    if rep.size:
        if not is_input:
            i = int(rep[0])
            raise DataError(
                f"{tname}s of {name} in {where} repeat at message {i + 2} ({int(t[i])} ns "
                f"twice; {rep.size} repeats in all): each output sample needs its own time"
            )
        keep = np.ones(t.size, dtype=bool)
        keep[rep] = False  # of each run of equal times keep the last (the latest message)
        t, v = t[keep], v[keep]
        notes.append(
            f"{name}: {rep.size} messages shared a {tname} with a later one; kept the last"
        )
    notes.insert(0, _rate_note(name, s.encoding, t, tname))
    return t, v, notes


def _rate_note(name: str, encoding: str, t: np.ndarray, tname: str) -> str:
    if t.size < 2:
        return f"{name} ({encoding}): 1 message"
    d = np.diff(t).astype(float)
    rate = (t.size - 1) / ((t[-1] - t[0]) / 1e9)
    med = float(np.median(d))
    jitter = float(np.std(d) / med) if med > 0 else float("nan")
    return (
        f"{name} ({encoding}): {t.size} messages at {rate:.6g} Hz by {tname}, jitter "
        f"{jitter:.3g} (std / median of the intervals)"
    )


def _align(tu, vu, ty, vy, align, su, sy, time):
    """u at y's time stamps."""
    tname = _TIME_NAMES[time]
    if align == "zoh":
        idx = np.searchsorted(tu, ty, side="right") - 1
        keep = idx >= 0
        uu = vu[idx[keep]]
        n_before, n_after = int((~keep).sum()), 0
        how = "zoh: the last u at or before each y time"
    else:
        if tu.size < 2:
            raise DataError(
                f"topic {su.topic!r} has a single message; linear alignment needs at least 2"
            )
        before, after = ty < tu[0], ty > tu[-1]
        keep = ~(before | after)
        base = tu[0]
        uu = np.interp((ty[keep] - base).astype(float), (tu - base).astype(float), vu)
        n_before, n_after = int(before.sum()), int(after.sum())
        how = "linear interpolation of u"
    if not keep.any():
        raise DataError(
            f"no {sy.topic}:{sy.field} sample lies within the span of {su.topic}:{su.field} "
            f"({tname} {int(tu[0])} to {int(tu[-1])} ns; y from {int(ty[0])} to {int(ty[-1])} ns)"
        )
    dropped = []
    if n_before:
        dropped.append(f"{n_before} y samples before the first u")
    if n_after:
        dropped.append(f"{n_after} after the last u")
    note = f"u sampled at y's {tname}s by {how}; " + (
        "dropped " + " and ".join(dropped) if dropped else "no y samples dropped"
    )
    return ty[keep], uu, vy[keep], note


def _resample(tu, vu, ty, vy, dt, su, sy, time):
    """u and y interpolated linearly onto a uniform grid over the span they share."""
    tname = _TIME_NAMES[time]
    for s, t in ((su, tu), (sy, ty)):
        if t.size < 2:
            raise DataError(
                f"topic {s.topic!r} has a single usable message; resampling needs at least 2"
            )
    step = round(dt * 1e9)
    start, end = max(tu[0], ty[0]), min(tu[-1], ty[-1])
    if end - start < step:
        raise DataError(
            f"u and y share less than one resampling interval ({dt:g} s): u spans "
            f"{int(tu[0])} to {int(tu[-1])} ns, y {int(ty[0])} to {int(ty[-1])} ns ({tname})"
        )
    n = int((end - start) // step) + 1
    grid = start + step * np.arange(n, dtype=np.int64)
    x = (grid - start).astype(float)
    uu = np.interp(x, (tu - start).astype(float), vu)
    yy = np.interp(x, (ty - start).astype(float), vy)
    note = (
        f"u and y interpolated linearly onto a uniform grid of {dt:g} s ({n} samples) over "
        f"the {tname} span they share"
    )
    return grid, uu, yy, note
