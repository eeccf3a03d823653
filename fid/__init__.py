"""fid — identification of commensurate fractional-order systems from input/output data.

The public API is re-exported here lazily (so ``fid --help`` does not pay for numpy/scipy), and
the subpackages (``fid.io``, ``fid.prefilter``, ``fid.estimate``, ``fid.observe``,
``fid.fractional``, ``fid.pipeline``, ``fid.report``, ``fid.app`` …) load on first attribute
access, so that ``import fid; fid.prefilter.prefilter(...)`` works.
"""

from __future__ import annotations

from ._lazy import lazy_exports
from ._version import __version__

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
    "RecursiveEstimate": "fid.types",
    "MethodResult": "fid.types",
    "ObserverResult": "fid.types",
    "RunRecord": "fid.pipeline.record",
    "SimulatedTruth": "fid.types",
    "Filtered": "fid.types",
    "Validation": "fid.types",
    "load": "fid.io",
    "load_mcap": "fid.io",
    "inspect_mcap": "fid.io",
    "read_run": "fid.io",
    "load_run": "fid.io",
    "FittedRun": "fid.model",
    "FitRecord": "fid.record",
    "EstimateRecord": "fid.record",
    "make_grid": "fid.prefilter",
    "least_squares": "fid.estimate",
    "noise_compensated_ls": "fid.estimate",
    "recursive_ls": "fid.estimate",
    "srivc": "fid.estimate",
    "output_error": "fid.estimate",
    "run_observer": "fid.observe",
    "search_alpha": "fid.pipeline",
    "search_order": "fid.pipeline",
    "residual_test": "fid.validation",
    "fit_run": "fid.pipeline",
    "simulate_run": "fid.pipeline",
    "METHODS": "fid.methods",
    "write_run": "fid.report",
    "write_reports": "fid.report",
    "build_spec": "fid.spec",
    "FidError": "fid.errors",
    "SpecError": "fid.errors",
    "DataError": "fid.errors",
    "OutputError": "fid.errors",
    "IdentifiabilityError": "fid.errors",
    "UnstableError": "fid.errors",
}

# subpackages and modules reachable as attributes of a bare ``import fid``
_SUBMODULES = (
    "cli",
    "app",
    "batch",
    "errors",
    "estimate",
    "excitation",
    "frequency",
    "fractional",
    "io",
    "methods",
    "model",
    "record",
    "observe",
    "pipeline",
    "prefilter",
    "rational",
    "report",
    "spec",
    "types",
    "validation",
)

__all__ = ["__version__", *sorted(_EXPORTS)]


__getattr__ = lazy_exports(__name__, _EXPORTS, _SUBMODULES)[0]


def __dir__():
    return __all__
