"""Several inputs are tuples, never "the first plus the extras": every per-input quantity is one
tuple in input order (``Signals.inputs``, ``Grid.inputs``/``intersamples``/``delays``,
``ModelStructure.ms``, ``Estimate.numerators``/``delays``, ``Filtered.input_cols``,
``EstimateRecord.models``/``delays``/``u0s``) and a single input is the k = 1 case of the same
code. No name of fid's source says ``_extra`` (read with :mod:`ast`)."""

import ast
from pathlib import Path

import numpy as np

import fid
from fid.types import Grid, ModelStructure, Signals, Source

FID = Path(fid.__file__).resolve().parent


def test_no_extra_names_in_fid():
    found = []
    for path in sorted(FID.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            names = []
            if isinstance(node, ast.Name):
                names = [node.id]
            elif isinstance(node, ast.Attribute):
                names = [node.attr]
            elif isinstance(node, ast.arg):
                names = [node.arg]
            elif isinstance(node, ast.keyword) and node.arg:
                names = [node.arg]
            elif isinstance(node, (ast.FunctionDef, ast.ClassDef)):
                names = [node.name]
            elif isinstance(node, ast.Constant) and isinstance(node.value, str):
                names = [node.value] if node.value.isidentifier() else []
            found += [f"{path.relative_to(FID)}:{node.lineno} {n}" for n in names if "_extra" in n]
    assert not found, found


def test_one_input_is_the_k_1_case():
    t = np.arange(5.0)
    one = Signals(t=t, u=np.ones(5), y=t, names={"u": "u"}, source=Source("m", "", "csv"), dt=1.0)
    assert one.n_inputs == 1 and one.inputs[0] is one.u and one.input_names == ("u",)
    two = Signals(t=t, u=(np.ones(5), t), y=t, names={"u": "a"}, source=one.source, dt=1.0,
                  input_names=("a", "b"))  # fmt: skip
    assert two.n_inputs == 2 and two.input_names == ("a", "b")
    g = Grid(1.0, two.inputs, t, ("zoh", "foh"), delays=(0.5,))
    assert g.delays == (0.5, 0.0) and g.intersample == "zoh" and g.delay == 0.5
    assert Grid(1.0, one.u, t, "foh").intersamples == ("foh",)
    st = ModelStructure(0.5, 2, (2, 1))
    assert st.ms == (2, 1) and st.m == 2 and ModelStructure(0.5, 2, 2).ms == (2,)
