"""fit.json as one typed, versioned record (:class:`FitRecord`): what ``fid fit`` writes and every
reader of a run reads (the reports, ``fid predict``, ``fid export``, ``fid batch``,
:func:`fid.load_run`).

A tree of frozen dataclasses whose fields are fit.json's keys (docs/formats.md), converted by
one rule each way (:mod:`fid.record._convert`): ``to_json`` and ``from_json`` are inverse for
every document fid writes, key order included.
"""

from ._base import Record
from ._estimate import (
    EstimateRecord,
    InputEstimate,
    ModelInput,
    ModelRecord,
    NoiseRecord,
    ResidualTestRecord,
)
from ._fit import SCHEMA, FitRecord, RunEntry
from ._frequency import DataResponse, FrequencyRecord, Response
from ._sections import (
    AlphaRecord,
    DelayRecord,
    ICCandidate,
    InitialStateRecord,
    InputRecord,
    IntersampleRecord,
    LevelRecord,
    MetricsRecord,
    MetricsResidualTest,
    ObserverRecord,
    OperatingPointRecord,
    OrderRow,
    OrderSearchRecord,
    PrefilterRecord,
    SamplingRecord,
    StartRecord,
    StructureRecord,
    ValidationRecord,
)

__all__ = [
    "SCHEMA",
    "AlphaRecord",
    "DataResponse",
    "DelayRecord",
    "EstimateRecord",
    "NoiseRecord",
    "FitRecord",
    "FrequencyRecord",
    "ICCandidate",
    "InitialStateRecord",
    "InputEstimate",
    "InputRecord",
    "IntersampleRecord",
    "LevelRecord",
    "MetricsRecord",
    "MetricsResidualTest",
    "ModelInput",
    "ModelRecord",
    "ObserverRecord",
    "OperatingPointRecord",
    "OrderRow",
    "OrderSearchRecord",
    "PrefilterRecord",
    "Record",
    "ResidualTestRecord",
    "Response",
    "RunEntry",
    "SamplingRecord",
    "StartRecord",
    "StructureRecord",
    "ValidationRecord",
]
