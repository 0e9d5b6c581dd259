"""Fixed-step symplectic splitting integrators for ``ẍ = F(x)``, compiled with numba.

A splitting method advances one step ``h`` by alternating *drifts*
``x ← x + a_j h v`` and *kicks* ``v ← v + b_j h F(x)``.  For a Hamiltonian
``H = T(v) + V(x)`` (which covers the mass-disordered Eq. 2 in the coordinates
``y = t x``, see :mod:`fpulib.models`) each sub-flow is exact and symplectic,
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
1.2 T_R for N = 64, about 60 ms), and the step 0.5 rather than 1.0 keeps the
Hamiltonian of the ±10 % mass-disordered chain to 1e-7 (at step 1.0 it drifts
to ~6e-6, because the disorder puts energy into the fastest modes).
"""

from __future__ import annotations

from dataclasses import dataclass

import numba as nb
import numpy as np
from numba.core import types
from numba.extending import intrinsic

from ..forces import (
    barrier_indicator,
    bond_force,
    bond_force_general,
    bond_forces_y_conservative,
    bond_forces_y_general,
)
from ..status import Status, diverged
from .raw import RawRun

__all__ = ["DEFAULT_DT", "DEFAULT_SCHEME", "SCHEMES", "SplittingScheme", "integrate_splitting"]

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

#: Default scheme and step, chosen by the work–precision benchmark (see the README).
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
#: core ("false sharing").  Measured while this was written (the 100-draw ensemble of
#: ``benchmarks/``, section c, on 2 threads): 35 runs without the padding took 3.7 to 12.1 s
#: (the first run in a process was often the slowest), 18 runs with it 3.6 to 4.0 s.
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
    """A zeroed array of ``n`` items with no other data within ``_PAD`` items of it."""
    return np.zeros(n + 2 * _PAD, dtype)[_PAD : _PAD + n]


@nb.njit(cache=True, nogil=True, inline="always")
def _private_copy(a):
    """A copy of the 1-d array ``a`` in memory of its own (:func:`_private`)."""
    out = _private(a.shape[0], a.dtype)
    out[:] = a
    return out


@nb.njit(cache=True, nogil=True, boundscheck=False)
def _bond_forces(y, ratio, alpha_bonds, conservative, g):
    """The bond forces ``g`` of ``y`` (:mod:`fpulib.forces`), the fast form when ``conservative``."""
    if conservative:
        bond_forces_y_conservative(y, alpha_bonds, g)
    else:
        bond_forces_y_general(y, ratio, alpha_bonds, g)


@nb.njit(cache=True, nogil=True, boundscheck=False)
def _integrate_kernel(
    y0, w0, mass, ratio, bonds, alpha, conservative, h, program, n_samples, out_x, out_v, proj, out_e, out_total, stop
):
    """Advance ``(y, w) = (m x, m v)`` from ``(y0, w0)`` through ``n_samples - 1`` sample intervals.

    The kernel works on private, padded copies (:data:`_PAD`) of everything its
    inner loops read or write; ``y0`` and ``w0`` are not modified.

    Each interval runs ``program = (lead, kicks, drifts, check)`` of
    :func:`interval_program`.  Invariant: ``g`` holds the bond forces of the
    current ``y``.  Per pair one pass over the sites does the kick
    ``w_i += b h m_i (g_{i+1} - g_i)``, the drift ``y_i += a h w_i`` and the new
    force ``g_i`` of the bond to the left of site ``i`` (whose two ends are both
    drifted by then: the new ``y`` of the left neighbour is carried in
    ``left``).  Fusing the force pass into the drift loop, instead of a
    second loop over the bonds, makes the kernel about 1.4 times faster
    (``benchmarks/``); each ``g_i`` is computed with the same operations as in
    :mod:`fpulib.forces`, so the numbers are bit-identical to the two-pass form.
    The products ``α b_j`` and ``b h m_i`` (one row per distinct kick
    coefficient ``b``) are tabled once, with the same roundings as in the loop.
    ``mass`` is ``m`` and ``ratio`` is ``ℓ/m`` (unused when ``conservative``).

    At each sample ``s >= 1`` the state ``x = y/m``, ``v = w/m`` is written into
    ``out_x[s]``/``out_v[s]`` when those have rows, and the energies of the
    modes in the columns of ``proj`` into ``out_e[s]`` when ``M > 0``:
    ``proj[:N, k]`` is the sine vector of mode k+1 (so ``x @ proj[:N, k] = Q``)
    and ``proj[N, k]`` is its ``ω²``; then ``out_total[s]`` gets the harmonic
    energy ``Σ_k E_k = Σ v²/2 + Σ (x_{i+1} - x_i)²/2`` (walls at 0).  Returns
    ``(status, samples_written, pairs_done)``; ``pairs_done`` counts kicks,
    each of which uses one evaluation of the force field.

    Stops (:class:`fpulib.status.Status`): BARRIER when a bond is past the barrier, at
    ``t = 0`` (then ``pairs_done == 0``) or at the end of a step; NONFINITE when a sample's
    state, mode energies or total is not finite (that sample is not counted as written);
    INTERRUPTED when ``stop[0] != 0`` (a :class:`fpulib._interrupt.StopToken`) at the end of a
    step, keeping the samples before it.  The stop flag is only read, so it does not change
    the arithmetic.
    """
    lead, kicks, drifts, check = program
    n = y0.shape[0]
    store_states = out_x.shape[0] > 0
    n_modes = out_e.shape[1]
    pairs = kicks.shape[0]
    y = _private_copy(y0)
    w = _private_copy(w0)
    ratio = _private_copy(ratio)
    drifts = _private_copy(drifts)
    check = _private_copy(check)
    alpha_bonds = _private(n + 1, np.float64)
    for j in range(n + 1):
        alpha_bonds[j] = alpha * bonds[j]
    # the distinct kick coefficients in order of appearance (a scan: np.unique would add 2 s of compile time)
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
    distinct = distinct[:n_distinct]
    kick_mass = _private(distinct.shape[0] * n, np.float64).reshape((distinct.shape[0], n))
    for c in range(distinct.shape[0]):
        for i in range(n):
            kick_mass[c, i] = distinct[c] * h * mass[i]
    g = _private(n + 1, np.float64)
    x = _private(n, np.float64)
    v = _private(n, np.float64)
    a0 = lead * h
    done = 0
    if barrier_indicator(y, alpha_bonds) < -1.0:
        return _BARRIER, 1, 0  # started past the barrier
    _bond_forces(y, ratio, alpha_bonds, conservative, g)
    for s in range(1, n_samples):
        if a0 != 0.0:
            for i in range(n):
                y[i] += a0 * w[i]
            _bond_forces(y, ratio, alpha_bonds, conservative, g)
        for p in range(pairs):
            kick = kick_mass[kick_row[p]]
            a = drifts[p] * h
            if a == 0.0:
                for i in range(n):
                    w[i] += kick[i] * (g[i + 1] - g[i])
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
            done += 1
            if check[p]:
                if barrier_indicator(y, alpha_bonds) < -1.0:
                    return _BARRIER, s, done
                if _load_flag(stop) != 0:
                    return _INTERRUPTED, s, done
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


_NO_STOP = np.zeros(1, dtype=np.uint8)  # the flag of a run nobody can stop


def integrate_splitting(
    chain, times: np.ndarray, steps_per_sample: int, h: float, scheme: str, modes: int = 0, stop=None
) -> RawRun:
    """Run a splitting scheme on ``chain`` through the sample times ``times = 0, Δ, 2Δ, …``.

    With ``modes == 0`` the :class:`RawRun` holds the states ``x, v`` at every sample.  With
    ``modes = M > 0`` the states are not kept; the kernel projects each sample onto the first
    M homogeneous modes: ``energies[s, k-1] = E_k`` and ``total[s] = Σ_k E_k`` over all N modes.
    ``stop`` is a :class:`fpulib._interrupt.StopToken` or None.

    ``t_stop``: ``times[-1]`` on success; 0 for a chain started past the barrier; the last
    sample kept when interrupted; otherwise the end of the sample interval in which the run
    diverged.  Arguments are assumed validated by the callers (:func:`fpulib.simulate`).
    """
    from ..modes import harmonic_energy, mode_energies, mode_frequencies, mode_matrix

    n_samples = len(times)
    program = interval_program(SCHEMES[scheme], int(steps_per_sample))
    n = chain.n
    m = np.ascontiguousarray(chain.nonlinear, dtype=np.float64)
    rows = n_samples if modes == 0 else 0
    out_x = np.empty((rows, n))
    out_v = np.empty((rows, n))
    proj = np.empty((n + 1, modes))
    if modes:
        proj[:n] = mode_matrix(n)[:, :modes]
        proj[n] = mode_frequencies(n)[:modes] ** 2  # last row: ω_k²
    out_e = np.full((n_samples if modes else 0, modes), np.nan)
    out_total = np.full(n_samples if modes else 0, np.nan)
    if rows:
        out_x[0] = chain.x0
        out_v[0] = chain.v0
    if modes:
        with np.errstate(over="ignore", invalid="ignore"):
            out_e[0] = mode_energies(chain.x0, chain.v0, modes=modes)
            out_total[0] = harmonic_energy(chain.x0, chain.v0)
    status, written, nfev = _integrate_kernel(
        m * chain.x0,
        m * chain.v0,
        m,
        np.ascontiguousarray(chain.linear / m),
        np.ascontiguousarray(chain.bonds, dtype=np.float64),
        float(chain.alpha),
        chain.is_conservative,
        float(h),
        program,
        int(n_samples),
        out_x,
        out_v,
        proj,
        out_e,
        out_total,
        _NO_STOP if stop is None else stop.flag,
    )
    status, written, nfev = Status(int(status)), int(written), int(nfev)
    if modes and not (np.isfinite(out_e[0]).all() and np.isfinite(out_total[0])):
        # the energies of the initial state overflow already: no sample is valid
        status = status if diverged(status) else Status.NONFINITE
        return RawRun(status, 0, float(times[0]), nfev, energies=out_e[:0], total=out_total[:0])
    if status == Status.OK:
        t_stop = float(times[-1])
    elif nfev == 0:
        t_stop = float(times[0])  # stopped before the first step
    elif status == Status.INTERRUPTED:
        t_stop = float(times[written - 1])
    else:
        sample_every = times[1] - times[0]
        t_stop = float(times[written - 1] + sample_every)
    if modes:
        return RawRun(status, written, t_stop, nfev, energies=out_e[:written], total=out_total[:written])
    return RawRun(status, written, t_stop, nfev, x=out_x[:written], v=out_v[:written])
