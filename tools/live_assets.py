"""Write the static files of the book's live panels into ``_build/live/fpulive/``.

The book serves them at ``fpulive/`` (``_config.yml``: ``html_extra_path``), beside ``_static/``, where the
page scripts ``_static/fpulive_panel.js`` and ``_static/fpulive_parts.js`` find them (through the loader they
share, ``_static/fpulive_common.js``).  Every number the
browser cannot compute with the engine's bits is taken from fpulib here, at build time:

* ``deviates/<d>.json`` — the standard-normal deviates of draw ``d`` (``LIVE_LIMITS["draw"]`` of
  :mod:`fpulib.viz.live_panel`, within the book's 0..``BOOK_DRAWS`` - 1) of the book's master seed:
  ``default_rng(draw_seed(BOOK_SEED, BOOK_DRAWS, d)).standard_normal(2 * N_max + 1)`` (N_max the panel's largest), the
  longest stream a setting reads (Eq. 5 with tolerance in both terms: N sites, then N + 1 bonds).  The
  browser turns them into tolerance values as :func:`fpulib.engine.tolerances.draw_tolerances` does
  (``1 + (τ/300) z`` clipped to ``1 ± τ/100``): ``+ * /`` and comparisons, the same bits.
* ``geometry/<N>.json`` — for every N of ``LIVE_LIMITS["n"]``: the initial state of mode 1
  (:func:`fpulib.engine.models.mode_initial_state`), the kernel's projection (``mode_matrix`` columns 1..4
  and ``ω_k²``) and ``T_1``: the values that need a ``sin``.
* ``scheme.json`` — the default splitting scheme's coefficients and step, the class thresholds and the
  window of :mod:`fpulib.ensembles.recurrence`, and the controls' ranges and the run's lengths the page reads
  (:func:`fpulib.viz.live_panel.live_numbers`): the page holds none of them itself.
* ``ensemble_deviates.f64`` — for chapter 09's live ensemble (N <= ``ENSEMBLE_LIMITS["n"][1]``): the first
  ``2 N_max + 1`` deviates of every draw 0..``ENSEMBLE_LIMITS["draws"][1]`` - 1, the same numbers as ``deviates/<d>.json``, as
  one little-endian float64 array (draw-major), fetched once instead of 100 files.
* the worker's JavaScript (``kernel/web/``); ``make live-assets`` adds the kernel's WebAssembly build.

JSON's numbers round-trip doubles exactly (Python writes the shortest repr, JavaScript parses it back).
"""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from fpulib.engine.integrators.splitting import DEFAULT_DT, DEFAULT_SCHEME, SCHEMES  # noqa: E402
from fpulib.engine.models import mode_initial_state  # noqa: E402
from fpulib.engine.modes import fundamental_period, mode_frequencies, mode_matrix  # noqa: E402
from fpulib.ensembles import recurrence  # noqa: E402
from fpulib.ensembles.ensemble import draw_seed  # noqa: E402
from fpulib.ensembles.paper import BOOK_DRAWS, BOOK_SEED  # noqa: E402
from fpulib.viz import live_panel  # noqa: E402

TARGET = ROOT / "_build" / "live" / "fpulive"
WEB = ROOT / "kernel" / "web"
MODES = 4  # E_1..E_4, as the ensembles keep


def live_sizes() -> range:
    """The chain sizes of the panel (``LIVE_LIMITS["n"]``), one ``geometry/<N>.json`` each."""
    lo, hi = live_panel.LIVE_LIMITS["n"]
    return range(lo, hi + 1)


def live_draws() -> range:
    """The draws of the panel (``LIVE_LIMITS["draw"]``), one ``deviates/<d>.json`` each."""
    lo, hi = live_panel.LIVE_LIMITS["draw"]
    if not 0 <= lo <= hi < BOOK_DRAWS:
        raise ValueError(f"LIVE_LIMITS['draw'] must lie in 0..{BOOK_DRAWS - 1} (the book's draws), got {lo}..{hi}")
    return range(lo, hi + 1)


def ensemble_deviates() -> int:
    """Deviates per draw in ``ensemble_deviates.f64``: the longest stream at ``ENSEMBLE_LIMITS["n"]``'s largest N."""
    return 2 * live_panel.ENSEMBLE_LIMITS["n"][1] + 1


def deviates(draw: int, count: int | None = None) -> np.ndarray:
    """The first ``count`` (default: the longest stream of the largest N) standard-normal deviates of draw
    ``draw`` of the book's ensembles."""
    count = 2 * live_sizes()[-1] + 1 if count is None else count
    return np.random.default_rng(draw_seed(BOOK_SEED, BOOK_DRAWS, draw)).standard_normal(count)


def geometry(n: int) -> dict:
    """The values of chain size ``n`` that need a ``sin``: x0 of mode 1 (A = 1), the projection, T_1."""
    proj = np.empty((n + 1, MODES))
    proj[:n] = mode_matrix(n)[:, :MODES]
    proj[n] = mode_frequencies(n)[:MODES] ** 2
    x0, _ = mode_initial_state(n, 1, 1.0)
    return {"n": n, "t1": fundamental_period(n), "x0": x0.tolist(), "proj": proj.ravel().tolist()}


def scheme() -> dict:
    s = SCHEMES[DEFAULT_SCHEME]
    return {
        "name": s.name,
        "drifts": list(s.drifts),
        "kicks": list(s.kicks),
        "dt": DEFAULT_DT,
        "modes": MODES,
        "seed": BOOK_SEED,
        "draws": BOOK_DRAWS,
        "min_n": live_sizes()[0],
        "max_n": live_sizes()[-1],
        "ensemble_deviates": ensemble_deviates(),
        **live_panel.live_numbers(),
        "recurrence": recurrence.RECURRENCE_THRESHOLD,
        "weak": recurrence.WEAK_THRESHOLD,
        "exchange": recurrence.EXCHANGE_THRESHOLD,
    }


def write(target: Path = TARGET) -> Path:
    """Write every file into ``target`` (replaced): its path."""
    for sub in ("deviates", "geometry"):
        shutil.rmtree(target / sub, ignore_errors=True)
        (target / sub).mkdir(parents=True)
    for d in live_draws():
        z = deviates(d)
        (target / "deviates" / f"{d}.json").write_text(json.dumps({"seed": BOOK_SEED, "draw": d, "z": z.tolist()}))
    table = np.stack([deviates(d)[: ensemble_deviates()] for d in range(live_panel.ENSEMBLE_LIMITS["draws"][1])])
    (target / "ensemble_deviates.f64").write_bytes(table.astype("<f8").tobytes())
    for n in live_sizes():
        (target / "geometry" / f"{n}.json").write_text(json.dumps(geometry(n)))
    (target / "scheme.json").write_text(json.dumps(scheme()))
    for src in sorted(WEB.glob("*.js")):
        shutil.copy2(src, target / src.name)
    return target


if __name__ == "__main__":
    out = write(Path(sys.argv[1]) if len(sys.argv) > 1 else TARGET)
    print(f"live panel assets written to {out}")
