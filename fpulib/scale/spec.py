"""A sweep's arguments as one checked object: :class:`SweepSpec`.

:func:`fpulib.scale.sweep.sweep`, :func:`fpulib.scale.sweep.check_sweep`, :func:`fpulib.scale.sweep.check_arguments`
and :func:`fpulib.scale.sweep.estimate` build one from their keyword arguments (or take one), checked once, in its
constructor, with the limits of :mod:`!fpulib._limits`; the plans, the store and the runners take it as it is.
:meth:`SweepSpec.key_args` is what a sweep's store and its export are keyed on.
"""

from __future__ import annotations

import importlib.util
from dataclasses import dataclass, fields

from .._limits import BATCH, DRAWS, SAMPLE_EVERY, SEED, SERIES_POINTS, SPAN, T_END, WORKERS
from .._limits import DT as DT_LIMIT
from .._limits import WINDOW as WINDOW_LIMIT
from .._validate import ParameterTypeError, check_bool, check_choice
from ..engine.simulate import DEFAULT_METHOD, METHODS
from ..ensembles.ensemble import DEFAULT_SPAN
from ..ensembles.recurrence import WINDOW
from .cluster import check_timeout, parse_address
from .grid import SERIES_POINTS as DEFAULT_SERIES_POINTS
from .grid import SweepGrid
from .stores import check_store_path, check_store_type

__all__ = ["KEY_ARGS", "SweepSpec"]

#: The arguments a sweep's key records, in this order (:meth:`SweepSpec.key_args`).
KEY_ARGS = (
    "grid", "draws", "seed", "batch", "span", "t_end", "sample_every", "window", "method", "dt", "keep_series",
    "series_points",
)  # fmt: skip


@dataclass(frozen=True)
class SweepSpec:
    """Every argument of :func:`fpulib.scale.sweep.sweep`, checked and normalised (module docstring).

    ``grid`` becomes a :class:`~fpulib.scale.grid.SweepGrid`; ``span`` defaults to
    :data:`!fpulib.ensembles.ensemble.DEFAULT_SPAN` when ``t_end`` is not given; ``connect_timeout`` to
    :data:`fpulib.scale.cluster.CONNECT_SECONDS`; a ``scheduler`` address is parsed.
    """

    grid: object
    draws: int
    seed: int = 0
    batch: int | None = None
    client: object = None
    scheduler: str | None = None
    workers: int | None = None
    connect_timeout: float | None = None
    dashboard: bool = False
    store: object = None
    span: float | None = None
    t_end: float | None = None
    sample_every: float | None = None
    window: float = WINDOW
    method: str = DEFAULT_METHOD
    dt: float | None = None
    keep_series: bool = False
    series_points: int = DEFAULT_SERIES_POINTS
    progress: bool = True

    def __post_init__(self):
        grid = self.grid if isinstance(self.grid, SweepGrid) else SweepGrid(self.grid)
        v = {
            "grid": grid,
            "draws": DRAWS.check(self.draws),
            "seed": SEED.check(self.seed),
            "batch": BATCH.check_optional(self.batch),
            "span": SPAN.check_optional(self.span),
            "t_end": T_END.check_optional(self.t_end),
            "sample_every": SAMPLE_EVERY.check_optional(self.sample_every),
            "window": WINDOW_LIMIT.check(self.window),
            "method": str(check_choice("method", self.method, METHODS)),
            "dt": DT_LIMIT.check_optional(self.dt),
            "keep_series": check_bool("keep_series", self.keep_series),
            "series_points": SERIES_POINTS.check(self.series_points),
        }
        if v["span"] is not None and v["t_end"] is not None:
            raise ValueError("give span (t_end as a multiple of T_R) or t_end, not both")
        if v["span"] is None and v["t_end"] is None:
            v["span"] = DEFAULT_SPAN
        if v["span"] is not None and min(grid.values["n"]) < 3:
            raise ValueError(
                "grid['n']: n = 2 has no T_R for span to refer to (fpulib.ensembles.recurrence.recurrence_time samples "
                "at T_1/16 = 0.39, below the step dt = 0.5); use n >= 3, or give t_end"
            )
        v["progress"] = check_bool("progress", self.progress)
        v["dashboard"] = check_bool("dashboard", self.dashboard)
        if v["dashboard"] and importlib.util.find_spec("bokeh") is None:
            raise ValueError("dashboard=True needs bokeh, which Dask's dashboard draws with: pip install bokeh")
        v["connect_timeout"] = check_timeout(self.connect_timeout)
        v["workers"] = WORKERS.check_optional(self.workers)
        if self.client is not None:
            from distributed import Client

            if not isinstance(self.client, Client):
                raise ParameterTypeError(
                    f"client must be a distributed.Client (or None; an address goes to scheduler=), got {self.client!r}"
                )
        v["scheduler"] = None if self.scheduler is None else parse_address(self.scheduler)[0]
        v["store"] = check_store_type(self.store)
        check_store_path(v["store"])
        for name, value in v.items():
            object.__setattr__(self, name, value)

    @classmethod
    def of(cls, grid, draws=None, seed=0, **options) -> SweepSpec:
        """``grid`` itself if it is a :class:`SweepSpec` (then nothing else may be given), else one built from the
        arguments; an unknown option is a ``TypeError`` naming it."""
        if isinstance(grid, SweepSpec):
            if draws is not None or seed != 0 or options:
                raise ValueError("pass a SweepSpec alone, or a grid with keyword arguments")
            return grid
        allowed = [f.name for f in fields(cls) if f.name not in ("grid", "draws", "seed")]
        unknown = [k for k in options if k not in allowed]
        if unknown:
            raise ParameterTypeError(f"{unknown[0]!r} is not an option of sweep; allowed: {', '.join(allowed)}")
        return cls(grid, draws, seed, **options)

    def key_args(self) -> dict:
        """The checked values a sweep's store and its export are keyed on (``KEY_ARGS``; the grid as a dict)."""
        return {k: self.grid.as_dict() if k == "grid" else getattr(self, k) for k in KEY_ARGS}
