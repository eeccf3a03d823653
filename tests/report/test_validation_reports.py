"""The validation, residual-test, α-search and order-search content of every report, read back:
the .rrd through RrdReader and `rerun rrd verify`, the .mcap through the mcap reader and
`rerun mcap check`, the HTML parsed, the terminal table from `fid report`, summary.csv.

Two real runs, made once per module: `--alpha auto` with three methods and a held-out fraction,
and `--n auto --m auto` (srivc, α given)."""

import copy
import io
import json
import shutil
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from fid.record import FitRecord, RunEntry
from fid.report._mcap_report import REPORT_TOPICS, VALIDATION_TOPICS
from tests.conftest import ROOT, rerun_cli, run_in_process

PAPER = ROOT / "sample_data" / "paper_example.csv"


def _fid(*args):
    r = run_in_process(*args, cwd=ROOT)
    assert r.rc == 0, r.err
    return r


def _make(tmp_path_factory, name, *fit_args, cli_report=True):
    """(RUN_DIR, the summary table `fid report` prints, fit.json) — the reports written by the
    command line, or by the library functions it calls."""
    run = tmp_path_factory.mktemp(name) / "run"
    _fid("fit", PAPER, "-o", run, "-q", *fit_args)
    if cli_report:
        out = _fid("report", run).out
    else:
        from fid.io import read_run
        from fid.report import default_report_paths, print_summary, write_reports

        doc, cols = read_run(run)
        write_reports(run, doc, cols, force=False, **default_report_paths(run))
        buf = io.StringIO()
        print_summary(doc, file=buf)
        out = buf.getvalue()
    return run, out, json.loads((run / "fit.json").read_text())


@pytest.fixture(scope="module")
def auto_run(tmp_path_factory):
    """α searched, three methods, the last 30 % held out."""
    return _make(
        tmp_path_factory,
        "auto",
        *("--alpha", "auto", "--n", "2", "--m", "2", "--method", "ls,srivc,oe"),
        *("--validate", "0.3"),
    )


@pytest.fixture(scope="module")
def order_run(tmp_path_factory):
    """n and m searched (BIC), α given, srivc only, no held-out data."""
    return _make(
        tmp_path_factory,
        "order",
        *("--alpha", "0.6", "--n", "auto", "--m", "auto", "--method", "srivc"),
        *("--max-order", "2"),
        cli_report=False,
    )


# --- helpers ----------------------------------------------------------------------------------


class _Tables(HTMLParser):
    """Every <table> of a page as rows of (row class, [cell texts]); the text of <p> elements."""

    def __init__(self):
        super().__init__()
        self.tables, self.paragraphs, self.images = [], [], []
        self._row = self._cell = self._p = None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "table":
            self.tables.append({"class": a.get("class"), "rows": []})
        elif tag == "tr":
            self._row = (a.get("class"), [])
            self.tables[-1]["rows"].append(self._row)
        elif tag in ("td", "th"):
            self._cell = []
        elif tag == "p":
            self._p = [a.get("class"), []]
        elif tag == "img":
            self.images.append(a.get("alt"))

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self._cell is not None:
            self._row[1].append(" ".join("".join(self._cell).split()))  # nbsp too
            self._cell = None
        elif tag == "p" and self._p is not None:
            self.paragraphs.append((self._p[0], " ".join("".join(self._p[1]).split())))
            self._p = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)
        if self._p is not None:
            self._p[1].append(data)


def _parse(page: str) -> _Tables:
    p = _Tables()
    p.feed(page)
    return p


def _table(parsed, cls):
    (t,) = [t for t in parsed.tables if t["class"] == cls]
    head, *rows = t["rows"]
    return head[1], rows


def _paragraph(parsed, start):
    hits = [(c, t) for c, t in parsed.paragraphs if t.startswith(start)]
    assert hits, (start, parsed.paragraphs)
    return hits[0]


def _rrd_chunks(path):
    import rerun.chunk as rc

    reader = rc.RrdReader(path)
    assert len(reader.recordings()) == 1 and len(reader.blueprints()) == 1
    chunks = {}
    for c in reader.stream():
        chunks.setdefault(c.entity_path, []).append(c.to_record_batch())
    return chunks


def _component(chunks, entity, name):
    """The one static value of a component (an AnyValues field or an archetype's component)."""
    for b in chunks[entity]:
        if name in b.schema.names:
            return b.column(name).to_pylist()[0]
    raise AssertionError(f"{entity} has no {name}: {[b.schema.names for b in chunks[entity]]}")


def _tensor(value):
    return np.asarray(value[0]["buffer"], dtype=float)


def _mcap(path):
    """{topic: (schema dict, [message dicts])}."""
    from mcap.reader import make_reader

    out = {}
    with open(path, "rb") as f:
        r = make_reader(f)
        summary = r.get_summary()
        for c in summary.channels.values():
            s = summary.schemas[c.schema_id]
            if c.topic == "/fid/signals":  # CDR samples (tests/report/test_reports.py)
                out[c.topic] = (s.data.decode(), [])
                continue
            assert c.message_encoding == "json" and s.encoding == "jsonschema"
            out[c.topic] = (json.loads(s.data), [])
        for _, ch, m in r.iter_messages(topics=list(VALIDATION_TOPICS) + ["/fid/summary"]):
            out[ch.topic][1].append(json.loads(m.data))
    return out


_TYPES = {
    "number": lambda v: isinstance(v, (int, float)) and not isinstance(v, bool),
    "integer": lambda v: isinstance(v, int) and not isinstance(v, bool),
    "string": lambda v: isinstance(v, str),
    "boolean": lambda v: isinstance(v, bool),
    "null": lambda v: v is None,
    "array": lambda v: isinstance(v, list),
    "object": lambda v: isinstance(v, dict),
}


def _conforms(value, schema, where="$"):
    """A small JSON Schema check (type, properties, required, items, enum) — the subset the
    report's schemas use; jsonschema is not a dependency."""
    assert isinstance(schema, dict), where
    types = schema.get("type")
    if types is not None:
        types = [types] if isinstance(types, str) else types
        assert all(t in _TYPES for t in types), (where, types)
        assert any(_TYPES[t](value) for t in types), (where, types, value)
    if "enum" in schema:
        assert value in schema["enum"], (where, value)
    if isinstance(value, dict):
        for k in schema.get("required", []):
            assert k in value, (where, k)
        for k, sub in schema.get("properties", {}).items():
            if k in value:
                _conforms(value[k], sub, f"{where}.{k}")
    if isinstance(value, list) and "items" in schema:
        for i, v in enumerate(value):
            _conforms(v, schema["items"], f"{where}[{i}]")


def _strip_new_keys(doc):
    """A fit.json as fid wrote it before validation, residual tests and the searches."""
    old = copy.deepcopy(doc)
    for k in (
        "alpha",
        "structure_search",
        "sampling",
        "validation",
        "selection_reason",
        "frequency_response",
    ):
        old.pop(k, None)
    for k in ("validation_fit_percent", "residual_test"):
        old["metrics"].pop(k, None)
    for e in old["estimates"].values():
        for k in (
            "validation_fit_percent",  # (alpha stays: fit.schema.json has always required it)
            "std_alpha",
            "corr_alpha_a1",
            "x0",
            "std_x0",
            "residual_test",
            "cov_ab",
            "cov",
        ):
            e.pop(k, None)
    return old


# --- α searched, validated ----------------------------------------------------------------------


@pytest.mark.slow  # auto_run: an α search over three methods (~10 s)
def test_auto_run_html_validation_alpha_and_split(auto_run):
    run, _, doc = auto_run
    page = (run / "report.html").read_text()
    parsed = _parse(page)
    head, rows = _table(parsed, "estimates")
    assert head[:7] == ["method", "a1", "a2", "b1", "b2", "fit % (estimation)", "val. fit %"]
    assert head[7:] == ["α", "residuals", "converged"]
    by_method = {r[0]: (cls, dict(zip(head, r, strict=True))) for cls, r in rows}
    assert set(by_method) == {"ls", "srivc", "oe"}
    for m, est in doc["estimates"].items():
        cls, cells = by_method[m]
        assert cells["val. fit %"] == f"{est['validation_fit_percent']:.3f}"
        assert cells["fit % (estimation)"] == f"{est['fit_percent']:.3f}"
        assert cells["residuals"].startswith("pass" if est["residual_test"]["passed"] else "FAIL")
        assert (cls == "sel") == (m == doc["selected"])
    oe = by_method["oe"][1]["α"]  # oe refines α: value ± std
    from fid.report._term_table import format_sig

    e = doc["estimates"]["oe"]
    assert oe == f"{format_sig(e['alpha'], 5)} ± {format_sig(e['std_alpha'], 2)}"
    # the Validation section: the data, the fit, the reason, the residual test
    assert "<h2 id='validation'>Validation</h2>" in page
    assert "3000 samples from t = 70.01 s" in _paragraph(parsed, "Data")[1]
    assert (
        f"{doc['metrics']['validation_fit_percent']:.3f} %"
        in _paragraph(parsed, "Validation fit")[1]
    )
    assert _paragraph(parsed, "Selection")[1] == "Selection " + doc["selection_reason"]
    cls, text = _paragraph(parsed, "Residual test")
    rt = doc["metrics"]["residual_test"]
    assert cls == ("pass" if rt["passed"] else "fail")
    assert rt["summary"] in text and "on the validation data" in text
    # α: the line, the note, the profile panel
    a = doc["alpha"]
    alpha_line = _paragraph(parsed, "α̂ =")[1]
    assert (
        f"{a['estimate']:.5g}" in alpha_line and f"corr(α, a1) = {a['corr_a1']:.3f}" in alpha_line
    )
    assert f"[{a['ci95'][0]:.4f}, {a['ci95'][1]:.4f}]" in alpha_line
    assert a["note"] in page
    assert parsed.images[:2] == [
        "Residual autocorrelation and cross-correlation with u",
        "α profile",
    ]
    assert "Input" in parsed.images and "Residuals and innovation" in parsed.images
    # the estimation/validation split is marked and explained
    assert "t = 70.01 s" in _paragraph(parsed, "In the plots below")[1]
    assert "Order search" not in page and "not uniform" not in page


@pytest.mark.slow  # auto_run: an α search over three methods (~10 s)
def test_auto_run_rrd(auto_run):
    run, _, doc = auto_run
    chunks = _rrd_chunks(run / "report.rrd")
    for m, est in doc["estimates"].items():
        rt = est["residual_test"]
        base = f"/residual_test/{m}"
        auto = _tensor(_component(chunks, f"{base}/autocorrelation", "BarChart:values"))
        lags = _tensor(_component(chunks, f"{base}/autocorrelation", "BarChart:abscissa"))
        np.testing.assert_array_equal(auto, rt["auto"][1:])  # ρ(0) = 1 left out of the chart
        np.testing.assert_array_equal(lags, np.arange(1, rt["lags"] + 1))
        cross = _tensor(_component(chunks, f"{base}/cross_correlation", "BarChart:values"))
        xl = _tensor(_component(chunks, f"{base}/cross_correlation", "BarChart:abscissa"))
        np.testing.assert_array_equal(cross, rt["cross"])
        np.testing.assert_array_equal(xl, rt["cross_lags"])
        up = _tensor(_component(chunks, f"{base}/autocorrelation/bound/upper", "BarChart:values"))
        assert up == pytest.approx([rt["auto_bound"]] * rt["lags"])
        lo = _tensor(
            _component(chunks, f"{base}/cross_correlation/peak_bound/lower", "BarChart:values")
        )
        assert lo == pytest.approx([-rt["cross_peak_bound"]] * len(rt["cross"]))
        assert _component(chunks, base, "passed") == [rt["passed"]]
        assert _component(chunks, base, "summary") == [rt["summary"]]
        assert _component(chunks, f"/estimates/{m}", "validation_fit_percent") == [
            pytest.approx(est["validation_fit_percent"])
        ]
        assert _component(chunks, f"/estimates/{m}", "residual_test_passed") == [rt["passed"]]
    assert _component(chunks, "/estimates/oe", "std_alpha") == [
        pytest.approx(doc["estimates"]["oe"]["std_alpha"])
    ]
    a = doc["alpha"]
    assert _component(chunks, "/alpha", "estimate") == [pytest.approx(a["estimate"])]
    assert _component(chunks, "/alpha", "std") == [pytest.approx(a["std"])]
    prof = sorted(a["profile"])
    assert _component(chunks, "/alpha", "profile_alpha") == pytest.approx([p[0] for p in prof])
    bars = _tensor(_component(chunks, "/alpha/profile", "BarChart:values"))
    assert bars.min() == 0.0 and bars.size == a["evaluations"]
    text = str(_component(chunks, "/summary", "TextDocument:text"))
    for needle in (
        "**Validation fit**",
        "**Residual test** PASSED" if doc["metrics"]["residual_test"]["passed"] else "FAILED",
        "**α search**",
        doc["selection_reason"],
        "| val. fit % |",  # the estimates table, split at 90 characters
        "| α |",
        "| residuals |",
        "held out",
    ):
        assert needle in text, needle


@pytest.mark.slow  # auto_run: an α search over three methods (~10 s)
def test_auto_run_mcap(auto_run):
    run, _, doc = auto_run
    topics = _mcap(run / "report.mcap")
    assert set(REPORT_TOPICS) <= set(topics)
    assert "theta_" not in topics["/fid/signals"][0]  # no rls: no θ̂(t)
    assert set(VALIDATION_TOPICS) <= set(topics)
    for topic, (schema, messages) in topics.items():
        if topic == "/fid/signals":
            continue  # a ros2msg schema, decoded in tests/report/test_reports.py
        assert schema["type"] == "object" and "properties" in schema, topic
        for m in messages:
            _conforms(m, schema)
    (summary,) = topics["/fid/summary"][1]
    assert summary["fit"] == doc  # the whole fit.json, new fields included
    v = summary["validation"]
    assert v["validation_fit_percent"] == pytest.approx(doc["metrics"]["validation_fit_percent"])
    assert v["residual_test_passed"] == doc["metrics"]["residual_test"]["passed"]
    assert v["residual_test_on"] == "validation" and v["alpha_mode"] == "auto"
    assert v["selection_reason"] == doc["selection_reason"] and v["order_searched"] is False
    assert "**Validation fit**" in summary["markdown"]
    tests = {m["method"]: m for m in topics["/fid/residual_test"][1]}
    assert set(tests) == set(doc["estimates"])
    for method, m in tests.items():
        rt = doc["estimates"][method]["residual_test"]
        assert m["auto"] == rt["auto"] and m["cross"] == rt["cross"]
        assert m["auto_lags"] == list(range(rt["lags"] + 1))
        assert m["cross_lags"] == rt["cross_lags"] and m["passed"] == rt["passed"]
        assert m["selected"] == (method == doc["selected"]) and m["on"] == "validation"
    (alpha,) = topics["/fid/alpha_profile"][1]
    assert alpha["alpha"] == sorted(p[0] for p in doc["alpha"]["profile"])
    assert alpha["estimate"] == doc["alpha"]["estimate"] and alpha["ci95"] == doc["alpha"]["ci95"]


@pytest.mark.slow  # auto_run: an α search over three methods (~10 s)
def test_auto_run_terminal_summary(auto_run):
    _, out, doc = auto_run
    # existing columns first, the new ones appended (in a second table when 80 columns are
    # too few: every header line starts with the method column)
    head = " ".join(ln for ln in out.splitlines() if "method" in ln)
    assert head.index("method") < head.index("a1") < head.index("fit %") < head.index("resid.")
    assert "val." in out and " α " in head
    assert "…" not in out and max(len(ln) for ln in out.splitlines()) <= 80
    assert f"selected {doc['selection_reason'][:40]}" in " ".join(out.split())
    assert "residual test" in out and "α search: α̂ =" in out
    assert "validation data" in out and "held out" in out


# --- n, m searched ----------------------------------------------------------------------------


def test_order_run_reports(order_run):
    run, out, doc = order_run
    search = doc["structure_search"]
    parsed = _parse((run / "report.html").read_text())
    head, rows = _table(parsed, "order")
    assert head[:4] == ["n", "m", "α", "p"] and "BIC" in head and "val. fit %" in head
    assert len(rows) == len(search["table"])
    chosen = [r for cls, r in rows if cls == "sel"]
    assert len(chosen) == 1 and chosen[0][-1] == "← chosen"
    assert (int(chosen[0][0]), int(chosen[0][1])) == (search["chosen"]["n"], search["chosen"]["m"])
    bic = head.index("BIC")
    assert [float(r[bic]) for _, r in rows] == pytest.approx(
        [r["bic"] for r in search["table"]], abs=0.06
    )
    ehead, _ = _table(parsed, "estimates")
    assert "α" not in ehead and "val. fit %" not in ehead and "residuals" in ehead
    assert "no held-out data" in _paragraph(parsed, "Data")[1]
    assert "α profile" not in parsed.images and "In the plots below" not in str(parsed.paragraphs)
    assert "on the estimation data" in _paragraph(parsed, "Residual test")[1]
    # terminal: the order table after the estimates
    assert "order search: chose n = 2, m = 2" in " ".join(out.split()) and "← chosen" in out
    assert "α search" not in out
    # rrd: the order table in the summary; no α profile
    chunks = _rrd_chunks(run / "report.rrd")
    text = str(_component(chunks, "/summary", "TextDocument:text"))
    assert "**Order search** chose n = 2, m = 2" in text and "← chosen" in text
    assert "/alpha/profile" not in chunks and "/residual_test/srivc/autocorrelation" in chunks
    # mcap: a residual test, no α profile
    topics = _mcap(run / "report.mcap")
    assert "/fid/alpha_profile" not in topics
    (m,) = topics["/fid/residual_test"][1]
    assert m["method"] == "srivc" and m["on"] == "estimation"
    (summary,) = topics["/fid/summary"][1]
    assert summary["validation"]["order_searched"] is True
    assert summary["validation"]["validation_fit_percent"] is None


# --- batch summary, old fit.json, the less common cases -----------------------------------------


@pytest.mark.slow  # auto_run: an α search over three methods (~10 s)
def test_batch_summary_appends_the_new_columns(auto_run, order_run, tmp_path):
    from fid.report import write_summary

    runs = [
        RunEntry(log="auto", doc=FitRecord.from_json(auto_run[2]), error=None),
        RunEntry(log="order", doc=FitRecord.from_json(order_run[2]), error=None),
        RunEntry(log="old", doc=FitRecord.from_json(_strip_new_keys(order_run[2])), error=None),
        RunEntry(log="bad", doc=None, error="need at least 2 samples, got 1"),
    ]
    write_summary(tmp_path / "s.csv", runs, force=True)
    write_summary(tmp_path / "s.parquet", runs, force=True)
    for s in (pd.read_csv(tmp_path / "s.csv"), pd.read_parquet(tmp_path / "s.parquet")):
        cols = list(s.columns)
        assert cols[:5] == ["log", "status", "input", "method", "alpha"]
        old_end = cols.index("error")
        assert cols[old_end - 2 : old_end + 1] == ["fit_percent", "warnings", "error"]
        assert cols[old_end + 1 :] == [
            "validation_fit_percent",
            "residual_test",
            "alpha_mode",
            "std_alpha",
            "n",
            "m",
            "selection_reason",
        ]
        a, o, old, bad = (s.iloc[i] for i in range(4))
        assert a["validation_fit_percent"] == pytest.approx(
            auto_run[2]["metrics"]["validation_fit_percent"]
        )
        assert a["alpha_mode"] == "auto" and a["std_alpha"] > 0
        assert a["selection_reason"] == auto_run[2]["selection_reason"]  # commas survive
        assert o["residual_test"] in ("pass", "fail") and np.isnan(o["validation_fit_percent"])
        assert o["alpha_mode"] == "given" and o["n"] == 2
        assert old["status"] == "ok" and old["alpha_mode"] == "given"
        assert bad["status"] == "failed" and "need at least" in bad["error"]


@pytest.fixture(scope="module")
def old_run(order_run, tmp_path_factory):
    """The order run's reports rewritten from a fit.json as written before these fields: (RUN_DIR,
    the old fit.json, the terminal table)."""
    from fid.io import read_run
    from fid.report import default_report_paths, print_summary, write_reports

    tmp_path = tmp_path_factory.mktemp("old")
    run = tmp_path / "old"
    shutil.copytree(order_run[0], run)
    doc, cols = read_run(run)
    old = FitRecord.from_json(_strip_new_keys(doc.to_json()))
    (run / "fit.json").write_text(json.dumps(old.to_json()))
    write_reports(run, old, cols, force=False, **default_report_paths(run))
    with open(tmp_path / "t.txt", "w") as f:
        print_summary(old, file=f)
    return run, old, (tmp_path / "t.txt").read_text()


def test_old_fit_json_still_reports(old_run):
    """A fit.json written before these fields: every writer, the table and the summary."""
    from fid.report import summary_markdown

    run, old, out = old_run
    assert "fit %" in out and "resid." not in out and "validation" not in out
    page = (run / "report.html").read_text()
    assert "Validation" not in page and page.count("data:image/png;base64,") == 4
    topics = _mcap(run / "report.mcap")
    assert not set(VALIDATION_TOPICS) & set(topics)
    assert "Residual test" not in summary_markdown(old)


@pytest.mark.parametrize(
    "which", [pytest.param("auto_run", marks=pytest.mark.slow), "order_run", "old_run"]
)
@pytest.mark.parametrize(
    "check",
    [("rrd", "verify", "report.rrd"), ("mcap", "check", "report.mcap")],
    ids=["rrd", "mcap"],
)
def test_rerun_cli_accepts_the_reports(which, check, request):
    """`rerun rrd verify` and `rerun mcap check` (Rerun's own readers) accept every report."""
    exe = rerun_cli()
    if exe is None:
        pytest.skip("no rerun CLI (rerun-sdk installs one) next to python or on PATH")
    run = request.getfixturevalue(which)[0]
    kind, verb, name = check
    p = subprocess.run([exe, kind, verb, str(run / name)], capture_output=True, text=True)
    assert p.returncode == 0, p.stdout + p.stderr


@pytest.mark.slow  # auto_run: an α search over three methods (~10 s)
def test_html_sampling_data_validation_and_hit_bound(auto_run, tmp_path):
    """The cases the two runs do not reach: a non-uniform log, validation on another log, an α
    search at its bound, a failed residual test, x(0) estimated."""
    from fid.io import read_run
    from fid.report._html import write_html

    rec, cols = read_run(auto_run[0])
    doc = rec.to_json()
    doc["sampling"] = {"uniform": False, "note": "t steps vary (0.008 … 0.012 s): fitted on a grid"}
    doc["validation"] = {
        "kind": "data",
        "path": "other.csv",
        "sha256": "ab" * 32,
        "n_estimation": 10001,
        "n_validation": 5000,
        "note": "simulated from rest (x(0) = 0): the file's initial state is unknown",
    }
    doc["alpha"]["hit_bound"] = "upper"
    sel = doc["estimates"][doc["selected"]]
    sel["residual_test"]["white"] = sel["residual_test"]["passed"] = False
    doc["metrics"]["residual_test"].update({"white": False, "passed": False, "on": "validation"})
    sel["x0"], sel["std_x0"] = [0.01, 0.02], [0.001, 0.002]
    write_html(tmp_path / "r.html", FitRecord.from_json(doc), cols, force=True)
    page = (tmp_path / "r.html").read_text()
    parsed = _parse(page)
    assert "not uniform: t steps vary" in _paragraph(parsed, "Sampling")[1]
    assert _paragraph(parsed, "Sampling")[0] == "warn"
    data = _paragraph(parsed, "Data")[1]
    assert "other.csv" in data and "5000 samples" in data and "abababababab…" in data
    assert "hit the upper bound" in _paragraph(parsed, "Warning")[1]
    assert _paragraph(parsed, "Residual test")[0] == "fail"
    assert "In the plots below" not in page  # no split on the time axis for another log
    head, rows = _table(parsed, "estimates")
    cells = {r[0]: dict(zip(head, r, strict=True)) for _, r in rows}
    assert cells[doc["selected"]]["x1(0)"] == "0.010000 ± 0.0010"
    assert cells[doc["selected"]]["x2(0)"] == "0.020000 ± 0.0020"
    assert cells[doc["selected"]]["residuals"] == "FAIL (not white)"


@pytest.mark.slow  # auto_run: an α search over three methods (~10 s)
def test_html_screenshot(auto_run, tmp_path):
    """Headless Chromium renders the page (a person can look at the PNG); skipped without it."""
    exe = (
        shutil.which("chromium")
        or shutil.which("chromium-browser")
        or shutil.which("google-chrome")
    )
    if exe is None:
        pytest.skip("no headless Chromium here")
    shot = tmp_path / "report.png"
    p = subprocess.run(
        [
            exe,
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--hide-scrollbars",
            "--window-size=1200,4800",
            f"--screenshot={shot}",
            Path(auto_run[0] / "report.html").as_uri(),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert p.returncode == 0 and shot.is_file(), p.stderr
    from PIL import Image

    img = np.asarray(Image.open(shot).convert("L"), dtype=float)
    assert img.shape == (4800, 1200) and img.std() > 10  # not a blank page
