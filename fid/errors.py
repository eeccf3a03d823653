"""Errors raised by fid, and the exit codes the command line maps them to.

Every error fid raises on purpose is a :class:`FidError`. Its message is one line that names the
quantity, what was expected and what was found. The CLI (``fid.cli``) is the one place that turns
these into a line on stderr and an exit code; the library never prints or exits.

Exit codes (documented in docs/cli.md):

====  =====================================================================
code  meaning
====  =====================================================================
0     success
1     internal error (a bug in fid: please report it)
2     usage error (unknown option, malformed command line)
3     :class:`SpecError` — an invalid model, structure or setting
4     :class:`DataError` — input data that cannot be used as given
5     :class:`OutputError` — an output exists (no ``--force``) or cannot be written
6     :class:`IdentifiabilityError` — the data cannot determine the model
7     :class:`NoModelError` — the run was written, but no method gave a stable model
130   interrupted (Ctrl-C); what was being written is removed
====  =====================================================================
"""

from __future__ import annotations

__all__ = [
    "FidError",
    "SpecError",
    "UnstableError",
    "DataError",
    "OutputError",
    "IdentifiabilityError",
    "NoModelError",
    "CANDIDATE_ERRORS",
    "failure_reason",
    "printable",
    "printable_tree",
    "describe_value",
]

import re
from typing import Any

# C0 controls (tab and newline too: one message is one line), DEL, C1 controls (CSI is \x9b),
# and the bidirectional overrides/isolates that reorder what a terminal shows
_UNPRINTABLE = re.compile("[\x00-\x1f\x7f-\x9f\u061c\u200e\u200f\u202a-\u202e\u2066-\u2069]")


def printable(text: str) -> str:
    """``text`` with every control character shown as its escape (``\\x1b``, ``\\u202e``).

    Anything printed that came from a file (topic, schema, column and file names, descriptions)
    passes through this, so a log cannot retitle, erase or recolour the terminal. The CLI
    boundary applies it to every error message, and ``fid inspect`` to its table.

    Parameters
    ----------
    text : str
        What is to be printed (converted with ``str``).

    Returns
    -------
    str
        The text with control characters escaped.
    """
    text = str(text)
    if _UNPRINTABLE.search(text) is None:
        return text
    return _UNPRINTABLE.sub(_escape, text)


def printable_tree(value):
    """A copy of a JSON-like value with :func:`printable` applied to every string in it (for a
    document from a file, e.g. fit.json, about to be shown in the terminal).

    Parameters
    ----------
    value : object
        A string, dict, list or any other JSON value.

    Returns
    -------
    object
        The same structure, its strings escaped.
    """
    if isinstance(value, str):
        return printable(value)
    if isinstance(value, dict):
        return {printable_tree(k): printable_tree(v) for k, v in value.items()}
    if isinstance(value, list):
        return [printable_tree(v) for v in value]
    return value


def _escape(m: re.Match) -> str:
    c = ord(m.group())
    return f"\\x{c:02x}" if c < 0x100 else f"\\u{c:04x}"


def describe_value(value) -> str:
    """A value as a message shows it: ``nan``, ``1e+300``, ``'abc'`` — never ``np.float64(nan)``.

    numpy scalars print as the Python number they hold, floats in ``repr`` precision, strings
    quoted and escaped, anything else by its type name and a short escaped ``repr``.

    Parameters
    ----------
    value : object
        The value a message names.

    Returns
    -------
    str
    """
    try:
        import numpy as np

        if isinstance(value, np.generic):
            value = value.item()
    except ImportError:  # pragma: no cover - numpy is a dependency
        pass
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, str):
        return printable(repr(value[:80] + ("…" if len(value) > 80 else "")))
    text = repr(value)
    return printable(text if len(text) <= 60 else f"{type(value).__name__} {text[:60]}…")


class FidError(Exception):
    """Base class of every error fid raises deliberately.

    Parameters
    ----------
    message : str
        What went wrong: the quantity, what was expected and what was found. It may span
        lines; ``str(error)`` joins it into one.

    Attributes
    ----------
    message : str
        The message as given.
    exit_code : int
        The command line's exit code for this error (1 here: a bug; subclasses override it).
    """

    exit_code: int = 1

    def __init__(self, message: str) -> None:
        super().__init__(message)
        self.message = message

    def __str__(self) -> str:  # one line, always
        return " ".join(self.message.split())


class SpecError(FidError, ValueError):
    """An invalid model, structure, filter or setting (exit code 3).

    Also a :class:`ValueError`. Takes the ``message`` of :class:`FidError`.
    """

    exit_code = 3


class UnstableError(SpecError):
    """A polynomial in s^α violates Matignon's stability criterion.

    Parameters
    ----------
    what : str
        What the polynomial is ("denominator", "F(p^α)", "observer polynomial").
    root : complex
        The offending root λ of the polynomial in s^α.
    alpha : float
        The commensurate order.

    Attributes
    ----------
    what, root, alpha
        As given (``root`` as complex, ``alpha`` as float).
    margin : float
        Matignon's margin |arg λ| − απ/2 in rad (≤ 0: not stable).
    """

    def __init__(self, what: str, root: complex, alpha: float) -> None:
        import cmath
        import math

        self.what, self.root, self.alpha = what, complex(root), float(alpha)
        arg = abs(cmath.phase(self.root))
        bound = self.alpha * math.pi / 2
        self.margin = arg - bound
        super().__init__(
            f"{what} is not stable (Matignon): root λ={_fmt_complex(self.root)} has "
            f"|arg λ|={arg:.4g} ≤ απ/2={bound:.4g} (margin {self.margin:.3g} rad)"
        )


class DataError(FidError, ValueError):
    """Input data that cannot be used as given (exit code 4).

    Also a :class:`ValueError`. Takes the ``message`` of :class:`FidError`.
    """

    exit_code = 4


class OutputError(FidError, OSError):
    """An output that exists (and ``--force`` was not given) or cannot be written (exit 5).

    Also an :class:`OSError`. Takes the ``message`` of :class:`FidError`.
    """

    exit_code = 5


class IdentifiabilityError(FidError):
    """The data cannot determine the model (rank-deficient regression, too few samples; exit 6).

    Takes the ``message`` of :class:`FidError`.
    """

    exit_code = 6


class NoModelError(IdentifiabilityError):
    """The run was fitted and written, but no method gave a stable model (exit code 7).

    fit.json holds every method's estimate and why it was not selected; a batch or CI user
    must not read such a run as a success.

    Parameters
    ----------
    out : str
        The run directory that was written.
    reasons : str
        Why no method gave a model, one clause per method.

    Attributes
    ----------
    out, reasons
        As given.
    record, doc
        The run record and the fit.json document written (None until the command that wrote
        them sets them).
    """

    exit_code = 7

    def __init__(self, out: str, reasons: str) -> None:
        self.out, self.reasons = str(out), reasons
        # set by the command that wrote the run (a RunRecord and the fit.json document)
        self.record: Any = None
        self.doc: Any = None
        super().__init__(
            f"no method gave a stable model ({reasons}); {self.out}/fit.json was written with "
            "the estimates and the reasons"
        )


def _fmt_complex(z: complex) -> str:
    if z.imag == 0:
        return f"{z.real:.4g}"
    sign = "+" if z.imag >= 0 else "-"
    return f"{z.real:.4g}{sign}{abs(z.imag):.4g}j"


# What a search candidate or an estimator may fail with, and how its failure is told. A search
# tries many candidates (α, n, m, τ, x(0) or not) and a run several estimators; on measured
# data some of them fail — a singular instrument matrix, an unstable iterate whose simulation
# overflows, a Gauss–Newton step that meets a NaN. Such a failure ends that candidate, not the
# search: it is recorded with its reason in the search's table and the search goes on. Only
# when nothing is left does the run raise its FidError. The failures caught are fid's own
# errors and the numerical ones numpy and scipy raise (ArithmeticError, ValueError —
# numpy.linalg.LinAlgError is one); programming errors (TypeError, KeyError, AttributeError …)
# are not caught, so a bug still shows as one.

#: what one candidate of a search, or one estimator of a run, may fail with
CANDIDATE_ERRORS: tuple[type[BaseException], ...] = (FidError, ArithmeticError, ValueError)


def failure_reason(exc: BaseException) -> str:
    """The one-line reason of a candidate's failure for its search table.

    Parameters
    ----------
    exc : BaseException
        What the candidate raised (one of :data:`CANDIDATE_ERRORS`).

    Returns
    -------
    str
        fid's own message, or ``numerical failure (Type: message)`` for numpy's and scipy's.
    """
    if isinstance(exc, FidError):
        return str(exc)
    text = " ".join(str(exc).split())
    return f"numerical failure ({type(exc).__name__}: {text[:200]})"
