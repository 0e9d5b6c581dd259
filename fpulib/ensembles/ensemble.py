"""Monte Carlo ensembles: many independent tolerance draws of one paper setting.

The paper studies "100 different sets of tolerance values" per setting.
:func:`ensemble` runs ``draws`` of them in batches of
:data:`!fpulib.engine.integrators.splitting.LANES` consecutive draws (one vector register of doubles,
:data:`!fpulib.engine.integrators.splitting.LANES_BY_ISA`), one batch per thread at a time (the
compiled batch kernel advances a batch's draws in lockstep, one per vector lane, and releases the
GIL), and returns the tolerance arrays, the downsampled mode-energy series and the per-draw
recurrence metrics.

Reproducibility: draw ``d`` of ``ensemble(setting, draws=D, seed=s)`` is
:meth:`Setting.draw` ``(s, D, d)``, the chain of the generator
``default_rng(SeedSequence(s).spawn(D)[d])`` (built in O(1) by :func:`draw_seed`).
That depends on neither the worker count nor the order in which threads
finish, and each lane of the batch kernel is bit-identical to the scalar kernel's run of its
draw, so the result is bit-identical for any ``workers``, any batching and any lane count.

Interruption: Ctrl-C (``KeyboardInterrupt``) reaches the caller within about
a second: the calling thread waits on the draws with short timeouts, sets a
shared :class:`~fpulib.engine.simulate.StopToken` that the workers check between
batches and that every running batch's kernel polls once per step
(:func:`fpulib.engine.simulate.simulate_mode_energies` ``stop=``), waits at most
:data:`!fpulib._interrupt.JOIN_SECONDS` for the running ones and re-raises
(:func:`!fpulib._interrupt.run_jobs`, the runner every Monte Carlo of the package shares).  The workers are
daemon threads, so a script that dies of the interrupt exits at once.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import _limits
from .._interrupt import StopToken, run_jobs
from .._limits import DRAWS, MAX_DT, MODES, SAMPLE_EVERY, SEED, SPAN, T_END, check_setting_type
from .._limits import DT as DT_LIMIT
from .._limits import WINDOW as WINDOW_LIMIT
from .._validate import check_choice, check_int
from ..engine.integrators.splitting import LANES
from ..engine.simulate import (
    DEFAULT_METHOD,
    SCIPY_METHODS,
    RunSpec,
    resolve_run,
    run_mode_energies,
    run_mode_energy,
)
from ..engine.simulate import METHODS as METHODS_ALL
from .options import RunOptions, Setting, draw_seed
from .recurrence import (
    CLASSES,
    ESTIMATE_MARGIN,
    WINDOW,
    class_fractions,
    classify,
    estimated_recurrence_time,
    measured_metrics,
    recurrence_metrics,
)

__all__ = [
    "MAX_DRAWS",
    "MAX_ENSEMBLE_BYTES",
    "MAX_N",
    "DrawCollector",
    "EnsembleResult",
    "RunOptions",
    "RunPlan",
    "Setting",
    "check_ensemble_arguments",
    "check_memory_on_estimate",
    "draw_batches",
    "draw_seed",
    "ensemble",
    "measure_draw",
    "options_of",
    "plan_ensemble",
    "run_batch",
    "simulate_draw",
]

#: Largest chain of a :class:`Setting`.  ``T_R`` is searched up to 1e5 ``T_1``, which must stay within
#: :func:`~fpulib.engine.simulate.simulate`'s ``t_end <= MAX_T_END``; 4096 keeps a wide margin and is far beyond
#: what an ensemble of such chains could run (defined once, in ``fpulib._limits``).
MAX_N = _limits.MAX_SETTING_N
#: Largest ``draws`` of one ensemble (defined once, in ``fpulib._limits``).
MAX_DRAWS = _limits.MAX_DRAWS
#: Default length of each run as a multiple of ``T_R`` — ``t_end = DEFAULT_SPAN * T_R``.
DEFAULT_SPAN = 1.5
#: Largest estimated memory of one ensemble (its arrays plus one run per worker), in bytes — 2 GiB.
MAX_ENSEMBLE_BYTES = 2 * 1024**3


@dataclass(frozen=True, eq=False)
class EnsembleResult:
    """What :func:`ensemble` returns.

    Arrays have the draw as their first axis.  ``energies[d, :, k-1]`` is
    ``E_k(t)`` of draw ``d`` for ``k = 1..keep_modes``; a draw that diverged has
    valid samples only up to ``n_valid[d]`` (the rest is NaN, and
    ``labels[d] == "diverged"``: plot helpers cut there and say so).
    """

    setting: Setting
    seed: int
    t: np.ndarray  # (K,)
    energies: np.ndarray  # (D, K, keep_modes)
    total: np.ndarray  # (D, K) Σ_k E_k(t) over all N modes
    reference: np.ndarray  # (D,) Σ_k E_k(0)
    linear: np.ndarray  # (D, N)
    nonlinear: np.ndarray  # (D, N)
    bonds: np.ndarray  # (D, N+1)
    n_valid: np.ndarray  # (D,) samples before a stop
    t_stop: np.ndarray  # (D,)
    R: np.ndarray  # (D,) peak of the smoothed share E_k/Σ_j E_j in the window (nan if diverged)
    t_peak: np.ndarray  # (D,)
    depth: np.ndarray  # (D,)
    labels: np.ndarray  # (D,) class strings
    t_recurrence: float
    window: float
    method: str

    @property
    def draws(self) -> int:
        return int(self.R.shape[0])

    def fractions(self, confidence: float = 0.95) -> dict[str, tuple[float, float, float]]:
        """Fraction of draws in each class with a Clopper–Pearson interval."""
        return class_fractions(self.labels, confidence)

    def pick(self, label: str) -> int | None:
        """The draw that best represents a class: the one whose R is the class median (None if empty).

        For ``"diverged"`` it is the draw that diverged last.
        """
        label = check_choice("label", label, CLASSES)
        idx = np.flatnonzero(self.labels == label)
        if idx.size == 0:
            return None
        if label == "diverged":
            return int(idx[np.argmax(self.t_stop[idx])])
        r = self.R[idx]
        return int(idx[np.argmin(np.abs(r - np.median(r)))])

    def remeasure(
        self, *, relative_to: str = "current", **options
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Re-derive ``(R, t_peak, depth, labels)`` from the stored series with other metric options.

        ``options`` go to :func:`fpulib.ensembles.recurrence.recurrence_metrics` (``window``) and
        :func:`fpulib.ensembles.recurrence.classify` (``recurrence``, ``weak``, ``exchange``
        thresholds), so a chapter can show how a verdict moves with them without
        re-simulating.  A window wider than the stored run is refused.  ``relative_to`` is the
        denominator of the share (:meth:`share_series`): ``"current"`` (the book's R) or
        ``"initial"`` (R measured against E(0)).
        """
        class_opts = {k: options.pop(k) for k in ("recurrence", "weak", "exchange") if k in options}
        t1 = self.setting.period()
        out = []
        for d in range(self.draws):
            t, f = self.share_series(d, self.setting.mode, relative_to=relative_to)
            # a run that stopped early diverged, even if after the stored window: a wider window sees it
            diverged = self.labels[d] == "diverged" or int(self.n_valid[d]) < self.t.size
            m = recurrence_metrics(t, f, self.t_recurrence, t1, t_stop=self.t_stop[d], diverged=diverged, **options)
            label = classify(m.R, m.depth, m.diverged, **class_opts)
            out.append((m.R, m.t_peak, m.depth, label))
        r, tp, dp, lab = zip(*out, strict=True)
        return np.array(r), np.array(tp), np.array(dp), np.array(lab)

    def share_series(self, draw: int, mode: int = 1, *, relative_to: str = "current") -> tuple[np.ndarray, np.ndarray]:
        """``(t, E_mode(t)/Σ_k E_k(t))`` of one draw up to its stop (no NaNs): the f behind R.

        ``relative_to="initial"`` divides by ``Σ_k E_k(0)`` instead of the current harmonic energy.
        """
        draw = check_int("draw", draw, minimum=0, maximum=self.draws - 1)
        mode = check_int("mode", mode, minimum=1, maximum=self.energies.shape[2])
        relative_to = check_choice("relative_to", relative_to, ("current", "initial"))
        k = int(self.n_valid[draw])
        energy = self.energies[draw, :k, mode - 1]
        return self.t[:k], energy / (self.total[draw, :k] if relative_to == "current" else self.reference[draw])


@dataclass(frozen=True)
class RunPlan:
    """Everything one ensemble run needs, checked and resolved (T_R, defaults, sample times, the kernel's run)."""

    setting: Setting
    draws: int
    seed: int
    t_end: float
    sample_every: float
    keep_modes: int
    window: float
    method: str
    dt: float | None
    workers: int
    progress: bool
    t_recurrence: float
    times: np.ndarray
    run: RunSpec | None = None


def check_ensemble_arguments(
    setting, draws, seed, *, t_end, sample_every, keep_modes, window, method, dt, workers, progress
) -> dict:
    """The arguments of :func:`ensemble` checked and normalised (plain ints, floats, str), without T_R.

    The dict of :meth:`RunOptions.as_args`: :func:`fpulib.ensembles.cache.cached_ensemble` keys its entries on
    it, so ``np.int64(4)`` and ``4`` draws share one entry.
    """
    return RunOptions(
        setting, draws, seed, t_end, sample_every, keep_modes, window, method, dt, workers, progress
    ).as_args()


def _options(args) -> RunOptions:
    """``args`` as :class:`RunOptions` (a dict of :func:`check_ensemble_arguments` is checked into one)."""
    return args if isinstance(args, RunOptions) else RunOptions(**args)


def plan_ensemble(args: RunOptions | dict, *, span: float = DEFAULT_SPAN, t_recurrence: float | None = None) -> RunPlan:
    """Resolve the defaults (``t_end = span T_R``, ``sample_every = T_1/8``) and refuse a run that cannot fit.

    ``args`` are :class:`RunOptions` (or the dict of :func:`check_ensemble_arguments`); nothing is checked
    again but what ties the options to T_R (the window inside the run, the run's memory).  ``span``
    (checked by the caller: a sweep's) is the run length in T_R where ``t_end`` is not given; ``t_recurrence``
    a T_R the caller has (a sweep's, or its estimate in a dry run) instead of the setting's own.
    """
    opts = _options(args)
    setting, window, sample_every = opts.setting, opts.window, opts.every
    # the memory check first, on t_end or on T_R's estimate (a lower bound by ESTIMATE_MARGIN), so that a run
    # refused for its size is refused before T_R's simulation, which for a large N takes hours
    if opts.t_end is not None:
        _check_memory(opts, sample_every, opts.t_end, "")
    elif t_recurrence is None:
        check_memory_on_estimate(opts, span)
    t_rec = setting.recurrence_time() if t_recurrence is None else t_recurrence
    t_end = span * t_rec if opts.t_end is None else opts.t_end
    if t_end < (1.0 + window) * t_rec:
        raise ValueError(
            f"t_end must be >= (1 + window) * T_R = {(1 + window) * t_rec:.6g} so that the recurrence window is covered"
        )
    if sample_every > t_end:
        raise ValueError(f"sample_every must be <= t_end = {t_end:.6g}, got {sample_every}")
    _check_memory(opts, sample_every, t_end, "")
    modes = max(opts.keep_modes, setting.mode)
    run = resolve_run(
        t_end, sample_every, opts.method, opts.dt, width=_width(setting.n, modes, opts.method), modes=modes
    )
    return RunPlan(
        **{**opts.as_args(), "sample_every": sample_every, "t_end": t_end},
        t_recurrence=t_rec,
        times=run.times,
        run=run,
    )


def _width(n: int, modes: int, method: str) -> int:
    """Values a run of the engine stores per sample (its memory check): the states for SciPy, the energies otherwise."""
    return 2 * n if method in SCIPY_METHODS else modes + 1


def check_memory_on_estimate(args: RunOptions | dict, span: float) -> None:
    """Refuse, before T_R is simulated, a run of ``span`` T_R whose arrays exceed :data:`MAX_ENSEMBLE_BYTES` on T_R's
    estimate (:func:`fpulib.ensembles.recurrence.estimated_recurrence_time`, a lower bound by ``ESTIMATE_MARGIN``);
    nothing for a setting without an estimate.  ``args`` are :class:`RunOptions`."""
    opts = _options(args)
    setting = opts.setting
    estimate = estimated_recurrence_time(setting.n, setting.alpha, mode=setting.mode, amplitude=setting.amplitude)
    if estimate is None:
        return
    _check_memory(opts, opts.every, span * estimate / ESTIMATE_MARGIN, " (on T_R's estimate, not computed)")


def _check_memory(opts: RunOptions, sample_every: float, t_end: float, how: str) -> None:
    """Refuse a run whose arrays over ``t_end`` would exceed :data:`MAX_ENSEMBLE_BYTES` (``how`` says what t_end is)."""
    setting, draws, keep_modes = opts.setting, opts.draws, opts.keep_modes
    samples = t_end / sample_every + 1  # estimate, before sample_times allocates them
    # each worker holds one batch of LANES runs twice (the kernel's lanes-innermost output and the per-draw copies)
    series = draws * (keep_modes + 1) + opts.workers * 2 * min(LANES, draws) * (max(keep_modes, setting.mode) + 1)
    size = 8.0 * samples * series
    if size > MAX_ENSEMBLE_BYTES:
        raise ValueError(
            f"this ensemble would need ~{size / 1e9:.3g} GB{how} ({draws} draws x {samples:.3g} samples x "
            f"{keep_modes + 1} series of float64), above the limit MAX_ENSEMBLE_BYTES = {MAX_ENSEMBLE_BYTES / 1e9:.3g} GB: "
            f"raise sample_every (now {sample_every:.6g}) or lower draws, keep_modes or t_end"
        )


class _Stopped(Exception):
    """A draw saw the stop request (its result, if any, is incomplete and is dropped)."""


def simulate_draw(
    setting: Setting,
    draw: int = 0,
    *,
    seed: int = 0,
    draws: int = 100,
    modes: int = 4,
    span: float = 1.5,
    sample_every: float | None = None,
    window: float = WINDOW,
    method: str = DEFAULT_METHOD,
    dt: float | None = None,
):
    """Simulate and measure draw ``draw`` of the ensemble ``(setting, draws, seed)``: ``(run, metrics)``.

    The one per-draw runner: :func:`ensemble` runs the same steps for each of its draws, and the
    book's sliders and the benchmarks call this.  ``run`` keeps ``E_1..E_max(modes, mode)``;
    ``span``: run length in T_R, ``1 + window < span <= MAX_SPAN``; ``sample_every`` defaults to T_1/8.
    """
    setting = check_setting_type(setting, Setting)
    modes = MODES.check(modes, maximum=setting.n)
    window = WINDOW_LIMIT.check(window)
    span = SPAN.check(span)
    if span <= 1.0 + window:
        raise ValueError(f"span must be > {1.0 + window:g} (1 + window, the end of the recurrence window), got {span}")
    seed = SEED.check(seed)
    draws = DRAWS.check(draws)
    draw = check_int("draw", draw, minimum=0, maximum=draws - 1)
    sample_every = setting.period() / 8 if sample_every is None else SAMPLE_EVERY.check(sample_every)
    method = str(check_choice("method", method, METHODS_ALL))
    dt = DT_LIMIT.check_optional(dt, maximum=min(sample_every, MAX_DT))
    t_rec = setting.recurrence_time()
    t_end = T_END.check(span * t_rec)
    chain = setting.drawn(seed, draws, draw)
    run, metrics = measure_draw(
        setting, chain, t_end, sample_every, max(modes, setting.mode), t_rec, window, method, dt
    )
    return run, metrics


def measure_draw(setting, chain, t_end, sample_every, modes, t_recurrence, window, method, dt, stop=None):
    """Simulate ``chain`` (``E_1..E_modes``) and measure its recurrence; the kernel polls ``stop``, and so does this.

    The arguments are checked already (:func:`simulate_draw`'s, or a plan's): only what ties them together
    is checked here (:func:`fpulib.engine.simulate.resolve_run`), and the one-chain kernel runs
    (:func:`fpulib.engine.simulate.run_mode_energy`)."""
    width = 2 * chain.n if method in SCIPY_METHODS else modes + 1
    spec = resolve_run(t_end, sample_every, method, dt, width=width, modes=modes)
    res = run_mode_energy(chain, spec, stop)
    if stop is not None and stop.is_set():
        raise _Stopped
    return res, _metrics(setting, res, t_recurrence, window)


def _metrics(setting, res, t_recurrence, window):
    """The recurrence metrics of one run (:func:`fpulib.ensembles.recurrence.measured_metrics` on the share of
    ``mode``: the run and the window are checked already)."""
    return measured_metrics(
        res.t,
        res.energies[:, setting.mode - 1] / res.total,
        t_recurrence,
        setting.period(),
        window,
        float(res.t_stop),
        bool(res.diverged),
    )


def run_batch(plan: RunPlan, draws, stop: StopToken) -> list:
    """Simulate and measure the draws ``draws`` (a range): ``[(chain, E_1..E_keep, run, metrics), ...]``.

    The one per-draw runner of :func:`ensemble` and :func:`fpulib.scale.sweep.sweep`: the draws run
    together in the batch kernel (:func:`fpulib.engine.simulate.run_mode_energies` of the plan's checked run),
    each bit-identical to its own run, so the results do not depend on how the draws are batched.
    """
    if stop.is_set():
        raise _Stopped
    setting = plan.setting
    chains = [setting.drawn(plan.seed, plan.draws, d) for d in draws]
    runs = run_mode_energies(chains, plan.run, stop)
    if stop.is_set():
        raise _Stopped
    return [
        (chain, res.energies[:, : plan.keep_modes], res, _metrics(setting, res, plan.t_recurrence, plan.window))
        for chain, res in zip(chains, runs, strict=True)
    ]


def draw_batches(count: int, lanes: int = LANES) -> list[range]:
    """``range(count)`` cut into consecutive batches of at most ``lanes`` draws (the last may be shorter)."""
    return [range(start, min(start + lanes, count)) for start in range(0, count, lanes)]


class DrawCollector:
    """The ensemble's arrays, filled draw by draw (in any order)."""

    def __init__(self, plan: RunPlan):
        draws, k, n = plan.draws, plan.times.size, plan.setting.n
        self.energies = np.full((draws, k, plan.keep_modes), np.nan)
        self.total = np.full((draws, k), np.nan)
        self.reference = np.empty(draws)
        self.linear = np.empty((draws, n))
        self.nonlinear = np.empty((draws, n))
        self.bonds = np.empty((draws, n + 1))
        self.n_valid = np.empty(draws, dtype=np.int64)
        self.t_stop = np.empty(draws)
        self.R = np.empty(draws)
        self.t_peak = np.empty(draws)
        self.depth = np.empty(draws)
        self.labels = np.empty(draws, dtype=object)

    def store(self, d: int, out) -> None:
        chain, e, res, m = out
        self.energies[d, : e.shape[0]] = e
        self.total[d, : e.shape[0]] = res.total
        self.reference[d] = res.reference
        self.linear[d], self.nonlinear[d], self.bonds[d] = chain.linear, chain.nonlinear, chain.bonds
        self.n_valid[d] = e.shape[0]
        self.t_stop[d] = res.t_stop
        self.R[d], self.t_peak[d], self.depth[d], self.labels[d] = m.R, m.t_peak, m.depth, m.label

    def result(self, plan: RunPlan) -> EnsembleResult:
        arrays = {name: value for name, value in vars(self).items() if name != "labels"}
        return EnsembleResult(
            setting=plan.setting,
            seed=plan.seed,
            t=plan.times,
            labels=self.labels.astype(str),
            t_recurrence=plan.t_recurrence,
            window=plan.window,
            method=plan.method,
            **arrays,
        )


def _run_draws(plan: RunPlan) -> EnsembleResult:
    stop = StopToken()
    collected = DrawCollector(plan)
    bar = None
    if plan.progress:
        from tqdm.auto import tqdm

        s = plan.setting
        bar = tqdm(total=plan.draws, desc=f"{s.coupling} {s.terms} ±{s.percent:g}% N={s.n}", leave=False)

    batches = draw_batches(plan.draws)

    def on_result(j, outs):  # a batch reports its draws when it is done
        for d, out in zip(batches[j], outs, strict=True):
            collected.store(d, out)
        if bar is not None:
            bar.update(len(outs))

    try:
        run_jobs(lambda j: run_batch(plan, batches[j], stop), len(batches), plan.workers, stop, on_result)
    finally:
        if bar is not None:
            bar.close()
    return collected.result(plan)


def ensemble(
    setting: Setting,
    draws: int = 100,
    seed: int = 0,
    *,
    t_end: float | None = None,
    sample_every: float | None = None,
    keep_modes: int = 4,
    window: float = WINDOW,
    method: str = DEFAULT_METHOD,
    dt: float | None = None,
    workers: int | None = None,
    progress: bool = True,
) -> EnsembleResult:
    """Run ``draws`` independent tolerance draws of ``setting`` and measure each one's recurrence.

    Parameters
    ----------
    setting : Setting or RunOptions
        The setting; or :class:`RunOptions` holding it and every option below (then give nothing else).
    draws : int
        Number of draws, 1..:data:`MAX_DRAWS` (the paper: 100).
    seed : int
        Master seed (>= 0); draw ``d`` is :meth:`Setting.draw` ``(seed, draws, d)``.
    t_end : float, optional
        Length of each run; default ``1.5 T_R`` (``T_R`` of the homogeneous
        chain), which must cover the window ``(1 + window) T_R``.
    sample_every : float, optional
        Sampling interval; default ``T_1 / 8``.
    keep_modes : int
        How many mode energies ``E_1..E_keep`` to keep per draw (1..N).
    window : float
        Half-width of the recurrence window as a fraction of ``T_R`` (0..1).
    method, dt
        Integrator, as in :func:`~fpulib.engine.simulate.simulate`.
    workers : int, optional
        Threads; default ``os.cpu_count()``.  Results do not depend on it.
    progress : bool
        Show a ``tqdm.auto`` progress bar.

    A run whose arrays would exceed :data:`MAX_ENSEMBLE_BYTES` is refused before anything is
    allocated.  Integers and reals may be NumPy scalars.  Ctrl-C stops it within about a second
    (module docstring).
    """
    given = {
        "draws": draws, "seed": seed, "t_end": t_end, "sample_every": sample_every, "keep_modes": keep_modes,
        "window": window, "method": method, "dt": dt, "workers": workers, "progress": progress,
    }  # fmt: skip
    return _run_draws(plan_ensemble(options_of(setting, given)))


def options_of(setting, given: dict) -> RunOptions:
    """The :class:`RunOptions` of an entry point's arguments: ``setting`` itself if it is one (the other
    arguments then must be left at their defaults), else built (and checked) from ``setting`` and ``given``."""
    if isinstance(setting, RunOptions):
        changed = [k for k, v in given.items() if not _same(v, _DEFAULTS[k])]
        if changed:
            raise ValueError(
                f"{changed[0]} is given twice: pass a RunOptions alone (its {changed[0]} is {getattr(setting, changed[0])!r}), "
                "or a Setting with keyword arguments"
            )
        return setting
    return RunOptions(setting, **given)


def _same(a, b) -> bool:
    return a is b or (type(a) is type(b) and a == b)


#: :class:`RunOptions`' defaults, which :func:`options_of` compares the other arguments with.
_DEFAULTS = {f: getattr(RunOptions, f) for f in RunOptions.__dataclass_fields__ if f != "setting"}
