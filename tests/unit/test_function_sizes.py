"""The pipeline stays readable: ``fit_run`` and a log's run (``fit_with_plan``) are short lists
of named steps (≤ 60 lines, signature and docstring included) and no function of
``fid/pipeline/`` or ``fid/search/`` has more than 80 lines of code (its docstring not
counted: documentation is not complexity). Read with :mod:`ast`."""

import ast
from pathlib import Path

import fid.pipeline
import fid.search

PIPELINE = Path(fid.pipeline.__file__).resolve().parent
SEARCH = Path(fid.search.__file__).resolve().parent
FIT_RUN_LINES = 60
FUNCTION_CODE_LINES = 80


def _functions():
    for path in sorted([*PIPELINE.glob("*.py"), *SEARCH.glob("*.py")]):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                first = min([d.lineno for d in node.decorator_list] + [node.lineno])
                total = node.end_lineno - first + 1
                head = node.body[0]
                doc = (
                    head.end_lineno - head.lineno + 1
                    if isinstance(head, ast.Expr)
                    and isinstance(head.value, ast.Constant)
                    and isinstance(head.value.value, str)
                    else 0
                )
                yield path.name, node.name, total, total - doc


def test_fit_run_is_a_short_list_of_steps():
    # fit_run dispatches (run.py); a log's run is fit_with_plan's list of steps (fit.py)
    for where in (("run.py", "fit_run"), ("fit.py", "fit_with_plan")):
        (total,) = [t for f, name, t, _ in _functions() if (f, name) == where]
        assert total <= FIT_RUN_LINES, (where, total)


def test_no_pipeline_function_is_long():
    long = [f"{f}:{name} {code}" for f, name, _, code in _functions() if code > FUNCTION_CODE_LINES]
    assert not long, long
