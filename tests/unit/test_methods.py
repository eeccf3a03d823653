"""The method table is the one place that lists what each estimator can do."""

import ast
from pathlib import Path

import pytest

from fid import methods as mt

FID = Path(mt.__file__).resolve().parent


def test_every_row_is_complete_and_in_run_order():
    names = [m.name for m in mt.METHODS]
    assert tuple(names) == mt.METHOD_NAMES
    assert len(set(names)) == len(names)
    for row in mt.METHODS:
        assert callable(row.fit) and row.summary
        # a method's start runs before it (the order of the table is the order of the run)
        if row.starts_from is not None:
            assert names.index(row.starts_from) < names.index(row.name)
        # only a recursive method carries a trajectory; it cannot drive the fixed observer
        assert not (row.recursive and row.fixed_observer)


def test_abilities_match_what_the_estimators_do():
    # nc-ls and rls filter v̂ sample by sample (uniform grid only) and add n noise coefficients
    assert mt.names_where(mt.METHOD_NAMES, "needs_uniform") == ["nc-ls", "rls"]
    assert mt.names_where(mt.METHOD_NAMES, "noise_params") == ["nc-ls", "rls"]
    assert mt.names_where(mt.METHOD_NAMES, "estimates_x0") == ["ls", "srivc", "oe"]
    assert mt.names_where(mt.METHOD_NAMES, "refines_alpha") == ["oe"]
    assert mt.method("oe").starts_from == "srivc" and mt.method("srivc").starts_from == "ls"


def test_names_where_keeps_the_callers_order_and_rejects_unknown_names():
    assert mt.names_where(["oe", "ls", "rls"], "estimates_x0") == ["oe", "ls"]
    assert mt.names_where(["oe", "rls"], "estimates_x0", False) == ["rls"]
    with pytest.raises(KeyError):
        mt.method("arx")


def test_no_other_module_lists_methods():
    # a tuple, list or set literal naming two or more methods is a hand-written list of abilities
    offenders = []
    for path in FID.rglob("*.py"):
        if path == Path(mt.__file__).resolve():
            continue
        text = path.read_text()
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.Tuple, ast.List, ast.Set)):
                vals = [e.value for e in node.elts if isinstance(e, ast.Constant)]
                hits = [v for v in vals if v in mt.METHOD_NAMES]
                if len(hits) >= 2:
                    offenders.append(f"{path.relative_to(FID)}:{node.lineno} {hits}")
    assert not offenders, offenders


def test_no_module_decides_by_a_methods_name():
    # `method == "rls"` is an ability written by hand; the estimators may name themselves
    offenders = []
    for path in FID.rglob("*.py"):
        rel = path.relative_to(FID)
        if path == Path(mt.__file__).resolve() or rel.parts[0] == "estimate":
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Compare):
                parts = [node.left, *node.comparators]
                if any(isinstance(p, ast.Constant) and p.value in mt.METHOD_NAMES for p in parts):
                    offenders.append(f"{rel}:{node.lineno}")
    assert not offenders, offenders
