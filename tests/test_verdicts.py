"""Every verdict of the book comes from a coded rule in the claims ledger, and R has one median.

* No notebook code cell holds a verdict word ("agrees", "partly", "disagrees") in a string literal.
  Cells are read with :mod:`tokenize`, so a verdict word in a comment or in markdown prose is not a
  literal verdict; prose that states a verdict glues it (``{glue:text}`C2_verdict```).
* Every claim belongs to exactly one chapter; that chapter's table is ``chapter_verdicts(chapter)``
  (a view of the ledger) and chapter 06 shows the whole ledger.
* Every new verdict rule reaches each of its verdicts on hand-made values.
* Medians and quantiles of R: :func:`fpulib.ensembles.analysis.median_R` / :func:`~fpulib.ensembles.analysis.R_quantiles`
  are the only ones (a grep of fpulib/ and book/), and the helpers that quote a median agree with them
  on an ensemble with diverged draws.
* Prose that states verdicts by hand (chapter 05's overview, chapter 06's hinge discussion and
  summary) is checked, sentence by sentence, against the ledger's verdicts as chapter 06's check
  cells print them (nbval re-runs those cells); chapter 04 glues its R_0 sentence from the ledger.
"""

import io
import json
import re
import tokenize
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from fpulib import claims as C
from fpulib.ensembles import analysis
from fpulib.ensembles.ensemble import Setting, ensemble
from fpulib.ensembles.stats import BootstrapInterval
from fpulib.studies import design
from fpulib.viz import book
from fpulib.viz.claims import verdict_table

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / "book").glob("*.ipynb"))
VERDICT_WORD = re.compile(r"\b(agrees|partly|disagrees)\b")


def code_cells(path):
    nb = json.loads(path.read_text())
    for i, cell in enumerate(nb["cells"]):
        if cell["cell_type"] == "code":
            yield i, "".join(cell["source"])


def string_literals(source):
    """Every string literal of a code cell (IPython magics and shell lines are skipped)."""
    lines = [ln for ln in source.splitlines(keepends=True) if not ln.lstrip().startswith(("%", "!"))]
    for tok in tokenize.generate_tokens(io.StringIO("".join(lines)).readline):
        if tok.type == tokenize.STRING:
            yield tok.string


def test_the_literal_check_sees_strings_but_not_comments():
    src = 'x = 1  # this agrees with the paper\nrows = [("claim", f"stat {x}", "partly")]\n'
    assert [s for s in string_literals(src) if VERDICT_WORD.search(s)] == ['"partly"']


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_no_notebook_code_cell_holds_a_literal_verdict(path):
    found = [(i, s) for i, src in code_cells(path) for s in string_literals(src) if VERDICT_WORD.search(s)]
    assert not found, f"{path.name}: literal verdicts in code cells {found}"


def chapter_tables():
    """{chapter: notebook names} of every ``chapter_verdicts("NN"...)`` call in the book."""
    out = {}
    for path in NOTEBOOKS:
        for _, src in code_cells(path):
            for ch in re.findall(r"chapter_verdicts\(\s*\"(\d\d)\"", src):
                out.setdefault(ch, []).append(path.stem)
    return out


def test_every_claim_is_in_exactly_one_chapter_table_and_in_the_ledger_chapter():
    tables = chapter_tables()
    chapters = {c.chapter for c in C.CLAIMS}
    for ch in chapters:
        assert len(tables.get(ch, [])) == 1, (ch, tables.get(ch))
        assert tables[ch][0].startswith(ch), (ch, tables[ch])  # chapter NN shows the claims of chapter NN
    ids = [c.id for c in C.CLAIMS]
    assert len(ids) == len(set(ids))
    ledger = "".join(src for _, src in code_cells(ROOT / "book" / "06_claims_ledger.ipynb"))
    # the ledger chapter's table is the whole default ledger
    assert "ledger = C.Ledger()" in ledger
    assert "evaluations = ledger.evaluate_all(dependence=True)" in ledger
    assert "VC.claims_table(shown[True])" in ledger and "VC.claims_table(shown[False])" in ledger


@pytest.mark.slow
def test_ledger_table_is_a_view_of_the_chapter(base):
    no_evidence = [c for c in C.CLAIMS if not c.evidence]  # evidence loaders run real computations
    ledger = C.Ledger(no_evidence, loader=lambda s: base)
    t = verdict_table(ledger, "05")
    ids = [c.id for c in no_evidence if c.chapter == "05"]
    rows = t.splitlines()[2:]
    assert [r.split(" | ")[0].lstrip("| ") for r in rows] == ids
    assert len(verdict_table(ledger).splitlines()) == len(no_evidence) + 2
    with pytest.raises(ValueError, match="chapter must be one of"):
        verdict_table(ledger, "06")
    main = [i for i in C.MAIN_CLAIMS if i in {c.id for c in no_evidence}]  # C8b reads the design grids
    sub = ledger.subset(main)
    assert [c.id for c in sub.claims] == main


def test_claims_need_a_chapter_and_something_to_rest_on():
    c = next(c for c in C.CLAIMS if c.settings and not c.evidence)
    with pytest.raises(ValueError, match="chapter of claim"):
        replace(c, chapter="06")
    with pytest.raises(ValueError, match="needs settings or evidence"):
        replace(c, settings=())


def test_evidence_is_loaded_once_and_passed_by_name(base):
    calls = []

    def load():
        calls.append(1)
        return 0.3

    claim = C.Claim(
        "X1",
        "x",
        "x",
        "x",
        (),
        lambda v: {"x": v["work"], "text": f"{v['work']}"},
        lambda v: "agrees" if v["x"] < 0.5 else "disagrees",
        chapter="07",
        evidence=(("work", load),),
        basis="x",
    )
    ledger = C.Ledger([claim], loader=lambda s: base)
    assert ledger.evaluate("X1").verdict == "agrees"
    assert ledger.evaluate("X1", recurrence=0.7).verdict == "agrees"
    assert calls == [1]
    with pytest.raises(ValueError, match="missing"):
        claim.evaluate({})


# --------------------------------------------------------------------------- the new rules, each verdict reached


def test_rule_timescale():
    assert C.rules.verdict_timescale({"shift_rel": 0.01}) == "agrees"
    assert C.rules.verdict_timescale({"shift_rel": 0.0}) == "partly"
    assert C.rules.verdict_timescale({"shift_rel": C.SLIGHT_SHIFT + 1e-9}) == "disagrees"
    assert C.rules.verdict_timescale({"shift_rel": float("nan")}) == "disagrees"


def test_rule_differs():
    """C2b: the non-recurring fraction (1 − recurrence) against CONSIDERABLE, by its CI and by its estimate."""
    assert C.CONSIDERABLE == 0.1
    assert C.effects.verdict_differs({"recurrence": (0.61, 0.51, 0.71)}) == "agrees"  # 39 % [29, 49] do not recur
    assert C.effects.verdict_differs({"recurrence": (0.85, 0.76, 0.91)}) == "partly"  # 15 %, CI down to 9 %
    assert C.effects.verdict_differs({"recurrence": (0.95, 0.89, 0.98)}) == "disagrees"


def test_rule_decline():
    broken = (0.96, 0.9, 0.99)
    assert C.rules.verdict_decline({"median_R": [0.9, 0.8, 0.5, 0.3], "broken_10": broken}) == "agrees"
    assert C.rules.verdict_decline({"median_R": [0.9, 0.8, 0.5, 0.5], "broken_10": broken}) == "partly"
    assert C.rules.verdict_decline({"median_R": [0.9, 0.95, 0.5, 0.5], "broken_10": (0.3, 0.2, 0.4)}) == "disagrees"


def test_rule_higher_modes():
    assert (
        C.rules.verdict_higher_modes({"low_peak": {"1": 0.9, "5": 0.7}, "high_mean": {"1": 0.3, "5": 0.2}}) == "agrees"
    )
    assert (
        C.rules.verdict_higher_modes({"low_peak": {"1": 0.9, "5": 0.7}, "high_mean": {"1": 0.3, "5": 0.4}}) == "partly"
    )
    v = {"low_peak": {"1": 0.7, "5": 0.7}, "high_mean": {"1": 0.3, "5": 0.4}}
    assert C.rules.verdict_higher_modes(v) == "disagrees"


def three(both, lin, non):
    return dict(
        zip(
            C.FIG3_LEVELS,
            ({"both": b, "linear": li, "nonlinear": n} for b, li, n in zip(both, lin, non, strict=True)),
            strict=True,
        )
    )


def interval(estimate, low, high):
    return BootstrapInterval(estimate, low, high, 0.9, np.array([estimate]))


def diff_rows(keys, lows, highs):
    return {
        "rows": {k: (0.5, 0.5, interval(0.5 * (lo + hi), lo, hi)) for k, lo, hi in zip(keys, lows, highs, strict=True)}
    }


def test_rule_nonlinear_not_worse():
    m = C.EQUIVALENCE_MARGIN
    ok, bad = (-m + 0.01, 0.5), (-m - 0.01, 0.0)
    assert C.effects.verdict_nonlinear_not_worse(diff_rows(C.FIG3_LEVELS, *zip(ok, ok, ok, strict=True))) == "agrees"
    assert C.effects.verdict_nonlinear_not_worse(diff_rows(C.FIG3_LEVELS, *zip(ok, bad, ok, strict=True))) == "partly"
    assert (
        C.effects.verdict_nonlinear_not_worse(diff_rows(C.FIG3_LEVELS, *zip(bad, bad, bad, strict=True))) == "disagrees"
    )


def test_rule_more_lower_modes():
    assert (
        C.rules.verdict_more_lower_modes({"low_peak": three([0.6, 0.7, 0.4], [0.5, 0.5, 0.1], [0.5, 0.6, 0.3])})
        == "agrees"
    )
    assert (
        C.rules.verdict_more_lower_modes({"low_peak": three([0.4, 0.7, 0.4], [0.5, 0.5, 0.1], [0.5, 0.6, 0.3])})
        == "partly"
    )
    assert C.rules.verdict_more_lower_modes({"low_peak": three([0.5] * 3, [0.5] * 3, [0.6] * 3)}) == "disagrees"


def test_rule_lower_modes():
    assert (
        C.rules.verdict_lower_modes({"low_peak": three([0.9, 0.7, 0.4], [0.9, 0.5, 0.1], [0.91, 0.7, 0.1])}) == "agrees"
    )
    # positive margin only at a smaller tolerance, or larger there than at the largest
    assert (
        C.rules.verdict_lower_modes({"low_peak": three([0.9, 0.7, 0.1], [0.5, 0.5, 0.1], [0.5, 0.5, 0.2])}) == "partly"
    )
    assert (
        C.rules.verdict_lower_modes({"low_peak": three([0.9, 0.7, 0.3], [0.5, 0.5, 0.2], [0.5, 0.5, 0.2])}) == "partly"
    )
    assert C.rules.verdict_lower_modes({"low_peak": three([0.5] * 3, [0.5] * 3, [0.6] * 3)}) == "disagrees"


def test_rule_size_trend():
    assert C.rules.verdict_size_trend({"rho": -0.9, "p": 1e-9, "median_R": [0.9, 0.8, 0.7]}) == "agrees"
    assert C.rules.verdict_size_trend({"rho": -0.9, "p": 1e-9, "median_R": [0.9, 0.9, 0.7]}) == "partly"
    assert C.rules.verdict_size_trend({"rho": -0.1, "p": 0.3, "median_R": [0.9, 0.9, 0.7]}) == "disagrees"


def test_rule_size_edges():
    inf = float("inf")
    assert C.rules.verdict_size_edges({"breakdown": {8: inf, 16: inf, 32: 5.0, 64: 2.0}}) == "agrees"
    assert C.rules.verdict_size_edges({"breakdown": {8: inf, 16: 2.0, 32: 5.0, 64: 2.0}}) == "partly"
    assert C.rules.verdict_size_edges({"breakdown": {8: 2.0, 16: 2.0, 32: 2.0, 64: 2.0}}) == "disagrees"


def test_rule_asym_comparable():
    m, keys = C.EQUIVALENCE_MARGIN, [f"{x:g}" for x in C.TOLERANCE_LEVELS]
    inside, across, outside = (-m + 0.01, m - 0.01), (-0.05, m + 0.01), (m + 0.01, 0.4)
    assert C.effects.verdict_asym_comparable(diff_rows(keys, *zip(*[inside] * 5, strict=True))) == "agrees"
    assert (
        C.effects.verdict_asym_comparable(diff_rows(keys, *zip(*[inside] * 3, across, outside, strict=True)))
        == "partly"
    )
    assert C.effects.verdict_asym_comparable(diff_rows(keys, *zip(*[across] * 5, strict=True))) == "disagrees"
    assert [C.equivalence(interval(0, lo, hi)) for lo, hi in (inside, across, outside)] == [
        "equivalent",
        "undecided",
        "different",
    ]


def test_rule_tau_ratio():
    assert C.effects.verdict_tau_ratio({"ratio": interval(0.9, 0.85, 0.99)}) == "agrees"
    assert C.effects.verdict_tau_ratio({"ratio": interval(0.95, 0.85, 1.02)}) == "partly"
    assert C.effects.verdict_tau_ratio({"ratio": interval(1.0, 0.9, 1.1)}) == "disagrees"
    rows = lambda *rs: {"rows": {n: (r, None, None) for n, r in zip((8, 16, 32, 64), rs, strict=True)}}  # noqa: E731
    below, across, above = interval(0.9, 0.8, 0.95), interval(0.95, 0.8, 1.05), interval(1.1, 1.0, 1.2)
    assert C.design.verdict_asym_size_tau(rows(below, below, below, below)) == "agrees"
    assert C.design.verdict_asym_size_tau(rows(below, across, above, above)) == "partly"
    assert C.design.verdict_asym_size_tau(rows(above, above, above, above)) == "disagrees"


def test_statistics_on_a_real_ensemble(base):
    """The moved chapter statistics against a direct computation on the stored series."""
    e = base
    assert C.low_mode_peak(e) == float(np.median(np.nanmax(e.energies[:, :, 1:4].sum(-1) / e.total, axis=1)))
    shift = C.return_shift(e)
    from fpulib.engine.modes import fundamental_period

    np.testing.assert_array_equal(shift, (e.t_peak - e.t_recurrence) / fundamental_period(8))


# --------------------------------------------------------------------------- one median of R


@pytest.fixture(scope="module")
def base():
    return ensemble(Setting(n=8, percent=5.0), draws=6, seed=3, progress=False, workers=1)


@pytest.fixture(scope="module")
def diverging(base):
    """``base`` with 2 of its 6 draws diverged (R = NaN): the median is not the median of the finite R."""
    labels = base.labels.copy()
    labels[:2] = "diverged"
    R = np.array([np.nan, np.nan, 0.1, 0.2, 0.6, 0.9])
    return replace(base, R=R, labels=labels)


def test_median_and_quantiles_rank_diverged_draws_lowest(diverging):
    assert analysis.median_R(diverging) == pytest.approx(np.median([-1, -1, 0.1, 0.2, 0.6, 0.9]))
    np.testing.assert_allclose(
        analysis.R_quantiles(diverging, (0.0, 0.5, 1.0)), [-1.0, np.median([-1, -1, 0.1, 0.2, 0.6, 0.9]), 0.9]
    )
    assert analysis.median_R(diverging.R) == analysis.median_R(diverging)
    with pytest.raises(ValueError, match="quantiles must be values in"):
        analysis.R_quantiles(diverging, 1.5)


def test_helpers_quote_the_one_median(diverging, monkeypatch):
    glued = {}
    monkeypatch.setattr(book, "glue", lambda name, value, display=False: glued.__setitem__(name, value))
    book.glue_ensemble("x", diverging)
    assert glued["x_median_R"] == analysis.median_R(diverging)
    assert design.recurrence_summary(diverging)[3] == analysis.median_R(diverging)
    ranked = np.sort(analysis.ranked_R(diverging))
    assert analysis.ranked_R(diverging)[analysis.median_draw(diverging)] in ranked[2:4]  # a middle draw


def test_design_grid_quantiles_use_the_one_definition(diverging):
    R = np.where(np.isnan(diverging.R), 0.7, diverging.R)  # a diverged draw's stored R must not count
    grid = design.DesignGrid(
        coupling="symmetric",
        sizes=np.array([8]),
        percents=np.array([5.0]),
        R=R[None, None, :],
        depth=diverging.depth[None, None, :],
        diverged=(diverging.labels == "diverged")[None, None, :],
        draws=np.array([[6]]),
    )
    q = grid.r_quantiles((0.1, 0.5, 0.9))[:, 0, 0]
    np.testing.assert_array_equal(q, analysis.R_quantiles(diverging, (0.1, 0.5, 0.9)))


MEDIAN_OF_R = re.compile(
    r"np\.(nan)?(median|quantile|percentile)\("  # a NumPy median / quantile ...
    r"(?=[^\n]*?(\.R\b|\bR\w*\b|\br\b|\br_\w+|_R\b))"  # ... of something named R
)


def median_of_R_calls():
    found = []
    for path in sorted((ROOT / "fpulib").glob("*.py")):
        for n, line in enumerate(path.read_text().splitlines(), 1):
            if MEDIAN_OF_R.search(line):
                found.append(f"{path.name}:{n}: {line.strip()}")
    for path in NOTEBOOKS:
        for i, src in code_cells(path):
            for line in src.splitlines():
                if MEDIAN_OF_R.search(line):
                    found.append(f"{path.name}[{i}]: {line.strip()}")
    return found


ALLOWED = (
    "analysis.py",  # median_R and R_quantiles themselves
    "ensemble.py",  # EnsembleResult.pick: the median of one class's R (finite by definition of the class)
)


def test_the_grep_finds_a_bare_median_of_R():
    assert MEDIAN_OF_R.search("print(f'{np.median(e.R):.2f}')")
    assert MEDIAN_OF_R.search("glue('x', float(np.nanmedian(R0[n])))")
    assert not MEDIAN_OF_R.search("float(np.median(ens.depth))")


def test_one_function_computes_median_R():
    found = [f for f in median_of_R_calls() if not f.startswith(ALLOWED)]
    assert not found, found


def test_rules_of_chapters_07_and_08():
    ham = {"not_hamiltonian": []}
    assert C.energy.verdict_conservative(ham) == "agrees"
    assert C.energy.verdict_conservative({"not_hamiltonian": [("linear", "symmetric")]}) == "disagrees"

    def div(k_at):  # k_at(level) diverged draws in every non-conservative variant
        return {"diverged": {(v, x): (0, 0, 0, k_at(x), 100) for v in C.NONCONSERVATIVE for x in C.DIVERGENCE_LEVELS}}

    assert C.energy.verdict_bounded(div(lambda x: 0)) == "agrees"
    assert C.energy.verdict_bounded(div(lambda x: int(x >= 7))) == "partly"
    assert C.energy.verdict_bounded(div(lambda x: 1)) == "disagrees"
    rho = lambda *r: {"rho": {v: (x, 1e-6, 100) for v, x in zip(C.NONCONSERVATIVE, r, strict=True)}}  # noqa: E731
    assert C.energy.verdict_growth_effect(rho(0.7, 0.9, 0.7)) == "agrees"
    assert C.energy.verdict_growth_effect(rho(0.7, -0.9, 0.7)) == "partly"
    assert C.energy.verdict_growth_effect(rho(-0.7, -0.9, -0.7)) == "disagrees"
    runs = lambda a, b: {"R": {"RK45": a, "LSODA": b, "reference": 0.96}}  # noqa: E731
    assert C.fidelity.verdict_software(runs(0.95, 0.96)) == "agrees"
    assert C.fidelity.verdict_software(runs(0.29, 0.96)) == "partly"
    assert C.fidelity.verdict_software(runs(0.29, 0.5)) == "disagrees"


def test_statistic_of_chapter_07_on_injected_evidence():
    work = {v: (1e-16 if v in (("both", "symmetric"), ("nonlinear", "asymmetric")) else 0.02) for v in C.VARIANTS}
    v = C.energy.stat_conservative({"loop work": work})
    assert v["hamiltonian"] == [("both", "symmetric"), ("nonlinear", "asymmetric")]
    assert C.energy.verdict_conservative(v) == "disagrees" and "loop work ≥ 2e-02" in v["text"]


def test_rules_of_chapter_09():
    r = C.REASONABLE_TOLERANCE
    assert C.design.verdict_small_arrays({"tau": {8: (11.0, 9.6, 12.0)}}) == "agrees"
    assert C.design.verdict_small_arrays({"tau": {8: (r, 0.9 * r, 2 * r)}}) == "partly"
    assert C.design.verdict_small_arrays({"tau": {8: (0.5 * r, 0.4 * r, 0.6 * r)}}) == "disagrees"
    assert C.design.verdict_large_arrays({"tau": (0.05, 0.04, 0.06), "recurrence": {0.1: C.LITTLE}}) == "agrees"
    assert C.design.verdict_large_arrays({"tau": (0.16, 0.14, 0.19), "recurrence": {0.1: 0.9}}) == "partly"
    assert C.design.verdict_large_arrays({"tau": (2 * r, r, 3 * r), "recurrence": {0.1: 0.9}}) == "disagrees"
    q = lambda *lows: {"q": {c: (1.5, low, 2.0) for c, low in zip(("symmetric", "asymmetric"), lows, strict=True)}}  # noqa: E731
    assert C.design.verdict_scaling(q(1.4, 1.4)) == "agrees"
    assert C.design.verdict_scaling(q(1.4, -0.1)) == "partly"
    assert C.design.verdict_scaling(q(-0.1, -0.1)) == "disagrees"
    rows = lambda a, share: {8: ((a, 0, 0), (1.0, 0, 0), share), 16: ((a, 0, 0), (1.0, 0, 0), share)}  # noqa: E731
    assert C.design.verdict_asym_tau({"rows": rows(0.9, 0.99)}) == "agrees"
    assert C.design.verdict_asym_tau({"rows": rows(0.9, 0.7)}) == "partly"
    assert C.design.verdict_asym_tau({"rows": rows(1.1, 0.2)}) == "disagrees"
    # C18: a start is affected only minimally if at most CONSIDERABLE of its draws lose the recurrence
    starts = lambda r2, r3: {"recurrence": {1: (0.45, 0.35, 0.55), 2: r2, 3: r3}}  # noqa: E731
    minimal, much, unclear = (0.97, 0.92, 0.99), (0.5, 0.4, 0.6), (0.88, 0.8, 0.93)
    assert C.design.verdict_other_starts(starts(minimal, minimal)) == "disagrees"
    assert C.design.verdict_other_starts(starts(much, much)) == "agrees"
    assert C.design.verdict_other_starts(starts(much, unclear)) == "partly"
    assert C.design.verdict_other_starts(starts(much, minimal)) == "partly"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_no_markdown_table_holds_a_typed_verdict(path):
    """A verdict column typed into a markdown table is a hand-made result too."""
    nb = json.loads(path.read_text())
    rows = [
        line
        for cell in nb["cells"]
        if cell["cell_type"] == "markdown"
        for line in "".join(cell["source"]).splitlines()
        if re.search(r"\|\s*\**(agrees|partly|disagrees)\**\s*\|", line)
    ]
    assert not rows, rows


def test_chapter_verdicts_glues_every_verdict_of_the_chapter(base, monkeypatch):
    glued = {}
    monkeypatch.setattr(book, "glue", lambda name, value, display=False: glued.__setitem__(name, value))
    ledger = C.Ledger([c for c in C.CLAIMS if c.chapter == "02"], loader=lambda s: base)
    md = book.chapter_verdicts("02", ledger)
    assert set(glued) == {f"{c.id}_verdict" for c in ledger.claims}
    assert all(glued[f"{c.id}_verdict"] == ledger.verdict(c.id) for c in ledger.claims)
    assert md.data == verdict_table(ledger, "02")


# --------------------------------------------------------------------------- hand-written verdict prose
# Chapter 06's check cells print every claim's verdict and the sensitivity grid; nbval re-runs them
# against the ledger on every CI run, so their committed outputs are the ledger's verdicts.  The
# prose of chapters 05 and 06 that states verdicts is checked against those outputs here.

SHORT = {v[:4]: v for v in C.VERDICTS}


def prose(path) -> str:
    nb = json.loads(path.read_text())
    return " ".join(" ".join("".join(c["source"]) for c in nb["cells"] if c["cell_type"] == "markdown").split())


def check_output(path, marker: str) -> str:
    """The committed output of the ``NBVAL_CHECK_OUTPUT`` cell whose source contains ``marker``."""
    nb = json.loads(path.read_text())
    (cell,) = [c for c in nb["cells"] if c["cell_type"] == "code" and "NBVAL_CHECK_OUTPUT" in "".join(c["source"])
               and marker in "".join(c["source"])]  # fmt: skip
    return "".join("".join(o.get("text", "")) for o in cell["outputs"])


LEDGER_NB = ROOT / "book" / "06_claims_ledger.ipynb"


def recorded_verdicts() -> dict[str, tuple[str, str]]:
    """``{claim id: (verdict, statistic text)}`` as chapter 06 printed them."""
    out = {}
    for line in check_output(LEDGER_NB, "e.verdict").splitlines():
        m = re.match(r"(\w+)\s+(agrees|partly|disagrees)\s+(.*)$", line)
        if m:
            out[m.group(1)] = (m.group(2), m.group(3))
    assert set(out) == {c.id for c in C.CLAIMS}, sorted(out)
    return out


def recorded_sensitivity() -> list[dict]:
    """Chapter 06's three sensitivity tables: ``[{"cols": [(recurrence, window)], "rows": {id: [verdict]}}]``."""
    tables = []
    for line in check_output(LEDGER_NB, "for cols, verdicts in").splitlines():
        if line.startswith(" "):
            cols = [tuple(float(x) for x in c.split("/")) for c in line.split()]
            tables.append({"cols": cols, "rows": {}})
        elif line.strip():
            cid, *short = line.split()
            assert len(short) == len(tables[-1]["cols"]), line
            tables[-1]["rows"][cid] = [SHORT[s] for s in short]
    assert len(tables) == 3
    return tables


def moved(table: dict, cid: str, default: str) -> dict:
    """``{(recurrence, window): verdict}`` where claim ``cid`` differs from its ``default`` verdict."""
    return {col: v for col, v in zip(table["cols"], table["rows"][cid], strict=True) if v != default}


def chapter_06_violations(text: str, verdicts: dict, tables: list[dict]) -> list[str]:
    """The sentences of chapter 06's hinge discussion that the ledger's recorded verdicts contradict."""
    _grid, scan_r, scan_w = tables
    v = {cid: verdicts[cid][0] for cid in verdicts}
    c2 = dict(zip(scan_r["cols"], scan_r["rows"]["C2"], strict=True))
    seg = re.findall(
        r"(\d+)% \[\d+%, \d+%\] \(mode (\d); mode 1 at N = \d+, the same T_R: (\d+)%\)", verdicts["C18"][1]
    )
    checks = {
        # sentence of the chapter: whether the recorded verdicts bear it out
        "C2 is the plainest case of a verdict that is about our threshold": bool(moved(scan_r, "C2", v["C2"]))
        and c2[0.5, 0.25] == "agrees"
        and c2[0.8, 0.25] != "agrees",
        'which is the paper\'s "more than 85 %"': c2[0.5, 0.25] == "agrees",
        "compared at equal $T_R$, the other starts are about as robust as mode 1": len(seg) == 2
        and all(abs(int(m) - int(s1)) <= 10 for m, _, s1 in seg),
        "C8b's τ_90 ratio is measured at the book's threshold": not moved(scan_r, "C8b", v["C8b"])
        and not moved(scan_w, "C8b", v["C8b"]),
    }
    return [s for s, holds in checks.items() if s not in text or not holds]


def test_chapter_06_hinge_discussion_matches_the_ledger():
    text, verdicts, tables = prose(LEDGER_NB), recorded_verdicts(), recorded_sensitivity()
    assert [t["cols"][0] for t in tables] == [(0.5, 0.15), (0.5, 0.25), (0.8, 0.1)]
    assert chapter_06_violations(text, verdicts, tables) == []


def test_the_chapter_06_check_sees_a_changed_verdict():
    text, verdicts, tables = prose(LEDGER_NB), recorded_verdicts(), recorded_sensitivity()
    flipped = json.loads(json.dumps(tables))  # C2 no longer agrees at threshold 0.5
    for t in flipped:
        t["cols"] = [tuple(c) for c in t["cols"]]
    flipped[1]["rows"]["C2"][0] = "disagrees"
    assert chapter_06_violations(text, verdicts, flipped) == [
        "C2 is the plainest case of a verdict that is about our threshold",
        'which is the paper\'s "more than 85 %"',
    ]
    text = text.replace("C8b's τ_90 ratio", "C8b's ratio")
    assert chapter_06_violations(text, verdicts, tables) == ["C8b's τ_90 ratio is measured at the book's threshold"]


def chapter_05_violations(overview: str, verdicts: dict) -> list[str]:
    ids = [c.id for c in C.CLAIMS if c.chapter == "05"]  # the overview's claims 1-4, in this order
    v = {cid: verdicts[cid][0] for cid in ids}
    checks = {
        **{f"{{glue:text}}`{cid}_verdict`": True for cid in ids},  # each verdict glued from the ledger
        "Claims 2 and 3 hold as a small effect in the paper's direction": ids == ["C8", "C8a", "C8b", "C9"]
        and v["C8a"] == "agrees"
        and v["C8b"] in ("agrees", "partly")
        and "disagrees" not in (v["C8"], v["C9"]),
    }
    return [s for s, holds in checks.items() if s not in overview or not holds]


def test_chapter_05_overview_matches_the_ledger():
    nb = json.loads((ROOT / "book" / "05_asymmetric_coupling.ipynb").read_text())
    overview = " ".join("".join(nb["cells"][0]["source"]).split())
    verdicts = recorded_verdicts()
    assert chapter_05_violations(overview, verdicts) == []
    assert chapter_05_violations(overview, {**verdicts, "C8a": ("disagrees", verdicts["C8a"][1])}) == [
        "Claims 2 and 3 hold as a small effect in the paper's direction"
    ]


def test_chapter_04_glues_its_R0_verdicts_from_the_ledger():
    path = ROOT / "book" / "04_array_size.ipynb"
    text = prose(path)
    assert "still stand" not in text.replace("{glue:text}`r0_verdicts`", "")
    assert "the ledger finds that {glue:text}`r0_verdicts`" in text
    code = "".join(src for _, src in code_cells(path))
    # as one line, whatever the formatter's line breaks (book/ruff.toml: 75 columns)
    flat = re.sub(r"\(\s+", "(", re.sub(r",?\s+\)", ")", " ".join(code.split())))
    assert 'Ledger(LEDGER.chapter("04"), loader=lambda s: by_initial_energy(paper_ensemble(s)))' in flat
    assert "initial_share_metrics(ens)" in code and '"r0_verdicts"' in code
