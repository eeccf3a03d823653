"""Injection: strings from files (topic, schema and column names, the pipeline description, file
names) are escaped wherever fid shows them — terminal, report.html and the .rrd summary."""

import json

import numpy as np
import pytest

from fid import cli
from fid.record import FitRecord

from .conftest import STRUCT

ESC = "\x1b]0;pwned\x07\x1b[2J\x1b[31m"  # retitle the terminal, erase it, recolour it
TAG = "<script>alert(1)</script>"


def _hostile_mcap(path, topic_u, topic_y):
    from tests.io.mcap_files import json_log

    n = 200
    t = 10_000_000 * np.arange(n)
    u = [{"data": float(np.sin(0.3 * i))} for i in range(n)]
    y = [{"data": float(np.cos(0.2 * i)) + 0.01 * i} for i in range(n)]
    json_log(path, {topic_u: (t, u), topic_y: (t, y)})
    return path


def test_inspect_and_errors_escape_control_characters(fid, tmp_path):
    p = _hostile_mcap(tmp_path / "esc.mcap", f"/u{ESC}", f"/y{ESC}")
    r = fid("inspect", p)
    assert r.rc == 0, r.err
    assert "\x1b" not in r.out and "\x07" not in r.out
    assert "/u\\x1b]0;pwned\\x07" in r.out
    line = fid("fit", p, "-o", tmp_path / "r", "--u", "/nope", "--y", "/y", *STRUCT).clean_error(
        4, "topic '/nope' not in"
    )
    assert "\x1b" not in line and "\\x1b" in line
    j = fid("inspect", p, "--json")
    assert "\x1b" not in j.out and json.loads(j.out)["channels"][0]["topic"].startswith("/")


def test_printable_escapes_c0_c1_and_bidi_controls():
    from fid.errors import printable

    assert printable("a\x1b[31mb") == "a\\x1b[31mb"
    assert printable("\x9b2J") == "\\x9b2J"  # C1 CSI
    assert printable("abc\u202eexe.txt") == "abc\\u202eexe.txt"
    assert printable("µ ≤ α, ü") == "µ ≤ α, ü"  # printable unicode is kept


def test_describe_value_never_shows_numpy_reprs():
    from fid.errors import describe_value

    assert describe_value(np.float64("nan")) == "nan"
    assert describe_value(np.int64(3)) == "3"
    assert describe_value(True) == "true"


@pytest.mark.parametrize("where", ["column", "description", "file name"])
def test_report_html_and_rrd_summary_escape_user_strings(fid, logs, tmp_path, where):
    import pandas as pd

    from fid.report._summary import summary_markdown

    d = pd.read_csv(logs / "s.csv")
    col = f"u{TAG}" if where == "column" else "u"
    name = f"x{TAG.replace('/', '')}.csv" if where == "file name" else "x.csv"
    src = tmp_path / name
    d.rename(columns={"u": col}).to_csv(src, index=False)
    args = ["fit", str(src), "-o", str(tmp_path / "r"), *STRUCT, "--method", "ls", "-q"]
    if where == "column":
        args += ["--u-col", col]
    if where == "description":
        p = tmp_path / "p.toml"
        p.write_text(f"description = {json.dumps(TAG)}\n")
        args += ["--pipeline", str(p)]
    assert cli.main(args) == 0
    assert cli.main(["report", str(tmp_path / "r"), "-q", "--only", "html"]) == 0
    page = (tmp_path / "r" / "report.html").read_text()
    assert "<script>alert" not in page and "<scriptalert" not in page
    doc = json.loads((tmp_path / "r" / "fit.json").read_text())
    md = summary_markdown(FitRecord.from_json(doc))
    # in the markdown, a user string is either escaped or inside a code span (where CommonMark
    # shows tags as text); outside code spans no tag from the user remains
    outside = md.split("`")[0::2]
    assert all("<script" not in part and "<scriptalert" not in part for part in outside), md


def test_rrd_summary_escapes_a_backtick_in_the_file_name(logs, tmp_path):
    # rendered by a CommonMark parser (markdown-it, rich's): the file name stays inside its code
    # span whatever backticks it holds, and markdown in a warning is shown, not applied
    from markdown_it import MarkdownIt

    from fid.report._summary import md_text, summary_markdown

    src = tmp_path / "x`<img src=x onerror=alert(1)>`.csv"
    src.write_bytes((logs / "s.csv").read_bytes())
    out = tmp_path / "r"
    assert cli.main(["fit", str(src), "-o", str(out), *STRUCT, "--method", "ls", "-q"]) == 0
    doc = json.loads((out / "fit.json").read_text())
    doc["warnings"] = ["column '[x](http://evil)' *bold* <b>raw</b>"]
    html = MarkdownIt("commonmark").render(summary_markdown(FitRecord.from_json(doc)))
    assert "<img" not in html and "&lt;img src=x onerror=alert(1)&gt;" in html
    assert "<a href" not in html and "<em>" not in html and "<b>" not in html
    assert str(src.name) in html.replace("&lt;", "<").replace("&gt;", ">")
    assert MarkdownIt("commonmark").render(md_text("a*b_c")).strip() == "<p>a*b_c</p>"


def test_report_summary_table_escapes_strings_from_fit_json(fid, clean_run, tmp_path):
    import shutil

    run = tmp_path / "run"
    shutil.copytree(clean_run, run)
    doc = json.loads((run / "fit.json").read_text())
    doc["input"]["path"] = f"/x/{ESC}a.csv"
    doc["warnings"] = [f"w{ESC}"]
    (run / "fit.json").write_text(json.dumps(doc))
    r = fid("report", run, "--only", "html")
    assert r.rc == 0, r.err
    assert "\x1b" not in r.out + r.err and "\x07" not in r.out + r.err
    assert "\\x1b" in r.out + r.err
