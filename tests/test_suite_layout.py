"""The test suite's own layout: two test modules of one basename collide in pytest's import (the rootdir has no
packages), and the collision breaks the collection of the whole unit tier, not one file."""

from collections import Counter
from pathlib import Path

TESTS = Path(__file__).resolve().parent


def duplicate_basenames(root: Path) -> list[str]:
    """The basenames that more than one ``test_*.py`` under ``root`` has."""
    counts = Counter(p.name for p in root.rglob("test_*.py"))
    return sorted(name for name, k in counts.items() if k > 1)


def test_every_test_module_has_its_own_basename():
    assert duplicate_basenames(TESTS) == []


def test_a_duplicate_basename_is_found(tmp_path):
    (tmp_path / "browser").mkdir()
    for p in (tmp_path / "test_x.py", tmp_path / "browser" / "test_x.py", tmp_path / "test_y.py"):
        p.write_text("")
    assert duplicate_basenames(tmp_path) == ["test_x.py"]
