"""fpulib.viz.book: the helpers the chapters share."""

from pathlib import Path

import numpy as np
import pytest

from fpulib.viz import book

ROOT = Path(__file__).resolve().parents[1]


def test_glue_hands_python_numbers_to_myst_nb(monkeypatch):
    """NumPy 2 writes repr(np.float64(0.27)) as 'np.float64(0.27)', which {glue:text}`key:.2f` cannot parse."""
    import myst_nb

    seen = {}
    monkeypatch.setattr(myst_nb, "glue", lambda name, value, display=True: seen.update({name: (value, display)}))
    book.glue("a", np.float64(0.27))
    book.glue("b", np.int64(3))
    book.glue("c", np.array(1.5))
    book.glue("d", "[1%, 2%]", display=True)
    assert seen == {"a": (0.27, False), "b": (3, False), "c": (1.5, False), "d": ("[1%, 2%]", True)}
    assert all(type(v) in (float, int, str) for v, _ in seen.values())
    assert float(repr(seen["a"][0])) == pytest.approx(0.27)


def test_report_tables_reads_every_table_of_a_report_with_its_heading():
    from fpulib.viz.book import markdown_table, report_tables

    report = "\n".join(
        [
            "# Benchmarks",
            "- run 1",
            "## (a) Work-precision",
            "| method | s |",
            "|---|---|",
            "| bm6 | 1 |",
            "",
            "| N | s |",
            "|---|---|",
            "| 64 | 2 |",
            "## (e) Batch kernel",
            "### Ensemble, 100 draws",
            "| workers | s |",
            "|---|---|",
            "| 2 | 1.3 |",
            "## History",
            "| old | table |",
            "|---|---|",
        ]
    )
    found = report_tables(report)
    assert [t["caption"] for t in found] == [
        "(a) Work-precision, by method",
        "(a) Work-precision, by N",
        "(e) Ensemble, 100 draws",
    ]
    assert found[2] == {"caption": "(e) Ensemble, 100 draws", "headers": ["workers", "s"], "rows": [["2", "1.3"]]}
    assert markdown_table(found[2]) == "| workers | s |\n|---|---|\n| 2 | 1.3 |"


def test_the_benchmark_report_and_json_render_every_table_and_row():
    """results.json holds every table of its report (``benchmarks/suite/common.py``: attach_report), cell for cell."""
    import json

    from fpulib.viz.book import markdown_table, report_tables, work_precision_table

    for name in ("results", "results_avx2"):
        bench = json.loads((ROOT / "benchmarks" / f"{name}.json").read_text())
        table = work_precision_table(bench).splitlines()
        assert len(table) == 2 + len(bench["rows"]) and all(r["method"] in "".join(table) for r in bench["rows"])
        report = (ROOT / "benchmarks" / f"{name}.md").read_text().split("\n## History")[0]
        header_rows = [line for line in report.splitlines() if line.startswith("|---")]
        assert bench["report_tables"] == report_tables(report)  # the JSON is the report's, as it stands
        assert len(bench["report_tables"]) == len(header_rows) >= 8  # every table, none twice
        for t in bench["report_tables"]:  # each renders back to the report's own rows
            rows = markdown_table(t).splitlines()[2:]
            assert all(" ".join(r.split()) in " ".join(report.split()) for r in rows), t["caption"]
