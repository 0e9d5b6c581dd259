"""The API reference (``book/appendix_api.md``) cannot silently drift from the code.

Every name in ``fpulib.__all__`` and in the ``__all__`` of each public module must be rendered by the page,
the way autodoc renders it:

* a module under ``.. automodule:: <module>`` with ``:members:`` renders each function and class of its
  ``__all__``, and each constant that has a ``#:`` comment in that module (autodoc sees no other);
* ``.. autodata::`` / ``.. autofunction::`` / ``.. autoclass::`` / ``.. py:data::`` entries render
  the objects they name;
* a name re-exported from another module is rendered if the object it names is rendered elsewhere on
  the page under the same name (``fpulib.studies.design.COUPLINGS`` is ``fpulib.engine.models.COUPLINGS``).

``fpulib``'s own names must each be linked from the page's text (``{func}`~fpulib.engine.simulate.simulate```).  Importing the
modules is all these checks cost.  One slow test also builds the page alone with Sphinx under the book's
own autodoc, napoleon and nitpick settings (``_config.yml``), warnings as errors, so that a docstring's
unresolved reference fails the unit tests, not only the book build that runs after them.
"""

import importlib
import inspect
import re
import subprocess
import sys
from pathlib import Path

import pytest
from sphinx.pycode import ModuleAnalyzer

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "book" / "appendix_api.md"
#: The public modules the appendix covers (issue 19): the package's face, then one module a layer.
MODULES = (
    "fpulib.engine.models",
    "fpulib.engine.modes",
    "fpulib.engine.tolerances",
    "fpulib.engine.status",
    "fpulib.engine.simulate",
    "fpulib.ensembles.paper",
    "fpulib.ensembles.ensemble",
    "fpulib.ensembles.recurrence",
    "fpulib.ensembles.stats",
    "fpulib.ensembles.analysis",
    "fpulib.ensembles.cache",
    "fpulib.ensembles.store",
    "fpulib.ensembles.numerics",
    "fpulib.scale.sweep",
    "fpulib.scale.grid",
    "fpulib.scale.cluster",
    "fpulib.scale.stores",
    "fpulib.scale.exports",
    "fpulib.scale.config",
    "fpulib.scale.datasets",
    "fpulib.studies.energy",
    "fpulib.studies.fidelity",
    "fpulib.studies.design",
    "fpulib.studies.own_modes",
    "fpulib.studies.placement",
    "fpulib.studies.parts",
    "fpulib.studies.recovery",
    "fpulib.claims",
    "fpulib.claims.recovery",
    "fpulib.viz.plot",
    "fpulib.viz.book",
    "fpulib.viz.claims",
    "fpulib.viz.design",
    "fpulib.viz.readable",
    "fpulib.viz.recovery",
    "fpulib.viz.static_slider",
    "fpulib.viz.widgets",
)
ROLE = re.compile(r"\{(?:class|func|data)\}`~?(fpulib\.[\w.]+)`")
DIRECTIVE = re.compile(r"^\.\. (automodule|autodata|autofunction|autoclass|py:data)::[ \t]*(\S*)", re.M)


def page_entries(text: str):
    """(automodules with ``:members:``, explicitly named objects, names the MyST text links to)."""
    members, named, summary = set(), set(), ROLE.findall(text)
    lines = text.splitlines()
    for i, line in enumerate(lines):
        m = DIRECTIVE.match(line)
        if not m:
            continue
        kind, target = m.groups()
        options = []
        j = i + 1
        while j < len(lines) and (lines[j].startswith("   ") or not lines[j].strip()):
            options.append(lines[j].strip())
            j += 1
        if kind == "automodule" and ":members:" in options:
            members.add(target)
        elif kind == "py:data":
            module = next(o.split(None, 1)[1] for o in options if o.startswith(":module:"))
            named.add(f"{module}.{target}")
        elif kind != "automodule":
            named.add(target)
    return members, named, summary


def resolve(dotted: str):
    """The object a dotted name names: the longest importable module prefix, then attributes."""
    parts = dotted.split(".")
    for k in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:k]))
        except ImportError:
            continue
        for attr in parts[k:]:
            obj = getattr(obj, attr)
        return obj
    raise ImportError(dotted)


def shared(obj) -> bool:
    """Whether ``obj`` can be told apart by identity (not a cached small int, a bool or None)."""
    return not (obj is None or isinstance(obj, bool) or (type(obj) is int and -5 <= obj <= 256))


def rendered_by_automodule(module, name: str) -> bool:
    obj = getattr(module, name)
    if inspect.isclass(obj) or inspect.isroutine(obj):
        return True
    return ("", name) in ModuleAnalyzer.for_module(module.__name__).find_attr_docs()


@pytest.fixture(scope="module")
def page():
    members, named, summary = page_entries(PAGE.read_text(encoding="utf-8"))
    rendered = {}
    for modname in members:
        module = importlib.import_module(modname)
        for name in module.__all__:
            if rendered_by_automodule(module, name):
                rendered[f"{modname}.{name}"] = getattr(module, name)
    for dotted in named:
        rendered[dotted] = resolve(dotted)
    return members, rendered, summary


def test_the_parser_reads_the_directives():
    text = (
        "```{eval-rst}\n.. automodule:: fpulib.ensembles.stats\n   :members:\n```\n"
        "```{eval-rst}\n.. automodule:: fpulib.viz\n```\n"
        "```{eval-rst}\n.. automodule:: fpulib\n.. py:data:: MAX_N\n   :module: fpulib.engine.models\n\n   Doc.\n"
        ".. autodata:: fpulib.claims.rules.STRONG\n"
        "```\n\nThe chain\n: {class}`~fpulib.engine.models.FPUTChain`, {func}`fpulib.engine.simulate.simulate`\n"
    )
    members, named, summary = page_entries(text)
    assert members == {"fpulib.ensembles.stats"}
    assert named == {"fpulib.engine.models.MAX_N", "fpulib.claims.rules.STRONG"}
    assert summary == ["fpulib.engine.models.FPUTChain", "fpulib.engine.simulate.simulate"]


def test_every_module_has_its_section(page):
    members, _, _ = page
    assert set(MODULES) <= members, f"automodule with :members: missing for {sorted(set(MODULES) - members)}"


@pytest.mark.parametrize("modname", MODULES)
def test_every_public_name_is_rendered(page, modname):
    _, rendered, _ = page
    module = importlib.import_module(modname)
    # a re-export keeps its name and is the very object rendered under the module that defines it
    elsewhere = {(dotted.rsplit(".", 1)[-1], id(obj)) for dotted, obj in rendered.items() if shared(obj)}
    missing = [
        name
        for name in module.__all__
        if f"{modname}.{name}" not in rendered
        and not (shared(getattr(module, name)) and (name, id(getattr(module, name))) in elsewhere)
    ]
    assert not missing, f"{modname}: not rendered by {PAGE.name}: {missing} (document them, or give them a #: comment)"


def test_the_package_names_are_linked_from_the_text(page):
    import fpulib

    _, _, summary = page
    objects = {id(resolve(dotted)) for dotted in summary}
    missing = [name for name in fpulib.__all__ if id(getattr(fpulib, name)) not in objects]
    assert not missing, f"fpulib.__all__ names not linked from {PAGE.name}: {missing}"


def sphinx_build(source: Path, out: Path) -> subprocess.CompletedProcess:
    """Build the MyST page ``source/index.md`` as the book builds its API appendix: MyST, autodoc and napoleon
    with ``_config.yml``'s autodoc, napoleon and nitpick settings, ``-n -W --keep-going``."""
    import yaml

    sphinx = yaml.safe_load((ROOT / "_config.yml").read_text(encoding="utf-8"))["sphinx"]
    config = {k: v for k, v in sphinx["config"].items() if k.startswith(("autodoc_", "napoleon_", "nitpick"))}
    config["nitpick_ignore_regex"] = [tuple(x) for x in config.get("nitpick_ignore_regex", [])]
    extensions = ["myst_parser", *sphinx["extra_extensions"]]
    (source / "conf.py").write_text(
        f"import sys\nsys.path.insert(0, {str(ROOT)!r})\nproject = 'api'\nextensions = {extensions!r}\n"
        "myst_enable_extensions = ['dollarmath', 'amsmath', 'colon_fence']\n"
        + "".join(f"{k} = {v!r}\n" for k, v in config.items()),
        encoding="utf-8",
    )
    cmd = [sys.executable, "-m", "sphinx", "-q", "-n", "-W", "--keep-going", "-b", "html", str(source), str(out)]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=300, check=False)


@pytest.mark.long
def test_the_appendix_builds_alone_under_nitpick(tmp_path):
    (tmp_path / "src").mkdir()
    (tmp_path / "src" / "index.md").write_text(PAGE.read_text(encoding="utf-8"), encoding="utf-8")
    done = sphinx_build(tmp_path / "src", tmp_path / "out")
    assert done.returncode == 0, done.stderr[-4000:]
    assert (tmp_path / "out" / "index.html").stat().st_size > 100_000  # the whole reference, rendered


@pytest.mark.slow  # several seconds: make unit runs it, make unit-fast does not
def test_the_appendix_build_fails_on_an_unresolved_reference(tmp_path):
    (tmp_path / "src").mkdir()
    page = (
        "# API\n\n```{eval-rst}\n.. automodule:: fpulib.engine.status\n   :members:\n```\n\n"
        "See {func}`fpulib.engine.status.no_such_function`.\n"
    )
    (tmp_path / "src" / "index.md").write_text(page, encoding="utf-8")
    done = sphinx_build(tmp_path / "src", tmp_path / "out")
    assert done.returncode != 0 and "fpulib.engine.status.no_such_function" in done.stderr, done.stderr
