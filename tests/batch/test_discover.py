"""LOGS -> logs with run names: files, folders, globs; colliding names get a stable hash."""

import hashlib

import pytest

from fid.batch import discover_logs
from fid.errors import DataError


def _touch(p):
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text("t,u,y\n")
    return p


def test_colliding_names_are_distinct_and_stable(tmp_path):
    a1 = _touch(tmp_path / "x" / "a.csv")
    a2 = _touch(tmp_path / "y" / "a.csv")
    a3 = _touch(tmp_path / "y" / "a.mcap")
    b = _touch(tmp_path / "y" / "b.parquet")
    logs = discover_logs([tmp_path / "x", tmp_path / "y"])
    names = {lg.path: lg.name for lg in logs}
    assert len(set(names.values())) == 4
    assert names[str(b.resolve())] == "b"
    for p in (a1, a2, a3):  # a-<first 8 hex of sha256(resolved path)>
        h = hashlib.sha256(str(p.resolve()).encode()).hexdigest()[:8]
        assert names[str(p.resolve())] == f"a-{h}"
    # the same LOGS in another order, or by glob, give the same names
    again = discover_logs([str(tmp_path / "y" / "*"), tmp_path / "x" / "a.csv"])
    assert {lg.path: lg.name for lg in again} == names


def test_a_file_given_twice_is_one_log_and_hidden_names_are_made_visible(tmp_path):
    f = _touch(tmp_path / ".hidden.csv")
    logs = discover_logs([f, tmp_path / "." / ".hidden.csv"])
    assert [lg.name for lg in logs] == ["_hidden"]


def test_recursive_glob(tmp_path):
    _touch(tmp_path / "d" / "e" / "deep.csv")
    _touch(tmp_path / "d" / "notes.txt")
    assert [lg.name for lg in discover_logs([f"{tmp_path}/**/*"])] == ["deep"]


@pytest.mark.parametrize(
    "item, message",
    [
        ("missing.csv", "does not exist"),
        ("notes.txt", "must be .csv, .parquet or .mcap, got '.txt'"),
        ("empty", "holds no .csv, .parquet or .mcap log"),
        ("nothing*.csv", "matches no .csv, .parquet or .mcap log"),
    ],
)
def test_bad_logs_are_named(tmp_path, item, message):
    (tmp_path / "notes.txt").write_text("x")
    (tmp_path / "empty").mkdir()
    with pytest.raises(DataError, match=message.replace("(", r"\(").replace(".", r"\.")):
        discover_logs([tmp_path / item])
