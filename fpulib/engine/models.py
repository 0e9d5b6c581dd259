r"""The paper's models: Eq. 1 (ideal chain), Eq. 2 (symmetric tolerances), Eq. 5 (asymmetric coupling),
and the book's physical control, the bond-disordered chain.

Every model is an :class:`FPUTChain`, the *general tolerant FPUT-α chain* of
:mod:`!fpulib.engine.forces`, with four arrays of component values

``linear`` (``ℓ_i``, N values), ``nonlinear`` (``m_i``, N values), ``bonds`` (``b_j``, N+1 values),
``springs`` (``k_j``, N+1 values, the linear spring constant of bond ``j``; ones but for the control)

and its initial state.  The paper's equations are these choices (fixed ends
``x_0 = x_{N+1} = 0`` throughout):

=====================================  ============  =============  ==============
model                                  ``linear``    ``nonlinear``  ``bonds``
=====================================  ============  =============  ==============
Eq. 1, homogeneous                     1             1              1
Eq. 2, tolerance in both terms         t             t              1
Eq. 2, linear terms only               t             1              1
Eq. 2, nonlinear terms only            1             t              1
Eq. 5, both terms                      t             1              t^a
Eq. 5, linear terms only               t             1              1
Eq. 5, nonlinear terms only            1             1              t^a
=====================================  ============  =============  ==============

The control (:func:`bond_disordered`, ``coupling="bond"`` of :func:`tolerant_chain`, not one of
the paper's :data:`COUPLINGS`) puts the tolerance on the bonds, in both springs of each:
``ℓ = m = 1`` and ``k = b = t^b``, so that bond ``j`` pulls with ``t^b_j (r + α r^2)``.

Choices the paper leaves open, and ours:

* **Eq. 5 needs N+1 bond values** ``t^a_0 .. t^a_N``: the wall bonds
  (``x_0 - x_1`` and ``x_N - x_{N+1}``) get their own tolerance, like every
  other spring.
* **Eq. 5 "linear terms only" is the same model as Eq. 2 "linear terms only"**:
  both put ``t_i`` in the linear terms and leave the nonlinear coupling
  homogeneous.  We build it once and say so in the book.
* **The t_0 and t_{N+1} of Eq. 2** multiply ``x_0 = x_{N+1} = 0`` and so never matter.

Which models conserve energy?  When ``linear == nonlinear`` (=: ``t``) the chain
is Hamiltonian in the coordinates ``y_i = t_i x_i`` with masses ``1/t_i``:

.. math::

    H = \sum_i \frac{t_i \dot x_i^2}{2} + \sum_{j=0}^{N} V_j(y_{j+1} - y_j),
    \qquad V_j(r) = \frac{k_j r^2}{2} + \frac{\alpha b_j r^3}{3}.

That covers Eq. 1, Eq. 2 with tolerance in both terms (a *mass-disordered*
chain), Eq. 5 with tolerance only in the nonlinear term (a bond-disordered
α chain with homogeneous linear springs) and the control (bond-disordered in both
springs, ``V_j(r) = t^b_j (r^2/2 + α r^3/3)``).  Spring constants other than 1 are
accepted only for such Hamiltonian chains (``linear == nonlinear``).  The other variants have a non-symmetric linear coupling matrix or a
nonlinear force that is no gradient: they are **not** conservative, their
energy can grow until a bond escapes over the cubic barrier at ``r = -1/α`` and
the solution diverges; :func:`~fpulib.engine.simulate.simulate` detects and reports that.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from .._limits import PERCENT
from .._validate import MAX_N, check_array, check_choice, check_int, check_n, check_real, check_real_array
from .tolerances import as_generator, draw_values

__all__ = [
    "ALL_COUPLINGS",
    "BOND_COUPLING",
    "COUPLINGS",
    "MAX_N",
    "TERMS",
    "FPUTChain",
    "bond_disordered",
    "eq1_homogeneous",
    "eq2_symmetric",
    "eq3_4_initial_state",
    "eq5_asymmetric",
    "mode_initial_state",
    "tolerant_chain",
]

#: ``"symmetric"`` is Eq. 2, ``"asymmetric"`` is Eq. 5.
COUPLINGS = ("symmetric", "asymmetric")
#: The coupling of the bond-disordered control (:func:`bond_disordered`): not the paper's, so not in :data:`COUPLINGS`.
BOND_COUPLING = "bond"
#: Every coupling :func:`tolerant_chain` builds: the paper's two and the control.
ALL_COUPLINGS = (*COUPLINGS, BOND_COUPLING)
#: Which terms carry the tolerance.
TERMS = ("both", "linear", "nonlinear")


def mode_initial_state(n: int, mode: int = 1, amplitude: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """All energy in homogeneous mode ``mode``: ``x_i = A sin(π i k/(N+1))``, ``ẋ_i = 0``."""
    n = check_n("n", n)
    mode = check_int("mode", mode, minimum=1, maximum=n)
    amplitude = check_real("amplitude", amplitude)
    if amplitude == 0.0:
        raise ValueError("amplitude must be non-zero (a chain at rest stays at rest)")
    return mode_state(n, mode, amplitude)


def mode_state(n: int, mode: int, amplitude: float) -> tuple[np.ndarray, np.ndarray]:
    """:func:`mode_initial_state` of arguments already checked (a :class:`fpulib.ensembles.ensemble.Setting`'s)."""
    i = np.arange(1, n + 1)
    return amplitude * np.sin(np.pi * i * mode / (n + 1)), np.zeros(n)


def eq3_4_initial_state(n: int) -> tuple[np.ndarray, np.ndarray]:
    """The paper's initial condition, Eq. 3 and Eq. 4: ``x_i = sin(π i/(N+1))``, ``ẋ_i = 0``."""
    return mode_initial_state(n, 1, 1.0)


@dataclass(frozen=True, eq=False)
class FPUTChain:
    """A tolerant FPUT-α chain with fixed ends and its initial state.

    Build one with :func:`eq1_homogeneous`, :func:`eq2_symmetric`,
    :func:`eq5_asymmetric`, :func:`bond_disordered` (explicit component values, e.g.
    measured ones) or :func:`tolerant_chain` (a tolerance percent and a seed).  The
    arrays are read-only copies.

    Attributes
    ----------
    n : int
        Number of moving oscillators N (>= 2).
    alpha : float
        Nonlinear coupling strength α.
    linear, nonlinear : ndarray, shape (N,)
        ``ℓ_i`` and ``m_i`` of the general chain (see module docstring).
    bonds : ndarray, shape (N+1,)
        ``b_j``, the Eq. 5 bond tolerances ``t^a_j`` (ones for Eq. 1 and 2).
    x0, v0 : ndarray, shape (N,)
        Initial positions and velocities.
    label : str
        Human-readable description (equation and terms).
    springs : ndarray, shape (N+1,)
        ``k_j``, the linear spring constant of bond ``j`` (``None``: ones, as in all of the
        paper's models; other values only when ``linear == nonlinear``).
    """

    n: int
    alpha: float
    linear: np.ndarray
    nonlinear: np.ndarray
    bonds: np.ndarray
    x0: np.ndarray
    v0: np.ndarray
    label: str = ""
    springs: np.ndarray | None = None

    def __post_init__(self):
        n = check_n("n", self.n)
        object.__setattr__(self, "n", n)
        if not isinstance(self.label, str):
            raise TypeError(f"label must be a str, got {self.label!r}")
        object.__setattr__(self, "alpha", check_real("alpha", self.alpha))
        if self.springs is None:
            object.__setattr__(self, "springs", np.ones(n + 1))
        for name, length, positive in (
            ("linear", n, True),
            ("nonlinear", n, True),
            ("bonds", n + 1, True),
            ("springs", n + 1, True),
            ("x0", n, False),
            ("v0", n, False),
        ):
            arr = check_array(name, getattr(self, name), length=length, positive=positive)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        if self.has_springs and not self.is_conservative:
            raise ValueError(
                "springs other than 1 need linear == nonlinear (a Hamiltonian chain); "
                "the kernels run spring constants only on the conservative path"
            )

    # ------------------------------------------------------------------ physics
    @property
    def is_conservative(self) -> bool:
        """True when the equations of motion are Hamiltonian (``linear == nonlinear``)."""
        return bool(np.array_equal(self.linear, self.nonlinear))

    @property
    def has_springs(self) -> bool:
        """True when some linear spring constant ``k_j`` differs from 1 (the bond-disordered control)."""
        return bool(np.any(self.springs != 1.0))

    @property
    def is_homogeneous(self) -> bool:
        """True for Eq. 1 (all component values exactly 1)."""
        return bool(
            np.all(self.linear == 1.0)
            and np.all(self.nonlinear == 1.0)
            and np.all(self.bonds == 1.0)
            and not self.has_springs
        )

    def bond_stretches(self, x: np.ndarray) -> np.ndarray:
        """Nonlinear bond stretches ``y_{j+1} - y_j`` (``y = m x``, walls at 0), shape (..., N+1)."""
        y = self._states("x", x) * self.nonlinear
        pad = np.zeros((*y.shape[:-1], 1))
        return np.diff(np.concatenate([pad, y, pad], axis=-1), axis=-1)

    def _states(self, name: str, x) -> np.ndarray:
        """``x`` as a float array of shape (..., N) for this chain's N, or an error naming ``name``."""
        x = check_real_array(name, x, min_last=1)
        if x.shape[-1] != self.n:
            raise ValueError(f"{name} must have shape (..., N) with N = {self.n} (this chain), got shape {x.shape}")
        return x

    def hamiltonian(self, x: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The conserved energy ``H`` (module docstring) for states of shape (..., N).

        Raises ``ValueError`` for a non-conservative variant, which has no
        Hamiltonian.
        """
        if not self.is_conservative:
            raise ValueError(
                f"{self.label or 'this chain'} is not conservative (linear != nonlinear tolerances): "
                "it has no Hamiltonian; use fpulib.engine.modes.harmonic_energy for its (non-conserved) energy"
            )
        x, v = self._states("x", x), self._states("v", v)
        if x.shape != v.shape:
            raise ValueError(f"x and v must have the same shape, got {x.shape} and {v.shape}")
        r = self.bond_stretches(x)
        kinetic = 0.5 * np.sum(self.linear * v * v, axis=-1)
        # r * r * r, not r**3: NumPy's float64 power has CPU-specific code (AVX-512), products round the same everywhere
        # 0.5 * k_j * r * r: with k_j = 1 the bits of 0.5 * r * r (0.5 * 1.0 is exact)
        potential = np.sum(0.5 * self.springs * r * r + self.alpha * self.bonds * (r * r * r) / 3.0, axis=-1)
        return kinetic + potential

    @classmethod
    def trusted(cls, n, alpha, linear, nonlinear, bonds, x0, v0, label, springs=None) -> FPUTChain:
        """A chain of values already checked (by a :class:`fpulib.ensembles.ensemble.Setting` and the tolerance
        draw): the same read-only float64 copies as the checked constructor makes, without its checks."""
        chain = object.__new__(cls)
        object.__setattr__(chain, "n", n)
        object.__setattr__(chain, "alpha", alpha)
        object.__setattr__(chain, "label", label)
        arrays = {"linear": linear, "nonlinear": nonlinear, "bonds": bonds, "x0": x0, "v0": v0}
        arrays["springs"] = np.ones(n + 1) if springs is None else springs
        for name, value in arrays.items():
            arr = np.array(value, dtype=np.float64)
            arr.setflags(write=False)
            object.__setattr__(chain, name, arr)
        return chain

    def with_initial_state(self, x0, v0) -> FPUTChain:
        """A copy of this chain with another initial state (arrays of length N)."""
        return dataclasses.replace(self, x0=x0, v0=v0)

    def __repr__(self) -> str:  # short, arrays summarised
        spread = max(
            float(np.max(np.abs(self.linear - 1.0))),
            float(np.max(np.abs(self.nonlinear - 1.0))),
            float(np.max(np.abs(self.bonds - 1.0))),
            float(np.max(np.abs(self.springs - 1.0))),
        )
        return f"FPUTChain(n={self.n}, alpha={self.alpha}, label={self.label!r}, max|t-1|={spread:.3g})"


def _initial(n: int, x0, v0) -> tuple[np.ndarray, np.ndarray]:
    if x0 is None and v0 is None:
        return eq3_4_initial_state(n)
    if x0 is None:
        x0 = eq3_4_initial_state(n)[0]
    if v0 is None:
        v0 = np.zeros(n)
    return x0, v0


def eq1_homogeneous(n: int, alpha: float = 0.25, *, x0=None, v0=None) -> FPUTChain:
    """Eq. 1, the ideal FPUT-α chain ``ẍ_i = x_{i+1} + x_{i-1} - 2x_i + α[(x_{i+1}-x_i)^2 - (x_i-x_{i-1})^2]``.

    The initial state defaults to the paper's Eq. 3–4 (use
    :func:`mode_initial_state` for energy in another mode).
    """
    n = check_n("n", n)
    x0, v0 = _initial(n, x0, v0)
    return FPUTChain(n, alpha, np.ones(n), np.ones(n), np.ones(n + 1), x0, v0, "Eq. 1 (homogeneous)")


def eq2_symmetric(n: int, alpha: float = 0.25, *, linear=None, nonlinear=None, x0=None, v0=None) -> FPUTChain:
    """Eq. 2, symmetric tolerances ``ẍ_i = t_{i+1}x_{i+1} + t_{i-1}x_{i-1} - 2t_i x_i + α[(t_{i+1}x_{i+1} - t_i x_i)^2 - (t_i x_i - t_{i-1}x_{i-1})^2]``.

    ``linear`` are the ``t_i`` of the linear terms and ``nonlinear`` those inside
    the nonlinear term (N values each; ``None`` means exact ones).  Pass the
    same array to both for the paper's Eq. 2 proper (the mass-disordered
    chain); pass one of them for tolerance in that term only.
    """
    n = check_n("n", n)
    lin = np.ones(n) if linear is None else check_array("linear", linear, length=n, positive=True)
    nl = np.ones(n) if nonlinear is None else check_array("nonlinear", nonlinear, length=n, positive=True)
    which = {(True, True): "both terms", (True, False): "linear terms", (False, True): "nonlinear terms"}
    terms = which.get((linear is not None, nonlinear is not None), "no tolerance")
    x0, v0 = _initial(n, x0, v0)
    return FPUTChain(n, alpha, lin, nl, np.ones(n + 1), x0, v0, f"Eq. 2, tolerance in {terms}")


def eq5_asymmetric(n: int, alpha: float = 0.25, *, linear=None, bonds=None, x0=None, v0=None) -> FPUTChain:
    """Eq. 5, asymmetric coupling ``ẍ_i = t_{i+1}x_{i+1} + t_{i-1}x_{i-1} - 2t_i x_i + α[t^a_i (x_{i+1}-x_i)^2 - t^a_{i-1}(x_i - x_{i-1})^2]``.

    ``linear`` are the N site values ``t_i``; ``bonds`` the N+1 bond values
    ``t^a_0 .. t^a_N`` (``t^a_j`` multiplies ``(x_{j+1} - x_j)^2``, the wall
    bonds included).  ``None`` means exact ones.
    """
    n = check_n("n", n)
    lin = np.ones(n) if linear is None else check_array("linear", linear, length=n, positive=True)
    b = np.ones(n + 1) if bonds is None else check_array("bonds", bonds, length=n + 1, positive=True)
    which = {(True, True): "both terms", (True, False): "linear terms", (False, True): "nonlinear terms"}
    terms = which.get((linear is not None, bonds is not None), "no tolerance")
    x0, v0 = _initial(n, x0, v0)
    return FPUTChain(n, alpha, lin, np.ones(n), b, x0, v0, f"Eq. 5, tolerance in {terms}")


def bond_disordered(n: int, alpha: float = 0.25, *, bonds=None, x0=None, v0=None) -> FPUTChain:
    """The bond-disordered control: tolerance ``t^b_j`` on each bond, in both of its springs.

    ``ẍ_i = t^b_i F(x_{i+1} - x_i) - t^b_{i-1} F(x_i - x_{i-1})`` with ``F(r) = r + α r^2``: bond ``j``
    (``x_{j+1} - x_j``, the wall bonds included, N+1 values ``t^b_0 .. t^b_N``) is one part whose
    stiffness scales both its linear and its nonlinear spring.  Hamiltonian, with
    ``H = Σ_i ẋ_i²/2 + Σ_j t^b_j (r_j²/2 + α r_j³/3)``, ``r_j = x_{j+1} - x_j``.  ``None`` means
    exact ones (Eq. 1).  Not one of the paper's models: the book's physical control.
    """
    n = check_n("n", n)
    b = np.ones(n + 1) if bonds is None else check_array("bonds", bonds, length=n + 1, positive=True)
    terms = "both springs" if bonds is not None else "no tolerance"
    x0, v0 = _initial(n, x0, v0)
    return FPUTChain(n, alpha, np.ones(n), np.ones(n), b, x0, v0, f"bond-disordered, tolerance in {terms}", springs=b)


def tolerant_chain(
    n: int,
    alpha: float = 0.25,
    percent: float = 1.0,
    *,
    terms: str = "both",
    coupling: str = "symmetric",
    seed,
    x0=None,
    v0=None,
) -> FPUTChain:
    """A chain whose component values are drawn for a ``±percent %`` tolerance.

    ``coupling="symmetric"`` builds Eq. 2, ``"asymmetric"`` builds Eq. 5, ``"bond"``
    (:data:`BOND_COUPLING`) the control of :func:`bond_disordered`, whose ``terms`` put the
    N+1 bond values ``t^b_j`` in both springs of each bond (``"both"``, :func:`bond_disordered`),
    in the linear springs only (``k = t^b``, ``b = 1``) or in the nonlinear ones only (``b = t^b``,
    the Eq. 5 nonlinear-only model); all three are Hamiltonian.
    ``terms`` is ``"both"``, ``"linear"`` or ``"nonlinear"``.  The draws come
    from :func:`fpulib.engine.tolerances.draw_tolerances` with the explicit ``seed``
    (int, ``SeedSequence`` or ``Generator``): first the N site values ``t_i``
    (when the model has any), then the N+1 bond values ``t^a_j`` (Eq. 5 only).
    Eq. 2 with ``terms="both"`` uses the *same* ``t_i`` in both terms, as the
    paper's Eq. 2 is written.
    """
    n = check_n("n", n)
    alpha = check_real("alpha", alpha)
    percent = PERCENT.check(percent)
    terms = check_choice("terms", terms, TERMS)
    coupling = check_choice("coupling", coupling, ALL_COUPLINGS)
    x0 = None if x0 is None else check_array("x0", x0, length=n)
    v0 = None if v0 is None else check_array("v0", v0, length=n)
    x0, v0 = _initial(n, x0, v0)
    return drawn_chain(n, alpha, percent, terms, coupling, as_generator(seed), x0, v0)


def drawn_chain(n, alpha, percent, terms, coupling, rng, x0, v0) -> FPUTChain:
    """:func:`tolerant_chain` of arguments already checked (a :class:`fpulib.ensembles.ensemble.Setting`'s, a
    ``Generator``, the initial state): the same draws and the same chain, without the checks."""
    ones = np.ones(n + 1)
    springs = None
    which = {"both": "both terms", "linear": "linear terms", "nonlinear": "nonlinear terms"}[terms]
    if coupling == "symmetric":
        t = draw_values(n, percent, rng)
        lin = t if terms in ("both", "linear") else np.ones(n)
        nl = t if terms in ("both", "nonlinear") else np.ones(n)
        bonds, label = ones, f"Eq. 2, tolerance in {which}"
    elif coupling == "asymmetric":
        lin = draw_values(n, percent, rng) if terms in ("both", "linear") else np.ones(n)
        bonds = draw_values(n + 1, percent, rng) if terms in ("both", "nonlinear") else ones
        nl, label = np.ones(n), f"Eq. 5, tolerance in {which}"
    else:
        t = draw_values(n + 1, percent, rng)
        lin, nl = np.ones(n), np.ones(n)
        if terms == "both":
            bonds, springs, label = t, t, "bond-disordered, tolerance in both springs"
        else:
            springs, bonds = (t, ones) if terms == "linear" else (ones, t)
            label = f"bond-disordered, tolerance in {terms} springs"
    return FPUTChain.trusted(n, alpha, lin, nl, bonds, x0, v0, f"{label}, ±{percent:g} %", springs=springs)
