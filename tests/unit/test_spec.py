"""fid.spec: pipeline files and flags -> a validated PipelineSpec."""

import pytest

from fid.errors import SpecError
from fid.spec import KEYS, METHODS, PipelineSpec, build_spec, load_pipeline
from tests.conftest import ROOT

STRUCT = {"alpha": 0.6, "n": 2, "m": 2}


def test_defaults_and_conversions():
    s = build_spec(None, alpha="0.6", n="2", m="auto")
    assert (s.alpha, s.n, s.m) == (0.6, 2, "auto")
    assert s.methods == METHODS == ("ls", "nc-ls", "rls", "srivc", "oe")
    assert s.prefilter == "auto" and s.intersample == "zoh" and s.max_order == 3
    assert s.source is None
    s = build_spec(None, **STRUCT, methods="ls, rls", ao="6,8", theta0="0.2")
    assert s.methods == ("ls", "rls") and s.ao == (6.0, 8.0) and s.theta0 == 0.2
    assert build_spec(None, **STRUCT, theta0=[1, 2, 3, 4, 5, 6]).theta0 == (1, 2, 3, 4, 5, 6)


def test_flags_override_the_file_and_none_means_not_given(tmp_path):
    p = tmp_path / "p.toml"
    p.write_text('alpha = 0.6\nn = 2\nm = 2\nprefilter = "svf:4,4"\nmethods = ["ls", "rls"]\n')
    s = build_spec(p, prefilter="gpmf:omega=2", methods=None)
    assert s.prefilter == "gpmf:omega=2" and s.methods == ("ls", "rls")
    assert s.source == str(p)
    assert s == build_spec(None, **STRUCT, prefilter="gpmf:omega=2", methods="ls,rls")  # source
    # is not compared


def test_shipped_pipelines_load():
    files = sorted((ROOT / "pipelines").glob("*.toml"))
    assert files
    for f in files:
        assert set(load_pipeline(f)) <= set(KEYS), f
        build_spec(f)


def test_to_dict_round_trips_through_the_constructor():
    s = build_spec(None, **STRUCT, methods="ls,rls", ao="6,8", theta0="1,2,3,4,5,6")
    d = s.to_dict()
    assert d["methods"] == ["ls", "rls"] and d["ao"] == [6.0, 8.0]
    assert d["theta0"] == [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
    assert build_spec(None, **{k: v for k, v in d.items() if k != "source"}) == s
    assert set(d) == set(KEYS) | {"source"}


def test_pipeline_file_errors(tmp_path):
    with pytest.raises(SpecError, match="pipeline file '.*nope.toml' does not exist"):
        load_pipeline(tmp_path / "nope.toml")
    p = tmp_path / "p.toml"
    p.write_text("alpha = [\n")
    with pytest.raises(SpecError, match="p.toml is not valid TOML"):
        load_pipeline(p)
    p.write_text("alpha = 0.6\nfilter = 1\nzeta = 2\n")
    with pytest.raises(SpecError, match="unknown key 'filter' in p.toml; allowed: alpha, n, m"):
        load_pipeline(p)
    p.write_text('alpha = 0.6\nn = 2\nm = 2\np0 = "big"\n')
    with pytest.raises(SpecError, match=r"p0 must be a positive number ≤ 1e\+12, got 'big'"):
        build_spec(p)


@pytest.mark.parametrize(
    "flags,needle",
    [
        ({"n": 2, "m": 2}, "--alpha is required"),
        ({**STRUCT, "alpha": "fast"}, "alpha must be a number or 'auto', got 'fast'"),
        ({**STRUCT, "n": "two"}, "n must be a number or 'auto'"),
        ({**STRUCT, "max_order": 7}, "max-order must be an integer from 1 to 6, got 7"),
        ({**STRUCT, "n": "auto", "m": 5}, "m=5 exceeds --max-order 3 + 1"),
        ({**STRUCT, "validate": 1.0}, "validate must be the fraction"),
        ({**STRUCT, "validate": 0.3, "validate_data": "v.csv"}, "not both"),
        ({**STRUCT, "srivc_tol": 0}, "srivc_tol must be in (0, 1)"),
        (
            {**STRUCT, "srivc_max_iter": 0},
            "srivc_max_iter must be an integer from 1 to 1000, got 0",
        ),
        ({**STRUCT, "methods": "ls,magic"}, "method must be among ls, nc-ls, rls, srivc, oe"),
        ({**STRUCT, "methods": "ls,ls"}, "methods are listed twice: ls, ls"),
        ({**STRUCT, "intersample": "cubic"}, "intersample must be zoh or foh, got 'cubic'"),
        ({**STRUCT, "ao": "1,2,3"}, "ao must have n=2 coefficients, got 3"),
        ({**STRUCT, "ao": "1,x"}, "ao must be a list of numbers"),
        ({**STRUCT, "p0": -1.0}, "p0 must be a positive number"),
        ({**STRUCT, "nc_tol": float("nan")}, "nc_tol must be a positive number, got nan"),
        ({**STRUCT, "nc_tol": -1.0}, "nc_tol must be a positive number"),
        ({**STRUCT, "forgetting": 0.0}, "forgetting must be in [0.5, 1], got 0"),
        ({**STRUCT, "time": "wall"}, "time must be one of log, publish, header, got 'wall'"),
        ({**STRUCT, "align": "cubic"}, "align must be one of zoh, linear, got 'cubic'"),
        ({**STRUCT, "nc_max_iter": 1.5}, "nc_max_iter must be an integer from 1 to 1000, got 1.5"),
        ({**STRUCT, "nc_max_iter": 0}, "nc_max_iter must be an integer from 1 to 1000, got 0"),
        ({**STRUCT, "m": 4}, "m must be ≤ n + 1"),
        ({**STRUCT, "alpha": 1.5}, "alpha must be in (0, 1]"),
    ],
)
def test_every_setting_is_checked_with_a_named_message(flags, needle):
    with pytest.raises(SpecError) as exc:
        build_spec(None, **flags)
    assert needle in str(exc.value)
    assert exc.value.exit_code == 3


def test_spec_is_frozen():
    s = PipelineSpec(**STRUCT)
    with pytest.raises(AttributeError):
        s.alpha = 0.5
