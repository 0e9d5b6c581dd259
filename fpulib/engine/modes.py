r"""Projection onto the normal modes of the homogeneous fixed-end chain.

With fixed ends ``x_0 = x_{N+1} = 0`` the normal modes of Eq. 1's linear part are

.. math::

    Q_k = \sqrt{\frac{2}{N+1}} \sum_{i=1}^{N} x_i \sin\frac{\pi i k}{N+1}, \\
    \omega_k = 2 \sin\frac{\pi k}{2(N+1)}, \qquad
    E_k = \tfrac12\left(\dot Q_k^2 + \omega_k^2 Q_k^2\right),

``k = 1..N`` (note ``N+1``, not ``N``, in both formulas).  The transform is
orthogonal and its own inverse.  The paper's "energy modes" are these ``E_k``;
for a tolerant chain we keep projecting onto the *homogeneous* modes, because
those are what an experimenter who designed for identical components would
excite and measure.

The projection uses the dense ``N x N`` matrix ``S`` (cached per N), which keeps the book's
numbers bit-identical; it is refused above :data:`MAX_MODE_N` oscillators (``8 N²`` bytes: 134 MB
at the limit, 12.8 GB at N = 40000), with the size it would need.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from .._validate import check_int, check_n, check_real, check_real_array, format_bytes

__all__ = [
    "MAX_MODE_N",
    "check_mode_count",
    "effective_mode_number",
    "energy_fraction",
    "fundamental_period",
    "harmonic_energy",
    "mode_energies",
    "mode_frequencies",
    "mode_matrix",
    "mode_share",
    "project",
    "spectral_entropy",
]


#: Largest N whose dense ``N x N`` mode matrix (``8 N²`` bytes, 134 MB here) the projection builds.
MAX_MODE_N = 4096


def check_mode_count(name: str, n: int) -> int:
    """Refuse an N whose dense mode matrix would exceed :data:`MAX_MODE_N`, naming ``name``."""
    if n > MAX_MODE_N:
        raise ValueError(
            f"{name} has N = {n} oscillators: the dense N x N mode matrix would need "
            f"{format_bytes(8.0 * n * n)}; N must be <= MAX_MODE_N = {MAX_MODE_N} (fpulib.engine.modes.MAX_MODE_N)"
        )
    return n


@lru_cache(maxsize=32)
def _mode_matrix(n: int) -> np.ndarray:
    i = np.arange(1, n + 1)
    s = np.sqrt(2.0 / (n + 1)) * np.sin(np.pi * np.outer(i, i) / (n + 1))
    s.setflags(write=False)
    return s


def mode_matrix_of(n: int) -> np.ndarray:
    """:func:`mode_matrix` of an N checked already (a chain's); read-only, cached."""
    return _mode_matrix(n)


def mode_matrix(n: int) -> np.ndarray:
    """The orthogonal, symmetric sine-transform matrix ``S_{ik} = sqrt(2/(N+1)) sin(π i k/(N+1))``."""
    return _mode_matrix(check_mode_count("n", check_int("n", n, minimum=2)))


def mode_frequencies(n: int) -> np.ndarray:
    """``ω_k = 2 sin(π k / (2(N+1)))`` for ``k = 1..N``."""
    return frequencies_of(check_n("n", n))


def frequencies_of(n: int) -> np.ndarray:
    """:func:`mode_frequencies` of an N checked already (a chain's)."""
    return 2.0 * np.sin(np.pi * np.arange(1, n + 1) / (2 * (n + 1)))


def fundamental_period(n: int) -> float:
    """``T_1 = 2π/ω_1``, the period of the lowest mode (the paper's time unit for recurrences)."""
    return period_of(check_n("n", n))


def period_of(n: int) -> float:
    """:func:`fundamental_period` of an N checked already (a chain's or a setting's)."""
    return float(2.0 * np.pi / frequencies_of(n)[0])


def _as_states(x, v):
    x = check_real_array("x", x, ndim=(1, 2), min_last=2)
    v = check_real_array("v", v, ndim=(1, 2), min_last=2)
    if x.shape != v.shape:
        raise ValueError(f"x and v must have the same shape, got {x.shape} and {v.shape}")
    check_mode_count("x", x.shape[-1])
    return x, v


def project(x) -> np.ndarray:
    """Mode amplitudes ``Q_k`` (or ``Q̇_k`` when given velocities) of shape (..., N), N >= 2."""
    x = check_real_array("x", x, min_last=2)
    check_mode_count("x", x.shape[-1])
    return x @ mode_matrix(x.shape[-1])


def mode_energies(x, v, modes: int | None = None) -> np.ndarray:
    """Harmonic mode energies ``E_k`` for states of shape (N,) or (samples, N).

    Column ``k-1`` is ``E_k``; ``modes`` keeps only ``E_1..E_modes`` (default: all N).
    """
    x, v = _as_states(x, v)
    n = x.shape[-1]
    modes = n if modes is None else check_int("modes", modes, minimum=1, maximum=n)
    return mode_energies_of(x, v, modes)


def mode_energies_of(x: np.ndarray, v: np.ndarray, modes: int) -> np.ndarray:
    """:func:`mode_energies` of float64 states of a chain (checked already) and ``1 <= modes <= N``."""
    n = x.shape[-1]
    s = _mode_matrix(n)[:, :modes]
    q = x @ s
    p = v @ s
    w = frequencies_of(n)[:modes]
    return 0.5 * (p * p + (w * q) ** 2)


def harmonic_energy(x, v) -> np.ndarray:
    """``Σ_k E_k``: the energy of the homogeneous linear chain (not conserved by the nonlinear dynamics)."""
    return mode_energies(x, v).sum(axis=-1)


def _check_series(energies) -> np.ndarray:
    energies = check_real_array("energies", energies)
    if energies.ndim != 2 or energies.shape[0] == 0 or energies.shape[1] == 0:
        raise ValueError(f"energies must have shape (samples, N) with samples, N >= 1, got {energies.shape}")
    return energies


def _check_spectrum(energies) -> np.ndarray:
    e = check_real_array("energies", energies, min_last=2)
    if np.any(e < 0):
        raise ValueError("energies must be >= 0 (mode energies E_k), got negative values")
    return e


def energy_fraction(energies: np.ndarray, mode: int = 1, reference: float | None = None) -> np.ndarray:
    """``E_mode(t) / E_ref`` with ``E_ref = Σ_k E_k(0)`` unless ``reference`` is given.

    ``energies`` has shape (samples, N) as returned by :func:`mode_energies`.
    """
    energies = _check_series(energies)
    mode = check_int("mode", mode, minimum=1, maximum=energies.shape[1])
    ref = float(energies[0].sum()) if reference is None else check_real("reference", reference)
    if not np.isfinite(ref) or ref <= 0:
        raise ValueError(f"reference energy must be finite and > 0, got {ref}")
    return energies[:, mode - 1] / ref


def mode_share(energies: np.ndarray, mode: int = 1) -> np.ndarray:
    """``E_mode(t) / Σ_k E_k(t)``: the share of the *current* harmonic energy in one mode.

    This is the quantity behind the recurrence metrics: unlike ``E_mode/E(0)`` it
    cannot be inflated by energy that a non-conservative variant (or a loose
    solver) creates.  ``energies`` must hold all N modes, shape (samples, N).
    """
    energies = _check_series(energies)
    mode = check_int("mode", mode, minimum=1, maximum=energies.shape[1])
    return energies[:, mode - 1] / energies.sum(axis=1)


def spectral_entropy(energies: np.ndarray) -> np.ndarray:
    """Normalised spectral entropy ``η = S / ln N`` with ``S = -Σ_k e_k ln e_k``, ``e_k = E_k/Σ E``.

    ``η = 0`` when one mode holds all the energy, ``η = 1`` at equipartition.  ``energies`` has
    shape (..., N) with N >= 2 and no negative values.
    """
    e = _check_spectrum(energies)
    total = e.sum(axis=-1, keepdims=True)
    p = np.divide(e, total, out=np.zeros_like(e), where=total > 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        terms = np.where(p > 0, p * np.log(p), 0.0)
    return -terms.sum(axis=-1) / np.log(e.shape[-1])


def effective_mode_number(energies: np.ndarray) -> np.ndarray:
    """``n_eff = exp(S)``: how many modes share the energy (1 .. N)."""
    e = _check_spectrum(energies)
    return np.exp(spectral_entropy(e) * np.log(e.shape[-1]))
