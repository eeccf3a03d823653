"""The examples in the docstrings of the public entry points run (from the repository root,
where ``sample_data/`` is)."""

import doctest
import importlib

import pytest

from tests.conftest import ROOT

MODULES = ["fid.io._load", "fid.spec"]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples_run(name, monkeypatch):
    monkeypatch.chdir(ROOT)
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0, f"{name} has no examples"
    assert result.failed == 0
