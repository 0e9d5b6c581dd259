"""Run ``jupyter-book`` with a bounded wait slice on the kernel client's sockets (the fix for the build stall).

The stall (README, "Soak"): nbclient waits for a cell's ``execute_reply`` with one
``await socket.poll(timeout)`` on jupyter_client's asyncio shell channel, ``timeout`` being the whole
per-cell ``execute.timeout``.  pyzmq's asyncio poll is woken by the socket's edge-triggered file
descriptor; when that wake-up is missed, the reply sits in the client's socket unseen, both processes
idle, until the poll's deadline, where pyzmq's final non-blocking check finds it and the cell "passes"
after exactly ``timeout`` seconds (the soak measured a cell of chapter 04 at 300.02 s with
``--timeout 300``).  With the old ``timeout: 1800`` each such cell cost 30 minutes.

:func:`install` replaces ``AsyncZMQSocketChannel.get_msg`` by the same wait cut into slices of at
most :data:`SLICE` seconds: every slice ends with that non-blocking check, so a missed wake-up costs
at most one slice, and the total wait (and its ``Empty`` at the deadline) is unchanged.

    .venv/bin/python tools/nbexec.py build . --warningiserror     # = jupyter-book build, with the fix
"""

from __future__ import annotations

import sys
import time
from queue import Empty

import zmq

#: Longest single wait on a kernel socket (s): the most a missed wake-up can cost.
SLICE = 1.0
#: Messages seen only by a slice's final check, after its whole wait (missed wake-ups that the slice
#: caught; on a loaded machine a late but not missed wake-up can also land here).  Read by tools/soak.py.
LATE = {"count": 0}
#: Which channel a socket serves, by its type (nbclient waits on shell and iopub only).
_KINDS = {zmq.SUB: "iopub", zmq.DEALER: "shell"}


async def get_msg(self, timeout: float | None = None):
    """``AsyncZMQSocketChannel.get_msg`` with the wait cut into slices of at most :data:`SLICE` s."""
    deadline = None if timeout is None else time.monotonic() + max(0.0, float(timeout))
    while True:
        wait = SLICE if deadline is None else min(SLICE, max(0.0, deadline - time.monotonic()))
        start = time.monotonic()
        if await self.socket.poll(int(wait * 1000)):
            if wait > 0 and time.monotonic() - start >= wait:
                kind = _KINDS.get(getattr(self.socket, "type", None), "other")
                LATE["count"] += 1
                LATE[kind] = LATE.get(kind, 0) + 1
            return await self._recv()
        if deadline is not None and time.monotonic() >= deadline:
            raise Empty


def install() -> None:
    """Patch jupyter_client's asyncio channel (idempotent)."""
    from jupyter_client.channels import AsyncZMQSocketChannel

    AsyncZMQSocketChannel.get_msg = get_msg


def main(argv=None) -> int:
    install()
    from jupyter_book.cli.main import main as jupyter_book

    return jupyter_book(args=sys.argv[1:] if argv is None else argv)


if __name__ == "__main__":
    sys.exit(main())
