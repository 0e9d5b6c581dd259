"""Every name a chapter imports exists: the import statements of each notebook, run in seconds.

The book build finds a missing name only when it reaches that chapter (minutes in); this test finds it
with the unit tests.  It runs every top-level ``import``/``from ... import`` of every code cell of every
chapter (cells are parsed with :mod:`ast`; IPython magics and shell lines are skipped), in a fresh
namespace per notebook, so a renamed or removed engine function fails here, naming the notebook.  It also
reads every ``alias.name`` of a chapter whose ``alias`` is an imported fpulib module (``from fpulib.studies
import recovery as RC`` … ``RC.cost_scale(...)``), so a removed module-level name fails here too.
"""

from __future__ import annotations

import ast
import json
import types
from pathlib import Path

import pytest

BOOK = Path(__file__).resolve().parent.parent / "book"
NOTEBOOKS = sorted(BOOK.glob("*.ipynb"))


def _trees(path: Path) -> list[ast.Module]:
    """The parsed code cells of the notebook (IPython magics and shell lines dropped), in order."""
    nb = json.loads(path.read_text(encoding="utf-8"))
    out = []
    for cell in nb["cells"]:
        if cell["cell_type"] != "code":
            continue
        source = "".join(cell["source"])
        lines = [ln for ln in source.splitlines() if not ln.lstrip().startswith(("%", "!"))]
        out.append(ast.parse("\n".join(lines)))
    return out


def import_statements(path: Path) -> list[str]:
    """The source of every top-level import statement of the notebook's code cells, in order."""
    return [
        ast.unparse(node)
        for tree in _trees(path)
        for node in tree.body
        if isinstance(node, ast.Import | ast.ImportFrom)
    ]


def module_attributes(path: Path) -> list[tuple[str, str]]:
    """Every ``(alias, name)`` of an ``alias.name`` the notebook reads, for the names it binds by an import."""
    aliases = set()
    for tree in _trees(path):
        for node in tree.body:
            if isinstance(node, ast.Import | ast.ImportFrom):
                aliases |= {a.asname or a.name.split(".")[0] for a in node.names}
    return sorted(
        {
            (node.value.id, node.attr)
            for tree in _trees(path)
            for node in ast.walk(tree)
            if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in aliases
        }
    )


@pytest.mark.slow
def test_the_book_has_chapters():
    assert len(NOTEBOOKS) >= 10
    assert all(import_statements(p) for p in NOTEBOOKS), "every chapter imports fpulib"


def test_a_missing_name_is_caught(tmp_path):
    nb = {
        "cells": [
            {
                "cell_type": "code",
                "source": ["%matplotlib inline\n", "from fpulib.ensembles.ensemble import no_such_name\n"],
            }
        ]
    }
    path = tmp_path / "x.ipynb"
    path.write_text(json.dumps(nb))
    with pytest.raises(ImportError, match="no_such_name"):
        exec("\n".join(import_statements(path)), {})


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_imports(path):
    source = "\n".join(import_statements(path))
    exec(compile(source, f"<imports of {path.name}>", "exec"), {})


def test_a_missing_module_attribute_is_caught(tmp_path):
    nb = {
        "cells": [
            {"cell_type": "code", "source": ["from fpulib.studies import recovery as RC\n", "RC.no_such_name(1)\n"]}
        ]
    }
    path = tmp_path / "x.ipynb"
    path.write_text(json.dumps(nb))
    assert module_attributes(path) == [("RC", "no_such_name")]
    assert missing_attributes(path) == ["RC.no_such_name"]


def missing_attributes(path: Path) -> list[str]:
    """The ``alias.name`` reads of the notebook whose ``alias`` is an fpulib module without ``name``."""
    namespace: dict = {}
    exec(compile("\n".join(import_statements(path)), f"<imports of {path.name}>", "exec"), namespace)
    out = []
    for alias, name in module_attributes(path):
        value = namespace.get(alias)
        if isinstance(value, types.ModuleType) and value.__name__.startswith("fpulib") and not hasattr(value, name):
            out.append(f"{alias}.{name}")
    return out


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_module_attributes_exist(path):
    assert missing_attributes(path) == []
