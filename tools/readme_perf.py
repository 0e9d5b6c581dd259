"""The README's performance table, generated from the benchmark reports' JSON (never typed by hand).

``python tools/readme_perf.py`` rewrites the table between the README's ``<!-- perf:begin -->`` and
``<!-- perf:end -->`` markers from the "Summary" table that ``benchmarks/run_benchmarks.py`` stores in each
``benchmarks/results*.json`` (one column of measurements per report); ``--check`` exits 1 if the README's table
differs from what the reports give (``tests/test_readme.py`` compares the README with :func:`render`).  The reports themselves carry the
command, the CPU, the instruction set and the load of each run.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
#: The reports, in the README's column order: the JSON file and the Markdown report it belongs to.
REPORTS = ("results.json", "results_avx2.json")
BEGIN, END = "<!-- perf:begin -->", "<!-- perf:end -->"


def _summary(path: Path) -> dict:
    data = json.loads(path.read_text())
    for table in data.get("report_tables", []):
        if table.get("caption") == "Summary":
            return {"report": data.get("report", path.with_suffix(".md").name), "table": table}
    raise ValueError(f"{path} holds no 'Summary' table (rerun benchmarks/run_benchmarks.py)")


def missed(met: str) -> bool:
    """Whether a Summary row's "met" cell says the target was missed: "no", or "no" with a qualifier ("no (…)")."""
    word = met.strip(" *").split(" ", 1)[0].rstrip(",;:").lower()
    return word == "no"


def table(bench_dir: Path = ROOT / "benchmarks") -> str:
    """The Markdown table: one row per requirement of the reports' Summary tables, its target, and each report's
    measurement (bold where it misses the target)."""
    summaries = [_summary(bench_dir / name) for name in REPORTS if (bench_dir / name).exists()]
    if not summaries:
        raise ValueError(f"no benchmark report in {bench_dir} (expected {', '.join(REPORTS)})")
    rows: dict[str, dict] = {}
    for i, s in enumerate(summaries):
        headers = s["table"]["headers"]
        at = {h: headers.index(h) for h in ("requirement", "target", "measured", "met")}
        for row in s["table"]["rows"]:
            entry = rows.setdefault(row[at["requirement"]], {"target": row[at["target"]], "measured": {}})
            measured, met = row[at["measured"]], row[at["met"]]
            entry["measured"][i] = f"**{measured}**" if missed(met) else measured
    head = "| requirement | target | " + " | ".join(f"`benchmarks/{s['report']}`" for s in summaries) + " |"
    lines = [head, "|---" * (2 + len(summaries)) + "|"]
    for name, entry in rows.items():
        cells = [name, entry["target"], *(entry["measured"].get(i, "—") for i in range(len(summaries)))]
        lines.append("| " + " | ".join(c.replace("|", "/") for c in cells) + " |")
    return "\n".join(lines)


def _split(text: str) -> tuple[str, str, str]:
    if text.count(BEGIN) != 1 or text.count(END) != 1 or text.index(BEGIN) > text.index(END):
        raise ValueError(f"README.md must hold one {BEGIN} … {END} block")
    head, rest = text.split(BEGIN)
    body, tail = rest.split(END)
    return head, body, tail


def render(text: str, bench_dir: Path = ROOT / "benchmarks") -> str:
    """``text`` (the README) with its performance block replaced by :func:`table`."""
    head, _, tail = _split(text)
    return f"{head}{BEGIN}\n{table(bench_dir)}\n{END}{tail}"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="exit 1 if README.md's table is not the generated one")
    args = parser.parse_args(argv)
    text = README.read_text()
    new = render(text)
    if args.check:
        if new != text:
            print("README.md's performance table differs from the benchmark reports: run python tools/readme_perf.py")
            return 1
        return 0
    README.write_text(new)
    return 0


if __name__ == "__main__":
    sys.exit(main())
