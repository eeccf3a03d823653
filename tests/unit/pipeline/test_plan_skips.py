"""The plan's three method filters (rest levels, several inputs, non-uniform sampling) share
one rule: drop the rows without the ability with a note each, refuse when none is left.
The messages are pinned word for word (users see them)."""

import pytest

from fid.errors import SpecError
from fid.pipeline.offsets import OperatingPoint
from fid.pipeline.plan import _multi_input_only, _offsets_only, _uniform_only


def test_each_filter_keeps_the_able_and_notes_the_rest():
    kept, notes = _multi_input_only(["ls", "nc-ls", "srivc"], 2)
    assert kept == ["ls", "srivc"]
    assert notes == [
        "nc-ls: skipped — it fits a single input and this log has 2 (ls, srivc and oe fit several)"
    ]
    kept, notes = _uniform_only(["rls", "oe"])
    assert kept == ["oe"] and notes[0].startswith(
        "rls: skipped — it needs uniform sampling and this log is non-uniform ("
    )
    op = OperatingPoint("0", "estimate", 0.0, 0.0)
    kept, notes = _offsets_only(["ls", "rls"], op)
    assert kept == ["ls"] and notes[0].startswith("rls: skipped — it cannot estimate y0 (")


def test_each_filter_refuses_when_no_method_is_left():
    with pytest.raises(SpecError, match=r"^nc-ls fits a single input; this log has 3: use ls, "):
        _multi_input_only(["nc-ls"], 3)
    with pytest.raises(SpecError, match=r"^nc-ls, rls fit a single input; this log has 2"):
        _multi_input_only(["nc-ls", "rls"], 2)
    with pytest.raises(SpecError, match=r"^nc-ls, rls need uniform sampling \(v̂ is filtered"):
        _uniform_only(["nc-ls", "rls"])
    op = OperatingPoint("estimate", "0", 0.0, 0.0)
    with pytest.raises(SpecError, match=r"^--u0 estimate: rls cannot estimate a rest level; use "):
        _offsets_only(["rls"], op)
