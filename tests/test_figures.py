"""Every figure helper, rendered at the book's sizes and style: no two tick labels may overlap.

The data are synthetic but shaped like the book's (runs to 1.5 T_R with T_R from 3.8e2 to 3.1e5
model time units, the chapters' panel grids, tick labels and design-grid cells); nothing is
simulated.  The check draws the figure with the Agg backend and compares the window extents of
every drawn, non-empty tick label of every axes (x and y, major and minor) with every other one in
the figure, so labels of neighbouring panels count too; then axis labels, "×10ⁿ" offsets, titles
and legends against the tick labels and each other.  Two boxes overlap when they share more than
1 px in both directions.  Before the fix, the panel figures (Fig. 2A–C, 4A–E, 5A–I, 6A–E) and the
design heat map failed here.
"""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest

from fpulib import claims as C
from fpulib.ensembles.ensemble import EnsembleResult, Setting
from fpulib.ensembles.recurrence import CLASSES, WINDOW
from fpulib.studies import design as D
from fpulib.viz import claims as VC
from fpulib.viz import design as VD
from fpulib.viz import plot as P
from fpulib.viz import readable
from fpulib.viz.book import panel_figure
from fpulib.viz.plot import (
    plot_class_fractions,
    plot_draw,
    plot_mode_energies,
    plot_R_by_setting,
    plot_R_histogram,
    use_book_style,
)

pytestmark = pytest.mark.timeout(60)

#: Homogeneous recurrence times T_R(N) at α = 0.25 (fpulib.ensembles.recurrence.recurrence_time, rounded).
T_R = {8: 377.66, 16: 1898.2, 32: 10130.7, 64: 55580.41, 128: 309575.4}


@pytest.fixture(autouse=True)
def book_style():
    with plt.rc_context():
        use_book_style()
        yield
    plt.close("all")


# --------------------------------------------------------------------------- the check


def tick_labels(fig):
    """``[(name, Text)]`` of every drawn tick label in ``fig`` after a full draw."""
    return readable.tick_labels(fig)


def overlaps(fig, labels=None):
    """Pairs of tick labels whose window extents share more than ``readable.MARGIN`` px in both directions."""
    return readable.tick_overlaps(fig, labels)


def assert_readable(fig):
    """No two tick labels overlap; nor do a tick label, axis label, offset, title or legend and another."""
    labels = tick_labels(fig)
    assert labels, "the figure drew no tick labels: the check would pass vacuously"
    bad = overlaps(fig, labels)
    assert not bad, "tick labels overlap: " + "; ".join(bad)
    bad = readable.label_overlaps(fig, labels)
    assert not bad, "labels, titles or legends overlap: " + "; ".join(bad)
    plt.close(fig)


def test_the_check_sees_overlapping_labels():
    """Injected fault: ten ticks crowded into a narrow axes with long labels must be reported."""
    fig, ax = plt.subplots(figsize=(1.5, 1.5))
    ax.set_xlim(0, 90000)
    ax.set_xticks(np.arange(0, 90001, 10000))
    assert overlaps(fig)
    ax.set_xticks([0, 90000])
    assert not overlaps(fig)
    with pytest.raises(AssertionError, match="legends overlap"):
        ax.plot([0, 1], label="a legend over the tick labels")
        ax.legend(loc=(0.0, -0.3))
        assert_readable(fig)


# --------------------------------------------------------------------------- synthetic data


def fake_ensemble(n=64, percent=1.0, *, draws=12, samples=240, t_recurrence=None, terms="both", seed=0, diverge=()):
    """An EnsembleResult shaped like the book's: samples up to 1.5 T_R, energy leaving mode 1 and returning."""
    rng = np.random.default_rng(seed)
    t_rec = T_R[n] if t_recurrence is None else t_recurrence
    t = np.linspace(0.0, 1.5 * t_rec, samples)
    phase = 2 * np.pi * t / t_rec
    R = np.clip(rng.uniform(0.2, 1.0, draws), 0.0, 0.99)
    e = np.empty((draws, samples, 4))
    for d in range(draws):
        e1 = 0.5 * (1 + np.cos(phase)) * R[d] + (1 - R[d]) * 0.3
        rest = 1 - e1
        e[d] = np.stack([e1, 0.5 * rest, 0.3 * rest, 0.2 * rest], axis=1)
    n_valid = np.full(draws, samples)
    t_stop = np.full(draws, t[-1])
    labels = np.where(R >= 0.8, "recurrence", np.where(R >= 0.5, "weak", "broken")).astype("U16")
    for d in diverge:
        n_valid[d] = samples * 2 // 3
        t_stop[d] = t[n_valid[d] - 1]
        e[d, n_valid[d] :] = np.nan
        R[d] = np.nan
        labels[d] = "diverged"
    return EnsembleResult(
        setting=Setting(n=n, percent=percent, terms=terms),
        seed=0,
        t=t,
        energies=e,
        total=np.nansum(e, axis=2),
        reference=np.ones(draws),
        linear=np.ones((draws, n)),
        nonlinear=np.ones((draws, n)),
        bonds=np.ones((draws, n + 1)),
        n_valid=n_valid,
        t_stop=t_stop,
        R=R,
        t_peak=np.full(draws, t_rec),
        depth=np.full(draws, 0.05),
        labels=labels,
        t_recurrence=t_rec,
        window=WINDOW,
        method="bm6",
    )


def fake_grid(coupling="symmetric", seed=0):
    """A design grid with the book's cells (:func:`fpulib.studies.design.grid_plan`: ±20 % only at N = 8, 16, a few
    tolerances at N = 128): draw d keeps recurrence while ln τ < its own ln τ_d."""
    rng = np.random.default_rng(seed)
    plan = D.grid_plan(coupling)
    sizes = np.array(sorted({s.n for s, _ in plan}))
    percents = np.array(sorted({s.percent for s, _ in plan}))
    shape = (sizes.size, percents.size, max(d for _, d in plan))
    R = np.full(shape, np.nan)
    counts = np.zeros(shape[:2], dtype=int)
    for setting, draws in plan:
        s, j = np.searchsorted(sizes, setting.n), np.searchsorted(percents, setting.percent)
        ln_tau_d = np.log(8.0 / setting.n**0.6) + 0.5 * rng.logistic(size=draws)
        R[s, j, :draws] = np.where(np.log(setting.percent) < ln_tau_d, 0.95, 0.3)
        counts[s, j] = draws
    return D.DesignGrid(coupling, sizes, percents, R, np.zeros(shape), np.zeros(shape, dtype=bool), counts)


# --------------------------------------------------------------------------- plot.py and book.py


@pytest.mark.slow
@pytest.mark.parametrize(
    "sizes, ncols, ylim",
    [
        ((64,) * 9, 3, (-0.02, 1.4)),  # Fig. 5A–I: the 3 × 3 grid of chapter 05, y autoscaled to growing energies
        ((64,) * 3, 3, None),  # Fig. 2A–C, 3D–I
        ((8, 16, 32, 64, 128), 3, None),  # Fig. 4A–E: a different N, so a different T_R, per panel
        ((8, 16, 32, 64, 128), 3, (-0.02, 1.4)),  # Fig. 6A–E
        ((64, 64), 2, "log"),  # chapter 03: two diverged draws on a shared log axis
    ],
)
def test_panel_figure_of_plot_draw(sizes, ncols, ylim):
    diverged = ylim == "log"  # the panels of chapter 03's diverged draws; else each ensemble's median draw
    ensembles = [fake_ensemble(n, 5.0, seed=i, diverge=(1,) if diverged else ()) for i, n in enumerate(sizes)]
    titles = [f"({chr(65 + i)}) N = {n}, ±5 %" for i, n in enumerate(sizes)]
    fig, axes = panel_figure(ensembles, titles, ncols=ncols, draws=[1] * len(sizes) if diverged else None)
    if diverged:
        axes[0, 0].set_yscale("log")
        axes[0, 0].set_ylim(1e-4, 1e3)
    elif ylim is not None:
        axes[0, 0].set_ylim(*ylim)
    assert_readable(fig)


@pytest.mark.slow
def test_plot_draw_and_plot_mode_energies_single_panel():
    ens = fake_ensemble(64, 0.1)
    fig, ax = plt.subplots()
    plot_draw(ax, ens, 0)
    assert_readable(fig)
    # chapter 01's call, and the widgets' (diverged run cut at its stop)
    fig, ax = plt.subplots()
    plot_mode_energies(ax, ens.t, ens.energies[0], 1.0, t_recurrence=ens.t_recurrence, title="Homogeneous chain")
    assert_readable(fig)
    fig, ax = plt.subplots(figsize=(7.0, 3.2), constrained_layout=True)
    k = 150
    plot_mode_energies(
        ax, ens.t[:k], ens.energies[0, :k], 1.0, t_recurrence=ens.t_recurrence, t_stop=ens.t[k - 1], diverged=True
    )
    assert_readable(fig)
    # no T_R known: model time, still readable in a panel a third of the page wide
    fig, ax = plt.subplots(figsize=(2.4, 2.4), constrained_layout=True)
    plot_mode_energies(ax, ens.t, ens.energies[0], 1.0, legend=False)
    assert_readable(fig)


@pytest.mark.slow
def test_time_in_units_of_T_R_labels_t_over_T_R_and_keeps_the_data_in_model_time():
    ens = fake_ensemble(64, 1.0, diverge=(1,))
    fig, axes = plt.subplots(1, 2, figsize=(7.0, 2.4), constrained_layout=True)
    plot_draw(axes[0], ens, 0)
    plot_draw(axes[1], ens, 1)  # diverged
    fig.canvas.draw()
    for ax in axes:
        locs = [loc for loc in ax.get_xticks() if ax.get_xlim()[0] <= loc <= ax.get_xlim()[1]]
        texts = {loc: t.get_text() for loc, t in zip(ax.get_xticks(), ax.get_xticklabels(), strict=True)}
        steps = np.diff(locs) / ens.t_recurrence
        assert np.allclose(steps, steps[0]) and np.isclose(steps[0], (0.1, 0.2, 0.25, 0.5, 1.0)).any()
        assert [float(texts[loc]) for loc in locs] == pytest.approx(np.array(locs) / ens.t_recurrence, abs=1e-12)
        assert texts[min(locs, key=lambda x: abs(x - ens.t_recurrence))] == "1"
        assert ax.get_xlabel() == "time $t / T_R$"
        assert ax.lines[0].get_xdata()[-1] == ens.t[int(ens.n_valid[0 if ax is axes[0] else 1]) - 1]  # model time
    marker = [line for line in axes[0].lines if line.get_linestyle() == ":"]
    assert marker and marker[0].get_xdata()[0] == ens.t_recurrence
    stop = ens.t_stop[1] / ens.t_recurrence
    assert [t.get_text() for t in axes[1].texts] == [f" diverged at {stop:.2f} $T_R$"]


@pytest.mark.slow
def test_model_time_is_written_with_an_offset_from_ten_thousand_on():
    ens = fake_ensemble(128)  # t up to 4.6e5
    fig, ax = plt.subplots(figsize=(2.4, 2.4), constrained_layout=True)
    plot_mode_energies(ax, ens.t, ens.energies[0], 1.0, t_recurrence=ens.t_recurrence, legend=False)
    fig.canvas.draw()
    assert ax.get_xlabel() == "time $t$"
    assert ax.xaxis.get_offset_text().get_text() == r"$\times\mathdefault{10^{5}}\mathdefault{}$"
    drawn = [t.get_text() for t in readable._drawn(ax.xaxis)]
    mantissas = [x.replace("$", "").replace("\\mathdefault{", "").replace("}", "") for x in drawn]
    assert mantissas and all(len(x) <= 3 for x in mantissas), drawn
    small = fake_ensemble(8)  # t < 10^4: plain numbers
    fig, ax = plt.subplots()
    plot_mode_energies(ax, small.t, small.energies[0], 1.0)
    fig.canvas.draw()
    assert ax.xaxis.get_offset_text().get_text() == ""


def test_bad_time_scale_is_refused_before_drawing():
    ens = fake_ensemble()
    _, ax = plt.subplots()
    with pytest.raises(ValueError, match="time_scale"):
        plot_mode_energies(ax, ens.t, ens.energies[0], 1.0, t_recurrence=ens.t_recurrence, time_scale="seconds")
    with pytest.raises(ValueError, match="t_recurrence"):
        plot_mode_energies(ax, ens.t, ens.energies[0], 1.0, time_scale="T_R")
    with pytest.raises(ValueError, match="t_recurrence"):
        plot_mode_energies(ax, ens.t, ens.energies[0], 1.0, t_recurrence=-1.0, time_scale="T_R")
    with pytest.raises(ValueError, match="time_scale"):
        plot_draw(ax, ens, 0, time_scale="T_1")
    assert not ax.lines and P.TIME_SCALES == ("t", "T_R")


def test_plot_R_histogram():
    fig, ax = plt.subplots()
    plot_R_histogram(ax, fake_ensemble(diverge=(3,)).R, title="Eq. 2, tolerance in both terms, ±1 %, 100 draws")
    assert_readable(fig)


@pytest.mark.slow
@pytest.mark.parametrize(
    "labels, figsize, labelsize",
    [
        ([f"±{p:g} %" for p in (0.1, 1.0, 5.0, 10.0)], None, None),  # chapter 02
        ([f"±{p:g} %\n{t}" for t in ("both", "linear", "nonlin.") for p in (1, 5, 10)], (7.0, 3.4), None),  # 03
        ([f"{t}\n±{p:g} %" for t in ("both", "linear", "nonlinear") for p in (1, 5, 10)], (7.0, 3.4), 7.5),  # 05
        ([f"N = {n}" for n in (8, 16, 32, 64, 128)], (6.2, 3.2), None),  # 04
    ],
)
def test_plot_class_fractions_and_R_by_setting(labels, figsize, labelsize):
    ensembles = [fake_ensemble(seed=i, diverge=(0,) if i % 2 else ()) for i in range(len(labels))]
    for helper in (plot_class_fractions, plot_R_by_setting):
        fig, ax = plt.subplots(figsize=figsize, constrained_layout=True)
        helper(ax, ensembles, labels, xlabel="tolerance", title="classes of 100 draws per setting")
        if labelsize:
            ax.tick_params(axis="x", labelsize=labelsize)
        assert_readable(fig)


def test_plot_R_by_setting_trio_of_chapter_05():
    trio_labels = [f"{name}\n±{p:g} %" for p in (1, 5, 10) for name in ("Eq. 5\nboth", "linear\nonly", "Eq. 2\nboth")]
    fig, ax = plt.subplots(figsize=(7.0, 3.4), constrained_layout=True)
    plot_R_by_setting(ax, [fake_ensemble(seed=i) for i in range(9)], trio_labels, title="N = 64")
    ax.tick_params(axis="x", labelsize=7.5)
    assert_readable(fig)


# --------------------------------------------------------------------------- design.py (chapter 09)


@pytest.fixture(scope="module")
def design_data():
    grids = {c: fake_grid(c, seed=i) for i, c in enumerate(D.COUPLINGS)}
    levels = {c: D.tolerance_levels(g, 0.9, 0.8, n_boot=40, seed=0) for c, g in grids.items()}
    laws = {c: D.scaling_law(lv) for c, lv in levels.items()}
    return grids, levels, laws


NAMES = {"symmetric": "Eq. 2 (symmetric)", "asymmetric": "Eq. 5 (asymmetric)"}


@pytest.mark.slow
def test_plot_heatmap(design_data):
    grids, _, _ = design_data
    fig, axes = plt.subplots(2, 2, figsize=(7.0, 5.6), layout="constrained")
    for col, c in enumerate(D.COUPLINGS):
        q = grids[c].r_quantiles((0.5,))[0]
        k, n = grids[c].counts(0.8)
        rec = np.where(n > 0, k / np.maximum(n, 1), np.nan)
        VD.plot_heatmap(axes[0, col], grids[c], q, title=f"median $R$, {NAMES[c]}", label="median $R$")
        VD.plot_heatmap(
            axes[1, col],
            grids[c],
            100 * rec,
            title=f"recurrence (%), {NAMES[c]}",
            label="(%)",
            fmt="{:.0f}",
            vmax=100.0,
        )
    assert_readable(fig)


def _wide_grid():
    """A grid over ±0.01 … ±20 % and N = 8 … 512, shaped like chapter 09's once the cells past N = 128 join."""
    rng = np.random.default_rng(0)
    sizes = np.array([8, 16, 32, 64, 128, 256, 512])
    percents = np.array([0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1, 2, 5, 10, 20])
    shape = (sizes.size, percents.size, 40)
    R, n = np.full(shape, np.nan), np.zeros(shape[:2], dtype=int)
    for i, size in enumerate(sizes):
        for j, p in enumerate(percents):
            if (size <= 128) == (p < 0.1) or (size > 16 and p == 20):
                continue
            R[i, j] = np.where(np.log(p) < np.log(300 * size**-1.5) + 0.3 * rng.logistic(size=40), 0.95, 0.3)
            n[i, j] = 40
    return D.DesignGrid("symmetric", sizes, percents, R, np.zeros(shape), np.zeros(shape, dtype=bool), n)


@pytest.mark.slow
def test_plot_heatmap_stays_readable_with_the_tolerances_past_n128():
    """±0.01 … ±20 % (the cells at N = 256, 512 join the grid): one panel per row, as chapter 09 draws it."""
    grid = _wide_grid()
    k, n = grid.counts(0.8)
    fig, axes = plt.subplots(4, 1, figsize=(7.0, 10.4), layout="constrained")
    for i in range(2):
        VD.plot_heatmap(axes[i], grid, grid.r_quantiles((0.5,))[0], title="median $R$", label="median $R$")
        rec = np.where(n > 0, 100 * k / np.maximum(n, 1), np.nan)
        VD.plot_heatmap(axes[2 + i], grid, rec, title="recurrence (%)", label="(%)", fmt="{:.0f}", vmax=100.0)
    assert_readable(fig)


@pytest.mark.slow
def test_the_half_width_tolerance_axes_of_chapter_09_stay_readable_past_n128():
    """Chapter 09's fraction curves and R bands, two panels side by side, on ±0.01 … ±20 %: "0.01", "0.025" and
    "0.05" ran into one another ("0.010.0250.05") until their labels were turned upright."""
    grid = _wide_grid()
    levels = D.tolerance_levels(grid, 0.9, 0.8, n_boot=20, seed=0)
    fig, axes = plt.subplots(1, 2, figsize=(7.0, 3.2), sharey=True, layout="constrained")
    for ax in axes:
        VD.plot_r_bands(ax, grid, grid.r_quantiles((0.1, 0.5, 0.9)), title=NAMES["symmetric"])
    fig.suptitle("$R$ against tolerance: median (points) and 10–90 % band of the draws (diverged: below 0)")
    assert_readable(fig)
    fig, axes = plt.subplots(1, 2, figsize=(7.0, 3.3), sharey=True, layout="constrained")
    for ax in axes:
        VD.plot_fraction_curves(ax, grid, levels, title=f"recurrence fraction and fit, {NAMES['symmetric']}")
    assert_readable(fig)


@pytest.mark.slow
def test_plot_fraction_curves_and_r_bands(design_data):
    grids, levels, _ = design_data
    fig, axes = plt.subplots(1, 2, figsize=(7.0, 3.3), sharey=True, layout="constrained")
    for ax, c in zip(axes, D.COUPLINGS, strict=True):
        VD.plot_fraction_curves(ax, grids[c], levels[c], title=f"recurrence fraction and fit, {NAMES[c]}")
    assert_readable(fig)
    fig, axes = plt.subplots(1, 2, figsize=(7.0, 3.2), sharey=True, layout="constrained")
    for ax, c in zip(axes, D.COUPLINGS, strict=True):
        VD.plot_r_bands(ax, grids[c], grids[c].r_quantiles((0.1, 0.5, 0.9)), title=NAMES[c])
    fig.suptitle("$R$ against tolerance")
    assert_readable(fig)


@pytest.mark.slow
def test_plot_levels(design_data):
    _, levels, laws = design_data
    fig, ax = plt.subplots(figsize=(5.6, 3.6), layout="constrained")
    VD.plot_levels(ax, levels, laws, names=NAMES, colours={"symmetric": "#0072B2", "asymmetric": "#D55E00"})
    assert_readable(fig)


@pytest.mark.slow
def test_plot_levels_past_128_marks_undefined_sizes_and_draws_both_laws(design_data):
    """The chapter's two-panel figure: a size whose ideal chain fails the threshold gets an open triangle,
    the law of all sizes is drawn dotted beside the dashed one of N <= 128."""
    grids, _, _ = design_data
    colours = {"symmetric": "#0072B2", "asymmetric": "#D55E00"}
    fig, axes = plt.subplots(1, 2, figsize=(7.0, 3.6), sharey=True, layout="constrained")
    for ax, relative in zip(axes, (False, True), strict=True):
        grids2 = {
            c: D.DesignGrid(c, g.sizes, g.percents, g.R, g.depth, g.diverged, g.draws, np.r_[[0.96] * 4, 0.78])
            for c, g in grids.items()
        }
        lv = {c: D.tolerance_levels(g, 0.9, 0.8, n_boot=40, relative=relative) for c, g in grids2.items()}
        law = {c: D.scaling_law(v, max_n=32) for c, v in lv.items()}
        more = {c: D.scaling_law(v) for c, v in lv.items()}
        VD.plot_levels(ax, lv, law, names=NAMES, colours=colours, more_laws=more, title=f"relative {relative}")
        styles = [line.get_linestyle() for line in ax.get_lines()]
        assert styles.count(":") == 2 and styles.count("--") == 2
        triangles = [line for line in ax.get_lines() if line.get_marker() == "v"]
        assert len(triangles) == (0 if relative else 2)  # N = 128 not defined at R >= 0.8 (ideal 0.78)
    axes[1].get_legend().remove()
    assert_readable(fig)


def test_plot_draw_cost_plots_the_measured_and_the_model():
    measured = {64: 0.08, 128: 0.9, 256: 10.0}
    fig, ax = plt.subplots(figsize=(5.0, 3.3), layout="constrained")
    VD.plot_draw_cost(ax, measured, lambda n, span: 1e-8 * n**3.5 * span, model_sizes=(64, 512, 1024), span=1.3)
    points = {line.get_label(): line for line in ax.get_lines()}
    got = points["measured (one call each)"].get_data()
    assert list(got[0]) == [64, 128, 256] and list(got[1]) == [0.08, 0.9, 10.0]
    model = points["model only"].get_data()
    assert list(model[0]) == [512, 1024] and np.allclose(model[1], [1e-8 * 512**3.5 * 1.3, 1e-8 * 1024**3.5 * 1.3])
    assert_readable(fig)


def test_plot_draw_cost_draws_the_cost_model_itself_along_its_line():
    """Chapter 9 passes fpulib's own draw_seconds, which takes an integer N (the line's N are rounded down)."""
    from fpulib.scale.grid import draw_seconds

    fig, ax = plt.subplots(figsize=(5.0, 3.3), layout="constrained")
    VD.plot_draw_cost(ax, {64: 0.08, 128: 0.9}, draw_seconds, model_sizes=(512,), span=1.3)
    line = {line.get_label(): line for line in ax.get_lines()}["cost model $c\\,N^{3.5}$ span"]
    x, y = line.get_data()
    assert len(x) == 50 and np.array_equal(y, [draw_seconds(int(n), 1.3) for n in x])
    plt.close(fig)


@pytest.mark.slow
def test_plot_scan():
    scan = D.sensitivity_settings()
    rng = np.random.default_rng(0)
    summary = {}
    for family, label, _ in scan:
        f = rng.uniform(0.1, 0.9)
        summary[family, label] = (f, f - 0.08, f + 0.08, f)
    fig, axes = plt.subplots(1, 2, figsize=(7.0, 3.1), layout="constrained", sharey=True)
    VD.plot_scan(axes, summary, scan)
    assert_readable(fig)


# --------------------------------------------------------------------------- claims.py (chapter 06)


@pytest.mark.slow
def test_plot_claim_R_and_claims_figure():
    cache = {}

    def loader(setting):
        if setting not in cache:
            cache[setting] = fake_ensemble(
                setting.n if setting.n in T_R else 64,
                setting.percent,
                draws=20,
                t_recurrence=T_R.get(setting.n, 1e4),
                terms=setting.terms,
                seed=len(cache),
                diverge=(2,) if setting.percent >= 10 else (),
            )
        return cache[setting]

    ledger = C.Ledger(loader=loader).subset(C.MAIN_CLAIMS)  # the claims chapter 06 draws
    fig, _ = VC.claims_figure(ledger)
    assert_readable(fig)
    claim = max(ledger.claims, key=lambda c: len(c.settings))
    ens = ledger.ensembles(claim)
    fig, ax = plt.subplots()
    VC.plot_claim_R(ax, ens.values(), list(ens), title=claim.claim)
    assert_readable(fig)


@pytest.mark.slow
def test_plot_sensitivity():
    ids = list(C.MAIN_CLAIMS)  # the claims of chapter 06's sensitivity study
    grids = [
        [C.Thresholds(recurrence=r, window=w) for r in (0.7, 0.8, 0.9) for w in (0.15, 0.25, 0.35)],
        [C.Thresholds(recurrence=float(r)) for r in np.round(np.arange(0.55, 0.951, 0.05), 2)],
        [C.Thresholds(window=w) for w in (0.10, 0.15, 0.20, 0.25, 0.30, 0.35, 0.40, 0.45)],
    ]
    rng = np.random.default_rng(0)
    fig, axes = plt.subplots(3, 1, figsize=(7.0, 9.6), constrained_layout=True)
    for ax, cols in zip(axes, grids, strict=True):
        VC.plot_sensitivity(ax, ids, cols, rng.choice(C.VERDICTS, size=(len(ids), len(cols))))
    assert_readable(fig)


def test_classes_are_the_books():
    """The synthetic ensembles use the book's class names (else the class-fraction figures would be empty)."""
    labels = set(fake_ensemble(diverge=(0,)).labels)
    assert labels <= set(CLASSES) and "diverged" in labels


# --------------------------------------------------------------------------- the check the book runs


def test_the_book_style_fails_a_shown_figure_with_overlapping_labels_and_names_it(monkeypatch):
    """Injected fault: a chapter-style cell that shows crowded tick labels fails, naming the figure."""
    from fpulib.viz import readable

    shown = []
    monkeypatch.setenv("FPULIB_FIGURE_CHECK", "raise")
    monkeypatch.setattr(plt, "show", lambda *a, **k: shown.append(True))
    use_book_style()  # puts the check in front of plt.show
    _fig, ax = plt.subplots(figsize=(2.0, 1.5))
    ax.set_xlim(0, 90000)
    ax.set_xticks(np.arange(0, 90001, 10000))
    ax.set_title("crowded axis")
    with pytest.raises(readable.UnreadableFigure, match=r"crowded axis.*overlap"):
        plt.show()
    assert shown == []
    ax.set_xticks([0, 90000])
    plt.show()
    assert shown == [True]
    monkeypatch.setenv("FPULIB_FIGURE_CHECK", "warn")
    ax.set_xticks(np.arange(0, 90001, 10000))
    with pytest.warns(UserWarning, match="crowded axis"):
        plt.show()
    monkeypatch.setenv("FPULIB_FIGURE_CHECK", "off")
    plt.show()
    monkeypatch.setenv("FPULIB_FIGURE_CHECK", "loud")
    with pytest.raises(ValueError, match="FPULIB_FIGURE_CHECK must be one of"):
        plt.show()


@pytest.mark.slow
@pytest.mark.parametrize("crowded", [False, True], ids=["readable", "overlapping"])
def test_the_check_measures_the_boxes_a_full_draw_gives(crowded):
    """The check lays a figure out without rasterising it; every box it compares is the one a full Agg draw gives."""
    fig, axes = plt.subplots(1, 2, figsize=(3.0 if crowded else 7.0, 2.4), layout="constrained")
    for ax in axes:
        ax.set_xscale("log")
        ax.set_xticks([0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1, 2, 5, 10, 20], labels=None)
        ax.plot([0.01, 20], [0, 1], label="$E_1$")
        ax.set_title("Eq. 2, ±5 %")
        ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0))
    found = readable.problems(fig)
    labels = readable._tick_labels(fig) + readable._other_texts(fig)
    laid_out = [(n, t, b.bounds) for n, t, b in readable._boxes(fig, labels)]
    fig.canvas.draw()
    drawn = [(n, t, b.bounds) for n, t, b in readable._boxes(fig, labels)]
    assert laid_out == drawn and len(drawn) > 10
    assert bool(found) == crowded
