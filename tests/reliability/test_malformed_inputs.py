"""Hostile and malformed inputs: each ends in its documented exit code and one escaped line.

Expectations are exact: the exit code, the words the line must hold, and for damaged MCAP files
that the data fid reads is either refused (exit 4) or equal, bit for bit, to what the undamaged
file gives (never silently different). Seeds of the byte flips are fixed.
"""

import json
import os
import struct

import numpy as np
import pytest

from fid.errors import DataError
from fid.io import load_mcap

from .conftest import STRUCT, first_chunk

LS = [*STRUCT, "--method", "ls", "-q", "--force"]
FLIP_SEEDS = range(8)


def _flip(src, dst, seed, lo=8, hi=None):
    data = bytearray(src.read_bytes())
    rng = np.random.default_rng(seed)
    i = int(rng.integers(lo, hi or len(data) - 8))
    data[i] ^= 1 << int(rng.integers(8))
    dst.write_bytes(bytes(data))
    return i


# --- MCAP: truncations and byte flips -----------------------------------------------------------


@pytest.mark.parametrize("keep", [0.1, 0.5, 0.9, 0.999])
def test_truncated_mcap_exits_4_or_recovers(fid, logs, tmp_path, keep):
    src = logs / "s.mcap"
    p = tmp_path / "cut.mcap"
    p.write_bytes(src.read_bytes()[: int(src.stat().st_size * keep)])
    fid("fit", p, "-o", tmp_path / "r", "--u", "/u", "--y", "/y", *LS).clean_error(
        4, "truncated or corrupt", "--recover"
    )
    r = fid("fit", p, "-o", tmp_path / "r", "--u", "/u", "--y", "/y", *LS, "--recover")
    if r.rc == 0:  # what could be read is fitted, and fit.json says the file was damaged
        doc = json.loads((tmp_path / "r" / "fit.json").read_text())
        assert any("--recover" in n for n in doc["input"]["notes"]), doc["input"]["notes"]
    else:  # too little before the cut: refused with a reason
        r.clean_error(4)


@pytest.mark.parametrize("reader", ["python", "rerun"])
def test_byte_flips_never_change_the_data_silently(logs, tmp_path, reader):
    src = logs / "s.mcap"
    clean = load_mcap(src, u="/u", y="/y", reader=reader)
    start, length, _ = first_chunk(src)
    outcomes = set()
    for seed in FLIP_SEEDS:
        p = tmp_path / f"flip{seed}.mcap"
        _flip(src, p, seed, lo=start, hi=start + length)  # inside the first chunk's bytes
        try:
            got = load_mcap(p, u="/u", y="/y", reader=reader)
        except DataError as exc:
            outcomes.add("refused")
            assert "\n" not in str(exc)
            continue
        outcomes.add("read")
        np.testing.assert_array_equal(got.u, clean.u)  # exact: no sample may differ
        np.testing.assert_array_equal(got.y, clean.y)
    assert "refused" in outcomes  # a flipped chunk byte fails the CRC on both readers


def test_byte_flips_anywhere_inspect_exits_0_or_4(fid, logs, tmp_path):
    src = logs / "s.mcap"
    for seed in FLIP_SEEDS:
        p = tmp_path / f"any{seed}.mcap"
        _flip(src, p, 100 + seed)
        for extra in ([], ["--recover"]):
            r = fid("inspect", p, *extra)
            assert r.rc in (0, 4), (seed, extra, r.err)
            if r.rc == 4:
                r.clean_error(4)
            else:
                assert r.err == "" and "\x1b" not in r.out


def test_huge_declared_record_length(fid, logs, tmp_path):
    p = tmp_path / "huge.mcap"
    data = bytearray((logs / "s.mcap").read_bytes())
    data[9:17] = struct.pack("<Q", 2**63)  # the Header record claims 8 EiB
    p.write_bytes(bytes(data))
    fid("inspect", p).clean_error(4, "claims more bytes than the file holds")
    fid("fit", p, "-o", tmp_path / "r", "--u", "/u", "--y", "/y", *LS).clean_error(4)
    assert not (tmp_path / "r").exists()


def test_damaged_large_mcap_on_the_rust_path_exits_4_within_seconds(fid, big_mcap, tmp_path):
    """Finding 1 (a hang of > 10 min) and 2 (a bad CRC accepted): a child process, 60 s at most."""
    from .conftest import spawn

    start, length, _ = first_chunk(big_mcap)
    p = tmp_path / "damaged.mcap"
    _flip(big_mcap, p, 0, lo=start + 4000, hi=start + 4001)  # the byte that hung rerun
    args = ["fit", p, "-o", tmp_path / "r", "--u", "/u", "--y", "/y", *LS]
    proc = spawn(*args)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 4, err
    assert err.strip().startswith("fid: error:") and "CRC" in err and len(err.splitlines()) == 1
    assert "\x1b" not in err and "ERROR" not in err  # no Rust log lines
    r = fid(*args, "--recover")  # in-process: the Python reader, which skips the chunk
    assert r.rc == 0, r.err
    doc = json.loads((tmp_path / "r" / "fit.json").read_text())
    assert doc["input"]["selection"]["reader"] == "python"
    assert any("skipped 1 damaged chunks" in n for n in doc["input"]["notes"])


def test_chunk_without_crc_is_not_read_by_the_rust_path(big_mcap, tmp_path):
    from fid.io._mcap_verify import verify_mcap

    p = tmp_path / "nocrc.mcap"
    data = bytearray(big_mcap.read_bytes())
    _, _, body = first_chunk(big_mcap)
    crc_at = body + 24  # after message_start_time, message_end_time, uncompressed_size
    data[crc_at : crc_at + 4] = b"\0\0\0\0"
    p.write_bytes(bytes(data))
    assert "no CRC" in verify_mcap(p)
    assert verify_mcap(big_mcap) is None
    got = load_mcap(p, u="/u", y="/y")  # auto: falls back to the Python reader, same data
    ref = load_mcap(big_mcap, u="/u", y="/y", reader="python")
    assert got.source.selection["reader"] == "python"
    np.testing.assert_array_equal(got.y, ref.y)


# --- tables -------------------------------------------------------------------------------------


def test_bom_csv_is_read(fid, logs, tmp_path):
    p = tmp_path / "bom.csv"
    p.write_bytes(b"\xef\xbb\xbf" + (logs / "s.csv").read_bytes())
    assert fid("fit", p, "-o", tmp_path / "r", *LS).rc == 0


def test_semicolon_csv(fid, logs, tmp_path):
    p = tmp_path / "semi.csv"
    p.write_text((logs / "s.csv").read_text().replace(",", ";"))
    fid("fit", p, "-o", tmp_path / "r", *LS).clean_error(4, "column 't' not in semi.csv")


def test_latin1_csv(fid, tmp_path):
    p = tmp_path / "latin.csv"
    p.write_bytes(b"t,u,y\n0,1,\xe9\n1,2,3\n")
    fid("fit", p, "-o", tmp_path / "r", *LS).clean_error(4, "not UTF-8")


@pytest.mark.parametrize("col", ["u", "y"])
def test_duplicate_columns(fid, tmp_path, col):
    p = tmp_path / "dup.csv"
    header = "t,u,u,y" if col == "u" else "t,u,y,y"
    p.write_text(header + "\n0,1,1,1\n1,2,2,3\n2,0,0,1\n")
    fid("fit", p, "-o", tmp_path / "r", *LS).clean_error(4, f"column {col!r} appears 2 times")


def test_unicode_and_newlines_in_names_are_escaped(fid, logs, tmp_path):
    name = "x\x1b[2Jy\nz"
    line = fid("fit", logs / "s.csv", "-o", tmp_path / "r", *LS, "--u-col", name).clean_error(4)
    assert "\x1b" not in line and "x\\x1b[2Jy\\nz" in line
    p = tmp_path / "uni.csv"
    p.write_text((logs / "s.csv").read_text().replace("t,u,y", "t,ü ν,y", 1))
    assert fid("fit", p, "-o", tmp_path / "r2", *LS, "--u-col", "ü ν").rc == 0


@pytest.mark.parametrize("kind", ["list", "struct"])
def test_nested_parquet_columns(fid, tmp_path, kind):
    import pyarrow as pa
    import pyarrow.parquet as pq

    n = 50
    t = pa.array([0.01 * i for i in range(n)])
    u = pa.array([[1.0]] * n) if kind == "list" else pa.array([{"a": 1.0}] * n)
    p = tmp_path / "nested.parquet"
    pq.write_table(pa.table({"t": t, "u": u, "y": t}), p)
    fid("fit", p, "-o", tmp_path / "r", *LS).clean_error(4, "column 'u'", "not numbers")


@pytest.mark.parametrize(
    "meta", ['"strings"', '{"model": 5}', "[1, 2]", '{"model": {"num": "x"}}', "nan"]
)
def test_hostile_fid_metadata_is_ignored(fid, tmp_path, meta):
    import pyarrow as pa
    import pyarrow.parquet as pq

    n = 200
    i = np.arange(n)
    tb = pa.table({"t": 0.01 * i, "u": np.sin(0.3 * i), "y": np.cos(0.2 * i) + 0.001 * i})
    p = tmp_path / "meta.parquet"
    pq.write_table(tb.replace_schema_metadata({"fid": meta}), p)
    r = fid("fit", p, "-o", tmp_path / "r", *LS)
    assert r.rc in (0, 7), r.err  # written, with or without a stable model (7)
    assert json.loads((tmp_path / "r" / "fit.json").read_text())["truth"] is None


def test_fifo_and_directory_inputs(fid, tmp_path):
    fifo = tmp_path / "pipe.csv"
    os.mkfifo(fifo)
    fid("fit", fifo, "-o", tmp_path / "r", *LS).clean_error(4, "is not a file")
    d = tmp_path / "dir.csv"
    d.mkdir()
    fid("fit", d, "-o", tmp_path / "r", *LS).clean_error(4, "is not a file")
    m = tmp_path / "dir.mcap"
    m.mkdir()
    fid("inspect", m).clean_error(4, "is not a file")


# --- pipeline files and settings ----------------------------------------------------------------


@pytest.mark.parametrize(
    ("toml", "needle"),
    [
        ("x = " + "[" * 5000 + "]" * 5000, "nested too deeply"),
        ("alpha = true\nn = 2\nm = 2", "alpha must be a number or 'auto', got true"),
        ("alpha = 0.6\nn = true\nm = 2", "n must be a number or 'auto', got true"),
        ("alpha = 0.6\nn = 2\nm = 2\ndescription = 5", "description must be a string of at most"),
        ("alpha = 0.6\nn = 2\nm = 2\nnc_max_iter = 1e9", "nc_max_iter must be an integer from 1"),
        ("alpha = 0.6\nn = 2\nm = 2\nsrivc_max_iter = 100000", "srivc_max_iter must be"),
        ("alpha = 0.6\nn = 2\nm = 2\nic = 1", "ic must be one of auto, on, off, got 1"),
        (
            "alpha = 0.6\nn = 2\nm = 2\nmax_order = true",
            "max-order must be an integer from 1 to 6, got true",
        ),
        ("alpha = 0.6\nn = 2\nm = 2\ntheta0 = [true]", "theta0 must be a list of numbers"),
        ("alpha = 0.6\nn = 2\nm = 2\nmethods = ['ls']\np0 = 10.0", "p0 is a setting of rls"),
        ("alpha = 0.6\nn = 2\nm = 2\nmethods = ['ls']\nnc_tol = 1e-3", "nc_tol is a setting of"),
        ("alpha = 0.6\nn = 1.5\nm = 2", "n must be an integer, got 1.5"),
        ("alpha = 0.6\nn = 2\nm = 2\nbogus = 1", "unknown key 'bogus'"),
    ],
)
def test_bad_pipeline_files(fid, logs, tmp_path, toml, needle):
    p = tmp_path / "p.toml"
    p.write_text(toml)
    fid("fit", logs / "s.csv", "-o", tmp_path / "r", "--pipeline", p, "-q").clean_error(3, needle)
    assert not (tmp_path / "r").exists()


def test_a_huge_unused_theta0_is_refused_before_the_fit(fid, logs, tmp_path):
    p = tmp_path / "p.toml"
    p.write_text("alpha = 0.6\nn = 2\nm = 2\ntheta0 = [" + ",".join(["0.1"] * 100_000) + "]")
    fid("fit", logs / "s.csv", "-o", tmp_path / "r", "--pipeline", p).clean_error(
        3, "theta0 must be one value or p ≤ 18 values, got 100000"
    )


@pytest.mark.parametrize(
    ("flags", "needle"),
    [
        (["--prefilter", "gpmf:omega=2,kappa=1000"], "kappa must be an integer from n to 20"),
        (["--prefilter", "svf:omega=1e300"], "omega must be at most 1e+09"),
        (["--prefilter", "svf:1e200,1"], "has a coefficient of 1e+200"),
        (["--prefilter", "gpmf:omega=1e6,kappa=20"], "has a coefficient of"),
        (["--ao", "nan,8"], "ao must be finite numbers, got nan"),
        (["--method", "rls", "--forgetting", "1e-300"], "forgetting must be in [0.5, 1]"),
        (["--method", "rls", "--p0", "1e308"], "p0 must be a positive number ≤ 1e+12"),
        (["--method", "rls", "--theta0", "nan"], "theta0 must be finite numbers, got nan"),
        (["--method", "ls", "--forgetting", "0.9"], "forgetting is a setting of rls"),
    ],
)
def test_bad_filter_and_rls_settings(fid, logs, tmp_path, flags, needle):
    r = fid("fit", logs / "s.csv", "-o", tmp_path / "r", *STRUCT, *flags, "-q")
    line = r.clean_error(3, needle)
    assert "np.float64" not in line and "LinAlgError" not in line


@pytest.mark.parametrize("grid", [["--duration", "1e9"], ["--dt", "1e-12"]])
def test_simulate_checks_the_sample_count_before_allocating(fid, tmp_path, grid):
    fid(
        "simulate", "-o", tmp_path / "x.csv", "--num", "1", "--den", "1,1", "--alpha", "0.8", *grid
    ).clean_error(3, "samples", "at most 1e+07")
    assert list(tmp_path.iterdir()) == []


def test_simulate_refuses_non_finite_output(fid, tmp_path):
    inp = tmp_path / "inp.csv"
    t = 0.01 * np.arange(200)
    u = np.where(t > 1, 1e307, 1.0)
    inp.write_text(
        "t,u\n" + "\n".join(f"{float(a)!r},{float(b)!r}" for a, b in zip(t, u, strict=True))
    )
    out = tmp_path / "y.csv"
    fid(
        "simulate", "-o", out, "--num", "1e10", "--den", "1,1", "--alpha", "0.8", "--input", inp
    ).clean_error(3, "is not finite", "overflows")
    assert not out.exists()


# --- fid report on damaged run folders ----------------------------------------------------------


def _run_copy(clean_run, tmp_path):
    import shutil

    d = tmp_path / "run"
    shutil.copytree(clean_run, d)
    return d


@pytest.mark.parametrize(
    ("content", "needle"),
    [
        (b'{"schema": "fid.fit/1"', "Expecting"),  # truncated
        (b"[" * 100_000, "nested too deeply"),
        (bytes(range(256)) * 4, "not UTF-8"),
        (b"[1, 2]", "the document must be an object, got an array"),
        (b'{"schema": "other/2"}', "schema must be 'fid.fit/1'"),
    ],
)
def test_report_on_a_bad_fit_json(fid, clean_run, tmp_path, content, needle):
    d = _run_copy(clean_run, tmp_path)
    (d / "fit.json").write_bytes(content)
    fid("report", d, "-q").clean_error(4, "fit.json is not a valid fid.fit/1 document", needle)
    assert sorted(p.name for p in d.iterdir()) == ["fit.json", "manifest.json", "signals.parquet"]


@pytest.mark.parametrize(
    ("path", "value", "needle"),
    [
        (("estimates", "ls", "a"), ["x"], "estimates.ls.a[0] must be a number or null"),
        (("structure", "n"), "2", "structure.n must be an integer, got a string"),
        (("structure", "n"), True, "structure.n must be an integer, got true or false"),
        (("input",), None, "input must be an object, got null"),
        (("warnings",), "w", "warnings must be an array"),
    ],
)
def test_report_on_a_wrong_typed_fit_json(fid, clean_run, tmp_path, path, value, needle):
    d = _run_copy(clean_run, tmp_path)
    doc = json.loads((d / "fit.json").read_text())
    node = doc
    for k in path[:-1]:
        node = node[k]
    node[path[-1]] = value
    (d / "fit.json").write_text(json.dumps(doc))
    fid("report", d, "-q").clean_error(4, "not a valid fid.fit/1 document", needle)


def test_report_on_a_corrupt_signals_parquet(fid, clean_run, tmp_path):
    d = _run_copy(clean_run, tmp_path)
    data = (d / "signals.parquet").read_bytes()
    (d / "signals.parquet").write_bytes(data[: len(data) // 2])
    fid("report", d, "-q").clean_error(4, "signals.parquet is not a readable Parquet file")


def test_fid_schema_accepts_every_fit_json_fid_writes(clean_run):
    from fid.io._schema import first_violation, fit_schema

    assert first_violation(json.loads((clean_run / "fit.json").read_text()), fit_schema()) is None


@pytest.mark.parametrize(
    ("rows", "needle"),
    [
        ("0,1,1\n0.01,nan,2\n0.02,1,3", "holds nan at row 2"),
        ("0,1,1\n0,2,2\n0.02,1,3", "repeated at row 2 (0.0 then 0.0)"),
    ],
)
def test_messages_show_numbers_not_numpy_reprs(fid, tmp_path, rows, needle):
    p = tmp_path / "x.csv"
    p.write_text("t,u,y\n" + rows + "\n")
    line = fid("fit", p, "-o", tmp_path / "r", *LS).clean_error(4, needle)
    assert "np." not in line and "float64" not in line
