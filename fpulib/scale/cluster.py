"""Where a sweep runs: a scheduler address checked and contacted, or an embedded LocalCluster; the workers' numerics.

``client=`` an existing Client; else ``scheduler=`` (or ``$FPULIB_SCHEDULER``) the address of a
running scheduler, checked within ``connect_timeout`` s (default :data:`CONNECT_SECONDS`):
malformed, refused, silent (no dask handshake) and worker-less schedulers are refused with a
``ValueError`` naming the address; else an embedded :class:`distributed.LocalCluster` (processes,
one thread each, :func:`os.cpu_count` workers, no dashboard unless ``dashboard=True``) that is closed
when the sweep ends, also on an error or Ctrl-C.  Its worker processes are spawned, which re-imports
the calling script: a script must call :func:`fpulib.scale.sweep.sweep` under
``if __name__ == "__main__":``; without it the sweep fails at once saying so.  The workers of one
sweep must share one numerics fingerprint (:mod:`fpulib.ensembles.numerics`).
"""

from __future__ import annotations

import os
import re
import socket
import struct
import sys
import time
from contextlib import contextmanager

from .._validate import ParameterTypeError, check_real
from ..ensembles.numerics import ATTRIBUTE as NUMERICS_ATTR
from ..ensembles.numerics import Numerics, fingerprint

__all__ = ["CONNECT_SECONDS", "check_scheduler"]

#: Default of ``connect_timeout`` — how long to wait for a scheduler's answer, and for it to have a worker (s).
CONNECT_SECONDS = 10
#: How long to wait for the embedded LocalCluster's worker processes to come up (s).
CLUSTER_SECONDS = 60


_ADDRESS = re.compile(r"^(?:(?P<scheme>[a-z]+)://)?(?P<host>\[[0-9a-fA-F:]+\]|[^\s:/\[\]]+):(?P<port>[0-9]+)/?$")
_GUARD = (
    "the embedded LocalCluster cannot start its worker processes from a script that calls sweep() at import: "
    'put the call under `if __name__ == "__main__":` (worker processes are spawned and import the script again)'
)


def parse_address(address) -> tuple[str, str, int]:
    """``(address, host, port)`` of a scheduler address, or ``ValueError`` saying what one looks like."""
    what = "scheduler (--scheduler, $FPULIB_SCHEDULER)"
    if not isinstance(address, str):
        raise ParameterTypeError(f"{what} must be an address string such as 'tcp://host:port', got {address!r}")
    m = _ADDRESS.match(address.strip())
    scheme = m and (m["scheme"] or "tcp")
    if not m or scheme not in ("tcp", "tls") or not 1 <= int(m["port"]) <= 65535:
        raise ValueError(
            f"{what} {address!r} is not a scheduler address; give tcp://host:port (port 1..65535), "
            "e.g. tcp://127.0.0.1:8786"
        )
    return f"{scheme}://{m['host']}:{int(m['port'])}", m["host"].strip("[]"), int(m["port"])


def _probe(address: str, host: str, port: int, timeout: float) -> None:
    """Connect to ``host:port`` and wait for a dask handshake (a scheduler speaks first), within ``timeout`` s."""
    deadline = time.monotonic() + timeout
    try:
        sock = socket.create_connection((host, port), timeout=timeout)
    except ConnectionRefusedError:
        raise ValueError(
            f"scheduler {address}: connection refused (nothing listens there); start one (dask scheduler) "
            "or give the right --scheduler"
        ) from None
    except TimeoutError:
        raise ValueError(
            f"scheduler {address}: no connection within {timeout:g} s (--connect-timeout); check the address"
        ) from None
    except OSError as exc:
        raise ValueError(f"scheduler {address}: cannot connect ({exc.strerror or exc}); check the address") from None
    with sock:
        sock.settimeout(max(deadline - time.monotonic(), 0.05))
        try:
            head = sock.recv(8, socket.MSG_WAITALL) if address.startswith("tcp") else b"tls"
        except TimeoutError:
            head = b""
        except OSError as exc:
            raise ValueError(f"scheduler {address}: the connection failed ({exc.strerror or exc})") from None
    if address.startswith("tcp") and (len(head) < 8 or not 0 < struct.unpack("<Q", head)[0] < 2**26):
        said = f"it sent {head!r}" if head else f"it sent nothing within {timeout:g} s (--connect-timeout)"
        raise ValueError(
            f"scheduler {address} is not a dask scheduler, or is stuck: it accepted the connection but {said}; "
            "check the address (and that the port is the scheduler's, not its dashboard's)"
        )


def _client_for(address: str, timeout: float):
    """A Client to ``address`` with at least one worker, or ``ValueError`` within ``timeout`` s in all."""
    address, host, port = parse_address(address)
    deadline = time.monotonic() + timeout
    _probe(address, host, port, timeout)
    from distributed import Client

    def left() -> float:
        return max(deadline - time.monotonic(), 0.1)

    try:
        client = Client(address, timeout=left())
    except (OSError, TimeoutError) as exc:
        raise ValueError(f"scheduler {address}: no dask connection within {timeout:g} s ({exc})") from None
    try:
        client.wait_for_workers(1, timeout=left())
    except (TimeoutError, OSError):
        client.close()
        raise ValueError(
            f"scheduler {address} has no workers (none joined within {timeout:g} s, --connect-timeout); "
            f"start some with: dask worker {address}"
        ) from None
    except BaseException:
        client.close()
        raise
    return client


def check_scheduler(address, connect_timeout: float | None = None) -> None:
    """Check that ``address`` is a running dask scheduler with a worker, within ``connect_timeout`` s.

    ``ValueError`` naming the address: malformed, refused, silent or not a dask scheduler (no
    handshake within the timeout), no workers.  Default timeout :data:`CONNECT_SECONDS`.
    """
    timeout = check_timeout(connect_timeout)
    _client_for(address, timeout).close()


def check_timeout(connect_timeout) -> float:
    """``connect_timeout`` checked (s), :data:`CONNECT_SECONDS` for ``None``."""
    if connect_timeout is None:
        return float(CONNECT_SECONDS)
    return check_real("connect_timeout", connect_timeout, minimum=0.0, maximum=3600.0, min_inclusive=False)


@contextmanager
def _workers_ignore_ctrl_c():
    """SIGINT ignored while the embedded cluster spawns its worker processes, which inherit that.

    A terminal's Ctrl-C goes to the whole process group: without this each worker would print its
    own KeyboardInterrupt traceback.  The driver gets it, stops, and closes the cluster, which ends
    the workers.  Only from the main thread (where signal handlers live); the start takes seconds.
    """
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


@contextmanager
def connect(client, scheduler, workers, *, dashboard: bool = False, timeout: float | None = None):
    """The Client to run on: the given one, one to ``scheduler``/``$FPULIB_SCHEDULER``, or an embedded LocalCluster."""
    if client is not None:
        yield client
        return
    import logging

    import distributed

    address = scheduler or os.environ.get("FPULIB_SCHEDULER") or None
    if address:
        with _client_for(address, check_timeout(timeout)) as own:
            yield own
        return
    if getattr(sys.modules.get("__main__"), "__name__", None) == "__mp_main__":
        raise RuntimeError(_GUARD)  # a spawned worker importing the script again: fail instead of recursing
    n_workers = (os.cpu_count() or 1) if workers is None else workers
    try:
        with _workers_ignore_ctrl_c():
            cluster = distributed.LocalCluster(
                n_workers=n_workers,
                threads_per_worker=1,
                processes=True,
                # the scheduler always serves HTTP (health, metrics): on an ephemeral port, so that no
                # fixed port (8787) is taken or warned about; the dashboard's pages only when asked
                dashboard_address=":0",
                scheduler_kwargs={"dashboard": bool(dashboard)},
                silence_logs=logging.ERROR,
                timeout=CLUSTER_SECONDS,
            )
    except (KeyboardInterrupt, SystemExit):
        raise
    except Exception as exc:
        main = sys.modules.get("__main__")
        if "Nanny failed to start" in str(exc) or "bootstrapping phase" in str(exc):
            raise RuntimeError(f"{_GUARD} [{type(exc).__name__}: {exc}]") from None
        raise RuntimeError(
            f"the embedded LocalCluster did not start ({type(exc).__name__}: {exc}); if this runs from the "
            f'script {getattr(main, "__file__", "?")}, put the call under `if __name__ == "__main__":`'
        ) from exc
    with cluster, distributed.Client(cluster, timeout=CLUSTER_SECONDS) as own:
        if dashboard:
            print(f"dashboard: {own.dashboard_link}", file=sys.stderr, flush=True)
        yield own


def _worker_numerics() -> str:
    """The numerics fingerprint of the process it runs in, as the JSON a dataset records (run on each worker)."""
    return fingerprint().attrs()[NUMERICS_ATTR]


def workers_numerics(c) -> str:
    """The one numerics fingerprint of the cluster's workers (JSON); ``ValueError`` if they differ."""
    found = c.run(_worker_numerics)
    kinds = sorted(set(found.values()))
    if len(kinds) > 1:
        names = "; ".join(
            f"{Numerics.from_attrs({NUMERICS_ATTR: k})} ({sum(v == k for v in found.values())} workers)" for k in kinds
        )
        raise ValueError(
            f"the cluster's workers have {len(kinds)} different numerics fingerprints ({names}): a sweep's draws "
            "are bit for bit the same only on workers of one kind (fpulib.ensembles.numerics); use one kind of machine"
        )
    return kinds[0] if kinds else fingerprint().attrs()[NUMERICS_ATTR]
