r"""Design chart: how good must the components be for FPUT recurrence to survive?

This module turns ensembles on a grid of tolerance τ (percent) × array size N into the numbers an
engineer needs: the recurrence quality R over the draws, the probability of recurrence
P(N, τ), the largest tolerance τ_q(N) that keeps recurrence in a fraction ``q`` of the draws,
and a scaling law τ_q = c N^(−q_exp).

.. rubric:: Modelling choices (all of them, so that a reader can disagree with any one)

The grid
    :func:`grid_plan`: sizes 8 … 128, tolerances :data:`PERCENTS` = 0.1 … 10 % in both terms of Eq. 2
    (``"symmetric"``) or Eq. 5 (``"asymmetric"``), α = 0.25, the paper's initial state, master seed 0 in
    every cell (common random numbers).  N = 128 has 50 draws at 0.1, 0.25 and 0.5 %, committed as
    ``data/design_128.nc``; draws, spans and why: :func:`grid_plan`.
Past N = 128 (:func:`chart_grid`)
    Computed once with the sweep CLI (``make design-data``) and committed as ``data/design_<N>.nc``:
    N = 256 at 0.01, 0.025, 0.05 and 0.1 %, both couplings, 16 draws; N = 512 at 0.01 and 0.05 %, Eq. 2
    only, 6 draws (there the ideal chain itself returns f(T_R) = 0.70 < 0.8, so τ_q at r = 0.8 is not
    defined).  Costs and rechecks: :func:`chart_grid`.
Success
    A draw "keeps recurrence" at threshold ``r`` if it did not diverge, its mode exchanged energy
    (depth ≤ :data:`fpulib.ensembles.recurrence.EXCHANGE_THRESHOLD`) and R ≥ ``r`` (:func:`success`).  For
    ``r = 0.8`` this is exactly the book's class "recurrence".
Recurrence-fraction curve
    Per size, P(τ) is a logistic curve in ln τ, ``P = 1 / (1 + exp(-(a + b ln τ)))``, fitted to the
    binomial counts by Firth-penalised maximum likelihood (:func:`fpulib.ensembles.stats.fit_logistic`), which stays
    finite when the counts separate perfectly.  The curve tends to 1 as τ → 0: it assumes the ideal chain
    succeeds.  Its own return f(T_R) (:func:`fpulib.ensembles.recurrence.homogeneous_return`) falls with N (0.919 at
    N = 128, 0.838 at N = 256); where f(T_R) < r, τ_q is *not defined* (:attr:`~fpulib.studies.design.LevelResult.defined`, NaN,
    never fitted), and where it is only a little above r the fit is strained.
Second statistic: R relative to the ideal chain
    ``relative=True`` applies the threshold to R / f(T_R) of the ideal chain of the same size
    (:meth:`DesignGrid.success`).  Defined at every size, it separates the loss due to the tolerances
    from the ideal chain's own decline.
τ_q(N)
    Where the fitted curve equals ``q`` (:func:`fpulib.ensembles.stats.level_tolerance`); the model-free check
    :func:`fpulib.ensembles.stats.crossing_tolerance` interpolates the isotonic fraction linearly in ln τ.
Uncertainty
    Bootstrap over draws (:func:`bootstrap_counts`): the cells of one size with the same number of draws
    are resampled with one set of draw indices (keeping the correlation between tolerances); sizes are
    independent.  Percentile intervals of the refitted quantity.
Scaling law
    ``ln τ_q = ln c − q_exp ln N`` by least squares over the sizes whose τ_q lies inside the grid
    (:func:`fpulib.ensembles.stats.fit_power_law`), on N ≤ 128 and on all sizes, with bootstrap and least-squares
    uncertainties.  Where it bends: :func:`law_departure` and :func:`local_exponents`.
Interpolation in N
    logit P is linear in ln N between two grid sizes' fitted curves (:func:`recurrence_probability`);
    nothing is extrapolated outside the grid's sizes, nor at a size whose ideal chain fails the threshold.
"""

from __future__ import annotations

import itertools
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._validate import check_choice, check_int, check_real, check_seed
from ..engine.models import COUPLINGS
from ..ensembles.analysis import R_quantiles, median_R
from ..ensembles.cache import cached_ensemble
from ..ensembles.ensemble import EnsembleResult, Setting
from ..ensembles.paper import BOOK_DRAWS, BOOK_SEED, SIZES, paper_ensemble
from ..ensembles.recurrence import EXCHANGE_THRESHOLD, RECURRENCE_THRESHOLD, classify, homogeneous_return
from ..ensembles.stats import (
    binomial_interval,
    crossing_tolerance,
    fit_logistic,
    fit_power_law,
    level_tolerance,
    logistic,
)
from ..scale.datasets import DATA_DIR

__all__ = [
    "COUPLINGS",
    "DATA_DIR",
    "DRAWS_128",
    "GRID_DATA_SIZES",
    "LARGE_SIZES",
    "PERCENTS",
    "SIZES",
    "DesignGrid",
    "LevelResult",
    "bootstrap_counts",
    "build_grid",
    "chart_grid",
    "committed_cells",
    "committed_sizes",
    "design_grid",
    "fit_coverage",
    "grid_plan",
    "ideal_check",
    "law_departure",
    "load_committed",
    "local_exponents",
    "recheck_committed",
    "recurrence_probability",
    "recurrence_summary",
    "scaling_law",
    "sensitivity_settings",
    "success",
    "tolerance_levels",
]

# The grid's sizes are the paper's (fpulib.ensembles.paper.SIZES) and its couplings both of fpulib.engine.models.COUPLINGS
# (Eq. 2 and Eq. 5, tolerance in both terms); both are imported above, not defined again.
#: Tolerances (percent) of the grid.
PERCENTS = (0.1, 0.25, 0.5, 1.0, 2.0, 5.0, 10.0)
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
    """The cells of the design grid for one coupling: ``[(setting, draws), ...]``.

    Sizes :data:`fpulib.ensembles.paper.SIZES` = 8 … 128 × :data:`PERCENTS`, tolerance in both terms, master seed 0:
    draw ``d`` has the same standard-normal deviates in every cell of a size (``SeedSequence(0).spawn(D)[d]``
    does not depend on ``D``).  Cells with N ≤ 64 have 100 draws (:func:`fpulib.ensembles.paper.paper_ensemble`,
    shared with the other chapters).  N = 128 costs several times more per draw: its cells have
    :data:`DRAWS_128` = 50 draws run to :data:`!SPAN_128` = 1.3 T_R (R, depth and class use only
    t ≤ 1.25 T_R, and 0.05 T_R ≈ 60 T_1 is far more margin than the T_1 smoothing window), and only
    :data:`!PERCENTS_128` are run there (5 % comes from the other chapters, and no draw recurs at it);
    1, 2 and 10 % stay empty.  Those six cells are committed (``data/design_128.yaml`` and ``.nc``, made by
    ``make design-data``; :data:`GRID_DATA_SIZES`) and read by :func:`design_grid`.  N = 8 and 16 still
    recur in most draws at 10 %, so for them the grid goes on to :data:`!WIDE_PERCENTS` = 20 %, which
    brackets their τ_q.
    """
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
    """Whether each draw keeps recurrence: :func:`fpulib.ensembles.recurrence.classify` calls it "recurrence".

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
    ideal: np.ndarray | None = None  # (S,) the ideal chain's own return f(T_R) per size; None: not known

    @property
    def ideal_return(self) -> np.ndarray:
        """``(S,)`` the ideal chain's return f(T_R) per size (NaN where not known)."""
        return np.full(self.sizes.size, np.nan) if self.ideal is None else np.asarray(self.ideal, dtype=float)

    def success(self, threshold: float = RECURRENCE_THRESHOLD, *, relative: bool = False) -> np.ndarray:
        """``(S, P, D)`` bool: the draw keeps recurrence at ``threshold`` (:func:`success`); False where missing.

        ``relative``: the threshold applies to R / f(T_R) of the ideal chain of the same size
        (:attr:`ideal_return`, which must be known), the second statistic of the module docstring.
        """
        R = self.R
        if relative:
            ideal = self.ideal_return
            if not np.all(np.isfinite(ideal)):
                raise ValueError("relative=True needs the ideal chain's return of every size (DesignGrid.ideal)")
            R = self.R / ideal[:, None, None]
        ok = success(R, self.depth, self.diverged, threshold)
        return ok & self.present

    @property
    def present(self) -> np.ndarray:
        return np.arange(self.R.shape[2])[None, None, :] < self.draws[:, :, None]

    def counts(
        self, threshold: float = RECURRENCE_THRESHOLD, *, relative: bool = False
    ) -> tuple[np.ndarray, np.ndarray]:
        """``(k, n)``, both ``(S, P)``: successes and draws per cell (``relative``: see :meth:`success`)."""
        return self.success(threshold, relative=relative).sum(axis=2), self.draws.copy()

    def r_quantiles(self, quantiles=(0.1, 0.5, 0.9)) -> np.ndarray:
        """``(len(quantiles), S, P)`` quantiles of R per cell (:func:`fpulib.ensembles.analysis.R_quantiles`: a diverged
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


def _assemble(coupling: str, cells: dict, ideal: dict | None = None) -> DesignGrid:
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
    ret = None if ideal is None else np.array([ideal.get(int(n), np.nan) for n in sizes], dtype=float)
    return DesignGrid(coupling, sizes, percents, R, depth, diverged, draws, ret)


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

    100-draw cells come from :func:`fpulib.ensembles.paper.paper_ensemble` (shared with the other chapters),
    the 50-draw N = 128 cells from the committed ``data/design_128.nc`` (checked against this plan;
    :func:`grid_plan`), or, without it or at another ``alpha``, from
    :func:`fpulib.ensembles.cache.cached_ensemble` with seed 0 and ``t_end = SPAN_128 T_R`` (the same bits).  Only R,
    depth and the diverged flag of each draw are kept (the energy series of 60 ensembles would
    not fit in memory comfortably).
    """

    plan = grid_plan(coupling, alpha=alpha)
    stored = _grid_data(coupling, plan) if alpha == DATA_ALPHA else {}
    cells, ideal = {}, {}
    for setting, draws in plan:
        key = (setting.n, setting.percent)
        if key in stored:
            cells[key] = stored[key]
        else:
            if draws == BOOK_DRAWS:
                ens = paper_ensemble(setting)
            else:
                t_end = SPAN_128 * setting.recurrence_time()
                ens = cached_ensemble(setting, draws, BOOK_SEED, t_end=t_end, progress=False)
            cells[key] = _cell(ens)
            del ens
        ideal[setting.n] = homogeneous_return(setting.n, alpha)
    return _assemble(coupling, cells, ideal)


def _grid_data(coupling: str, plan, data_dir=None) -> dict:
    """The committed cells of :data:`GRID_DATA_SIZES` in ``plan`` (one coupling); ``{}`` if not committed.

    The file must hold exactly the grid's cells of its size (both couplings, :func:`grid_plan`), with
    :data:`DRAWS_128` draws, run to :data:`!SPAN_128` with the book's seed: else ``ValueError`` (remake it
    with ``make design-data``).
    """
    from ..scale.exports import EXPORT_KEY_ATTR, export_settings

    cells = {}
    for n in GRID_DATA_SIZES:
        if not committed_paths(n, data_dir)[1].is_file():
            continue
        ds = load_committed(n, data_dir)
        args = json.loads(ds.attrs[EXPORT_KEY_ATTR])["args"]
        have = {(st.percent, st.coupling) for _, st in export_settings(ds)}
        want = {(st.percent, st.coupling) for c in COUPLINGS for st, d in grid_plan(c) if st.n == n and d != BOOK_DRAWS}
        if have != want or (args["draws"], args["span"], args["seed"]) != (DRAWS_128, SPAN_128, BOOK_SEED):
            raise ValueError(
                f"the committed N = {n} cells are not the design grid's (fpulib.studies.design.grid_plan: ±"
                f"{', '.join(map(str, PERCENTS_128))} %, both couplings, {DRAWS_128} draws to {SPAN_128} T_R, "
                f"seed {BOOK_SEED}); remake them with make design-data"
            )
        cells.update(_dataset_cells(ds, coupling)[0])
    return {(st.n, st.percent): cells[st.n, st.percent] for st, _ in plan if (st.n, st.percent) in cells}


# --- the committed cells past N = 128 (sweeps, fpulib.scale.sweep) ---------------------------------------

#: Folder of the committed sweep configs and their exported per-draw scalars (``make design-data``).
#: The sizes past N = 128 — each one sweep config ``data/design_<N>.yaml`` and its export ``data/design_<N>.nc``.
LARGE_SIZES = (256, 512)
#: Sizes of the grid (N <= 128) whose cells of fewer than the book's draws are committed the same way
#: (``data/design_128.yaml``): the six 50-draw cells of N = 128.
GRID_DATA_SIZES = (128,)
#: The coupling constant of every committed cell (the grid's α; :func:`design_grid` at another α computes).
DATA_ALPHA = 0.25
#: Draws recomputed at build time (:func:`recheck_committed`), per size, and the sizes they are picked
#: from.  N = 256 is rechecked by the test suite instead (:func:`chart_grid`); one N = 512 draw costs
#: ~100 s plus T_R(512) on one core.
RECHECK_DRAWS = 1
RECHECK_SIZES = (128,)


def committed_paths(n: int, data_dir=None) -> tuple[Path, Path]:
    """``(config, export)`` paths of size ``n`` in ``data_dir`` (default :data:`DATA_DIR`)."""
    n = check_int("n", n, minimum=2)
    if n not in GRID_DATA_SIZES + LARGE_SIZES:
        raise ValueError(
            f"n must be one of {', '.join(map(str, GRID_DATA_SIZES + LARGE_SIZES))} (the committed sizes), got {n}"
        )
    folder = DATA_DIR if data_dir is None else Path(data_dir)
    return folder / f"design_{n}.yaml", folder / f"design_{n}.nc"


def committed_sizes(data_dir=None) -> tuple[int, ...]:
    """The sizes of :data:`LARGE_SIZES` whose exported dataset is committed (present in ``data_dir``)."""
    return tuple(n for n in LARGE_SIZES if committed_paths(n, data_dir)[1].is_file())


def load_committed(n: int, data_dir=None):
    """The exported dataset of size ``n`` (:func:`fpulib.scale.exports.open_export`), checked against its config.

    Raises ``ValueError`` if it is missing, incomplete, or was not made from the committed config
    (the sweep's checked arguments must equal the config's: grid, draws, seed, span, method, ...).
    """
    from ..scale.config import load_config, sweep_arguments
    from ..scale.exports import EXPORT_KEY_ATTR, open_export
    from ..scale.sweep import check_arguments

    config, path = committed_paths(n, data_dir)
    if not path.is_file():
        raise ValueError(f"the dataset of N = {n} is not committed: {path} is missing (make design-data)")
    ds = open_export(path)
    if not int(ds.attrs["complete"]):
        raise ValueError(f"{path} was exported from an incomplete sweep; finish it and export again (make design-data)")
    a = sweep_arguments(load_config(config))
    opts = {k: v for k, v in a.items() if k not in ("grid", "draws", "seed")}
    wanted = check_arguments(a["grid"], a["draws"], a.get("seed", 0), **opts)
    made = json.loads(ds.attrs[EXPORT_KEY_ATTR])["args"]
    if made != wanted:
        diff = [k for k in wanted if made.get(k) != wanted[k]]
        raise ValueError(f"{path} was not made from {config}: {', '.join(diff)} differ")
    return ds


def committed_cells(coupling: str, data_dir=None) -> tuple[dict, dict]:
    """``({(n, percent): (R, depth, diverged)}, {n: ideal return})`` of the committed sizes past N = 128, one coupling.

    Every committed setting must be the chart's: tolerance in both terms, α = 0.25, mode 1, amplitude 1.
    """
    coupling = check_choice("coupling", coupling, COUPLINGS)
    cells, ideal = {}, {}
    for n in committed_sizes(data_dir):
        more, more_ideal = _dataset_cells(load_committed(n, data_dir), coupling)
        cells.update(more)
        ideal.update(more_ideal)
    return cells, ideal


def _dataset_cells(ds, coupling: str) -> tuple[dict, dict]:
    """:func:`committed_cells` of one loaded dataset ``ds`` (:func:`load_committed`), one coupling."""
    from ..scale.exports import export_settings

    cells, ideal = {}, {}
    dims = [d for d in ds["R"].dims if d != "draw"]
    for index, st in export_settings(ds):
        if (st.terms, st.alpha, st.mode, st.amplitude) != ("both", DATA_ALPHA, 1, 1.0):
            raise ValueError(
                f"committed setting {st} is not one of the design chart's (terms both, α {DATA_ALPHA:g}, mode 1)"
            )
        if st.coupling != coupling:
            continue
        cell = ds.isel(dict(zip(dims, index, strict=True)))
        cells[st.n, st.percent] = (
            cell["R"].values.astype(float),
            cell["depth"].values.astype(float),
            cell["class"].values == "diverged",
        )
        ideal[st.n] = float(cell["ideal_return"])
    return cells, ideal


def chart_grid(coupling: str, *, data_dir=None) -> DesignGrid:
    """The design grid of :func:`design_grid` (N ≤ 128, unchanged) joined with the committed sizes past 128.

    :data:`LARGE_SIZES` = 256 and 512 do not fit the book's build (one draw costs ~9 s at N = 256 and
    ~100 s at N = 512 on one core, growing like N^3.5, and T_R(512) alone 3 CPU-minutes), so they come from
    ``data/design_<N>.nc`` (per-draw scalars; :func:`load_committed` checks each against its config
    ``data/design_<N>.yaml``, the one place their grid is written), run to :data:`!SPAN_128` with seed 0.
    N = 256 reaches down to 0.01 % because the ideal chain returns only f(T_R) = 0.838 there and at
    0.025 % a quarter of the draws already fall below R = 0.8.  N = 512's few draws show where R sits
    against the ideal chain's return (the relative statistic), not a τ_90.  The book rechecks
    :data:`!RECHECK_DRAWS` committed N = 128 draw bit for bit (:func:`recheck_committed`); the test suite
    rechecks one N = 256 draw on every run (``tests/test_design_data.py``, with its T_R); an
    N = 512 draw is checked by neither.
    """
    base = design_grid(coupling)
    cells = {}
    for s, n in enumerate(base.sizes):
        for j, p in enumerate(base.percents):
            d = base.draws[s, j]
            if d:
                cells[int(n), float(p)] = (base.R[s, j, :d], base.depth[s, j, :d], base.diverged[s, j, :d])
    ideal = {int(n): float(v) for n, v in zip(base.sizes, base.ideal_return, strict=True)}
    more, more_ideal = committed_cells(coupling, data_dir)
    cells.update(more)
    ideal.update(more_ideal)
    return _assemble(coupling, cells, ideal)


def recheck_committed(*, data_dir=None, sample: int = RECHECK_DRAWS, seed: int = BOOK_SEED, comparison=None) -> list:
    """Recompute ``sample`` committed draws of each :data:`!RECHECK_SIZES` dataset (``default_rng(seed)``)
    through :func:`fpulib.ensembles.ensemble.simulate_draw`, compared as :func:`fpulib.scale.exports.recheck`
    compares them (bit for bit on the file's numerics fingerprint, else within the rounding bound; pass
    ``comparison``, a :class:`~fpulib.scale.datasets.Comparison`, to read which afterwards);
    :class:`fpulib.scale.datasets.RecheckError` names the first that differs.  Returns the ``(setting,
    draw)`` pairs checked (none if no such dataset is committed)."""
    from ..scale.exports import recheck

    checked = []
    for n in RECHECK_SIZES:
        if committed_paths(n, data_dir)[1].is_file():
            ds = load_committed(n, data_dir)
            checked += recheck(ds, sample=sample, seed=seed, sizes=(n,), comparison=comparison)
    return checked


# --- the recurrence-fraction curve -------------------------------------------------------------


# --- bootstrap, τ_q and the scaling law ----------------------------------------------------------


def bootstrap_counts(
    grid: DesignGrid,
    threshold: float = RECURRENCE_THRESHOLD,
    *,
    n_boot: int = 1000,
    seed: int = 0,
    relative: bool = False,
):
    """``(n_boot, S, P)`` successes per cell, resampling draws with replacement.

    Within a size, cells with the same number of draws share the resampled draw indices (common
    random numbers: draw ``d`` is the same deviates at every tolerance); sizes, and groups of
    cells with different draw counts, are resampled independently.  Generator:
    ``default_rng(seed)``.
    """
    n_boot = check_int("n_boot", n_boot, minimum=1, maximum=100_000)
    seed = check_seed(seed)
    ok = grid.success(threshold, relative=relative)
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
    defined: np.ndarray | None = None  # (S,) bool: the ideal chain itself passes the threshold (else τ_q is NaN)
    relative: bool = False  # the threshold applies to R / ideal return


def tolerance_levels(
    grid: DesignGrid,
    level: float = 0.9,
    threshold: float = RECURRENCE_THRESHOLD,
    *,
    n_boot: int = 1000,
    seed: int = 0,
    confidence: float = 0.9,
    relative: bool = False,
) -> LevelResult:
    """τ_q(N): the largest tolerance at which a fraction ``level`` of the draws keeps recurrence.

    Logistic fit per size (:func:`fpulib.ensembles.stats.fit_logistic`), τ from :func:`fpulib.ensembles.stats.level_tolerance`, a
    ``confidence`` percentile interval from :func:`bootstrap_counts` replicates, and the
    model-free :func:`fpulib.ensembles.stats.crossing_tolerance`.  ``inside`` is False where the fitted τ_q lies outside
    the grid's tolerance range (an extrapolation: reported, but not used by :func:`scaling_law`).

    The logistic curve tends to 1 as τ → 0, which assumes the ideal chain itself keeps recurrence.
    ``defined`` is False at a size whose ideal return f(T_R) (``grid.ideal``) is below the threshold:
    there τ_q, its interval and the crossing are NaN (not defined), never a fit of a curve that cannot
    hold.  ``relative``: the threshold applies to R / f(T_R) (:meth:`DesignGrid.success`), which is
    defined at every size.
    """
    level = check_real("level", level, minimum=0.0, maximum=1.0, min_inclusive=False, max_inclusive=False)
    threshold = check_real("threshold", threshold, minimum=THRESHOLD_RANGE[0], maximum=THRESHOLD_RANGE[1])
    confidence = check_real(
        "confidence", confidence, minimum=0.0, maximum=1.0, min_inclusive=False, max_inclusive=False
    )
    x = np.log(grid.percents)
    k, n = grid.counts(threshold, relative=relative)
    defined = np.ones(grid.sizes.size, dtype=bool) if relative else ~(grid.ideal_return < threshold)
    a, b = fit_logistic(x, k, n)
    tau = np.where(defined, level_tolerance(a, b, level), np.nan)
    kb = bootstrap_counts(grid, threshold, n_boot=n_boot, seed=seed, relative=relative)
    ba, bb = fit_logistic(x, kb, n[None])
    bt = np.where(defined[None], level_tolerance(ba, bb, level), np.nan)
    alpha = 1 - confidence
    low, high = np.full(grid.sizes.size, np.nan), np.full(grid.sizes.size, np.nan)
    some = np.any(np.isfinite(bt), axis=0)  # a size with no finite replicate (not defined) has no interval
    with np.errstate(invalid="ignore"):
        low[some] = np.nanquantile(bt[:, some], alpha / 2, axis=0)
        high[some] = np.nanquantile(bt[:, some], 1 - alpha / 2, axis=0)
    cross = np.array(
        [crossing_tolerance(grid.percents, k[s], n[s], level) if defined[s] else np.nan for s in range(grid.sizes.size)]
    )
    lo_grid = np.array([grid.percents[n[s] > 0].min() for s in range(grid.sizes.size)])
    hi_grid = np.array([grid.percents[n[s] > 0].max() for s in range(grid.sizes.size)])
    inside = np.isfinite(tau) & (tau >= lo_grid) & (tau <= hi_grid)
    return LevelResult(
        grid.coupling,
        level,
        threshold,
        confidence,
        grid.sizes.copy(),
        a,
        b,
        tau,
        low,
        high,
        cross,
        inside,
        ba,
        bb,
        bt,
        defined,
        bool(relative),
    )


def scaling_law(levels: LevelResult, *, confidence: float | None = None, max_n: int | None = None) -> dict:
    """Fit ``τ_q = c N^(−q)`` to the sizes whose τ_q is inside the grid, with bootstrap and least-squares errors.

    Returns ``{"c", "q", "se_q" (least squares), "q_low", "q_high" (bootstrap percentile interval at
    ``confidence``, default the levels' own), "boot_q", "boot_c", "sizes" (used)}``.  Each bootstrap
    replicate refits the same sizes; replicates where a size's τ is not finite are dropped.  ``max_n``
    keeps only sizes N ≤ ``max_n`` (e.g. 128: the law of the sizes the book computes itself).
    """
    confidence = levels.confidence if confidence is None else confidence
    confidence = check_real(
        "confidence", confidence, minimum=0.0, maximum=1.0, min_inclusive=False, max_inclusive=False
    )
    use = levels.inside.copy()
    if max_n is not None:
        use &= levels.sizes <= check_int("max_n", max_n, minimum=2)
    if use.sum() < 2:
        raise ValueError(
            f"the law needs τ_q inside the grid at two sizes at least; it is at {levels.sizes[use].tolist()}"
        )
    c, q, se = fit_power_law(levels.sizes[use], levels.tau[use])
    x = np.log(levels.sizes[use].astype(float))
    y = np.log(levels.boot_tau[:, use])
    good = np.all(np.isfinite(y), axis=1)
    xc = x - x.mean()
    qb = -((y[good] - y[good].mean(axis=1, keepdims=True)) @ xc) / (xc @ xc)
    cb = np.exp(y[good].mean(axis=1) + qb * x.mean())
    alpha = 1 - confidence
    return {
        "c": c,
        "q": q,
        "se_q": se,
        "q_low": float(np.quantile(qb, alpha / 2)),
        "q_high": float(np.quantile(qb, 1 - alpha / 2)),
        "boot_q": qb,
        "boot_c": cb,
        "good": good,
        "sizes": levels.sizes[use].copy(),
    }


def law_departure(levels: LevelResult, law: dict, n: int, *, confidence: float | None = None) -> tuple:
    """How far τ_q at size ``n`` lies from a law's prediction: ``(ratio, low, high)`` of τ_q(n) / (c n^-q).

    The interval is the bootstrap percentile interval of the same ratio, each replicate with its own
    refitted law (:func:`scaling_law`'s ``boot_c``, ``boot_q``) and its own τ_q(n); NaN where τ_q(n) is
    not defined.  A ratio of 1 inside the interval: the law holds at ``n``; below 1: τ_q falls faster.
    """
    confidence = levels.confidence if confidence is None else confidence
    s = np.flatnonzero(levels.sizes == check_int("n", n, minimum=2))
    if s.size == 0:
        raise ValueError(f"n must be one of the sizes {levels.sizes.tolist()}, got {n}")
    s = int(s[0])
    ratio = levels.tau[s] / (law["c"] * float(n) ** -law["q"])
    rb = levels.boot_tau[law["good"], s] / (law["boot_c"] * float(n) ** -law["boot_q"])
    alpha = 1 - confidence
    if not np.isfinite(ratio) or not np.any(np.isfinite(rb)):
        return float("nan"), float("nan"), float("nan")
    return float(ratio), float(np.nanquantile(rb, alpha / 2)), float(np.nanquantile(rb, 1 - alpha / 2))


def local_exponents(levels: LevelResult, *, confidence: float | None = None) -> list[tuple]:
    """The local slope between neighbouring sizes, ``q = −Δ ln τ_q / Δ ln N``, with a bootstrap interval.

    ``[(n_lo, n_hi, q, low, high), ...]`` for each pair of consecutive sizes whose τ_q are both inside the
    grid: where the law bends, these slopes change.
    """
    confidence = levels.confidence if confidence is None else confidence
    alpha = 1 - confidence
    use = np.flatnonzero(levels.inside)
    out = []
    for i, j in itertools.pairwise(use):
        dx = np.log(levels.sizes[j] / levels.sizes[i])
        q = -np.log(levels.tau[j] / levels.tau[i]) / dx
        with np.errstate(invalid="ignore", divide="ignore"):
            qb = -np.log(levels.boot_tau[:, j] / levels.boot_tau[:, i]) / dx
        qb = qb[np.isfinite(qb)]
        out.append(
            (
                int(levels.sizes[i]),
                int(levels.sizes[j]),
                float(q),
                *map(float, np.quantile(qb, [alpha / 2, 1 - alpha / 2])),
            )
        )
    return out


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

    ``"fit"``: ``(p, low, high)`` from the logistic curves (:func:`fpulib.ensembles.stats.fit_logistic`) of the two grid
    sizes around ``n``, with logit P interpolated linearly in ln N (exact at a grid size), and a
    ``confidence`` percentile interval from ``n_boot`` bootstrap refits.  ``"count"``: at a
    computed grid cell, ``(k, draws, low, high)`` by direct counting with a Clopper–Pearson
    interval at ``confidence``; otherwise None.  ``n`` must lie within the grid's sizes, ``percent``
    within the tolerances computed at the neighbouring grid sizes (no extrapolation), ``threshold``
    within :data:`!THRESHOLD_RANGE`.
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
    for s in sizes:
        if grid.ideal_return[s] < threshold:
            raise ValueError(
                f"threshold must be <= {grid.ideal_return[s]:.3f} for n = {n}: the ideal chain of N = {grid.sizes[s]} "
                f"itself returns only that much, so the fitted curve (P -> 1 as τ -> 0) does not hold, got {threshold:g}"
            )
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


# --- other initial conditions ---------------------------------------------------------------------


def ideal_check(n: int, alpha: float = 0.25, *, mode: int = 1, amplitude: float = 1.0) -> dict:
    """Does the ideal chain (Eq. 1) started in ``mode`` have a clean recurrence?

    Returns ``{"t_recurrence", "periods" (T_R / T_1), "ideal_return", "depth", "clean"}``.
    "Clean" means: :func:`fpulib.ensembles.recurrence.recurrence_time` finds a first return, the ideal
    chain itself would be classed "recurrence" (return ≥ RECURRENCE_THRESHOLD) and its mode gave
    away energy (depth ≤ EXCHANGE_THRESHOLD).  If no return is found, ``t_recurrence`` is NaN and
    ``clean`` False.
    """
    from ..engine.models import eq1_homogeneous, mode_initial_state
    from ..engine.modes import fundamental_period, mode_share
    from ..engine.simulate import simulate
    from ..ensembles.recurrence import homogeneous_return, recurrence_metrics, recurrence_time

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
    :data:`!SCAN_PERCENTS`, Eq. 2 with tolerance in both terms.  The α = 0.25, amplitude 1, mode 1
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


def recurrence_summary(ens: EnsembleResult, threshold: float = RECURRENCE_THRESHOLD, confidence: float = 0.95):
    """``(fraction, low, high, median R)`` of one ensemble: the fraction keeping recurrence at ``threshold``
    (:func:`success`) with a Clopper–Pearson interval, and :func:`fpulib.ensembles.analysis.median_R`."""
    ok = success(ens.R, ens.depth, ens.labels == "diverged", threshold)
    lo, hi = binomial_interval(int(ok.sum()), ens.draws, confidence)
    return float(ok.mean()), lo, hi, median_R(np.where(ens.labels == "diverged", np.nan, ens.R))


def fit_coverage(grid: DesignGrid, levels: LevelResult, confidence: float = 0.95) -> tuple[int, int]:
    """How many computed cells have the fitted curve inside their Clopper–Pearson interval: ``(inside, cells)``.

    Sizes where τ_q is not defined (``levels.defined``: no curve of this form holds there) are left out."""
    k, n = grid.counts(levels.threshold, relative=levels.relative)
    inside = cells = 0
    for s, j in zip(*np.nonzero(n), strict=True):
        if levels.defined is not None and not levels.defined[s]:
            continue
        lo, hi = binomial_interval(int(k[s, j]), int(n[s, j]), confidence)
        p = float(logistic(np.log(grid.percents[j]), levels.a[s], levels.b[s]).item())
        inside += lo <= p <= hi
        cells += 1
    return inside, cells
