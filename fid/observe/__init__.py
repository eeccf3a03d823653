"""The adaptive observer (8)+(10) -> ObserverResult."""

from ._observer import default_ao, run_observer

__all__ = ["default_ao", "run_observer"]
