"""The layers cannot invert: only the presentation subpackage imports plotting, widget or notebook libraries.

The engine and study code (models through ensembles, the cache, statistics, claims and the design chart)
must import without matplotlib, ipywidgets, IPython or myst_nb; everything that draws, displays or glues
lives in ``fpulib.viz``.  The test reads every module's imports with ``ast`` (top-level and inside
functions) and, independently, imports the whole engine in a fresh interpreter in which those libraries
cannot be imported at all.
"""

import ast
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "fpulib"
PRESENTATION = PACKAGE / "viz"
PRESENTATION_LIBRARIES = ("matplotlib", "ipywidgets", "IPython", "myst_nb")


def _imports(path: Path) -> set[str]:
    """Top-level names of every module imported anywhere in ``path`` (absolute imports only)."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            names.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split(".")[0])
    return names


def _relative_imports(path: Path) -> set[str]:
    """Dotted fpulib modules that ``path`` imports relatively or absolutely (to catch engine -> viz)."""
    package = ".".join(path.relative_to(ROOT).with_suffix("").parts[:-1])
    out = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                mod = ".".join([*base, node.module] if node.module else base)
                out.add(mod)
                out.update(f"{mod}.{a.name}" for a in node.names)
            elif node.module and node.module.startswith("fpulib"):
                out.add(node.module)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name.startswith("fpulib"))
    return out


def test_every_module_that_imports_a_presentation_library_is_inside_the_presentation_package():
    offenders = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        hits = _imports(path) & set(PRESENTATION_LIBRARIES)
        if hits and PRESENTATION not in path.parents:
            offenders[str(path.relative_to(ROOT))] = sorted(hits)
    assert offenders == {}, f"engine modules import presentation libraries: {offenders}"
    # and the check is not vacuous: the presentation package does use them
    users = [p for p in PRESENTATION.rglob("*.py") if _imports(p) & set(PRESENTATION_LIBRARIES)]
    assert len(users) >= 3


def test_no_engine_module_imports_the_presentation_package():
    offenders = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        if PRESENTATION in path.parents:
            continue
        bad = sorted(m for m in _relative_imports(path) if m == "fpulib.viz" or m.startswith("fpulib.viz."))
        if bad:
            offenders[str(path.relative_to(ROOT))] = bad
    assert offenders == {}, f"engine modules import fpulib.viz: {offenders}"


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


def test_the_engine_imports_in_an_interpreter_without_plotting_or_widget_libraries():
    code = _BLOCKER.format(blocked=PRESENTATION_LIBRARIES)
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120, check=False
    )
    assert out.returncode == 0, out.stderr[-3000:]
    assert int(out.stdout.split()[-1]) >= 15  # every engine module was imported
