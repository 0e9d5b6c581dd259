"""STAND-IN, branch ``ensemble`` only: the minimal ``StopToken`` interface that :mod:`fpulib.ensemble` uses.

The kernel branch ships the real ``fpulib/_interrupt.py`` (same class, same members) together with
``simulate(..., stop=)``; at merge its version replaces this file.
"""

from __future__ import annotations

import numpy as np

__all__ = ["StopToken"]


class StopToken:
    """A stop request shared between threads: ``flag`` is a 1-element uint8 array the compiled kernel can poll."""

    def __init__(self) -> None:
        self.flag = np.zeros(1, dtype=np.uint8)

    def set(self) -> None:
        self.flag[0] = 1

    def is_set(self) -> bool:
        return bool(self.flag[0])
