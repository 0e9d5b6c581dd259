"""README.md starts with the two set-up commands, and CI runs exactly the second one."""

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _readme_commands():
    lines = (ROOT / "README.md").read_text().splitlines()
    assert lines[0] == "```bash", "README.md must start with the two commands"
    block = lines[1 : lines.index("```", 1)]
    return [line.split("#")[0].strip() for line in block]


def test_readme_opens_with_build_and_test_commands():
    build, test = _readme_commands()
    assert build == "make book" and test == "make test"


def test_ci_runs_the_readme_test_command():
    _, test = _readme_commands()
    ci = [line.strip() for line in (ROOT / ".ci" / "run").read_text().splitlines()]
    assert test in ci


def test_readme_stays_what_a_newcomer_needs():
    """Under 1,500 words: history lives in git and benchmarks/HISTORY.md, the API in the book's appendix."""
    words = len((ROOT / "README.md").read_text().split())
    assert words < 1500, f"README.md has {words} words"


def test_readme_performance_table_is_the_benchmark_reports_own():
    """The README's table is generated (tools/readme_perf.py) from the Summary tables of benchmarks/results*.json:
    it must equal what they give now, and a changed measurement in a report must show up as a difference."""
    import importlib.util
    import json
    import shutil
    import tempfile

    spec = importlib.util.spec_from_file_location("readme_perf", ROOT / "tools" / "readme_perf.py")
    perf = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(perf)
    text = (ROOT / "README.md").read_text()
    assert perf.render(text) == text, "run python tools/readme_perf.py"
    with tempfile.TemporaryDirectory() as tmp:
        for name in perf.REPORTS:
            shutil.copy(ROOT / "benchmarks" / name, tmp)
        path = Path(tmp) / perf.REPORTS[0]
        data = json.loads(path.read_text())
        summary = next(t for t in data["report_tables"] if t["caption"] == "Summary")
        summary["rows"][0][summary["headers"].index("measured")] = "1×"
        summary["rows"][0][summary["headers"].index("met")] = "**no**"
        path.write_text(json.dumps(data))
        changed = perf.render(text, Path(tmp))
    assert changed != text and "| **1×** |" in changed
    # only a "no" marks a miss, not a word that contains it
    assert [perf.missed(m) for m in ("**no**", "no (loaded machine)", "yes", "—", "not measured", "unknown")] == [
        True,
        True,
        False,
        False,
        False,
        False,
    ]


def test_readme_carries_no_git_hashes_or_load_averages():
    """History lives in git, the issue notes and benchmarks/HISTORY.md, not in the README."""
    import re

    text = (ROOT / "README.md").read_text()
    assert not re.search(r"\bgit [0-9a-f]{7,}\b", text), "a git hash in README.md"
    assert "load average" not in text.lower(), "a load average in README.md"
