"""fid — identification of commensurate fractional-order systems from input/output data.

The public API is re-exported here lazily (so ``fid --help`` does not pay for numpy/scipy).
"""

from __future__ import annotations

__version__ = "0.1.0"

_EXPORTS = {
    "CommensurateTF": "fid.fractional",
    "PseudoStateSpace": "fid.fractional",
    "TimeResponse": "fid.fractional",
    "mittag_leffler": "fid.fractional",
    "prabhakar": "fid.fractional",
    "observable_canonical": "fid.fractional",
    "ss_to_tf": "fid.fractional",
    "simulate": "fid.fractional",
    "gl_simulate": "fid.fractional",
    "Signals": "fid.types",
    "Source": "fid.types",
    "Grid": "fid.types",
    "ModelStructure": "fid.types",
    "FilterSpec": "fid.types",
    "Estimate": "fid.types",
    "load": "fid.io",
    "make_grid": "fid.prefilter",
    "least_squares": "fid.estimate",
    "noise_compensated_ls": "fid.estimate",
    "recursive_ls": "fid.estimate",
    "srivc": "fid.estimate",
    "output_error": "fid.estimate",
    "search_alpha": "fid.search",
    "search_order": "fid.search",
    "residual_test": "fid.validation",
    "fit_run": "fid.pipeline",
    "build_spec": "fid.spec",
    "FidError": "fid.errors",
    "SpecError": "fid.errors",
    "DataError": "fid.errors",
    "OutputError": "fid.errors",
    "IdentifiabilityError": "fid.errors",
    "UnstableError": "fid.errors",
}

__all__ = ["__version__", *sorted(_EXPORTS)]


def __getattr__(name: str):
    mod = _EXPORTS.get(name)
    if mod is None:
        raise AttributeError(f"module 'fid' has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(mod), name)
    globals()[name] = value
    return value


def __dir__():
    return __all__
