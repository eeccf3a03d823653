"""The adaptive observer (8)+(10) -> ObserverResult."""

from ._observer import default_ao, observer_bank, run_observer

__all__ = ["default_ao", "observer_bank", "run_observer"]
