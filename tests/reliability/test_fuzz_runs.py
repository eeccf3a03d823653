"""Issue 24: the hostile fuzz of tests/reliability (seeded byte flips of MCAP logs) extended to
what reads a run — fid predict, fid export, fid batch (its task and its summary) and
fid.load_run — with seeded mutations of a real fit.json and batch.json: a node replaced by a
hostile value (another type, a huge or deep one, a non-finite number's text) or deleted, and
byte flips of the file. Every outcome is a result or a documented one-line error (exit 3 or 4;
FidError in the library), within the time limit, and nothing but the output is written."""

import json
import shutil

import numpy as np
import pytest

import fid as fidlib
from fid.errors import FidError

from .conftest import snapshot, timed, unchanged

FUZZ_SEEDS = range(24)
FLIP_SEEDS = range(8)
HOSTILE = [
    None,
    True,
    -1,
    0,
    2.5,
    1e308,
    -1e200,
    1e200,
    "",
    "x" * 10_000,
    "\x1b[2J",
    [],
    {},
    [1.0] * 5000,
    [[1.0, 2.0], [3.0]],
    {"schema": "fid.fit/1"},
    [[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[1]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]],
    "DELETE",
]


def _paths(node, at=()):
    """Every path into a JSON document (dict keys and list indices), the root excluded."""
    items = (
        node.items()
        if isinstance(node, dict)
        else enumerate(node)
        if isinstance(node, list)
        else ()
    )
    for k, v in items:
        yield (*at, k)
        if isinstance(v, (dict, list)) and len(at) < 6:
            yield from _paths(v, (*at, k))


def mutate(doc: dict, seed: int) -> tuple[dict, list[str]]:
    """A copy of ``doc`` with one to three nodes replaced or deleted, and what was done."""
    rng = np.random.default_rng(seed)
    doc = json.loads(json.dumps(doc))
    done = []
    for _ in range(int(rng.integers(1, 4))):
        paths = list(_paths(doc))
        if not paths:
            break
        path = paths[int(rng.integers(len(paths)))]
        value = HOSTILE[int(rng.integers(len(HOSTILE)))]
        node = doc
        for k in path[:-1]:
            node = node[k]
        if value == "DELETE":
            del node[path[-1]]
        else:
            node[path[-1]] = json.loads(json.dumps(value))  # a fresh copy: no shared node
        done.append(f"{'.'.join(map(str, path))} = {str(value)[:30]}")
    return doc, done


@pytest.fixture(scope="module")
def runs(tmp_path_factory, clean_run):
    """The clean run and, per seed, a copy whose fit.json is mutated."""
    base = tmp_path_factory.mktemp("fuzz")
    doc = json.loads((clean_run / "fit.json").read_text())
    out = {}
    for seed in FUZZ_SEEDS:
        d = base / f"run{seed}"
        shutil.copytree(clean_run, d)
        bad, done = mutate(doc, seed)
        (d / "fit.json").write_text(json.dumps(bad))
        out[seed] = (d, done)
    return out


def _ok_or_clean(r, codes=(3, 4)):
    if r.rc != 0:
        r.clean_error(r.rc)
        assert r.rc in codes, (r.rc, r.err)


@pytest.mark.parametrize("seed", FUZZ_SEEDS)
def test_a_mutated_fit_json_through_predict_export_and_load_run(fid, logs, runs, tmp_path, seed):
    run, done = runs[seed]
    out = tmp_path / "out"
    out.mkdir()
    before = snapshot(run, logs)
    try:
        fidlib.load_run(run).estimate()
    except FidError as exc:
        assert "\n" not in str(exc), done
    except Exception as exc:  # noqa: BLE001 - the point: nothing else may escape
        pytest.fail(f"{done}: fid.load_run raised {type(exc).__name__}: {exc}")
    _ok_or_clean(timed(fid, "predict", run, logs / "s.csv", "-o", out / "p.csv", "-q"))
    _ok_or_clean(timed(fid, "export", run, "-o", out / "m.json", "-q"))
    if (out / "m.json").exists():  # strict JSON: no NaN, no Infinity
        json.loads((out / "m.json").read_text(), parse_constant=lambda c: pytest.fail(c))
    if seed % 4 == 0:  # the report writers too (slower: a few seeds)
        r = timed(fid, "report", run, "-q", "--only", "html", "--html", out / "r.html")
        _ok_or_clean(r, codes=(4,))
    unchanged(before, run, logs)
    assert {p.name for p in out.iterdir()} <= {"p.csv", "m.json", "r.html"}


def test_a_folder_of_mutated_runs_summarises_with_one_row_each(fid, runs, clean_run, tmp_path):
    import csv

    folder = tmp_path / "batch"
    folder.mkdir()
    shutil.copytree(clean_run, folder / "clean")
    for seed, (run, _) in runs.items():
        shutil.copytree(run, folder / f"run{seed:02d}")
    before = snapshot(folder)
    r = timed(fid, "summary", folder, "-o", tmp_path / "s.csv")
    assert r.rc == 0, r.err
    rows = {row["log"]: row for row in csv.DictReader((tmp_path / "s.csv").open())}
    assert len(rows) == len(runs) + 1 and rows["clean"]["status"] == "ok"
    unchanged(before, folder)


@pytest.mark.parametrize("seed", FLIP_SEEDS)
def test_a_flipped_byte_in_fit_json(fid, logs, clean_run, tmp_path, seed):
    run = tmp_path / "run"
    shutil.copytree(clean_run, run)
    data = bytearray((run / "fit.json").read_bytes())
    rng = np.random.default_rng(1000 + seed)
    i = int(rng.integers(len(data)))
    data[i] ^= 1 << int(rng.integers(8))
    (run / "fit.json").write_bytes(bytes(data))
    _ok_or_clean(timed(fid, "predict", run, logs / "s.csv", "-o", tmp_path / "p.csv", "-q"))
    _ok_or_clean(timed(fid, "export", run, "-o", tmp_path / "m.json", "-q"))
    try:
        fidlib.load_run(run)
    except FidError:
        pass


@pytest.mark.parametrize("seed", FUZZ_SEEDS)
def test_a_mutated_batch_record_is_refitted_or_skipped_never_a_bug(logs, tmp_path, seed):
    """The batch task (what a worker runs) and the summary over a run folder whose batch.json
    was tampered with: the log is fitted again or skipped, and summarised, never a bug."""
    from fid import build_spec
    from fid.app.commands import summarise_dir
    from fid.batch import pipeline_hash, run_log

    out = tmp_path / "out"
    out.mkdir()
    spec = build_spec(alpha=0.6, n=2, m=2, methods="ls")
    h = pipeline_hash(spec, reports=None)
    first = run_log(str(logs / "s.csv"), "s", str(out), spec, pipeline_sha256=h, reports=None)
    assert first["status"] == "ok", first
    record = json.loads((out / "s" / "batch.json").read_text())
    bad, done = mutate(record, 500 + seed)
    (out / "s" / "batch.json").write_text(json.dumps(bad))
    res = run_log(str(logs / "s.csv"), "s", str(out), spec, pipeline_sha256=h, reports=None)
    assert res["status"] in ("ok", "failed") and "internal error" not in (res["error"] or ""), (
        done,
        res,
    )
    rows = summarise_dir(out, tmp_path / "s.csv", logs={"s": res["error"]})
    assert [r.log for r in rows] == ["s"], done
