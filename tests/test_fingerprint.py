"""The results cache's fingerprint follows the code a computation runs (issue 19).

The key of an ensemble, and of every cached computation, covers the fpulib modules the engine imports
(:func:`fpulib.ensembles.store.code_modules` of :data:`fpulib.ensembles.store.ENGINE_ROOTS`), hashed as the interpreter runs them:
without docstrings, comments or layout.  So editing prose, an unrelated study module, the command line or
the presentation code keeps every entry, and one character changed in the kernel, a model or the recurrence
metric makes a new key.  Each test edits a copy of the package and compares the fingerprints.
"""

import functools
import shutil
from pathlib import Path

import numpy as np
import pytest

from fpulib.ensembles import cache, store
from fpulib.ensembles.ensemble import Setting
from fpulib.studies import fidelity

PACKAGE = store.PACKAGE_ROOT


@pytest.fixture
def root(tmp_path):
    """A copy of fpulib's sources to edit."""
    copy = tmp_path / "fpulib"
    shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__", "*.pyc", "*.nb[ic]"))
    return copy


def edit(root: Path, rel: str, old: str, new: str) -> None:
    path = root / rel
    text = path.read_text(encoding="utf-8")
    assert text.count(old) >= 1, f"{old!r} is not in {rel}"
    path.write_text(text.replace(old, new, 1), encoding="utf-8")


def test_the_engine_is_the_kernel_the_models_the_ensembles_and_the_recurrence_metric():
    files = store.code_modules()
    assert files == store.engine_files()
    for rel in (
        "__init__.py",
        "ensembles/ensemble.py",
        "engine/simulate.py",
        "engine/models.py",
        "engine/tolerances.py",
        "engine/modes.py",
        "engine/forces.py",
        "ensembles/recurrence.py",
        "ensembles/stats.py",
        "engine/integrators/splitting.py",
        "engine/integrators/scipy_ivp.py",
        "engine/integrators/raw.py",
        "ensembles/store.py",
    ):
        assert rel in files
    for rel in (
        "cli.py",
        "scale/sweep.py",
        "studies/design.py",
        "studies/recovery.py",
        "studies/energy.py",
        "claims/rules.py",
    ):
        assert rel not in files
    assert not any(rel.startswith("viz/") for rel in files)


def test_imports_inside_functions_and_the_packages_that_hold_a_module_count(root):
    (root / "lonely.py").write_text("def f():\n    from .engine.integrators import raw\n\n    return raw\n")
    files = set(store.code_modules(("fpulib.lonely",), root))
    assert {
        "lonely.py",
        "__init__.py",
        "engine/integrators/__init__.py",
        "engine/integrators/raw.py",
        "engine/status.py",
    } <= files
    assert "studies/design.py" not in files and "cli.py" not in files


@pytest.mark.parametrize(
    ("rel", "old", "new"),
    [
        # prose: a docstring, a comment, blank lines and layout
        ("ensembles/ensemble.py", '"""', '"""Edited.  '),
        ("engine/forces.py", "\nimport", "\n# a new comment\nimport"),
        ("ensembles/recurrence.py", "\ndef ", "\n\n\n# moved down\ndef "),
        ("engine/models.py", "    def ", '    """An attribute docstring."""\n\n    def '),
        # code the engine does not run: a study module, the command line, the sweeps, the claims, the figures
        ("studies/design.py", "\ndef ", "\ndef _new_helper():\n    return 1\n\n\ndef "),
        ("cli.py", "\ndef ", "\ndef _new_command():\n    return 2\n\n\ndef "),
        ("scale/sweep.py", "\ndef ", "\ndef _other():\n    return 3\n\n\ndef "),
        ("claims/rules.py", "\ndef ", "\ndef _rule():\n    return 4\n\n\ndef "),
        ("viz/plot.py", "\ndef ", "\ndef _style():\n    return 5\n\n\ndef "),
    ],
)
def test_editing_prose_or_code_the_engine_does_not_run_keeps_every_entry(root, rel, old, new):
    before = store.package_fingerprint(root)
    edit(root, rel, old, new)
    assert store.package_fingerprint(root) == before


@pytest.mark.parametrize(
    ("rel", "old", "new"),
    [
        ("engine/forces.py", "return r + alpha_b * r * r", "return r - alpha_b * r * r"),  # the kernel's bond force
        (
            "engine/models.py",
            "np.ones(n), np.ones(n), np.ones(n + 1)",
            "np.ones(n), np.ones(n), np.ones(n + 2)",
        ),  # Eq. 1
        ("ensembles/recurrence.py", "WINDOW = 0.25", "WINDOW = 0.26"),  # the recurrence metric's window
        ("engine/integrators/splitting.py", "a3 = 0.5 - (a1 + a2)", "a3 = 0.6 - (a1 + a2)"),  # a splitting coefficient
        (
            "engine/tolerances.py",
            "PERCENT.check(percent) / 300.0",
            "PERCENT.check(percent) / 301.0",
        ),  # how the tolerances are drawn
    ],
)
def test_one_character_in_the_engine_invalidates_every_entry(root, rel, old, new):
    before = store.package_fingerprint(root)
    edit(root, rel, old, new)
    assert store.package_fingerprint(root) != before


@pytest.mark.slow
def test_a_cached_computation_is_keyed_on_the_module_that_defines_it(root):
    """cached_arrays adds the code of ``compute``'s own module, with what it imports, to the engine's: a
    computation defined in a study module follows that module's code, and edits elsewhere keep it."""
    engine = store.package_fingerprint(root)
    study = store.code_digest(store.code_modules(("fpulib.studies.fidelity",), root), root)
    edit(root, "studies/design.py", "\ndef ", "\ndef _new_helper():\n    return 1\n\n\ndef ")
    assert store.code_digest(store.code_modules(("fpulib.studies.fidelity",), root), root) == study
    edit(root, "studies/fidelity.py", "\ndef ", "\ndef _new_helper():\n    return 1\n\n\ndef ")
    assert store.code_digest(store.code_modules(("fpulib.studies.fidelity",), root), root) != study
    assert store.package_fingerprint(root) == engine

    assert store._defining_module(fidelity.energy_error) == "fpulib.studies.fidelity"
    assert store._defining_module(functools.partial(fidelity.energy_error, None)) == "fpulib.studies.fidelity"
    assert store._defining_module(lambda: None) == __name__
    plain = store.arrays_key("demo", {})
    assert store.arrays_key("demo", {}, code="fpulib.studies.fidelity") != plain
    assert store.arrays_key("demo", {}, code="fpulib.ensembles.recurrence") == plain  # already the engine's
    assert store.arrays_key("demo", {}, code=__name__) == plain  # code outside fpulib: the engine only


def test_entries_survive_a_docstring_edit_and_not_a_kernel_edit(tmp_path, monkeypatch, root):
    """End to end: an ensemble entry made under one fingerprint is read back under the fingerprint of a
    docstring-edited package, and recomputed under that of a kernel-edited one."""
    monkeypatch.setenv("FPULIB_CACHE_DIR", str(tmp_path / "cache"))
    setting = Setting(n=8, percent=1.0)
    monkeypatch.setattr(store, "source_fingerprint", lambda: store.package_fingerprint(root))
    first = cache.cached_ensemble(setting, 2, 0)
    entries = sorted((tmp_path / "cache").glob("ensemble-*.npz"))
    edit(root, "engine/simulate.py", '"""', '"""Reworded.  ')
    again = cache.cached_ensemble(setting, 2, 0)
    assert sorted((tmp_path / "cache").glob("ensemble-*.npz")) == entries  # read, not recomputed
    np.testing.assert_array_equal(again.R, first.R)
    edit(root, "engine/forces.py", "return r + alpha_b * r * r", "return r - alpha_b * r * r")
    cache.cached_ensemble(setting, 2, 0)
    assert len(list((tmp_path / "cache").glob("ensemble-*.npz"))) == len(entries) + 1  # a new key, a new entry
