"""One model from several logs: the joint output-error kernel (issue 23).

Logs from the exact generator (tests/reference/closed_loop.py: the plant G(s) = 2/(s^1.2 +
1.5 s^0.6 + 1), its output at the samples as a sum over its exact step response, held input).
Noise-free, the joint fit is exact to the generator's accuracy (Talbot ≤ 1e-11, fid's filters
~1e-10) whatever each log's level, dt or start; the held-past mechanism is exact when the
unknown past was a held constant. The 20-seed Monte Carlo is ``make bench-accuracy``
(benchmarks/accuracy_joint.py).
"""

import numpy as np
import pytest

from fid.errors import IdentifiabilityError
from fid.estimate import joint_output_error
from fid.prefilter import make_grid
from fid.types import ModelStructure, Signals, Source
from tests.reference.closed_loop import TRUTH, held_response, multisine

ST = ModelStructure(0.6, 2, 1)
START = ([1.4, 0.95], [2.1])  # 5–7 % off the truth


def grid(u, y, dt):
    t = dt * np.arange(u.size)
    return make_grid(Signals(t, u, y, {"u": "u"}, Source("sim", "", "csv"), dt), "zoh")


def three_logs(seed=0, noise_db=None, past=15.0, level=0.8):
    """The issue's case on the filters' grids (:func:`three_arrays`)."""
    return [grid(u, y, dt) for _, u, y, dt in three_arrays(seed, noise_db, past, level)]


def three_arrays(seed=0, noise_db=None, past=15.0, level=0.8, N=3000):
    """The issue's case, (t, u, y, dt) per log: a multisine at rest (y0 20, dt 0.02), a PRBS
    at rest (y0 21.5, dt 0.01) and held random steps starting ``past`` s after the plant was
    stepped to ``level`` (y0 19.2, dt 0.05)."""
    rng = np.random.default_rng(seed)
    out = []
    for dt, y0, kind in ((0.02, 20.0, "ms"), (0.01, 21.5, "prbs"), (0.05, 19.2, "steps")):
        if kind == "ms":
            u = multisine(N, dt, seed=seed)
        elif kind == "prbs":
            u = np.repeat(rng.choice([-1.0, 1.0], N // 25 + 1), 25)[:N]
        else:
            u = np.repeat(rng.uniform(-1, 1, N // 100 + 1), 100)[:N]
        pre = int(round(past / dt)) if kind == "steps" else 0
        full = np.concatenate([np.full(pre, level), u])
        y = held_response(full, dt)[pre:] + y0
        if noise_db is not None:
            y = y + rng.standard_normal(N) * np.std(y) / 10 ** (noise_db / 20)
        out.append((dt * np.arange(N), u, y, dt))
    return out


def test_noise_free_logs_of_different_dt_and_levels_give_the_plant_exactly():
    # three logs at dt 0.02, 0.01 and 0.05, each with its own y0: a, b to 1e-7 relative
    # (measured 6e-14) from a start 5–7 % off, every level recovered
    j = joint_output_error(three_logs(past=0.0), ST, *START, y0=True)
    assert np.allclose(j.estimate.theta, TRUTH, rtol=1e-7, atol=0)
    assert [round(p.y0, 6) for p in j.logs] == [20.0, 21.5, 19.2]
    assert j.estimate.converged and j.names == ("a1", "a2", "b1", "y0@1", "y0@2", "y0@3")
    assert all(p.x0 is None and p.past is None for p in j.logs)


def test_the_held_past_is_exact_when_the_past_was_held():
    # log 3 began 15 s after a step to 0.8 from rest: with past = 15 s the fit is exact
    # (1e-7; measured 6e-14) and finds the past's level, log 3's residuals at round-off.
    # x(0) cannot hold that memory: with it instead log 3's residuals stay at 1e-3 of its
    # output (measured 0.51 of its std; the weighting then leans on logs 1 and 2, exact here)
    logs = three_logs()
    j = joint_output_error(logs, ST, *START, y0=True, past=(None, None, 15.0))
    assert np.allclose(j.estimate.theta, TRUTH, rtol=1e-7, atol=0)
    assert j.logs[2].past == 15.0 and j.logs[2].past_level == pytest.approx(0.8, rel=1e-6)
    y3 = np.std(logs[2].y_samples)
    assert np.sqrt(np.mean(j.logs[2].residuals ** 2)) < 1e-9 * y3
    with_x0 = joint_output_error(logs, ST, *START, y0=True, ic=(False, False, True))
    assert np.sqrt(np.mean(with_x0.logs[2].residuals ** 2)) > 1e-3 * y3


def test_the_past_length_is_found_by_the_joint_cost():
    # past = auto: the profile over T and its golden-section refinement land within 2 % of
    # the true 15 s on noise-free logs (measured 15.035 s, the plant then to 1.2e-5)
    j = joint_output_error(three_logs(), ST, *START, y0=True, past=(None, None, "auto"))
    assert j.logs[2].past == pytest.approx(15.0, rel=0.02)
    assert np.allclose(j.estimate.theta, TRUTH, rtol=2e-3, atol=0)


def test_the_joint_fit_beats_every_single_log_on_noisy_logs():
    # 30 dB, 4 seeds: the joint fit's rms relative error of a1, a2, b1 over the seeds is below
    # each single log's fitted with its own level from the same start (measured: joint 0.35 %,
    # log 1 0.56 %, log 2 76 % — one seed's PRBS fit alone falls into another minimum), and
    # its intervals hold the truth (3 SE)
    from fid.estimate import output_error

    errs: dict[str, list] = {"joint": [], "log 1": [], "log 2": []}
    for seed in range(4):
        logs = three_logs(seed, noise_db=30.0)
        j = joint_output_error(logs, ST, *START, y0=True, past=(None, None, 15.0))
        errs["joint"].append((j.estimate.theta - TRUTH) / TRUTH)
        for name, g in zip(("log 1", "log 2"), logs, strict=False):
            errs[name].append((output_error(g, ST, *START, y0=True).theta[:3] - TRUTH) / TRUTH)
        se = np.sqrt(np.diag(j.estimate.cov))
        assert np.all(np.abs(j.estimate.theta - TRUTH) <= 3 * se)
    rms = {k: float(np.sqrt(np.mean(np.square(v)))) for k, v in errs.items()}
    assert rms["joint"] < min(rms["log 1"], rms["log 2"]), rms


def test_refusals():
    logs = three_logs(past=0.0)
    with pytest.raises(ValueError, match="give x\\(0\\) \\(ic\\) or a held past input"):
        joint_output_error(logs, ST, *START, ic=True, past=5.0)
    with pytest.raises(ValueError, match="one value or one per log \\(3\\)"):
        joint_output_error(logs, ST, *START, y0=(True, False))
    with pytest.raises(IdentifiabilityError, match="at least one log"):
        joint_output_error([], ST, *START)
    with pytest.raises(ValueError, match="past must be a number of seconds"):
        joint_output_error(logs, ST, *START, past="soon")


@pytest.mark.parametrize("fmt", ["csv", "mcap"])
def test_a_gap_is_refused_with_a_way_forward_for_the_kind_of_log(fmt):
    # issue 23: the refusal of a log with a long gap used to offer --resample, which a table
    # cannot take; now it names the gap and the joint fit, and --resample for an MCAP log only
    from fid.errors import DataError

    t = np.concatenate([0.01 * np.arange(100), 100.0 + 0.01 * np.arange(100)])
    u = np.sin(t)
    s = Signals(t, u, u.copy(), {"u": "u"}, Source("log", "", fmt), None)
    with pytest.raises(DataError) as info:
        make_grid(s, "zoh")
    msg = str(info.value)
    assert "gap (after t = 0.99 s)" in msg and "--split-gaps" in msg and "--window" in msg
    assert ("--resample DT" in msg) is (fmt == "mcap")
