"""``--delay`` from the command line (docs/delay.md): fit.json's fields and their schema, the
reports' τ profile, ``fid simulate --delay`` and ``fid predict``, pipeline keys, and the
refusals (one line, exit 3)."""

import json

import numpy as np
import pytest

STRUCT = ["--alpha", "0.6", "--n", "2", "--m", "2"]
PLANT = ["--num", "1,2", "--den", "1,5,10", "--alpha", "0.6"]


@pytest.fixture(scope="module")
def delayed(tmp_path_factory):
    """A 20 s record of the paper's plant with τ = 0.437 s, fitted with --delay auto."""
    from tests.conftest import run_in_process

    d = tmp_path_factory.mktemp("delay")
    log = d / "delayed.csv"
    r = run_in_process("simulate", "-o", log, *PLANT, "--delay", "0.437", "--duration", "20",
                       "--noise-std", "0.01", "--seed", "4")  # fmt: skip
    assert r.rc == 0, r.err
    out = d / "run"
    r = run_in_process("fit", log, "-o", out, *STRUCT, "--delay", "auto", "--method", "srivc,oe",
                       "--quiet")  # fmt: skip
    assert r.rc == 0, r.err
    return d, log, out, json.loads((out / "fit.json").read_text())


def test_fit_json_records_the_delay_search_and_every_estimates_delay(delayed):
    from fid.io._schema import first_violation, fit_schema

    _, _, _, doc = delayed
    assert first_violation(doc, fit_schema()) is None
    s = doc["delay"]
    assert s["mode"] == "auto" and s["max_delay"] == pytest.approx(0.25 * 20, rel=1e-9)
    assert s["ci95"][0] < s["estimate"] < s["ci95"][1]
    assert len(s["profile"]) == s["evaluations"] == len(s["profile_converged"])
    for m in ("srivc", "oe"):
        e = doc["estimates"][m]
        assert "delay" in e["theta_names"] and e["std_delay"] > 0
        # 4 reported standard errors: a false failure has probability ~1e-4
        assert abs(e["delay"] - 0.437) < 4 * e["std_delay"], (m, e["delay"], e["std_delay"])
    (inp,) = doc["model"]["inputs"]
    sel = doc["estimates"][doc["selected"]]
    assert inp == {"name": "u", "num": doc["model"]["num"], "direct": 0.0, "delay": sel["delay"],
                   "u0": 0.0, "intersample": "zoh"}  # fmt: skip


def test_the_bode_phase_is_the_models_own_minus_omega_tau_to_the_top(delayed):
    # fit.json's phase of each estimate, against its model unwrapped on a grid 1000× denser
    # (tests/reference/test_frequency.py): right to the highest ω shown, π/dt = 314 rad/s,
    # where unwrapping e^{−jωτ} on the 134-point grid gave −2156° for about −7916°
    from fid.fractional import CommensurateTF
    from tests.reference.test_frequency import _dense_unwrap

    _, _, _, doc = delayed
    fr = doc["frequency_response"]
    w = np.asarray(fr["omega"])
    assert w[-1] == pytest.approx(np.pi / 0.01)
    for m, r in fr["methods"].items():
        e = doc["estimates"][m]
        G = CommensurateTF(e["b"], [1.0, *e["a"]], e.get("alpha") or 0.6)
        want = _dense_unwrap(G.num, G.den, G.alpha, w, e["delay"])
        np.testing.assert_allclose(r["phase_deg"], want, rtol=0, atol=1e-6)
        assert r["phase_deg"][-1] < -7800  # ≈ −ωτ·180/π − 55°
        lo, hi = np.asarray(r["phase_deg_lo"]), np.asarray(r["phase_deg_hi"])
        assert np.all(lo <= r["phase_deg"]) and np.all(r["phase_deg"] <= hi)


def test_a_given_delay_is_recorded_as_given(tmp_path, fid):
    log = tmp_path / "d.csv"
    assert fid("simulate", "-o", log, *PLANT, "--delay", "0.2", "--duration", "10").rc == 0
    out = tmp_path / "run"
    r = fid("fit", log, "-o", out, *STRUCT, "--delay", "0.2", "--method", "ls,srivc", "--quiet")
    assert r.rc == 0, r.err
    doc = json.loads((out / "fit.json").read_text())
    assert doc["delay"] == {"mode": "given", "estimate": 0.2}
    assert all(e["delay"] == 0.2 and e["std_delay"] is None for e in doc["estimates"].values())
    assert doc["observer"] is None  # the observers do not model a dead time


def test_the_reports_show_the_tau_profile(delayed, fid):
    from mcap.reader import make_reader

    from tests.report.test_reports import _blueprint_views

    _, _, out, _ = delayed
    r = fid("report", out, "--quiet")
    assert r.rc == 0, r.err
    views = _blueprint_views(out / "report.rrd")
    assert any(name.startswith("τ profile") for name in views), list(views)
    html = (out / "report.html").read_text()
    assert "τ search" in html and "alt='τ profile'" in html.replace('"', "'")
    with open(out / "report.mcap", "rb") as f:
        msgs = [json.loads(m.data) for _, c, m in make_reader(f).iter_messages()
                if c.topic == "/fid/delay_profile"]  # fmt: skip
    (msg,) = msgs
    assert msg["estimate"] == json.loads((out / "fit.json").read_text())["delay"]["estimate"]
    assert len(msg["delay"]) == len(msg["mean_square_error"])


def test_the_tau_zoom_is_narrower_than_the_profile(delayed):
    # the case: the zoom was 0.417–0.457 s over a 0.42–0.44 s profile
    from fid.report._figures import profile_zoom

    _, _, _, doc = delayed
    s = doc["delay"]
    taus = [p[0] for p in s["profile"] if p[1] is not None]
    lo, hi = profile_zoom(taus, s["estimate"], s["std"], "delay")
    assert lo < s["estimate"] < hi and hi - lo <= 0.5 * (max(taus) - min(taus))
    assert sum(lo <= t <= hi for t in taus) >= 3  # it shows the evaluations near τ̂


def test_predict_honours_the_models_delay(delayed, fid):
    d, _, out, _ = delayed
    other = d / "other.csv"
    r = fid("simulate", "-o", other, *PLANT, "--delay", "0.437", "--duration", "10",
            "--noise-std", "0.01", "--seed", "9")  # fmt: skip
    assert r.rc == 0, r.err
    r = fid("predict", out, other, "-o", d / "pred.csv")
    assert r.rc == 0, r.err
    fit = float(r.err.split("fit ")[1].split(" %")[0])
    assert fit > 95  # from rest, the delayed model (without its delay: ~80 %)


def test_pipeline_keys(tmp_path, fid, delayed):
    _, log, _, _ = delayed
    p = tmp_path / "p.toml"
    p.write_text('alpha = 0.6\nn = 2\nm = 2\nmethods = "srivc"\ndelay = "auto"\nmax_delay = 1.0\n')
    out = tmp_path / "run"
    r = fid("fit", log, "-o", out, "--pipeline", p, "--quiet")
    assert r.rc == 0, r.err
    doc = json.loads((out / "fit.json").read_text())
    assert doc["delay"]["max_delay"] == 1.0 and doc["pipeline"]["delay"] == "auto"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--delay", "50"], "delay must be shorter than the record (20 s), got 50 s"),
        (["--delay", "-1"], "delay must be a finite number of seconds ≥ 0, got -1"),
        (["--delay", "soon"], "delay must be a number of seconds ≥ 0 (or auto, for fid fit)"),
        (["--max-delay", "3"], "max-delay is the range of --delay auto"),
        (["--delay", "auto", "--max-delay", "30"], "max-delay must be shorter than the record"),
        (["--delay", "auto", "--max-delay", "0"], "max-delay must be a positive number"),
    ],
)
def test_bad_delay_settings_are_refused_with_one_line(delayed, tmp_path, fid, args, message):
    _, log, _, _ = delayed
    r = fid("fit", log, "-o", tmp_path / "run", *STRUCT, *args)
    assert r.rc == 3, r.err
    assert r.err.count("\n") == 1 and r.err.startswith("fid: error: ") and message in r.err
    assert not (tmp_path / "run").exists()


def test_simulate_refuses_a_delay_longer_than_the_record(tmp_path, fid):
    r = fid("simulate", "-o", tmp_path / "x.csv", *PLANT, "--duration", "1", "--delay", "2")
    assert (
        r.rc == 3 and r.err == "fid: error: delay must be shorter than the record (1 s), got 2 s\n"
    )
    assert not (tmp_path / "x.csv").exists()


TWO = ["--num", "1,2", "--num", "0.5", "--den", "1,3,2.5", "--alpha", "0.7",
       "--input", "prbs", "--input", "multisine", "--intersample", "zoh,foh"]  # fmt: skip
TWO_FIT = ["--alpha", "0.7", "--n", "2", "--m", "2,1", "--intersample", "zoh,foh",
           "--u-col", "u1,u2"]  # fmt: skip


@pytest.fixture(scope="module")
def two_delayed(tmp_path_factory):
    """Two inputs (held, linear), τ = 0.23 s and 0.51 s, noise-free, 20 s: simulated to CSV
    and fitted with the delays given."""
    from tests.conftest import run_in_process

    d = tmp_path_factory.mktemp("delays")
    log = d / "two.csv"
    r = run_in_process("simulate", "-o", log, *TWO, "--delay", "0.23,0.51", "--duration", "20",
                       "--seed", "4")  # fmt: skip
    assert r.rc == 0, r.err
    out = d / "run"
    r = run_in_process("fit", log, "-o", out, *TWO_FIT, "--delay", "0.23,0.51",
                       "--method", "srivc,oe", "--quiet")  # fmt: skip
    assert r.rc == 0, r.err
    return d, log, out, json.loads((out / "fit.json").read_text())


def test_several_inputs_with_their_delays_from_csv(two_delayed):
    # noise-free: srivc and oe recover θ to the 1e-6 (round-off in fact) with the
    # delays given; fit.json gives every input its delay, in the model and in each estimate
    from fid.io._schema import first_violation, fit_schema

    _, _, _, doc = two_delayed
    assert first_violation(doc, fit_schema()) is None
    assert [i["delay"] for i in doc["model"]["inputs"]] == [0.23, 0.51]
    assert doc["delay"] == {"mode": "given", "estimate": 0.23, "delays": [0.23, 0.51]}
    for m in ("srivc", "oe"):
        e = doc["estimates"][m]
        np.testing.assert_allclose(e["a"] + e["inputs"][0]["num"] + e["inputs"][1]["num"],
                                   [3.0, 2.5, 1.0, 2.0, 0.5], rtol=0, atol=1e-6)  # fmt: skip
        assert [i["delay"] for i in e["inputs"]] == [0.23, 0.51] and e["delay"] == 0.23
        assert "std_delay" not in e["inputs"][0]  # given, not estimated


def test_the_run_read_back_keeps_every_inputs_delay(two_delayed):
    # fit.json → FittedRun: each input's τ_i, in simulation and in its frequency response
    import fid as fidlib

    _, _, out, _ = two_delayed
    run = fidlib.load_run(out)
    assert run.estimate().delays == (0.23, 0.51)
    w = np.array([0.5, 2.0, 8.0])
    z = (1j * w) ** 0.7
    true = 0.5 / np.polyval([1, 3, 2.5], z) * np.exp(-1j * w * 0.51)
    np.testing.assert_allclose(run.frequency_response(w, input=1).response, true, rtol=1e-5)


def test_predict_and_simulate_honour_every_inputs_delay(two_delayed, fid):
    # another record of the same plant: predicted from rest by the fitted model, exactly
    d, _, out, _ = two_delayed
    other = d / "other.csv"
    r = fid("simulate", "-o", other, *TWO, "--delay", "0.23,0.51", "--duration", "10",
            "--seed", "9")  # fmt: skip
    assert r.rc == 0, r.err
    r = fid("predict", out, other, "-o", d / "pred.csv", "--u-col", "u1,u2")
    assert r.rc == 0, r.err
    import pandas as pd

    p = pd.read_csv(d / "pred.csv")
    assert float(np.max(np.abs(p.residual))) < 1e-6 * float(np.max(np.abs(p.y)))


def test_pipeline_key_delay_is_a_list_per_input(two_delayed, tmp_path, fid):
    _, log, _, _ = two_delayed
    p = tmp_path / "p.toml"
    p.write_text('alpha = 0.7\nn = 2\nm = [2, 1]\nintersample = "zoh,foh"\nu_col = "u1,u2"\n'
                 'methods = "srivc"\ndelay = [0.23, 0.51]\n')  # fmt: skip
    out = tmp_path / "run"
    r = fid("fit", log, "-o", out, "--pipeline", p, "--quiet")
    assert r.rc == 0, r.err
    doc = json.loads((out / "fit.json").read_text())
    assert [i["delay"] for i in doc["model"]["inputs"]] == [0.23, 0.51]
    np.testing.assert_allclose(doc["estimates"]["srivc"]["inputs"][1]["num"], [0.5], atol=1e-6)


def test_a_wrong_count_of_delays_is_refused(two_delayed, tmp_path, fid):
    _, log, _, _ = two_delayed
    r = fid("fit", log, "-o", tmp_path / "run", *TWO_FIT, "--delay", "0.1,0.2,0.3")
    assert r.rc == 3 and r.err.count("\n") == 1, r.err
    assert r.err == (
        "fid: error: delay must be one value or one per input (2 inputs), got 3: 0.1,0.2,0.3\n"
    )
    assert not (tmp_path / "run").exists()
    for bad, message in (
        ("0.1,soon", "delay must be a number of seconds ≥ 0 (or auto, for fid fit), got 'soon'"),
        ("0.1,-2", "delay must be a finite number of seconds ≥ 0, got -2"),
    ):
        r = fid("fit", log, "-o", tmp_path / "run", *TWO_FIT, "--delay", bad)
        assert r.rc == 3 and r.err == f"fid: error: {message}\n", r.err
    r = fid("fit", log, "-o", tmp_path / "run", *TWO_FIT, "--delay", "0.1,30")
    assert r.rc == 3 and r.err.startswith("fid: error: delay must be shorter than the record")
    assert not (tmp_path / "run").exists()
    r = fid("simulate", "-o", tmp_path / "x.csv", *TWO, "--duration", "5", "--delay", "1,2,3")
    assert r.rc == 3 and r.err.startswith("fid: error: delay must be one value or one per input")
    assert not (tmp_path / "x.csv").exists()


def test_delay_auto_with_several_inputs_from_csv(two_delayed, tmp_path, fid):
    # noise-free: every input's τ_i recovered (to 1e-6 s: the exact data's output error is
    # zero only there), each with its std in fit.json
    _, log, _, _ = two_delayed
    out = tmp_path / "run"
    r = fid("fit", log, "-o", out, *TWO_FIT, "--delay", "auto", "--max-delay", "1",
            "--method", "srivc,oe", "--quiet")  # fmt: skip
    assert r.rc == 0, r.err
    doc = json.loads((out / "fit.json").read_text())
    from fid.io._schema import first_violation, fit_schema

    assert first_violation(doc, fit_schema()) is None
    assert doc["delay"]["mode"] == "auto"
    np.testing.assert_allclose(doc["delay"]["delays"], [0.23, 0.51], atol=1e-6)
    oe = doc["estimates"]["oe"]
    np.testing.assert_allclose([i["delay"] for i in oe["inputs"]], [0.23, 0.51], atol=1e-6)
    assert all(i["std_delay"] is not None for i in oe["inputs"])
    np.testing.assert_allclose([i["delay"] for i in doc["model"]["inputs"]], [0.23, 0.51],
                               atol=1e-6)  # fmt: skip


def test_delay_auto_with_several_inputs_needs_the_structure(two_delayed, tmp_path, fid):
    _, log, _, _ = two_delayed
    args = [a if a != "0.7" else "auto" for a in TWO_FIT]
    r = fid("fit", log, "-o", tmp_path / "run", *args, "--delay", "auto")
    assert r.rc == 3 and r.err.count("\n") == 1, r.err
    assert r.err.startswith("fid: error: --delay auto with several inputs needs α, n and m given")


def test_simulate_message_names_the_delays_and_levels(fid, tmp_path):
    # fid simulate's one-line summary says what was simulated: each input's e^(−τs), the levels
    rc = fid(*["simulate", "-o", str(tmp_path / "a.csv"), "--num", "1", "--den", "1,1",
              "--alpha", "0.5", "--delay", "0.3", "--y0", "2", "--u0", "0.5",
              "--duration", "5"])  # fmt: skip
    assert rc.rc == 0, rc.err
    assert "model 2 + (1) / (s^0.5 + 1)·e^(−0.3s)·(u − 0.5)" in rc.err
    two = ["--num", "1", "--num", "0.5", "--den", "1,1", "--alpha", "0.5", "--delay", "0.2,0.4"]
    rc = fid("simulate", "-o", str(tmp_path / "b.csv"), *two, "--duration", "5")
    assert rc.rc == 0, rc.err
    assert "e^(−0.2s)·u1 + (0.5) / (s^0.5 + 1)·e^(−0.4s)·u2" in rc.err
