"""(a) Work–precision: every integrator on the paper's N = 64 chain over 1.2 T_R against a tight DOP853
reference.  The chain, the reference, SciPy's defaults, the best-of-N timing and the E_k error are
:mod:`fpulib.studies.fidelity`'s, shared with the solver-fidelity chapter."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from functools import partial

import numpy as np

import fpulib as F
from fpulib.engine.forces import acceleration_into
from fpulib.engine.integrators.splitting import DEFAULT_DT, DEFAULT_SCHEME, SCHEMES
from fpulib.ensembles.recurrence import WINDOW, recurrence_time, smoothed_fraction
from fpulib.studies.fidelity import (
    ALPHA,
    H_DRIFT_CHAIN,
    H_DRIFT_LIMIT,
    MODES,
    ONCE_ABOVE,
    REFERENCE,
    SCIPY_DEFAULT_ATOL,
    SCIPY_DEFAULT_RTOL,
    N,
    best_of,
    mode_energy_error,
    scipy_atol,
)

from .common import fmt_e, fmt_s, fmt_x, log, table
from .config import Config

PROBE_FRACTION = 0.02  # share of the window a SciPy run is first probed on, to project its cost
PIECES = 4  # windows of a probed / extrapolated SciPy run, spread over the run


@dataclass
class Problem:
    """The work–precision problem: the paper's chain over ``window`` T_R and its reference solution."""

    chain: F.FPUTChain
    t_rec: float
    t1: float
    t_end: float
    sample_every: float
    e0: float  # Σ_k E_k(0)
    h0: float  # H(0)
    ref_x: np.ndarray = field(repr=False)
    ref_v: np.ndarray = field(repr=False)
    ref_e: np.ndarray = field(repr=False)  # E_1..E_4 of the reference at the samples
    ref_seconds: float = math.nan
    ref_nfev: int = 0


@dataclass
class Row:
    """One work–precision measurement."""

    method: str
    setting: str
    seconds: float
    runs: int
    nfev: float
    error: float  # max_{s, k<=4} |E_k - E_k,ref| / Σ E(0)
    h_error: float  # max |H/H0 - 1|
    share: float  # max of the smoothed E_1/ΣE_k in [(1 - WINDOW) T_R, t_end]
    growth: float  # ΣE(t_end)/ΣE(0)
    kind: str  # "scheme", "scipy" or "reference"
    note: str = ""
    nominal: float = math.nan  # nominal step of a splitting scheme
    used_dt: float = math.nan  # the step it used
    rtol: float = math.nan  # SciPy's tolerances
    atol: float = math.nan

    def as_json(self) -> dict:
        """The row for ``results.json`` (keys: :data:`fpulib.studies.fidelity.BENCHMARK_ROW_KEYS`)."""
        scheme = self.kind == "scheme"
        return {
            "method": self.method.removesuffix(" (reference)"),
            "kind": self.kind,
            "setting": self.setting,
            "dt": self.nominal if scheme else None,
            "used_dt": self.used_dt if scheme else None,
            "rtol": None if scheme else self.rtol,
            "atol": None if scheme else self.atol,
            "seconds": self.seconds,
            "runs": self.runs,
            "nfev": self.nfev,
            "ek_error": self.error,
            "h_error": self.h_error,
            "share": self.share,
            "growth": self.growth,
            "extrapolated": "extrap" in self.note,
            "note": self.note,
        }


def score(prob: Problem, x, v, start: int = 0, against=None) -> tuple[float, float, float, float]:
    """``(error, h_error, share, growth)`` of the states ``x, v`` at reference samples ``start, start+1, ...``.

    The error is against the reference's E_1..E_4, or against ``against`` when given.
    """
    e = F.mode_energies(x, v, modes=MODES)
    target = prob.ref_e if against is None else against
    error = mode_energy_error(e, target[start : start + len(e)], prob.e0)
    h_error = float(np.max(np.abs(prob.chain.hamiltonian(x, v) / prob.h0 - 1.0)))
    if start:  # a piece of the run: the recurrence and the end of the run are not in it
        return error, h_error, math.nan, math.nan
    t = np.arange(len(x)) * prob.sample_every
    total = F.harmonic_energy(x, v)
    f = smoothed_fraction(t, e[:, 0] / total, prob.t1)
    near = t >= (1.0 - WINDOW) * prob.t_rec
    share = float(f[near].max()) if near.any() else math.nan
    return error, h_error, share, float(total[-1] / total[0])


def make_problem(cfg: Config) -> Problem:
    chain = F.eq1_homogeneous(N, ALPHA)
    t_rec = recurrence_time(N, ALPHA)
    t1 = F.fundamental_period(N)
    t_end, sample_every = cfg.window * t_rec, t1 / 4
    log(f"(a) reference: DOP853 rtol {REFERENCE['rtol']:g} over {cfg.window} T_R")
    start = time.perf_counter()
    ref = F.simulate(chain, t_end, sample_every, **REFERENCE)
    seconds = time.perf_counter() - start
    if not ref.success:
        raise RuntimeError(f"the reference run failed: {ref.message}")
    return Problem(
        chain=chain,
        t_rec=t_rec,
        t1=t1,
        t_end=t_end,
        sample_every=sample_every,
        e0=float(F.harmonic_energy(chain.x0, chain.v0)),
        h0=float(chain.hamiltonian(chain.x0, chain.v0)),
        ref_x=ref.x,
        ref_v=ref.v,
        ref_e=F.mode_energies(ref.x, ref.v, modes=MODES),
        ref_seconds=seconds,
        ref_nfev=ref.nfev,
    )


#: (a): a splitting scheme's run (20–300 ms) is timed best of this many; one of 3 was often a
#: time slice short on this virtual machine (the default's best of 3 moved 36–44 ms between runs).
SCHEME_REPEATS = 9


def scheme_row(prob: Problem, scheme: str, dt: float) -> Row:
    run = partial(F.simulate, prob.chain, prob.t_end, prob.sample_every, method=scheme, dt=dt)
    seconds, runs, res = best_of(run, repeats=SCHEME_REPEATS)
    used_dt = res.options["dt"]
    if not res.success:
        return Row(scheme, f"{dt:g}", seconds, runs, res.nfev, *([math.nan] * 4), "scheme", res.message, dt, used_dt)
    used = f"{dt:g} ({used_dt:.4g})"
    return Row(scheme, used, seconds, runs, res.nfev, *score(prob, res.x, res.v), "scheme", nominal=dt, used_dt=used_dt)


def scipy_pieces(prob: Problem, method: str, rtol: float, fraction: float):
    """Run ``fraction`` of the window as PIECES pieces centred in equal parts of it, each started
    from the reference state there.  Returns ``(seconds, nfev, error, h_error, share)``: seconds and
    nfev extrapolated linearly to the whole window, the errors of the pieces, and the share of the
    window the pieces cover."""
    intervals = len(prob.ref_x) - 1
    length = max(1, round(fraction * intervals / PIECES))
    seconds = nfev = error = h_error = 0.0
    for j in range(PIECES):
        start = max(0, round((j + 0.5) * intervals / PIECES - length / 2))
        chain = prob.chain.with_initial_state(prob.ref_x[start], prob.ref_v[start])
        t0 = time.perf_counter()
        res = F.simulate(
            chain, length * prob.sample_every, prob.sample_every, method=method, rtol=rtol, atol=scipy_atol(rtol)
        )
        seconds += time.perf_counter() - t0
        nfev += res.nfev
        e, h, _, _ = score(prob, res.x, res.v, start)
        error, h_error = max(error, e), max(h_error, h)
    scale = intervals / (PIECES * length)
    return seconds * scale, nfev * scale, error, h_error, PIECES * length / intervals


def scipy_row(prob: Problem, method: str, rtol: float, cap: float) -> Row:
    setting = f"{rtol:g}" + (f" (atol {SCIPY_DEFAULT_ATOL:g}, SciPy default)" if rtol == SCIPY_DEFAULT_RTOL else "")
    projected = scipy_pieces(prob, method, rtol, PROBE_FRACTION)[0]
    if projected <= cap:
        run = partial(
            F.simulate, prob.chain, prob.t_end, prob.sample_every, method=method, rtol=rtol, atol=scipy_atol(rtol)
        )
        seconds, runs, res = best_of(run)
        note = "" if res.success else res.message
        tol = {"rtol": rtol, "atol": scipy_atol(rtol)}
        return Row(method, setting, seconds, runs, res.nfev, *score(prob, res.x, res.v), "scipy", note, **tol)
    fraction = min(0.5, max(PROBE_FRACTION, 0.25 * cap / projected))
    seconds, nfev, error, h_error, measured = scipy_pieces(prob, method, rtol, fraction)
    note = f"extrapolated from {measured:.1%} of the window (errors: lower bounds)"
    tol = {"rtol": rtol, "atol": scipy_atol(rtol)}
    return Row(method, setting, seconds, 1, nfev, error, h_error, math.nan, math.nan, "scipy", note, **tol)


def reference_check(prob: Problem) -> tuple[Row, float]:
    """The reference as a row, its error measured against bm6 at a quarter of the default step, and
    how far that bm6 run is from bm6 at an eighth of it (its own error)."""
    fine = [
        F.simulate(prob.chain, prob.t_end, prob.sample_every, method=DEFAULT_SCHEME, dt=DEFAULT_DT / k) for k in (4, 8)
    ]
    e_fine = F.mode_energies(fine[0].x, fine[0].v, modes=MODES)
    fine_floor = score(prob, fine[1].x, fine[1].v, against=e_fine)[0]
    error, h_error, share, growth = score(prob, prob.ref_x, prob.ref_v, against=e_fine)
    row = Row(
        "DOP853 (reference)",
        f"{REFERENCE['rtol']:g} (atol {REFERENCE['atol']:g})",
        prob.ref_seconds,
        1,
        prob.ref_nfev,
        error,
        h_error,
        share,
        growth,
        "reference",
        f"error against {DEFAULT_SCHEME} dt {DEFAULT_DT / 4:g}",
        rtol=REFERENCE["rtol"],
        atol=REFERENCE["atol"],
    )
    return row, fine_floor


def rhs_seconds(chain: F.FPUTChain, calls: int = 20_000) -> float:
    """Seconds per call of the right-hand side that fpulib gives ``solve_ivp`` (the body of ``rhs`` in
    ``fpulib.engine.integrators.scipy_ivp``, repeated here), best of 3: no SciPy method can cost less per evaluation."""
    n = chain.n
    lin, nl, bonds = (np.ascontiguousarray(a) for a in (chain.linear, chain.nonlinear, chain.bonds))
    acc, scratch = np.empty(n), np.empty(n + 1)
    state = np.concatenate((chain.x0, chain.v0))

    def rhs(_t, y):
        x = np.ascontiguousarray(y[:n])
        acceleration_into(x, lin, nl, bonds, chain.alpha, acc, scratch)
        return np.concatenate((y[n:], acc))

    def many():
        for _ in range(calls):
            rhs(0.0, state)

    return best_of(many, 3, math.inf)[0] / calls


def section(cfg: Config) -> tuple[str, dict]:
    prob = make_problem(cfg)
    rows = []
    assert set(cfg.scheme_steps) == set(SCHEMES), "every splitting scheme gets rows"
    for scheme, steps in cfg.scheme_steps.items():
        for dt in steps:
            log(f"(a) {scheme} dt {dt:g}")
            rows.append(scheme_row(prob, scheme, dt))
    ref_row, fine_floor = reference_check(prob)
    for method, rtols in cfg.scipy_rtols.items():
        for rtol in rtols:
            log(f"(a) {method} rtol {rtol:g}")
            rows.append(scipy_row(prob, method, rtol, cfg.scipy_cap))
    rows.append(ref_row)
    default = next(r for r in rows if r.method == DEFAULT_SCHEME and r.nominal == DEFAULT_DT)

    body = [
        [
            r.method,
            r.setting,
            fmt_s(r.seconds)
            + ("" if r.runs == 1 else f" (best of {r.runs})")
            + (" *extrap.*" if "extrap" in r.note else ""),
            f"{r.nfev:,.0f}",
            ("≥ " if "lower bound" in r.note else "") + fmt_e(r.error),
            fmt_e(r.h_error),
            "—" if not math.isfinite(r.share) else f"{r.share:.3f}",
            "—" if not math.isfinite(r.growth) else f"{r.growth:.3f}",
            fmt_x(r.seconds / default.seconds),
            r.note,
        ]
        for r in rows
    ]
    headers = [
        "method",
        "step: nominal (used) / rtol",
        "wall time",
        "force evals",
        "E_k error",
        "max abs(H/H0 − 1)",
        "max f near T_R",
        "ΣE(end)/ΣE(0)",
        "wall time ÷ default's",
        "note",
    ]
    verdict, ratio = wp_verdict(rows, default)
    limit_text, limit = step_limit(prob, rows, cfg)
    per_eval = prob.ref_seconds / prob.ref_nfev
    rhs = rhs_seconds(prob.chain)
    cost = (
        f"Cost per force evaluation: {DEFAULT_SCHEME} {default.seconds / default.nfev * 1e9:.0f} ns; DOP853 "
        f"(reference run) {per_eval * 1e6:.1f} µs, of which the right-hand side itself (numba force plus array glue, "
        f"as in `fpulib.engine.integrators.scipy_ivp`) takes {rhs * 1e6:.1f} µs and `solve_ivp`'s own Python stepping "
        f"the remaining {(per_eval - rhs) * 1e6:.1f} µs."
    )
    text = "\n".join(
        [
            f"## (a) Work–precision: homogeneous chain N = {N}, α = {ALPHA}, paper initial state, {cfg.window} T_R",
            "",
            f"T_R = {prob.t_rec:.6g} ({prob.t_rec / prob.t1:.1f} T_1), T_1 = {prob.t1:.6g}; t_end = {prob.t_end:.6g}, "
            f"samples every T_1/4 = {prob.sample_every:.4g} ({len(prob.ref_x)} samples).  "
            f"Every run goes through `fpulib.engine.simulate` and stores the states at the samples.",
            f"E_k error: max over samples and k = 1..{MODES} of abs(E_k − E_k,ref) / ΣE_k(0), against DOP853 at "
            f"rtol {REFERENCE['rtol']:g}, atol {REFERENCE['atol']:g}.  "
            "The step of a splitting scheme is shrunk so that a whole number of steps fits T_1/4 (used step in brackets).  "
            f"f = E_1/ΣE_k smoothed over T_1 (the book's recurrence share); its max is taken on "
            f"[{1 - WINDOW:g} T_R, t_end] (the homogeneous chain returns ≈ 0.96 there).  "
            f"SciPy runs have atol = rtol·1e-2, except at SciPy's default rtol {SCIPY_DEFAULT_RTOL:g}.  "
            f"Wall times: best of {SCHEME_REPEATS} for the splitting schemes and best of 3 for SciPy runs under "
            f"{ONCE_ABOVE:g} s, one run otherwise.  "
            f"A SciPy run is first probed on {PIECES} short pieces of the window (started from the reference state); "
            f"if that projects more than {cfg.scipy_cap:g} s it is measured on longer pieces and *extrapolated* "
            "linearly in time, and its errors (over the pieces only) are lower bounds.",
            "",
            table(headers, body),
            "",
            f"Reference check: the DOP853 reference differs from {DEFAULT_SCHEME} at dt {DEFAULT_DT / 4:g} by "
            f"{ref_row.error:.1e} (its row above), and {DEFAULT_SCHEME} dt {DEFAULT_DT / 4:g} differs from dt "
            f"{DEFAULT_DT / 8:g} by {fine_floor:.1e}: errors of about {ref_row.error:.0e} or below are at the "
            "reference's floor.",
            "",
            cost,
            "",
            verdict,
            "",
            limit_text,
        ]
    )
    summary = {**limit, "wp_ratio": ratio, "default_error": default.error, "default_seconds": default.seconds}
    problem = {
        "n": N,
        "alpha": ALPHA,
        "window": cfg.window,
        "t_recurrence": prob.t_rec,
        "t1": prob.t1,
        "t_end": prob.t_end,
        "sample_every": prob.sample_every,
        "samples": len(prob.ref_x),
        "modes": MODES,
        "reference": REFERENCE,
        "default": {"method": DEFAULT_SCHEME, "dt": DEFAULT_DT},
        "reference_floor": fine_floor,
    }
    return text, {**summary, "wp_problem": problem, "wp_rows": [r.as_json() for r in rows]}


def fastest_scipy(rows: list[Row], error: float) -> Row | None:
    """The fastest SciPy run (or the reference) with an E_k error ≤ ``error``, or None."""
    good = [r for r in rows if r.kind in ("scipy", "reference") and math.isfinite(r.error) and r.error <= error]
    return min(good, key=lambda r: r.seconds) if good else None


def step_limit(prob: Problem, rows: list[Row], cfg: Config) -> tuple[str, dict]:
    """What limits the ratio of (a): the energy requirement on the strongest mass disorder, per step of the default scheme.

    A longer step is cheaper, and SciPy's error-matched run gets cheaper more slowly (order 8 vs 6),
    so the ratio grows with the step; the step is capped by :data:`fpulib.studies.fidelity.H_DRIFT_LIMIT`.
    """
    chain = F.tolerant_chain(N, ALPHA, **H_DRIFT_CHAIN)
    body, found = [], []
    for r in (r for r in rows if r.kind == "scheme" and r.method == DEFAULT_SCHEME):
        log(f"(a) H drift, ±{H_DRIFT_CHAIN['percent']:g} % mass disorder, {DEFAULT_SCHEME} dt {r.nominal:g}")
        res = F.simulate(chain, prob.t_end, prob.t1, method=DEFAULT_SCHEME, dt=r.nominal)
        h = res.hamiltonian()
        drift = float(np.max(np.abs(h / h[0] - 1.0))) if res.success else math.inf
        best = fastest_scipy(rows, r.error)
        ratio = best.seconds / r.seconds if best else math.nan
        meets = drift <= H_DRIFT_LIMIT
        found.append({"dt": r.nominal, "h_drift": drift, "meets": meets, "ratio": ratio})
        body.append(
            [
                f"{r.nominal:g}" + (" (default)" if r.nominal == DEFAULT_DT else ""),
                fmt_e(r.error),
                fmt_s(r.seconds),
                "—" if best is None else f"{best.method} rtol {best.setting}",
                "—" if best is None else f"{ratio:.0f}×",
                fmt_e(drift),
                "yes" if meets else "**no**",
            ]
        )
    headers = [
        f"{DEFAULT_SCHEME} step",
        "E_k error (homogeneous)",
        "wall time",
        "fastest SciPy run as accurate",
        "SciPy ÷ this",
        f"max abs(H/H0 − 1), ±{H_DRIFT_CHAIN['percent']:g} % masses",
        f"≤ {H_DRIFT_LIMIT:g}",
    ]
    ok = [f for f in found if f["meets"]]
    top = max(ok, key=lambda f: f["dt"]) if ok else None
    closing = (
        f"The longest step that keeps the requirement is {top['dt']:g}: {top['ratio']:.0f}×. "
        if top
        else "No step of the table keeps the requirement. "
    )
    text = "\n".join(
        [
            f"**What limits the ratio.** A longer step of {DEFAULT_SCHEME} is cheaper, and SciPy's error-matched run "
            "gets cheaper more slowly (DOP853 is of order 8, bm6 of order 6), so the ratio grows with the step.  The step "
            f"is capped by the energy requirement of the default (`fpulib.studies.fidelity.H_DRIFT_LIMIT`): max abs(H/H0 − 1) "
            f"≤ {H_DRIFT_LIMIT:g} over {cfg.window} T_R on the strongest mass disorder, Eq. 2 with "
            f"±{H_DRIFT_CHAIN['percent']:g} % in both terms (seed {H_DRIFT_CHAIN['seed']}), whose light sites carry "
            "the fastest modes.",
            "",
            table(headers, body),
            "",
            closing
            + "The per-step cost is the other lever.  A single chain runs in the scalar kernel, which waits on the "
            "latency from one force pass to the next rather than on its arithmetic: the same arithmetic runs about "
            "twice as fast per draw in the batch kernel (section e), which has eight chains to interleave.",
        ]
    )
    return text, {"step_limit": found}


def wp_verdict(rows: list[Row], default: Row) -> tuple[str, float]:
    """The sentence comparing the default with the fastest SciPy run that is as accurate."""
    scipy_rows = [r for r in rows if r.kind in ("scipy", "reference") and math.isfinite(r.error)]
    best = fastest_scipy(rows, default.error)
    if best is not None:
        found = f"the fastest SciPy run reaching an E_k error ≤ the default's is **{best.method} rtol {best.setting}**"
    else:
        best = min(scipy_rows, key=lambda r: r.error)
        found = f"no SciPy run reaches the default's error; the closest is **{best.method} rtol {best.setting}**"
    if "extrap" in best.note:
        found += " (extrapolated)"
    ratio = best.seconds / default.seconds
    text = (
        f"**Default** ({DEFAULT_SCHEME}, dt {default.setting}): E_k error {default.error:.1e} in "
        f"{fmt_s(default.seconds)}; {found}, error {best.error:.1e} in {fmt_s(best.seconds)}: "
        f"**{ratio:.0f}× the default's wall time** (required ≥ 100×, target 300×)."
    )
    return text, ratio
