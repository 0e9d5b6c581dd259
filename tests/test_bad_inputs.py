"""One table of bad inputs over every public entry point.

Each case is ``(id, callable, args, kwargs, exception type, regex)``: the call must raise that
type, its message must match the regex (which names the parameter), and it must raise *before
any work*: the simulation and recurrence-time entry points are replaced by a tripwire for the
duration of each case, so a check that comes after a simulation fails here.
"""

from __future__ import annotations

import re
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import fpulib as F
import fpulib.claims as CL
import fpulib.engine.modes as M
import fpulib.ensembles.analysis as A
import fpulib.ensembles.ensemble as ENS_MOD
import fpulib.ensembles.recurrence as R
import fpulib.ensembles.stats as ST
import fpulib.ensembles.store as C
import fpulib.studies.design as D
import fpulib.studies.energy as EN
import fpulib.studies.fidelity as FI
import fpulib.viz.static_slider as SS
import fpulib.viz.widgets as W
from fpulib.engine.models import MAX_N, FPUTChain
from fpulib.ensembles.ensemble import EnsembleResult, Setting, ensemble

SIM = sys.modules["fpulib.engine.simulate"]  # the module (fpulib.engine.simulate is also the function)

N = 8
CH = F.eq1_homogeneous(N)
CH_NC = F.eq2_symmetric(N, linear=np.linspace(0.99, 1.01, N))  # not conservative
X, V = CH.x0, CH.v0
E = F.mode_energies(np.vstack([X, X]), np.vstack([V, V]))  # (2, N)
S = Setting(n=N)
T1 = F.fundamental_period(N)
MASKED = np.ma.masked_array(np.ones(N), mask=[True] + [False] * (N - 1))
STRS = [str(i) for i in range(N)]
CPLX = np.ones(N, dtype=complex)
BOOLS = np.ones(N, dtype=bool)
OBJS = [1.0] * (N - 1) + [None]
RAGGED = [[1.0, 2.0], [3.0]]
BIG = np.zeros((1, 40_000))  # 320 kB; its dense mode matrix would be 12.8 GB


def _ensemble(draws: int = 3, k: int = 200) -> EnsembleResult:
    """A small synthetic ensemble (no simulation): f dips to 0.2 and comes back at T_R = 10 T_1."""
    t = np.arange(k) * T1 / 8
    t_rec = 10 * T1
    f = 0.6 + 0.4 * np.cos(2 * np.pi * t / t_rec)
    total = np.ones((draws, k))
    energies = np.zeros((draws, k, 4))
    energies[:, :, 0] = f
    energies[:, :, 1] = 1 - f
    return EnsembleResult(
        setting=S,
        seed=0,
        t=t,
        energies=energies,
        total=total,
        reference=np.ones(draws),
        linear=np.ones((draws, N)),
        nonlinear=np.ones((draws, N)),
        bonds=np.ones((draws, N + 1)),
        n_valid=np.full(draws, k),
        t_stop=np.full(draws, t[-1]),
        R=np.full(draws, 0.99),
        t_peak=np.full(draws, t_rec),
        depth=np.full(draws, 0.2),
        labels=np.array(["recurrence"] * draws),
        t_recurrence=t_rec,
        window=0.25,
        method="bm6",
    )


ENS = _ensemble()
RES = SIM.SimulationResult(
    t=np.array([0.0]), x=X[None], v=V[None], status=0, message="", t_stop=0.0, method="bm6", nfev=0, chain=CH
)
TT = np.arange(200) * T1 / 8
FF = np.full(200, 0.5)


def _never():
    raise AssertionError("compute() must not run for bad input")


TE = TypeError
VE = ValueError


def case(id_, fn, *args, exc=VE, match, **kwargs):
    return pytest.param(fn, args, kwargs, exc, match, id=id_)


CASES = [
    # ------------------------------------------------------------------ models: sizes and scalars
    case("eq1-n-str", F.eq1_homogeneous, "8", exc=TE, match="n must be an integer"),
    case("eq1-n-none", F.eq1_homogeneous, None, exc=TE, match="n must be an integer"),
    case("eq1-n-float", F.eq1_homogeneous, 8.0, exc=TE, match="n must be an integer"),
    case("eq1-n-bool", F.eq1_homogeneous, True, exc=TE, match="n must be an integer"),
    case("eq1-n-1", F.eq1_homogeneous, 1, match="n must be >= 2"),
    case("eq1-n-negative", F.eq1_homogeneous, -3, match="n must be >= 2"),
    case("eq1-n-huge", F.eq1_homogeneous, 10**8, match=r"n must be <= MAX_N.*GB"),
    case("eq1-alpha-str", F.eq1_homogeneous, N, "a", exc=TE, match="alpha must be a real number"),
    case("eq1-alpha-nan", F.eq1_homogeneous, N, float("nan"), match="alpha must be finite"),
    case("eq1-alpha-inf", F.eq1_homogeneous, N, float("inf"), match="alpha must be finite"),
    case("eq1-alpha-complex", F.eq1_homogeneous, N, 1j, exc=TE, match="alpha must be a real number"),
    case("eq1-alpha-none", F.eq1_homogeneous, N, None, exc=TE, match="alpha must be a real number"),
    # ------------------------------------------------------------------ models: arrays (the issue)
    case("eq1-x0-strings", F.eq1_homogeneous, N, x0=STRS, exc=TE, match="x0 must be .*strings"),
    case("eq1-x0-str", F.eq1_homogeneous, N, x0="1,2,3,4,5,6,7,8", exc=TE, match="x0 must be"),
    case("eq1-x0-bytes", F.eq1_homogeneous, N, x0=b"12345678", exc=TE, match="x0 must be"),
    case("eq1-x0-complex", F.eq1_homogeneous, N, x0=CPLX, exc=TE, match="x0 must be .*complex"),
    case("eq1-x0-bool", F.eq1_homogeneous, N, x0=BOOLS, exc=TE, match="x0 must be .*booleans"),
    case("eq1-x0-masked", F.eq1_homogeneous, N, x0=MASKED, exc=TE, match="x0 must be .*masked"),
    case("eq1-x0-object", F.eq1_homogeneous, N, x0=OBJS, exc=TE, match="x0 must be .*objects"),
    case("eq1-x0-ragged", F.eq1_homogeneous, N, x0=RAGGED, exc=TE, match="x0 must be"),
    case("eq1-x0-2d", F.eq1_homogeneous, N, x0=np.ones((2, N)), match=r"x0 must have shape \(8,\)"),
    case("eq1-x0-short", F.eq1_homogeneous, N, x0=np.ones(N - 1), match=r"x0 must have shape \(8,\)"),
    case("eq1-x0-scalar", F.eq1_homogeneous, N, x0=1.0, match=r"x0 must have shape"),
    case("eq1-x0-nan", F.eq1_homogeneous, N, x0=[np.nan] * N, match="x0 must contain only finite"),
    case("eq1-v0-strings", F.eq1_homogeneous, N, v0=STRS, exc=TE, match="v0 must be .*strings"),
    case("eq1-v0-complex", F.eq1_homogeneous, N, v0=CPLX, exc=TE, match="v0 must be .*complex"),
    case("eq1-v0-bool", F.eq1_homogeneous, N, v0=BOOLS, exc=TE, match="v0 must be .*booleans"),
    case("eq1-v0-masked", F.eq1_homogeneous, N, v0=MASKED, exc=TE, match="v0 must be .*masked"),
    case("eq1-v0-inf", F.eq1_homogeneous, N, v0=[np.inf] * N, match="v0 must contain only finite"),
    case("eq2-linear-strings", F.eq2_symmetric, N, linear=STRS, exc=TE, match="linear must be .*strings"),
    case("eq2-linear-complex", F.eq2_symmetric, N, linear=CPLX, exc=TE, match="linear must be .*complex"),
    case("eq2-linear-bool", F.eq2_symmetric, N, linear=BOOLS, exc=TE, match="linear must be .*booleans"),
    case("eq2-linear-masked", F.eq2_symmetric, N, linear=MASKED, exc=TE, match="linear must be .*masked"),
    case("eq2-linear-object", F.eq2_symmetric, N, linear=OBJS, exc=TE, match="linear must be"),
    case("eq2-linear-ragged", F.eq2_symmetric, N, linear=RAGGED, exc=TE, match="linear must be"),
    case("eq2-linear-zero", F.eq2_symmetric, N, linear=np.zeros(N), match="linear must contain only values > 0"),
    case("eq2-linear-negative", F.eq2_symmetric, N, linear=-np.ones(N), match="linear must contain only values > 0"),
    case("eq2-linear-short", F.eq2_symmetric, N, linear=np.ones(3), match=r"linear must have shape \(8,\)"),
    case("eq2-linear-2d", F.eq2_symmetric, N, linear=np.ones((N, 1)), match=r"linear must have shape"),
    case("eq2-nonlinear-strings", F.eq2_symmetric, N, nonlinear=STRS, exc=TE, match="nonlinear must be"),
    case("eq2-nonlinear-masked", F.eq2_symmetric, N, nonlinear=MASKED, exc=TE, match="nonlinear must be .*masked"),
    case("eq2-nonlinear-nan", F.eq2_symmetric, N, nonlinear=[np.nan] * N, match="nonlinear must contain only finite"),
    case("eq2-x0-complex", F.eq2_symmetric, N, x0=CPLX, exc=TE, match="x0 must be .*complex"),
    case("eq5-bonds-n", F.eq5_asymmetric, N, bonds=np.ones(N), match=r"bonds must have shape \(9,\)"),
    case("eq5-bonds-strings", F.eq5_asymmetric, N, bonds=[*STRS, "1"], exc=TE, match="bonds must be .*strings"),
    case("eq5-bonds-complex", F.eq5_asymmetric, N, bonds=np.ones(N + 1, complex), exc=TE, match="bonds must be"),
    case("eq5-bonds-bool", F.eq5_asymmetric, N, bonds=np.ones(N + 1, bool), exc=TE, match="bonds must be .*booleans"),
    case(
        "eq5-bonds-masked",
        F.eq5_asymmetric,
        N,
        bonds=np.ma.masked_array(np.ones(N + 1), mask=True),
        exc=TE,
        match="bonds must be .*masked",
    ),
    case("eq5-bonds-zero", F.eq5_asymmetric, N, bonds=np.zeros(N + 1), match="bonds must contain only values > 0"),
    case("eq5-linear-object", F.eq5_asymmetric, N, linear=OBJS, exc=TE, match="linear must be"),
    case("chain-label-none", FPUTChain, N, 0.25, *(np.ones(N),) * 2, np.ones(N + 1), X, V, None, exc=TE, match="label"),
    case("chain-n-float", FPUTChain, 8.0, 0.25, *(np.ones(N),) * 2, np.ones(N + 1), X, V, exc=TE, match="n must be"),
    case("chain-v0-object", FPUTChain, N, 0.25, *(np.ones(N),) * 2, np.ones(N + 1), X, OBJS, exc=TE, match="v0 must"),
    # ------------------------------------------------------------------ tolerant_chain
    case("tc-n-huge", F.tolerant_chain, 10**8, seed=0, match=r"n must be <= MAX_N.*GB"),
    case("tc-n-str", F.tolerant_chain, "64", seed=0, exc=TE, match="n must be an integer"),
    case("tc-alpha-nan", F.tolerant_chain, N, float("nan"), seed=0, match="alpha must be finite"),
    case("tc-percent-100", F.tolerant_chain, N, 0.25, 100.0, seed=0, match="percent must be < 100"),
    case("tc-percent-negative", F.tolerant_chain, N, 0.25, -1.0, seed=0, match="percent must be >= 0"),
    case("tc-percent-nan", F.tolerant_chain, N, 0.25, float("nan"), seed=0, match="percent must be finite"),
    case("tc-percent-str", F.tolerant_chain, N, 0.25, "1", seed=0, exc=TE, match="percent must be a real number"),
    case("tc-terms-foo", F.tolerant_chain, N, terms="foo", seed=0, match="terms must be one of"),
    case("tc-terms-none", F.tolerant_chain, N, terms=None, seed=0, match="terms must be one of"),
    case("tc-coupling-sym", F.tolerant_chain, N, coupling="sym", seed=0, match="coupling must be one of"),
    case("tc-seed-none", F.tolerant_chain, N, seed=None, match="seed must be given explicitly"),
    case("tc-seed-negative", F.tolerant_chain, N, seed=-1, match="seed must be in 0 \\.\\. 2147483647"),
    case("tc-seed-2**31", F.tolerant_chain, N, seed=2**31, match=r"seed must be in 0 \.\. 2147483647 \(2\*\*31 - 1"),
    case("tc-seed-float", F.tolerant_chain, N, seed=1.5, exc=TE, match="seed must be an integer"),
    case("tc-seed-bool", F.tolerant_chain, N, seed=True, exc=TE, match="seed must be an integer"),
    case("tc-x0-masked", F.tolerant_chain, N, seed=0, x0=MASKED, exc=TE, match="x0 must be .*masked"),
    case("tc-v0-strings", F.tolerant_chain, N, seed=0, v0=STRS, exc=TE, match="v0 must be"),
    # ------------------------------------------------------------------ initial states
    case("mis-n-1", F.mode_initial_state, 1, match="n must be >= 2"),
    case("mis-n-huge", F.mode_initial_state, 10**9, match="n must be <= MAX_N"),
    case("mis-mode-0", F.mode_initial_state, N, 0, match="mode must be >= 1"),
    case("mis-mode-above-n", F.mode_initial_state, N, N + 1, match="mode must be <= 8"),
    case("mis-mode-float", F.mode_initial_state, N, 1.0, exc=TE, match="mode must be an integer"),
    case("mis-amplitude-0", F.mode_initial_state, N, 1, 0.0, match="amplitude must be non-zero"),
    case("mis-amplitude-nan", F.mode_initial_state, N, 1, float("nan"), match="amplitude must be finite"),
    case("mis-amplitude-str", F.mode_initial_state, N, 1, "1", exc=TE, match="amplitude must be a real number"),
    case("eq34-n-str", F.eq3_4_initial_state, "8", exc=TE, match="n must be an integer"),
    case("eq34-n-0", F.eq3_4_initial_state, 0, match="n must be >= 2"),
    # ------------------------------------------------------------------ FPUTChain methods
    case("ham-x-length", CH.hamiltonian, np.zeros(N + 1), np.zeros(N + 1), match=r"x must have shape \(\.\.\., N\)"),
    case("ham-v-length", CH.hamiltonian, X, np.zeros(N - 1), match=r"v must have shape \(\.\.\., N\)"),
    case("ham-x-scalar", CH.hamiltonian, 3.0, V, match="x must have a last axis"),
    case("ham-x-strings", CH.hamiltonian, STRS, V, exc=TE, match="x must hold real numbers"),
    case("ham-v-complex", CH.hamiltonian, X, CPLX, exc=TE, match="v must hold real numbers"),
    case("ham-shapes", CH.hamiltonian, np.vstack([X, X]), V, match="x and v must have the same shape"),
    case("ham-not-conservative", CH_NC.hamiltonian, X, V, match="not conservative.*linear != nonlinear"),
    case("bond-x-length", CH.bond_stretches, np.zeros(3), match=r"x must have shape \(\.\.\., N\)"),
    case("bond-x-masked", CH.bond_stretches, MASKED, exc=TE, match="x must be .*masked"),
    case("with-x0-length", CH.with_initial_state, np.ones(3), V, match=r"x0 must have shape \(8,\)"),
    case("with-v0-bool", CH.with_initial_state, X, BOOLS, exc=TE, match="v0 must be .*booleans"),
    # ------------------------------------------------------------------ tolerances
    case("draw-n-0", F.draw_tolerances, 0, 1.0, 0, match="n must be >= 1"),
    case("draw-n-str", F.draw_tolerances, "8", 1.0, 0, exc=TE, match="n must be an integer"),
    case("draw-n-huge", F.draw_tolerances, 10**9, 1.0, 0, match="n must be <= 1000001"),
    case("draw-percent-100", F.draw_tolerances, N, 100.0, 0, match="percent must be < 100"),
    case("draw-percent-nan", F.draw_tolerances, N, float("nan"), 0, match="percent must be finite"),
    case("draw-rng-none", F.draw_tolerances, N, 1.0, None, match="seed must be given explicitly"),
    case("draw-rng-str", F.draw_tolerances, N, 1.0, "0", exc=TE, match="seed must be an integer"),
    case("sigma-str", F.tolerance_sigma, "1", exc=TE, match="percent must be a real number"),
    case("sigma-negative", F.tolerance_sigma, -0.1, match="percent must be >= 0"),
    case("sigma-none", F.tolerance_sigma, None, exc=TE, match="percent must be a real number"),
    case("sigma-inf", F.tolerance_sigma, float("inf"), match="percent must be finite"),
    # ------------------------------------------------------------------ modes
    case("me-x-scalar", F.mode_energies, 3.0, 3.0, match="x must have 1 or 2 dimension"),
    case("me-x-strings", F.mode_energies, STRS, V, exc=TE, match="x must hold real numbers.*strings"),
    case("me-x-complex", F.mode_energies, CPLX, V, exc=TE, match="x must hold real numbers.*complex"),
    case("me-x-masked", F.mode_energies, MASKED, V, exc=TE, match="x must be .*masked"),
    case("me-v-bool", F.mode_energies, X, BOOLS, exc=TE, match="v must hold real numbers.*booleans"),
    case("me-x-3d", F.mode_energies, np.zeros((1, 1, N)), np.zeros((1, 1, N)), match="x must have 1 or 2 dim"),
    case("me-x-n1", F.mode_energies, np.zeros(1), np.zeros(1), match="x must have a last axis of length >= 2"),
    case("me-shapes", F.mode_energies, X, np.zeros(N + 1), match="x and v must have the same shape"),
    case("me-modes-0", F.mode_energies, X, V, 0, match="modes must be >= 1"),
    case("me-modes-above-n", F.mode_energies, X, V, N + 1, match="modes must be <= 8"),
    case("me-modes-float", F.mode_energies, X, V, 2.0, exc=TE, match="modes must be an integer"),
    case("me-dense-limit", F.mode_energies, BIG, BIG, match=r"x has N = 40000.*12\.8 GB.*MAX_MODE_N"),
    case("project-scalar", F.project, 3.0, match="x must have a last axis"),
    case("project-strings", F.project, STRS, exc=TE, match="x must hold real numbers"),
    case("project-complex", F.project, CPLX, exc=TE, match="x must hold real numbers"),
    case("project-masked", F.project, MASKED, exc=TE, match="x must be .*masked"),
    case("project-n1", F.project, [1.0], match="x must have a last axis of length >= 2"),
    case("project-dense-limit", F.project, BIG, match=r"x has N = 40000.*MAX_MODE_N"),
    case("entropy-scalar", F.spectral_entropy, 3.0, match="energies must have a last axis"),
    case("entropy-n1", F.spectral_entropy, [[1.0]], match="energies must have a last axis of length >= 2"),
    case("entropy-negative", F.spectral_entropy, -E, match="energies must be >= 0"),
    case("entropy-strings", F.spectral_entropy, STRS, exc=TE, match="energies must hold real numbers"),
    case("entropy-complex", F.spectral_entropy, CPLX, exc=TE, match="energies must hold real numbers"),
    case("neff-scalar", F.effective_mode_number, 3.0, match="energies must have a last axis"),
    case("neff-negative", F.effective_mode_number, -E, match="energies must be >= 0"),
    case("share-1d", F.mode_share, E[0], match=r"energies must have shape \(samples, N\)"),
    case("share-mode-0", F.mode_share, E, 0, match="mode must be >= 1"),
    case("share-mode-above", F.mode_share, E, N + 1, match="mode must be <= 8"),
    case("share-strings", F.mode_share, [STRS], exc=TE, match="energies must hold real numbers"),
    case("frac-1d", F.energy_fraction, E[0], match=r"energies must have shape \(samples, N\)"),
    case("frac-empty", F.energy_fraction, np.zeros((0, N)), match=r"energies must have shape \(samples, N\)"),
    case("frac-mode-0", F.energy_fraction, E, 0, match="mode must be >= 1"),
    case("frac-reference-0", F.energy_fraction, E, 1, 0.0, match="reference energy must be finite and > 0"),
    case("frac-reference-nan", F.energy_fraction, E, 1, float("nan"), match="reference must be finite"),
    case("frac-reference-str", F.energy_fraction, E, 1, "1", exc=TE, match="reference must be a real number"),
    case("harm-x-scalar", F.harmonic_energy, 3.0, 3.0, match="x must have 1 or 2 dim"),
    case("harm-v-shape", F.harmonic_energy, X, np.zeros(2), match="x and v must have the same shape"),
    case("freq-n-1", F.mode_frequencies, 1, match="n must be >= 2"),
    case("freq-n-str", F.mode_frequencies, "8", exc=TE, match="n must be an integer"),
    case("freq-n-huge", F.mode_frequencies, 10**9, match="n must be <= MAX_N"),
    case("t1-n-0", F.fundamental_period, 0, match="n must be >= 2"),
    case("t1-n-float", F.fundamental_period, 2.5, exc=TE, match="n must be an integer"),
    case("matrix-n-1", M.mode_matrix, 1, match="n must be >= 2"),
    case("matrix-dense-limit", M.mode_matrix, 40_000, match=r"n has N = 40000.*12\.8 GB"),
    # ------------------------------------------------------------------ recurrence: classify
    case("classify-R-str", R.classify, "a", exc=TE, match="R must be a real number"),
    case("classify-R-none", R.classify, None, exc=TE, match="R must be a real number"),
    case("classify-R-bool", R.classify, True, exc=TE, match="R must be a real number"),
    case("classify-R-inf", R.classify, float("inf"), match="R must be finite or NaN"),
    case("classify-depth-str", R.classify, 0.9, "a", exc=TE, match="depth must be a real number"),
    case("classify-diverged-str", R.classify, 0.9, 0.1, "no", exc=TE, match="diverged must be True or False"),
    case("classify-diverged-int", R.classify, 0.9, 0.1, 1, exc=TE, match="diverged must be True or False"),
    case("classify-recurrence-2", R.classify, 0.9, recurrence=2.0, match="recurrence must be <= 1"),
    case("classify-recurrence-neg", R.classify, 0.9, recurrence=-0.1, match="recurrence must be >= 0"),
    case("classify-recurrence-str", R.classify, 0.9, recurrence="a", exc=TE, match="recurrence must be a real"),
    case("classify-recurrence-nan", R.classify, 0.9, recurrence=float("nan"), match="recurrence must be finite"),
    case("classify-weak-inverted", R.classify, 0.9, weak=0.9, match="weak must be < recurrence"),
    case("classify-weak-equal", R.classify, 0.9, recurrence=0.6, weak=0.6, match="weak must be < recurrence"),
    case("classify-weak-neg", R.classify, 0.9, weak=-1.0, match="weak must be >= 0"),
    case("classify-weak-str", R.classify, 0.9, weak="a", exc=TE, match="weak must be a real number"),
    case("classify-exchange-2", R.classify, 0.9, exchange=1.5, match="exchange must be <= 1"),
    case("classify-exchange-nan", R.classify, 0.9, exchange=float("nan"), match="exchange must be finite"),
    # ------------------------------------------------------------------ recurrence: metrics and series
    case("rm-period-nan", R.recurrence_metrics, TT, FF, 10 * T1, float("nan"), match="period must be finite"),
    case("rm-period-0", R.recurrence_metrics, TT, FF, 10 * T1, 0.0, match="period must be > 0"),
    case("rm-period-neg", R.recurrence_metrics, TT, FF, 10 * T1, -T1, match="period must be > 0"),
    case("rm-period-str", R.recurrence_metrics, TT, FF, 10 * T1, "T1", exc=TE, match="period must be a real"),
    case("rm-trec-0", R.recurrence_metrics, TT, FF, 0.0, T1, match="t_recurrence must be > 0"),
    case("rm-trec-nan", R.recurrence_metrics, TT, FF, float("nan"), T1, match="t_recurrence must be finite"),
    case("rm-window-0", R.recurrence_metrics, TT, FF, 10 * T1, T1, window=0.0, match="window must be > 0"),
    case("rm-window-1", R.recurrence_metrics, TT, FF, 10 * T1, T1, window=1.0, match="window must be < 1"),
    case("rm-window-str", R.recurrence_metrics, TT, FF, 10 * T1, T1, window="a", exc=TE, match="window must be"),
    case("rm-t-empty", R.recurrence_metrics, [], [], 10 * T1, T1, match="t must be a non-empty"),
    case("rm-t-2d", R.recurrence_metrics, TT[None], FF[None], 10 * T1, T1, match="t must have 1 dimension"),
    case("rm-t-strings", R.recurrence_metrics, STRS, STRS, 10 * T1, T1, exc=TE, match="t must hold real numbers"),
    case("rm-t-decreasing", R.recurrence_metrics, TT[::-1], FF, 10 * T1, T1, match="t must be strictly increasing"),
    case("rm-fraction-shape", R.recurrence_metrics, TT, FF[:-1], 10 * T1, T1, match="fraction must have the shape"),
    case("rm-fraction-complex", R.recurrence_metrics, TT, FF + 0j, 10 * T1, T1, exc=TE, match="fraction must hold"),
    case("rm-tstop-str", R.recurrence_metrics, TT, FF, 10 * T1, T1, t_stop="a", exc=TE, match="t_stop must be"),
    case("rm-diverged-str", R.recurrence_metrics, TT, FF, 10 * T1, T1, diverged="no", exc=TE, match="diverged must"),
    case("rm-weak-inverted", R.recurrence_metrics, TT, FF, 10 * T1, T1, weak=0.9, match="weak must be < recurrence"),
    case("sf-period-nan", R.smoothed_fraction, TT, FF, float("nan"), match="period must be finite"),
    case("sf-period-0", R.smoothed_fraction, TT, FF, 0, match="period must be > 0"),
    case("sf-t-repeated", R.smoothed_fraction, np.zeros(5), np.zeros(5), T1, match="t must be strictly increasing"),
    case("sf-fraction-shape", R.smoothed_fraction, TT, FF[:3], T1, match="fraction must have the shape of t"),
    case("rt-n-1", R.recurrence_time, 1, match="n must be >= 2"),
    case("rt-n-str", R.recurrence_time, "64", exc=TE, match="n must be an integer"),
    case("rt-n-huge", R.recurrence_time, 10**8, match="n must be <= MAX_N"),
    case("rt-alpha-0", R.recurrence_time, N, 0.0, match="alpha must be non-zero"),
    case("rt-alpha-nan", R.recurrence_time, N, float("nan"), match="alpha must be finite"),
    case("rt-mode-0", R.recurrence_time, N, mode=0, match="mode must be >= 1"),
    case("rt-mode-above", R.recurrence_time, N, mode=N + 1, match="mode must be <= 8"),
    case("rt-amplitude-0", R.recurrence_time, N, amplitude=0.0, match="amplitude must be non-zero"),
    case("rt-amplitude-str", R.recurrence_time, N, amplitude="1", exc=TE, match="amplitude must be a real"),
    case("hr-alpha-0", R.homogeneous_return, N, 0.0, match="alpha must be non-zero"),
    case("hr-n-1", R.homogeneous_return, 1, match="n must be >= 2"),
    case("bi-k-negative", ST.binomial_interval, -1, 10, match="k must be >= 0"),
    case("bi-k-above-n", ST.binomial_interval, 11, 10, match="k must be <= n"),
    case("bi-n-0", ST.binomial_interval, 0, 0, match="n must be >= 1"),
    case("bi-k-float", ST.binomial_interval, 1.5, 10, exc=TE, match="k must be an integer"),
    case("bi-confidence-1", ST.binomial_interval, 1, 10, 1.0, match="confidence must be < 1"),
    case("bi-confidence-nan", ST.binomial_interval, 1, 10, float("nan"), match="confidence must be finite"),
    case("cf-empty", R.class_fractions, [], match="labels must contain at least one draw"),
    case("cf-string", R.class_fractions, "recurrence", exc=TE, match="labels must be an iterable"),
    case("cf-none", R.class_fractions, None, exc=TE, match="labels must be an iterable"),
    case("cf-unknown", R.class_fractions, ["foo"], match="labels must be among"),
    case("cf-numbers", R.class_fractions, [1, 2], match="labels must be among"),
    case("cf-unhashable", R.class_fractions, [["recurrence"]], exc=TE, match="labels must be"),
    case("cf-confidence", R.class_fractions, ["weak"], 2.0, match="confidence must be < 1"),
    # ------------------------------------------------------------------ EnsembleResult.remeasure (via classify)
    case("rem-recurrence-2", ENS.remeasure, recurrence=2.0, match="recurrence must be <= 1"),
    case("rem-recurrence-str", ENS.remeasure, recurrence="a", exc=TE, match="recurrence must be a real number"),
    case("rem-weak-inverted", ENS.remeasure, recurrence=0.6, weak=0.7, match="weak must be < recurrence"),
    case("rem-weak-neg", ENS.remeasure, weak=-0.1, match="weak must be >= 0"),
    case("rem-exchange-2", ENS.remeasure, exchange=2.0, match="exchange must be <= 1"),
    case("rem-window-0", ENS.remeasure, window=0.0, match="window must be > 0"),
    case("rem-window-str", ENS.remeasure, window="x", exc=TE, match="window must be a real number"),
    case("rem-relative-to", ENS.remeasure, relative_to="final", match="relative_to must be one of"),
    # ------------------------------------------------------------------ analysis
    case(
        "ce-not-ensemble",
        A.check_ensemble,
        "x",
        exc=TE,
        match="ens must be an fpulib.ensembles.ensemble.EnsembleResult",
    ),
    case("ranked-strings", A.ranked_R, ["0.5", "0.7"], exc=TE, match="values must hold real numbers"),
    case("ranked-complex", A.ranked_R, [0.5j], exc=TE, match="values must hold real numbers"),
    case("ranked-2d", A.ranked_R, [[0.5, 0.6]], match="values must be an ensemble or a non-empty 1-D"),
    case("ranked-empty", A.ranked_R, [], match="values must be an ensemble or a non-empty 1-D"),
    case("ranked-inf", A.ranked_R, [np.inf], match="values must be finite R or NaN"),
    case("mw-a-str", A.mann_whitney, "a", ENS, exc=TE, match="a must be an array of real numbers"),
    case("mw-b-complex", A.mann_whitney, ENS, [1j, 2j], exc=TE, match="b must hold real numbers"),
    case(
        "cmp-a-int", A.compare_ensembles, 1, ENS, exc=TE, match="a must be an fpulib.ensembles.ensemble.EnsembleResult"
    ),
    case(
        "cmp-b-none",
        A.compare_ensembles,
        ENS,
        None,
        exc=TE,
        match="b must be an fpulib.ensembles.ensemble.EnsembleResult",
    ),
    case("cmp-paired-str", A.compare_ensembles, ENS, ENS, paired="yes", exc=TE, match="paired must be True or False"),
    case("median-2d", A.median_R, [[0.5, 0.6]], match="values must be an ensemble or a non-empty 1-D array"),
    case("median-str", A.median_R, "abc", exc=TE, match="values must"),
    case("median-empty", A.median_R, [], match="values must be an ensemble or a non-empty 1-D array"),
    case("quantiles-q", A.R_quantiles, [0.5, 0.6], [1.5], match="quantiles must be values in"),
    case("quantiles-q-str", A.R_quantiles, [0.5, 0.6], "a", exc=TE, match="quantiles"),
    case("ism-not-ensemble", A.initial_share_metrics, "x", exc=TE, match="ens must be"),
    case("ism-window-0", A.initial_share_metrics, ENS, window=0.0, match="window must be > 0"),
    case("ier-none", A.initial_energy_ratio, None, exc=TE, match="ens must be"),
    # ------------------------------------------------------------------ energy
    case(
        "hs-none",
        EN.hamiltonian_series,
        None,
        exc=TE,
        match="result must be an fpulib.engine.simulate.SimulationResult",
    ),
    case("harmser-str", EN.harmonic_series, "x", exc=TE, match="result must be"),
    case("drift-strings", EN.relative_drift, ["1", "2"], exc=TE, match="h must hold real numbers"),
    case("drift-zero", EN.relative_drift, [0.0, 1.0], match=r"h\[0\] must be finite and non-zero"),
    case("drift-empty", EN.relative_drift, [], match="h must be a non-empty 1-D series"),
    case("drift-2d", EN.relative_drift, [[1.0, 2.0]], match="h must be a non-empty 1-D series"),
    case("barrier-none", EN.barrier_energy, None, exc=TE, match="chain must be an fpulib.engine.models.FPUTChain"),
    case("barrier-alpha-0", EN.barrier_energy, F.eq1_homogeneous(N, 0.0), match="alpha must be non-zero"),
    case("cer-setting-none", EN.conserved_energy_run, None, 0, exc=TE, match="setting must be"),
    case("cer-periods-0", EN.conserved_energy_run, S, 0, periods=0.0, match="periods must be > 0"),
    case("cer-draw-negative", EN.conserved_energy_run, S, -1, match="draw must be >= 0"),
    case("cer-seed-negative", EN.conserved_energy_run, S, 0, seed=-1, match="seed must be in 0 \\.\\. 2147483647"),
    case("mwf-chain", EN.mass_weighted_force, None, X, exc=TE, match="chain must be"),
    case("mwf-x-scalar", EN.mass_weighted_force, CH, 3.0, match="x must have last dimension N = 8"),
    case("mwf-x-length", EN.mass_weighted_force, CH, X[:4], match="x must have last dimension N = 8"),
    case("mwf-x-strings", EN.mass_weighted_force, CH, STRS, exc=TE, match="x must hold real numbers"),
    case("mwf-masses-negative", EN.mass_weighted_force, CH, X, -np.ones(N), match="masses must be 8 positive"),
    case("mwf-masses-strings", EN.mass_weighted_force, CH, X, STRS, exc=TE, match="masses must hold real numbers"),
    case("lw-chain", EN.loop_work, "x", exc=TE, match="chain must be"),
    case("lw-radius-0", EN.loop_work, CH, radius=0.0, match="radius must be > 0"),
    case("lw-radius-nan", EN.loop_work, CH, radius=float("nan"), match="radius must be finite"),
    case("lw-points-4", EN.loop_work, CH, points=4, match="points must be >= 8"),
    case("lw-points-str", EN.loop_work, CH, points="64", exc=TE, match="points must be an integer"),
    case("lw-center-shape", EN.loop_work, CH, center=np.zeros(3), match="center must be 8 finite values"),
    case("lw-center-strings", EN.loop_work, CH, center=STRS, exc=TE, match="center must hold real numbers"),
    case("lw-plane-shape", EN.loop_work, CH, plane=np.zeros((3, N)), match="plane must be two vectors"),
    case("lw-plane-zero", EN.loop_work, CH, plane=np.zeros((2, N)), match="plane vectors must be linearly indep"),
    case("ratio-str", EN.energy_ratio, "x", exc=TE, match="ens must be"),
    case("gq-above-1", EN.growth_quantiles, ENS, [2.0], match="quantiles must be a non-empty list"),
    case("gq-strings", EN.growth_quantiles, ENS, ["0.5"], exc=TE, match="quantiles must hold real numbers"),
    case("gq-empty", EN.growth_quantiles, ENS, [], match="quantiles must be a non-empty list"),
    case("gq-ens", EN.growth_quantiles, None, exc=TE, match="ens must be"),
    case("gap-none", EN.growth_at_peak, None, exc=TE, match="ens must be"),
    case("df-confidence", EN.divergence_fraction, ENS, 1.5, match="confidence must be < 1"),
    case("dt-int", EN.divergence_times, 0, exc=TE, match="ens must be"),
    case("grc-growth-shape", EN.growth_recurrence_correlation, ENS, [1.0], match="growth must have one value per"),
    case("grc-growth-strings", EN.growth_recurrence_correlation, ENS, STRS[:3], exc=TE, match="growth must hold"),
    # ------------------------------------------------------------------ fidelity.run_solver
    case("rs-chain-none", FI.run_solver, None, 10.0, 1.0, "bm6", exc=TE, match="chain must be an fpulib"),
    case("rs-not-conservative", FI.run_solver, CH_NC, 10.0, 1.0, "bm6", match="not conservative"),
    case("rs-t-end-0", FI.run_solver, CH, 0.0, 1.0, "bm6", match="t_end must be > 0"),
    case("rs-t-end-str", FI.run_solver, CH, "10", 1.0, "bm6", exc=TE, match="t_end must be a real number"),
    case("rs-sample-every", FI.run_solver, CH, 10.0, 20.0, "bm6", match="sample_every must be <= 10"),
    case("rs-method", FI.run_solver, CH, 10.0, 1.0, "euler", match="method must be one of"),
    case("rs-dt-str", FI.run_solver, CH, 10.0, 1.0, "bm6", dt="x", exc=TE, match="dt must be a real number"),
    case("rs-rtol-on-bm6", FI.run_solver, CH, 10.0, 1.0, "bm6", rtol=1e-6, match="rtol and atol apply to the SciPy"),
    case("rs-dt-on-rk45", FI.run_solver, CH, 10.0, 1.0, "RK45", dt=0.1, match="dt applies to the splitting"),
    case("rs-rtol-2", FI.run_solver, CH, 10.0, 1.0, "RK45", rtol=2.0, match="rtol must be <= 1"),
    case("rs-repeats-0", FI.run_solver, CH, 10.0, 1.0, "bm6", repeats=0, match="repeats must be >= 1"),
    case("scipy-atol-0", FI.scipy_atol, 0.0, match="rtol must be > 0"),
    case("energy-error-nc", FI.energy_error, CH_NC, X, V, match="not conservative"),
    # ------------------------------------------------------------------ widgets.explorer and run_draw
    case("ex-n-10", W.explorer, n=10, match=r"n must be one of the slider's values 8, 16, 32, 64, 128"),
    case("ex-n-str", W.explorer, n="64", exc=TE, match="n must be one of the slider's values"),
    case("ex-percent-200", W.explorer, percent=200, match=r"percent must be one of the slider's values 0, 0\.1"),
    case("ex-percent-nan", W.explorer, percent=float("nan"), match="percent must be one of the slider's values"),
    case("ex-percent-str", W.explorer, percent="1", exc=TE, match="percent must be one of"),
    case("ex-alpha-5", W.explorer, alpha=5.0, match=r"alpha must be <= 0\.5"),
    case("ex-alpha-0", W.explorer, alpha=0.0, match=r"alpha must be >= 0\.05"),
    case("ex-alpha-nan", W.explorer, alpha=float("nan"), match="alpha must be finite"),
    case("ex-terms-foo", W.explorer, terms="foo", match="terms must be one of 'both', 'linear', 'nonlinear'"),
    case("ex-coupling", W.explorer, coupling="asym", match="coupling must be one of"),
    case("ex-draws-0", W.explorer, draws=0, match="draws must be >= 1"),
    case("ex-draws-huge", W.explorer, draws=10**9, match="draws must be <= 1000"),
    case("ex-draws-str", W.explorer, draws="100", exc=TE, match="draws must be an integer"),
    case("ex-draw-500", W.explorer, draw=500, match="draw must be <= 99"),
    case("ex-draw-negative", W.explorer, draw=-1, match="draw must be >= 0"),
    case("ex-seed-negative", W.explorer, seed=-1, match="seed must be in 0 \\.\\. 2147483647"),
    case("ex-controls-str", W.explorer, controls="percent", exc=TE, match="controls must be a tuple"),
    case("ex-controls-unknown", W.explorer, controls=("speed",), match="controls must be one of"),
    case("rd-setting", W.run_draw, None, exc=TE, match="setting must be an fpulib.ensembles.ensemble.Setting"),
    case("rd-modes-0", W.run_draw, S, modes=0, match="modes must be >= 1"),
    case("rd-span-1", W.run_draw, S, span=1.0, match="span must be > 1.0"),
    case("rd-span-in-window", W.run_draw, S, span=1.2, match=r"span must be > 1.25 \(1 \+ window"),
    case("rd-draw-100", W.run_draw, S, 100, match="draw must be <= 99"),
    case("rd-draws-0", W.run_draw, S, draws=0, match="draws must be >= 1"),
    case("rd-seed-negative", W.run_draw, S, seed=-1, match="seed must be in 0 \\.\\. 2147483647"),
    # ------------------------------------------------------------------ static_slider
    case("ts-setting", SS.tolerance_slider, None, exc=TE, match="setting must be an fpulib.ensembles.ensemble.Setting"),
    case("ts-tolerances-str", SS.tolerance_slider, S, tolerances="10", exc=TE, match="tolerances must be a sequence"),
    case("ts-tolerances-empty", SS.tolerance_slider, S, tolerances=[], match="tolerances must hold 1 to 20"),
    case("ts-tolerances-number", SS.tolerance_slider, S, tolerances=5.0, exc=TE, match="tolerances must be a seq"),
    case("ts-tolerances-200", SS.tolerance_slider, S, tolerances=[1.0, 200.0], match="tolerances must be < 100"),
    case("ts-tolerances-nan", SS.tolerance_slider, S, tolerances=[np.nan], match="tolerances must be finite"),
    case("ts-tolerances-strs", SS.tolerance_slider, S, tolerances=["1"], exc=TE, match="tolerances must be a real"),
    case("ts-tolerances-dup", SS.tolerance_slider, S, tolerances=[1.0, 1.0], match="tolerances must be distinct"),
    case("ts-draws-0", SS.tolerance_slider, S, draws=0, match="draws must be >= 1"),
    case("ts-draws-11", SS.tolerance_slider, S, draws=11, match="draws must be <= 10"),
    case("ts-seed-negative", SS.tolerance_slider, S, seed=-1, match="seed must be in 0 \\.\\. 2147483647"),
    case("ts-title-none", SS.tolerance_slider, S, title=None, exc=TE, match="title must be a str"),
    case("rf-tolerances-str", SS.render_frames, S, "10", exc=TE, match="tolerances must be a sequence"),
    case("rf-draws-0", SS.render_frames, S, draws=0, match="draws must be >= 1"),
    case("rf-ensemble-draws", SS.render_frames, S, draws=3, ensemble_draws=2, match="ensemble_draws must be >= 3"),
    case(
        "rf-reuse-layout", SS.render_frames, S, reuse_layout="yes", exc=TE, match="reuse_layout must be True or False"
    ),
    # ------------------------------------------------------------------ not ours: behaviour that holds on main
    case("sim-chain", F.simulate, None, 10.0, 1.0, match="chain must be an FPUTChain"),
    case("sim-t-end-0", F.simulate, CH, 0.0, 1.0, match="t_end must be > 0"),
    case("sim-t-end-neg", F.simulate, CH, -1.0, 1.0, match="t_end must be > 0"),
    case("sim-t-end-nan", F.simulate, CH, float("nan"), 1.0, match="t_end must be finite"),
    case("sim-t-end-str", F.simulate, CH, "10", 1.0, match="t_end must be a real number"),
    case("sim-t-end-huge", F.simulate, CH, 1e10, 1.0, match="t_end must be <="),
    case("sim-sample-every-0", F.simulate, CH, 10.0, 0.0, match="sample_every must be > 0"),
    case("sim-sample-every-big", F.simulate, CH, 10.0, 20.0, match="sample_every must be <= 10"),
    case("sim-sample-every-str", F.simulate, CH, 10.0, "1", match="sample_every must be a real number"),
    case("sim-method", F.simulate, CH, 10.0, 1.0, method="euler", match="method must be one of"),
    case("sim-method-none", F.simulate, CH, 10.0, 1.0, method=None, match="method must be a string, one of"),
    case("sim-dt-0", F.simulate, CH, 10.0, 1.0, dt=0.0, match="dt must be > 0"),
    case("sim-dt-str", F.simulate, CH, 10.0, 1.0, dt="x", match="dt must be a real number"),
    case("sim-dt-3", F.simulate, CH, 10.0, 4.0, dt=3.0, match="dt must be <= 2"),
    case("sim-rtol-0", F.simulate, CH, 10.0, 1.0, method="RK45", rtol=0.0, match="rtol must be > 0"),
    case("sim-rtol-2", F.simulate, CH, 10.0, 1.0, method="RK45", rtol=2.0, match="rtol must be <= 1"),
    case("sim-atol-neg", F.simulate, CH, 10.0, 1.0, method="LSODA", atol=-1.0, match="atol must be > 0"),
    case("sim-atol-str", F.simulate, CH, 10.0, 1.0, method="DOP853", atol="a", match="atol must be a real"),
    case("sme-modes-0", SIM.simulate_mode_energies, CH, 10.0, 1.0, 0, match="modes must be >= 1"),
    case("sme-modes-above", SIM.simulate_mode_energies, CH, 10.0, 1.0, N + 1, match="modes must be <= 8"),
    case("sme-modes-str", SIM.simulate_mode_energies, CH, 10.0, 1.0, "4", match="modes must be an integer"),
    case("ens-setting", ensemble, None, match="setting must be an fpulib.ensembles.ensemble.Setting"),
    case("ens-draws-0", ensemble, S, 0, match="draws must be >= 1"),
    case("ens-draws-str", ensemble, S, "10", match="draws must be an integer"),
    case("ens-draws-huge", ensemble, S, 10**6, match="draws must be <= 100000"),
    case("ens-seed-negative", ensemble, S, 10, -1, match="seed must be in 0 \\.\\. 2147483647"),
    case("ens-keep-modes-0", ensemble, S, keep_modes=0, match="keep_modes must be >= 1"),
    case("ens-keep-modes-above", ensemble, S, keep_modes=N + 1, match="keep_modes must be <= 8"),
    case("ens-window-0", ensemble, S, window=0.0, match="window must be > 0"),
    case("ens-window-1", ensemble, S, window=1.0, match="window must be < 1"),
    case("ens-workers-0", ensemble, S, workers=0, match="workers must be >= 1"),
    case("ens-workers-huge", ensemble, S, workers=1000, match="workers must be <= 256"),
    case("ens-method", ensemble, S, method="euler", match="method must be one of"),
    case("ens-sample-every-0", ensemble, S, sample_every=0.0, match="sample_every must be > 0"),
    case("ens-dt-big", ensemble, S, dt=5.0, match="dt must be <="),
    case("setting-n-1", Setting, n=1, match="n must be >= 2"),
    case("setting-n-str", Setting, n="64", match="n must be an integer"),
    case("setting-alpha-nan", Setting, alpha=float("nan"), match="alpha must be finite"),
    case("setting-alpha-str", Setting, alpha="a", match="alpha must be a real number"),
    case("setting-percent-100", Setting, percent=100.0, match="percent must be < 100"),
    case("setting-percent-neg", Setting, percent=-1.0, match="percent must be >= 0"),
    case("setting-terms", Setting, terms="foo", match="terms must be one of"),
    case("setting-coupling", Setting, coupling="x", match="coupling must be one of"),
    case("setting-mode-0", Setting, mode=0, match="mode must be >= 1"),
    case("setting-mode-above", Setting, n=N, mode=N + 1, match="mode must be <= 8"),
    case("setting-amplitude-nan", Setting, amplitude=float("nan"), match="amplitude must be finite"),
    case("setting-amplitude-str", Setting, amplitude="1", match="amplitude must be a real number"),
    case("cache-name", C.cached_arrays, "bad name!", {}, _never, match="name must be a short identifier"),
    case("cache-name-int", C.cached_arrays, 123, {}, _never, match="name must be a short identifier"),
    case("cache-params", C.cached_arrays, "ok", {"a": object()}, _never, exc=TE, match=r"params: params\['a'\] is a"),
    case("th-recurrence-0", CL.Thresholds, recurrence=0.0, match="recurrence must be > 0"),
    case("th-recurrence-big", CL.Thresholds, recurrence=1.5, match="recurrence must be <= 1"),
    case("th-recurrence-str", CL.Thresholds, recurrence="a", match="recurrence must be a real number"),
    case("th-weak-inverted", CL.Thresholds, weak=0.9, match="weak must be < recurrence"),
    case("th-weak-0", CL.Thresholds, weak=0.0, match="weak must be > 0"),
    case("th-window-0", CL.Thresholds, window=0.0, match="window must be > 0"),
    case("th-window-big", CL.Thresholds, window=0.6, match="window must be <= 0.5"),
    case("ds-threshold", D.success, [0.9], [0.1], [False], 2.0, match="threshold must be <= 1"),
    case("ds-threshold-str", D.success, [0.9], [0.1], [False], "a", match="threshold must be a real number"),
    case("dg-coupling", D.grid_plan, "foo", match="coupling must be one of"),
    case("dg-alpha", D.grid_plan, "symmetric", alpha=float("nan"), match="alpha must be finite"),
    case("bg-coupling", D.build_grid, "foo", {}, match="coupling must be one of"),
    case("bg-empty", D.build_grid, "symmetric", {}, match="ensembles must hold at least one"),
    case("fl-iterations", ST.fit_logistic, [1.0, 2.0], [1, 2], [2, 2], iterations=0, match="iterations must be >= 1"),
    case("fl-k-shape", ST.fit_logistic, [1.0, 2.0], [1], [2], match="k must have last axis"),
    case("lt-level", ST.level_tolerance, 0.0, -1.0, 0.0, match="level must be > 0"),
    case("ct-level", ST.crossing_tolerance, [1.0, 2.0], [1, 0], [2, 2], 1.5, match="level must be < 1"),
    case("ic-n", D.ideal_check, 1, match="n must be >= 2"),
    case("ic-mode", D.ideal_check, N, mode=0, match="mode must be >= 1"),
    case("fpl-lengths", ST.fit_power_law, [1, 2], [1.0], match="n and tau must be 1-D arrays of one length"),
]


#: Cases that waited for the solver and ensemble fixes of the same issue (misleading dt messages, options
#: ignored on the other path, Setting fields that can never run, t_end checked before any work).
CASES += [
    case(
        "sim-dt-above-sample-every",
        F.simulate,
        CH,
        10.0,
        0.3,
        exc=(TE, VE),
        match=r"(?s)^(?!.*got 0\.5).*(sample_every|dt)",
    ),
    case(
        "sim-dt-tiny-readable",
        F.simulate,
        CH,
        10.0,
        1.0,
        dt=1e-300,
        exc=(TE, VE),
        match=r"(?s)^(?=.*\bdt\b).{0,200}$",
    ),
    case(
        "sim-dt-on-rk45",
        F.simulate,
        CH,
        10.0,
        1.0,
        method="RK45",
        dt="x",
        exc=(TE, VE),
        match=r"\bdt\b",
    ),
    case(
        "sim-rtol-on-bm6",
        F.simulate,
        CH,
        10.0,
        1.0,
        method="bm6",
        rtol="x",
        exc=(TE, VE),
        match="rtol",
    ),
    case(
        "setting-alpha-0",
        Setting,
        alpha=0.0,
        exc=(TE, VE),
        match="alpha",
    ),
    case(
        "setting-amplitude-0",
        Setting,
        amplitude=0.0,
        exc=(TE, VE),
        match="amplitude",
    ),
    case(
        "setting-n-huge",
        Setting,
        n=10**7,
        exc=(TE, VE),
        match=r"\bn\b",
    ),
    case(
        "ens-sample-every-tiny",
        ensemble,
        S,
        sample_every=1e-6,
        exc=(TE, VE),
        match="sample_every",
    ),
    case(
        "ens-t-end-before-work",
        ensemble,
        S,
        t_end=-1.0,
        exc=(TE, VE),
        match="t_end",
    ),
]


class WorkStarted(Exception):
    """Raised by the tripwires: a simulation or a recurrence-time search began before the error."""


@pytest.fixture
def tripwire(monkeypatch):
    def trip(*args, **kwargs):
        raise WorkStarted("work started before the bad input was refused")

    monkeypatch.setattr(R, "_recurrence_time", trip)
    monkeypatch.setattr(SIM, "_integrate", trip)
    monkeypatch.setattr(SIM, "simulate", trip)
    monkeypatch.setattr(ENS_MOD, "run_mode_energy", trip)  # simulate_draw runs one chain
    monkeypatch.setattr(ENS_MOD, "run_mode_energies", trip)  # ensembles and sweeps run batches
    monkeypatch.setattr(SIM, "run_mode_energies", trip)
    monkeypatch.setattr(SIM, "simulate_mode_energies_batch", trip)
    monkeypatch.setattr(FI, "simulate", trip)
    monkeypatch.setattr(R, "simulate", trip)


def _check(fn, args, kwargs, exc, match):
    with pytest.raises(exc) as info:
        fn(*args, **kwargs)
    assert re.search(match, str(info.value)), f"message {str(info.value)!r} does not match {match!r}"


@pytest.mark.timeout(5)
@pytest.mark.parametrize(("fn", "args", "kwargs", "exc", "match"), CASES)
def test_bad_input_is_refused_naming_the_parameter(tripwire, fn, args, kwargs, exc, match):
    _check(fn, args, kwargs, exc, match)


def test_the_table_is_large_enough():
    assert len(CASES) >= 150


def test_wrong_types_are_both_type_and_value_errors():
    # older callers catch ValueError; a wrong type is also a TypeError
    with pytest.raises(TypeError) as info:
        F.eq1_homogeneous(N, x0=STRS)
    assert isinstance(info.value, ValueError)


def test_nan_R_is_diverged_not_broken():
    # NaN is recurrence_metrics' R of a run that never reached its window: it did not "break"
    assert R.classify(float("nan")) == "diverged"
    assert R.classify(float("nan"), diverged=True) == "diverged"
    # the default weak threshold follows a lower recurrence threshold (design.success uses 0.5)
    assert R.classify(0.55, recurrence=0.5) == "recurrence" and R.classify(0.45, recurrence=0.5) == "broken"
    assert R.classify(0.35, recurrence=0.3) == "recurrence" and R.classify(0.25, recurrence=0.3) == "broken"


def test_valid_numbers_unchanged():
    # valid inputs give the same bits as the plain computation they wrap
    x = np.sin(np.arange(1, N + 1) * 0.3)
    ch = F.eq1_homogeneous(N, x0=list(x), v0=np.arange(N))  # lists and int arrays still convert
    assert np.array_equal(ch.x0, x) and ch.v0.dtype == np.float64
    i = np.arange(1, N + 1)
    s = np.sqrt(2.0 / (N + 1)) * np.sin(np.pi * np.outer(i, i) / (N + 1))
    w = 2.0 * np.sin(np.pi * i / (2 * (N + 1)))
    q, p = x @ s, x @ s
    assert np.array_equal(F.mode_energies(x, x), 0.5 * (p * p + (w * q) ** 2))


_LIMIT_SCRIPT = textwrap.dedent(
    """
    import resource, re, sys
    import numpy as np
    import fpulib as F
    vm = int(re.search(r"VmSize:\\s+(\\d+) kB", open("/proc/self/status").read()).group(1)) * 1024
    resource.setrlimit(resource.RLIMIT_AS, (vm + 600 * 2**20, resource.RLIM_INFINITY))
    calls = {
        "tolerant_chain": lambda: F.tolerant_chain(10**8, seed=0),
        "mode_energies": lambda: F.mode_energies(np.zeros((1, 40000)), np.zeros((1, 40000))),
        "project": lambda: F.project(np.zeros(40000)),
        "mode_frequencies": lambda: F.mode_frequencies(10**9),
        "draw_tolerances": lambda: F.draw_tolerances(10**9, 1.0, 0),
    }
    for name, call in calls.items():
        try:
            call()
        except ValueError as exc:
            print(name, "ValueError", str(exc).replace("\\n", " "))
        except MemoryError:
            print(name, "MemoryError")
        else:
            print(name, "accepted")
    """
)


@pytest.mark.slow
@pytest.mark.timeout(120)
def test_huge_requests_are_refused_before_allocating():
    # under an address-space limit 600 MB above the imports, an allocation shows as MemoryError
    out = subprocess.run(
        [sys.executable, "-c", _LIMIT_SCRIPT], capture_output=True, text=True, timeout=110, check=True
    ).stdout
    lines = dict(line.split(" ", 1) for line in out.strip().splitlines())
    assert re.match(r"ValueError n must be <= MAX_N = \d+ .*~4\.0 GB", lines["tolerant_chain"]), lines
    assert re.match(r"ValueError x has N = 40000 .*12\.8 GB.*MAX_MODE_N = \d+", lines["mode_energies"]), lines
    assert re.match(r"ValueError x has N = 40000 .*MAX_MODE_N", lines["project"]), lines
    assert re.match(r"ValueError n must be <= MAX_N", lines["mode_frequencies"]), lines
    assert re.match(r"ValueError n must be <= 1000001", lines["draw_tolerances"]), lines
    assert MAX_N >= 128 and M.MAX_MODE_N >= 128  # the book's largest chain is N = 128
