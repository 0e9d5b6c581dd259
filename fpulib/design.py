r"""Design chart: how good must the components be for FPUT recurrence to survive?

This module turns ensembles on a grid of tolerance τ (percent) × array size N into the numbers an
engineer needs: the recurrence quality R over the draws, the probability of recurrence
P(N, τ), the largest tolerance τ_q(N) that keeps recurrence in a fraction ``q`` of the draws,
and a scaling law τ_q = c N^(−q_exp).

Modelling choices (all of them, so that a reader can disagree with any one)
--------------------------------------------------------------------------
The grid
    :func:`grid_plan` lists the cells: sizes :data:`SIZES` = 8 … 128, tolerances
    :data:`PERCENTS` = 0.1 … 10 %, tolerance in both terms of Eq. 2 (``"symmetric"``) or Eq. 5
    (``"asymmetric"``), α = 0.25, the paper's initial state (Eq. 3–4).  Every cell is an ensemble
    of the master seed 0, so draw ``d`` has the same standard-normal deviates in every cell of a
    size (common random numbers; ``SeedSequence(0).spawn(D)[d]`` does not depend on ``D``).
    Cells with N ≤ 64 have 100 draws (the book's :func:`fpulib.book.paper_ensemble`, shared with
    the other chapters).  N = 128 costs several times more per draw, so its new cells have
    :data:`DRAWS_128` = 50 draws, run to :data:`SPAN_128` = 1.3 T_R instead of the book's 1.5 T_R
    (R, depth and class only use t ≤ 1.25 T_R, and 0.05 T_R ≈ 60 T_1 of margin is far more than
    the T_1 smoothing window, so these metrics are the same as with 1.5 T_R; 13 % cheaper), and only tolerances up to 0.5 % are run there (at 5 % — the other
    chapters' ensemble — no draw recurs already); cells at 1, 2 and 10 % for N = 128 are left empty.
    N = 8 and 16 still recur in most draws at 10 %, so for them (only; they are cheap) the grid
    goes on to :data:`WIDE_PERCENTS` = 20 %, so that their τ_q is bracketed by the grid.
Success
    A draw "keeps recurrence" at threshold ``r`` if it did not diverge, its mode exchanged energy
    (depth ≤ :data:`fpulib.recurrence.EXCHANGE_THRESHOLD`, i.e. it is not "no exchange") and
    R ≥ ``r``.  For ``r = 0.8`` this is exactly the book's class "recurrence".
Recurrence-fraction curve
    For each size, P(τ) is fitted by a logistic curve in ln τ,
    ``P = 1 / (1 + exp(-(a + b ln τ)))``, to the binomial counts of all tolerances of that size by
    Firth-penalised maximum likelihood (:func:`fit_logistic`).  Firth's penalty (Jeffreys prior)
    keeps the estimate finite when the counts separate perfectly (100 % at one tolerance, 0 % at
    the next), which ordinary maximum likelihood cannot.  The curve tends to 1 as τ → 0: it
    assumes the ideal chain itself succeeds (true for r ≤ 0.9 at every N here; see
    :func:`fpulib.recurrence.homogeneous_return`).
τ_q(N)
    The tolerance where the fitted curve equals ``q`` (:func:`level_tolerance`).  A model-free
    check, :func:`crossing_tolerance`, interpolates the monotone (isotonic) fraction linearly in
    ln τ between grid points.
Uncertainty
    Bootstrap over draws (:func:`bootstrap_counts`): within one size, cells with the same number
    of draws are resampled with one set of draw indices (draw ``d`` is the same chain deviates in
    each, so the correlation between tolerances is kept); sizes are independent.  Intervals are
    percentile intervals of the refitted quantity.
Scaling law
    ``ln τ_q = ln c − q_exp ln N`` by ordinary least squares over the sizes whose τ_q lies inside
    the grid (:func:`fit_power_law`); its uncertainty from the bootstrap replicates and, as a
    check, from the least-squares covariance.
Interpolation in N
    Between two grid sizes, logit P is interpolated linearly in ln N between the two sizes'
    fitted curves (:func:`recurrence_probability`); outside 8 ≤ N ≤ 128 nothing is extrapolated.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._validate import check_choice, check_int, check_real
from .analysis import R_quantiles, median_R
from .ensemble import EnsembleResult, Setting
from .recurrence import EXCHANGE_THRESHOLD, RECURRENCE_THRESHOLD, binomial_interval, classify

__all__ = [
    "COUPLINGS",
    "DRAWS_128",
    "PERCENTS",
    "SIZES",
    "DesignGrid",
    "LevelResult",
    "bootstrap_counts",
    "build_grid",
    "crossing_tolerance",
    "design_grid",
    "fit_coverage",
    "fit_logistic",
    "fit_power_law",
    "grid_plan",
    "ideal_check",
    "level_tolerance",
    "logistic",
    "plot_fraction_curves",
    "plot_heatmap",
    "plot_levels",
    "plot_r_bands",
    "plot_scan",
    "probability_table",
    "probability_widget",
    "recurrence_probability",
    "recurrence_summary",
    "scaling_law",
    "sensitivity_settings",
    "success",
    "tolerance_levels",
]

#: Array sizes of the grid.
SIZES = (8, 16, 32, 64, 128)
#: Tolerances (percent) of the grid.
PERCENTS = (0.1, 0.25, 0.5, 1.0, 2.0, 5.0, 10.0)
#: Couplings of the grid: Eq. 2 and Eq. 5, tolerance in both terms.
COUPLINGS = ("symmetric", "asymmetric")
#: Draws of the new N = 128 cells (the other cells have the book's 100).
DRAWS_128 = 50
#: Run length (in T_R) of the new N = 128 cells; the window ends at (1 + WINDOW) T_R = 1.25 T_R.
SPAN_128 = 1.3
#: Tolerances run at N = 128 with DRAWS_128 draws (5 % comes from the other chapters).
PERCENTS_128 = (0.1, 0.25, 0.5)
#: Extra tolerances run only for WIDE_SIZES (they still recur at 10 %).
WIDE_PERCENTS = (20.0,)
WIDE_SIZES = (8, 16)
#: The threshold range the probability lookup accepts (the logistic model assumes the ideal chain succeeds).
THRESHOLD_RANGE = (0.5, 0.9)


def grid_plan(coupling: str, *, alpha: float = 0.25) -> list[tuple[Setting, int]]:
    """The cells of the design grid for one coupling: ``[(setting, draws), ...]`` (see the module docstring)."""
    coupling = check_choice("coupling", coupling, COUPLINGS)
    alpha = check_real("alpha", alpha)
    plan = []
    for n in SIZES:
        for p in PERCENTS + (WIDE_PERCENTS if n in WIDE_SIZES else ()):
            if n == 128 and p not in PERCENTS_128 and p != 5.0:
                continue
            draws = DRAWS_128 if (n == 128 and p != 5.0) else 100
            plan.append((Setting(n=n, alpha=alpha, percent=p, terms="both", coupling=coupling), draws))
    return plan


def success(R, depth, diverged, threshold: float = RECURRENCE_THRESHOLD) -> np.ndarray:
    """Whether each draw keeps recurrence: :func:`fpulib.recurrence.classify` calls it "recurrence".

    That is: not diverged, depth ≤ EXCHANGE_THRESHOLD and R ≥ ``threshold``.  The arrays
    broadcast; NaN entries (missing draws) count as no success.
    """
    threshold = check_real("threshold", threshold, minimum=0.0, maximum=1.0)
    R, depth, diverged = np.broadcast_arrays(
        np.asarray(R, dtype=float), np.asarray(depth, dtype=float), np.asarray(diverged, dtype=bool)
    )
    cells = zip(R.flat, depth.flat, diverged.flat, strict=True)
    ok = [classify(r, d, v, recurrence=threshold) == "recurrence" for r, d, v in cells]
    return np.array(ok, dtype=bool).reshape(R.shape)


@dataclass(frozen=True, eq=False)
class DesignGrid:
    """Per-draw results on the grid ``sizes × percents`` of one coupling.

    Arrays are ``(S, P, D)`` with ``D`` the largest number of draws of any cell; ``draws[s, p]``
    says how many of the ``D`` slots a cell fills (0: the cell was not computed).  Slot ``d`` is
    draw ``d`` of the cell's ensemble.
    """

    coupling: str
    sizes: np.ndarray  # (S,)
    percents: np.ndarray  # (P,)
    R: np.ndarray  # (S, P, D), NaN where missing or diverged
    depth: np.ndarray  # (S, P, D)
    diverged: np.ndarray  # (S, P, D) bool
    draws: np.ndarray  # (S, P) int

    def success(self, threshold: float = RECURRENCE_THRESHOLD) -> np.ndarray:
        """``(S, P, D)`` bool: the draw keeps recurrence at ``threshold`` (:func:`success`); False where missing."""
        ok = success(self.R, self.depth, self.diverged, threshold)
        return ok & self.present

    @property
    def present(self) -> np.ndarray:
        return np.arange(self.R.shape[2])[None, None, :] < self.draws[:, :, None]

    def counts(self, threshold: float = RECURRENCE_THRESHOLD) -> tuple[np.ndarray, np.ndarray]:
        """``(k, n)``, both ``(S, P)``: successes and draws per cell."""
        return self.success(threshold).sum(axis=2), self.draws.copy()

    def r_quantiles(self, quantiles=(0.1, 0.5, 0.9)) -> np.ndarray:
        """``(len(quantiles), S, P)`` quantiles of R per cell (:func:`fpulib.analysis.R_quantiles`: a diverged
        draw ranks lowest, as R = -1); NaN for empty cells."""
        q = np.asarray(quantiles, dtype=float)
        if q.ndim != 1 or q.size == 0 or not np.all(np.isfinite(q)) or np.any((q < 0) | (q > 1)):
            raise ValueError(f"quantiles must be a non-empty sequence of values in [0, 1], got {quantiles}")
        r = np.where(self.diverged, np.nan, self.R)
        out = np.full((q.size, *self.draws.shape), np.nan)
        for s, p in zip(*np.nonzero(self.draws), strict=True):
            out[:, s, p] = R_quantiles(r[s, p, : self.draws[s, p]], q)
        return out

    def index(self, n: int, percent: float) -> tuple[int, int] | None:
        """``(s, p)`` of a computed grid cell, or None."""
        s = np.flatnonzero(self.sizes == n)
        p = np.flatnonzero(np.isclose(self.percents, percent, rtol=0, atol=1e-9))
        if s.size and p.size and self.draws[s[0], p[0]] > 0:
            return int(s[0]), int(p[0])
        return None


def _cell(ens: EnsembleResult) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return ens.R.copy(), ens.depth.copy(), ens.labels == "diverged"


def _assemble(coupling: str, cells: dict) -> DesignGrid:
    sizes = np.array(sorted({n for n, _ in cells}))
    percents = np.array(sorted({float(p) for _, p in cells}))
    d_max = max(c[0].size for c in cells.values())
    shape = (sizes.size, percents.size, d_max)
    R, depth = np.full(shape, np.nan), np.full(shape, np.nan)
    diverged = np.zeros(shape, dtype=bool)
    draws = np.zeros(shape[:2], dtype=np.int64)
    for (n, p), (r, dp, dv) in cells.items():
        s, j = int(np.flatnonzero(sizes == n)[0]), int(np.flatnonzero(np.isclose(percents, p))[0])
        d = r.size
        R[s, j, :d], depth[s, j, :d], diverged[s, j, :d] = r, dp, dv
        draws[s, j] = d
    return DesignGrid(coupling, sizes, percents, R, depth, diverged, draws)


def build_grid(coupling: str, ensembles: dict) -> DesignGrid:
    """Assemble a :class:`DesignGrid` from ``{(n, percent): EnsembleResult}`` (all of one coupling)."""
    coupling = check_choice("coupling", coupling, COUPLINGS)
    if not ensembles:
        raise ValueError("ensembles must hold at least one (n, percent) -> EnsembleResult entry")
    for (n, p), ens in ensembles.items():
        if not isinstance(ens, EnsembleResult):
            raise ValueError(f"ensembles[{(n, p)}] must be an EnsembleResult, got {type(ens).__name__}")
        if ens.setting.n != n or not np.isclose(ens.setting.percent, p) or ens.setting.coupling != coupling:
            raise ValueError(f"ensembles[{(n, p)}] holds the setting {ens.setting}, not N = {n}, ±{p} %, {coupling}")
    return _assemble(coupling, {key: _cell(ens) for key, ens in ensembles.items()})


def design_grid(coupling: str, *, alpha: float = 0.25) -> DesignGrid:
    """The design grid of one coupling, every cell through the results cache.

    100-draw cells come from :func:`fpulib.book.paper_ensemble` (shared with the other chapters),
    the 50-draw N = 128 cells from :func:`fpulib.cache.cached_ensemble` with seed 0 and
    ``t_end = SPAN_128 T_R``.  Only R,
    depth and the diverged flag of each draw are kept (the energy series of 60 ensembles would
    not fit in memory comfortably).
    """
    from .book import BOOK_DRAWS, BOOK_SEED, paper_ensemble
    from .cache import cached_ensemble

    cells = {}
    for setting, draws in grid_plan(coupling, alpha=alpha):
        if draws == BOOK_DRAWS:
            ens = paper_ensemble(setting)
        else:
            t_end = SPAN_128 * setting.recurrence_time()
            ens = cached_ensemble(setting, draws, BOOK_SEED, t_end=t_end, progress=False)
        cells[setting.n, setting.percent] = _cell(ens)
        del ens
    return _assemble(coupling, cells)


# --- the recurrence-fraction curve -------------------------------------------------------------


def logistic(x, a, b):
    """``1 / (1 + exp(-(a + b x)))``, broadcasting; the model of P against ``x = ln τ``."""
    eta = np.asarray(a)[..., None] + np.asarray(b)[..., None] * np.asarray(x, dtype=float)
    return 0.5 * (1.0 + np.tanh(0.5 * eta))


def fit_logistic(x, k, n, *, firth: bool = True, iterations: int = 100) -> tuple[np.ndarray, np.ndarray]:
    """Fit ``P(x) = logistic(a + b x)`` to binomial counts ``k`` of ``n`` trials at ``x`` (grouped data).

    ``x`` is ``(P,)``; ``k`` and ``n`` are ``(..., P)`` (leading axes: independent fits, e.g.
    bootstrap replicates).  Cells with ``n = 0`` carry no weight.  With ``firth=True`` the score is
    Firth's modified score ``Σ_i (k_i − n_i π_i + h_i (1/2 − π_i)) (1, x_i)`` (``h_i``: leverage of
    cell ``i``), whose root is finite even for perfectly separated counts; Newton steps with step
    halving on the change.  Returns ``(a, b)`` with the leading shape; NaN where fewer than two
    cells have draws.
    """
    x = np.asarray(x, dtype=float)
    k = np.asarray(k, dtype=float)
    n = np.asarray(n, dtype=float)
    if x.ndim != 1 or k.shape[-1] != x.size:
        raise ValueError(f"k must have last axis of length len(x) = {x.size}, got shape {k.shape}")
    n = np.broadcast_to(n, k.shape)
    if np.any(n < 0) or np.any(k < 0) or np.any(k > n):
        raise ValueError("k and n must satisfy 0 <= k <= n")
    iterations = check_int("iterations", iterations, minimum=1, maximum=10_000)
    lead = k.shape[:-1]
    # start: least squares on the empirical logits with a continuity correction
    emp = np.log((k + 0.5) / (n - k + 0.5))
    w0 = (n > 0).astype(float)
    xm = (w0 * x).sum(-1) / np.maximum(w0.sum(-1), 1)
    sxx = (w0 * (x - xm[..., None]) ** 2).sum(-1)
    em = (w0 * emp).sum(-1) / np.maximum(w0.sum(-1), 1)
    b = np.where(sxx > 0, (w0 * (x - xm[..., None]) * (emp - em[..., None])).sum(-1) / np.where(sxx > 0, sxx, 1), 0.0)
    a = em - b * xm
    for _ in range(iterations):
        pi = logistic(x, a, b)
        w = n * pi * (1 - pi)
        i00, i01, i11 = w.sum(-1), (w * x).sum(-1), (w * x * x).sum(-1)
        det = i00 * i11 - i01**2
        good = det > 1e-300
        det = np.where(good, det, 1.0)
        inv00, inv01, inv11 = i11 / det, -i01 / det, i00 / det
        resid = k - n * pi
        if firth:
            h = w * (inv00[..., None] + 2 * inv01[..., None] * x + inv11[..., None] * x * x)
            resid = resid + h * (0.5 - pi)
        u0, u1 = resid.sum(-1), (resid * x).sum(-1)
        da = np.where(good, inv00 * u0 + inv01 * u1, 0.0)
        db = np.where(good, inv01 * u0 + inv11 * u1, 0.0)
        step = np.maximum(1.0, np.maximum(np.abs(da), np.abs(db)) / 5.0)  # cap a step at 5 in (a, b)
        a, b = a + da / step, b + db / step
        if np.all(np.maximum(np.abs(da), np.abs(db)) < 1e-10):
            break
    few = (n > 0).sum(-1) < 2
    a = np.where(few, np.nan, a).reshape(lead)
    b = np.where(few, np.nan, b).reshape(lead)
    return a, b


def level_tolerance(a, b, level: float = 0.9) -> np.ndarray:
    """The tolerance (percent) where the fitted curve ``logistic(a + b ln τ)`` equals ``level``; NaN if ``b >= 0``."""
    level = check_real("level", level, minimum=0.0, maximum=1.0, min_inclusive=False, max_inclusive=False)
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        out = np.exp((np.log(level / (1 - level)) - a) / b)
    return np.where(b < 0, out, np.nan)


def _isotonic_decreasing(y, w):
    """Weighted least-squares non-increasing fit (pool adjacent violators)."""
    blocks = []  # [mean, weight, length]
    for yi, wi in zip(y, w, strict=True):
        blocks.append([yi, wi, 1])
        while len(blocks) > 1 and blocks[-2][0] < blocks[-1][0]:
            m2, w2, l2 = blocks.pop()
            m1, w1, l1 = blocks.pop()
            wt = w1 + w2
            blocks.append([(m1 * w1 + m2 * w2) / wt if wt > 0 else 0.5 * (m1 + m2), wt, l1 + l2])
    return np.concatenate([np.full(length, m) for m, _, length in blocks])


def crossing_tolerance(percents, k, n, level: float = 0.9) -> float:
    """Model-free τ_q: where the isotonic (non-increasing) recurrence fraction crosses ``level``.

    The fraction ``k/n`` is made non-increasing in τ by weighted pool-adjacent-violators, then
    interpolated linearly in ln τ between the last grid tolerance at or above ``level`` and the
    next one.  Cells with ``n = 0`` are skipped.  Returns NaN if the fraction never drops below
    ``level`` on the grid, or is already below it at the smallest tolerance.
    """
    level = check_real("level", level, minimum=0.0, maximum=1.0, min_inclusive=False, max_inclusive=False)
    percents, k, n = (np.asarray(v, dtype=float) for v in (percents, k, n))
    if not (percents.shape == k.shape == n.shape) or percents.ndim != 1:
        raise ValueError("percents, k and n must be 1-D arrays of one length")
    if np.any(percents <= 0) or np.any(np.diff(percents) <= 0):
        raise ValueError("percents must be positive and increasing")
    keep = n > 0
    x, f, w = np.log(percents[keep]), k[keep] / n[keep], n[keep]
    if x.size < 2:
        return float("nan")
    g = _isotonic_decreasing(f, w)
    if g[0] < level or g[-1] >= level:
        return float("nan")
    i = int(np.flatnonzero(g >= level)[-1])  # g[i] >= level > g[i + 1]
    frac = (g[i] - level) / (g[i] - g[i + 1])
    return float(np.exp(x[i] + frac * (x[i + 1] - x[i])))


# --- bootstrap, τ_q and the scaling law ----------------------------------------------------------


def bootstrap_counts(grid: DesignGrid, threshold: float = RECURRENCE_THRESHOLD, *, n_boot: int = 1000, seed: int = 0):
    """``(n_boot, S, P)`` successes per cell, resampling draws with replacement.

    Within a size, cells with the same number of draws share the resampled draw indices (common
    random numbers: draw ``d`` is the same deviates at every tolerance); sizes, and groups of
    cells with different draw counts, are resampled independently.  Generator:
    ``default_rng(seed)``.
    """
    n_boot = check_int("n_boot", n_boot, minimum=1, maximum=100_000)
    seed = check_int("seed", seed, minimum=0)
    ok = grid.success(threshold)
    rng = np.random.default_rng(seed)
    out = np.zeros((n_boot, *grid.draws.shape), dtype=np.int64)
    for s in range(grid.sizes.size):
        for d in sorted(set(grid.draws[s][grid.draws[s] > 0].tolist())):
            cells = np.flatnonzero(grid.draws[s] == d)
            idx = rng.integers(0, d, size=(n_boot, d))
            out[:, s, cells] = ok[s][cells][:, idx].sum(axis=-1).T
    return out


@dataclass(frozen=True, eq=False)
class LevelResult:
    """τ_q(N) of one coupling: estimates, percentile intervals and bootstrap replicates."""

    coupling: str
    level: float
    threshold: float
    confidence: float
    sizes: np.ndarray  # (S,)
    a: np.ndarray  # (S,) fitted logistic intercepts
    b: np.ndarray  # (S,) slopes (per unit ln τ)
    tau: np.ndarray  # (S,) τ_q from the fit (percent)
    low: np.ndarray  # (S,)
    high: np.ndarray  # (S,)
    crossing: np.ndarray  # (S,) model-free τ_q (NaN if not bracketed by the grid)
    inside: np.ndarray  # (S,) bool: τ_q lies within the grid's tolerance range
    boot_a: np.ndarray  # (B, S)
    boot_b: np.ndarray  # (B, S)
    boot_tau: np.ndarray  # (B, S)


def tolerance_levels(
    grid: DesignGrid,
    level: float = 0.9,
    threshold: float = RECURRENCE_THRESHOLD,
    *,
    n_boot: int = 1000,
    seed: int = 0,
    confidence: float = 0.9,
) -> LevelResult:
    """τ_q(N): the largest tolerance at which a fraction ``level`` of the draws keeps recurrence.

    Logistic fit per size (:func:`fit_logistic`), τ from :func:`level_tolerance`, a
    ``confidence`` percentile interval from :func:`bootstrap_counts` replicates, and the
    model-free :func:`crossing_tolerance`.  ``inside`` is False where the fitted τ_q lies outside
    the grid's tolerance range (an extrapolation: reported, but not used by :func:`scaling_law`).
    """
    level = check_real("level", level, minimum=0.0, maximum=1.0, min_inclusive=False, max_inclusive=False)
    threshold = check_real("threshold", threshold, minimum=THRESHOLD_RANGE[0], maximum=THRESHOLD_RANGE[1])
    confidence = check_real(
        "confidence", confidence, minimum=0.0, maximum=1.0, min_inclusive=False, max_inclusive=False
    )
    x = np.log(grid.percents)
    k, n = grid.counts(threshold)
    a, b = fit_logistic(x, k, n)
    tau = level_tolerance(a, b, level)
    kb = bootstrap_counts(grid, threshold, n_boot=n_boot, seed=seed)
    ba, bb = fit_logistic(x, kb, n[None])
    bt = level_tolerance(ba, bb, level)
    alpha = 1 - confidence
    with np.errstate(invalid="ignore"):
        low = np.nanquantile(bt, alpha / 2, axis=0)
        high = np.nanquantile(bt, 1 - alpha / 2, axis=0)
    cross = np.array([crossing_tolerance(grid.percents, k[s], n[s], level) for s in range(grid.sizes.size)])
    lo_grid = np.array([grid.percents[n[s] > 0].min() for s in range(grid.sizes.size)])
    hi_grid = np.array([grid.percents[n[s] > 0].max() for s in range(grid.sizes.size)])
    inside = np.isfinite(tau) & (tau >= lo_grid) & (tau <= hi_grid)
    return LevelResult(
        grid.coupling, level, threshold, confidence, grid.sizes.copy(), a, b, tau, low, high, cross, inside, ba, bb, bt
    )


def fit_power_law(n, tau) -> tuple[float, float, float]:
    """Least-squares fit ``ln τ = ln c − q ln N``: returns ``(c, q, se_q)`` (``se_q``: standard error from the
    residual variance; NaN with only two points).  Non-finite or non-positive ``tau`` entries are dropped."""
    n, tau = np.asarray(n, dtype=float), np.asarray(tau, dtype=float)
    if n.shape != tau.shape or n.ndim != 1:
        raise ValueError("n and tau must be 1-D arrays of one length")
    keep = np.isfinite(tau) & (tau > 0) & (n > 0)
    if keep.sum() < 2:
        raise ValueError(f"need at least two finite positive tau values to fit a power law, got {int(keep.sum())}")
    x, y = np.log(n[keep]), np.log(tau[keep])
    (slope, intercept), cov = np.polyfit(x, y, 1, cov=True) if keep.sum() > 3 else (np.polyfit(x, y, 1), None)
    if cov is None:
        m = keep.sum()
        resid = y - (slope * x + intercept)
        se = float(np.sqrt(resid @ resid / (m - 2) / ((x - x.mean()) ** 2).sum())) if m > 2 else float("nan")
    else:
        se = float(np.sqrt(cov[0, 0]))
    return float(np.exp(intercept)), float(-slope), se


def scaling_law(levels: LevelResult, *, confidence: float | None = None) -> dict:
    """Fit ``τ_q = c N^(−q)`` to the sizes whose τ_q is inside the grid, with bootstrap and least-squares errors.

    Returns ``{"c", "q", "se_q" (least squares), "q_low", "q_high" (bootstrap percentile interval at
    ``confidence``, default the levels' own), "sizes" (used)}``.  Each bootstrap replicate refits
    the same sizes; replicates where a size's τ is not finite are dropped.
    """
    confidence = levels.confidence if confidence is None else confidence
    confidence = check_real(
        "confidence", confidence, minimum=0.0, maximum=1.0, min_inclusive=False, max_inclusive=False
    )
    use = levels.inside
    c, q, se = fit_power_law(levels.sizes[use], levels.tau[use])
    x = np.log(levels.sizes[use].astype(float))
    y = np.log(levels.boot_tau[:, use])
    good = np.all(np.isfinite(y), axis=1)
    xc = x - x.mean()
    qb = -((y[good] - y[good].mean(axis=1, keepdims=True)) @ xc) / (xc @ xc)
    alpha = 1 - confidence
    return {
        "c": c,
        "q": q,
        "se_q": se,
        "q_low": float(np.quantile(qb, alpha / 2)),
        "q_high": float(np.quantile(qb, 1 - alpha / 2)),
        "boot_q": qb,
        "sizes": levels.sizes[use].copy(),
    }


# --- probability lookup ---------------------------------------------------------------------------


def recurrence_probability(
    grid: DesignGrid,
    n: int,
    percent: float,
    threshold: float = RECURRENCE_THRESHOLD,
    *,
    confidence: float = 0.9,
    n_boot: int = 400,
    seed: int = 0,
) -> dict:
    """P(recurrence) for an array of ``n`` oscillators at tolerance ``percent``, from the grid.

    ``"fit"``: ``(p, low, high)`` from the logistic curves (:func:`fit_logistic`) of the two grid
    sizes around ``n``, with logit P interpolated linearly in ln N (exact at a grid size), and a
    ``confidence`` percentile interval from ``n_boot`` bootstrap refits.  ``"count"``: at a
    computed grid cell, ``(k, draws, low, high)`` by direct counting with a Clopper–Pearson
    interval at ``confidence``; otherwise None.  ``n`` must lie within the grid's sizes, ``percent``
    within the tolerances computed at the neighbouring grid sizes (no extrapolation), ``threshold``
    within :data:`THRESHOLD_RANGE`.
    """
    n = check_int("n", n, minimum=int(grid.sizes.min()), maximum=int(grid.sizes.max()))
    percent = check_real("percent", percent, minimum=float(grid.percents.min()), maximum=float(grid.percents.max()))
    threshold = check_real("threshold", threshold, minimum=THRESHOLD_RANGE[0], maximum=THRESHOLD_RANGE[1])
    confidence = check_real(
        "confidence", confidence, minimum=0.0, maximum=1.0, min_inclusive=False, max_inclusive=False
    )
    j = int(np.searchsorted(grid.sizes, n))
    lo_s, hi_s = (j, j) if grid.sizes[j] == n else (j - 1, j)
    sizes = [lo_s] if lo_s == hi_s else [lo_s, hi_s]
    x = np.log(grid.percents)
    k, draws = grid.counts(threshold)
    p_min = max(grid.percents[draws[s] > 0].min() for s in sizes)
    p_max = min(grid.percents[draws[s] > 0].max() for s in sizes)
    if not p_min <= percent <= p_max:
        raise ValueError(
            f"percent must lie in [{p_min:g}, {p_max:g}] for n = {n} (the tolerances computed at the "
            f"neighbouring grid sizes; the curves are not extrapolated), got {percent:g}"
        )
    kb = bootstrap_counts(grid, threshold, n_boot=n_boot, seed=seed)
    logits, boot_logits = [], []
    for s in sizes:
        a, b = fit_logistic(x, k[s], draws[s])
        ba, bb = fit_logistic(x, kb[:, s], draws[s][None])
        logits.append(a + b * np.log(percent))
        boot_logits.append(ba + bb * np.log(percent))
    if len(sizes) == 1:
        eta, beta = logits[0], boot_logits[0]
    else:
        w = (np.log(n) - np.log(grid.sizes[lo_s])) / (np.log(grid.sizes[hi_s]) - np.log(grid.sizes[lo_s]))
        eta = (1 - w) * logits[0] + w * logits[1]
        beta = (1 - w) * boot_logits[0] + w * boot_logits[1]
    p = float(0.5 * (1.0 + np.tanh(0.5 * eta)))
    pb = 0.5 * (1.0 + np.tanh(0.5 * beta))
    alpha = 1 - confidence
    out = {"fit": (p, float(np.nanquantile(pb, alpha / 2)), float(np.nanquantile(pb, 1 - alpha / 2))), "count": None}
    cell = grid.index(n, percent)
    if cell is not None:
        kk, dd = int(k[cell]), int(draws[cell])
        lo, hi = binomial_interval(kk, dd, confidence)
        out["count"] = (kk, dd, lo, hi)
    return out


def probability_table(grid: DesignGrid, threshold: float = RECURRENCE_THRESHOLD, *, confidence: float = 0.9) -> str:
    """Markdown table of P(recurrence) at every computed grid cell: ``k/draws`` as a percentage with a
    Clopper–Pearson interval at ``confidence``; "—" for cells not computed."""
    threshold = check_real("threshold", threshold, minimum=THRESHOLD_RANGE[0], maximum=THRESHOLD_RANGE[1])
    k, n = grid.counts(threshold)
    head = "| N | " + " | ".join(f"±{p:g} %" for p in grid.percents) + " |"
    lines = [head, "|---" * (grid.percents.size + 1) + "|"]
    for s, size in enumerate(grid.sizes):
        cells = []
        for j in range(grid.percents.size):
            if n[s, j] == 0:
                cells.append("—")
                continue
            lo, hi = binomial_interval(int(k[s, j]), int(n[s, j]), confidence)
            cells.append(f"{k[s, j] / n[s, j]:.0%} [{lo:.0%}, {hi:.0%}]")
        lines.append(f"| {size} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def probability_widget(grids: dict, *, confidence: float = 0.9):
    """ipywidgets panel (live kernel): N, tolerance, R threshold and coupling in; P(recurrence) with an interval out.

    ``grids`` maps a coupling to its :class:`DesignGrid`.  Uses :func:`recurrence_probability`.
    """
    import ipywidgets as w
    from IPython.display import Markdown, display

    if not grids or not all(isinstance(g, DesignGrid) for g in grids.values()):
        raise ValueError("grids must map a coupling to a DesignGrid")
    first = next(iter(grids.values()))
    n_box = w.BoundedIntText(value=48, min=int(first.sizes.min()), max=int(first.sizes.max()), description="N")
    tol = w.BoundedFloatText(
        value=0.7,
        min=float(first.percents.min()),
        max=float(first.percents.max()),
        step=0.05,
        description="tolerance %",
    )
    thr = w.FloatSlider(value=0.8, min=THRESHOLD_RANGE[0], max=THRESHOLD_RANGE[1], step=0.05, description="R ≥")
    cpl = w.Dropdown(options=list(grids), description="coupling")
    out = w.Output()

    def update(_=None):
        with out:
            out.clear_output()
            try:
                res = recurrence_probability(grids[cpl.value], n_box.value, tol.value, thr.value, confidence=confidence)
            except ValueError as exc:
                display(Markdown(f"**{exc}**"))
                return
            p, lo, hi = res["fit"]
            text = (
                f"P(R ≥ {thr.value:.2f}) at N = {n_box.value}, ±{tol.value:g} %, {cpl.value}: "
                f"**{p:.0%}** [{lo:.0%}, {hi:.0%}] ({confidence:.0%} bootstrap interval of the fitted curve)"
            )
            if res["count"] is not None:
                k, d, clo, chi = res["count"]
                text += f"; direct count at this grid cell: {k}/{d} = {k / d:.0%} [{clo:.0%}, {chi:.0%}]"
            display(Markdown(text))

    for c in (n_box, tol, thr, cpl):
        c.observe(update, names="value")
    update()
    return w.VBox([w.HBox([n_box, tol]), w.HBox([thr, cpl]), out])


# --- other initial conditions ---------------------------------------------------------------------


def ideal_check(n: int, alpha: float = 0.25, *, mode: int = 1, amplitude: float = 1.0) -> dict:
    """Does the ideal chain (Eq. 1) started in ``mode`` have a clean recurrence?

    Returns ``{"t_recurrence", "periods" (T_R / T_1), "ideal_return", "depth", "clean"}``.
    "Clean" means: :func:`fpulib.recurrence.recurrence_time` finds a first return, the ideal
    chain itself would be classed "recurrence" (return ≥ RECURRENCE_THRESHOLD) and its mode gave
    away energy (depth ≤ EXCHANGE_THRESHOLD).  If no return is found, ``t_recurrence`` is NaN and
    ``clean`` False.
    """
    from .models import eq1_homogeneous, mode_initial_state
    from .modes import fundamental_period, mode_share
    from .recurrence import homogeneous_return, recurrence_metrics, recurrence_time
    from .simulate import simulate

    n = check_int("n", n, minimum=2)
    mode = check_int("mode", mode, minimum=1, maximum=n)
    t1 = fundamental_period(n)
    try:
        tr = recurrence_time(n, alpha, mode=mode, amplitude=amplitude)
    except ValueError as exc:
        if "no recurrence" not in str(exc):
            raise
        return {
            "t_recurrence": float("nan"),
            "periods": float("nan"),
            "ideal_return": float("nan"),
            "depth": float("nan"),
            "clean": False,
        }
    ret = homogeneous_return(n, alpha, mode=mode, amplitude=amplitude)
    x0, v0 = mode_initial_state(n, mode, amplitude)
    run = simulate(eq1_homogeneous(n, alpha, x0=x0, v0=v0), 1.5 * tr, t1 / 8)
    m = recurrence_metrics(run.t, mode_share(run.mode_energies(), mode), tr, t1)
    clean = bool(ret >= RECURRENCE_THRESHOLD and m.depth <= EXCHANGE_THRESHOLD)
    return {"t_recurrence": tr, "periods": tr / t1, "ideal_return": ret, "depth": m.depth, "clean": clean}


# --- the sensitivity scan (N = 32) ----------------------------------------------------------------

#: Size, tolerances, α values, amplitudes and modes of the sensitivity scan.
SCAN_N = 32
SCAN_PERCENTS = (1.0, 5.0)
SCAN_ALPHAS = (0.125, 0.25, 0.5)
SCAN_AMPLITUDES = (0.5, 1.0, 2.0)
SCAN_MODES = (1, 2, 3)


def sensitivity_settings() -> list[tuple[str, str, Setting]]:
    """The settings of the N = 32 sensitivity scan as ``(family, label, setting)``.

    Families: ``"alpha"`` (α at amplitude 1), ``"amplitude"`` (amplitude at α = 0.25) and
    ``"mode"`` (all energy in mode 1, 2 or 3 at α = 0.25, amplitude 1), each at the tolerances
    :data:`SCAN_PERCENTS`, Eq. 2 with tolerance in both terms.  The α = 0.25, amplitude 1, mode 1
    setting appears in every family (it is the book's ensemble).
    """
    out = []
    for p in SCAN_PERCENTS:
        for a in SCAN_ALPHAS:
            out.append(("alpha", f"α = {a:g}, ±{p:g} %", Setting(n=SCAN_N, alpha=a, percent=p)))
        for amp in SCAN_AMPLITUDES:
            out.append(("amplitude", f"A = {amp:g}, ±{p:g} %", Setting(n=SCAN_N, amplitude=amp, percent=p)))
        for m in SCAN_MODES:
            out.append(("mode", f"mode {m}, ±{p:g} %", Setting(n=SCAN_N, mode=m, percent=p)))
    return out


# --- figures --------------------------------------------------------------------------------------


def _edges(values):
    """Cell edges on a log axis: geometric midpoints, the outer edges mirrored."""
    v = np.log(np.asarray(values, dtype=float))
    mid = 0.5 * (v[1:] + v[:-1])
    return np.exp(np.concatenate([[2 * v[0] - mid[0]], mid, [2 * v[-1] - mid[-1]]]))


def plot_heatmap(ax, grid: DesignGrid, values, *, title: str, label: str, fmt: str = "{:.2f}", vmin=0.0, vmax=1.0):
    """A tolerance × N heat map of ``values`` (``(S, P)``, NaN: not computed, hatched), log axes, cells annotated."""
    import matplotlib.pyplot as plt

    values = np.asarray(values, dtype=float)
    xe, ye = _edges(grid.percents), _edges(grid.sizes)
    ax.set_facecolor("0.92")
    mesh = ax.pcolormesh(xe, ye, np.ma.masked_invalid(values), cmap="cividis", vmin=vmin, vmax=vmax, shading="flat")
    for s, n in enumerate(grid.sizes):
        for j, p in enumerate(grid.percents):
            v = values[s, j]
            if np.isfinite(v):
                colour = "black" if (v - vmin) / (vmax - vmin) > 0.55 else "white"
                ax.text(p, n, fmt.format(v), ha="center", va="center", fontsize=7, color=colour)
            else:
                ax.add_patch(
                    plt.Rectangle(
                        (xe[j], ye[s]),
                        xe[j + 1] - xe[j],
                        ye[s + 1] - ye[s],
                        fill=False,
                        hatch="///",
                        edgecolor="0.6",
                        lw=0,
                    )
                )
    ax.set_xscale("log")
    ax.set_yscale("log", base=2)
    # 7.5 pt (the cell annotations: 7 pt): "0.25" then fits under a cell spanning a factor 2 in τ at half a page
    ax.set_xticks(grid.percents, [f"{p:g}" for p in grid.percents], fontsize=7.5)
    ax.set_yticks(grid.sizes, [str(n) for n in grid.sizes])
    ax.minorticks_off()
    ax.grid(False)
    ax.set_xlabel("tolerance ± %")
    ax.set_ylabel("array size $N$")
    ax.set_title(title)
    plt.colorbar(mesh, ax=ax, label=label, fraction=0.05, pad=0.02)
    return mesh


def plot_fraction_curves(ax, grid: DesignGrid, levels: LevelResult, *, title: str):
    """Recurrence fraction per cell (95 % Clopper–Pearson bars) and each size's fitted logistic curve."""
    from .plot import size_colours  # matplotlib only when plotting

    k, n = grid.counts(levels.threshold)
    tau = np.geomspace(grid.percents[0] / 1.5, grid.percents[-1] * 1.2, 200)
    for s, (size, colour) in enumerate(zip(grid.sizes, size_colours(grid.sizes), strict=True)):
        have = n[s] > 0
        f = k[s, have] / n[s, have]
        ci = np.array([binomial_interval(int(a), int(b)) for a, b in zip(k[s, have], n[s, have], strict=True)])
        x = grid.percents[have] * (1 + 0.04 * (s - 2))
        ax.errorbar(
            x,
            f,
            yerr=[f - ci[:, 0], ci[:, 1] - f],
            fmt="o",
            ms=3.5,
            color=colour,
            capsize=2,
            lw=0.8,
            label=f"N = {size}",
        )
        ax.plot(tau, logistic(np.log(tau), levels.a[s], levels.b[s]), color=colour, lw=1)
    ax.axhline(levels.level, color="0.4", ls=":", lw=1)
    ax.set_xscale("log")
    ax.set_xticks(grid.percents, [f"{p:g}" for p in grid.percents])
    ax.minorticks_off()
    ax.set_ylim(-0.03, 1.03)
    ax.set_xlabel("tolerance ± %")
    ax.set_ylabel(f"fraction with $R \\geq {levels.threshold:g}$")
    ax.set_title(title)


def recurrence_summary(ens: EnsembleResult, threshold: float = RECURRENCE_THRESHOLD, confidence: float = 0.95):
    """``(fraction, low, high, median R)`` of one ensemble: the fraction keeping recurrence at ``threshold``
    (:func:`success`) with a Clopper–Pearson interval, and :func:`fpulib.analysis.median_R`."""
    ok = success(ens.R, ens.depth, ens.labels == "diverged", threshold)
    lo, hi = binomial_interval(int(ok.sum()), ens.draws, confidence)
    return float(ok.mean()), lo, hi, median_R(np.where(ens.labels == "diverged", np.nan, ens.R))


def fit_coverage(grid: DesignGrid, levels: LevelResult, confidence: float = 0.95) -> tuple[int, int]:
    """How many computed cells have the fitted curve inside their Clopper–Pearson interval: ``(inside, cells)``."""
    k, n = grid.counts(levels.threshold)
    inside = cells = 0
    for s, j in zip(*np.nonzero(n), strict=True):
        lo, hi = binomial_interval(int(k[s, j]), int(n[s, j]), confidence)
        p = float(logistic(np.log(grid.percents[j]), levels.a[s], levels.b[s]).item())
        inside += lo <= p <= hi
        cells += 1
    return inside, cells


def plot_r_bands(ax, grid: DesignGrid, quantiles, *, title: str):
    """Median R (points) and its 10–90 % band against tolerance, one colour per size; ``quantiles`` from
    :meth:`DesignGrid.r_quantiles` with ``(0.1, 0.5, 0.9)``."""
    from .plot import size_colours  # matplotlib only when plotting

    q10, q50, q90 = quantiles
    for s, (n, colour) in enumerate(zip(grid.sizes, size_colours(grid.sizes), strict=True)):
        have = grid.draws[s] > 0
        p = grid.percents[have]
        ax.fill_between(p, q10[s, have], q90[s, have], color=colour, alpha=0.18, lw=0)
        ax.plot(p, q50[s, have], "o-", ms=3, color=colour, label=f"N = {n}")
    ax.axhline(RECURRENCE_THRESHOLD, color="0.4", ls=":", lw=1)
    ax.set_xscale("log")
    ax.set_xticks(grid.percents, [f"{p:g}" for p in grid.percents])
    ax.minorticks_off()
    ax.set_xlabel("tolerance ± %")
    ax.set_title(title)


def plot_levels(ax, levels: dict, laws: dict, *, names: dict, colours: dict):
    """τ_q(N) with bootstrap intervals (points), model-free crossings (crosses) and fitted laws (dashed), log–log."""
    first = next(iter(levels.values()))
    n_line = np.geomspace(first.sizes.min() * 0.9, first.sizes.max() * 1.1, 50)
    for i, (c, lv) in enumerate(levels.items()):
        law, colour = laws[c], colours[c]
        x = lv.sizes * (1 + 0.04 * (2 * i - 1))
        ax.errorbar(
            x,
            lv.tau,
            yerr=[lv.tau - lv.low, lv.high - lv.tau],
            fmt="o",
            color=colour,
            capsize=3,
            ms=5,
            label=f"{names[c]}: logistic fit, {lv.confidence:.0%} bootstrap interval",
        )
        ax.plot(x, lv.crossing, "x", color=colour, ms=6, label=f"{names[c]}: model-free crossing")
        ax.plot(
            n_line,
            law["c"] * n_line ** -law["q"],
            color=colour,
            lw=1,
            ls="--",
            label=f"{law['c']:.0f} $N^{{-{law['q']:.2f}}}$ (N = {law['sizes'].min()}–{law['sizes'].max()})",
        )
    ax.set_xscale("log", base=2)
    ax.set_yscale("log")
    ax.set_xticks(first.sizes, [str(n) for n in first.sizes])
    ax.minorticks_off()
    ax.set_xlabel("array size $N$")
    ax.set_ylabel(f"$\\tau_{{{first.level * 100:.0f}}}$ (± %)")
    ax.set_title(f"Largest tolerance with recurrence in {first.level:.0%} of the draws")
    ax.legend(frameon=False, fontsize=7, loc="lower left")


def plot_scan(axes, summary: dict, scan=None):
    """The sensitivity scan: recurrence fraction against αA for the α and amplitude families (left) and
    against the initial mode (right), open markers at the larger tolerance.  ``summary`` maps
    ``(family, label)`` to :func:`recurrence_summary` output; ``scan`` is :func:`sensitivity_settings`."""
    scan = sensitivity_settings() if scan is None else scan
    hi_p = max(SCAN_PERCENTS)
    markers = dict(zip(SCAN_PERCENTS, ("o", "s"), strict=True))
    for p in SCAN_PERCENTS:
        hollow = p == hi_p
        for family, colour, shift in (("alpha", "#0072B2", 0.97), ("amplitude", "#E69F00", 1.03)):
            rows = [(s, summary[family, lab]) for fam, lab, s in scan if fam == family and s.percent == p]
            x = np.array([s.alpha * s.amplitude for s, _ in rows]) * shift
            f, lo, hi, _ = np.array([v for _, v in rows]).T
            axes[0].errorbar(
                x,
                f,
                yerr=[f - lo, hi - f],
                fmt=markers[p] + "-",
                color=colour,
                ms=4,
                capsize=2,
                lw=1,
                mfc="white" if hollow else colour,
                label=f"{family} varied, ±{p:g} %",
            )
        rows = [
            (s, summary["mode", lab])
            for fam, lab, s in scan
            if fam == "mode" and s.percent == p and ("mode", lab) in summary
        ]
        m = np.array([s.mode for s, _ in rows])
        f, lo, hi, _ = np.array([v for _, v in rows]).T
        axes[1].errorbar(
            m + (0.08 if p == hi_p else -0.08),
            f,
            yerr=[f - lo, hi - f],
            fmt=markers[p],
            color="#009E73",
            mfc="white" if hollow else "#009E73",
            ms=5,
            capsize=2,
            label=f"±{p:g} %",
        )
    axes[0].set_xscale("log", base=2)
    axes[0].set_xticks(SCAN_ALPHAS, [f"{a:g}" for a in SCAN_ALPHAS])
    axes[0].minorticks_off()
    axes[0].set_xlabel("nonlinearity $\\alpha A$ (α × amplitude)")
    axes[0].set_ylabel(f"fraction with $R \\geq {RECURRENCE_THRESHOLD:g}$")
    axes[0].set_title(f"N = {SCAN_N}, mode 1: α and amplitude")
    axes[0].legend(frameon=False, fontsize=7.5)
    axes[1].set_xticks(SCAN_MODES)
    axes[1].set_xlabel("initially excited mode $k$")
    axes[1].set_title(f"N = {SCAN_N}, α = 0.25, A = 1: initial mode")
    axes[1].legend(frameon=False)
    axes[0].set_ylim(-0.03, 1.03)
