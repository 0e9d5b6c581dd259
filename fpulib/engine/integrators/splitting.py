"""Fixed-step symplectic splitting integrators for ``ẍ = F(x)``, compiled with numba.

A splitting method advances one step ``h`` by alternating *drifts*
``x ← x + a_j h v`` and *kicks* ``v ← v + b_j h F(x)``.  For a Hamiltonian
``H = T(v) + V(x)`` (which covers the mass-disordered Eq. 2 in the coordinates
``y = t x``, see :mod:`fpulib.engine.models`) each sub-flow is exact and symplectic,
so the method is symplectic and its energy error stays bounded, ``O(h^p)``,
over exponentially long times.  For the non-conservative variants the same
compositions keep their classical order ``p`` (the order conditions of a
composition hold for any pair of vector fields), which the tests check against
DOP853.

The force of the last kick of a step is reused by the first kick of the next
step whenever no drift stands between them ("first same as last"), so a
method with ``s`` non-zero kicks costs ``s`` (BAB methods: ``s - 1``) force
evaluations per step.

Schemes (coefficients from the cited papers, checked for order in the tests):

* ``leapfrog``: Störmer–Verlet, order 2, 1 force evaluation per step.
* ``yoshida4``: Yoshida (1990) triple jump, order 4, 3 evaluations.
* ``bm4``: Blanes & Moan (2002) SRKN₆ᵇ, order 4, 6 evaluations, optimised error constants.
* ``bm6``: Blanes & Moan (2002) SRKN₁₁ᵇ, order 6, 11 evaluations.
* ``aba864``: Blanes, Casas, Farrés, Laskar, Makazaga & Murua (2013) ABA(8,6,4), 7 evaluations.
  It is built for a split "integrable part + small perturbation"; with the
  kinetic/potential split used here it behaves as a plain 4th-order method
  (about 1e4 times the error of ``bm6`` at the same step, see the benchmarks).

The default scheme and step are chosen by the work–precision benchmark
(``benchmarks/run_benchmarks.py``): ``bm6`` at step 0.5 has the smallest
error per unit of work of all the schemes (3e-9 of the energy on E_1..E_4 over
1.2 T_R for N = 64; its time: ``benchmarks/results.md``), and the step 0.5 rather than 1.0 keeps the
Hamiltonian of the ±10 % mass-disordered chain to 1e-7 (at step 1.0 it drifts
to ~6e-6, because the disorder puts energy into the fastest modes).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numba as nb
import numpy as np
from numba.core import types
from numba.extending import intrinsic

from ..forces import (
    bond_force,
    bond_force_general,
    bond_force_spring,
    bond_forces_y_conservative,
    bond_forces_y_general,
    bond_forces_y_springs,
    past_barrier,
)
from ..status import Status, diverged
from .raw import RawRun

__all__ = [
    "DEFAULT_DT",
    "DEFAULT_SCHEME",
    "LANES",
    "LANES_BY_ISA",
    "OTHER_LANES",
    "SCHEMES",
    "ChainParams",
    "Control",
    "LaneState",
    "Outputs",
    "SplittingScheme",
    "StepProgram",
    "integrate_batch_kernel",
    "integrate_kernel",
    "integrate_splitting",
    "integrate_splitting_batch",
    "lanes_for",
    "target_features",
]

# The statuses the compiled kernel returns, as plain ints (numba freezes globals at compile time).
_OK, _BARRIER, _NONFINITE, _INTERRUPTED = (
    int(Status.OK),
    int(Status.BARRIER),
    int(Status.NONFINITE),
    int(Status.INTERRUPTED),
)


@dataclass(frozen=True)
class SplittingScheme:
    """A symmetric splitting method as a list of (drift ``a_j``, kick ``b_j``) pairs done in order."""

    name: str
    order: int
    drifts: tuple[float, ...]
    kicks: tuple[float, ...]
    reference: str

    @property
    def force_evaluations(self) -> int:
        """Force evaluations per step once the first-same-as-last reuse is counted."""
        n = sum(1 for b in self.kicks if b != 0.0)
        return n - 1 if self.drifts[0] == 0.0 else n


def _bab(drifts, kicks):
    """BAB form: kick b_1, drift a_1, kick b_2, ..., drift a_{s-1}, kick b_s."""
    assert len(kicks) == len(drifts) + 1
    return (0.0, *drifts), tuple(kicks)


def _leapfrog():
    return _bab([1.0], [0.5, 0.5])


def _yoshida4():
    w1 = 1.0 / (2.0 - 2.0 ** (1.0 / 3.0))
    w0 = -(2.0 ** (1.0 / 3.0)) * w1
    return _bab([w1, w0, w1], [w1 / 2, (w0 + w1) / 2, (w0 + w1) / 2, w1 / 2])


def _bm4():
    b1, b2, b3 = 0.0829844064174052, 0.396309801498368, -0.0390563049223486
    a1, a2 = 0.245298957184271, 0.604872665711080
    a3 = 0.5 - (a1 + a2)
    b4 = 1.0 - 2.0 * (b1 + b2 + b3)
    return _bab([a1, a2, a3, a3, a2, a1], [b1, b2, b3, b4, b3, b2, b1])


def _bm6():
    b = [0.0414649985182624, 0.198128671918067, -0.0400061921041533, 0.0752539843015807, -0.0115113874206879]
    b6 = 0.5 - sum(b)
    a = [0.123229775946271, 0.290553797799558, -0.127049212625417, -0.246331761062075, 0.357208872795928]
    a6 = 1.0 - 2.0 * sum(a)
    return _bab([*a, a6, *a[::-1]], [*b, b6, b6, *b[::-1]])


def _aba864():
    a = [
        0.0711334264982231177779387300061549964174,
        0.241153427956640098736487795326289649618,
        0.521411761772814789212136078067994229991,
        -0.333698616227678005726562603400438876027,
    ]
    b = [
        0.183083687472197221961703757166430291072,
        0.310782859898574869507522291054262796375,
        -0.0265646185119588006972121379164987592663,
    ]
    b4 = 1.0 - 2.0 * sum(b)
    kicks = (*b, b4, *b[::-1], 0.0)
    drifts = (*a, *a[::-1])
    return drifts, kicks


def _scheme(name, order, builder, reference):
    drifts, kicks = builder()
    return SplittingScheme(name, order, tuple(drifts), tuple(kicks), reference)


SCHEMES: dict[str, SplittingScheme] = {
    s.name: s
    for s in (
        _scheme("leapfrog", 2, _leapfrog, "Störmer–Verlet"),
        _scheme("yoshida4", 4, _yoshida4, "Yoshida, Phys. Lett. A 150, 262 (1990)"),
        _scheme("bm4", 4, _bm4, "Blanes & Moan, J. Comput. Appl. Math. 142, 313 (2002), SRKN6b"),
        _scheme("bm6", 6, _bm6, "Blanes & Moan, J. Comput. Appl. Math. 142, 313 (2002), SRKN11b"),
        _scheme("aba864", 4, _aba864, "Blanes et al., Appl. Numer. Math. 68, 58 (2013), ABA(8,6,4)"),
    )
}

#: Default scheme and step, chosen by the work–precision benchmark (benchmarks/results.md, section (a)).
DEFAULT_SCHEME = "bm6"
DEFAULT_DT = 0.5


def interval_program(scheme: SplittingScheme, steps: int) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
    """Compile ``steps`` steps of ``scheme`` into one sample interval's program.

    The drifts and kicks of consecutive steps are concatenated and merged where
    two of a kind meet (the first-same-as-last reuse), then written as a leading
    drift and a list of (kick ``b_p``, following drift ``a_p``) pairs, so that the
    compiled kernel does one force evaluation and one fused kick-drift loop per
    pair.  ``check[p]`` marks the pair in which a step ends (the barrier test runs there).
    Coefficients are in units of the step ``h``.
    """
    ops: list[list] = []  # [kind, coefficient, ends_a_step]
    for _ in range(steps):
        for a, b in zip(scheme.drifts, scheme.kicks, strict=True):
            for kind, c in (("d", a), ("k", b)):
                if c == 0.0:
                    continue
                if ops and ops[-1][0] == kind:
                    ops[-1][1] += c
                else:
                    ops.append([kind, c, False])
        ops[-1][2] = True
    lead = 0.0
    if ops[0][0] == "d":
        lead = ops.pop(0)[1]
    kicks, drifts, check = [], [], []
    for kind, c, ends in ops:
        if kind == "k":
            kicks.append(c)
            drifts.append(0.0)
            check.append(ends)
        else:
            drifts[-1] = c
            check[-1] = check[-1] or ends
    return lead, np.array(kicks), np.array(drifts), np.array(check, dtype=np.bool_)


#: Padding, in doubles, on both sides of every array the kernel touches in its inner loops: 128
#: bytes, two cache lines.  The ensemble runs draws in threads of one process; without it a
#: thread's state could share a cache line with another thread's data (NumPy hands small freed
#: blocks from one thread to another), and every write would then evict the line from the other
#: core ("false sharing"), which slows the threaded ensemble and makes its time erratic (``benchmarks/``,
#: section c, and ``benchmarks/HISTORY.md``).
_PAD = 16


@intrinsic
def _load_flag(typingctx, flag):
    """``flag[0]`` of a uint8 array as an atomic (acquire) load.

    A plain ``flag[0]`` in the step loop is loop-invariant to the compiler, which then reads it
    once before the loop: a stop set by another thread would never be seen.  An atomic load is
    read every time (on x86 it is the same single ``mov``); it reads only, so the arithmetic of
    the run is untouched.
    """
    sig = types.uint8(flag)

    def codegen(context, builder, signature, args):
        ary = context.make_array(signature.args[0])(context, builder, args[0])
        return builder.load_atomic(ary.data, "acquire", 1)

    return sig, codegen


@nb.njit(cache=True, nogil=True, inline="always")
def _private(n, dtype):
    """A zeroed array of ``n`` items with no other data within ``_PAD`` items of it, starting on a
    64-byte boundary (one cache line, one AVX-512 register).

    numba aligns its arrays to 32 bytes only; the kernels' 512-bit loads and stores (:func:`_wide_vectors`)
    that straddle two cache lines cost about twice as much.  Where an array starts does not change
    any arithmetic.
    """
    base = np.zeros(n + 2 * _PAD + 64, dtype)  # 64 items of slack: at least one cache line for any dtype
    skip = ((64 - (np.int64(base.ctypes.data) & 63)) & 63) // base.itemsize
    return base[_PAD + skip : _PAD + skip + n]


@nb.njit(cache=True, nogil=True, inline="always")
def _private_copy(a):
    """A copy of the 1-d array ``a`` in memory of its own (:func:`_private`)."""
    out = _private(a.shape[0], a.dtype)
    out[:] = a
    return out


@nb.njit(cache=True, nogil=True, inline="always")
def _distinct_kicks(kicks):
    """``(distinct, kick_row)``: the distinct kick coefficients in order of appearance and the row of each pair.

    A scan (``np.unique`` would lengthen the compile); both kernels use it.
    """
    pairs = kicks.shape[0]
    distinct = np.empty(pairs)
    kick_row = _private(pairs, np.int64)
    n_distinct = 0
    for p in range(pairs):
        c = 0
        while c < n_distinct and distinct[c] != kicks[p]:
            c += 1
        if c == n_distinct:
            distinct[c] = kicks[p]
            n_distinct += 1
        kick_row[p] = c
    return distinct[:n_distinct], kick_row


@intrinsic
def _wide_vectors(typingctx):
    """Let LLVM use 512-bit vectors in the function that calls this (no code of its own).

    LLVM's x86 back end prefers 256-bit vectors on AVX-512 CPUs by default; the function
    attribute ``"prefer-vector-width"="512"`` lifts that for the caller only.  Vectorising
    across lanes (the batch kernel) or across sites (the scalar kernel's loops, whose only
    carried value is the left neighbour, a first-order recurrence LLVM moves with a shuffle)
    does not reorder anyone's arithmetic, so the numbers are unchanged.
    """
    sig = types.none()

    def codegen(context, builder, signature, args):
        # llvmlite checks attribute names against LLVM's keyword list; a string attribute goes in as is
        set.add(builder.function.attributes, '"prefer-vector-width"="512"')
        return context.get_dummy_value()

    return sig, codegen


@nb.njit(cache=True, nogil=True, boundscheck=False)
def _bond_forces(y, ratio, alpha_bonds, conservative, g, springs=None):
    """The bond forces ``g`` of ``y`` (:mod:`fpulib.engine.forces`), the fast form when ``conservative``.

    ``springs`` (the spring constants ``k_j``, only with ``conservative``) selects
    :func:`~fpulib.engine.forces.bond_forces_y_springs`; ``None`` is pruned when compiled.
    """
    if springs is not None:
        bond_forces_y_springs(y, springs, alpha_bonds, g)
    elif conservative:
        bond_forces_y_conservative(y, alpha_bonds, g)
    else:
        bond_forces_y_general(y, ratio, alpha_bonds, g)


@nb.njit(cache=True, nogil=True, boundscheck=False)
def _interval_pairs(
    y, w, g, ratio, alpha_bonds, conservative, kick_mass, kick_row, drift_h, check, stop, springs=None, barrier=None
):
    """The (kick, drift) pairs of one sample interval of :func:`integrate_kernel`, in place on ``y, w, g``.

    Pair ``p`` kicks with row ``kick_row[p]`` of ``kick_mass`` and drifts by ``drift_h[p]`` (``a_p h``,
    tabled by the kernel with the rounding of the loop).  Returns ``(status, pairs_done)``: OK after
    all pairs, or BARRIER / INTERRUPTED at the end of the step in which the run stopped (the pairs
    up to and including that one counted).

    A function of its own so that the compiler keeps the pointers of the hot loop in registers
    (inside the whole kernel it reloaded them from the stack for every pair); called once per
    sample interval, hundreds of pairs.

    ``springs`` (``k_j``, with ``conservative``) runs the loop of the chains with spring constants,
    whose barrier test takes ``barrier`` (``α b_j / k_j``) instead of ``alpha_bonds``; both ``None``
    (every other chain) is pruned when compiled, so that those run the code they always ran.
    """
    _wide_vectors()
    n = y.shape[0]
    pairs = kick_row.shape[0]
    for p in range(pairs):
        kick = kick_mass[kick_row[p]]
        a = drift_h[p]
        if a == 0.0:
            for i in range(n):
                w[i] += kick[i] * (g[i + 1] - g[i])
        elif springs is not None:
            left = 0.0  # the wall
            for i in range(n):
                w[i] += kick[i] * (g[i + 1] - g[i])
                yi = y[i] + a * w[i]
                y[i] = yi
                g[i] = bond_force_spring(yi - left, springs[i], alpha_bonds[i])
                left = yi
            g[n] = bond_force_spring(-left, springs[n], alpha_bonds[n])
        elif conservative:
            left = 0.0  # the wall
            for i in range(n):
                w[i] += kick[i] * (g[i + 1] - g[i])
                yi = y[i] + a * w[i]
                y[i] = yi
                g[i] = bond_force(yi - left, alpha_bonds[i])
                left = yi
            g[n] = bond_force(-left, alpha_bonds[n])
        else:
            left = 0.0
            u_left = 0.0
            for i in range(n):
                w[i] += kick[i] * (g[i + 1] - g[i])
                yi = y[i] + a * w[i]
                y[i] = yi
                u = ratio[i] * yi
                g[i] = bond_force_general(u - u_left, yi - left, alpha_bonds[i])
                left = yi
                u_left = u
            g[n] = bond_force_general(-u_left, -left, alpha_bonds[n])
        if check[p]:
            if barrier is None:
                if past_barrier(y, alpha_bonds):
                    return _BARRIER, p + 1
            elif past_barrier(y, barrier):
                return _BARRIER, p + 1
            if _load_flag(stop) != 0:
                return _INTERRUPTED, p + 1
    return _OK, pairs


@nb.njit(cache=True, nogil=True, boundscheck=False)
def _spring_inputs(alpha_bonds, springs):
    """``(springs, barrier)``: a private copy of the spring constants ``k_j`` and the barrier
    coefficients ``α b_j / k_j`` (``alpha_bonds`` holds ``α b_j``), or ``(None, None)`` without springs."""
    if springs is None:
        return None, None
    k = _private_copy(springs)
    barrier = _private(k.shape[0], np.float64)
    for j in range(k.shape[0]):
        barrier[j] = alpha_bonds[j] / k[j]
    return k, barrier


@nb.njit(cache=True, nogil=True, boundscheck=False)
def _past(y, alpha_bonds, barrier):
    """:func:`~fpulib.engine.forces.past_barrier` with ``barrier`` (``α b_j / k_j``) when given, else ``alpha_bonds``."""
    if barrier is None:
        return past_barrier(y, alpha_bonds)
    return past_barrier(y, barrier)


@nb.njit(cache=True, nogil=True, boundscheck=False)
def _barrier_coefficients(alpha_bonds, springs):
    """What the barrier test multiplies the stretches by: ``alpha_bonds`` (``α b_j``) without springs,
    else a new array of ``α b_j / k_j``."""
    if springs is None:
        return alpha_bonds
    coef = _private(alpha_bonds.shape[0], np.float64)
    for j in range(alpha_bonds.shape[0]):
        coef[j] = alpha_bonds[j] / springs[j]
    return coef


# The arguments of the kernels (:func:`integrate_kernel`, one chain, and :func:`integrate_batch_kernel`,
# L chains in lanes), as records numba compiles: named tuples, typed field by field and unpacked in
# the kernels at no cost.  Arrays are flat, lanes innermost: item ``i L + b`` is site (or bond) ``i``
# of lane ``b``; the scalar kernel is the case ``L = 1``.


class LaneState(NamedTuple):
    """Where the lanes start, in the kernels' coordinates ``y = m x``, ``w = m v`` (read only).

    ``y0``, ``w0``: ``N L`` floats each, item ``i L + b`` site ``i`` of lane ``b``.
    """

    y0: np.ndarray
    w0: np.ndarray


class ChainParams(NamedTuple):
    """The chains of the lanes: :func:`_kernel_inputs` of each, interleaved lanes innermost.

    ``mass``: ``m_i``, ``N L`` floats; ``ratio``: ``ℓ_i / m_i``, ``N L`` floats (unused when
    ``conservative``); ``bonds``: ``b_j``, ``(N + 1) L`` floats; ``alpha``: ``α``, a float shared by
    the lanes; ``conservative``: whether every lane is Hamiltonian (a bool: the fast force loop);
    ``springs``: ``None``, or the spring constants ``k_j`` laid out as ``bonds`` (only with
    ``conservative``; :func:`~fpulib.engine.forces.bond_force_spring`).
    """

    mass: np.ndarray
    ratio: np.ndarray
    bonds: np.ndarray
    alpha: float
    conservative: bool
    springs: np.ndarray | None = None


class StepProgram(NamedTuple):
    """The steps, shared by the lanes: ``h``, the step (a float); ``program``, the
    :func:`interval_program` ``(lead, kicks, drifts, check)`` of one sample interval; ``n_samples``,
    the number of samples (an int; sample 0 is the initial state)."""

    h: float
    program: tuple
    n_samples: int


class Outputs(NamedTuple):
    """What the kernels sample and where they write it; they write rows ``1..`` only (row 0, the
    initial state, is the caller's).

    ``proj``: the :func:`_projection` ``(N + 1, M)``, the sine vectors of the ``M`` kept modes, then
    their ``ω²``; ``out_e``: the mode energies, ``(n_samples, M)`` (scalar kernel, ``M >= 0``) or
    ``(n_samples, M, L)`` (batch kernel, ``M >= 1``); ``out_total``: the harmonic energy,
    ``(n_samples,)`` or ``(n_samples, L)`` (no rows when ``M == 0``); ``out_x``, ``out_v``: the states
    ``x``, ``v`` at the samples, ``(n_samples, N)`` or no rows to keep none (scalar kernel only;
    ``None`` for the batch kernel, which ignores them).
    """

    proj: np.ndarray
    out_e: np.ndarray
    out_total: np.ndarray
    out_x: np.ndarray | None = None
    out_v: np.ndarray | None = None


class Control(NamedTuple):
    """``stop``: the uint8 flag of a :class:`fpulib._interrupt.StopToken` (one item, only read);
    ``lanes``: the lane indices ``(0, 1, …, L - 1)``, a tuple whose length is the lane count ``L``,
    known to numba at compile time (:meth:`for_lanes` builds it; the scalar kernel has one lane)."""

    stop: np.ndarray
    lanes: tuple

    @classmethod
    def for_lanes(cls, lanes: int, stop: np.ndarray) -> Control:
        """The control of ``lanes`` lanes (an int >= 1) polling the flag ``stop``."""
        if isinstance(lanes, bool) or not isinstance(lanes, int | np.integer) or lanes < 1:
            raise ValueError(f"lanes must be an int >= 1, got {lanes!r}")
        return cls(stop, tuple(range(int(lanes))))


@nb.njit(cache=True, nogil=True, boundscheck=False)
def integrate_kernel(state, chains, steps, outputs, control):
    """Advance ``(y, w) = (m x, m v)`` from ``(y0, w0)`` through ``n_samples - 1`` sample intervals.

    The arguments are the records :class:`LaneState`, :class:`ChainParams`, :class:`StepProgram`,
    :class:`Outputs` and :class:`Control` of one chain (one lane: ``L = 1``; their fields are
    documented there).  ``chains.springs`` is ``None`` or an array, and the two compile two
    kernels: the kernel hands it to helpers only, which numba prunes when it is ``None``.

    The kernel works on private, padded copies (:data:`_PAD`) of everything its
    inner loops read or write; ``y0`` and ``w0`` are not modified.

    Each interval runs ``program = (lead, kicks, drifts, check)`` of
    :func:`interval_program`.  Invariant: ``g`` holds the bond forces of the
    current ``y``.  Per pair one pass over the sites does the kick
    ``w_i += b h m_i (g_{i+1} - g_i)``, the drift ``y_i += a h w_i`` and the new
    force ``g_i`` of the bond to the left of site ``i`` (whose two ends are both
    drifted by then: the new ``y`` of the left neighbour is carried in
    ``left``).  Fusing the force pass into the drift loop, instead of a
    second loop over the bonds, makes the kernel faster (the fused and two-pass
    rows of ``benchmarks/results.md``); each ``g_i`` is computed with the same operations as in
    :mod:`fpulib.engine.forces`, so the numbers are bit-identical to the two-pass form.
    The products ``α b_j`` and ``b h m_i`` (one row per distinct kick
    coefficient ``b``) are tabled once, with the same roundings as in the loop.

    At each sample ``s >= 1`` the state ``x = y/m``, ``v = w/m`` is written into
    ``out_x[s]``/``out_v[s]`` when those have rows, and the energies of the
    modes in the columns of ``proj`` into ``out_e[s]`` when ``M > 0``:
    ``proj[:N, k]`` is the sine vector of mode k+1 (so ``x @ proj[:N, k] = Q``)
    and ``proj[N, k]`` is its ``ω²``; then ``out_total[s]`` gets the harmonic
    energy ``Σ_k E_k = Σ v²/2 + Σ (x_{i+1} - x_i)²/2`` (walls at 0).  Returns
    ``(status, samples_written, pairs_done)``; ``pairs_done`` counts kicks,
    each of which uses one evaluation of the force field.

    With ``springs`` (not ``None``) the kernel runs the bond force ``k_j r + α b_j r^2`` of
    :func:`~fpulib.engine.forces.bond_force_spring`, with the barrier at ``α b_j r / k_j = -1``.

    Stops (:class:`fpulib.engine.status.Status`): BARRIER when a bond is past the barrier, at
    ``t = 0`` (then ``pairs_done == 0``) or at the end of a step; NONFINITE when a sample's
    state, mode energies or total is not finite (that sample is not counted as written);
    INTERRUPTED when ``stop[0] != 0`` (a :class:`fpulib._interrupt.StopToken`) at the end of a
    step, keeping the samples before it.  The stop flag is only read, so it does not change
    the arithmetic.
    """
    _wide_vectors()
    y0, w0 = state
    mass, ratio, bonds, alpha, conservative, springs = chains
    h, program, n_samples = steps
    proj, out_e, out_total, out_x, out_v = outputs
    stop = control.stop
    lead, kicks, drifts, check = program
    n = y0.shape[0]
    store_states = out_x.shape[0] > 0
    n_modes = out_e.shape[1]
    pairs = kicks.shape[0]
    y = _private_copy(y0)
    w = _private_copy(w0)
    ratio = _private_copy(ratio)
    drift_h = _private(pairs, np.float64)
    for p in range(pairs):
        drift_h[p] = drifts[p] * h
    check = _private_copy(check)
    alpha_bonds = _private(n + 1, np.float64)
    for j in range(n + 1):
        alpha_bonds[j] = alpha * bonds[j]
    distinct, kick_row = _distinct_kicks(kicks)
    kick_mass = _private(distinct.shape[0] * n, np.float64).reshape((distinct.shape[0], n))
    for c in range(distinct.shape[0]):
        for i in range(n):
            kick_mass[c, i] = distinct[c] * h * mass[i]
    g = _private(n + 1, np.float64)
    x = _private(n, np.float64)
    v = _private(n, np.float64)
    a0 = lead * h
    done = 0
    springs, barrier = _spring_inputs(alpha_bonds, springs)
    if _past(y, alpha_bonds, barrier):
        return _BARRIER, 1, 0  # started past the barrier
    _bond_forces(y, ratio, alpha_bonds, conservative, g, springs)
    for s in range(1, n_samples):
        if a0 != 0.0:
            for i in range(n):
                y[i] += a0 * w[i]
            _bond_forces(y, ratio, alpha_bonds, conservative, g, springs)
        status, did = _interval_pairs(
            y, w, g, ratio, alpha_bonds, conservative, kick_mass, kick_row, drift_h, check, stop, springs, barrier
        )
        done += did
        if status != _OK:
            return status, s, done
        for i in range(n):
            x[i] = y[i] / mass[i]
            v[i] = w[i] / mass[i]
            if not (np.isfinite(x[i]) and np.isfinite(v[i])):
                return _NONFINITE, s, done
        if store_states:
            out_x[s] = x
            out_v[s] = v
        for k in range(n_modes):
            q = 0.0
            qdot = 0.0
            for i in range(n):
                q += proj[i, k] * x[i]
                qdot += proj[i, k] * v[i]
            out_e[s, k] = 0.5 * (qdot * qdot + proj[n, k] * q * q)
            if not np.isfinite(out_e[s, k]):
                return _NONFINITE, s, done
        if n_modes:
            total = 0.5 * (x[0] * x[0] + x[n - 1] * x[n - 1])
            for i in range(n):
                total += 0.5 * v[i] * v[i]
            for i in range(1, n):
                total += 0.5 * (x[i] - x[i - 1]) ** 2
            out_total[s] = total
            if not np.isfinite(total):
                return _NONFINITE, s, done
    return _OK, n_samples, done


def target_features() -> frozenset[str]:
    """The CPU features numba compiles for: ``NUMBA_CPU_FEATURES`` when it is set, else the host CPU's.

    numba keeps the host's features when only ``NUMBA_CPU_NAME`` is set, so this is what the kernels'
    code may use, on this machine or the one a ``NUMBA_CPU_*`` setting names.
    """
    import llvmlite.binding as ll
    from numba.core import config

    if config.CPU_FEATURES is not None:
        return frozenset(f[1:] for f in config.CPU_FEATURES.split(",") if f.startswith("+"))
    return frozenset(name for name, on in ll.get_host_cpu_features().items() if on)


#: Lanes of the batch kernel (:func:`integrate_batch_kernel`, draws advanced in lockstep by one
#: thread) for the widest vectors numba compiles for: one register of doubles, 8 in an AVX-512 zmm
#: and 4 in an AVX2 ymm.  Each is the fastest count per draw that section e of the benchmark
#: (``benchmarks/run_benchmarks.py``) times on a CPU of that instruction set (``results.md``,
#: ``results_avx2.md``).  Any other instruction set gets :data:`OTHER_LANES`.  The lane count
#: changes no bit of any draw.
LANES_BY_ISA = {"avx512f": 8, "avx2": 4}
#: Lanes where the target has neither AVX-512 nor AVX2 (not measured).
OTHER_LANES = 4


def lanes_for(features) -> int:
    """The batch kernel's lane count for a target with the CPU features ``features`` (:data:`LANES_BY_ISA`)."""
    for isa, lanes in LANES_BY_ISA.items():
        if isa in features:
            return lanes
    return OTHER_LANES


#: The lanes of the batch kernel in this process: :func:`lanes_for` ``(`` :func:`target_features` ``())``.
LANES = lanes_for(target_features())


# The batch kernel's arrays are flat, lanes innermost.  The per-site arrays of the hot loops
# (y, w, the kick rows, ℓ/m) have a leading row for the left wall: item k = (i + 1) L + b is site i
# of lane b, items 0..L-1 hold the wall (y = w = 0, ℓ/m = 1), and k - L is the same lane's left
# neighbour (the wall for site 0, where the scalar code subtracts its 0.0 too).  The per-bond arrays
# (g, α b) have no such row: item j L + b is bond j (bond i, left of site i, is item k - L).  The
# loops over k index with unsigned integers: numba then emits no negative-index wraparound, the
# addresses stay affine in k, and LLVM sees that the only dependence between iterations (on
# k - L) is L items apart, which it vectorises L wide.  L = len(ids) is a compile-time constant:
# ids is :attr:`Control.lanes`, a tuple of L items, whose length numba types into the code.


@nb.njit(cache=True, nogil=True, boundscheck=False)
def _batch_bond_forces(y, ratio, alpha_bonds, conservative, g, ids, springs=None):
    """The bond forces ``g`` of every lane of ``y``, with the operations of :mod:`fpulib.engine.forces` per lane."""
    _wide_vectors()
    lanes = np.uint64(len(ids))
    end = np.uint64(y.shape[0])  # (N + 1) L: the wall row and the N sites
    if springs is not None:  # bond_forces_y_springs
        for k in range(lanes, end):
            g[k - lanes] = bond_force_spring(y[k] - y[k - lanes], springs[k - lanes], alpha_bonds[k - lanes])
        for k in range(end - lanes, end):
            g[k] = bond_force_spring(-y[k], springs[k], alpha_bonds[k])
    elif conservative:  # bond_forces_y_conservative (its y[0] is y[0] - 0.0 here: the same bits)
        for k in range(lanes, end):
            g[k - lanes] = bond_force(y[k] - y[k - lanes], alpha_bonds[k - lanes])
        for k in range(end - lanes, end):
            g[k] = bond_force(-y[k], alpha_bonds[k])
    else:  # bond_forces_y_general
        for k in range(lanes, end):
            du = ratio[k] * y[k] - ratio[k - lanes] * y[k - lanes]
            g[k - lanes] = bond_force_general(du, y[k] - y[k - lanes], alpha_bonds[k - lanes])
        for k in range(end - lanes, end):
            g[k] = bond_force_general(-ratio[k] * y[k], -y[k], alpha_bonds[k])


@nb.njit(cache=True, nogil=True, boundscheck=False)
def _batch_barrier(y, alpha_bonds, running_min, worst, ids):
    """:func:`fpulib.engine.forces.barrier_indicator` of every lane into ``worst``, with its operations per lane.

    The minimum over the bonds runs along the sites, ``running_min[j] = min(running_min[j - L],
    α b_j r_j)`` for bond item ``j`` (Python's ``min``, as in the scalar code), so that it vectorises
    across lanes like the fused loop.
    """
    _wide_vectors()
    lanes = np.uint64(len(ids))
    size = np.uint64(running_min.shape[0])  # N L: bonds 0..N-1 (bond N is done below)
    for b in range(lanes):  # bond 0: α b_0 y_0
        running_min[b] = alpha_bonds[b] * y[lanes + b]
    for j in range(lanes, size):  # bond j // L between sites j // L - 1 and j // L: items j and j + L of y
        running_min[j] = min(running_min[j - lanes], alpha_bonds[j] * (y[j + lanes] - y[j]))
    for b in range(lanes):  # bond N: -α b_N y_{N-1}
        value = min(running_min[size - lanes + b], -alpha_bonds[size + b] * y[size + b])
        worst[b] = -np.inf if value != value else value


@nb.njit(cache=True, nogil=True, boundscheck=False)
def _freeze(b, active, y, w, g, ids):
    """Freeze lane ``b`` at rest: ``y = w = g = 0`` is a fixed point of every step (no overflow, no
    subnormals), so a stopped lane costs the others nothing but its share of the vector."""
    lanes = len(ids)
    active[b] = False
    for k in range(b, y.shape[0], lanes):
        y[k] = 0.0
        w[k] = 0.0
    for k in range(b, g.shape[0], lanes):
        g[k] = 0.0


@nb.njit(cache=True, nogil=True, boundscheck=False)
def _spring(springs, j):
    """``springs[j]``, for the batch kernel, which receives ``springs`` inside :class:`ChainParams`.

    numba prunes a ``springs is not None`` branch only in a function that has ``springs`` as an
    argument; the kernel's loop with springs (dead code when ``springs`` is ``None``) indexes it
    through this one, which then compiles to ``1.0`` and is never called.  LLVM inlines it, so
    the loop is the one it would be with ``springs[j]`` written out.
    """
    if springs is None:
        return 1.0
    return springs[j]


@nb.njit(cache=True, nogil=True, boundscheck=False)
def integrate_batch_kernel(state, chains, steps, outputs, control):
    """:func:`integrate_kernel` for ``L = len(control.lanes)`` chains at once, lanes innermost: one draw per lane.

    The arguments are the records :class:`LaneState`, :class:`ChainParams`, :class:`StepProgram`,
    :class:`Outputs` and :class:`Control` (their fields, shapes and layout are documented there).
    ``L`` is a compile-time constant: ``control.lanes`` is a tuple of ``L`` items, whose type
    (``UniTuple(int64 x L)``) carries its length, so numba compiles one kernel per ``L`` and the hot
    loops see a constant stride (see the comment above :func:`_batch_bond_forces`).
    ``chains.springs`` is ``None`` or an array, and the two compile two kernels: the spring
    branches are pruned from the helpers that index it (:func:`_spring`).  The general path
    with ``ratio = 1`` gives the bits of the conservative one (``1.0 * y == y``), so a batch that
    mixes the two runs the general path.  Springs run the loop of :func:`integrate_kernel` with
    springs, in every lane.

    Every lane does the operations of :func:`integrate_kernel` in the same order on its own
    numbers, so its results are bit-identical to it; only the order between lanes differs.  The
    fused kick-drift-force loop runs over the flat index ``k``; the left neighbour ``k - L`` is
    already drifted.  The projection at a sample is one ``(M, N) x (N, L)`` product, summed over
    the sites in order.

    Each lane stops on its own, where the scalar kernel would: BARRIER at ``t = 0`` or at the
    end of a step, NONFINITE at a sample; it is then frozen (:func:`_freeze`) and the others go
    on.  The stop flag is polled at the end of every step; when set, every running lane stops
    INTERRUPTED.  Returns ``(status, written, done)``, arrays of ``L``: the scalar kernel's
    ``(status, samples_written, pairs_done)`` per lane.  Row 0 of the outputs is not written.
    """
    _wide_vectors()
    y0, w0 = state
    mass, ratio, bonds, alpha, conservative, springs = chains
    h, program, n_samples = steps
    proj, out_e, out_total = outputs.proj, outputs.out_e, outputs.out_total
    stop, ids = control
    nl = len(ids)  # L as a signed integer, for the loops that are not hot
    lanes = np.uint64(nl)  # L and the size N L as unsigned integers, for the hot loops (see above)
    sz = mass.shape[0]
    size = np.uint64(sz)
    n = sz // nl
    lead, kicks, drifts, check = program
    n_modes = out_e.shape[1]
    pairs = kicks.shape[0]
    end = size + lanes  # the per-site arrays of the hot loops: a wall row, then the N sites
    y = _private(sz + nl, np.float64)
    w = _private(sz + nl, np.float64)
    y[nl:] = y0
    w[nl:] = w0
    mass = _private_copy(mass)
    ratio_wall = _private(sz + nl, np.float64)
    ratio_wall[:nl] = 1.0
    ratio_wall[nl:] = ratio
    ratio = ratio_wall
    drifts = _private_copy(drifts)
    check = _private_copy(check)
    alpha_bonds = _private(sz + nl, np.float64)
    for k in range(sz + nl):
        alpha_bonds[k] = alpha * bonds[k]
    distinct, kick_row = _distinct_kicks(kicks)
    kick_mass = _private(distinct.shape[0] * (sz + nl), np.float64).reshape((distinct.shape[0], sz + nl))
    for c in range(distinct.shape[0]):
        for k in range(sz):
            kick_mass[c, nl + k] = distinct[c] * h * mass[k]
    g = _private(sz + nl, np.float64)
    running_min = _private(sz, np.float64)
    x = _private(sz, np.float64)
    v = _private(sz, np.float64)
    proj_lanes = _private(n_modes * sz, np.float64).reshape((n_modes, sz))  # proj[i, m] at item i L + b
    for m in range(n_modes):
        for k in range(sz):
            proj_lanes[m, k] = proj[k // nl, m]
    q_run = _private(sz, np.float64)
    qdot_run = _private(sz, np.float64)
    total_run = _private(sz, np.float64)
    stretch_run = _private(sz, np.float64)
    worst = _private(nl, np.float64)
    bad = _private(nl, np.bool_)
    status = np.full(nl, _OK, np.int64)
    written = np.full(nl, n_samples, np.int64)
    pairs_done = np.zeros(nl, np.int64)
    active = np.ones(nl, np.bool_)
    running = nl
    a0 = lead * h
    done = 0
    coef = _barrier_coefficients(alpha_bonds, springs)
    _batch_barrier(y, coef, running_min, worst, ids)
    for b in range(nl):
        if worst[b] < -1.0:  # started past the barrier
            status[b], written[b] = _BARRIER, 1
            _freeze(b, active, y, w, g, ids)
            running -= 1
    if running == 0:
        return status, written, pairs_done
    _batch_bond_forces(y, ratio, alpha_bonds, conservative, g, ids, springs)
    for s in range(1, n_samples):
        if a0 != 0.0:
            for k in range(lanes, end):
                y[k] += a0 * w[k]
            _batch_bond_forces(y, ratio, alpha_bonds, conservative, g, ids, springs)
        for p in range(pairs):
            kick = kick_mass[kick_row[p]]
            a = drifts[p] * h
            if a == 0.0:
                for j in range(size):
                    w[j + lanes] += kick[j + lanes] * (g[j + lanes] - g[j])
            elif springs is not None:  # the conservative loop with the spring constants
                for j in range(size):
                    w[j + lanes] += kick[j + lanes] * (g[j + lanes] - g[j])
                    yk = y[j + lanes] + a * w[j + lanes]
                    y[j + lanes] = yk
                    g[j] = bond_force_spring(yk - y[j], _spring(springs, j), alpha_bonds[j])
                for k in range(end - lanes, end):
                    g[k] = bond_force_spring(-y[k], _spring(springs, k), alpha_bonds[k])
            elif conservative:
                # j = i L + b: site i of lane b is item j + L of y, w, kick; kick it with bonds i + 1
                # and i (items j + L and j of g), drift it, then the new force of bond i from the new
                # y of site i and of its left neighbour (item j of y)
                for j in range(size):
                    w[j + lanes] += kick[j + lanes] * (g[j + lanes] - g[j])
                    yk = y[j + lanes] + a * w[j + lanes]
                    y[j + lanes] = yk
                    g[j] = bond_force(yk - y[j], alpha_bonds[j])
                for k in range(end - lanes, end):  # bond N, to the right wall
                    g[k] = bond_force(-y[k], alpha_bonds[k])
            else:
                for j in range(size):
                    w[j + lanes] += kick[j + lanes] * (g[j + lanes] - g[j])
                    yk = y[j + lanes] + a * w[j + lanes]
                    y[j + lanes] = yk
                    left = y[j]
                    du = ratio[j + lanes] * yk - ratio[j] * left
                    g[j] = bond_force_general(du, yk - left, alpha_bonds[j])
                for k in range(end - lanes, end):
                    g[k] = bond_force_general(-(ratio[k] * y[k]), -y[k], alpha_bonds[k])
            done += 1
            if check[p]:
                _batch_barrier(y, coef, running_min, worst, ids)
                for b in range(nl):
                    if active[b] and worst[b] < -1.0:
                        status[b], written[b], pairs_done[b] = _BARRIER, s, done
                        _freeze(b, active, y, w, g, ids)
                        running -= 1
                if running == 0:
                    return status, written, pairs_done
                if _load_flag(stop) != 0:
                    for b in range(nl):
                        if active[b]:
                            status[b], written[b], pairs_done[b] = _INTERRUPTED, s, done
                            _freeze(b, active, y, w, g, ids)
                    return status, written, pairs_done
        # the sample: x = y/m, v = w/m, the energies of the kept modes and the harmonic total, per lane.
        # The sums over the sites run along them (item k adds to item k - L), in the scalar kernel's
        # order, so that they vectorise across lanes.  The scalar kernel also tests x and v for
        # finiteness first; that test is implied here: a non-finite x or v makes the harmonic total
        # non-finite (every term of it is >= 0 or NaN, and x or v enters one squared), and the stop
        # is the same (NONFINITE at this sample, the sample not counted).
        for k in range(size):
            x[k] = y[k + lanes] / mass[k]
            v[k] = w[k + lanes] / mass[k]
        for b in range(nl):
            bad[b] = False
        for m in range(n_modes):
            pm = proj_lanes[m]
            for b in range(lanes):
                q_run[b] = 0.0 + pm[b] * x[b]
                qdot_run[b] = 0.0 + pm[b] * v[b]
            for k in range(lanes, size):
                q_run[k] = q_run[k - lanes] + pm[k] * x[k]
                qdot_run[k] = qdot_run[k - lanes] + pm[k] * v[k]
            for b in range(nl):
                q = q_run[sz - nl + b]
                qdot = qdot_run[sz - nl + b]
                energy = 0.5 * (qdot * qdot + proj[n, m] * q * q)
                out_e[s, m, b] = energy
                if not np.isfinite(energy):
                    bad[b] = True
        for b in range(lanes):
            walls = 0.5 * (x[b] * x[b] + x[size - lanes + b] * x[size - lanes + b])
            total_run[b] = walls + 0.5 * v[b] * v[b]
        for k in range(lanes, size):
            total_run[k] = total_run[k - lanes] + 0.5 * v[k] * v[k]
        for b in range(lanes):
            stretch_run[b] = total_run[size - lanes + b]
        for k in range(lanes, size):
            stretch_run[k] = stretch_run[k - lanes] + 0.5 * (x[k] - x[k - lanes]) ** 2
        for b in range(nl):
            total = stretch_run[sz - nl + b]
            out_total[s, b] = total
            if not np.isfinite(total):
                bad[b] = True
        for b in range(nl):
            if active[b] and bad[b]:
                status[b], written[b], pairs_done[b] = _NONFINITE, s, done
                _freeze(b, active, y, w, g, ids)
                running -= 1
        if running == 0:
            return status, written, pairs_done
    for b in range(nl):
        if active[b]:
            pairs_done[b] = done
    return status, written, pairs_done


_NO_STOP = np.zeros(1, dtype=np.uint8)  # the flag of a run nobody can stop


def _projection(n: int, modes: int) -> np.ndarray:
    """The kernels' ``proj``: rows ``:N`` the sine vectors of modes ``1..modes``, row ``N`` their ``ω²``."""
    from ..modes import frequencies_of, mode_matrix_of

    proj = np.empty((n + 1, modes))
    if modes:  # n is a chain's (checked when it was built)
        proj[:n] = mode_matrix_of(n)[:, :modes]
        proj[n] = frequencies_of(n)[:modes] ** 2  # last row: ω_k²
    return proj


def _springs(chain):
    """The scalar kernel's :attr:`ChainParams.springs`: the spring constants of a chain that has them, else ``None``."""
    return np.ascontiguousarray(chain.springs, dtype=np.float64) if chain.has_springs else None


def _kernel_inputs(chain) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(y0, w0, m, ℓ/m, bonds)`` of ``chain`` for the kernels (``y = m x``, ``w = m v``)."""
    m = np.ascontiguousarray(chain.nonlinear, dtype=np.float64)
    return (
        m * chain.x0,
        m * chain.v0,
        m,
        np.ascontiguousarray(chain.linear / m),
        np.ascontiguousarray(chain.bonds, dtype=np.float64),
    )


def _initial_energies(chain, modes: int, out_e: np.ndarray, out_total: np.ndarray) -> None:
    """Sample 0 of a run that keeps ``modes`` mode energies (computed here, not by the kernel; the chain and
    ``modes`` are checked already)."""
    from ..modes import mode_energies_of

    with np.errstate(over="ignore", invalid="ignore"):
        out_e[0] = mode_energies_of(chain.x0, chain.v0, modes)
        out_total[0] = mode_energies_of(chain.x0, chain.v0, chain.n).sum(axis=-1)


def _raw_run(status, written, nfev, times, modes, out_e, out_total, out_x=None, out_v=None) -> RawRun:
    """The :class:`RawRun` of one kernel run (one lane of the batch kernel): status, cut and ``t_stop``."""
    status, written, nfev = Status(int(status)), int(written), int(nfev)
    states = out_x is not None and out_x.shape[0] > 0
    if modes and not (np.isfinite(out_e[0]).all() and np.isfinite(out_total[0])):
        # the energies of the initial state overflow already: no sample is valid
        status = status if diverged(status) else Status.NONFINITE
        kept = {"x": out_x[:0], "v": out_v[:0]} if states else {}
        return RawRun(status, 0, float(times[0]), nfev, energies=out_e[:0], total=out_total[:0], **kept)
    if status == Status.OK:
        t_stop = float(times[-1])
    elif nfev == 0:
        t_stop = float(times[0])  # stopped before the first step
    elif status == Status.INTERRUPTED:
        t_stop = float(times[written - 1])
    else:
        sample_every = times[1] - times[0]
        t_stop = float(times[written - 1] + sample_every)
    if not modes:
        return RawRun(status, written, t_stop, nfev, x=out_x[:written], v=out_v[:written])
    kept = {"x": out_x[:written], "v": out_v[:written]} if states else {}
    return RawRun(status, written, t_stop, nfev, energies=out_e[:written], total=out_total[:written], **kept)


def integrate_splitting(
    chain,
    times: np.ndarray,
    steps_per_sample: int,
    h: float,
    scheme: str,
    modes: int = 0,
    stop=None,
    keep_states: bool = False,
) -> RawRun:
    """Run a splitting scheme on ``chain`` through the sample times ``times = 0, Δ, 2Δ, …``.

    With ``modes == 0`` the :class:`RawRun` holds the states ``x, v`` at every sample.  With
    ``modes = M > 0`` the kernel projects each sample onto the first M homogeneous modes:
    ``energies[s, k-1] = E_k`` and ``total[s] = Σ_k E_k`` over all N modes; the states are
    kept as well only with ``keep_states`` (the energies are the same bits either way: the
    kernel writes the state and projects the same sample).
    ``stop`` is a :class:`fpulib._interrupt.StopToken` or None.

    ``t_stop``: ``times[-1]`` on success; 0 for a chain started past the barrier; the last
    sample kept when interrupted; otherwise the end of the sample interval in which the run
    diverged.  Arguments are assumed validated by the callers (:func:`fpulib.simulate`).
    """
    n_samples = len(times)
    program = interval_program(SCHEMES[scheme], int(steps_per_sample))
    n = chain.n
    rows = n_samples if (modes == 0 or keep_states) else 0
    out_x = np.empty((rows, n))
    out_v = np.empty((rows, n))
    proj = _projection(n, modes)
    out_e = np.full((n_samples if modes else 0, modes), np.nan)
    out_total = np.full(n_samples if modes else 0, np.nan)
    if rows:
        out_x[0] = chain.x0
        out_v[0] = chain.v0
    if modes:
        _initial_energies(chain, modes, out_e, out_total)
    y0, w0, m, ratio, bonds = _kernel_inputs(chain)
    status, written, nfev = integrate_kernel(
        LaneState(y0, w0),
        ChainParams(m, ratio, bonds, float(chain.alpha), chain.is_conservative, _springs(chain)),
        StepProgram(float(h), program, int(n_samples)),
        Outputs(proj, out_e, out_total, out_x, out_v),
        Control.for_lanes(1, _NO_STOP if stop is None else stop.flag),
    )
    return _raw_run(status, written, nfev, times, modes, out_e, out_total, out_x, out_v)


def integrate_splitting_batch(
    chains, times: np.ndarray, steps_per_sample: int, h: float, scheme: str, modes: int, stop=None, lanes: int = LANES
) -> list[RawRun]:
    """:func:`integrate_splitting` with ``modes >= 1`` for up to ``lanes`` chains in one batch-kernel call.

    The chains share N, α, the scheme and the step; each gets the :class:`RawRun` that
    :func:`integrate_splitting` would give it, bit for bit (:func:`integrate_batch_kernel`).
    A batch of fewer chains than ``lanes`` is padded with chains at rest.  Each value of
    ``lanes`` compiles a kernel of its own; the engine uses :data:`LANES`.
    """
    count = len(chains)
    if not 1 <= count <= lanes:
        raise ValueError(f"chains must hold 1..{lanes} chains (lanes), got {count}")
    n, alpha = chains[0].n, float(chains[0].alpha)
    if any(c.n != n or float(c.alpha) != alpha for c in chains):
        raise ValueError("the chains of a batch must share n and alpha")
    if modes < 1:
        raise ValueError(f"modes must be >= 1 for the batch kernel, got {modes}")
    n_samples = len(times)
    program = interval_program(SCHEMES[scheme], int(steps_per_sample))
    inputs = [(*_kernel_inputs(c), np.ascontiguousarray(c.springs, dtype=np.float64)) for c in chains]
    rest = (np.zeros(n), np.zeros(n), np.ones(n), np.ones(n), np.ones(n + 1), np.ones(n + 1))  # a chain at rest
    inputs += [rest] * (lanes - count)
    y0, w0, m, ratio, bonds, springs = (
        np.ascontiguousarray(np.stack(arrays, axis=1)).ravel() for arrays in zip(*inputs, strict=True)
    )
    conservative = all(c.is_conservative for c in chains)
    # a batch with springs runs them in every lane (k = 1 gives the bits of the other loop: 1.0 * r == r)
    springs = springs if any(c.has_springs for c in chains) else None
    if springs is not None and not conservative:
        raise ValueError("a batch with spring constants must hold conservative chains only")
    out_e = np.full((n_samples, modes, lanes), np.nan)
    out_total = np.full((n_samples, lanes), np.nan)
    status, written, nfev = integrate_batch_kernel(
        LaneState(y0, w0),
        ChainParams(m, ratio, bonds, alpha, conservative, springs),
        StepProgram(float(h), program, int(n_samples)),
        Outputs(_projection(n, modes), out_e, out_total),
        Control.for_lanes(lanes, _NO_STOP if stop is None else stop.flag),
    )
    runs = []
    for b, chain in enumerate(chains):
        e = np.ascontiguousarray(out_e[:, :, b])
        total = np.ascontiguousarray(out_total[:, b])
        _initial_energies(chain, modes, e, total)
        runs.append(_raw_run(status[b], written[b], nfev[b], times, modes, e, total))
    return runs
