"""Public functions and result types document every parameter (numpydoc).

For every public callable of the modules in :data:`DOCUMENTED` (their ``__all__``), the
docstring must have a numpydoc ``Parameters`` section (for a class, ``Parameters`` or
``Attributes``) naming each parameter of its signature; public methods are held to the same.
Names a module re-exports from elsewhere are checked where they are defined, if that module is
listed. Add a module to :data:`DOCUMENTED` once its docstrings are written.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import re

import pytest

DOCUMENTED = [
    "fid.errors",
    "fid.excitation",
    "fid.validation",
    "fid.estimate",
    "fid.prefilter",
    "fid.observe",
    "fid.fractional._tf",
    "fid.fractional._simulate",
    "fid.fractional._realization",
    "fid.fractional._grunwald",
    "fid.io._load",
    "fid.io._signals",
    "fid.io._tables",
    "fid.io._run",
    "fid.io._mcap",
    "fid.io._mcap_inspect",
    "fid.spec",
    "fid.methods",
    "fid.pipeline.plan",
    "fid.pipeline.structure",
    "fid.pipeline.fit",
    "fid.pipeline.run",
    "fid.pipeline.joint",
    "fid.pipeline.estimators",
    "fid.pipeline.score",
    "fid.pipeline.selection",
    "fid.pipeline.observe",
    "fid.pipeline.simulate",
    "fid.app.commands",
    # not yet: fid.types, fid.search.alpha_order, fid.pipeline.clock, fid.report,
    # fid.fractional._mittag_leffler, fid.fractional._kernels
]

# Names left undocumented on purpose, with the reason (keep this short).
EXEMPT: dict[str, str] = {}

_HEADER = re.compile(r"^(\w[\w ]*)\n-{3,}\s*$", re.M)
_ENTRY = re.compile(r"^(\*{0,2}\w+(?:\s*,\s*\*{0,2}\w+)*)\s*(?::.*)?$")


def documented_names(doc: str, sections=("Parameters",)) -> set[str]:
    """The names listed in the given numpydoc sections of ``doc`` (``a, b : int`` gives both)."""
    doc = inspect.cleandoc(doc or "")
    heads = list(_HEADER.finditer(doc))
    names: set[str] = set()
    for i, h in enumerate(heads):
        if h.group(1).strip() not in sections:
            continue
        end = heads[i + 1].start() if i + 1 < len(heads) else len(doc)
        for line in doc[h.end() : end].splitlines():
            if line and not line[0].isspace():
                m = _ENTRY.match(line.strip())
                if m:
                    names.update(n.strip().lstrip("*") for n in m.group(1).split(","))
    return names


def _own_module(obj, module: str) -> bool:
    """Defined in ``module`` (or, for a package, in one of its submodules)."""
    where = getattr(obj, "__module__", "") or ""
    return where == module or where.startswith(module + ".")


def _params(func) -> list[str]:
    try:
        sig = inspect.signature(func)
    except (TypeError, ValueError):  # some builtins have none
        return []
    return [p for p in sig.parameters if p not in ("self", "cls")]


def _targets():
    for module in DOCUMENTED:
        mod = importlib.import_module(module)
        for name in mod.__all__:
            obj = getattr(mod, name)
            qualname = f"{module}.{name}"
            if not callable(obj) or not _own_module(obj, module) or qualname in EXEMPT:
                continue
            yield pytest.param(qualname, obj, id=qualname)


def _problems(qualname: str, obj) -> list[str]:
    out = []
    if inspect.isclass(obj):
        own_init = "__init__" in vars(obj) or dataclasses.is_dataclass(obj)
        if own_init:
            doc = inspect.getdoc(obj) or ""
            have = documented_names(doc, ("Parameters", "Attributes"))
            missing = [p for p in _params(obj) if p not in have]
            if missing:
                out.append(f"{qualname}: {missing} not under Parameters/Attributes")
        for attr, member in vars(obj).items():
            if attr.startswith("_") or not inspect.isfunction(member):
                continue
            params = _params(member)
            if not params:
                continue
            have = documented_names(member.__doc__)
            missing = [p for p in params if p not in have]
            if missing:
                out.append(f"{qualname}.{attr}: {missing} not under Parameters")
    else:
        params = _params(obj)
        have = documented_names(obj.__doc__)
        missing = [p for p in params if p not in have]
        if missing or (params and not have):
            out.append(f"{qualname}: {missing} not under Parameters")
    return out


@pytest.mark.parametrize(("qualname", "obj"), list(_targets()))
def test_every_parameter_is_documented(qualname, obj):
    problems = _problems(qualname, obj)
    assert not problems, "\n".join(problems)


def test_the_parser_reads_numpydoc_sections():
    doc = """Summary.

    Parameters
    ----------
    a, b : float
        Two numbers.
    *args
        More.
    c : int, optional
        A count; its description may say
        name : not an entry (indented).

    Returns
    -------
    d : float
    """
    assert documented_names(doc) == {"a", "b", "args", "c"}
    assert documented_names(doc, ("Returns",)) == {"d"}
    assert documented_names("No sections here.") == set()


def test_an_undocumented_parameter_is_caught():
    def f(x, *, y=1):
        """Summary.

        Parameters
        ----------
        x : float
            Documented.
        """

    assert _problems("f", f) == ["f: ['y'] not under Parameters"]
