r"""A tool for measured parts: where to put them, how well the array will recur, and the odds of a random build.

>>> plan = plan_parts("capacitors.csv", draws=20, seed=0)   # doctest: +SKIP
>>> plan.best, plan.R[plan.best], plan.p_recurrence           # doctest: +SKIP

:func:`plan_parts` takes the measured values of the parts of one array (a sequence, an array or a
file, :func:`read_parts`), places them in several ways (:mod:`fpulib.studies.placement`), simulates each
placement over a few recurrences, and estimates P(recurrence) for a random placement of the same
parts with a Clopper–Pearson interval (:func:`fpulib.ensembles.stats.binomial_interval`).

.. rubric:: Modelling choices

Relative values
    Measured values (ohms, farads, N/m: any unit) are divided by their mean, so ``t_i`` has mean
    exactly 1 (``normalize=True``, the default).  The model's ``t_i`` are relative to a nominal 1;
    for measured parts the nominal that matters is what the batch actually is, and a common offset
    of the whole batch (every part 2 % high) only retunes the design (it rescales the linear
    frequencies and the effective α together, by the same factor for every part); it is not a
    tolerance.  Each bag is normalised by its own mean (sites and bonds are different parts).
    ``normalize=False`` takes the values as already relative to nominal 1.
Supported range
    The implied tolerance ``τ = 100 · max_i |t_i − 1|`` % must satisfy ``0 <= τ < 100``
    (:data:`fpulib.engine.tolerances.MAX_PERCENT`, the range every setting accepts: at 100 % a part could
    be 0).  The paper studies τ ≤ 10 %; larger values are accepted and simulated as they are.
Counts
    Eq. 2 (``coupling="symmetric"``): N site values.  Eq. 5 (``"asymmetric"``): ``terms="both"``
    needs N site values and N+1 bond values (``bonds=``, the wall bonds included), ``"linear"``
    N site values, ``"nonlinear"`` N+1 bond values only (pass them as ``bonds``).  ``n``, when
    given, must match; otherwise N follows from the counts.  2 ≤ N ≤ :data:`MAX_PARTS`.
Candidates and "best"
    ``"as given"`` (the order of the input), ``"sorted"``, ``"pairing"`` (centrosymmetric pairing,
    ascending), ``"matched"`` is *not* a candidate (it changes the values), and ``"search"``: a
    hill climb on the simulated R (``search_steps`` steps) from the better of "sorted" and
    "pairing".  Each candidate is simulated once, to ``(max(spans) + 0.3) T_R``; ``best`` is the
    candidate with the largest :func:`fpulib.studies.placement.placement_score` at the first span: R, but
    a placement whose mode never exchanged energy ("no exchange": R is high because nothing
    happened) ranks below every one that did, and a diverged one last (ties: earlier in that list).
Recurrences
    ``R[k]`` is the peak share of the excited mode around ``k · T_R``, ``k`` in ``spans``
    (:func:`fpulib.studies.own_modes.measure_spans`); ``k = 1`` is the paper's R.  ``measure="sine"`` (the
    paper's measurement) or ``"own"`` (the array's own modes, with ``start="own"`` to excite them).
P(recurrence) of a random build
    ``draws`` random placements (:func:`fpulib.studies.placement.random_placement`, generator
    ``default_rng(draw_seed(seed, draws, d))``), each simulated to ``1.3 T_R``; a draw counts if its
    class is "recurrence" (:func:`fpulib.ensembles.recurrence.classify`: R ≥ 0.8 and the energy left the mode).
"""

from __future__ import annotations

import codecs
import math
import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._validate import (
    ParameterTypeError,
    check_bool,
    check_choice,
    check_int,
    check_real,
    check_real_array,
    check_seed,
)
from ..engine.models import COUPLINGS, TERMS
from ..engine.tolerances import MAX_PERCENT
from ..ensembles.ensemble import MAX_DRAWS, Setting, draw_seed
from ..ensembles.stats import binomial_interval
from .own_modes import MEASURES, STARTS, measure_chain, measure_chains, recurrence_spans
from .placement import (
    bag_sizes,
    centrosymmetric_pairing,
    chain_from_parts,
    evaluate_placement,
    placement_score,
    random_placement,
    search_placement,
    sorted_placement,
)

__all__ = ["CANDIDATES", "MAX_PARTS", "PartsPlan", "plan_parts", "read_parts"]

#: The placements :func:`plan_parts` compares, in order.
CANDIDATES = ("as given", "sorted", "pairing", "search")
#: Largest chain the tool accepts (the cost of one run grows like N^3.5 — ~1 s at N = 128).
MAX_PARTS = 512
#: Largest file :func:`read_parts` reads.
MAX_FILE_BYTES = 10 * 1024**2


def read_parts(source, *, name: str = "values") -> np.ndarray:
    """Measured values from a sequence/array, or from a text (CSV) file given as a path.

    File format: what a spreadsheet writes as CSV or text.

    * UTF-8, with or without a byte-order mark (Excel's "CSV UTF-8"); LF or CRLF line ends;
    * one value per line (a column), **or** all values on one line (a row);
    * fields separated by commas, semicolons or tabs (one kind per file, or the one a first line
      ``sep=;`` declares, as Excel writes it); with semicolons or tabs a comma inside a number is a
      decimal comma (``1,02;0,98``); fields may be in double quotes (RFC 4180: a quoted field may
      hold the separator, ``""`` is a quote), so ``"1,01","0,99"`` is two values with decimal
      commas and ``"1,020.5"`` one value with a thousands separator; spaces around fields are
      ignored; a trailing separator is allowed;
    * a ``#`` or ``//`` outside quotes starts a comment, to the end of the line (``1.01 // C1`` is a
      value); blank lines are skipped;
    * the first non-blank line may be a header: it is skipped if *none* of its fields is a number.

    Nothing is dropped: whatever cannot be read is refused (``ValueError`` naming the file, the line
    and the reason): an empty file, a field that is not a finite number (``nan``, ``inf``,
    ``1e309``), an empty field, a table with several rows *and* several columns, a comma-separated
    line that looks like decimal commas (a single ``1,01`` line is ambiguous: quote it, use ``;``
    or declare ``sep=``), a quoted ``"1,020"`` (a decimal comma or thousands?), an unclosed quote,
    mixed separators, NUL bytes, text that is not UTF-8
    (UTF-16, Latin-1), a file over :data:`!MAX_FILE_BYTES`.  Values themselves (positive, normal
    floating-point numbers) are checked by :func:`plan_parts`.
    """
    if isinstance(source, (str, os.PathLike)):
        return _read_file(Path(source), name)
    if isinstance(source, (bytes, bytearray)):
        raise ParameterTypeError(f"{name} must be a path (str or PathLike) or a sequence of numbers, got bytes")
    return check_real_array(name, source, ndim=1)


_DECIMAL_COMMA = re.compile(r"^[-+]?[0-9]*,[0-9]+(?:[eE][-+]?[0-9]+)?$|^[-+]?[0-9]+,(?:[eE][-+]?[0-9]+)?$")
# ASCII only: under re.I alone the dotless ı matches i ("ınf"), which float() then refuses without the line
_NUMBER = re.compile(
    r"^[-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?$|^[-+]?(?:inf|infinity|nan)$", re.I | re.ASCII
)


def _number(field: str) -> float | None:
    """The field as a float (``nan``/``inf`` included), or ``None`` if it is not a number."""
    return float(field) if _NUMBER.match(field) else None


def _decode(path: Path, raw: bytes, name: str) -> str:
    where = f"{name}: file {str(path)!r}"
    if raw.startswith((b"\xff\xfe", b"\xfe\xff")):
        raise ValueError(f"{where} is not UTF-8 text but UTF-16 (Excel's 'Unicode text'); save it as 'CSV UTF-8'")
    bom = len(codecs.BOM_UTF8) if raw.startswith(codecs.BOM_UTF8) else 0  # utf-8-sig counts bytes after it
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        at = bom + exc.start
        line = raw[:at].count(b"\n") + 1
        raise ValueError(
            f"{where} is not UTF-8 text ({exc.reason} at byte {at}, line {line}: 0x{raw[at]:02x}); "
            "save it as UTF-8 ('CSV UTF-8')"
        ) from exc


_SEP_LINE = re.compile(r"^sep=(?:[,;]|\t|\\t)$")
_THOUSANDS = re.compile(r"^[-+]?[0-9]{1,3}(?:,[0-9]{3})+(?:\.[0-9]*)?(?:[eE][-+]?[0-9]+)?$")


def _uncommented(line: str, where: str, lineno: int) -> str:
    """``line`` up to a comment (``#`` or ``//`` outside double quotes)."""
    quoted = False
    for i, c in enumerate(line):
        if c == '"':
            quoted = not quoted
        elif not quoted and (c == "#" or line.startswith("//", i)):
            return line[:i]
    return line


def _unquoted(body: str) -> str:
    """``body`` without its double-quoted parts (where a separator is not one)."""
    return re.sub(r'"(?:[^"]|"")*"', "", body)


def _split(body: str, sep: str, where: str, ln: int) -> list[tuple[str, bool]]:
    """RFC 4180 fields of one line: ``(text, quoted)``; a quoted field may hold the separator, ``""`` is a quote."""
    out, i, n = [], 0, len(body)
    while True:
        while i < n and body[i] in " \t" and body[i] != sep:
            i += 1
        if i < n and body[i] == '"':
            j, text = i + 1, []
            while True:
                if j >= n:
                    raise ValueError(f"{where} line {ln}: a double quote is not closed; close it or remove it")
                if body[j] == '"':
                    if j + 1 < n and body[j + 1] == '"':
                        text.append('"')
                        j += 2
                        continue
                    break
                text.append(body[j])
                j += 1
            i = j + 1
            while i < n and body[i] in " \t" and body[i] != sep:
                i += 1
            if i < n and body[i] != sep:
                raise ValueError(
                    f"{where} line {ln}: text after a closing double quote ({body[i:].strip()!r}); "
                    f"separate the fields with {sep!r}"
                )
            out.append(("".join(text).strip(), True))
        else:
            j = body.find(sep, i)
            j = n if j < 0 else j
            out.append((body[i:j].strip(), False))
            i = j
        if i >= n:
            return out
        i += 1  # the separator
        if i >= n:
            out.append(("", False))
            return out


def _comma_number(f: str, quoted: bool, sep: str, at: str) -> str:
    """A field holding a comma where the comma separates no fields: a decimal comma or thousands separators."""
    thousands = quoted and bool(_THOUSANDS.match(f))
    decimal = bool(_DECIMAL_COMMA.match(f))
    if thousands and decimal:
        raise ValueError(
            f"{at}: {f!r} is ambiguous (a decimal comma, or a thousands separator?); write it with a '.' "
            "(1.020 or 1020)"
        )
    if thousands:
        return f.replace(",", "")
    if decimal:
        return f.replace(",", ".")
    if _number(f.replace(",", "")) is not None or "." in f:
        raise ValueError(
            f"{at}: {f!r} mixes separators (the file separates fields with {sep!r}; a ',' may only be a "
            "decimal comma" + (", or thousands separators in a quoted field" if quoted else "") + ")"
        )
    return f


def _ambiguous(tokens) -> bool:
    """An unquoted comma row that may be one number with a decimal comma or thousands separators: two
    digit-only fields (``1,5``), or a field after the first with a leading zero (``1,01``, ``1,020.5``)."""
    if any(quoted for _, quoted in tokens):
        return False
    bare = [f for f, _ in tokens]
    if any(re.match(r"^0[0-9]", f) for f in bare[1:]):
        return True
    return len(bare) == 2 and all(f.isdigit() for f in bare)


def _read_file(path: Path, name: str) -> np.ndarray:
    if not path.exists():
        raise ValueError(f"{name}: no such file {str(path)!r}")
    if not path.is_file():  # a folder, a FIFO or a device (which would block or never end)
        raise ValueError(f"{name}: {str(path)!r} is not a regular file (a folder, pipe or device?); give the CSV file")
    size = path.stat().st_size
    if size > MAX_FILE_BYTES:
        raise ValueError(f"{name}: file {str(path)!r} has {size} bytes, more than MAX_FILE_BYTES = {MAX_FILE_BYTES}")
    with open(path, "rb") as f:
        raw = f.read(MAX_FILE_BYTES + 1)
    if len(raw) > MAX_FILE_BYTES:  # grew since stat: bounded as read
        raise ValueError(f"{name}: file {str(path)!r} has more than MAX_FILE_BYTES = {MAX_FILE_BYTES} bytes")
    text = _decode(path, raw, name)
    where = f"{name}: file {str(path)!r}"
    lines = []  # (line number, [(field, quoted)]) before the split: the line's tokens
    declared = None
    for lineno, line in enumerate(text.splitlines(), start=1):
        if "\x00" in line:
            raise ValueError(f"{where} line {lineno} holds a NUL byte: not a text file; save it as 'CSV UTF-8'")
        if not lines and declared is None and _SEP_LINE.match(line.strip()):
            declared = line.strip()[4:].replace("\\t", "\t")  # Excel's "sep=;" first line declares the separator
            continue
        body = _uncommented(line, where, lineno)
        if body.strip():
            lines.append((lineno, body))
    if declared is not None:
        seps = [declared]
    else:
        seps = [c for c in (";", "\t") if any(c in _unquoted(b) for _, b in lines)]
    if len(seps) > 1:
        both = [ln for ln, b in lines if ";" in _unquoted(b) and "\t" in _unquoted(b)]
        ln = both[0] if both else 0
        raise ValueError(f"{where}{f' line {ln}' if ln else ''} mixes ';' and tab separators; use one kind")
    sep = seps[0] if seps else ","
    rows = []  # (line number, fields)
    ambiguous = []  # (line number, text, fields): an unquoted comma row that may be one decimal-comma number
    for ln, body in lines:
        tokens = _split(body, sep, where, ln)
        if len(tokens) > 1 and tokens[-1] == ("", False):
            tokens = tokens[:-1]
        fields = []
        for col, (f, quoted) in enumerate(tokens, start=1):
            if f == "" and len(tokens) > 1:
                raise ValueError(f"{where} line {ln}: empty field {col} (two separators in a row); remove it")
            if "," in f and (quoted or sep != ","):
                f = _comma_number(f, quoted, sep, f"{where} line {ln}, field {col}")
            fields.append(f)
        if sep == "," and declared is None and len(tokens) > 1 and _ambiguous(tokens):
            ambiguous.append((ln, body.strip(), len(tokens)))
        rows.append((ln, fields))
    if rows and all(_number(f) is None for f in rows[0][1]):
        rows = rows[1:]  # header
    if not rows:
        raise ValueError(f"{where} holds no values (empty, or only comments and a header)")
    if len(rows) == 1 and ambiguous and ambiguous[0][0] == rows[0][0]:  # a row (a column says so below)
        ln, text, count = ambiguous[0]
        raise ValueError(
            f"{where} line {ln}: {text!r} is ambiguous: a decimal comma or {count} values? Quote decimal-comma "
            "values (\"1,01\"), separate fields with ';', or declare the separator with a first line sep=, or sep=;"
        )
    if len(rows) > 1:
        wide = [(ln, f) for ln, f in rows if len(f) != 1]
        if wide:
            ln, f = wide[0]
            hint = ""
            if sep == "," and len(f) == 2 and all(x.isdigit() for x in f):
                hint = (
                    f": {','.join(f)!r} looks like a decimal comma; save the file with ';' separators "
                    "(or '.' as the decimal mark)"
                )
            raise ValueError(
                f"{where} line {ln} has {len(f)} fields: a file must be one value per line "
                f"(a column) or all values on one line (a row){hint}"
            )
    values = []
    for ln, fields in rows:
        for col, field in enumerate(fields, start=1):
            at = f"line {ln}" + (f", field {col}" if len(fields) > 1 else "")
            x = _number(field)
            if x is None:
                raise ValueError(f"{where} {at}: {field!r} is not a number")
            if not math.isfinite(x):
                raise ValueError(f"{where} {at}: {field!r} is not a finite number; give the measured value")
            values.append(x)
    return np.array(values, dtype=float)


def _relative(name: str, raw: np.ndarray, normalize: bool) -> tuple[np.ndarray, float]:
    """``raw`` checked (positive, finite) and divided by its mean (or not)."""
    if raw.size == 0:
        raise ValueError(f"{name} must hold at least 2 values, got none")
    bad = np.flatnonzero(~np.isfinite(raw))
    if bad.size:
        raise ValueError(f"{name} must be finite: value {bad[0]} (0-based) is {raw[bad[0]]}")
    bad = np.flatnonzero(raw <= 0)
    if bad.size:
        raise ValueError(f"{name} must be > 0 (component values): value {bad[0]} (0-based) is {raw[bad[0]]}")
    tiny = np.finfo(float).tiny
    bad = np.flatnonzero(raw < tiny)
    if bad.size:
        raise ValueError(
            f"{name} must be normal floating-point numbers (>= {tiny:.3g}); value {bad[0]} (0-based) is "
            f"{raw[bad[0]]:.3g}, too small to divide exactly: give the values in a smaller unit"
        )
    top = float(raw.max())
    scale = top * float(np.mean(raw / top)) if normalize else 1.0  # no overflow near the largest float
    t = raw / scale
    percent = 100.0 * float(np.max(np.abs(t - 1.0)))
    if percent >= MAX_PERCENT:
        i = int(np.argmax(np.abs(t - 1.0)))
        raise ValueError(
            f"{name} imply a tolerance of {percent:.4g} % (value {i} is {t[i]:.4g} times "
            f"{'the mean' if normalize else 'nominal'}): the supported range is 0 <= tolerance < {MAX_PERCENT:g} %"
        )
    return t, scale


def _counts(coupling, terms, n, sites, bonds) -> int:
    """N from the counts, checked against ``n`` and against each other."""
    need = {"sites": None, "bonds": None}
    if coupling == "symmetric" or terms in ("both", "linear"):
        need["sites"] = 0
    if coupling == "asymmetric" and terms in ("both", "nonlinear"):
        need["bonds"] = 1
    for key, value in (("sites", sites), ("bonds", bonds)):
        label = "values" if key == "sites" else "bonds"
        if need[key] is None and value is not None:
            hint = (
                " (Eq. 5 nonlinear terms only: pass the N+1 bond values as bonds=, values=None)"
                if key == "sites"
                else ""
            )
            raise ValueError(f"{label} must not be given for coupling={coupling!r}, terms={terms!r}{hint}")
        if need[key] is not None and value is None:
            raise ValueError(f"{label} must be given for coupling={coupling!r}, terms={terms!r}")
    sizes = {k: v.size - need[k] for k, v in (("sites", sites), ("bonds", bonds)) if v is not None}
    implied = sorted(set(sizes.values()))
    if len(implied) > 1:
        raise ValueError(
            f"bonds must have one value more than values (N+1 bonds for N sites, the wall bonds included): "
            f"got {sites.size} values and {bonds.size} bonds"
        )
    n_from = implied[0]
    if n is not None:
        n = check_int("n", n, minimum=2, maximum=MAX_PARTS)
        if n != n_from:
            want = " and ".join(
                f"{n + need[k]} {'values' if k == 'sites' else 'bonds'}"
                for k in ("sites", "bonds")
                if need[k] is not None
            )
            got = " and ".join(
                f"{v.size} {'values' if k == 'sites' else 'bonds'}"
                for k, v in (("sites", sites), ("bonds", bonds))
                if v is not None
            )
            raise ValueError(f"wrong count for N = {n}: coupling={coupling!r}, terms={terms!r} needs {want}, got {got}")
    if not 2 <= n_from <= MAX_PARTS:
        what = "values" if sites is not None else "bonds"
        count = (sites if sites is not None else bonds).size
        raise ValueError(
            f"{what}: {count} values give N = {n_from}; N must be 2..{MAX_PARTS} (fpulib.studies.parts.MAX_PARTS)"
        )
    return n_from


@dataclass(frozen=True, eq=False)
class PartsPlan:
    """What :func:`plan_parts` returns.

    ``placements[name] = (sites, bonds)`` (relative values, ``None`` for a bag the setting does
    not have) and ``R[name]`` its R at each of ``spans`` for every candidate in
    :data:`CANDIDATES`; ``best`` names the best.  ``random_R`` and ``random_labels`` are the
    random placements' R (span 1) and classes; ``p_recurrence = (fraction, low, high)`` with the
    Clopper–Pearson interval at ``confidence``.  ``scale`` holds the mean each bag was divided by.
    """

    setting: Setting
    spans: tuple[int, ...]
    start: str
    measure: str
    sites: np.ndarray | None
    bonds: np.ndarray | None
    scale: dict
    percent: float
    placements: dict
    R: dict
    best: str
    random_R: np.ndarray
    random_labels: np.ndarray
    p_recurrence: tuple[float, float, float]
    confidence: float
    seed: int

    @property
    def best_sites(self) -> np.ndarray | None:
        return self.placements[self.best][0]

    @property
    def best_bonds(self) -> np.ndarray | None:
        return self.placements[self.best][1]

    def best_order(self, bag: str = "sites") -> np.ndarray:
        """Where each input part goes: ``order[p]`` is the index (0-based, in the input) of the part at position ``p``."""
        bag = check_choice("bag", bag, ("sites", "bonds"))
        given = self.sites if bag == "sites" else self.bonds
        placed = self.best_sites if bag == "sites" else self.best_bonds
        if given is None:
            raise ValueError(f"this setting has no {bag}")
        free: dict[float, list[int]] = {}
        for i, value in enumerate(given.tolist()):
            free.setdefault(value, []).append(i)
        return np.array([free[value].pop(0) for value in placed.tolist()], dtype=np.int64)


def plan_parts(
    values=None,
    *,
    bonds=None,
    n: int | None = None,
    coupling: str = "symmetric",
    terms: str = "both",
    alpha: float = 0.25,
    spans=(1, 2),
    draws: int = 20,
    seed: int = 0,
    search_steps: int = 10,
    start: str = "sine",
    measure: str = "sine",
    normalize: bool = True,
    confidence: float = 0.95,
) -> PartsPlan:
    """Plan where to put measured parts (module docstring): best placement, its R, P(recurrence) if random.

    ``values``: the N site values (a sequence, an array or a file path, :func:`read_parts`);
    ``bonds``: the N+1 bond values of Eq. 5 (same forms).  ``draws`` random placements
    (0..:data:`fpulib.ensembles.ensemble.MAX_DRAWS`; 0 skips P(recurrence), which is then NaN) and
    ``search_steps`` steps of the R search (0 skips it) from the explicit ``seed``.  Every
    argument is checked before any simulation.
    """
    coupling = check_choice("coupling", coupling, COUPLINGS)
    terms = check_choice("terms", terms, TERMS)
    alpha = check_real("alpha", alpha)
    if alpha == 0.0:
        raise ValueError("alpha must be != 0: the linear chain has no recurrence time")
    spans = recurrence_spans(spans)
    draws = check_int("draws", draws, minimum=0, maximum=MAX_DRAWS)
    seed = check_seed(seed)
    search_steps = check_int("search_steps", search_steps, minimum=0, maximum=10_000)
    start = check_choice("start", start, STARTS)
    measure = check_choice("measure", measure, MEASURES)
    normalize = check_bool("normalize", normalize)
    confidence = check_real(
        "confidence", confidence, minimum=0.0, maximum=1.0, min_inclusive=False, max_inclusive=False
    )
    raw_sites = None if values is None else read_parts(values, name="values")
    raw_bonds = None if bonds is None else read_parts(bonds, name="bonds")
    if raw_sites is None and raw_bonds is None:
        raise ValueError("values must be given (the measured parts); for Eq. 5 nonlinear terms only, give bonds=")
    for label, raw in (("values", raw_sites), ("bonds", raw_bonds)):
        if raw is not None and raw.size == 0:
            raise ValueError(f"{label} must hold at least 2 values, got none")
    n = _counts(coupling, terms, n, raw_sites, raw_bonds)
    scale, rel = {}, {}
    percent = 0.0
    for key, label, raw in (("sites", "values", raw_sites), ("bonds", "bonds", raw_bonds)):
        if raw is not None:
            rel[key], scale[key] = _relative(label, raw, normalize)
            percent = max(percent, 100.0 * float(np.max(np.abs(rel[key] - 1.0))))
    setting = Setting(n=n, alpha=alpha, percent=percent, terms=terms, coupling=coupling)
    assert set(rel) == set(bag_sizes(setting))  # _counts guarantees it
    sites, bnds = rel.get("sites"), rel.get("bonds")

    def place(f):
        return (None if sites is None else f(sites), None if bnds is None else f(bnds))

    placements = {
        "as given": (sites, bnds),
        "sorted": place(sorted_placement),
        "pairing": place(centrosymmetric_pairing),
    }
    R = {}
    score = {}
    for name, (si, bo) in placements.items():
        m = evaluate_placement(setting, si, bo, start=start, spans=spans, measures=(measure,))
        R[name] = tuple(m.R(measure, k) for k in spans)
        score[name] = placement_score(m.metrics[measure][0])
    if search_steps:
        first = max(("sorted", "pairing"), key=lambda k: score[k])
        found = search_placement(
            setting,
            sites,
            bnds,
            objective="R",
            iterations=search_steps,
            seed=seed,
            start=start,
            measure=measure,
            initial=first,
        )
        placements["search"] = (found.sites, found.bonds)
        m = evaluate_placement(setting, found.sites, found.bonds, start=start, spans=spans, measures=(measure,))
        R["search"] = tuple(m.R(measure, k) for k in spans)
        score["search"] = placement_score(m.metrics[measure][0])
    best = max(R, key=lambda k: (score[k], -list(CANDIDATES).index(k)))
    shuffled = []
    for d in range(draws):
        rng = np.random.default_rng(draw_seed(seed, draws, d))
        si = None if sites is None else random_placement(sites, rng)
        bo = None if bnds is None else random_placement(bnds, rng)
        shuffled.append(chain_from_parts(setting, si, bo))
    if measure == "sine" and shuffled:  # the shuffles run together in the batch kernel (same bits)
        runs = measure_chains(setting, shuffled, start=start)
    else:
        runs = [measure_chain(setting, c, start=start, measures=(measure,)) for c in shuffled]
    random_R = np.array([r.metrics[measure][0].R for r in runs], dtype=float)
    labels = np.array([r.metrics[measure][0].label for r in runs], dtype=str)
    if draws:
        k = int(np.sum(labels == "recurrence"))
        p = (k / draws, *binomial_interval(k, draws, confidence))
    else:
        p = (math.nan, math.nan, math.nan)
    return PartsPlan(
        setting,
        spans,
        start,
        measure,
        sites,
        bnds,
        scale,
        percent,
        placements,
        R,
        best,
        random_R,
        labels,
        p,
        confidence,
        seed,
    )
