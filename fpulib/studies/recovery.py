r"""Chapter 10's committed dataset: placements and own modes over bags, as one ``xarray.Dataset``.

One command regenerates it (from the repository root)::

    python -m fpulib recovery --out data/recovery.nc          # or: make recovery-data

:data:`CONFIG` is the one place that says what is computed: the placements at N = 32, 64 and 128
(the R search at N = 32 only), the own-mode comparison at N = 32 and 64; about an hour of two cores,
most of it N = 128 (``benchmarks/placement_results.md``).

.. rubric:: What is stored

Per-bag scalars only (no series), float64 and int8, written with xarray's ``scipy`` engine
(netCDF 3; no new dependency):

``R``, ``depth``, ``leak`` (float), ``class_code`` (int8), ``diverged`` (int8 0/1)
    dims ``(placement, variant, percent, n, bag)``: :func:`fpulib.studies.placement.compare_placements`
    of each setting, bag ``d`` = draw ``d`` of the ensemble ``(setting, bags, seed)`` (so
    ``placement="random"`` is the book's ensemble draw ``d``: chapters 02–05 use the same seed and
    100 draws).  ``leak`` is the proxy :func:`fpulib.studies.placement.linear_leak`.
``own_R``, ``own_depth``, ``own_class_code``, ``own_diverged``
    dims ``(start, measure, variant, percent, n, bag)``: :func:`fpulib.studies.own_modes.compare_own_modes`
    on the same draws, at the sizes ``CONFIG["own_sizes"]`` (:data:`~fpulib.scale.datasets.NOT_COMPUTED` / NaN elsewhere) (``start="sine", measure="sine"`` is the paper's measurement and equals
    ``placement="random"``).
``class_code``
    the index of the class in :data:`fpulib.ensembles.recurrence.CLASSES` (attribute ``classes``, a JSON
    list; the variable's ``flag_values`` and ``flag_meanings``), and :data:`~fpulib.scale.datasets.NOT_COMPUTED` (-1) for a cell the config does not compute (the R search outside
    ``CONFIG["search_sizes"]``; its R, depth and leak are NaN).

Attributes: ``fpulib_version``, ``git_hash``, ``seed``, ``bags``, ``span`` (the recurrence measured:
1, the paper's R), ``run_length`` (in ``T_R``), ``method``, ``R_steps``, ``proxy_steps``,
``search_sizes``, ``classes``, ``variants`` (their couplings and terms), ``command``, and the cost:
``seconds`` (wall clock of the cells' computations, summed), ``resumed_cells``, ``workers`` and
``model_core_hours`` (:func:`estimate_core_hours`).

.. rubric:: Statistics (what the chapter and the claims quote)

:func:`recurrence_fraction`
    the fraction of computed bags in the class "recurrence", with its Clopper–Pearson interval.
:func:`paired_test`, :func:`placement_test`, :func:`own_test`
    two treatments of the *same* bags (two placements of the same parts, or two ways to start and
    measure the same draw): both fractions, the discordant counts, McNemar's exact test (a two-sided
    binomial test on the bags that recur under one treatment only) and the Wilcoxon signed-rank test
    on the paired R (a diverged bag ranked lowest, :func:`fpulib.ensembles.analysis.ranked_R`).
:func:`tau_crossing`
    the model-free ``τ_q`` of :func:`fpulib.ensembles.stats.crossing_tolerance` on the config's tolerances, and
    a text that says "below 1 %" or "above 10 %" where the grid does not bracket it.

.. rubric:: Resuming

Each cell (N, variant, tolerance) goes through the results cache (:func:`fpulib.ensembles.store.cached_arrays`,
keyed on the config's bags, seed, placements and steps, the cell and the engine's sources) as soon as
it is done, so a run killed part-way (Ctrl-C, a lost machine) resumes with the cells it finished:
run the same command again.  ``seconds`` sums the cells' own compute times, so it stays the cost of
the computation when some cells came from an earlier run (``resumed_cells`` says how many).

.. rubric:: The recheck

:func:`recheck` recomputes a seeded random sample of stored bags (the cheapest cells: the smallest
N, no R search) with :func:`fpulib.studies.placement.placement_bag` and
:func:`fpulib.studies.own_modes.own_mode_draw` and raises :class:`RecheckError`, naming the cell, the bag
and the variable, if any value differs bit for bit.  The chapter runs it at build time.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np

from .._limits import BAGS, SEED
from .._validate import ParameterTypeError, check_int, check_seed
from ..engine.simulate import DEFAULT_METHOD
from ..ensembles.ensemble import Setting
from ..ensembles.numerics import ATTRIBUTE as NUMERICS_ATTR
from ..ensembles.numerics import fingerprint
from ..ensembles.recurrence import CLASSES, WINDOW
from ..scale.datasets import (
    DATA_DIR,
    NOT_COMPUTED,
    Comparison,
    DatasetError,
    RecheckError,
    check_dataset,
    check_output,
    describe,
    open_netcdf,
    write_netcdf,
)
from .own_modes import MEASURES, SPAN_MARGIN, STARTS, compare_own_modes, own_mode_draw
from .placement import PLACEMENTS, compare_placements, placement_bag

__all__ = [
    "BUILD_RECHECK",
    "CONFIG",
    "DEFAULT_PATH",
    "REGENERATE",
    "REGENERATE_SCAN",
    "SCAN_CONFIG",
    "SCAN_PATH",
    "VARIANTS",
    "RecheckError",
    "check_config",
    "combine_datasets",
    "cost_scale",
    "estimate_core_hours",
    "level_ratio",
    "load_dataset",
    "own_test",
    "paired_test",
    "placement_grid",
    "placement_laws",
    "placement_levels",
    "placement_test",
    "recheck",
    "recheck_committed",
    "recovery_dataset",
    "recurrence_fraction",
    "scheme_check",
    "setting_of",
    "tau_crossing",
    "write_dataset",
]

#: The variants of the chapter — label -> (coupling, terms).  Eq. 2 both terms is the mass-disordered
#: Hamiltonian; the other two are not conservative (chapter 07).
VARIANTS = {
    "Eq. 2 both": ("symmetric", "both"),
    "Eq. 2 linear": ("symmetric", "linear"),
    "Eq. 5 both": ("asymmetric", "both"),
}

#: What the committed dataset holds.
CONFIG = {
    "sizes": (32, 64, 128),
    "percents": (1.0, 5.0, 10.0),
    "variants": tuple(VARIANTS),
    "placements": PLACEMENTS,  # random, sorted, pairing, pairing with random slots, matched, both searches
    "search_sizes": (32,),  # the R search (22 runs per bag) only here; NOT_COMPUTED elsewhere
    "own_sizes": (32, 64),  # the own-mode comparison (2 runs a bag, states kept) only here; NOT_COMPUTED elsewhere
    # at these sizes only these placements (the costly N = 128: random, sorted, the pairing and exact symmetry)
    "placements_at": {128: ("random", "sorted", "pairing", "matched")},
    "bags": 100,
    "seed": 0,
    "proxy_steps": 200,
    "R_steps": 10,
}

#: The tolerance scan behind chapter 10's τ_90 per placement (:func:`placement_levels`) — Eq. 2 both terms,
#: random, sorted and paired placement of the same bags on chapter 09's kind of grid (log-spaced τ).
SCAN_CONFIG = {
    **CONFIG,
    "percents": (0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0),
    "variants": ("Eq. 2 both",),
    "placements": ("random", "sorted", "pairing"),
    "search_sizes": (),
    "own_sizes": (),
    "placements_at": {},
}

#: Length of every run, in T_R — the last recurrence window ends at 1 + WINDOW, plus the own-mode margin.
RUN_LENGTH = 1.0 + WINDOW + SPAN_MARGIN
#: Where the chapter reads the dataset, relative to the repository root.
DEFAULT_PATH = DATA_DIR / "recovery.nc"
#: Where the chapter reads the tolerance scan (:data:`SCAN_CONFIG`).
SCAN_PATH = DEFAULT_PATH.with_name("recovery_scan.nc")
#: The one command that regenerates it.
REGENERATE = "python -m fpulib recovery --out data/recovery.nc  (or: make recovery-data)"
#: The datasets' CF ``title``.
TITLE = (
    "Recovering recurrence in toleranced FPUT-alpha chains: placements of measured parts and the "
    "arrays' own modes, per bag of parts"
)
#: The one command that regenerates the scan.
REGENERATE_SCAN = "python -m fpulib recovery --scan --out data/recovery_scan.nc  (or: make recovery-data)"


#: Variables every recovery dataset holds (:func:`load_dataset` checks them; the own-mode ones too).
DATASET_VARS = ("R", "depth", "leak", "class_code", "diverged", "own_R", "own_depth", "own_class_code", "own_diverged")
#: Attributes the chapter and :func:`recheck` read.
DATASET_ATTRS = ("fpulib_version", "seed", "bags", "span", "method", "R_steps", "proxy_steps", "classes", "variants")


def setting_of(variant: str, n: int, percent: float) -> Setting:
    """The :class:`~fpulib.ensembles.ensemble.Setting` of one cell (α = 0.25, mode 1, amplitude 1: the paper's)."""
    if variant not in VARIANTS:
        raise ValueError(f"variant must be one of {tuple(VARIANTS)}, got {variant!r}")
    coupling, terms = VARIANTS[variant]
    return Setting(n=int(n), percent=float(percent), terms=terms, coupling=coupling)


def check_config(config: dict) -> dict:
    """The study's configuration: :data:`CONFIG` updated with ``config``, every key checked.

    ``ValueError`` names an unknown key or a value out of its range, ``TypeError`` a value of the
    wrong type, before any work; the command line (``python -m fpulib recovery``) checks its
    ``--config`` file with this.
    """
    unknown = set(config) - set(CONFIG)
    if unknown:
        raise ValueError(f"config key {sorted(unknown)[0]!r} is not allowed; allowed keys: {', '.join(CONFIG)}")
    c = {**CONFIG, **config}
    for key in ("sizes", "percents", "variants", "placements", "search_sizes", "own_sizes"):
        if isinstance(c[key], (str, bytes)) or not hasattr(c[key], "__iter__"):
            raise ParameterTypeError(f"config key {key!r} must be a sequence, got {c[key]!r}")
        c[key] = tuple(c[key])
    if not c["sizes"] or not c["percents"] or not c["variants"] or not c["placements"]:
        raise ValueError("config keys 'sizes', 'percents', 'variants' and 'placements' must each be non-empty")
    c["sizes"] = tuple(check_int("sizes", n, minimum=2, maximum=512) for n in c["sizes"])
    for key in ("sizes", "percents", "variants", "placements"):  # a value twice would be a dimension twice
        twice = sorted({v for v in c[key] if c[key].count(v) > 1}, key=str)
        if twice:
            raise ValueError(f"config key {key!r} holds {twice[0]!r} twice; give each value once, got {c[key]!r}")
    if not isinstance(c["placements_at"], dict):
        raise ParameterTypeError(
            f"config key 'placements_at' must be a dict {{N: placements}}, got {c['placements_at']!r}"
        )
    at = {}
    for n, names in c["placements_at"].items():
        n = check_int("placements_at", n, minimum=2, maximum=512)
        names = (names,) if isinstance(names, str) else tuple(names)
        bad = [p for p in names if p not in c["placements"]]
        if bad or not names:
            raise ValueError(
                f"config key 'placements_at' at N = {n}: {names!r} must be among 'placements' {c['placements']}"
            )
        at[n] = names
    c["placements_at"] = at
    for v in c["variants"]:
        setting_of(v, c["sizes"][0], c["percents"][0])  # checks the variant and the tolerance
    for p in c["percents"]:
        Setting(percent=float(p))
    for p in c["placements"]:
        if p not in PLACEMENTS:
            raise ValueError(f"config key 'placements': {p!r} is not one of {PLACEMENTS}")
    for key in ("search_sizes", "own_sizes"):
        extra = set(c[key]) - set(c["sizes"])
        if extra:
            raise ValueError(f"config key {key!r} must be among 'sizes' {c['sizes']}, got {sorted(extra)}")
    c["bags"] = BAGS.check(c["bags"])
    c["seed"] = SEED.check(c["seed"])  # a netCDF 3 attribute: 32 bits
    c["proxy_steps"] = check_int("proxy_steps", c["proxy_steps"], minimum=1, maximum=100_000)
    c["R_steps"] = check_int("R_steps", c["R_steps"], minimum=1, maximum=100_000)
    return c


def runs_per_bag(placement: str, config: dict) -> int:
    """Simulations one bag of ``placement`` costs: 1, or ``2 (R_steps + 1) + 1`` for the R search."""
    return 2 * (config["R_steps"] + 1) + 1 if placement == "search (R)" else 1


def estimate_core_hours(config: dict | None = None) -> float:
    """Core-hours the Monte Carlo of :data:`CONFIG` (updated by ``config``) costs, by the sweep's cost model.

    :func:`fpulib.scale.grid.draw_seconds` per run of ``run_length`` T_R, times the runs of every cell
    (each placement, :func:`!runs_per_bag`, plus two own-mode runs per bag); the proxy search's own
    work (O(N) per step) is left out.
    """
    from ..scale.grid import draw_seconds_of

    c = check_config(config or {})
    total = 0.0
    for n in c["sizes"]:
        runs = sum(runs_per_bag(p, c) for p in c["placements"] if _computed(p, n, c))
        runs += len(STARTS) if n in c["own_sizes"] else 0
        total += runs * c["bags"] * len(c["variants"]) * len(c["percents"]) * draw_seconds_of(n, RUN_LENGTH)
    return total / 3600.0


def cost_scale(ds) -> float:
    """Measured over modelled cost of the dataset: ``seconds * workers / 3600`` over ``model_core_hours``.

    Wall clock times threads: an upper bound on the core time on a shared machine.
    """
    return float(ds.attrs["seconds"]) * int(ds.attrs["workers"]) / 3600.0 / float(ds.attrs["model_core_hours"])


def _computed(placement: str, n: int, config: dict) -> bool:
    only = config["placements_at"].get(int(n))
    return (placement != "search (R)" or n in config["search_sizes"]) and (only is None or placement in only)


def _code(labels) -> np.ndarray:
    index = {c: i for i, c in enumerate(CLASSES)}
    return np.array([index[str(x)] for x in labels], dtype=np.int8)


def _cell_arrays(c: dict, n: int, variant: str, percent: float, workers) -> tuple[dict, bool]:
    """One cell (N, variant, tolerance) of the Monte Carlo through the results cache: ``(arrays, computed)``.

    The cell is keyed on everything that determines it (the config's bags, seed, placements and
    steps, the cell, the engine's sources: :func:`fpulib.ensembles.store.cached_arrays`), so a run killed
    part-way resumes with the cells it finished, and no cell is read for another config.  The
    arrays hold the cell's placements (in ``c["placements"]`` order, NaN / :data:`~fpulib.scale.datasets.NOT_COMPUTED`
    where not computed), own-mode measurements and ``seconds``, the wall clock of its computation.
    """
    from ..ensembles.store import cached_arrays

    placements = c["placements"]
    names = tuple(p for p in placements if _computed(p, n, c))
    params = {
        "bags": c["bags"],
        "seed": c["seed"],
        "placements": list(placements),
        "computed": list(names),
        "proxy_steps": c["proxy_steps"],
        "R_steps": c["R_steps"],
        "own": int(n) in c["own_sizes"],
        "n": int(n),
        "variant": variant,
        "percent": float(percent),
        "run_length": RUN_LENGTH,
    }
    ran = []

    def compute():
        ran.append(True)
        began = time.perf_counter()
        setting = setting_of(variant, n, percent)
        bags = c["bags"]
        arrays = {
            "R": np.full((len(placements), bags), np.nan),
            "depth": np.full((len(placements), bags), np.nan),
            "leak": np.full((len(placements), bags), np.nan),
            "class_code": np.full((len(placements), bags), NOT_COMPUTED, dtype=np.int8),
            "diverged": np.zeros((len(placements), bags), dtype=np.int8),
        }
        cmp = compare_placements(
            setting,
            bags,
            c["seed"],
            placements=names,
            proxy_steps=c["proxy_steps"],
            R_steps=c["R_steps"],
            workers=workers,
        )
        for name in names:
            j = placements.index(name)
            arrays["R"][j] = cmp.R[name]
            arrays["depth"][j] = cmp.depth[name]
            arrays["leak"][j] = cmp.leak[name]
            arrays["class_code"][j] = _code(cmp.labels[name])
            arrays["diverged"][j] = cmp.diverged[name]
        own_shape = (len(STARTS), len(MEASURES), bags)
        arrays["own_R"] = np.full(own_shape, np.nan)
        arrays["own_depth"] = np.full(own_shape, np.nan)
        arrays["own_class_code"] = np.full(own_shape, NOT_COMPUTED, dtype=np.int8)
        arrays["own_diverged"] = np.zeros(own_shape, dtype=np.int8)
        if params["own"]:
            own = compare_own_modes(setting, bags, c["seed"], workers=workers)
            for a, start in enumerate(STARTS):
                for b, measure in enumerate(MEASURES):
                    key = (start, measure)
                    arrays["own_R"][a, b] = own.R[key]
                    arrays["own_depth"][a, b] = own.depth[key]
                    arrays["own_class_code"][a, b] = _code(own.labels[key])
                    arrays["own_diverged"][a, b] = own.diverged[key]
        arrays["seconds"] = np.array(time.perf_counter() - began)
        return arrays

    return cached_arrays("recovery_cell", params, compute), bool(ran)


def recovery_dataset(config: dict | None = None, *, workers: int | None = None, progress=None):
    """Run the Monte Carlo of :data:`CONFIG` (updated by ``config``) and return it as an ``xarray.Dataset``.

    Every cell is :func:`fpulib.studies.placement.compare_placements` and
    :func:`fpulib.studies.own_modes.compare_own_modes` with the config's bags and seed (module docstring);
    results do not depend on ``workers``.  ``progress(message)`` is called after each cell.
    """
    import xarray as xr

    from ..scale.datasets import provenance

    c = check_config(config or {})
    sizes, percents, variants, placements = c["sizes"], c["percents"], c["variants"], c["placements"]
    shape = (len(placements), len(variants), len(percents), len(sizes), c["bags"])
    own_shape = (len(STARTS), len(MEASURES), len(variants), len(percents), len(sizes), c["bags"])
    out = {
        "R": np.full(shape, np.nan),
        "depth": np.full(shape, np.nan),
        "leak": np.full(shape, np.nan),
        "class_code": np.full(shape, NOT_COMPUTED, dtype=np.int8),
        "diverged": np.zeros(shape, dtype=np.int8),
        "own_R": np.full(own_shape, np.nan),
        "own_depth": np.full(own_shape, np.nan),
        "own_class_code": np.full(own_shape, NOT_COMPUTED, dtype=np.int8),
        "own_diverged": np.zeros(own_shape, dtype=np.int8),
    }
    began = time.perf_counter()
    seconds, resumed = 0.0, 0
    for s_i, n in enumerate(sizes):  # cheapest first
        for v_i, v in enumerate(variants):
            for p_i, pct in enumerate(percents):
                cell, ran = _cell_arrays(c, n, v, pct, workers)
                seconds += float(cell["seconds"])
                resumed += not ran
                for name in ("R", "depth", "leak", "class_code", "diverged"):
                    out[name][:, v_i, p_i, s_i] = cell[name]
                for name in ("own_R", "own_depth", "own_class_code", "own_diverged"):
                    out[name][:, :, v_i, p_i, s_i] = cell[name]
                if progress is not None:
                    how = "computed" if ran else "read from the results cache (an earlier run)"
                    progress(f"N = {n}, {v}, ±{pct:g} %: {how}, done at {time.perf_counter() - began:.0f} s")
    cell = ("variant", "percent", "n", "bag")
    data = {
        k: (("placement", *cell) if not k.startswith("own_") else ("start", "measure", *cell), v)
        for k, v in out.items()
    }
    attrs = {
        **provenance(),  # fpulib_version, git_hash
        **fingerprint().attrs(),  # the numerics of this machine, whose processes computed every cell
        "seed": c["seed"],
        "bags": c["bags"],
        "span": 1,
        "run_length": RUN_LENGTH,
        "method": DEFAULT_METHOD,
        "R_steps": c["R_steps"],
        "proxy_steps": c["proxy_steps"],
        "search_sizes": np.array(c["search_sizes"], dtype=np.int64),
        "own_sizes": np.array(c["own_sizes"], dtype=np.int64),
        "placements_at": "; ".join(f"N = {n}: {', '.join(p)}" for n, p in c["placements_at"].items()) or "all",
        "variants": "; ".join(f"{v}={VARIANTS[v][0]}/{VARIANTS[v][1]}" for v in variants),
        "command": REGENERATE,
        "seconds": round(seconds, 1),
        "resumed_cells": resumed,
        "workers": int(workers if workers is not None else (os.cpu_count() or 1)),
        "model_core_hours": estimate_core_hours(c),
    }
    coords = {
        "placement": list(placements),
        "variant": list(variants),
        "percent": np.array(percents, dtype=float),
        "n": np.array(sizes, dtype=np.int64),
        "bag": np.arange(c["bags"], dtype=np.int64),
        "start": list(STARTS),
        "measure": list(MEASURES),
    }
    return describe(
        xr.Dataset(data, coords=coords, attrs=attrs),
        title=TITLE,
        source=attrs["command"],
    )


def write_dataset(ds, path) -> Path:
    """Write ``ds`` as netCDF 3 (xarray's ``scipy`` engine) through a temporary file (:func:`fpulib.scale.datasets.write_netcdf`).

    The folder is created if missing; ``path`` must end in ``.nc``.  The temporary file is read back
    by :func:`load_dataset` before it replaces ``path``, so a damaged dataset never replaces a good file.
    """
    path = Path(path)
    if path.suffix == ".nc" and not path.parent.exists() and not any(p.is_file() for p in path.parents):
        path.parent.mkdir(parents=True, exist_ok=True)
    check_output(path, name="out")
    return write_netcdf(ds, path, check=load_dataset)


def _int_attr(ds, name: str, path) -> int:
    """The integer attribute ``name`` of a dataset (``DatasetError`` naming the file if it is not one)."""
    try:
        return int(ds.attrs[name])
    except (KeyError, TypeError, ValueError):
        raise DatasetError(f"the dataset {path}: its attribute {name!r} is missing or not an integer") from None


def load_dataset(path=None, *, scan: bool = False):
    """The committed dataset (:data:`DEFAULT_PATH`, or :data:`SCAN_PATH` with ``scan``, unless ``path``), in memory.

    A missing file raises ``FileNotFoundError`` naming the command that regenerates it; a file that
    is not a recovery dataset (not netCDF 3, truncated, a variable of :data:`!DATASET_VARS` or an
    attribute of :data:`!DATASET_ATTRS` missing, R outside [0, 1], a class code not among
    :data:`fpulib.ensembles.recurrence.CLASSES`' or :data:`~fpulib.scale.datasets.NOT_COMPUTED`) a ``ValueError`` naming the path
    (:mod:`fpulib.scale.datasets`).
    """
    path = (SCAN_PATH if scan else DEFAULT_PATH) if path is None else Path(path)
    command = REGENERATE_SCAN if scan else REGENERATE
    ds = open_netcdf(path, what="recovery dataset", regenerate=command)
    allowed = {NOT_COMPUTED, *range(len(CLASSES))}
    check_dataset(ds, path, what="recovery dataset", variables=DATASET_VARS, attributes=DATASET_ATTRS)
    return check_dataset(
        ds,
        path,
        what="recovery dataset",
        layout={
            **dict.fromkeys(DATASET_VARS[:5], ("placement", "variant", "percent", "n", "bag")),
            **dict.fromkeys(DATASET_VARS[5:], ("start", "measure", "variant", "percent", "n", "bag")),
        },
        sizes={"bag": _int_attr(ds, "bags", path)},
        floats=("R", "depth", "leak", "own_R", "own_depth"),
        unit_interval=("R", "own_R"),
        codes={"class_code": allowed, "own_class_code": allowed},
        flags=("diverged", "own_diverged"),
    )


def _settings_of(ds):
    bags = int(ds.attrs["bags"])
    seed = int(ds.attrs["seed"])
    return bags, seed


def recheck(ds, *, sample: int = 2, seed: int = 0, picks=None, n: int | None = None, comparison=None) -> list[str]:
    """Recompute ``sample`` seeded random bags of the cheapest cells and compare them (module docstring).

    Each sample is one (variant, percent, bag) at the smallest N (or at ``n``): every stored
    placement except the R search, and the four own-mode measurements where the dataset has them.  ``picks`` (a list of ``(variant index, percent
    index, bag)``) replaces the random sample.  Values are compared as ``comparison`` (a
    :class:`~fpulib.scale.datasets.Comparison`, default ``Comparison.of(ds.attrs)``) compares them: bit
    for bit where the dataset records this process's numerics fingerprint, else R, the depth and the
    leak within the rounding bound of 1 (N sites), the classes and flags equal.  Returns one line per
    sample checked, saying which kind held; raises :class:`RecheckError` naming the cell, bag and
    variable at the first difference.
    """
    sample = check_int("sample", sample, minimum=1, maximum=100)
    seed = check_seed(seed)
    if comparison is None:
        comparison = Comparison.of(ds.attrs)
    elif not isinstance(comparison, Comparison):
        raise ParameterTypeError(f"comparison must be a fpulib.scale.datasets.Comparison, got {comparison!r}")
    bags, data_seed = _settings_of(ds)
    sizes = [int(x) for x in ds["n"].values]
    n = min(sizes) if n is None else check_int("n", n)
    if n not in sizes:
        raise ValueError(f"n must be one of the dataset's sizes {sizes}, got {n}")
    s_i = int(np.flatnonzero(ds["n"].values == n)[0])
    stored = [str(p) for p in ds["placement"].values if str(p) != "search (R)"]
    if picks is None:
        rng = np.random.default_rng(seed)
        picks = [
            (int(rng.integers(ds.sizes["variant"])), int(rng.integers(ds.sizes["percent"])), int(rng.integers(bags)))
            for _ in range(sample)
        ]
    done = []
    names = [str(p) for p in ds["placement"].values]
    for v_i, p_i, d in picks:
        variant, pct = str(ds["variant"].values[v_i]), float(ds["percent"].values[p_i])
        setting = setting_of(variant, n, pct)
        where = f"cell (variant={variant!r}, percent={pct:g}, n={n}), bag {d}"
        codes = ds["class_code"].values
        placements = [p for p in stored if int(codes[names.index(p), v_i, p_i, s_i, d]) != NOT_COMPUTED]
        fresh = placement_bag(
            setting, bags, data_seed, d, placements, int(ds.attrs["proxy_steps"]), int(ds.attrs["R_steps"])
        )
        part = comparison.part()  # this bag's counts, added to the caller's comparison below
        check = part.value
        for name in placements:
            j = names.index(name)
            m, lk = fresh[name]
            at = (j, v_i, p_i, s_i, d)
            w = f"{where}, placement {name!r}"
            check(w, "R", float(ds["R"].values[at]), float(m.R), n=n)
            check(w, "depth", float(ds["depth"].values[at]), float(m.depth), n=n)
            check(w, "leak", float(ds["leak"].values[at]), float(lk), n=n)
            check(w, "class_code", int(ds["class_code"].values[at]), CLASSES.index(m.label))
            check(w, "diverged", int(ds["diverged"].values[at]), int(m.diverged))
        if int(ds["own_class_code"].values[0, 0, v_i, p_i, s_i, d]) == NOT_COMPUTED:
            comparison.add(part)
            done.append(f"{where}: {len(placements)} placements {part.kind} (no own modes at this N)")
            continue
        own = own_mode_draw(setting, bags, data_seed, d)
        for a, start in enumerate(STARTS):
            for b, measure in enumerate(MEASURES):
                m = own[(start, measure)]
                at = (a, b, v_i, p_i, s_i, d)
                w = f"{where}, start {start!r}, measure {measure!r}"
                check(w, "own_R", float(ds["own_R"].values[at]), float(m.R), n=n)
                check(w, "own_depth", float(ds["own_depth"].values[at]), float(m.depth), n=n)
                check(w, "own_class_code", int(ds["own_class_code"].values[at]), CLASSES.index(m.label))
                check(w, "own_diverged", int(ds["own_diverged"].values[at]), int(m.diverged))
        comparison.add(part)
        done.append(f"{where}: {len(placements)} placements and 4 own-mode measurements {part.kind}")
    return done


#: The bags the book's build rechecks in each committed dataset (:func:`recheck_committed`), as ``(sample, n)``
#: calls of :func:`recheck` with seed 0 (``n`` None: the smallest N): two bags and one at N = 64 of
#: :data:`DEFAULT_PATH`, one and one at N = 64 of the scan, :data:`SCAN_PATH`.
BUILD_RECHECK = {"recovery": ((2, None), (1, 64)), "scan": ((1, None), (1, 64))}


def recheck_committed(ds, *, scan: bool = False, comparison=None) -> list[str]:
    """The build's recheck of a committed dataset (:data:`BUILD_RECHECK`): :func:`recheck`'s lines.

    ``ds`` is :func:`load_dataset` ``()`` (or ``(scan=True)`` with ``scan``); ``comparison`` as in :func:`recheck`.
    """
    if comparison is None:
        comparison = Comparison.of(ds.attrs)
    lines = []
    for sample, n in BUILD_RECHECK["scan" if scan else "recovery"]:
        lines += recheck(ds, sample=sample, seed=0, n=n, comparison=comparison)
    return lines


# ----------------------------------------------------------------------------- statistics
RECURRENCE_CODE = CLASSES.index("recurrence")


def recurrence_fraction(
    codes, confidence: float = 0.95, label: str = "recurrence"
) -> tuple[float, float, float, int, int]:
    """``(fraction, low, high, k, m)``: bags in class ``label`` among the ``m`` computed ones (Clopper–Pearson)."""
    from ..ensembles.stats import binomial_interval

    if label not in CLASSES:
        raise ValueError(f"label must be one of {CLASSES}, got {label!r}")
    codes = np.asarray(codes)
    computed = codes != NOT_COMPUTED
    m = int(computed.sum())
    if m == 0:
        raise ValueError("codes must hold at least one computed bag (all are NOT_COMPUTED)")
    k = int(np.sum(codes[computed] == CLASSES.index(label)))
    return (k / m, *binomial_interval(k, m, confidence), k, m)


def paired_test(codes_a, R_a, codes_b, R_b, confidence: float = 0.95) -> dict:
    """Two treatments of the same bags (module docstring): fractions, discordant counts, McNemar and Wilcoxon.

    Keys: ``"a"``, ``"b"`` (:func:`recurrence_fraction` each), ``"only_a"`` / ``"only_b"`` (bags that
    recur under one treatment only), ``"p_mcnemar"`` (exact, two-sided; 1 without discordant bags),
    ``"p_wilcoxon"`` (two-sided on :func:`fpulib.ensembles.analysis.ranked_R`; 1 if every pair is equal),
    ``"median_a"`` / ``"median_b"`` (:func:`fpulib.ensembles.analysis.median_R`) and ``"bags"``.
    """
    from scipy.stats import binomtest, wilcoxon

    from ..ensembles.analysis import median_R, ranked_R

    codes_a, codes_b = np.asarray(codes_a), np.asarray(codes_b)
    if codes_a.shape != codes_b.shape or codes_a.ndim != 1:
        raise ValueError(f"codes_a and codes_b must be 1-D over the same bags, got {codes_a.shape}, {codes_b.shape}")
    both = (codes_a != NOT_COMPUTED) & (codes_b != NOT_COMPUTED)
    if not both.any():
        raise ValueError("the two treatments share no computed bag")
    ca, cb = codes_a[both] == RECURRENCE_CODE, codes_b[both] == RECURRENCE_CODE
    ra, rb = ranked_R(np.asarray(R_a)[both], "R_a"), ranked_R(np.asarray(R_b)[both], "R_b")
    only_a, only_b = int(np.sum(ca & ~cb)), int(np.sum(cb & ~ca))
    p_mc = 1.0 if only_a + only_b == 0 else float(binomtest(only_a, only_a + only_b, 0.5).pvalue)
    p_w = 1.0 if np.all(ra == rb) else float(wilcoxon(ra, rb).pvalue)
    return {
        "a": recurrence_fraction(codes_a[both], confidence),
        "b": recurrence_fraction(codes_b[both], confidence),
        "only_a": only_a,
        "only_b": only_b,
        "p_mcnemar": p_mc,
        "p_wilcoxon": p_w,
        "median_a": median_R(ra),
        "median_b": median_R(rb),
        "bags": int(both.sum()),
    }


def _cell(ds, variant, percent, n):
    return ds.sel(variant=variant, percent=float(percent), n=int(n))


def placement_test(ds, variant: str, percent: float, n: int, a: str, b: str = "random") -> dict:
    """:func:`paired_test` of placements ``a`` and ``b`` of the same bags in one cell of the dataset."""
    cell = _cell(ds, variant, percent, n)
    pa, pb = cell.sel(placement=a), cell.sel(placement=b)
    return paired_test(pa["class_code"].values, pa["R"].values, pb["class_code"].values, pb["R"].values)


def own_test(ds, variant: str, percent: float, n: int, a=("own", "own"), b=("sine", "sine")) -> dict:
    """:func:`paired_test` of two (start, measure) pairs of the same draws in one cell of the dataset."""
    cell = _cell(ds, variant, percent, n)
    pa, pb = (cell.sel(start=x[0], measure=x[1]) for x in (a, b))
    return paired_test(pa["own_class_code"].values, pa["own_R"].values, pb["own_class_code"].values, pb["own_R"].values)


def tau_crossing(ds, placement: str, variant: str, n: int, level: float = 0.9) -> tuple[float, str]:
    """Model-free ``τ_level`` (percent) of one placement on the dataset's tolerances, and a text for it.

    :func:`fpulib.ensembles.stats.crossing_tolerance` of the recurrence counts; the text is e.g.
    ``"2.3 %"``, ``"below 1 %"`` (already under ``level`` at the smallest tolerance) or
    ``"above 10 %"`` (never under it on the grid).
    """
    from ..ensembles.stats import crossing_tolerance

    percents = ds["percent"].values
    k, m = [], []
    for p in percents:
        f = recurrence_fraction(_cell(ds, variant, p, n).sel(placement=placement)["class_code"].values)
        k.append(f[3])
        m.append(f[4])
    tau = crossing_tolerance(percents, k, m, level)
    if np.isfinite(tau):
        return float(tau), f"{tau:.2g} %"
    first = k[0] / m[0]
    return float("nan"), (f"below {percents[0]:g} %" if first < level else f"above {percents[-1]:g} %")


def placement_grid(ds, placement: str, variant: str = "Eq. 2 both"):
    """The bags of one placement and variant as a :class:`fpulib.studies.design.DesignGrid` (sizes × tolerances × bags).

    Slot ``d`` is bag ``d``; a bag "keeps recurrence" by :func:`fpulib.studies.design.success` (R ≥ the
    threshold after an exchange, not diverged), the rule of the class "recurrence".  The ideal
    chain's return is left unknown (it passes 0.8 at every N ≤ 128 of the chart: chapter 09).
    """
    from .design import DesignGrid

    if placement not in [str(p) for p in ds["placement"].values]:
        raise ValueError(
            f"placement must be one of the dataset's {[str(p) for p in ds['placement'].values]}, got {placement!r}"
        )
    if variant not in [str(v) for v in ds["variant"].values]:
        raise ValueError(
            f"variant must be one of the dataset's {[str(v) for v in ds['variant'].values]}, got {variant!r}"
        )
    cell = ds[["R", "depth", "diverged", "class_code"]].sel(placement=placement, variant=variant)
    cell = cell.transpose("n", "percent", "bag")
    codes = cell["class_code"].values
    draws = (codes != NOT_COMPUTED).sum(axis=-1).astype(np.int64)
    return DesignGrid(
        coupling=VARIANTS[variant][0],
        sizes=ds["n"].values.astype(np.int64),
        percents=ds["percent"].values.astype(float),
        R=np.where(cell["diverged"].values.astype(bool), np.nan, cell["R"].values),
        depth=cell["depth"].values,
        diverged=cell["diverged"].values.astype(bool),
        draws=draws,
    )


def placement_levels(
    ds, placements, variant: str = "Eq. 2 both", level: float = 0.9, *, n_boot: int = 1000, seed: int = 0
):
    """``{placement: LevelResult}``: chapter 09's τ_level(N) (:func:`fpulib.studies.design.tolerance_levels`) per placement.

    Logistic fit per size over the scan's tolerances, a 90 % bootstrap interval over bags and the
    model-free crossing, for each placement of the same bags (:func:`placement_grid`).
    """
    from .design import tolerance_levels

    return {p: tolerance_levels(placement_grid(ds, p, variant), level, n_boot=n_boot, seed=seed) for p in placements}


def level_ratio(a, b, confidence: float = 0.9) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(ratio, low, high)`` per size: τ_q of placement ``a`` over that of ``b`` (two :func:`placement_levels` results).

    The interval is the ``confidence`` percentile interval of the replicate ratios.  Both results
    must come from the same bags, seed and ``n_boot``: :func:`fpulib.studies.design.bootstrap_counts` then
    resamples the same bag indices for both, so the ratio is a paired bootstrap.
    """
    from .._validate import check_real

    confidence = check_real(
        "confidence", confidence, minimum=0.0, maximum=1.0, min_inclusive=False, max_inclusive=False
    )
    if a.boot_tau.shape != b.boot_tau.shape or not np.array_equal(a.sizes, b.sizes):
        raise ValueError("a and b must be placement_levels of the same dataset, sizes and n_boot")
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = a.tau / b.tau
        boot = a.boot_tau / b.boot_tau
    alpha = 1.0 - confidence
    low, high = np.full(ratio.shape, np.nan), np.full(ratio.shape, np.nan)
    some = np.any(np.isfinite(boot), axis=0)
    low[some] = np.nanquantile(boot[:, some], alpha / 2, axis=0)
    high[some] = np.nanquantile(boot[:, some], 1 - alpha / 2, axis=0)
    return ratio, low, high


def placement_laws(levels: dict) -> dict:
    """``{placement: law or None}``: :func:`fpulib.studies.design.scaling_law` of each :func:`placement_levels` result.

    None where τ_q lies inside the scan's tolerances at fewer than two sizes (no power law to fit).
    """
    from .design import scaling_law

    return {p: (scaling_law(lv) if int(lv.inside.sum()) >= 2 else None) for p, lv in levels.items()}


#: Attributes that must agree for datasets to be combined (:func:`combine_datasets`).
_SAME = ("seed", "bags", "span", "run_length", "method", "R_steps", "proxy_steps", "classes", "variants")


def combine_datasets(parts):
    """One dataset from runs of :func:`recovery_dataset` over disjoint sizes (e.g. on different machines).

    The runs must share the config's bags, seed, steps, method, classes and coordinates (placement,
    variant, percent, start, measure), and no N; the result is ordered by N.  Attributes: ``seconds``,
    ``resumed_cells`` and ``model_core_hours`` add up, ``workers`` is the largest, ``search_sizes``
    and ``own_sizes`` are joined, and ``git_hash`` / ``fpulib_version`` / ``placements_at`` name each
    part's sizes when they differ (the provenance of every number stays on record).
    """
    import xarray as xr

    parts = sorted(parts, key=lambda d: int(d["n"].min()))
    if len(parts) < 2:
        raise ValueError(f"parts must hold at least two datasets, got {len(parts)}")
    first = parts[0]
    sizes = [int(n) for d in parts for n in d["n"].values]
    if len(set(sizes)) != len(sizes):
        raise ValueError(f"parts must cover disjoint sizes, got N = {sizes}")
    for d in parts[1:]:
        for key in _SAME:
            if str(d.attrs[key]) != str(first.attrs[key]):
                raise ValueError(f"parts differ in attribute {key!r}: {first.attrs[key]!r} and {d.attrs[key]!r}")
        for coord in ("placement", "variant", "percent", "start", "measure"):
            if list(d[coord].values) != list(first[coord].values):
                raise ValueError(f"parts differ in coordinate {coord!r}")
    out = xr.concat(parts, dim="n", data_vars="all", coords="minimal", compat="equals", combine_attrs="override")

    def per_part(key, missing=""):
        values = [str(d.attrs.get(key, missing)) for d in parts]
        if len(set(values)) == 1:
            return values[0]
        return "; ".join(
            f"{v} (N = {', '.join(str(int(n)) for n in d['n'].values)})" for v, d in zip(values, parts, strict=True)
        )

    attrs = dict(first.attrs)
    attrs.update(
        seconds=round(sum(float(d.attrs["seconds"]) for d in parts), 1),
        resumed_cells=sum(int(d.attrs.get("resumed_cells", 0)) for d in parts),
        model_core_hours=sum(float(d.attrs["model_core_hours"]) for d in parts),
        workers=max(int(d.attrs["workers"]) for d in parts),
        search_sizes=np.array(
            sorted({int(n) for d in parts for n in np.ravel(d.attrs["search_sizes"])}), dtype=np.int64
        ),
        own_sizes=np.array(sorted({int(n) for d in parts for n in np.ravel(d.attrs["own_sizes"])}), dtype=np.int64),
        git_hash=per_part("git_hash"),
        fpulib_version=per_part("fpulib_version"),
        placements_at=per_part("placements_at", "all"),  # a run from before the key computed every placement
        combined_from=len(parts),
    )
    if len({d.attrs.get(NUMERICS_ATTR) for d in parts}) > 1:  # parts of two fingerprints: the file records none
        attrs.pop(NUMERICS_ATTR, None)
    out.attrs = attrs
    return out


def scheme_check(ds, placement: str, variant: str, n: int, percent: float, bag: int, method: str = "yoshida4"):
    """One stored bag rerun with another integrator: ``(stored R, stored class, recomputed metrics)``.

    An independent check that a result is physics and not the default scheme's error: the bag's
    placed chain (:func:`fpulib.studies.placement.placed_chain`, the Monte Carlo's seeds) measured in sine
    modes (:func:`fpulib.studies.own_modes.measure_chain`) with ``method`` instead of the default.
    """
    from .own_modes import measure_chain
    from .placement import placed_chain

    cell = ds.sel(placement=placement, variant=variant, n=int(n), percent=float(percent), bag=int(bag))
    if int(cell["class_code"]) == NOT_COMPUTED:
        raise ValueError(f"the dataset has no {placement!r} at N = {n}, ±{percent:g} %, {variant}")
    setting = setting_of(variant, n, percent)
    steps = {"proxy": int(ds.attrs["proxy_steps"]), "R": int(ds.attrs["R_steps"])}
    chain, _ = placed_chain(setting, int(ds.attrs["bags"]), int(ds.attrs["seed"]), int(bag), placement, steps)
    fresh = measure_chain(setting, chain, measures=("sine",), method=method).metrics["sine"][0]
    return float(cell["R"]), CLASSES[int(cell["class_code"])], fresh
