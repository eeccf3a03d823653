"""``fit_run``: a run of one log (:mod:`.fit`), or one model of several (:mod:`.joint`)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

from ..errors import SpecError
from ..types import Signals
from .clock import Progress
from .fit import fit_with_plan
from .joint import JointRunRecord, experiments, fit_joint, is_joint
from .record import RunRecord

if TYPE_CHECKING:
    from ..spec import PipelineSpec

__all__ = ["fit_run"]


def fit_run(
    signals: Signals | Sequence[Signals],
    spec: PipelineSpec,
    *,
    validation: Signals | None = None,
    progress: Progress | None = None,
) -> RunRecord | JointRunRecord:
    """Identify the model of one record, or one model of several (``fid fit`` without the
    writing).

    Several logs, several windows (``spec.window``), the pieces of a log between its gaps
    (``spec.split_gaps``) or a held past input (``spec.past``) make a joint fit
    (:func:`fid.pipeline.joint.fit_joint`, docs/joint.md), which returns a
    :class:`~fid.pipeline.joint.JointRunRecord`.

    Parameters
    ----------
    signals : Signals or sequence of Signals
        The log, e.g. from :func:`fid.load`, or several.
    spec : PipelineSpec
        The settings, e.g. from :func:`fid.build_spec`.
    validation : Signals, optional
        A separate record to validate on (``--validate-data``); ``spec.validate`` holds out
        the end of ``signals`` instead.
    progress : callable, optional
        ``progress(stage, done, total)``, called as each stage and search step starts.

    Returns
    -------
    RunRecord or JointRunRecord
        Everything the report writers need.

    Raises
    ------
    IdentifiabilityError
        The data cannot determine the model (constant input, too few samples, every method
        failed, a search found no stable model).
    SpecError
        A setting does not fit this log (methods that need uniform sampling on a non-uniform
        log, a validation part too short, ``ao`` of the wrong length).
    """
    parts = experiments(signals, spec)
    if is_joint(parts, spec):
        if validation is not None:
            raise SpecError(
                "--validate-data does not apply to a joint fit: validate the common model on "
                "the held-out log with fid predict RUN LOG"
            )
        return fit_joint(parts, spec, progress=progress)
    return fit_with_plan(parts[0], spec, validation=validation, progress=progress)[0]
