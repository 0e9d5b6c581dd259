"""The layers cannot invert: import-linter's contracts (``[tool.importlinter]`` in pyproject.toml).

``lint-imports`` (run by ``make lint``; its runs here are marked slow) checks that only ``fpulib.viz``
imports plotting, widget or notebook libraries or ``fpulib.viz`` itself, that no module imports the
command line ``fpulib.cli``, and that imports point down the layers (the command line over the figures
over the claims over the studies over the sweeps over the ensembles over the engine, and the layers
inside each subpackage), directly or through other modules.  These tests run it on the package as it
is, then on a temporary copy with one wrong-way import injected, which it must refuse, naming the
import.  A separate check finds no import cycle among the modules (Tarjan's strongly connected
components of grimp's graph, itself checked on a small package with a cycle).  Independently, the
whole engine is imported in a fresh interpreter in which the presentation libraries cannot be
imported at all.
"""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "fpulib"
PRESENTATION_LIBRARIES = ("matplotlib", "ipywidgets", "IPython", "myst_nb")
LINT = "from importlinter.cli import lint_imports_command; lint_imports_command()"


def lint_imports(root: Path) -> subprocess.CompletedProcess:
    """``lint-imports`` over the ``fpulib`` under ``root`` with the contracts of ``root/pyproject.toml``."""
    return subprocess.run(
        [sys.executable, "-c", LINT, "--no-cache"],
        cwd=root,
        env={"PYTHONPATH": str(root), "PATH": "/usr/bin:/bin", "NO_COLOR": "1", "COLUMNS": "200"},
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )


@pytest.fixture
def package_copy(tmp_path):
    """A copy of the package and of pyproject.toml in ``tmp_path``, for injecting imports into."""
    shutil.copytree(PACKAGE, tmp_path / "fpulib", ignore=shutil.ignore_patterns("__pycache__", "*.nb[ic]"))
    shutil.copy(ROOT / "pyproject.toml", tmp_path)
    return tmp_path


def inject(root: Path, module: str, line: str) -> None:
    """Append ``line`` (an import) to ``fpulib/<module>.py`` under ``root`` (``module`` such as ``engine/models``)."""
    path = root / "fpulib" / f"{module}.py"
    path.write_text(path.read_text(encoding="utf-8") + f"\n{line}\n", encoding="utf-8")


@pytest.mark.slow
def test_the_contracts_hold_on_the_package():
    out = lint_imports(ROOT)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    assert "0 broken" in out.stdout and "BROKEN" not in out.stdout


@pytest.mark.slow
def test_the_copy_is_what_lint_imports_reads(package_copy):
    out = lint_imports(package_copy)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]


@pytest.mark.slow
@pytest.mark.parametrize(
    ("module", "line", "contract", "named"),
    [
        # the engine draws: a plotting library in a model module
        ("engine/models", "import matplotlib.pyplot", "Only fpulib.viz draws", "fpulib.engine.models -> matplotlib"),
        # a study imports the presentation package
        ("studies/energy", "from ..viz import plot", "Only fpulib.viz draws", "fpulib.studies.energy -> fpulib.viz"),
        # the engine imports the ensembles above it (inside a function counts as well)
        (
            "engine/simulate",
            "def _f():\n    from ..ensembles.ensemble import Setting",
            "Imports point down the layers",
            "fpulib.engine.simulate -> fpulib.ensembles.ensemble",
        ),
        # the ensembles import a study, the statistics the claims
        (
            "ensembles/recurrence",
            "from ..studies import design",
            "Imports point down the layers",
            "fpulib.ensembles.recurrence -> fpulib.studies.design",
        ),
        (
            "ensembles/stats",
            "import fpulib.claims.rules",
            "Imports point down the layers",
            "fpulib.ensembles.stats -> fpulib.claims.rules",
        ),
        # inside the ensembles: the metric imports the ensembles (the ensemble -> recurrence -> cache cycle)
        (
            "ensembles/store",
            "def _h():\n    from .ensemble import ensemble",
            "Inside the ensembles",
            "fpulib.ensembles.store -> fpulib.ensembles.ensemble",
        ),
        # inside the engine: a force imports the integrator
        (
            "engine/forces",
            "from .integrators import splitting",
            "Inside the engine",
            "fpulib.engine.forces -> fpulib.engine.integrators.splitting",
        ),
        # a shared claim rule imports a study again (a chapter's rule belongs in its claims module)
        (
            "claims/rules",
            "def _d():\n    from ..studies.design import DRAWS_128",
            "The shared rules, one claim and the thresholds import no study",
            "fpulib.claims.rules -> fpulib.studies.design",
        ),
        # the chapter rules import the ledger above them
        (
            "claims/energy",
            "from .ledger import Ledger",
            "Inside the claims",
            "fpulib.claims.energy -> fpulib.claims.ledger",
        ),
        # a library module imports the command line (the design -> __main__ cycle of issue 19)
        (
            "studies/design",
            "def _g():\n    from ..cli import main",
            "The command line is on top",
            "fpulib.studies.design -> fpulib.cli",
        ),
    ],
)
def test_lint_imports_fails_on_one_wrong_way_import(package_copy, module, line, contract, named):
    inject(package_copy, module, line)
    out = lint_imports(package_copy)
    assert out.returncode == 1, out.stdout[-3000:] + out.stderr[-3000:]
    report = out.stdout.split("Broken contracts", 1)[-1]
    assert contract in report and named in report, out.stdout[-3000:]


def import_cycles(package: str = "fpulib") -> list[list[str]]:
    """The import cycles among the modules of ``package`` (strongly connected groups of two or more,
    a package's ``__init__`` counted as its own module), from grimp's import graph (import-linter's)."""
    import grimp

    graph = grimp.build_graph(package, cache_dir=None)
    modules = sorted(graph.modules)
    edges = {m: {i for i in graph.find_modules_directly_imported_by(m) if i in graph.modules} for m in modules}
    index, low, on_stack, stack, groups, counter = {}, {}, set(), [], [], [0]

    def visit(m):  # Tarjan's strongly connected components
        index[m] = low[m] = counter[0]
        counter[0] += 1
        stack.append(m)
        on_stack.add(m)
        for n in edges[m]:
            if n not in index:
                visit(n)
                low[m] = min(low[m], low[n])
            elif n in on_stack:
                low[m] = min(low[m], index[n])
        if low[m] == index[m]:
            group = []
            while True:
                n = stack.pop()
                on_stack.discard(n)
                group.append(n)
                if n == m:
                    break
            if len(group) > 1:
                groups.append(sorted(group))

    for m in modules:
        if m not in index:
            visit(m)
    return groups


@pytest.mark.slow
def test_no_module_is_in_an_import_cycle():
    assert import_cycles() == []


def test_the_cycle_check_finds_a_cycle(tmp_path, monkeypatch):
    pkg = tmp_path / "cyc"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from . import b\n")
    (pkg / "b.py").write_text("def f():\n    from . import c\n")
    (pkg / "c.py").write_text("from .a import b\n")
    (pkg / "d.py").write_text("from . import a\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    assert import_cycles("cyc") == [["cyc.a", "cyc.b", "cyc.c"]]


_BLOCKER = """
import importlib.abc, sys
BLOCKED = {blocked!r}
class Blocker(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path, target=None):
        if name.split(".")[0] in BLOCKED:
            raise ImportError(f"{{name}} is a presentation library: the engine must not import it")
        return None
sys.meta_path.insert(0, Blocker())
import pkgutil, importlib, fpulib
names = [m.name for m in pkgutil.walk_packages(fpulib.__path__, "fpulib.") if not m.name.startswith("fpulib.viz")]
for name in names:
    importlib.import_module(name)
print(len(names))
"""


@pytest.mark.slow
def test_the_engine_imports_in_an_interpreter_without_plotting_or_widget_libraries():
    code = _BLOCKER.format(blocked=PRESENTATION_LIBRARIES)
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120, check=False
    )
    assert out.returncode == 0, out.stderr[-3000:]
    assert int(out.stdout.split()[-1]) >= 15  # every engine module was imported


def private_imports(paths) -> list[str]:
    """Where a module imports another fpulib module's private name (``from fpulib.x import _y``,
    ``from .x import _y``, or ``x._y`` on a module imported from fpulib).  ``fpulib._validate``, ``fpulib._limits`` and
    ``fpulib._interrupt`` are private modules of public helpers, shared by every layer."""
    import ast

    shared = ("_validate", "_limits", "_interrupt")
    found = []
    for path in paths:
        tree = ast.parse(path.read_text(encoding="utf-8"))
        modules = {}
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and (node.level or (node.module or "").startswith("fpulib")):
                for alias in node.names:
                    if alias.name.startswith("_") and not alias.name.startswith("__") and alias.name not in shared:
                        found.append(f"{path.name}:{node.lineno}: imports {alias.name} from {node.module}")
                    modules[alias.asname or alias.name] = node.module
            elif isinstance(node, ast.Import):
                modules.update({a.asname or a.name: a.name for a in node.names if a.name.startswith("fpulib")})
        for node in ast.walk(tree):
            if (
                isinstance(node, ast.Attribute)
                and isinstance(node.value, ast.Name)
                and node.value.id in modules
                and node.attr.startswith("_")
                and not node.attr.startswith("__")
                and node.attr not in shared
            ):
                found.append(f"{path.name}:{node.lineno}: uses {node.value.id}.{node.attr}")
    return found


@pytest.mark.slow
def test_no_module_uses_another_modules_private_names():
    paths = [*PACKAGE.rglob("*.py"), *(ROOT / "benchmarks").rglob("*.py"), *(ROOT / "tools").glob("*.py")]
    assert private_imports(paths) == []


def test_the_private_name_check_finds_one(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("from .ensemble import _plan\nimport fpulib.engine.simulate as S\nS._hidden()\n")
    assert len(private_imports([bad])) == 2
