"""The whole of fit.json as one record."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from ._base import Record, empty, record
from ._convert import from_json
from ._estimate import EstimateRecord, ModelRecord
from ._frequency import FrequencyRecord
from ._sections import (
    AlphaRecord,
    DelayRecord,
    InitialStateRecord,
    InputRecord,
    IntersampleRecord,
    MetricsRecord,
    ObserverRecord,
    OperatingPointRecord,
    OrderSearchRecord,
    PrefilterRecord,
    SamplingRecord,
    StructureRecord,
    ValidationRecord,
)

__all__ = ["SCHEMA", "FitRecord", "RunEntry"]

#: the schema name and version fit.json carries (docs/formats.md)
SCHEMA = "fid.fit/1"


@record
class FitRecord(Record):
    """One ``fid fit`` run as fit.json records it (schema ``fid.fit/1``, docs/formats.md): what
    every report writer, ``fid predict``, ``fid export``, ``fid batch`` and
    :func:`fid.load_run` read.

    Written by :meth:`to_json` (fid.report), read back by :meth:`from_json` (fid.io's
    ``read_record``, after the document is checked against fid/io/fit.schema.json); the two
    are inverse: ``FitRecord.from_json(r.to_json()) == r`` and, for every document fid writes,
    ``FitRecord.from_json(doc).to_json() == doc``.

    Each attribute is the section of the same name (``estimates`` by method, in the order they
    ran; ``truth`` the simulated model's a_i, b_j, x0 when the log says so; ``pipeline`` the
    settings; ``timings_s`` the seconds per stage; ``logs``, in a joint fit of several logs,
    each log's own record, whose ``estimates["joint"]`` is the common model on it). A section
    an older fid did not write reads as None (or empty).
    """

    schema: str = SCHEMA
    fid_version: str
    input: InputRecord
    structure: StructureRecord
    alpha: AlphaRecord | None = None
    delay: DelayRecord | None = None
    structure_search: OrderSearchRecord | None = None
    sampling: SamplingRecord | None = None
    validation: ValidationRecord | None = None
    prefilter: PrefilterRecord
    intersample: IntersampleRecord
    operating_point: OperatingPointRecord | None = None
    initial_state: InitialStateRecord | None = None
    estimates: Mapping[str, EstimateRecord] = empty()
    selected: str | None = None
    selection_rule: str = ""
    selection_reason: str | None = None
    model: ModelRecord | None = None
    metrics: MetricsRecord | None = None
    observer: ObserverRecord | None = None
    truth: Mapping[str, Any] | None = None
    frequency_response: FrequencyRecord | None = None
    pipeline: Mapping[str, Any] = empty()
    warnings: tuple[str, ...] = ()
    timings_s: Mapping[str, float] = empty()
    logs: tuple[FitRecord, ...] = ()

    @classmethod
    def from_json(cls, doc: Mapping[str, Any]) -> FitRecord:
        """The record of a fit.json document (parsed JSON; fid.io checks it against the schema
        first).

        Raises
        ------
        DataError
            A value has the wrong type: one line naming its path.
        """
        return from_json(cls, doc)

    @property
    def joint(self) -> bool:
        """Whether this is a joint fit of several logs (its ``logs`` each a log's record)."""
        return bool(self.logs)

    @property
    def estimate(self) -> EstimateRecord | None:
        """The selected estimate, None when no model was selected."""
        return self.estimates.get(self.selected) if self.selected else None


@dataclass(frozen=True)
class RunEntry:
    """One run folder of a batch output (:func:`fid.io.collect_runs`): what ``fid summary``,
    ``fid batch``'s table and the fleet report read of it.

    Attributes
    ----------
    log : str
        The folder's name (the log's).
    doc : FitRecord or None
        Its fit.json, None when the log failed.
    error : str or None
        The one-line error a failed log recorded (its ``status``), else None.
    batch : Mapping or None
        ``fid batch``'s batch.json of the folder (the selected estimate with its full
        covariance), when it wrote one.
    fleet : Mapping
        The fleet columns of this log (outlier, drift, time, unit …: fid.fleet), once computed.
    """

    log: str
    doc: FitRecord | None
    error: str | None
    batch: Mapping[str, Any] | None = None
    fleet: Mapping[str, Any] = field(default_factory=dict)
