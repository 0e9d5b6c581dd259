"""The checked objects of an ensemble: :class:`Setting` (one paper setting) and :class:`RunOptions` (how it runs).

Each is checked once, in its constructor, with the limits of :mod:`!fpulib._limits`; the functions below the
entry points (:func:`fpulib.ensembles.ensemble.plan_ensemble`, the runners, the kernels) take them as
they are and do not check again.
"""

from __future__ import annotations

import os
from dataclasses import asdict, dataclass, fields

import numpy as np

from .._limits import DRAWS, DT, KEEP_MODES, MAX_DT, MAX_SETTING_N, PERCENT, SAMPLE_EVERY, SEED, T_END, WORKERS
from .._limits import WINDOW as WINDOW_LIMIT
from .._limits import N as N_LIMIT
from .._validate import check_bool, check_choice, check_int, check_real
from ..engine.integrators.splitting import DEFAULT_DT, SCHEMES
from ..engine.models import ALL_COUPLINGS, TERMS, FPUTChain, drawn_chain, mode_state
from ..engine.modes import period_of
from ..engine.simulate import DEFAULT_METHOD, METHODS
from ..engine.tolerances import as_generator
from .recurrence import WINDOW, checked_recurrence_time

__all__ = ["MAX_N", "RunOptions", "Setting", "draw_seed"]

#: Largest chain of a :class:`Setting` (:data:`!fpulib._limits.MAX_SETTING_N`).
MAX_N = MAX_SETTING_N


@dataclass(frozen=True)
class Setting:
    """One setting of the paper: chain size, coupling, tolerance and where it sits.

    ``coupling`` is ``"symmetric"`` (Eq. 2), ``"asymmetric"`` (Eq. 5) or ``"bond"`` (the
    bond-disordered control, :func:`fpulib.engine.models.bond_disordered`);
    ``terms`` is ``"both"``, ``"linear"`` or ``"nonlinear"``; the initial state
    puts amplitude ``amplitude`` in homogeneous mode ``mode`` (the paper:
    mode 1, amplitude 1).  ``n`` is 2..:data:`MAX_N`.  ``alpha`` and
    ``amplitude`` must be non-zero: the linear chain (α = 0) and the chain at
    rest (A = 0) exchange no energy between modes, so their recurrence time is
    undefined.  A negative α (or A) is the mirrored potential (x → −x) and is
    allowed: :func:`fpulib.ensembles.recurrence.recurrence_time` simulates it as it is.
    """

    n: int = 64
    alpha: float = 0.25
    percent: float = 1.0
    terms: str = "both"
    coupling: str = "symmetric"
    mode: int = 1
    amplitude: float = 1.0

    def __post_init__(self):
        object.__setattr__(self, "n", N_LIMIT.check(self.n))
        alpha = check_real("alpha", self.alpha)
        if alpha == 0.0:
            raise ValueError("alpha must be != 0 (either sign): the linear chain exchanges no energy, T_R is undefined")
        object.__setattr__(self, "alpha", alpha)
        object.__setattr__(self, "percent", PERCENT.check(self.percent))
        object.__setattr__(self, "terms", str(check_choice("terms", self.terms, TERMS)))
        object.__setattr__(self, "coupling", str(check_choice("coupling", self.coupling, ALL_COUPLINGS)))
        object.__setattr__(self, "mode", check_int("mode", self.mode, minimum=1, maximum=self.n))
        amplitude = check_real("amplitude", self.amplitude)
        if amplitude == 0.0:
            raise ValueError("amplitude must be != 0 (either sign): a chain at rest stays at rest, T_R is undefined")
        object.__setattr__(self, "amplitude", amplitude)

    def chain(self, seed) -> FPUTChain:
        """The chain of one tolerance draw from ``seed`` (int, SeedSequence or Generator)."""
        return self.chain_of(as_generator(seed))

    def chain_of(self, rng: np.random.Generator) -> FPUTChain:
        """:meth:`chain` of a ``Generator``: the setting is checked, so the chain is built without checks."""
        x0, v0 = mode_state(self.n, self.mode, self.amplitude)
        return drawn_chain(self.n, self.alpha, self.percent, self.terms, self.coupling, rng, x0, v0)

    def draw(self, seed: int, draws: int, d: int) -> FPUTChain:
        """Draw ``d`` of the ensemble ``(seed, draws)``: the one way :func:`ensemble` builds its chains."""
        return self.drawn(*_checked_draw(seed, draws, d))

    def drawn(self, seed: int, draws: int, d: int) -> FPUTChain:
        """:meth:`draw` of a seed, draw count and draw checked already (a :class:`RunOptions`'s)."""
        return self.chain_of(np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(d,))))

    def period(self) -> float:
        """``T_1`` of this setting's N (:func:`fpulib.engine.modes.fundamental_period`)."""
        return period_of(self.n)

    def recurrence_time(self) -> float:
        """``T_R`` of the homogeneous chain with this setting's N, α and initial state."""
        return checked_recurrence_time(self.n, self.alpha, self.mode, self.amplitude)

    def as_dict(self) -> dict:
        return asdict(self)


def _checked_draw(seed, draws, draw) -> tuple[int, int, int]:
    """A draw's seed, count and index: any count of draws has seeds (an ensemble runs at most ``MAX_DRAWS``)."""
    seed = SEED.check(seed)
    draws = check_int("draws", draws, minimum=1)
    return seed, draws, check_int("draw", draw, minimum=0, maximum=draws - 1)


def draw_seed(seed: int, draws: int, draw: int) -> np.random.SeedSequence:
    """The seed of draw ``draw`` of an ensemble ``(seed, draws)``, equal to ``SeedSequence(seed).spawn(draws)[draw]``.

    Built directly as ``SeedSequence(seed, spawn_key=(draw,))``: O(1) in ``draws``.
    """
    seed, draws, draw = _checked_draw(seed, draws, draw)
    return np.random.SeedSequence(seed, spawn_key=(draw,))


@dataclass(frozen=True)
class RunOptions:
    """How an ensemble of ``setting`` runs: every argument of :func:`fpulib.ensembles.ensemble.ensemble`, checked once.

    Built from the keyword arguments of ``ensemble``, :func:`fpulib.ensembles.cache.cached_ensemble` and a sweep's
    tasks; normalised to plain ints, floats and str (``np.int64(4)`` draws is ``4``), ``workers=None`` to
    ``os.cpu_count()``.  ``t_end`` and ``sample_every`` stay ``None`` when not given (the plan resolves them:
    ``1.5 T_R`` and ``T_1/8``); the step is checked here against the sample interval it will run in.
    :meth:`key_args` is what the results cache keys an entry on.
    """

    setting: Setting
    draws: int = 100
    seed: int = 0
    t_end: float | None = None
    sample_every: float | None = None
    keep_modes: int = 4
    window: float = WINDOW
    method: str = DEFAULT_METHOD
    dt: float | None = None
    workers: int | None = None
    progress: bool = True

    def __post_init__(self):
        from .._limits import check_setting_type

        setting = check_setting_type(self.setting, Setting)
        values = {
            "draws": DRAWS.check(self.draws),
            "seed": SEED.check(self.seed),
            "t_end": T_END.check_optional(self.t_end),
            "sample_every": SAMPLE_EVERY.check_optional(self.sample_every),
            "keep_modes": KEEP_MODES.check(self.keep_modes, maximum=setting.n),
            "window": WINDOW_LIMIT.check(self.window),
            "method": str(check_choice("method", self.method, METHODS)),
        }
        every = self.resolved_sample_every(setting, values["sample_every"])
        if self.dt is not None:
            values["dt"] = DT.check(self.dt, maximum=min(every, MAX_DT))
        else:
            values["dt"] = None
            if values["method"] in SCHEMES and every < DEFAULT_DT:
                raise ValueError(
                    f"sample_every must be >= the default step dt = {DEFAULT_DT} of {values['method']!r}, got "
                    f"{every:.6g}: raise sample_every or pass a smaller dt"
                )
        values["workers"] = WORKERS.check((os.cpu_count() or 1) if self.workers is None else self.workers)
        values["progress"] = check_bool("progress", self.progress)
        for name, value in values.items():
            object.__setattr__(self, name, value)

    @classmethod
    def of_checked(
        cls, setting, draws, seed, t_end, sample_every, keep_modes, window, method, dt, workers=1, progress=False
    ) -> RunOptions:
        """:class:`RunOptions` of values each checked already (a sweep's :class:`~fpulib.scale.sweep.SweepSpec`, the
        task's draws, a keep_modes within ``setting.n``): only the check that ties them to ``setting`` (the step
        in its sample interval), not the values' own checks again."""
        opts = object.__new__(cls)
        values = {
            "setting": setting, "draws": draws, "seed": seed, "t_end": t_end, "sample_every": sample_every,
            "keep_modes": keep_modes, "window": window, "method": method, "dt": dt, "workers": workers,
            "progress": progress,
        }  # fmt: skip
        for name, value in values.items():
            object.__setattr__(opts, name, value)
        every = opts.every
        if dt is not None and dt > min(every, MAX_DT):
            raise ValueError(f"dt must be <= {min(every, MAX_DT)}, got {dt}")  # DT.check's message for this bound
        if dt is None and method in SCHEMES and every < DEFAULT_DT:
            raise ValueError(
                f"sample_every must be >= the default step dt = {DEFAULT_DT} of {method!r}, got "
                f"{every:.6g}: raise sample_every or pass a smaller dt"
            )
        return opts

    @staticmethod
    def resolved_sample_every(setting: Setting, sample_every: float | None) -> float:
        """The sample interval a run takes: ``sample_every``, or ``T_1/8`` of ``setting``."""
        return setting.period() / 8 if sample_every is None else sample_every

    @property
    def every(self) -> float:
        """:meth:`resolved_sample_every` of these options."""
        return self.resolved_sample_every(self.setting, self.sample_every)

    def as_args(self) -> dict:
        """The options as a dict by name (the setting included), as :func:`check_ensemble_arguments` returns them."""
        return {f.name: getattr(self, f.name) for f in fields(self)}

    def key_args(self) -> dict:
        """What the results cache keys an entry on: every option but the setting and the run-only ones."""
        return {k: v for k, v in self.as_args().items() if k not in ("setting", *RUN_ONLY)}


#: Options that change how an ensemble runs, not what it returns: not part of a cache key.
RUN_ONLY = ("workers", "progress")
