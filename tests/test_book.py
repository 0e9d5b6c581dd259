"""fpulib.viz.book: the helpers the chapters share."""

import numpy as np
import pytest

from fpulib.viz import book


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
