"""The public API: every name fid exports resolves, and the README's library example uses only
exported names (or the public subpackages)."""

import re

import pytest

import fid
from tests.conftest import ROOT


def test_every_export_resolves():
    for name in fid.__all__:
        assert getattr(fid, name) is not None, name


@pytest.mark.xfail(
    "write_run" not in fid.__all__, reason="needs fid.load dispatch (lead's branch)", strict=True
)
def test_readme_library_example_uses_exported_names():
    readme = (ROOT / "README.md").read_text()
    block = readme.split("## The library", 1)[1].split("\n## ", 1)[0]
    used = set(re.findall(r"\bfid\.([a-z_A-Z]+)", block))
    subpackages = {"prefilter", "estimate", "fractional", "io", "report", "observe"}
    missing = sorted(used - set(fid.__all__) - subpackages)
    assert not missing, missing
