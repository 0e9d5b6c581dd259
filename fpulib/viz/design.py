"""Figures, tables and the live widget of the design chart (chapter 09); the numbers are :mod:`fpulib.studies.design`'s."""

from __future__ import annotations

from itertools import pairwise

import numpy as np

from .._validate import check_real
from ..ensembles.recurrence import RECURRENCE_THRESHOLD
from ..ensembles.stats import binomial_interval, logistic
from ..studies.design import (
    SCAN_ALPHAS,
    SCAN_MODES,
    SCAN_N,
    SCAN_PERCENTS,
    THRESHOLD_RANGE,
    DesignGrid,
    LevelResult,
    recurrence_probability,
    sensitivity_settings,
)

__all__ = [
    "plot_draw_cost",
    "plot_fraction_curves",
    "plot_heatmap",
    "plot_levels",
    "plot_r_bands",
    "plot_scan",
    "probability_table",
    "probability_widget",
]


def probability_table(grid: DesignGrid, threshold: float = RECURRENCE_THRESHOLD, *, confidence: float = 0.9) -> str:
    """Markdown table of P(recurrence) at every computed grid cell: ``k/draws`` as a percentage with a
    Clopper–Pearson interval at ``confidence``; "—" for cells not computed."""
    threshold = check_real("threshold", threshold, minimum=THRESHOLD_RANGE[0], maximum=THRESHOLD_RANGE[1])
    k, n = grid.counts(threshold)
    head = "| N | " + " | ".join(f"±{p:g} %" for p in grid.percents) + " |"
    lines = [head, "|---" * (grid.percents.size + 1) + "|"]
    for s, size in enumerate(grid.sizes):
        cells = []
        for j in range(grid.percents.size):
            if n[s, j] == 0:
                cells.append("—")
                continue
            lo, hi = binomial_interval(int(k[s, j]), int(n[s, j]), confidence)
            cells.append(f"{k[s, j] / n[s, j]:.0%} [{lo:.0%}, {hi:.0%}]")
        lines.append(f"| {size} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def probability_widget(grids: dict, *, confidence: float = 0.9):
    """ipywidgets panel (live kernel): N, tolerance, R threshold and coupling in; P(recurrence) with an interval out.

    ``grids`` maps a coupling to its :class:`~fpulib.studies.design.DesignGrid`.  Uses :func:`~fpulib.studies.design.recurrence_probability`.
    """
    import ipywidgets as w
    from IPython.display import Markdown, display

    if not grids or not all(isinstance(g, DesignGrid) for g in grids.values()):
        raise ValueError("grids must map a coupling to a DesignGrid")
    first = next(iter(grids.values()))
    n_box = w.BoundedIntText(value=48, min=int(first.sizes.min()), max=int(first.sizes.max()), description="N")
    tol = w.BoundedFloatText(
        value=0.7,
        min=float(first.percents.min()),
        max=float(first.percents.max()),
        step=0.05,
        description="tolerance %",
    )
    thr = w.FloatSlider(value=0.8, min=THRESHOLD_RANGE[0], max=THRESHOLD_RANGE[1], step=0.05, description="R ≥")
    cpl = w.Dropdown(options=list(grids), description="coupling")
    out = w.Output()

    def update(_=None):
        with out:
            out.clear_output()
            try:
                res = recurrence_probability(grids[cpl.value], n_box.value, tol.value, thr.value, confidence=confidence)
            except ValueError as exc:
                display(Markdown(f"**{exc}**"))
                return
            p, lo, hi = res["fit"]
            text = (
                f"P(R ≥ {thr.value:.2f}) at N = {n_box.value}, ±{tol.value:g} %, {cpl.value}: "
                f"**{p:.0%}** [{lo:.0%}, {hi:.0%}] ({confidence:.0%} bootstrap interval of the fitted curve)"
            )
            if res["count"] is not None:
                k, d, clo, chi = res["count"]
                text += f"; direct count at this grid cell: {k}/{d} = {k / d:.0%} [{clo:.0%}, {chi:.0%}]"
            display(Markdown(text))

    for c in (n_box, tol, thr, cpl):
        c.observe(update, names="value")
    update()
    return w.VBox([w.HBox([n_box, tol]), w.HBox([thr, cpl]), out])


def _edges(values):
    """Cell edges on a log axis: geometric midpoints, the outer edges mirrored."""
    v = np.log(np.asarray(values, dtype=float))
    mid = 0.5 * (v[1:] + v[:-1])
    return np.exp(np.concatenate([[2 * v[0] - mid[0]], mid, [2 * v[-1] - mid[-1]]]))


def plot_heatmap(ax, grid: DesignGrid, values, *, title: str, label: str, fmt: str = "{:.2f}", vmin=0.0, vmax=1.0):
    """A tolerance × N heat map of ``values`` (``(S, P)``, NaN: not computed, hatched), log axes, cells annotated."""
    import matplotlib.pyplot as plt

    values = np.asarray(values, dtype=float)
    xe, ye = _edges(grid.percents), _edges(grid.sizes)
    # the annotations' size: 7 pt where the narrowest cell has room for the longest label, smaller (down to
    # 5 pt) on a wide tolerance range, e.g. ±0.01 … ±20 % once the sizes past N = 128 join the grid
    texts = [fmt.format(v) for v in values[np.isfinite(values)]] or ["0"]
    share = np.min(np.diff(np.log(xe))) / np.log(xe[-1] / xe[0])
    cell_pt = share * ax.get_position().width * ax.figure.get_figwidth() * 72 * 0.8  # the colour bar's room
    fontsize = float(np.clip(cell_pt / (0.62 * max(map(len, texts))), 5.0, 7.0))
    ax.set_facecolor("0.92")
    mesh = ax.pcolormesh(xe, ye, np.ma.masked_invalid(values), cmap="cividis", vmin=vmin, vmax=vmax, shading="flat")
    for s, n in enumerate(grid.sizes):
        for j, p in enumerate(grid.percents):
            v = values[s, j]
            if np.isfinite(v):
                colour = "black" if (v - vmin) / (vmax - vmin) > 0.55 else "white"
                ax.text(p, n, fmt.format(v), ha="center", va="center", fontsize=fontsize, color=colour)
            else:
                ax.add_patch(
                    plt.Rectangle(
                        (xe[j], ye[s]),
                        xe[j + 1] - xe[j],
                        ye[s + 1] - ye[s],
                        fill=False,
                        hatch="///",
                        edgecolor="0.6",
                        lw=0,
                    )
                )
    ax.set_xscale("log")
    ax.set_yscale("log", base=2)
    # 7.5 pt (the cell annotations: 7 pt): "0.25" then fits under a cell spanning a factor 2 in τ at half a page
    many = share * ax.get_position().width * ax.figure.get_figwidth() * 72 < 22  # "0.025" would not fit flat
    ax.set_xticks(grid.percents, [f"{p:g}" for p in grid.percents], fontsize=7.5, rotation=90 if many else 0)
    ax.set_yticks(grid.sizes, [str(n) for n in grid.sizes])
    ax.minorticks_off()
    ax.grid(False)
    ax.set_xlabel("tolerance ± %")
    ax.set_ylabel("array size $N$")
    ax.set_title(title)
    plt.colorbar(mesh, ax=ax, label=label, fraction=0.05, pad=0.02)
    return mesh


#: The share of an axes' width that a constrained layout may take from it (colour bars, labels, a neighbour).
LAYOUT_SHRINK = 0.8


def tolerance_axis(ax, percents, *, fontsize: float | None = None) -> bool:
    """A logarithmic tolerance axis with a labelled tick at every grid tolerance.

    The labels are turned upright when two neighbours would not fit side by side at the panel's width
    (after :data:`LAYOUT_SHRINK`): ±0.01 … ±20 % at half the page width put "0.01", "0.025" and "0.05" within
    a label's width of each other.  Returns whether they were turned.
    """
    import matplotlib.pyplot as plt
    from matplotlib.font_manager import FontProperties

    percents = np.asarray(percents, dtype=float)
    labels = [f"{p:g}" for p in percents]
    size = FontProperties(size=plt.rcParams["xtick.labelsize"] if fontsize is None else fontsize).get_size_in_points()
    ax.set_xscale("log")
    span = np.log(percents[-1] / percents[0]) * 1.15 if percents.size > 1 else 1.0  # with the data's margins
    width_pt = ax.get_position().width * ax.figure.get_figwidth() * 72 * LAYOUT_SHRINK
    gaps = np.diff(np.log(percents)) / span * width_pt
    need = np.array([0.62 * size * (len(a) + len(b)) / 2 + 4 for a, b in pairwise(labels)])
    turn = bool(np.any(gaps < need))
    ax.set_xticks(percents, labels, rotation=90 if turn else 0, fontsize=fontsize)
    ax.minorticks_off()
    return turn


def plot_fraction_curves(ax, grid: DesignGrid, levels: LevelResult, *, title: str):
    """Recurrence fraction per cell (95 % Clopper–Pearson bars) and each size's fitted logistic curve."""
    from .plot import size_colours  # matplotlib only when plotting

    k, n = grid.counts(levels.threshold)
    tau = np.geomspace(grid.percents[0] / 1.5, grid.percents[-1] * 1.2, 200)
    for s, (size, colour) in enumerate(zip(grid.sizes, size_colours(grid.sizes), strict=True)):
        have = n[s] > 0
        f = k[s, have] / n[s, have]
        ci = np.array([binomial_interval(int(a), int(b)) for a, b in zip(k[s, have], n[s, have], strict=True)])
        x = grid.percents[have] * (1 + 0.04 * (s - 2))
        ax.errorbar(
            x,
            f,
            yerr=[f - ci[:, 0], ci[:, 1] - f],
            fmt="o",
            ms=3.5,
            color=colour,
            capsize=2,
            lw=0.8,
            label=f"N = {size}",
        )
        ax.plot(tau, logistic(np.log(tau), levels.a[s], levels.b[s]), color=colour, lw=1)
    ax.axhline(levels.level, color="0.4", ls=":", lw=1)
    tolerance_axis(ax, grid.percents)
    ax.set_ylim(-0.03, 1.03)
    ax.set_xlabel("tolerance ± %")
    ax.set_ylabel(f"fraction with $R \\geq {levels.threshold:g}$")
    ax.set_title(title)


def plot_r_bands(ax, grid: DesignGrid, quantiles, *, title: str):
    """Median R (points) and its 10–90 % band against tolerance, one colour per size; ``quantiles`` from
    :meth:`~fpulib.studies.design.DesignGrid.r_quantiles` with ``(0.1, 0.5, 0.9)``."""
    from .plot import size_colours  # matplotlib only when plotting

    q10, q50, q90 = quantiles
    for s, (n, colour) in enumerate(zip(grid.sizes, size_colours(grid.sizes), strict=True)):
        have = grid.draws[s] > 0
        p = grid.percents[have]
        ax.fill_between(p, q10[s, have], q90[s, have], color=colour, alpha=0.18, lw=0)
        ax.plot(p, q50[s, have], "o-", ms=3, color=colour, label=f"N = {n}")
    ax.axhline(RECURRENCE_THRESHOLD, color="0.4", ls=":", lw=1)
    tolerance_axis(ax, grid.percents)
    ax.set_xlabel("tolerance ± %")
    ax.set_title(title)


def plot_levels(ax, levels: dict, laws: dict, *, names: dict, colours: dict, more_laws: dict | None = None, title=None):
    """τ_q(N) with bootstrap intervals (points), model-free crossings (crosses) and fitted laws (dashed), log–log.

    ``more_laws`` (coupling -> law of :func:`fpulib.studies.design.scaling_law`), e.g. the law of all sizes beside
    that of N ≤ 128, is drawn dotted.  A size where τ_q is not defined (``LevelResult.defined``) is marked
    by an open triangle at the bottom of the axes.  A coupling without a law (``laws[c]`` None or
    missing) gets its points only."""
    first = next(iter(levels.values()))
    n_line = np.geomspace(first.sizes.min() * 0.9, first.sizes.max() * 1.1, 50)
    for c, law in (more_laws or {}).items():
        if np.array_equal(law["sizes"], laws[c]["sizes"]):
            continue  # the same fit as the dashed line
        ax.plot(
            n_line,
            law["c"] * n_line ** -law["q"],
            color=colours[c],
            lw=1,
            ls=":",
            label=f"{law['c']:.0f} $N^{{-{law['q']:.2f}}}$ (N = {law['sizes'].min()}–{law['sizes'].max()})",
        )
    for i, (c, lv) in enumerate(levels.items()):
        if lv.defined is not None and not lv.defined.all():
            gone = lv.sizes[~lv.defined] * (1 + 0.04 * (2 * i - 1))
            ax.plot(
                gone,
                np.full(gone.size, 0.03),
                "v",
                mfc="white",
                color=colours[c],
                ms=6,
                transform=ax.get_xaxis_transform(),
                label=f"{names[c]}: not defined (ideal return < threshold)",
            )
        law, colour = laws.get(c), colours[c]
        x = lv.sizes * (1 + 0.04 * (2 * i - 1))
        ax.errorbar(
            x,
            lv.tau,
            yerr=[lv.tau - lv.low, lv.high - lv.tau],
            fmt="o",
            color=colour,
            capsize=3,
            ms=5,
            label=f"{names[c]}: logistic fit, {lv.confidence:.0%} bootstrap interval",
        )
        ax.plot(x, lv.crossing, "x", color=colour, ms=6, label=f"{names[c]}: model-free crossing")
        if law is None:  # fewer than two sizes with τ_q inside the grid: no law to draw
            continue
        ax.plot(
            n_line,
            law["c"] * n_line ** -law["q"],
            color=colour,
            lw=1,
            ls="--",
            label=f"{law['c']:.0f} $N^{{-{law['q']:.2f}}}$ (N = {law['sizes'].min()}–{law['sizes'].max()})",
        )
    ax.set_xscale("log", base=2)
    ax.set_yscale("log")
    ax.set_xticks(first.sizes, [str(n) for n in first.sizes])
    ax.minorticks_off()
    ax.set_xlabel("array size $N$")
    ax.set_ylabel(f"$\\tau_{{{first.level * 100:.0f}}}$ (± %)")
    ax.set_title(title or f"Largest tolerance with recurrence in {first.level:.0%} of the draws")
    ax.legend(frameon=False, fontsize=7, loc="lower left")


def plot_draw_cost(ax, measured: dict, model, *, model_sizes, span: float):
    """Seconds of one draw against N, log–log: ``measured`` (N -> s) as filled points, the cost model
    ``model(n, span)`` (:func:`fpulib.scale.grid.draw_seconds`, of an integer N) as a line, and ``model_sizes`` that were not
    measured as open points labelled "model"."""
    n = np.array(sorted(measured))
    line = np.geomspace(min(n.min(), *model_sizes) * 0.8, max(n.max(), *model_sizes) * 1.25, 50)
    ax.plot(
        line, [model(int(x), span) for x in line], color="0.4", lw=1, ls="--", label="cost model $c\\,N^{3.5}$ span"
    )
    ax.plot(n, [measured[k] for k in n], "o", color="#0072B2", ms=6, label="measured (one call each)")
    extra = np.array([m for m in model_sizes if m not in measured])
    if extra.size:
        ax.plot(extra, [model(x, span) for x in extra], "o", mfc="white", color="#0072B2", ms=6, label="model only")
    for k in (*n, *extra):
        value = measured.get(k, model(k, span))
        text = f"{value:.2g} s" if value < 60 else f"{value / 60:.2g} min"
        ax.annotate(text, (k, value), textcoords="offset points", xytext=(-4, 7), ha="right", fontsize=7.5)
    ax.set_xscale("log", base=2)
    ax.set_yscale("log")
    ticks = sorted({*n.tolist(), *extra.tolist()})
    ax.set_xticks(ticks, [str(t) for t in ticks])
    ax.minorticks_off()
    ax.set_xlabel("array size $N$")
    ax.set_ylabel(f"seconds per draw ({span:g} $T_R$, one core)")
    ax.legend(frameon=False, fontsize=7.5, loc="upper left")


def plot_scan(axes, summary: dict, scan=None):
    """The sensitivity scan: recurrence fraction against αA for the α and amplitude families (left) and
    against the initial mode (right), open markers at the larger tolerance.  ``summary`` maps
    ``(family, label)`` to :func:`~fpulib.studies.design.recurrence_summary` output; ``scan`` is :func:`~fpulib.studies.design.sensitivity_settings`."""
    scan = sensitivity_settings() if scan is None else scan
    hi_p = max(SCAN_PERCENTS)
    markers = dict(zip(SCAN_PERCENTS, ("o", "s"), strict=True))
    for p in SCAN_PERCENTS:
        hollow = p == hi_p
        for family, colour, shift in (("alpha", "#0072B2", 0.97), ("amplitude", "#E69F00", 1.03)):
            rows = [(s, summary[family, lab]) for fam, lab, s in scan if fam == family and s.percent == p]
            x = np.array([s.alpha * s.amplitude for s, _ in rows]) * shift
            f, lo, hi, _ = np.array([v for _, v in rows]).T
            axes[0].errorbar(
                x,
                f,
                yerr=[f - lo, hi - f],
                fmt=markers[p] + "-",
                color=colour,
                ms=4,
                capsize=2,
                lw=1,
                mfc="white" if hollow else colour,
                label=f"{family} varied, ±{p:g} %",
            )
        rows = [
            (s, summary["mode", lab])
            for fam, lab, s in scan
            if fam == "mode" and s.percent == p and ("mode", lab) in summary
        ]
        m = np.array([s.mode for s, _ in rows])
        f, lo, hi, _ = np.array([v for _, v in rows]).T
        axes[1].errorbar(
            m + (0.08 if p == hi_p else -0.08),
            f,
            yerr=[f - lo, hi - f],
            fmt=markers[p],
            color="#009E73",
            mfc="white" if hollow else "#009E73",
            ms=5,
            capsize=2,
            label=f"±{p:g} %",
        )
    axes[0].set_xscale("log", base=2)
    axes[0].set_xticks(SCAN_ALPHAS, [f"{a:g}" for a in SCAN_ALPHAS])
    axes[0].minorticks_off()
    axes[0].set_xlabel("nonlinearity $\\alpha A$ (α × amplitude)")
    axes[0].set_ylabel(f"fraction with $R \\geq {RECURRENCE_THRESHOLD:g}$")
    axes[0].set_title(f"N = {SCAN_N}, mode 1: α and amplitude")
    axes[0].legend(frameon=False, fontsize=7.5)
    axes[1].set_xticks(SCAN_MODES)
    axes[1].set_xlabel("initially excited mode $k$")
    axes[1].set_title(f"N = {SCAN_N}, α = 0.25, A = 1: initial mode")
    axes[1].legend(frameon=False)
    axes[0].set_ylim(-0.03, 1.03)
