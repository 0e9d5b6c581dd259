"""The ledger's effect-size statistics against independent computations (issue 31).

* :func:`fpulib.ensembles.stats.paired_bootstrap` against the exact bootstrap distribution, enumerated over
  every one of the ``n^n`` resamples of a small sample, and against ``scipy.stats.bootstrap``;
* :func:`fpulib.claims.tau_fit` on a known logistic curve, and :func:`fpulib.claims.tau_ratio`'s replicates
  against a per-replicate loop over the same draw indices (the pairing);
* the headline counts the paper's claims only; the threshold dependence and the second seed's statistic.
"""

import itertools
from dataclasses import replace

import numpy as np
import pytest
from scipy.stats import bootstrap

from fpulib import claims as C
from fpulib.claims.thresholds import BOOTSTRAP_SEED, SECOND_SEED
from fpulib.ensembles.ensemble import Setting, ensemble
from fpulib.ensembles.stats import fit_logistic, fraction_difference, level_tolerance, paired_bootstrap

D = 100


@pytest.fixture(scope="module")
def base():
    return ensemble(Setting(n=8, percent=5.0), draws=6, seed=3, progress=False, workers=1)


def synth(base, k, R=None):
    labels = np.array(["recurrence"] * k + ["broken"] * (D - k))
    R = np.where(labels == "recurrence", 0.9, 0.3) if R is None else np.asarray(R, dtype=float)
    return replace(base, R=R, depth=np.full(D, 0.05), labels=labels)


def test_paired_bootstrap_matches_the_exact_bootstrap_distribution():
    """n = 5 paired draws: all 5^5 = 3125 resamples, each equally likely, give the exact distribution of the
    resampled difference of means; 200 000 random resamples must reproduce its CDF and its quantiles."""
    a = np.array([1.0, 0.0, 1.0, 1.0, 0.0])
    b = np.array([0.0, 0.0, 1.0, 0.0, 1.0])
    exact = np.array([a[list(i)].mean() - b[list(i)].mean() for i in itertools.product(range(5), repeat=5)])
    exact = np.round(exact, 10)  # the atoms k/5 − j/5, free of rounding noise
    res = paired_bootstrap(lambda x, y: x.mean(-1) - y.mean(-1), a, b, n_resamples=200_000, confidence=0.8, seed=1)
    assert res.estimate == pytest.approx(a.mean() - b.mean())
    atoms = np.unique(exact)
    cdf_exact = np.array([np.mean(exact <= x) for x in atoms])
    reps = np.round(res.replicates, 10)
    cdf_boot = np.array([np.mean(reps <= x) for x in atoms])
    assert np.max(np.abs(cdf_exact - cdf_boot)) < 0.005
    assert (res.low, res.high) == pytest.approx(tuple(np.quantile(exact, [0.1, 0.9])), abs=1e-9)


def test_fraction_difference_agrees_with_scipy_bootstrap():
    rng = np.random.default_rng(5)
    a = rng.random(D) < 0.6
    b = a & (rng.random(D) < 0.7)  # paired: b recurs only where a does
    ours = fraction_difference(a, b, n_resamples=20_000, confidence=0.9, seed=2)
    ref = bootstrap(
        (a.astype(float), b.astype(float)),
        lambda x, y, axis: x.mean(axis) - y.mean(axis),
        paired=True,
        vectorized=True,
        n_resamples=20_000,
        confidence_level=0.9,
        method="percentile",
        random_state=3,
    ).confidence_interval
    assert ours.estimate == pytest.approx(a.mean() - b.mean())
    assert ours.low == pytest.approx(ref.low, abs=0.01) and ours.high == pytest.approx(ref.high, abs=0.01)


def test_paired_bootstrap_rejects_unpaired_samples():
    with pytest.raises(ValueError, match="same number of draws"):
        paired_bootstrap(lambda x, y: x.mean(-1), np.ones(5), np.ones(6))
    with pytest.raises(ValueError, match="1-D samples of one length"):
        fraction_difference(np.ones(5), np.ones(4))


def test_tau_fit_recovers_a_known_logistic_curve():
    """Recurring fractions drawn exactly from P = logistic(2 − 3 ln τ) (rounded to 1/D for D = 20 000): τ_90 is
    where 2 − 3 ln τ = ln 9."""
    percents = np.array([0.1, 0.25, 0.5, 1.0, 2.0, 5.0, 10.0])
    d = 20_000
    p = 1 / (1 + np.exp(-(2 - 3 * np.log(percents))))
    ok = np.arange(d)[None, :] < np.round(p * d)[:, None]
    (tau,) = C.tau_fit(percents, ok)
    assert float(tau) == pytest.approx(np.exp((2 - np.log(9)) / 3), rel=5e-3)


def test_tau_ratio_replicates_resample_both_models_with_one_set_of_draws():
    rng = np.random.default_rng(0)
    percents = np.array(C.TAU_LEVELS)
    u = rng.random(D)  # one latent robustness per draw: the pairing
    p_sym = 1 / (1 + np.exp(-(1.0 - 2.0 * np.log(percents))))
    ok_sym = u[None, :] < p_sym[:, None]
    ok_asym = u[None, :] < (p_sym * 0.9)[:, None]
    ratio, t_asym, t_sym = C.tau_ratio(percents, ok_asym, ok_sym)
    idx = np.random.default_rng(BOOTSTRAP_SEED).integers(0, D, size=(C.BOOTSTRAP_RESAMPLES, D))
    x = np.log(percents)
    for j in (0, 1, 17, C.BOOTSTRAP_RESAMPLES - 1):  # a plain loop: one replicate at a time
        taus = []
        for ok in (ok_asym, ok_sym):
            a, b = fit_logistic(x, ok[:, idx[j]].sum(-1).astype(float), np.full(x.size, D, dtype=float))
            taus.append(float(level_tolerance(a, b, 0.9)))
        assert ratio.replicates[j] == pytest.approx(taus[0] / taus[1], rel=1e-9)
        assert t_sym.replicates[j] == pytest.approx(taus[1], rel=1e-9)
    assert ratio.estimate == pytest.approx(t_asym.estimate / t_sym.estimate)
    assert ratio.high < 1  # the asymmetric draws recur in a subset of the symmetric ones'


def test_headline_counts_only_the_papers_claims():
    hypotheses = {c.id for c in C.CLAIMS if not c.paper}
    assert {"C0", "C10", "C11", "C12", *(f"RC{i}" for i in range(1, 9))} == hypotheses
    # every hypothesis is marked as the book's reading, or rests on another paper
    assert all(c.claim.startswith("(Implicit)") or c.id.startswith("RC") for c in C.CLAIMS if not c.paper)
    ev = [C.Evaluation(c, {}, "", "disagrees" if not c.paper else "agrees") for c in C.CLAIMS]
    h = C.headline(ev)
    assert h["claims"] == len(C.CLAIMS) - len(hypotheses) == h["agrees"]
    assert h["disagrees"] == h["partly"] == 0 and set(h["hypotheses"]) == hypotheses
    ev = [replace(e, verdict="partly") if e.claim.id == "C2" else e for e in ev]
    assert C.headline(ev)["partly"] == 1


def test_dependence_names_the_verdict_at_each_threshold(base):
    """C2 on draws with R = linspace(0.45, 0.99): the fraction with R at or above r, against "more than 85 %"."""
    R = np.linspace(0.45, 0.99, D)
    ledger = C.Ledger(loader=lambda s: synth(base, 60, R)).subset(["C2"])
    got = {r: ledger.evaluate("C2", C.grid_thresholds(r)).verdict for r in C.SENSITIVITY_RECURRENCES}
    fractions = {r: np.mean(R >= r) for r in C.SENSITIVITY_RECURRENCES}
    assert got == {r: C.rules.verdict_representative({"recurrence": (f, 0, f + 0.1)}) for r, f in fractions.items()}
    text = ledger.dependence("C2")
    assert got == {0.5: "agrees", 0.6: "disagrees", 0.7: "disagrees", 0.8: "disagrees", 0.9: "disagrees"}
    assert text == "threshold-dependent: agrees at R ≥ 0.5, disagrees at R ≥ 0.6–0.9"
    flat = C.Ledger(loader=lambda s: synth(base, 100, np.full(D, 0.95))).subset(["C2"])
    assert flat.dependence("C2") == ""
    assert C.grid_thresholds(0.5).weak == pytest.approx(0.4) and C.grid_thresholds(0.8).weak == 0.5


def test_second_seed_is_shown_beside_the_first(base):
    loaded = []

    def second(setting):
        loaded.append(setting)
        return synth(base, 40)

    ledger = C.Ledger(loader=lambda s: synth(base, 61), replicate_loader=second).subset(["C1", "C2"])
    ev = ledger.evaluate("C2")
    assert "61%" in ev.text and ev.replication.startswith(f"seed {SECOND_SEED}: recurrence 40%")
    assert ev.replication.endswith("(disagrees)") and loaded == [Setting(percent=1.0)]
    assert ledger.evaluate("C1").replication == ""  # not a replicated claim
    assert ledger.evaluate("C2", replicate=False).replication == ""
    assert set(C.REPLICATED_CLAIMS) == {c.id for c in C.CLAIMS if c.replicate}


def test_a_verdict_that_depends_on_the_choice_of_R_shows_both(base):
    """R is the peak share of the *current* harmonic energy; R₀ that of E(0).  With E(0) doubled in the stored
    reference (the same runs, another denominator), R₀ is about half of R: C2 ("more than 85 % recur") agrees by
    R and disagrees by R₀, and the ledger shows the R₀ statistic beside R's.  The R₀ verdict is the rule applied
    to the draws re-measured by :meth:`EnsembleResult.remeasure` directly, and an ensemble whose two measures
    agree shows nothing extra."""
    assert np.all(base.labels == "recurrence")  # the precondition: N = 8 at ±5 % recurs by R
    doubled = replace(base, reference=2 * base.reference)
    ledger = C.Ledger(loader=lambda s: doubled).subset(["C2"])
    ev = ledger.evaluate("C2", replicate=False, by_initial=True)
    R0, t_peak, depth, labels = doubled.remeasure(relative_to="initial")
    assert np.all(R0 < 0.6) and np.all(R0 > 0.4)
    direct = ledger.claim("C2").evaluate({"1": replace(doubled, R=R0, t_peak=t_peak, depth=depth, labels=labels)})
    assert (ev.verdict, direct.verdict) == ("agrees", "disagrees")
    assert ev.by_initial.startswith("by $R_0$") and ev.by_initial.endswith("(disagrees)")
    assert direct.values.get("short", direct.text) in ev.by_initial and ev.by_initial in ev.detail
    same = C.Ledger(loader=lambda s: base).subset(["C2"]).evaluate("C2", replicate=False, by_initial=True)
    assert same.verdict == "agrees" and same.by_initial == ""
    assert ledger.evaluate("C2", replicate=False).by_initial == ""
    assert ledger.evaluate_all(dependence=True)[0].by_initial == ev.by_initial
    # R₀ without the sensitivity grid, and the grid without R₀
    alone = ledger.evaluate_all(by_initial=True)[0]
    assert alone.by_initial == ev.by_initial and not alone.dependence
    assert ledger.evaluate_all(dependence=True, by_initial=False)[0].by_initial == ""
    with pytest.raises(TypeError, match="by_initial must be"):
        ledger.evaluate_all(by_initial="yes")
