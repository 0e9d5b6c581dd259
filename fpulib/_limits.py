"""The allowed range of each run parameter, defined once, and its one checker.

Every entry point (:func:`fpulib.ensembles.ensemble.ensemble`, :func:`fpulib.ensembles.cache.cached_ensemble`,
:func:`fpulib.ensembles.ensemble.simulate_draw`, :func:`fpulib.scale.sweep.sweep` and its checks,
:func:`fpulib.studies.placement.compare_placements`, the fidelity runs, the command line) checks a quantity
with the :class:`Limit` of this table, so the same bad value gets the same error type and the same message
wherever it is given:

* a value of the wrong type raises :class:`fpulib._validate.ParameterTypeError` (a ``TypeError``);
* a value outside the range raises ``ValueError`` naming the parameter and the bound it broke.

A bound that depends on another parameter (``keep_modes <= n``, ``dt <= sample_every``) is passed to
:meth:`Limit.check` as ``maximum=``, which tightens the table's bound and never widens it.
"""

from __future__ import annotations

from dataclasses import dataclass

from ._validate import MAX_SEED, ParameterTypeError, check_int, check_real, check_seed

__all__ = [
    "BAGS",
    "BATCH",
    "DRAWS",
    "DT",
    "KEEP_MODES",
    "LIMITS",
    "MAX_DRAWS",
    "MAX_DT",
    "MAX_PERCENT",
    "MAX_SETTING_N",
    "MAX_SPAN",
    "MAX_T_END",
    "MAX_WORKERS",
    "MODES",
    "PERCENT",
    "SAMPLE_EVERY",
    "SEED",
    "SERIES_POINTS",
    "SPAN",
    "T_END",
    "WINDOW",
    "WORKERS",
    "Limit",
    "N",
    "check_setting_type",
]

#: Largest ``t_end`` of one run (model time units).
MAX_T_END = 1e9
#: Largest integration step of a splitting scheme (it must also fit in one sample interval).
MAX_DT = 2.0
#: Tolerances are ``0 <= percent < MAX_PERCENT``: at 100 % a component value could reach 0.
MAX_PERCENT = 100.0
#: Largest chain of a :class:`fpulib.ensembles.ensemble.Setting`.  ``T_R`` is searched up to 1e5 ``T_1`` =
#: 2e5 (N + 1) time units, which must stay within ``MAX_T_END``; 4096 keeps a wide margin and is far beyond
#: what an ensemble of such chains could run.
MAX_SETTING_N = 4096
#: Largest ``draws`` (and ``bags``, ``batch``) of one ensemble.
MAX_DRAWS = 100_000
#: Largest number of worker threads or processes.
MAX_WORKERS = 256
#: Largest run length as a multiple of ``T_R``.
MAX_SPAN = 1000.0


@dataclass(frozen=True)
class Limit:
    """The allowed range of one quantity: ``kind`` ``"int"``, ``"real"`` or ``"seed"``, bounds and their inclusion."""

    name: str
    kind: str
    minimum: float | None = None
    maximum: float | None = None
    min_inclusive: bool = True
    max_inclusive: bool = True
    what: str = ""

    def check(self, value, *, maximum=None, max_inclusive: bool | None = None, name: str | None = None):
        """``value`` as an ``int`` or ``float`` in range, or the quantity's one error (naming ``name``, default its own).

        ``maximum`` (with ``max_inclusive``) is a bound that depends on another parameter; the tighter of it and
        the table's own applies.
        """
        name = self.name if name is None else name
        upper, upper_inclusive = self.maximum, self.max_inclusive
        if maximum is not None and (upper is None or maximum <= upper):
            tight = upper is not None and maximum == upper
            upper = maximum
            upper_inclusive = (
                (upper_inclusive and (max_inclusive is None or max_inclusive))
                if tight
                else (True if max_inclusive is None else max_inclusive)
            )
        if self.kind == "seed":
            return check_seed(value, name)
        if self.kind == "int":
            lo = None if self.minimum is None else int(self.minimum)
            if upper is not None and not upper_inclusive:
                upper = int(upper) - 1
            return check_int(name, value, minimum=lo, maximum=None if upper is None else int(upper))
        return check_real(
            name,
            value,
            minimum=self.minimum,
            maximum=upper,
            min_inclusive=self.min_inclusive,
            max_inclusive=upper_inclusive,
        )

    def check_optional(self, value, **bounds):
        """:meth:`check`, with ``None`` passed through (an option whose default is resolved later)."""
        return None if value is None else self.check(value, **bounds)


N = Limit("n", "int", 2, MAX_SETTING_N, what="oscillators of a setting")
PERCENT = Limit("percent", "real", 0.0, MAX_PERCENT, max_inclusive=False, what="tolerance, in per cent")
WINDOW = Limit(
    "window",
    "real",
    0.0,
    1.0,
    min_inclusive=False,
    max_inclusive=False,
    what="half-width of the recurrence window, in T_R",
)
DT = Limit("dt", "real", 0.0, MAX_DT, min_inclusive=False, what="step of a splitting scheme")
T_END = Limit("t_end", "real", 0.0, MAX_T_END, min_inclusive=False, what="length of a run")
SAMPLE_EVERY = Limit("sample_every", "real", 0.0, None, min_inclusive=False, what="sample interval")
SPAN = Limit("span", "real", 1.0, MAX_SPAN, min_inclusive=False, what="length of a run, in T_R")
SEED = Limit("seed", "seed", 0, MAX_SEED, what="master seed")
DRAWS = Limit("draws", "int", 1, MAX_DRAWS, what="tolerance draws")
BAGS = Limit("bags", "int", 1, MAX_DRAWS, what="bags of parts")
BATCH = Limit("batch", "int", 1, MAX_DRAWS, what="draws per task")
WORKERS = Limit("workers", "int", 1, MAX_WORKERS, what="threads or processes")
KEEP_MODES = Limit("keep_modes", "int", 1, MAX_SETTING_N, what="mode energies kept per draw (at most n)")
MODES = Limit("modes", "int", 1, MAX_SETTING_N, what="mode energies kept (at most n)")
SERIES_POINTS = Limit("series_points", "int", 2, 100_000, what="samples of a kept series")

#: Every limit, by quantity.
LIMITS = {
    limit.name: limit
    for limit in (
        N,
        PERCENT,
        WINDOW,
        DT,
        T_END,
        SAMPLE_EVERY,
        SPAN,
        SEED,
        DRAWS,
        BAGS,
        BATCH,
        WORKERS,
        KEEP_MODES,
        MODES,
        SERIES_POINTS,
    )
}


def check_setting_type(setting, setting_type):
    """``setting`` if it is a ``setting_type`` (:class:`fpulib.ensembles.ensemble.Setting`), else the one ``TypeError``."""
    if not isinstance(setting, setting_type):
        raise ParameterTypeError(f"setting must be an fpulib.ensembles.ensemble.Setting, got {type(setting).__name__}")
    return setting
