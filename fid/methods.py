"""The method table: what each estimator can do, written once.

Every decision ``fit_run`` makes about a method — may it run on a non-uniform log, can it
estimate x(0), does it add noise parameters, what does it start from, does it refine α, can it
drive the fixed observer — reads a row of :data:`METHODS`. Nothing else in fid lists methods'
abilities. Adding an estimator is one row here and one module in :mod:`fid.estimate`
(see docs/architecture.md).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .types import Estimate, Filtered, Grid, ModelStructure, RecursiveEstimate

__all__ = [
    "METHODS",
    "METHOD_NAMES",
    "FitInputs",
    "MethodInfo",
    "MethodSettings",
    "method",
    "names_where",
]


@dataclass(frozen=True)
class MethodSettings:
    """The run's settings the estimators read (the rest of a run's settings are the
    pipeline's; :meth:`of` takes these from a :class:`~fid.spec.PipelineSpec`, where they are
    declared with their defaults).

    Attributes
    ----------
    srivc_tol, srivc_max_iter : float, int
        srivc's stopping rule.
    nc_tol, nc_max_iter : float, int
        nc-ls's stopping rule.
    theta0, p0, v0, forgetting
        rls's start, initial covariance scale, noise start and forgetting factor.
    noise : str
        srivc's and oe's noise model: ``white``, ``auto`` or ``arma:P,Q`` (RIVC and
        Box–Jenkins; see :func:`fid.estimate.srivc`).
    """

    srivc_tol: float
    srivc_max_iter: int
    nc_tol: float
    nc_max_iter: int
    theta0: float | tuple[float, ...]
    p0: float
    v0: float
    forgetting: float
    noise: str = "white"

    @classmethod
    def of(cls, settings) -> MethodSettings:
        """These settings of any object that has them (a PipelineSpec)."""
        from dataclasses import fields

        return cls(**{f.name: getattr(settings, f.name) for f in fields(cls)})


@dataclass(frozen=True)
class FitInputs:
    """What an estimator row's ``fit`` receives.

    Attributes
    ----------
    filtered : Filtered
        The prefiltered regression data of the estimation part.
    grid : Grid
        u and y of the estimation part on the filters' uniform grid.
    structure : ModelStructure
        α, n, m.
    settings : MethodSettings
        The run's settings the estimators read (tolerances, RLS settings).
    ic : bool
        Estimate x(0) (only rows with ``estimates_x0`` see True).
    earlier : dict of str to Estimate
        The estimates of the methods that ran before this one (a start to reuse).
    alpha_free : bool
        α was searched, so a row with ``refines_alpha`` refines it jointly.
    delay_free : bool
        The dead time was searched, so a row with ``refines_delay`` refines it jointly (every
        row fits a known dead time: ``grid.delay`` delays u in every filter).
    fit_u0, fit_y0 : bool (fit_u0: or a tuple of bool, one per input)
        Estimate the rest level u0 / y0 (only rows with ``estimates_offsets`` see True).
    made : dict of str to Estimate
        Estimates the run made before its methods, by method: a search's (or the ``--ic auto``
        decision's) srivc fit, the decision's ls fit on this very prefiltering. A row returns
        its own (:func:`_made`: this structure, x(0) choice and dead times, converged) instead
        of fitting again.
    """

    filtered: Filtered
    grid: Grid
    structure: ModelStructure
    settings: MethodSettings
    ic: bool
    earlier: dict[str, Estimate]
    alpha_free: bool
    delay_free: bool = False
    fit_u0: bool | tuple[bool, ...] = False
    fit_y0: bool = False
    made: dict[str, Estimate] = field(default_factory=dict)


@dataclass(frozen=True)
class MethodInfo:
    """One estimator's row.

    Attributes
    ----------
    name : str
        The name used by ``--method`` and in fit.json.
    summary : str
        One line for the docs and ``fid fit --help``.
    estimates_x0 : bool
        It can estimate the initial pseudo-state x(0) (``--ic``).
    estimates_offsets : bool
        It can estimate the rest levels u0, y0 as parameters (``--u0/--y0 estimate``).
    needs_uniform : bool
        It needs uniform sampling (it filters v̂ sample by sample), so it is skipped on a
        non-uniform log.
    recursive : bool
        It returns a trajectory (:class:`~fid.types.RecursiveEstimate`); batch otherwise.
    noise_params : bool
        It estimates the n noise coefficients c as well (counted in the sample check).
    regression_cond : bool
        Its ``cond`` is that of a regression matrix, so the poor-excitation warning applies.
    starts_from : str or None
        The method whose estimate it starts from (run first when not requested).
    refines_alpha : bool
        It refines α jointly when α was searched.
    refines_delay : bool
        It refines the dead time τ jointly when τ was searched (every method fits a given τ:
        u is delayed exactly in the filters).
    fixed_observer : bool
        Its estimate can drive the fixed (non-adaptive) observer.
    settings : tuple of str
        The pipeline settings only this method reads (refused when it does not run).
    noise_model : bool
        It fits a discrete noise model with the plant (``--noise``: RIVC, Box–Jenkins) and
        uses a closed-loop log's reference (``--r``: srivc's instruments; oe through its
        srivc start).
    multi_input : bool
        It fits several inputs through a common denominator (``--u-col a,b``); the others
        are skipped on a several-input log.
    fit : callable
        ``fit(inputs: FitInputs) -> Estimate | RecursiveEstimate``.
    reads_filtered : bool
        Its ``fit`` reads ``inputs.filtered`` (the prefiltered regression); the run lets the
        filtered columns go once no method left (or the start it needs) reads them.
    """

    name: str
    summary: str
    estimates_x0: bool
    estimates_offsets: bool
    needs_uniform: bool
    recursive: bool
    noise_params: bool
    regression_cond: bool
    starts_from: str | None
    refines_alpha: bool
    refines_delay: bool
    fixed_observer: bool
    settings: tuple[str, ...]
    fit: Callable[[FitInputs], Estimate | RecursiveEstimate]
    multi_input: bool = False
    reads_filtered: bool = True
    noise_model: bool = False


def _made(x: FitInputs, name: str) -> Estimate | None:
    """The estimate of ``name`` the run already made, when it is the answer to this fit: the
    same structure, x(0) choice and dead times, and converged."""
    done = x.made.get(name)
    if (
        done is not None
        and done.structure == x.structure
        and done.converged
        and (done.x0 is not None) == x.ic
        and done.delays == x.grid.delays
    ):
        return done
    return None


def _ls(x: FitInputs) -> Estimate:
    from .estimate import least_squares

    done = _made(x, "ls")
    if done is not None:
        return done
    return least_squares(x.filtered, ic=x.ic, y0=x.fit_y0, u0=x.fit_u0)


def _nc_ls(x: FitInputs) -> Estimate:
    from .estimate import noise_compensated_ls

    # ls on the same regression, when it ran first: its θ and residuals are nc-ls's start
    start = x.earlier.get("ls")
    return noise_compensated_ls(
        x.filtered, tol=x.settings.nc_tol, max_iter=x.settings.nc_max_iter, start=start
    )


def _rls(x: FitInputs) -> RecursiveEstimate:
    from .estimate import recursive_ls

    s = x.settings
    return recursive_ls(x.filtered, theta0=s.theta0, p0=s.p0, v0=s.v0, forgetting=s.forgetting)


def _start(x: FitInputs, name: str) -> Estimate:
    """The estimate ``name`` made in this run, or made now (it was not requested)."""
    from .types import RecursiveEstimate

    done = x.earlier.get(name)
    if done is not None:
        return done
    out = method(name).fit(x)
    return out.final if isinstance(out, RecursiveEstimate) else out


def _srivc(x: FitInputs) -> Estimate:
    from .estimate import srivc

    # a search's converged srivc fit of this very structure is the answer: do not fit again
    # (the searches fit white noise: a noise model is fitted here)
    s = x.settings
    done = _made(x, "srivc") if s.noise == "white" else None
    if done is not None:
        return done
    return srivc(
        x.grid, x.structure, **_started(x, _start(x, "ls")), tol=s.srivc_tol,
        max_iter=s.srivc_max_iter, noise=s.noise,
    )  # fmt: skip


def _started(x: FitInputs, start: Estimate, a0=None) -> dict:
    """srivc's and oe's start from ``start`` (``a0``: its denominator made stable) and the
    run's x(0) and level settings, as keywords."""
    return dict(
        a0=start.a if a0 is None else a0,
        b0=start.b_all,
        x0_start=start.x0,
        ic=x.ic,
        y0=x.fit_y0,
        u0=x.fit_u0,
        offsets_start=(start.u0s, start.y0),
    )


def _oe(x: FitInputs) -> Estimate:
    from .estimate import output_error, stabilise

    # a structure search's oe fit (rescue.py): the answer already, with white noise
    done = _made(x, "oe") if x.settings.noise == "white" else None
    if done is not None:
        return done
    from .errors import CANDIDATE_ERRORS

    def from_(start: Estimate) -> Estimate:
        a0, _ = stabilise(start.a, x.structure.alpha)  # oe needs a stable start
        return output_error(
            x.grid, x.structure, **_started(x, start, a0), alpha_free=x.alpha_free,
            delay_free=x.delay_free, noise=x.settings.noise,
        )  # fmt: skip

    try:
        first: Estimate | None = from_(_start(x, "srivc"))
        error: BaseException | None = None
    except CANDIDATE_ERRORS as exc:
        first, error = None, exc
    if first is not None and first.tf().is_stable():
        return first
    # srivc's start led nowhere stable: ls's reflected, the stable one of the two kept
    # (rescue.py does the same, with more starts, inside the structure searches)
    try:
        second = from_(_start(x, "ls"))
    except CANDIDATE_ERRORS:
        second = None
    if second is not None and second.tf().is_stable():
        return second
    if first is not None:
        return first  # unstable: the run reports it as such
    assert error is not None
    raise error


# in the order they run (a method's start runs before it)
METHODS: tuple[MethodInfo, ...] = (
    MethodInfo(
        "ls",
        "least squares (21) on the prefiltered regression",
        estimates_x0=True,
        estimates_offsets=True,
        needs_uniform=False,
        recursive=False,
        noise_params=False,
        regression_cond=True,
        starts_from=None,
        refines_alpha=False,
        refines_delay=False,
        fixed_observer=True,
        settings=(),
        fit=_ls,
        multi_input=True,
    ),
    MethodInfo(
        "nc-ls",
        "noise-compensated least squares (22)-(24), batch iteration",
        estimates_x0=False,
        estimates_offsets=False,
        needs_uniform=True,
        recursive=False,
        noise_params=True,
        regression_cond=True,
        starts_from=None,
        refines_alpha=False,
        refines_delay=False,
        fixed_observer=True,
        settings=("nc_tol", "nc_max_iter"),
        fit=_nc_ls,
    ),
    MethodInfo(
        "rls",
        "recursive least squares with noise compensation (25)",
        estimates_x0=False,
        estimates_offsets=False,
        needs_uniform=True,
        recursive=True,
        noise_params=True,
        regression_cond=True,
        starts_from=None,
        refines_alpha=False,
        refines_delay=False,
        fixed_observer=False,
        settings=("theta0", "p0", "v0", "forgetting"),
        fit=_rls,
    ),
    MethodInfo(
        "srivc",
        "refined instrumental variables on the exact 1/Â(p^α) filters",
        estimates_x0=True,
        estimates_offsets=True,
        needs_uniform=False,
        recursive=False,
        noise_params=False,
        regression_cond=True,
        starts_from="ls",
        refines_alpha=False,
        refines_delay=False,
        fixed_observer=True,
        settings=(),
        fit=_srivc,
        multi_input=True,
        reads_filtered=False,  # the grid (its start, ls, reads it)
        noise_model=True,
    ),
    MethodInfo(
        "oe",
        "output-error least squares with exact sensitivities",
        estimates_x0=True,
        estimates_offsets=True,
        needs_uniform=False,
        recursive=False,
        noise_params=False,
        regression_cond=False,
        starts_from="srivc",
        refines_alpha=True,
        refines_delay=True,
        fixed_observer=True,
        settings=(),
        fit=_oe,
        multi_input=True,
        reads_filtered=False,
        noise_model=True,
    ),
)

METHOD_NAMES: tuple[str, ...] = tuple(m.name for m in METHODS)
_BY_NAME = {m.name: m for m in METHODS}


def method(name: str) -> MethodInfo:
    """The row of ``name``.

    Parameters
    ----------
    name : str
        A method name.

    Returns
    -------
    MethodInfo

    Raises
    ------
    KeyError
        ``name`` is not a method (the spec refuses such names before a run).
    """
    return _BY_NAME[name]


def names_where(names, ability: str, value: bool = True) -> list[str]:
    """The names among ``names`` (in their order) whose row has ``ability`` == ``value``.

    Parameters
    ----------
    names : iterable of str
        Method names.
    ability : str
        A boolean field of :class:`MethodInfo` (``estimates_x0``, ``needs_uniform`` …).
    value : bool
        The value to select.

    Returns
    -------
    list of str
    """
    return [n for n in names if getattr(_BY_NAME[n], ability) is value]
