"""docs/model.md's worked example runs as written: its ``console`` blocks through ``cli.main``,
its ``python`` blocks in one namespace (their asserts are the doc's claims)."""

import os
import re
import shlex

import pytest

from fid import cli
from tests.conftest import ROOT

DOC = (ROOT / "docs" / "model.md").read_text()


def test_worked_example_runs(tmp_path, capsys):
    pytest.importorskip("control")
    (tmp_path / "sample_data").symlink_to(ROOT / "sample_data")
    (tmp_path / "runs").mkdir()
    blocks = re.findall(r"```(console|python)\n(.*?)```", DOC, flags=re.S)
    assert [k for k, _ in blocks].count("python") >= 4
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        ns: dict = {}
        for kind, body in blocks:
            if kind == "console":
                for line in body.strip().splitlines():
                    argv = shlex.split(line.removeprefix("$ "))
                    if argv[0] == "mkdir":
                        continue
                    assert argv[0] == "fid"
                    assert cli.main(argv[1:]) == 0, capsys.readouterr().err
            else:
                exec(compile(body, "docs/model.md", "exec"), ns)
    finally:
        os.chdir(cwd)
    assert (tmp_path / "runs" / "model.m").read_text().count("fotf(") == 2  # comment + call
