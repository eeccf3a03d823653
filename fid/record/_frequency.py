"""fit.json's ``frequency_response``: every stable estimate's G(jω) with its 95 % band, the data's
estimate and the truth, on one grid."""

from __future__ import annotations

from collections.abc import Mapping

from ._base import Record, empty, record
from ._sections import Nums

__all__ = ["DataResponse", "FrequencyRecord", "Response"]


@record
class Response(Record):
    """One model's |G| (dB) and phase (deg), with the band's edges where a covariance gave one."""

    magnitude_db: Nums
    phase_deg: Nums
    magnitude_db_lo: Nums | None = None
    magnitude_db_hi: Nums | None = None
    phase_deg_lo: Nums | None = None
    phase_deg_hi: Nums | None = None


@record
class DataResponse(Record):
    """The data's nonparametric estimate (Welch's H1), with its coherence."""

    omega: Nums
    magnitude_db: Nums
    phase_deg: Nums
    coherence: Nums
    nperseg: int | None = None
    max_bins_per_point: int | None = None
    method: str = ""


@record
class FrequencyRecord(Record):
    """``frequency_response``: the grid (rad/s), the excited band, each method's response."""

    omega: Nums
    band: Nums
    band_method: str = ""
    methods: Mapping[str, Response] = empty()
    data: DataResponse | None = None
    truth: Response | None = None
