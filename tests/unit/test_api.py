"""The public API: every name fid exports resolves, and the README's library example uses only
exported names (or the public subpackages)."""

import re

import fid
from tests.conftest import ROOT


def test_every_export_resolves():
    for name in fid.__all__:
        assert getattr(fid, name) is not None, name


def test_readme_library_example_uses_exported_names():
    readme = (ROOT / "README.md").read_text()
    block = readme.split("## The library", 1)[1].split("\n## ", 1)[0]
    used = set(re.findall(r"\bfid\.([a-z_A-Z]+)", block))
    subpackages = {"prefilter", "estimate", "fractional", "io", "report", "observe"}
    missing = sorted(used - set(fid.__all__) - subpackages)
    assert not missing, missing


def test_a_bare_import_reaches_every_subpackage_and_loads_any_log():
    # the check, in a fresh interpreter (in-process the subpackages are already
    # imported by other tests, which would hide a missing lazy attribute)
    import subprocess
    import sys

    code = (
        "import fid\n"
        "s = fid.load('sample_data/paper_example_ros2.mcap', u='/u_stamped', y='/y_stamped', "
        "time='header')\n"
        "assert s.n_samples == 10001 and s.source.format == 'mcap'\n"
        "assert callable(fid.prefilter.prefilter) and callable(fid.estimate.srivc)\n"
        "assert callable(fid.observe.run_observer) and callable(fid.pipeline.fit_run)\n"
        "assert callable(fid.fractional.simulate) and callable(fid.report.write_run)\n"
        "print('ok')\n"
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert p.stdout.strip() == "ok", p.stderr
