"""fid.io._tables: CSV and Parquet columns as float64, or one DataError naming the problem."""

import hashlib

import numpy as np
import pandas as pd
import pytest

from fid.errors import DataError
from fid.io._tables import (
    TABLE_READERS,
    check_input_file,
    file_sha256,
    read_columns,
    read_metadata,
)


def test_sha256_of_the_bytes(tmp_path):
    p = tmp_path / "x.csv"
    p.write_bytes(b"t,u,y\n" * 100_000)  # more than one 1 MiB block
    assert file_sha256(p) == hashlib.sha256(p.read_bytes()).hexdigest()


def test_check_input_file(tmp_path):
    with pytest.raises(DataError, match="input '.*missing.csv' does not exist"):
        check_input_file(tmp_path / "missing.csv", TABLE_READERS)
    with pytest.raises(DataError, match="is not a file"):
        check_input_file(tmp_path, TABLE_READERS)
    (tmp_path / "x.txt").write_text("")
    with pytest.raises(DataError, match="must be one of .csv, .parquet, .pq, got '.txt'"):
        check_input_file(tmp_path / "x.txt", TABLE_READERS)
    (tmp_path / "X.PQ").write_text("")
    assert check_input_file(tmp_path / "X.PQ", TABLE_READERS) == "parquet"


@pytest.mark.parametrize("ext", ["csv", "parquet"])
def test_columns_as_float64_in_both_formats(tmp_path, ext):
    df = pd.DataFrame({"t": [0, 1, 2], "u": [1.5, -2.0, 0.25], "flag": [True, False, True]})
    p = tmp_path / f"x.{ext}"
    df.to_csv(p, index=False) if ext == "csv" else df.to_parquet(p)
    cols, found = read_columns(p, ["t", "flag"])
    assert found == ["t", "u", "flag"]
    assert all(v.dtype == np.float64 for v in cols.values())
    np.testing.assert_array_equal(cols["t"], [0.0, 1.0, 2.0])
    np.testing.assert_array_equal(cols["flag"], [1.0, 0.0, 1.0])


def test_column_errors_name_the_file_column_and_row(tmp_path):
    p = tmp_path / "x.csv"
    p.write_text("t,u,y\n0,1,2\n1,2,oops\n")
    with pytest.raises(DataError, match="column 'z' not in x.csv; found: t, u, y"):
        read_columns(p, ["t", "z"])
    with pytest.raises(DataError, match="column 'y' in x.csv is not numeric: row 2 holds 'oops'"):
        read_columns(p, ["y"])
    p.write_text("t,u\n0,\n1,\n")
    with pytest.raises(DataError, match="column 'u' in x.csv is empty"):
        read_columns(p, ["u"])
    q = tmp_path / "broken.parquet"
    q.write_bytes(b"PAR1 not really")
    with pytest.raises(DataError, match="cannot read '.*broken.parquet' as PARQUET: "):
        read_columns(q, ["t"])


def test_strings_that_are_numbers_and_missing_values(tmp_path):
    p = tmp_path / "x.parquet"
    pd.DataFrame({"u": ["1.5", None, "2e3"]}).to_parquet(p)
    cols, _ = read_columns(p, ["u"])
    np.testing.assert_array_equal(cols["u"], [1.5, np.nan, 2000.0])


def test_metadata_only_from_fid_parquet(tmp_path):
    import pyarrow as pa
    import pyarrow.parquet as pq

    p = tmp_path / "x.parquet"
    table = pa.table({"t": [0.0]}).replace_schema_metadata({"fid": '{"model": {"alpha": 0.6}}'})
    pq.write_table(table, p)
    assert read_metadata(p) == {"model": {"alpha": 0.6}}
    pq.write_table(pa.table({"t": [0.0]}), tmp_path / "plain.parquet")
    assert read_metadata(tmp_path / "plain.parquet") == {}
    (tmp_path / "x.csv").write_text("t\n0\n")
    assert read_metadata(tmp_path / "x.csv") == {}
    (tmp_path / "bad.parquet").write_bytes(b"junk")
    assert read_metadata(tmp_path / "bad.parquet") == {}  # optional: unreadable means none
