"""The ensembles' results cache, shared by the book build and the notebook tests.

:func:`cached_ensemble` is :func:`fpulib.ensembles.ensemble.ensemble` through the results store
(:mod:`fpulib.ensembles.store`).  An entry is keyed on everything that determines the result: the
setting, the number of draws, the seed, every option of ``ensemble`` (checked and normalised,
defaults filled in, so ``np.int64(4)`` and ``4`` share an entry: :func:`ensemble_key`) and the
store's fingerprint of the engine's code and the process's numerics fingerprint
(:func:`fpulib.ensembles.numerics.fingerprint`).  The ensembles of the splitting schemes run in the
numba kernels and are keyed without the BLAS kernel set, so processes share them whatever kernels
OpenBLAS picked; SciPy's integrators go through BLAS and carry it.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..engine.integrators.splitting import SCHEMES
from . import numerics, store
from .ensemble import EnsembleResult, RunOptions, Setting, ensemble, options_of

__all__ = ["cached_ensemble", "ensemble_key", "load_ensemble", "save_ensemble"]

_ARRAYS = (
    "t",
    "energies",
    "total",
    "reference",
    "linear",
    "nonlinear",
    "bonds",
    "n_valid",
    "t_stop",
    "R",
    "t_peak",
    "depth",
)


def _run_options(setting, draws, seed, options: dict) -> RunOptions:
    """The checked :class:`~fpulib.ensembles.ensemble.RunOptions` of ``ensemble``'s arguments (or the one given)."""
    if isinstance(setting, RunOptions):
        return options_of(setting, {"draws": draws, "seed": seed, **options})
    return RunOptions(setting, draws, seed, **options)


def ensemble_key(setting: Setting | RunOptions, draws: int = 100, seed: int = 0, **options) -> str:
    """The results-cache key of ``ensemble(setting, draws, seed, **options)`` (a SHA-256 hex digest).

    Its arguments are checked as :func:`~fpulib.ensembles.ensemble.ensemble` checks them (a bad one raises
    the same error, before any work) and normalised, with the defaults filled in; the run-only options
    ``workers`` and ``progress`` are left out.  The key also covers the engine's code
    (:func:`fpulib.ensembles.store.source_fingerprint`) and the numerics fingerprint
    (:meth:`fpulib.ensembles.numerics.Numerics.parts`: NumPy's SIMD dispatch, numba's target, the versions
    and, for SciPy's integrators only, the BLAS kernel set).  Two calls with the same key return the same result bit
    for bit, so they share one cache entry.
    """
    return _key(_run_options(setting, draws, seed, options))


def _key(opts: RunOptions) -> str:
    args = opts.key_args()
    # the splitting schemes run in the numba kernels; SciPy's integrators go through BLAS
    parts = numerics.fingerprint().parts(blas=args["method"] not in SCHEMES)
    return store.digest("ensemble", opts.setting.as_dict(), args, store.source_fingerprint(), *parts)


def save_ensemble(result: EnsembleResult, path: Path, key: str = "") -> None:
    """Write an ensemble to ``path`` (``.npz``) atomically."""
    path = Path(path)
    meta = {
        "setting": result.setting.as_dict(),
        "seed": result.seed,
        "t_recurrence": result.t_recurrence,
        "window": result.window,
        "method": result.method,
        "key": key,
    }
    arrays = {name: getattr(result, name) for name in _ARRAYS}
    arrays["labels"] = np.asarray(result.labels, dtype="U16")
    store.savez_atomic(path, meta=np.array(json.dumps(meta)), **arrays)


def load_ensemble(path: Path, key: str | None = None) -> EnsembleResult:
    """Read an ensemble written by :func:`save_ensemble`; ``ValueError`` if it is corrupt or has another key."""
    try:
        with np.load(Path(path), allow_pickle=False) as data:
            meta = json.loads(str(data["meta"]))
            arrays = {name: np.array(data[name]) for name in (*_ARRAYS, "labels")}
    except Exception as exc:  # any read or parse failure means the file cannot be trusted
        raise ValueError(f"cannot read ensemble file {path}: {exc}") from exc
    if key is not None and meta.get("key") != key:
        raise ValueError(f"ensemble file {path} has another key (stale entry)")
    draws = arrays["R"].shape[0]
    if any(arrays[name].shape[0] != draws for name in ("energies", "linear", "labels", "n_valid")):
        raise ValueError(f"ensemble file {path} has inconsistent array lengths")
    return EnsembleResult(
        setting=Setting(**meta["setting"]),
        seed=int(meta["seed"]),
        t_recurrence=float(meta["t_recurrence"]),
        window=float(meta["window"]),
        method=str(meta["method"]),
        labels=arrays.pop("labels").astype(str),
        **arrays,
    )


def cached_ensemble(
    setting: Setting | RunOptions, draws: int = 100, seed: int = 0, *, refresh: bool = False, **options
):
    """:func:`fpulib.ensembles.ensemble.ensemble` through the on-disk cache (same arguments, checked once, before any work).

    ``workers`` and ``progress`` do not change the result and are not part of the key.
    ``refresh=True`` recomputes and overwrites the entry.
    """
    opts = _run_options(setting, draws, seed, options)
    key = _key(opts)
    path = store.entry_path("ensemble", key)
    return store.load_or_compute(path, key, load_ensemble, lambda: ensemble(opts), save_ensemble, refresh)
