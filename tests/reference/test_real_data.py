"""The real-log benchmark's data and its integer-order reference (benchmarks/real_logs.py,
benchmarks/reference_id.py; the logs and their sources in benchmarks/data/real/README.md).

Cheap checks only: the vendored files load with fid as documented and carry their licence;
the reference recovers a known discrete-time OE system and reproduces its own recorded
validation fit on the buck-converter log. The benchmark itself runs in ``make bench-accuracy``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "benchmarks"))

import real_logs  # noqa: E402
from reference_id import fit_percent, fit_reference, validation_fit  # noqa: E402

DATA = ROOT / "benchmarks" / "data" / "real"


@pytest.mark.parametrize("log", real_logs.LOGS, ids=lambda lg: lg.name)
def test_log_loads_with_its_documented_columns_and_sizes(log):
    import fid

    data, val = log.paths()
    s = fid.load(data, t_col=log.t, u_col=log.u, y_col=log.y)
    assert s.names == {"t": log.t, "u": log.u, "y": log.y}
    assert np.all(np.isfinite(s.u)) and np.all(np.isfinite(s.y))
    assert np.all(np.diff(s.t) > 0)
    if val is None:  # a held-out tail, split as fid splits it (pipeline/plan.py)
        assert s.n_samples == log.n_est + log.n_val
        assert int(round(s.n_samples * (1 - log.validate))) == log.n_est
    else:
        v = fid.load(val, t_col=log.t, u_col=log.u, y_col=log.y)
        assert (s.n_samples, v.n_samples) == (log.n_est, log.n_val)
        assert v.t[0] >= 0


@pytest.mark.parametrize("folder", sorted({lg.data.split("/")[0] for lg in real_logs.LOGS}))
def test_every_dataset_has_its_licence_and_an_entry_in_the_index(folder):
    assert any((DATA / folder).glob("LICENSE*")), f"{folder} has no LICENSE file"
    index = (DATA / "README.md").read_text()
    assert f"`{folder}/`" in index
    for lg in real_logs.LOGS:
        assert f"`{lg.name}`" in index
    for f in (DATA / folder).glob("*.csv"):
        assert f.stat().st_size < 1_000_000  # small, as vendored data must be


def test_tanks_csvs_are_what_derive_makes_from_the_benchmark_file():
    sys.path.insert(0, str(DATA))
    from derive import tanks_records

    for name, text in tanks_records().items():
        assert (DATA / "cascaded_tanks" / name).read_text() == text


def _oe_system(noise: float, seed: int = 0):
    """y = 7 + q^-2 (0.5 + 0.15 q^-1) / (1 − 1.2 q^-1 + 0.5 q^-2) (u − 2): a known OE system,
    poles 0.6 ± 0.37j, a dead time of 2 samples, rest levels (2, 7)."""
    from scipy.signal import lfilter

    rng = np.random.default_rng(seed)
    u = 2.0 + np.repeat(rng.choice([0.0, 1.0], 100), 10)
    y_clean = 7.0 + lfilter([0, 0, 0.5, 0.15], [1, -1.2, 0.5], u - 2.0)
    return u, y_clean, y_clean + noise * rng.standard_normal(u.size)


def test_reference_recovers_a_noise_free_oe_system_exactly():
    # with no noise the ARX model of the right structure is exact, BIC picks it (any other
    # structure leaves a residual) and OE starts at the optimum: the only error is rounding
    u, _, y = _oe_system(0.0)
    m = fit_reference(u, y, max_nk=10).model
    assert (m.na, m.nb, m.nk) == (2, 2, 2)
    np.testing.assert_allclose(m.f, [1, -1.2, 0.5], atol=1e-8)
    np.testing.assert_allclose(m.b, [0.5, 0.15], atol=1e-8)
    assert abs(m.y0 - 7.0) < 1e-6 and abs(m.u0 - 2.0) < 1e-6


def test_reference_chooses_the_true_structure_under_noise():
    # σ = 0.02 on an output of std ≈ 1: the OE estimate's own noise is ~σ/√N per parameter,
    # so 2 % on the gain (0.65/0.3 = 2.17) is a loose bound; the simulation must reproduce the
    # noise-free output to better than 99 %
    u, y_clean, y = _oe_system(0.02)
    r = fit_reference(u, y, max_nk=10)
    m = r.model
    assert (m.na, m.nb, m.nk) == (2, 2, 2)
    assert abs(m.gain - 0.65 / 0.3) < 0.02 * 0.65 / 0.3
    assert fit_percent(y_clean, m.simulate(u)) > 99.0


def test_reference_reproduces_its_recorded_validation_fit():
    # benchmarks/real_logs.py --record wrote these; least squares converges to the same
    # minimum on any CPU, floats differ in the last bits only: 0.05 points is far above that
    # and far below any change of model
    recorded = json.loads((DATA / "reference.json").read_text())["buck_converter"]
    log = next(lg for lg in real_logs.LOGS if lg.name == "buck_converter")
    d = real_logs.load_log(log)
    m = fit_reference(d["u"], d["y"]).model
    assert (m.na, m.nb, m.nk) == (recorded["na"], recorded["nb"], recorded["nk"])
    vf = validation_fit(m, d["u"], d["y"], u_val=d["u_val"], y_val=d["y_val"])
    assert abs(vf - recorded["validation_fit_percent"]) < 0.05


@pytest.mark.slow  # the benchmark's automatic command on 701 samples: ≈ 15 s of CPU
def test_the_tclab_step_test_has_its_physical_gain_and_rest_level():
    # issue 19: the heater at 50 % from the first sample, T1 at 22.5 °C before and 65.05 °C
    # at the end (0.85 °C/%). The step at t0 is a response from rest: x(0) must not explain
    # the rise (it did: gain 0.032, y0 63.3), y0 is the start's level. The benchmark's own
    # command (α, n, m, τ searched; the last 30 % held out)
    import fid

    log = next(lg for lg in real_logs.LOGS if lg.name == "tclab_step_t1")
    data, _ = log.paths()
    s = fid.load(data, t_col=log.t, u_col=log.u, y_col=log.y)
    spec = fid.build_spec(alpha="auto", n="auto", m="auto", delay="auto", validate=log.validate)
    rec = fid.fit_run(s, spec)
    assert rec.operating_point.start.step_at_t0
    assert rec.initial_state.estimated is False and "a step at t0" in rec.initial_state.note
    best = rec.results[rec.selected]
    est = best.estimate
    assert est.x0 is None
    # T1 at rest: 22.51 / 22.83 °C in the first samples, quantised in 0.32 °C
    assert est.y0 == pytest.approx(22.5, abs=0.3)
    # the plateau's 65.05 °C over 50 %: the gain to 5 % (the slowest time constant is not
    # settled at the end of the estimation part: the models extrapolate 0.85–0.88)
    assert est.b[-1] / est.a[-1] == pytest.approx(0.85, rel=0.05)
    # the held-out part is the approach to the plateau (y's spread 0.17 °C, quantised in
    # 0.32 °C): its fit % swings by tens of points between good models, so the benchmark
    # (make bench-accuracy) holds the 1-point criterion against the reference; here 10
    ref = json.loads((DATA / "reference.json").read_text())
    assert best.validation_fit_percent >= ref["tclab_step_t1"]["validation_fit_percent"] - 10


@pytest.mark.slow  # the benchmark's automatic command on 1001 samples: ≈ 15 s of CPU
def test_the_buck_converter_meets_the_reference_through_oe_on_close_structures():
    # issue 19: srivc ranks n = 1, m = 1 first on validation (48.9 %) and n = 2, m = 2 0.8
    # point behind; oe turns the order round (53.9 %), and with the start decided by
    # validation (u0, y0 estimated, not x(0)) the run's model meets the reference's 52.6 %
    # less 1 point (it reached 51.1 % with n = 1). The benchmark's own command
    import fid

    log = next(lg for lg in real_logs.LOGS if lg.name == "buck_converter")
    data, val = log.paths()
    s = fid.load(data, t_col=log.t, u_col=log.u, y_col=log.y)
    v = fid.load(val, t_col=log.t, u_col=log.u, y_col=log.y)
    spec = fid.build_spec(alpha="auto", n="auto", m="auto", delay="auto")
    rec = fid.fit_run(s, spec, validation=v)
    table = rec.order_search.rows
    refined = [r for r in table if "oe_validation_fit_percent" in r]
    assert 2 <= len(refined) <= 3  # OE_CLOSE_MAX
    best = rec.results[rec.selected]
    ref = json.loads((DATA / "reference.json").read_text())
    assert best.validation_fit_percent >= ref["buck_converter"]["validation_fit_percent"] - 1
    assert "validation fit" in rec.initial_state.note
