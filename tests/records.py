"""Run records for tests that need only a few sections of fit.json."""

from fid.record import FitRecord

#: the sections fit.json must have (fid/io/fit.schema.json), with placeholder values
REQUIRED = {
    "fid_version": "0",
    "input": {"path": "log.csv", "sha256": "", "format": "csv", "n_samples": 10, "dt": 0.1},
    "structure": {"alpha": 0.6, "n": 2, "m": 1},
    "prefilter": {"spec": "svf"},
    "intersample": {"u": "zoh"},
}


def record(**sections) -> FitRecord:
    """A FitRecord of ``sections`` (JSON, as fit.json holds them) over placeholder required ones;
    a section given as a dict is merged into the placeholder of the same name."""
    doc = {k: dict(v) if isinstance(v, dict) else v for k, v in REQUIRED.items()}
    for k, v in sections.items():
        doc[k] = {**doc[k], **v} if isinstance(v, dict) and isinstance(doc.get(k), dict) else v
    return FitRecord.from_json(doc)
