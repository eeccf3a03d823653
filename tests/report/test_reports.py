"""`fid report`: the .rrd, .mcap and .html read back and checked for content (never bytes —
rrd bytes differ between identical runs)."""

import json
import shutil
import subprocess

import numpy as np
import pandas as pd
import pytest

from fid.record import FitRecord
from fid.report._mcap_report import REPORT_TOPICS
from tests.conftest import ROOT, rerun_cli, run_in_process

SIM = [
    "--num",
    "1,2",
    "--den",
    "1,5,10",
    "--alpha",
    "0.6",
    "--x0",
    "0.01,0.01",
    "--duration",
    "20",
    "--noise-std",
    "0.01",
]


def _run(*args, cwd=ROOT):
    r = run_in_process(*args, cwd=cwd)
    assert r.rc == 0, r.err
    return r


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("rep")
    _run("simulate", "-o", d / "log.parquet", *SIM)
    _run(
        "fit",
        d / "log.parquet",
        "-o",
        d / "run",
        "--pipeline",
        ROOT / "pipelines" / "paper-example-1.toml",
        "-q",
    )
    p = _run("report", d / "run")
    assert "truth" in p.out and "a1" in p.out  # the summary table
    # ls, nc-ls and rls only: each with its residual test, no α or order search, no split
    assert "resid." in p.out and "residual test" in p.out and "α search" not in p.out
    return d / "run"


def test_rrd_content_through_rerun_reader(run_dir):
    import rerun.chunk as rc

    doc = json.loads((run_dir / "fit.json").read_text())
    sig = pd.read_parquet(run_dir / "signals.parquet")
    reader = rc.RrdReader(run_dir / "report.rrd")
    assert len(reader.recordings()) == 1 and len(reader.blueprints()) == 1
    chunks = {}
    for c in reader.stream():
        chunks.setdefault(c.entity_path, []).append(c.to_record_batch())

    def scalars(entity):
        # chunks carry their own schema metadata: read each, then put them in time order;
        # an entity of k series holds k scalars per row: (N, k)
        ts, vs = [], []
        for b in chunks[entity]:
            if "time" not in b.schema.names or "Scalars:scalars" not in b.schema.names:
                continue  # the static SeriesLines styling of the same entity
            ts.append(b.column("time").to_numpy().astype("timedelta64[ns]").astype(np.int64))
            vs.append(np.asarray(b.column("Scalars:scalars").to_pylist(), dtype=float))
        t, v = np.concatenate(ts), np.concatenate(vs)
        order = np.argsort(t, kind="stable")
        return t[order], v[order]

    def names(entity):
        for b in chunks[entity]:
            if "SeriesLines:names" in b.schema.names:
                return b.column("SeriesLines:names").to_pylist()[0]
        raise AssertionError(f"{entity} has no SeriesLines names")

    t, s = scalars("/signals")
    np.testing.assert_array_equal(t, np.round(sig["t"].to_numpy() * 1e9).astype(np.int64))
    np.testing.assert_array_equal(s[:, 0], sig["u"].to_numpy())
    np.testing.assert_array_equal(s[:, 1], sig["y"].to_numpy())
    assert names("/signals") == ["u", "y", "ŷ ls", "ŷ nc-ls", "ŷ rls"]
    _, rls = scalars("/params/rls")
    assert names("/params/rls") == ["a1 rls", "a2 rls", "b1 rls", "b2 rls"]
    np.testing.assert_array_equal(rls[:, 0], sig["theta_a1"].to_numpy())
    _, ls = scalars("/params/a2/ls")
    assert ls[:, 0] == pytest.approx([doc["estimates"]["ls"]["a"][1]] * 2)
    _, truth = scalars("/params/b2/truth")
    assert truth[:, 0] == pytest.approx([2.0, 2.0])
    _, x = scalars("/observer/x_hat")
    np.testing.assert_array_equal(x[:, 1], sig["x_hat2"].to_numpy())
    _, res = scalars("/residuals")
    assert names("/residuals") == ["y − ŷ ls", "y − ŷ nc-ls", "y − ŷ rls", "innovation y − ŷ"]
    for k, m in enumerate(("ls", "nc_ls", "rls")):
        np.testing.assert_array_equal(s[:, 2 + k], sig[f"y_hat_{m}"].to_numpy())
        np.testing.assert_array_equal(res[:, k], (sig["y"] - sig[f"y_hat_{m}"]).to_numpy())
    np.testing.assert_array_equal(res[:, 3], sig["innovation"].to_numpy())
    for e in ("/summary", "/estimates/ls"):
        assert e in chunks, e
    text = chunks["/summary"][0].column("TextDocument:text").to_pylist()[0]
    assert "fit %" in str(text) and "truth" in str(text)
    assert "**Residual test**" in str(text) and "**Selection**" in str(text)
    for m in ("ls", "nc-ls", "rls"):
        assert f"/residual_test/{m}/autocorrelation" in chunks, m
    assert "/alpha/profile" not in chunks
    exe = rerun_cli()
    if exe is None:
        pytest.skip("no rerun CLI (rerun-sdk installs one) next to python or on PATH")
    verify = subprocess.run(
        [exe, "rrd", "verify", str(run_dir / "report.rrd")], capture_output=True, text=True
    )
    assert verify.returncode == 0, verify.stderr


def read_signal_blocks(path) -> tuple[str, dict[str, np.ndarray]]:
    """(schema text, {field: values over the whole record}) of report.mcap's /fid/signals,
    one message per sample, decoded by the MCAP project's ROS 2 decoder (mcap-ros2-support),
    not by fid; ``log_time`` the messages' log times."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    parts: dict[str, list] = {}
    with open(path, "rb") as f:
        r = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = r.get_summary()
        (ch,) = [c for c in summary.channels.values() if c.topic == "/fid/signals"]
        schema = summary.schemas[ch.schema_id]
        assert (ch.message_encoding, schema.encoding) == ("cdr", "ros2msg")
        for _, _, m, msg in r.iter_decoded_messages(topics=["/fid/signals"]):
            parts.setdefault("log_time", []).append(m.log_time)
            for k in msg.__slots__:
                parts.setdefault(k, []).append(getattr(msg, k))
    return schema.data.decode(), {k: np.asarray(v) for k, v in parts.items()}


def test_mcap_report_content(run_dir):
    from mcap.reader import make_reader

    sig = pd.read_parquet(run_dir / "signals.parquet")
    with open(run_dir / "report.mcap", "rb") as f:
        r = make_reader(f)
        summary = r.get_summary()
        topics = {c.topic: c for c in summary.channels.values()}
        assert set(REPORT_TOPICS) <= set(topics)
        for c in topics.values():
            if c.topic != "/fid/signals":
                assert c.message_encoding == "json"
                assert summary.schemas[c.schema_id].encoding == "jsonschema"
        counts = summary.statistics.channel_message_counts
        assert counts[topics["/fid/signals"].id] == len(sig)  # one message per sample
        assert counts[topics["/fid/summary"].id] == 1
        # message indexes for every chunk (the indexed readers need them), zstd chunks
        assert all(c.message_index_offsets for c in summary.chunk_indexes)
        assert {c.compression for c in summary.chunk_indexes} == {"zstd"}
    text, values = read_signal_blocks(run_dir / "report.mcap")
    # each sample is logged (and published) at its time, in order
    assert values.pop("log_time").tolist() == [round(t * 1e9) for t in sig["t"].to_numpy()]
    fields = ["u", "y", "y_hat_ls", "y_hat_nc_ls", "y_hat_rls"]
    fields += ["theta_a1", "theta_a2", "theta_b1", "theta_b2", "theta_c1", "theta_c2"]
    fields += ["x_hat1", "x_hat2", "innovation"]
    assert list(values) == fields
    assert "\nfloat32 innovation" in text and "\nfloat64 y_hat_rls" in text
    for k in fields[:-1]:  # float64: bit for bit
        np.testing.assert_array_equal(values[k], sig[k].to_numpy(), err_msg=k)
    # the innovation y − x̂1 is display-only and derived: float32, each value the float32
    # nearest to signals.parquet's (exact; not merely within float32's 6e-8 relative step)
    inn = sig["innovation"].to_numpy()
    np.testing.assert_array_equal(values["innovation"], inn.astype(np.float32))
    assert not np.array_equal(values["innovation"], inn)  # float32 indeed
    exe = rerun_cli()
    if exe is None:
        pytest.skip("no rerun CLI (rerun-sdk installs one) next to python or on PATH")
    chk = subprocess.run(
        [exe, "mcap", "check", str(run_dir / "report.mcap")], capture_output=True, text=True
    )
    assert chk.returncode == 0, chk.stdout + chk.stderr


def test_html_is_self_contained_with_panels(run_dir):
    page = (run_dir / "report.html").read_text()
    assert page.count("data:image/png;base64,") == 7  # 6 panels + the Bode plot
    for title in (
        "Validation",
        "Residual autocorrelation and cross-correlation with u",
        "Input",
        "Output and model fits",
        "Parameter convergence",
        "Reconstructed pseudo-state",
        "Residuals and innovation",
        "Frequency response",
    ):
        assert title in page
    assert "<td><i>truth</i></td>" in page and "src='http" not in page and "<script" not in page
    assert "α search" not in page and "Order search" not in page and "class='split'" not in page


def test_reports_elsewhere_need_force_and_bad_run_dir(fid, run_dir, tmp_path):
    out = tmp_path / "x.rrd"
    out.write_text("keep")
    fid("report", run_dir, "--rrd", out, "--only", "rrd").assert_clean_error(5, "--force")
    assert out.read_text() == "keep"
    fid("report", tmp_path, "-q").assert_clean_error(4, "not a fid run directory")
    fid("report", run_dir, "--only", "pdf").assert_clean_error(3, "--only")


def test_open_without_display_says_how(fid, run_dir, tmp_path):
    d = tmp_path / "copy"
    shutil.copytree(run_dir, d)
    import os

    env_display = os.environ.pop("DISPLAY", None)
    try:
        r = fid("report", d, "--only", "rrd", "--open", "-q")
    finally:
        if env_display is not None:
            os.environ["DISPLAY"] = env_display
    assert r.rc == 0 and "no display here" in r.err and "rerun " in r.err


def _blueprint_views(rrd):
    """{view name: (class, origin, [query expressions])} from the recording's blueprint."""
    import rerun.chunk as rc

    reader = rc.RrdReader(rrd)
    views, queries = {}, {}
    for c in reader.stream(store=reader.blueprints()[0]):
        b, path = c.to_record_batch(), str(c.entity_path)
        if path.startswith("/view/") and path.endswith("/ViewContents"):
            queries[path.rsplit("/", 1)[0]] = b.column("ViewContents:query").to_pylist()[0]
        elif path.startswith("/view/") and path.count("/") == 2:  # not a view's properties
            row = {n.split(":")[1]: b.column(n).to_pylist()[0] for n in b.schema.names[3:]}
            views[path] = {k: v[0] if isinstance(v, list) else v for k, v in row.items()}
    return {
        v["display_name"]: (v["class_identifier"], v["space_origin"], queries.get(p, []))
        for p, v in views.items()
    }


def test_every_blueprint_view_selects_its_entities(run_dir):
    """Each view's query, resolved by rerun itself (the catalog's filter_contents over the
    recording served by rr.server), selects the entities it is meant to draw: none is empty.
    Rerun's queries take a trailing /** only; `fit/*/y_hat` selected nothing."""
    pytest.importorskip("datafusion", reason="rerun's catalog needs datafusion (the dev extra)")
    import rerun as rr

    views = _blueprint_views(run_dir / "report.rrd")
    expected = {
        "Input and output, with fits": {"/signals"},
        "Residuals and innovation": {"/residuals"},
        "Pseudo-states x̂": {"/observer/x_hat"},
        "Summary": {"/summary"},
        "Parameter convergence": {"/params/rls"}
        | {f"/params/{p}/{m}" for p in ("a1", "a2", "b1", "b2") for m in ("ls", "nc-ls", "truth")},
    }
    assert set(expected) <= set(views)
    with rr.server.Server(host="127.0.0.1", datasets={"run": [str(run_dir / "report.rrd")]}) as s:
        ds = s.client().get_dataset("run")
        for name, (kind, origin, query) in views.items():
            exprs = [q.replace("$origin", origin.rstrip("/") or "") for q in query]
            got = {
                str(c.entity_path) for c in ds.filter_contents(exprs).schema().component_columns()
            }
            assert got, (name, query)
            if name in expected:
                assert got == expected[name], (name, query)
            if kind == "TimeSeries":
                for e in got:  # every selected entity holds scalars: a line to draw
                    cols = ds.filter_contents([e]).schema().column_names()
                    assert any(c.endswith("Scalars:scalars") for c in cols), (name, e, cols)


def _wide_doc(run_dir):
    """The run's record with α, x(0) and a validation fit per estimate: 12 columns."""
    return FitRecord.from_json(_wide_json(run_dir))


def _wide_json(run_dir):
    """The run's fit.json with α, x(0) and a validation fit per estimate: 12 columns."""
    doc = json.loads((run_dir / "fit.json").read_text())
    for k, e in enumerate(doc["estimates"].values()):
        e.update(alpha=0.6012345 + k, std_alpha=0.00123, validation_fit_percent=97.1234)
        e.update(x0=[0.0101234, -0.0098765], std_x0=[0.00021, 0.00033])
    e["fit_percent"] = 100.0  # trailing zeros must survive: 100.0, not 100
    doc["alpha"] = {"mode": "auto", "estimate": 0.6012}
    doc["truth"].update(alpha=0.6, x0=[0.01, 0.01])
    return doc


@pytest.mark.parametrize("width", [80, 100, 200])
def test_terminal_table_never_cuts_a_number(run_dir, width):
    import io

    from fid.report import print_summary
    from fid.report._term_table import estimate_table_rows, format_sig

    doc = _wide_doc(run_dir)
    buf = io.StringIO()
    print_summary(doc, file=buf, width=width)
    out = buf.getvalue()
    lines = out.splitlines()
    assert "…" not in out and max(len(ln) for ln in lines) <= width
    # every cell, whole, somewhere in the output (value and ± std on their own lines)
    _, rows, _ = estimate_table_rows(doc)
    text = "\n".join(lines)
    for row in rows:
        for cell in row:
            for part in cell.split("\n"):
                assert part in text, part
    assert format_sig(100.0, 4) == "100.0" and format_sig(1.0, 4) == "1.000"
    assert format_sig(0.0004, 2) == "0.00040" and format_sig(12345.0, 4) == "1.234e+04"
    # the truth row has its x(0)
    truth = next(r for r in rows if r[0] == "truth")
    assert truth[-3:-1] == ["0.01000", "0.01000"]
    # the heading once, the log's path on one line (it was each table's title, wrapped at the
    # narrower second table's width inside the file name)
    assert out.count(doc.input.path) == 1 and lines[0].startswith("fid — ")
    assert any(doc.input.path in ln for ln in lines[:2])
    if width == 80:
        assert out.count("┏") >= 2  # too wide for 80 columns: split into tables
        assert "estimates (2 of " in out
    if width == 200:
        assert out.count("┏") == 1


def _png_size(b64: str) -> tuple[int, int]:
    import base64

    head = base64.b64decode(b64[:64])
    return int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")


def test_html_images_are_2x_with_zoom_and_residual_panels(run_dir):
    import re

    from fid.report._figures import zoom_window

    page = (run_dir / "report.html").read_text()
    assert '<meta name="viewport" content="width=device-width, initial-scale=1">' in page
    imgs = re.findall(r"<img alt='([^']*)' width='(\d+)' src='data:image/png;base64,([^']+)'", page)
    assert len(imgs) == page.count("<img ") == 7  # with the Bode plot
    sizes = {}
    for alt, width, data in imgs:
        w, h = _png_size(data)
        assert abs(w - 2 * int(width)) <= 1, alt  # 2 image pixels per CSS pixel
        sizes[alt] = (w, h)
    # residuals: one panel per series (3 fits + the innovation), taller than a single panel
    assert sizes["Residuals and innovation"][1] > 1.8 * sizes["Input"][1]
    # the zoom window: the last 25 slowest time constants, within [50 dt, a fifth of the record]
    doc = json.loads((run_dir / "fit.json").read_text())
    t = pd.read_parquet(run_dir / "signals.parquet")["t"].to_numpy()
    lo, hi = zoom_window(FitRecord.from_json(doc), t)
    assert hi == t[-1] and 50 * 0.01 - 1e-9 <= hi - lo <= 0.2 * t[-1] + 1e-9
    m = doc["model"]
    roots = np.abs(np.roots(m["den"]))
    assert hi - lo == pytest.approx(
        np.clip(25 * np.max(roots ** (-1 / m["alpha"])), 0.5, 0.2 * t[-1])
    )


def test_html_names_mcap_sources_and_truth_x0(run_dir, tmp_path):
    import re

    from fid.io import read_run
    from fid.report._html import write_html

    doc, cols = read_run(run_dir)
    wide = _wide_json(run_dir)
    wide["input"].update(
        format="mcap",
        selection={
            "u": {"topic": "/u<b>", "field": "data", "encoding": "cdr", "schema": "S"},
            "y": {"topic": "/y", "field": "v.x", "encoding": "json", "schema": "T"},
            "time": "header",
            "align": "zoh",
        },
    )
    write_html(tmp_path / "r.html", FitRecord.from_json(wide), cols, force=False)
    page = (tmp_path / "r.html").read_text()
    assert "u = <code>/u&lt;b&gt;</code> field <code>data</code> (cdr, S)" in page
    assert "y = <code>/y</code> field <code>v.x</code> (json, T)" in page
    assert "time from the header stamp; aligned by zoh" in page
    truth = re.search(r"<tr><td><i>truth</i></td>(.*?)</tr>", page).group(1)
    cells = re.findall(r"<td>(.*?)</td>", truth)
    assert cells[-3:-1] == ["0.010000", "0.010000"]  # x1(0), x2(0) of the simulation


def test_report_progress_bars(run_dir, tmp_path):
    """One bar per report, driven by the writers' progress calls, on a terminal; nothing with
    quiet or in a pipe (pytest's captured stderr is not a terminal)."""
    import io

    from rich.console import Console

    from fid.io import read_run
    from fid.report import report_progress, write_reports

    doc, cols = read_run(run_dir)
    calls = []
    buf = io.StringIO()
    console = Console(file=buf, force_terminal=True, width=100)
    targets = {k: tmp_path / f"r.{k}" for k in ("rrd", "mcap", "html")}
    with report_progress(list(targets), quiet=False, console=console) as tick:

        def spy(kind, done, total):
            calls.append((kind, done, total))
            tick(kind, done, total)

        write_reports(run_dir, doc, cols, force=False, progress=spy, **targets)
    for kind in targets:
        fractions = [d / t for k, d, t in calls if k == kind]
        assert len(fractions) >= 2 and fractions[-1] == 1.0, kind
        assert fractions == sorted(fractions), kind  # never backwards
    out = buf.getvalue()
    assert "report.rrd" in out and "report.mcap" in out and "100%" in out
    with report_progress(list(targets), quiet=True) as tick:
        tick("rrd", 1, 1)  # a no-op
    with report_progress(list(targets), quiet=False) as tick:  # stderr is not a terminal
        assert tick("rrd", 1, 2) is None


def test_html_wide_table_fits_the_page(run_dir, tmp_path):
    """12 columns (α, x(0), validation) fit a 1280-px window: headless Chromium lays the page
    out and a probe script (added to a copy; the report has none) compares the table's scroll
    width with its box. Skipped without Chromium."""
    exe = next(
        (
            shutil.which(n)
            for n in ("chromium", "chromium-browser", "google-chrome")
            if shutil.which(n)
        ),
        None,
    )
    if exe is None:
        pytest.skip("no headless Chromium here")
    from fid.io import read_run
    from fid.report._html import write_html

    _, cols = read_run(run_dir)
    write_html(tmp_path / "r.html", _wide_doc(run_dir), cols, force=False)
    probe = (
        "<script>const d = document.querySelector('div.wide');"
        "document.body.dataset.fits = String(d.scrollWidth <= d.clientWidth);</script></body>"
    )
    page = (tmp_path / "r.html").read_text().replace("</body>", probe)
    (tmp_path / "probe.html").write_text(page)
    p = subprocess.run(
        [
            exe,
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--no-first-run",
            f"--user-data-dir={tmp_path / 'profile'}",
            "--window-size=1280,900",
            "--dump-dom",
            (tmp_path / "probe.html").as_uri(),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert p.returncode == 0, p.stderr[-500:]
    assert 'data-fits="true"' in p.stdout


def test_zoom_sets_the_html_zoomed_window(run_dir, tmp_path):
    import re

    out = tmp_path / "z.html"
    _run("report", run_dir, "--only", "html", "--html", out, "--zoom", "5:7.5", "-q")
    page = out.read_text()
    assert "right, t = 5 … 7.5 s (set by --zoom)" in page
    default = (run_dir / "report.html").read_text()
    assert "(the last 25 time constants of the model)" in default
    img = "Output and model fits (simulated from u)"

    def panel(p):
        return re.search(rf"<img alt='{re.escape(img)}' width='\d+' src='([^']+)'", p)[1]

    assert panel(page) != panel(default)


@pytest.mark.parametrize(
    "zoom, message",
    [
        ("5", "--zoom must be START:END in seconds (e.g. 90:100), got '5'"),
        ("a:b", "--zoom must be START:END in seconds (e.g. 90:100), got 'a:b'"),
        ("7:5", "--zoom START:END needs finite START < END, got 7:5"),
        ("nan:5", "--zoom START:END needs finite START < END, got nan:5"),
        ("500:600", "--zoom 500:600 must hold 2 samples or more, holds 0: the record runs"),
    ],
)
def test_bad_zoom_is_one_line_exit_3_and_writes_nothing(run_dir, tmp_path, zoom, message):
    rrd = tmp_path / "x.rrd"
    r = run_in_process(
        "report", run_dir, "--rrd", rrd, "--html", tmp_path / "x.html", "--zoom", zoom
    )
    assert r.rc == 3
    assert r.err.strip().splitlines() == [r.err.strip()] and message in r.err, r.err
    assert "Traceback" not in r.err
    assert not rrd.exists() and not (tmp_path / "x.html").exists()  # checked before writing
