"""Fractional-order numerics: Mittag-Leffler functions, commensurate transfer functions,
stability, pseudo-state realisations and exact simulation. Pure numerics, no I/O."""

from ._grunwald import gl_simulate, gl_weights
from ._kernels import PoleSet, poles_of, rational_response, residues
from ._mittag_leffler import mittag_leffler, ml_derivative, prabhakar
from ._realization import (
    PseudoStateSpace,
    canonical_state_numerators,
    observable_canonical,
    ss_to_tf,
)
from ._simulate import (
    INTERSAMPLE,
    Convolver,
    FilterBank,
    TimeResponse,
    causal_convolve,
    check_grid,
    free_response_columns,
    powers,
    simulate,
    split_delay,
)
from ._tf import CommensurateTF, check_alpha, check_stable_poly, stability_margin

__all__ = [
    "INTERSAMPLE",
    "Convolver",
    "FilterBank",
    "CommensurateTF",
    "PoleSet",
    "PseudoStateSpace",
    "TimeResponse",
    "canonical_state_numerators",
    "causal_convolve",
    "check_alpha",
    "check_grid",
    "check_stable_poly",
    "free_response_columns",
    "gl_simulate",
    "gl_weights",
    "mittag_leffler",
    "ml_derivative",
    "observable_canonical",
    "poles_of",
    "powers",
    "prabhakar",
    "rational_response",
    "residues",
    "simulate",
    "split_delay",
    "ss_to_tf",
    "stability_margin",
]
