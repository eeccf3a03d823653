"""Issue 24, items 6 and 9: every size a user or a file can set is bounded where the numerics
stay meaningful, refused at once with the bound in the message (the hangs of issue 24 took
45 s to forever), and the messages of item 9 say what is wrong in one short line."""

import json

import pytest

from .conftest import STRUCT, snapshot, timed, unchanged

LS = [*STRUCT, "--method", "ls", "-q"]
QUICK = 20.0  # a refusal before any work: seconds, not minutes


def test_n_is_bounded(fid, logs, tmp_path):
    timed(
        fid,
        "fit",
        logs / "s.csv",
        "-o",
        tmp_path / "r",
        "--alpha",
        "0.6",
        "--n",
        "100",
        "--m",
        "2",
        "--method",
        "ls",
        limit=QUICK,
    ).clean_error(3, "n must be at most 20")
    assert not (tmp_path / "r").exists()


def test_a_huge_u_col_list_is_refused_at_once(fid, logs, tmp_path):
    names = ",".join(f"u{i}" for i in range(1_000_000))
    r = timed(fid, "fit", logs / "s.csv", "-o", tmp_path / "r", *LS, "--u-col", names, limit=QUICK)
    line = r.clean_error(3, "at most 16 inputs; 1000000 are named")
    assert len(line) < 200


@pytest.mark.parametrize("den", [5001, 22])
def test_simulate_bounds_the_denominator(fid, tmp_path, den):
    coefficients = ",".join(["1"] * den)
    out = tmp_path / "x.csv"
    timed(
        fid,
        "simulate",
        "-o",
        out,
        "--num",
        "1",
        "--den",
        coefficients,
        "--alpha",
        "0.5",
        limit=QUICK,
    ).clean_error(3, f"den has {den} coefficients", "at most n = 20")
    assert not out.exists()


def test_a_deep_dotted_key_is_refused_before_parsing(fid, logs, tmp_path):
    p = tmp_path / "deep.toml"
    p.write_text("alpha = 0.6\n" + "a" + ".a" * 100_000 + " = 1\n")
    timed(
        fid, "fit", logs / "s.csv", "-o", tmp_path / "r", "--pipeline", p, limit=QUICK
    ).clean_error(3, "nested 100001 levels deep; at most 32")


def test_a_100_mb_pipeline_file_is_refused_unread(fid, logs, tmp_path):
    p = tmp_path / "huge.toml"
    with open(p, "wb") as f:  # sparse: 100 MB without writing them
        f.truncate(100 << 20)
    timed(
        fid, "fit", logs / "s.csv", "-o", tmp_path / "r", "--pipeline", p, limit=QUICK
    ).clean_error(3, "holds 104857600 bytes; at most 1 MiB")


def test_a_long_description_is_refused(fid, logs, tmp_path):
    p = tmp_path / "p.toml"
    p.write_text('alpha = 0.6\nn = 2\nm = 2\ndescription = "' + "x" * 200_000 + '"\n')
    timed(fid, "fit", logs / "s.csv", "-o", tmp_path / "r", "--pipeline", p).clean_error(
        3, "description must be a string of at most 10000 characters, got 200000 characters"
    )


def test_a_huge_methods_list_gives_a_short_line(fid, logs, tmp_path):
    p = tmp_path / "p.toml"
    p.write_text("alpha = 0.6\nn = 2\nm = 2\nmethods = [" + ",".join(['"nope"'] * 100_000) + "]\n")
    r = timed(fid, "fit", logs / "s.csv", "-o", tmp_path / "r", "--pipeline", p)
    line = r.clean_error(3, "methods lists 100000 names")
    assert len(line) < 300


def test_every_error_line_is_cut(fid, tmp_path):
    name = "x" * 100_000 + ".csv"  # an error quoting a path of 100 000 characters
    r = timed(fid, "fit", tmp_path / name, "-o", tmp_path / "r", *LS)
    assert r.rc in (2, 4, 5) and len(r.lines()) == 1 and len(r.lines()[0]) <= 2100, r.err[:200]


def test_a_csv_with_a_100_mb_header_line(fid, tmp_path):
    p = tmp_path / "wide.csv"
    with open(p, "wb") as f:
        f.write(b"t,u,y")
        f.truncate(100 << 20)  # no newline in the first 100 MB
    timed(fid, "fit", p, "-o", tmp_path / "r", *LS, limit=QUICK).clean_error(
        4, "the header line of wide.csv is longer than 1 MiB"
    )


def _mcap(path, key):
    from mcap.writer import Writer

    with open(path, "wb") as f:
        w = Writer(f)
        w.start()
        sid = w.register_schema(name="x", encoding="jsonschema", data=b"{}")
        cu = w.register_channel(topic="/u", message_encoding="json", schema_id=sid)
        cy = w.register_channel(topic="/y", message_encoding="json", schema_id=sid)
        for i in range(300):
            t = i * 10_000_000
            u = {key: float(i % 7), "c": 1.0}
            w.add_message(cu, log_time=t, data=json.dumps(u).encode(), publish_time=t)
            y = {"data": float((i * i) % 5)}
            w.add_message(cy, log_time=t, data=json.dumps(y).encode(), publish_time=t)
        w.finish()
    return path


@pytest.mark.parametrize("key", ["a.b", "x\x1b[31m", "v[0]", 'q"uote', "a:b"])
def test_an_mcap_field_is_selected_as_fid_inspect_lists_it(fid, tmp_path, key):
    p = _mcap(tmp_path / "k.mcap", key)
    r = fid("inspect", p, "--json")
    assert r.rc == 0, r.err
    fields = next(c for c in json.loads(r.out)["channels"] if c["topic"] == "/u")["numeric_fields"]
    listed = next(f for f in fields if f != "c")
    assert listed.startswith('["') and "\x1b" not in r.out
    assert (
        timed(
            fid,
            "fit",
            p,
            "-o",
            tmp_path / "r",
            "--u",
            f"/u:{listed}",
            "--y",
            "/y",
            "--alpha",
            "0.6",
            "--n",
            "1",
            "--m",
            "1",
            "--method",
            "ls",
            "-q",
        ).rc
        in (0, 7)  # the field is read and fitted (y is noise: ls may give no stable model)
    )
    doc = json.loads((tmp_path / "r" / "fit.json").read_text())
    assert doc["input"]["n_samples"] == 300


def test_simulate_inputs_are_bounded(fid, tmp_path):
    nums = [a for _ in range(17) for a in ("--num", "1")]
    timed(
        fid,
        "simulate",
        "-o",
        tmp_path / "x.csv",
        *nums,
        "--den",
        "1,1",
        "--alpha",
        "0.5",
        limit=QUICK,
    ).clean_error(3, "at most 16 inputs")


def test_no_raw_library_warning_reaches_the_terminal(fid, logs, tmp_path):
    before = snapshot(logs)
    r = timed(
        fid, "fit", logs / "s.csv", "-o", tmp_path / "r", *STRUCT, "--method", "ls", "--u0", "1e308"
    )
    assert all(ln.startswith("fid: ") or not ln.strip() for ln in r.err.splitlines()), r.err
    assert "RuntimeWarning:" not in r.err  # the raw form is "file:line: RuntimeWarning: …"
    r = timed(fid, "fit", logs / "s.csv", "-o", tmp_path / "r2", *LS, "--u0", "1e308")
    assert "warning" not in r.err.replace("fid: error", ""), r.err  # -q: none at all
    unchanged(before, logs)


def test_the_memory_a_fit_needs_is_said_before_it_starts(fid, logs, tmp_path, monkeypatch):
    import fid.pipeline.memory as memory
    from fid import build_spec

    monkeypatch.setattr(memory, "MIN_CHECKED", 0)  # a small log stands in for a huge one
    need = memory.fit_memory(1001, build_spec(alpha=0.6, n=2, m=2))
    monkeypatch.setattr(memory, "available_memory", lambda: (need // 2, "a test limit"))
    r = timed(fid, "fit", logs / "s.csv", "-o", tmp_path / "r", *STRUCT, limit=QUICK)
    r.clean_error(4, "the fit of 1001 samples with ls, nc-ls, rls, srivc, oe needs about")
    assert "a test limit" in r.err and not (tmp_path / "r").exists()
    monkeypatch.setattr(memory, "available_memory", lambda: (int(need / 0.9), "a test limit"))
    r = timed(fid, "fit", logs / "s.csv", "-o", tmp_path / "r", *STRUCT)
    assert r.rc == 0 and r.err.startswith("fid: warning: the fit of 1001 samples"), r.err
    assert "it may run out" in r.err


def test_memory_estimate_grows_with_the_log_and_the_methods():
    from fid import build_spec
    from fid.pipeline.memory import fit_memory

    five, one = build_spec(alpha=0.6, n=2, m=2), build_spec(alpha=0.6, n=2, m=2, methods="ls")
    assert fit_memory(10**7, five) == 10 * fit_memory(10**6, five)
    assert fit_memory(10**6, one) < fit_memory(10**6, five)
    # docs/performance.md: all five at 1e6 peak at 907–987 MiB, ~200 MB of it imports
    assert 0.6e9 < fit_memory(10**6, five) < 0.9e9
