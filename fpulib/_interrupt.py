"""Cooperative stop for the compiled kernels and the SciPy right-hand side (Ctrl-C).

A :class:`StopToken` wraps a one-byte NumPy array.  The splitting kernel reads ``flag[0]``
at the end of every step (a byte load; the arithmetic is untouched, so results are
bit-identical) and returns :attr:`fpulib.status.Status.INTERRUPTED`; the SciPy back end checks
it after every solver step.  Setting the flag from another thread is safe: the kernel runs
without the GIL.

:func:`run_interruptible` is how :func:`fpulib.simulate` turns Ctrl-C into a stop: called in
the main thread it runs the work in a worker thread and waits in short timed joins, so a
``KeyboardInterrupt`` reaches the main thread at once; it then sets the token, waits for the
worker to stop (within one step) and re-raises.
"""

from __future__ import annotations

import threading

import numpy as np

from ._validate import ParameterTypeError

__all__ = ["JOIN_INTERVAL", "StopToken", "run_interruptible"]

#: Seconds between the main thread's checks for Ctrl-C while a worker runs.
JOIN_INTERVAL = 0.05
#: Seconds to wait, after Ctrl-C, for the worker to see the flag before re-raising anyway.
_STOP_GRACE = 5.0


class StopToken:
    """A stop request shared with running kernels: ``token.set()`` asks them to stop.

    ``flag`` is a 1-element ``uint8`` array (0: run, 1: stop) passed to the compiled kernel.
    One token may be shared by many runs (e.g. all draws of an ensemble).
    """

    __slots__ = ("flag",)

    def __init__(self) -> None:
        self.flag = np.zeros(1, dtype=np.uint8)

    def set(self) -> None:
        """Ask every run holding this token to stop."""
        self.flag[0] = 1

    def is_set(self) -> bool:
        """True once :meth:`set` was called."""
        return bool(self.flag[0])

    def __repr__(self) -> str:
        return f"StopToken(is_set={self.is_set()})"


def check_stop(stop) -> StopToken | None:
    """``stop`` if it is a :class:`StopToken` or None; otherwise a ``TypeError`` naming ``stop``."""
    if stop is not None and not isinstance(stop, StopToken):
        raise ParameterTypeError(f"stop must be a fpulib._interrupt.StopToken or None, got {type(stop).__name__}")
    return stop


def run_interruptible(work, stop: StopToken | None):
    """``work(token)`` with Ctrl-C turned into a stop of the kernel and a re-raised ``KeyboardInterrupt``.

    With a ``stop`` token, or off the main thread, ``work(stop)`` runs here (the caller owns the
    stop).  Otherwise it runs in a worker thread with a fresh token.
    """
    if stop is not None or threading.current_thread() is not threading.main_thread():
        return work(stop)
    token = StopToken()
    box: dict = {}

    def target():
        try:
            box["value"] = work(token)
        except BaseException as exc:  # handed to the caller below
            box["error"] = exc

    worker = threading.Thread(target=target, name="fpulib-simulate", daemon=True)
    worker.start()
    try:
        while worker.is_alive():
            worker.join(JOIN_INTERVAL)
    except KeyboardInterrupt:
        token.set()
        worker.join(_STOP_GRACE)
        raise
    if "error" in box:
        raise box["error"]
    return box["value"]
