"""Presentation of the claims ledger: verdict tables in Markdown, the R and sensitivity figures, the threshold widget.

The verdicts themselves come from :class:`fpulib.claims.Ledger`.
"""

from __future__ import annotations

import textwrap

import numpy as np

from ..claims import VERDICTS, Ledger, Thresholds
from ..ensembles.analysis import median_R
from ..ensembles.recurrence import RECURRENCE_THRESHOLD, WINDOW

__all__ = [
    "VERDICT_COLOURS",
    "claims_figure",
    "claims_table",
    "plot_claim_R",
    "plot_sensitivity",
    "threshold_widget",
    "verdict_table",
]


#: Okabe–Ito colours of the verdicts (the class colours of recurrence / weak / broken).
VERDICT_COLOURS = {"agrees": "#009E73", "partly": "#E69F00", "disagrees": "#D55E00"}


def claims_table(evaluations, *, quotes: bool = True) -> str:
    """Markdown table (claim, the paper's words, our statistic, verdict) of :meth:`~fpulib.claims.Ledger.evaluate_all`.

    Each statistic is shown with what it rests on (:attr:`fpulib.claims.Evaluation.detail`: the draws, the
    seed and the interval kind, the second seed's statistic and the threshold dependence where there are any).
    """
    head = "| | Claim | Paper's words | Our statistic (draws, seed, interval) | Verdict |"
    if not quotes:
        head = "| | Claim | Our statistic (draws, seed, interval) | Verdict |"
    lines = [head, "|---" * head.count(" |") + "|"]
    for e in evaluations:
        c = e.claim
        words = f"“{c.quote}” ({c.source})"
        cells = [c.id, c.claim, *([words] if quotes else []), e.detail, f"**{e.verdict}**"]
        lines.append("| " + " | ".join(x.replace("|", "/") for x in cells) + " |")
    return "\n".join(lines)


def verdict_table(ledger: Ledger, chapter: str | None = None, *, quotes: bool = True) -> str:
    """Markdown verdict table (:func:`claims_table`) of one chapter's claims, or of all (``chapter=None``), each with
    its statistic by R₀ where that verdict differs (:meth:`fpulib.claims.Ledger.evaluate`)."""
    claims = ledger.claims if chapter is None else ledger.chapter(chapter)
    return claims_table([ledger.evaluate(c, by_initial=True) for c in claims], quotes=quotes)


def plot_claim_R(ax, ensembles, labels, thresholds: Thresholds | None = None, *, title: str | None = None):
    """R of every draw of each ensemble (one column each), coloured by class; diverged draws as × below 0."""
    from .plot import CLASS_COLOURS

    thresholds = Thresholds() if thresholds is None else thresholds
    rng = np.random.default_rng(0)  # horizontal jitter only; fixed so the figure is reproducible
    ensembles = list(ensembles)
    for i, e in enumerate(ensembles):
        x = i + rng.uniform(-0.25, 0.25, e.draws)
        r = np.where(np.isfinite(e.R), e.R, -0.08)
        for c, colour in CLASS_COLOURS.items():
            m = e.labels == c
            if m.any():
                ax.scatter(
                    x[m],
                    r[m],
                    s=5,
                    color=colour,
                    marker="x" if c == "diverged" else "o",
                    lw=0.8 if c == "diverged" else 0,
                    alpha=0.75,
                )
        ax.hlines(median_R(e) if median_R(e) >= 0 else -0.08, i - 0.35, i + 0.35, color="black", lw=1.5)
    ax.axhline(thresholds.recurrence, color=CLASS_COLOURS["recurrence"], ls="--", lw=0.9)
    ax.axhline(thresholds.weak, color=CLASS_COLOURS["weak"], ls="--", lw=0.9)
    ax.set_xticks(np.arange(len(ensembles)), [str(x) for x in labels], fontsize=7 if len(ensembles) <= 8 else 6.3)
    ax.set_xlim(-0.6, len(ensembles) - 0.4)
    ax.set_ylim(-0.13, 1.03)
    ax.set_ylabel("$R$")
    if title:
        ax.set_title(title, fontsize=8.5, loc="left")
    return ax


def plot_sensitivity(ax, claim_ids, columns, verdicts):
    """Heat-map of :meth:`~fpulib.claims.Ledger.sensitivity`: one row per claim, one column per threshold set."""
    from matplotlib.colors import ListedColormap

    verdicts = np.asarray(verdicts)
    if verdicts.shape != (len(claim_ids), len(columns)):
        raise ValueError(f"verdicts must have shape ({len(claim_ids)}, {len(columns)}), got {verdicts.shape}")
    code = np.vectorize(VERDICTS.index)(verdicts)
    ax.imshow(code, cmap=ListedColormap([VERDICT_COLOURS[v] for v in VERDICTS]), vmin=0, vmax=2, aspect="auto")
    for (i, j), v in np.ndenumerate(verdicts):
        default = columns[j].is_default
        ax.text(
            j,
            i,
            v,
            ha="center",
            va="center",
            fontsize=7,
            color="white" if v != "partly" else "black",
            fontweight="bold" if default else "normal",
        )
    ax.set_xticks(np.arange(len(columns)), [f"R ≥ {t.recurrence:g}\n±{t.window:.0%}" for t in columns], fontsize=7.5)
    ax.set_yticks(np.arange(len(claim_ids)), claim_ids)
    ax.set_xticks(np.arange(len(columns) + 1) - 0.5, minor=True)
    ax.set_yticks(np.arange(len(claim_ids) + 1) - 0.5, minor=True)
    ax.grid(which="minor", color="white", lw=1.5)
    ax.grid(which="major", visible=False)
    ax.tick_params(which="minor", length=0)
    ax.set_xlabel("recurrence threshold on R and window half-width around $T_R$ (bold: the book's choice)")
    return ax


def threshold_widget(ledger: Ledger):
    """ipywidgets: sliders for the recurrence threshold and the window; the claims table re-evaluates (needs a kernel)."""
    import ipywidgets as w
    from IPython.display import Markdown, display

    rec = w.FloatSlider(
        value=RECURRENCE_THRESHOLD,
        min=0.55,
        max=0.95,
        step=0.05,
        description="R threshold",
        continuous_update=False,
        readout_format=".2f",
    )
    win = w.SelectionSlider(
        options=[0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4], value=WINDOW, description="window ±", continuous_update=False
    )
    out = w.Output()

    def redraw(*_):
        with out:
            out.clear_output(wait=True)
            evaluations = ledger.evaluate_all(Thresholds(recurrence=rec.value, window=win.value))
            display(Markdown(claims_table(evaluations, quotes=False)))

    rec.observe(redraw, names="value")
    win.observe(redraw, names="value")
    redraw()
    return w.VBox([w.HBox([rec, win]), out])


_TICK_WORDS = {"nonlinear": "nl", "linear": "lin", "both": "both", "asym": "A", "sym": "S", "N": "N ="}


def _tick(key: str) -> str:
    return " ".join(_TICK_WORDS.get(w, w) for w in key.split())


def claims_figure(ledger: Ledger, thresholds: Thresholds | None = None, *, ncols: int = 2):
    """One panel per claim: the R of every draw of every setting it rests on (:func:`plot_claim_R`).

    Tick labels: the tolerance in percent (``lin``/``nl``/``both``: terms; ``S``/``A``: Eq. 2 / Eq. 5),
    or the size N.
    """
    from .plot import CLASS_COLOURS, panel_grid

    claims = ledger.claims
    nrows = -(-len(claims) // ncols)
    fig, axes = panel_grid(nrows, ncols, sharey=True, row_height=2.25)
    for ax, c in zip(axes.flat, claims, strict=False):
        ens = ledger.ensembles(c, thresholds)
        plot_claim_R(
            ax, ens.values(), [_tick(k) for k in ens], thresholds, title=textwrap.fill(f"{c.id}: {c.claim}", 52)
        )
    for i, ax in enumerate(axes.flat):
        if i >= len(claims):
            ax.set_visible(False)
        elif i % ncols:
            ax.set_ylabel("")
    from matplotlib.lines import Line2D

    handles = [
        Line2D([], [], ls="", marker="x" if c == "diverged" else "o", color=col, label=c)
        for c, col in CLASS_COLOURS.items()
    ]
    handles.append(Line2D([], [], color="black", lw=1.5, label="median R"))
    fig.legend(handles=handles, loc="outside upper center", ncol=6, frameon=False)
    return fig, axes
