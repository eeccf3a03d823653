"""fit.json as one typed record (fid.record.FitRecord): record → fit.json → record is identical.

Every reader of a run (the reports, ``fid predict``, ``fid export``, ``fid batch``,
``fid.load_run``) gets a :class:`~fid.record.FitRecord` from fid.io, and ``fid fit`` writes
``record.to_json()``. The round trip is checked exactly (``==`` on records and on the parsed
JSON, and the key order of the file) on runs of the reference configurations: the paper's plant
(α given; α, n and m searched), a dead-time search, validation on a held-out fraction, and two
inputs with dead times and estimated rest levels. A document of the wrong type is one line naming
the path of the bad value, and keys a newer fid adds survive the trip.
"""

import json

import numpy as np
import pandas as pd
import pytest

import fid as fidlib
from fid.errors import DataError
from fid.io._fit_json import check_fit_doc
from fid.record import EstimateRecord, FitRecord
from tests.reference.logs import two_input_log
from tests.reference.test_multi_input_y0 import TAUS, Y0

CSV = "sample_data/paper_example.csv"

CONFIGS = {
    "given": ("--alpha", "0.6", "--n", "2", "--m", "2"),
    "searched": ("--alpha", "auto", "--n", "auto", "--max-order", "2", "--method", "srivc"),
    "delay+validate": (
        "--alpha",
        "0.6",
        "--n",
        "2",
        "--m",
        "2",
        "--delay",
        "auto",
        "--validate",
        "0.3",
        "--method",
        "ls,srivc",
    ),  # fmt: skip
}


def _two_input_log(tmp_path):
    s = two_input_log(TAUS, u0=0.4, y0=Y0, u0_2=-1.3)
    log = tmp_path / "two.csv"
    pd.DataFrame({"t": s.t, "u1": s.u, "u2": s.inputs[1], "y": s.y}).to_csv(log, index=False)
    return log


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """One run directory per configuration (fitted once for the module)."""
    from fid import cli

    tmp = tmp_path_factory.mktemp("records")
    out = {}
    for name, args in CONFIGS.items():
        run = tmp / name
        assert cli.main(["fit", CSV, "-o", str(run), *args, "--quiet"]) == 0
        out[name] = run
    two = tmp / "two-inputs"
    args = ["--alpha", "0.7", "--n", "2", "--m", "2,1", "--intersample", "zoh,foh",
            "--u-col", "u1,u2", "--y-col", "y", "--delay", ",".join(map(str, TAUS)),
            "--u0", "estimate", "--y0", "estimate", "--method", "ls,oe"]  # fmt: skip
    assert cli.main(["fit", str(_two_input_log(tmp)), "-o", str(two), *args, "--quiet"]) == 0
    out["two-inputs"] = two
    return out


@pytest.mark.parametrize("name", [*CONFIGS, "two-inputs"])
def test_record_to_fit_json_to_record_is_identical(runs, name):
    text = (runs[name] / "fit.json").read_text()
    doc = json.loads(text)
    rec = fidlib.io._fit_json.read_fit_json(runs[name] / "fit.json")
    assert isinstance(rec, FitRecord)
    # the file is the record's JSON, key order included; and back to an equal record
    assert rec.to_json() == doc
    assert json.dumps(rec.to_json(), indent=2) + "\n" == text
    assert FitRecord.from_json(rec.to_json()) == rec
    assert FitRecord.from_json(json.loads(json.dumps(rec.to_json()))) == rec


def test_the_record_is_typed_all_the_way_down(runs):
    rec = fidlib.io._fit_json.read_fit_json(runs["two-inputs"] / "fit.json")
    est = rec.estimates["oe"]
    assert isinstance(est, EstimateRecord)
    assert est.inputs[1].u0 == pytest.approx(-1.3, abs=1e-6)  # the second input's level
    assert est.y0 == pytest.approx(Y0, abs=1e-6)
    assert est.delays == pytest.approx(TAUS)
    assert [i.name for i in rec.model.inputs] == ["u1", "u2"]
    assert rec.operating_point.u0_inputs[1].mode == "estimate"
    searched = fidlib.io._fit_json.read_fit_json(runs["searched"] / "fit.json")
    assert searched.alpha.mode == "auto" and searched.alpha.std > 0
    assert searched.structure_search.table[0].bic is not None
    delayed = fidlib.io._fit_json.read_fit_json(runs["delay+validate"] / "fit.json")
    assert delayed.delay.mode == "auto" and delayed.validation.kind == "fraction"
    # rls writes its recursion's settings, no other estimate has the keys at all
    given = fidlib.io._fit_json.read_fit_json(runs["given"] / "fit.json")
    assert given.estimates["rls"].recursive and given.estimates["rls"].forgetting is not None
    assert not given.estimates["ls"].recursive
    assert "forgetting" not in given.estimates["ls"].to_json()


def test_load_run_gives_the_records_estimates(runs):
    """fid.load_run's estimates are the record's (one estimate type), with models on top."""
    run = fidlib.load_run(runs["two-inputs"])
    est = run.estimate("oe")
    assert est is run.record.estimates["oe"]
    assert len(est.models) == 2 and est.models[0].alpha == pytest.approx(0.7)
    assert est.u0s == pytest.approx((0.4, -1.3), abs=1e-6)
    # the models simulate the log they were fitted to
    log = pd.read_csv(runs["two-inputs"].parent / "two.csv")
    u = np.column_stack([log["u1"] - est.u0s[0], log["u2"] - est.u0s[1]])
    dt = float(log["t"][1] - log["t"][0])
    y = run.simulate(u, dt, method="oe") + est.y0
    assert np.max(np.abs(y - log["y"])) < 1e-5 * np.max(np.abs(log["y"]))


def test_a_value_of_the_wrong_type_is_one_line_naming_its_path(runs):
    doc = json.loads((runs["given"] / "fit.json").read_text())
    doc["observer"]["roots"] = "x"  # a key the schema does not type: the record does
    with pytest.raises(DataError) as exc:
        check_fit_doc(doc)
    msg = str(exc.value)
    assert "\n" not in msg
    assert msg == (
        "fit.json is not a valid fid.fit/1 document: observer.roots: expected a list, found 'x'"
    )


def test_keys_a_newer_fid_writes_survive_the_round_trip(runs):
    doc = json.loads((runs["given"] / "fit.json").read_text())
    doc["future_section"] = {"x": [1, 2]}
    doc["estimates"]["ls"]["future_key"] = "kept"
    del doc["sampling"]  # an older fid's document lacks a section
    rec = check_fit_doc(doc)
    assert rec.sampling is None and rec.estimates["ls"].unknown["future_key"] == "kept"
    assert rec.to_json() == doc
    assert list(rec.to_json()) == list(doc)  # unknown keys after the known ones, as read
