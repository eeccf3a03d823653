"""The commands: what each ``fid`` command does, files in and out, above the pipeline.

:mod:`.commands` reads a log (:mod:`fid.io`), runs the pipeline (:mod:`fid.pipeline`: Signals
and settings in, a run record out, no paths) and writes what the command writes
(:mod:`fid.report`). The CLI (:mod:`fid.cli`) and ``fid batch`` (:mod:`fid.batch`) call these;
nothing below this layer imports it (tests/unit/test_layering.py).

The names below load lazily, like :mod:`fid.pipeline`'s.
"""

from __future__ import annotations

from .._lazy import lazy_exports

_EXPORTS = {
    name: "commands"
    for name in (
        "REPORT_KINDS",
        "export_model",
        "export_to_file",
        "fit_to_dir",
        "load_signals",
        "predict_signals",
        "predict_to_file",
        "report_dir",
        "simulate_to_file",
        "summarise_dir",
    )
}

__all__ = sorted(_EXPORTS)


__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
