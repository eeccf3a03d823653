"""Every command, and every option of every command, is documented in the README or docs/."""

import re

from tests.conftest import ROOT, run_in_process

# the README and the pages of docs/ it points to
README = "\n".join(
    p.read_text() for p in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
)


def _help(*args):
    r = run_in_process(*args, "--help")
    assert r.rc == 0, r.err
    return r.out


def _commands():
    text = _help().split("Commands:", 1)[1]
    return [ln.split()[0] for ln in text.splitlines() if ln.strip()]


def test_every_command_and_option_is_in_the_readme():
    cmds = _commands()
    assert {"simulate", "fit", "report", "inspect", "summary"} <= set(cmds)
    missing = []
    for cmd in cmds:
        if f"fid {cmd}" not in README:
            missing.append(f"fid {cmd}")
        for opt in re.findall(r"(?m)^\s+(?:-\w, )?(--[a-z0-9-]+)", _help(cmd)):
            if opt in ("--help",):
                continue
            if opt not in README:
                missing.append(f"fid {cmd} {opt}")
    assert not missing, f"undocumented in README.md and docs/cli.md: {missing}"


def test_exit_codes_in_help_match_the_readme():
    for code, word in (
        (3, "invalid model"),
        (4, "unusable input"),
        (5, "output exists"),
        (6, "data cannot determine"),
    ):
        assert f"{code} {word}" in " ".join(_help().split())
        assert re.search(rf"\| {code} \|", README), code
