"""The numbers the prose quotes come from glue, and the glue comes from the numbers' sources.

Two checks.  The first reads every chapter and appendix without running it: each ``{glue:text}`key```
(or ``{glue}``, ``{glue:}``, ``{glue:figure}``, ``{glue:math}`` role or directive) in the prose must be
made by a ``glue(...)`` call in a code cell of the same page, directly (``glue("key", ...)``,
``glue(f"tau_{tag}_{n}", ...)``) or through the helpers that glue for the prose (``glue_ensemble``,
``chapter_verdicts``, ``glue_fractions``).  A quoted number with no glue behind it is a hand-typed one, or a
typo that the build would only report as a warning.

The second runs the glue cells behind a few headline numbers, with ``myst_nb.glue`` captured, and
recomputes each number from the raw per-draw arrays of its source (``paper_ensemble``, the ideal
chain's simulation), independently of the helper that glued it.  It also compares the text the
prose shows, formatted as the prose formats it.
"""

from __future__ import annotations

import ast
import json
import re
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
BOOK = ROOT / "book"
PAGES = sorted(BOOK.glob("*.ipynb")) + sorted(BOOK.glob("appendix_*.md"))

#: ``{glue:text}`key:fmt```, ``{glue}`key```, ``{glue:}`key```, ``{glue:figure}`key``` ... (roles).
ROLE = re.compile(r"\{glue(?::(?:text|any|figure|math)?)?\}`([^`]+)`")
#: ``:::{glue:figure} key`` or ```` ```{glue} key ```` (directives).
DIRECTIVE = re.compile(r"^[`:]{3,}\{glue(?::(?:figure|math|any))?\}\s+(\S+)", re.MULTILINE)
#: MyST's code cells in a text notebook (the appendices).
MD_CODE = re.compile(r"^```\{code-cell\}[^\n]*\n(.*?)^```", re.MULTILINE | re.DOTALL)
#: A MyST code cell's options at its top (``:tags: [remove-input]``): not Python, dropped before parsing.
MD_OPTIONS = re.compile(r"\A(?:[ \t]*:[\w-]+:[^\n]*\n)+")


def page_cells(path: Path) -> tuple[list[str], list[str]]:
    """``(prose, code)``: the markdown and the code of a chapter notebook or a MyST appendix."""
    if path.suffix == ".ipynb":
        cells = json.loads(path.read_text(encoding="utf-8"))["cells"]
        prose = ["".join(c["source"]) for c in cells if c["cell_type"] == "markdown"]
        code = ["".join(c["source"]) for c in cells if c["cell_type"] == "code"]
        # figure captions are prose too
        for c in cells:
            fig = c.get("metadata", {}).get("mystnb", {}).get("figure", {})
            prose.append(fig.get("caption", ""))
        return prose, code
    text = path.read_text(encoding="utf-8")
    code = [MD_OPTIONS.sub("", c) for c in MD_CODE.findall(text)]
    return [MD_CODE.sub("", text)], code


def references(prose: list[str]) -> set[str]:
    """The glue keys the prose refers to (the format after the last ``:`` dropped)."""
    keys = set()
    for text in prose:
        for m in ROLE.finditer(text):
            body = m.group(1)
            key = body.rsplit("::", 1)[-1]  # "page::key" refers to another page: checked as the key
            keys.add(key.split(":", 1)[0].strip())
        keys.update(m.group(1) for m in DIRECTIVE.finditer(text))
    return keys


def _name_pattern(node: ast.expr, constants: set[str]) -> list[str]:
    """Regexes for the name a ``glue`` call's first argument can take."""
    if isinstance(node, ast.Constant) and isinstance(node.value, str):
        return [re.escape(node.value)]
    if isinstance(node, ast.JoinedStr):
        parts = []
        for v in node.values:
            if isinstance(v, ast.Constant):
                parts.append(re.escape(str(v.value)))
            else:
                parts.append(r"[\w.]*")
        return ["".join(parts)]
    if isinstance(node, ast.Name):
        # a variable: any string literal of the cell may be its value (``for key, d in zip(("fig2a", ...), ...)``)
        return [re.escape(c) for c in constants]
    return [r"\w+"]  # an expression (``KEY[setting]``): any name


def _called(call: ast.Call) -> str:
    f = call.func
    return f.id if isinstance(f, ast.Name) else f.attr if isinstance(f, ast.Attribute) else ""


def producers(code: list[str]) -> list[re.Pattern]:
    """The key patterns the code cells glue, read from their syntax trees (nothing is run)."""
    from fpulib.claims.catalogue import CLAIMS
    from fpulib.ensembles.recurrence import CLASSES

    classes = "|".join(re.escape(c.replace(" ", "_")) for c in CLASSES)
    patterns: list[str] = []
    for source in code:
        try:
            tree = ast.parse(source)
        except SyntaxError:  # a cell with IPython magics: none of the book's glue cells has one
            continue
        constants = {n.value for n in ast.walk(tree) if isinstance(n, ast.Constant) and isinstance(n.value, str)}
        for call in (n for n in ast.walk(tree) if isinstance(n, ast.Call)):
            name = _called(call)
            if name == "glue" and call.args:
                patterns += _name_pattern(call.args[0], constants)
            elif name == "glue_ensemble" and call.args:
                for prefix in _name_pattern(call.args[0], constants):
                    patterns.append(rf"{prefix}_(?:ci_)?(?:{classes})|{prefix}_median_R")
            elif name == "chapter_verdicts" and call.args and isinstance(call.args[0], ast.Constant):
                chapter = call.args[0].value
                patterns += [re.escape(f"{c.id}_verdict") for c in CLAIMS if c.chapter == chapter]
            elif name == "glue_fractions":
                patterns.append(r"(?:rec|ci|own|ownci)_\w+")
    return [re.compile(p) for p in patterns]


def unglued(path: Path) -> list[str]:
    """The keys the prose of ``path`` quotes that no glue of its code makes."""
    prose, code = page_cells(path)
    made = producers(code)
    return sorted(k for k in references(prose) if not any(p.fullmatch(k) for p in made))


def test_the_reader_finds_a_reference_without_a_glue():
    page = {"cells": [], "nbformat": 4, "nbformat_minor": 5, "metadata": {}}
    page["cells"] = [
        {"cell_type": "code", "metadata": {}, "source": 'glue("b1_recurrence", 0.6)\nglue(f"tau_s_{n}", 1.0)\n'},
        {"cell_type": "code", "metadata": {}, "source": 'glue_ensemble("b5", ens)\nchapter_verdicts("02")\n'},
        {
            "cell_type": "markdown",
            "metadata": {},
            "source": "{glue:text}`b1_recurrence:.0%`, {glue:text}`tau_s_128:.2f`, {glue:text}`b5_ci_weak`, "
            "{glue:text}`b5_median_R:.2f`, {glue:text}`C2_verdict`, {glue:text}`b1_recurence:.0%`, "
            "{glue}`b6_weak`",
        },
    ]
    assert references([page["cells"][2]["source"]]) == {
        "b1_recurrence",
        "tau_s_128",
        "b5_ci_weak",
        "b5_median_R",
        "C2_verdict",
        "b1_recurence",
        "b6_weak",
    }
    made = producers([c["source"] for c in page["cells"][:2]])
    missing = sorted(k for k in references([page["cells"][2]["source"]]) if not any(p.fullmatch(k) for p in made))
    assert missing == ["b1_recurence", "b6_weak"]  # a typo and an ensemble never glued


@pytest.mark.parametrize("path", PAGES, ids=[p.name for p in PAGES])
def test_every_number_the_prose_quotes_is_glued_on_its_page(path):
    assert unglued(path) == []


# --- the headline numbers against their sources --------------------------------------------------


def _run_cells(monkeypatch, notebook: str, markers: tuple[str, ...]) -> dict:
    """Run the code cells of ``notebook`` that contain one of ``markers``, in order; return what they glue."""
    import matplotlib
    import myst_nb

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    glued: dict = {}
    monkeypatch.setattr(myst_nb, "glue", lambda name, value, display=True: glued.__setitem__(name, value))
    monkeypatch.setattr(plt, "show", lambda *a, **k: plt.close("all"))
    monkeypatch.chdir(BOOK)
    cells = json.loads((BOOK / notebook).read_text(encoding="utf-8"))["cells"]
    namespace: dict = {}
    try:
        for cell in cells:
            source = "".join(cell["source"])
            if cell["cell_type"] == "code" and any(m in source for m in markers):
                exec(compile(source, f"{notebook}", "exec"), namespace)
    finally:
        plt.close("all")  # the cells' figures: other tests count the open ones
    return glued


def _prose_formats(notebook: str) -> dict[str, str]:
    """``{key: format}`` of the ``{glue:text}`key:fmt``` references of a notebook's prose."""
    prose, _ = page_cells(BOOK / notebook)
    out = {}
    for text in prose:
        for m in ROLE.finditer(text):
            key, _, fmt = m.group(1).partition(":")
            out.setdefault(key, fmt)
    return out


def _recurs(ens) -> np.ndarray:
    """The book's class *recurrence*, from the raw arrays: finite R >= 0.8 and depth <= 0.5."""
    R, depth = np.asarray(ens.R, float), np.asarray(ens.depth, float)
    return np.isfinite(R) & (R >= 0.8) & ~(depth > 0.5)


def _median_ranked(R) -> float:
    """Median R with diverged draws (NaN) ranked below every finite R."""
    R = np.asarray(R, float)
    return float(np.median(np.where(np.isfinite(R), R, -1.0)))


@pytest.mark.long
def test_the_introductions_headline_numbers_equal_their_sources(monkeypatch):
    from fpulib.engine.models import eq1_homogeneous
    from fpulib.engine.modes import fundamental_period, mode_energies, mode_share
    from fpulib.engine.simulate import simulate
    from fpulib.ensembles.paper import paper_ensemble
    from fpulib.ensembles.recurrence import recurrence_metrics, recurrence_time

    glued = _run_cells(monkeypatch, "intro.ipynb", ("glue_ensemble(",))
    formats = _prose_formats("intro.ipynb")

    # the ideal chain's return, measured again on a fresh run with the book's definition of R
    t1, tr = fundamental_period(64), recurrence_time(64)
    run = simulate(eq1_homogeneous(64, 0.25), 1.3 * tr, t1 / 16)
    ideal = recurrence_metrics(run.t, mode_share(mode_energies(run.x, run.v), 1), tr, t1).R
    expected = {"ideal_return": ideal, "ideal_periods": tr / t1}
    # fractions and medians from each ensemble's per-draw R and depth
    for key, fields in {
        "b1": dict(percent=1.0),
        "b5": dict(percent=5.0),
        "lin5": dict(percent=5.0, terms="linear"),
        "non5": dict(percent=5.0, terms="nonlinear"),
        "n128": dict(n=128, percent=5.0),
    }.items():
        ens = paper_ensemble(**fields)
        expected[f"{key}_recurrence"] = float(_recurs(ens).mean())
        expected[f"{key}_median_R"] = _median_ranked(ens.R)
    ens10 = paper_ensemble(percent=10.0, terms="linear")
    expected["lin10_diverged"] = float(np.mean(~np.isfinite(ens10.R)))

    for key, value in expected.items():
        assert glued[key] == pytest.approx(value, abs=2e-3), key
        if key in formats:  # and the text the reader sees
            assert format(glued[key], formats[key]) == format(value, formats[key]), key


@pytest.mark.long
def test_chapter_05s_median_R_at_N_128_ranks_the_diverged_draws_lowest(monkeypatch):
    from fpulib.ensembles.paper import paper_ensemble

    glued = _run_cells(
        monkeypatch, "05_asymmetric_coupling.ipynb", ("from fpulib", "asym_n = {", 'glue_ensemble(f"a_n')
    )
    ens = paper_ensemble(n=128, percent=5.0, terms="both", coupling="asymmetric")
    assert np.isnan(ens.R).any()  # some draws diverge: the convention matters here
    assert glued["a_n128_median_R"] == pytest.approx(_median_ranked(ens.R))
    assert glued["a_n128_median_R"] != pytest.approx(float(np.nanmedian(ens.R)), abs=5e-3)


def test_chapter_10s_scan_reuses_the_draws_of_chapter_09():
    """Chapter 10 says its scan is not an independent check of chapter 09: the bags are the same draws."""
    import xarray as xr

    from fpulib.ensembles.paper import BOOK_DRAWS, BOOK_SEED

    with xr.open_dataset(ROOT / "data" / "recovery_scan.nc") as scan:
        assert int(scan.attrs["seed"]) == BOOK_SEED
        assert int(scan.attrs["bags"]) == BOOK_DRAWS
    for n in (128, 256, 512):
        with xr.open_dataset(ROOT / "data" / f"design_{n}.nc") as design:
            assert int(design.attrs["master_seed"]) == BOOK_SEED
