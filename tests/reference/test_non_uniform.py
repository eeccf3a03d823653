"""A non-uniform log through the whole pipeline (``fid.fit_run``, what ``fid fit`` runs):
which methods run, their accuracy against the truth, and the α search on a log that hardly
determines α. Moved here from the command-line test (tests/cli/test_fit_beyond.py), which
keeps the flags, exit codes and fit.json fields at a small N.

Exactness on noise-free non-uniform data is tests/reference/test_refined.py.
"""

import pytest

import fid
from tests.conftest import process_warnings
from tests.reference.logs import TRUTH, nonuniform_log

STRUCT = {"alpha": "0.6", "n": "2", "m": "2"}
# N = 2000 intervals (20 s): the command-line test had 4000. The checks are in units of the
# estimates' own standard errors, which grow as 1/√N, so they hold their meaning at half N
# (measured: the srivc errors at most 1.9σ at N = 2000, the bound is 4σ); at N = 1000 the
# α search's final srivc fit is singular, so 2000 is about the smallest N that still tests it.
N = 2000


def _signals(n):
    k, t, u, y = nonuniform_log(n)
    return k, fid.Signals(
        t=t,
        u=u,
        y=y,
        names={"t": "t", "u": "u", "y": "y"},
        source=fid.Source("nonuni.csv", "", "csv"),
        dt=None,
    )


@pytest.fixture(scope="module")
def log():
    return _signals(N)


def test_non_uniform_fit_skips_what_needs_uniform_sampling_and_is_accurate(log):
    k, sig = log
    rec = fid.fit_run(sig, fid.build_spec(None, **STRUCT))
    assert set(rec.results) == {"ls", "srivc", "oe"}  # nc-ls, rls skipped, and said so
    assert any("nc-ls: skipped" in w for w in rec.warnings)
    assert "non-uniform" in rec.grid_note
    e = rec.results["srivc"].estimate
    # within 4 reported standard errors of the truth (a three-tone input, N = 2001)
    for v, sd, true in zip([*e.a, *e.b], [*e.std_a, *e.std_b], TRUTH, strict=True):
        assert abs(v - true) < 4 * sd, (v, sd, true)
    for r in rec.results.values():  # results at the original samples only
        assert r.y_hat.shape == (k.size,)


@pytest.mark.slow
def test_alpha_search_on_a_non_uniform_log_reports_alpha_poorly_determined(log, capfd):
    # three tones hardly pin α down: the search must say so by its std (the profile is flat),
    # not pick a bound — and it must print nothing, warnings included, under the filters of a
    # fresh process (in `fid fit`, nothing but fid's own lines may reach stderr; the CLI adds
    # only those)
    _, sig = log
    capfd.readouterr()
    with process_warnings():
        rec = fid.fit_run(sig, fid.build_spec(None, alpha="auto", n="2", m="2", methods="srivc"))
    out, err = capfd.readouterr()
    assert out == err == "", err
    a = rec.alpha_search
    # measured at N = 2000: α̂ = 0.63 ± 0.30 (at N = 4000 the CLI run gave a std > 0.05 too)
    assert a.hit_bound is None and a.std > 0.05 and abs(a.alpha - 0.6) < 2 * a.std
