"""The import rule of docs/architecture.md, enforced: every import points down the layers.

fid's units are its top-level modules and packages (``fid/errors.py`` is ``errors``,
``fid/pipeline/`` is ``pipeline``). Each belongs to one layer of :data:`LAYERS`, bottom first.
A unit may import a unit of its own layer or of a lower one, never a higher one; the units
import each other without a cycle, and so do the modules inside one package. Every import
counts: at module level, inside a function (a lazy import hides a cycle, it does not remove
it) and under ``TYPE_CHECKING`` (the type checker sees the floor depending on the top
otherwise). Read from the source with :mod:`ast`, nothing imported.
"""

from __future__ import annotations

import ast
from pathlib import Path

import fid

#: bottom first; a unit may import its own layer's units and lower ones only
LAYERS: tuple[tuple[str, ...], ...] = (
    ("_version", "_lazy", "errors", "limits"),  # the floor: version, the error model, the bounds
    ("fractional", "spectra", "rational", "excitation", "inputs", "validation"),  # maths
    # the typed results between the stages, the searches' results, fit.json's record
    ("frequency", "types", "search_results", "record"),
    ("model", "io", "prefilter", "estimate", "observe", "predict"),  # readers, the stages
    ("methods", "search"),  # the estimators' table; the searches of a structure
    ("settings", "spec"),  # each setting declared once; the run's settings, validated
    ("pipeline",),  # Signals and settings in, a run record out; no paths
    ("report",),  # the writers
    ("fleet",),  # statistics over many runs (they name parameters as the reports do)
    ("app",),  # the commands, files in and out
    ("batch", "demo"),  # fid batch (Dask tasks of the commands), make demo's data
    ("cli", "__main__", "__init__"),  # the command line and the public API
)


def units(root: Path) -> list[str]:
    """Every unit of the package at ``root``: its modules and subpackages."""
    out = [p.stem for p in root.glob("*.py")]
    out += [p.name for p in root.iterdir() if p.is_dir() and (p / "__init__.py").exists()]
    return sorted(out)


def imports(root: Path, package: str) -> dict[str, set[tuple[str, str]]]:
    """For each unit, the units it imports, with where (``file:line``)."""
    graph: dict[str, set[tuple[str, str]]] = {u: set() for u in units(root)}
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(root)
        unit = rel.parts[0].removesuffix(".py")
        # the module's own package, as a dotted name (for relative imports)
        here = [package, *rel.parts[:-1]]
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            targets: list[str] = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = here[: len(here) - (node.level - 1)]
                    mod = ".".join(base + ([node.module] if node.module else []))
                else:
                    mod = node.module or ""
                # ``from . import x`` / ``from fid import x``: x may be a unit itself
                targets = [f"{mod}.{a.name}" for a in node.names] if node.module is None else [mod]
                if node.module is not None and mod == package:
                    targets = [f"{mod}.{a.name}" for a in node.names]
            for t in targets:
                parts = t.split(".")
                if parts[0] != package:
                    continue
                dst = parts[1] if len(parts) > 1 else "__init__"
                if dst not in graph:  # ``from fid import __version__``: the package itself
                    dst = "__init__"
                if dst != unit:
                    graph[unit].add((dst, f"{rel}:{node.lineno}"))
    return graph


def violations(root: Path, package: str, layers) -> list[str]:
    """Upward imports, units no layer declares, and cycles between units."""
    layer = {u: i for i, names in enumerate(layers) for u in names}
    graph = imports(root, package)
    out = [f"{u}: in no layer" for u in graph if u not in layer]
    for src, edges in sorted(graph.items()):
        for dst, where in sorted(edges):
            if src in layer and dst in layer and layer[dst] > layer[src]:
                out.append(f"{where}: {src} (layer {layer[src]}) imports {dst} ({layer[dst]})")
    # cycles: depth-first search over the unit graph
    succ = {u: sorted({d for d, _ in e}) for u, e in graph.items()}
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(u: str) -> None:
        state[u] = 1
        stack.append(u)
        for v in succ.get(u, []):
            if state.get(v) == 1:
                out.append("cycle: " + " → ".join(stack[stack.index(v) :] + [v]))
            elif v not in state:
                visit(v)
        stack.pop()
        state[u] = 2

    for u in sorted(succ):
        if u not in state:
            visit(u)
    return out


FID = Path(fid.__file__).resolve().parent


def test_every_import_points_down():
    assert violations(FID, "fid", LAYERS) == []


def test_every_unit_is_in_one_layer():
    declared = [u for names in LAYERS for u in names]
    assert len(declared) == len(set(declared))
    assert set(units(FID)) <= set(declared), sorted(set(units(FID)) - set(declared))


def module_cycles(package_dir: Path) -> list[str]:
    """Cycles between the modules of one package (``from .x import …``, ``from . import x``,
    in functions too): a lazy import inside a package hides a cycle as it does between
    packages."""
    name = package_dir.name
    succ: dict[str, set[str]] = {p.stem: set() for p in package_dir.glob("*.py")}
    for path in package_dir.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.ImportFrom):
                if node.level == 1:
                    mods = [node.module] if node.module else [a.name for a in node.names]
                elif node.module and node.module.startswith(f"fid.{name}."):
                    mods = [node.module.split(".")[2]]
                else:
                    continue
                succ[path.stem] |= {m.split(".")[0] for m in mods if m.split(".")[0] in succ}
    out: list[str] = []
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(u: str) -> None:
        state[u] = 1
        stack.append(u)
        for v in sorted(succ[u] - {u, "__init__"}):
            if state.get(v) == 1:
                out.append(f"{name}: " + " → ".join(stack[stack.index(v) :] + [v]))
            elif v not in state:
                visit(v)
        stack.pop()
        state[u] = 2

    for u in sorted(succ):
        if u not in state and u != "__init__":
            visit(u)
    return out


def test_no_cycle_between_the_modules_of_a_package():
    packages = [p for p in FID.iterdir() if p.is_dir() and (p / "__init__.py").exists()]
    assert [c for p in sorted(packages) for c in module_cycles(p)] == []


def test_a_planted_module_cycle_fails(tmp_path):
    root = _plant(tmp_path, {"__init__.py": "", "a.py": "from .b import x\n",
                             "b.py": "def f():\n    from .a import y\n"})  # fmt: skip
    assert module_cycles(root) == ["pkg: a → b → a"]


def _plant(tmp_path: Path, files: dict[str, str]) -> Path:
    root = tmp_path / "pkg"
    for rel, text in files.items():
        p = root / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text)
    return root


LOW_HIGH = (("low",), ("high",))


def test_a_planted_upward_import_fails(tmp_path):
    # the checker is the one above: it must see an upward import however it is written
    for text in (
        "from ..high import thing\n",  # relative, module level
        "def f():\n    from pkg.high import thing\n",  # absolute, inside a function
        "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from ..high import x\n",
        "import pkg.high.deep\n",
    ):
        root = _plant(tmp_path / str(abs(hash(text))), {
            "__init__.py": "", "high/__init__.py": "", "high/deep.py": "",
            "low/__init__.py": "", "low/mod.py": text,
        })  # fmt: skip
        found = violations(root, "pkg", (*LOW_HIGH, ("__init__",)))
        assert any("low (layer 0) imports high (1)" in v for v in found), (text, found)


def test_a_planted_cycle_fails(tmp_path):
    root = _plant(tmp_path, {
        "__init__.py": "", "a.py": "from . import b\n", "b.py": "def f():\n    from . import a\n",
    })  # fmt: skip
    found = violations(root, "pkg", (("a", "b", "__init__"),))
    assert any(v.startswith("cycle: a → b → a") for v in found), found


def test_downward_imports_pass(tmp_path):
    root = _plant(tmp_path, {
        "__init__.py": "", "low/__init__.py": "", "high/__init__.py": "from ..low import x\n",
    })  # fmt: skip
    assert violations(root, "pkg", (*LOW_HIGH, ("__init__",))) == []
