"""Manufacturing-tolerance draws, exactly as in the paper's *Method* section.

For a tolerance of ``±τ %`` each component value ``t_i`` is drawn from a
Gaussian with mean 1 and standard deviation ``σ = τ / 300`` (i.e. ``1/3 × 0.01 τ``,
so that ``±3σ`` spans ``[1 - τ/100, 1 + τ/100]``).  Values that fall outside that
interval are set to the nearest edge ("floored to the corresponding edge").

Choices the paper leaves open, and what we do:

* **Random generator.**  NumPy's ``Generator`` (PCG64) with
  ``standard_normal``; every draw comes from an explicit seed or generator.
* **Order of draws.**  When one model needs several arrays (Eq. 5 with
  tolerance in both terms needs ``t_i`` for the N sites *and* ``t^a_j`` for the
  N+1 bonds) they are drawn from the same generator in that order: sites first,
  then bonds.
* **Clipping, not redrawing.**  The paper says outliers are "floored" to the
  edge; we clip (``np.clip``), which puts about 0.27 % of the values exactly on
  an edge.  We do not redraw.
"""

from __future__ import annotations

import numpy as np

from .. import _limits
from .._limits import PERCENT
from .._validate import MAX_N, check_int, check_seed

__all__ = ["MAX_PERCENT", "as_generator", "draw_tolerances", "tolerance_sigma"]

#: Tolerances must satisfy ``0 <= percent < MAX_PERCENT`` (100 % would allow zero stiffness); defined once, in
#: ``fpulib._limits``.
MAX_PERCENT = _limits.MAX_PERCENT


def tolerance_sigma(percent: float) -> float:
    """Standard deviation ``σ = τ/300`` of the Gaussian for a ``±τ %`` tolerance."""
    return PERCENT.check(percent) / 300.0


def as_generator(seed) -> np.random.Generator:
    """Turn an explicit seed (int, ``SeedSequence`` or ``Generator``) into a ``Generator``.

    ``None`` is refused on purpose: every random draw in this project comes from
    an explicit seed, so that results are reproducible.
    """
    if isinstance(seed, np.random.Generator):
        return seed
    if isinstance(seed, np.random.SeedSequence):
        return np.random.default_rng(seed)
    if seed is None:
        raise ValueError("seed must be given explicitly (an int >= 0, a SeedSequence or a Generator); got None")
    seed = check_seed(seed)
    return np.random.default_rng(seed)


def draw_tolerances(n: int, percent: float, rng) -> np.ndarray:
    """Draw ``n`` component values for a ``±percent %`` tolerance.

    Parameters
    ----------
    n : int
        How many values (``N`` for the sites of Eq. 2, ``N + 1`` for the bonds
        of Eq. 5), ``1 <= n <= MAX_N + 1`` (:data:`fpulib.engine.models.MAX_N`).
    percent : float
        The tolerance ``τ`` in percent, ``0 <= τ < 100``.  ``τ = 0`` returns
        exact ones without consuming random numbers.
    rng : int, numpy.random.SeedSequence or numpy.random.Generator
        Explicit seed or generator.  A generator is advanced in place.

    Returns
    -------
    numpy.ndarray
        ``n`` values ``t_i ~ N(1, (τ/300)^2)`` clipped to ``[1 - τ/100, 1 + τ/100]``.
    """
    n = check_int("n", n, minimum=1, maximum=MAX_N + 1)  # N + 1 bonds of the largest chain
    return draw_values(n, PERCENT.check(percent), as_generator(rng))


def draw_values(n: int, percent: float, gen: np.random.Generator) -> np.ndarray:
    """:func:`draw_tolerances` of arguments already checked (``percent`` by :data:`!fpulib._limits.PERCENT`)."""
    sigma = percent / 300.0
    if sigma == 0.0:
        return np.ones(n)
    half_width = percent / 100.0
    values = 1.0 + sigma * gen.standard_normal(n)
    return np.clip(values, 1.0 - half_width, 1.0 + half_width)
