"""The committed and exported netCDF datasets: written atomically, checked on the way in, with their provenance.

One place for what :mod:`fpulib.scale.sweep` (exports), :mod:`fpulib.studies.recovery` (chapter 10's datasets) and
:mod:`fpulib.studies.design` (chapter 09's committed sweeps) share:

* :func:`check_output` — an output path checked before any work: its suffix, that it is not a
  folder, that its folder exists, is a folder and can be written;
* :func:`write_netcdf` — netCDF 3 (xarray's ``scipy`` engine) written to a temporary name and
  renamed, so a kill or a full disk never leaves half a file under the real name;
* :func:`open_netcdf` — a file read only if it is one: a netCDF 3 file (by its first bytes) that
  xarray reads in full, loaded into memory;
* :func:`check_dataset` — the variables and attributes a kind of dataset needs, and the value
  ranges known for them (R in [0, 1], class codes among the declared ones, flags 0 or 1);
* :func:`provenance` — the version and git hash recorded in every dataset;
* :func:`describe` — the CF attributes (``Conventions``, ``title``, ``source``, ``references``,
  ``license``; ``units`` and ``long_name`` of every variable from :data:`VARIABLES`;
  ``flag_values`` and ``flag_meanings`` of the class codes and the divergence flags), so that a file
  opened in plain xarray, without fpulib, says what each number is;
* :func:`class_labels` — the one label encoding: a class is stored as its code, the index in
  :data:`fpulib.ensembles.recurrence.CLASSES`, and :data:`NOT_COMPUTED` (-1) for a draw not computed;
* :class:`Comparison` — how a recheck compares a recomputed value with the stored one: bit for bit
  where the file was made with this process's numerics fingerprint
  (:mod:`fpulib.ensembles.numerics`), within the stated rounding bound where it was not;
* :class:`RecheckError` — a recomputed value that differs from the stored one (by a bit, or beyond
  the bound).

Every error names the path and says what to do.
"""

from __future__ import annotations

import os
import subprocess
import uuid
from contextlib import contextmanager, suppress
from glob import escape as glob_escape
from pathlib import Path

import numpy as np

from .._validate import MAX_SEED  # the one seed range of every entry point (fpulib._validate.check_seed)
from ..ensembles import numerics
from ..ensembles.recurrence import CLASSES

__all__ = [
    "CONVENTIONS",
    "DATA_DIR",
    "LICENSE",
    "MAX_SEED",
    "NOT_COMPUTED",
    "REFERENCES",
    "REPOSITORY",
    "VARIABLES",
    "Comparison",
    "DatasetError",
    "RecheckError",
    "check_bits",
    "check_dataset",
    "check_output",
    "class_labels",
    "committed_comparisons",
    "describe",
    "git_hash",
    "open_netcdf",
    "process_alive",
    "provenance",
    "write_netcdf",
    "written_beside",
]

#: The checkout that holds this fpulib (``fpulib/scale/datasets.py``): its ``data/`` and ``benchmarks/`` folders.
REPOSITORY = Path(__file__).resolve().parents[2]
#: The committed datasets.
DATA_DIR = REPOSITORY / "data"

#: The metadata conventions every dataset follows, CF 1.8 (cfconventions.org).
CONVENTIONS = "CF-1.8"
#: The work every dataset reproduces or extends (CF ``references``).
REFERENCES = (
    "H. Nelson, M. A. Porter and B. Choubey, Variability in Fermi-Pasta-Ulam-Tsingou arrays prevents "
    "recurrences, Phys. Rev. E 98, 062210 (2018), doi:10.1103/PhysRevE.98.062210, arXiv:1804.06523"
)
#: The licence of the datasets, which is the repository's (CF ``license``).
LICENSE = "MIT License (the LICENSE file of the fpulib repository)"
#: The code of a draw that was not computed; a class's code is its index in ``CLASSES``.
NOT_COMPUTED = -1

_TIME = "in units of sqrt(m/k) of one oscillator (T_1 = 2 pi / omega_1)"
_SHARE = "share f = E_k / sum_j E_j of the initially excited mode k"

#: ``(units, long_name)`` of every variable and coordinate a dataset of fpulib may hold.  Times are in
#: the chain's own unit sqrt(m/k) (m = k = 1); shares, counts and indices are dimensionless (``"1"``);
#: labels (strings) have a long_name and no units.
VARIABLES = {
    "R": ("1", f"recurrence quality R: the peak {_SHARE} in the window [(1 - w) T_R, (1 + w) T_R]"),
    "t_peak": ("1", f"time of the peak that gives R, {_TIME}"),
    "depth": ("1", f"depth: the minimum {_SHARE} before T_R"),
    "t_stop": ("1", f"time the run stopped (its end, or where it diverged), {_TIME}"),
    "diverged": ("1", "whether the run diverged (left the potential well or overflowed)"),
    "class_code": ("1", "class of the draw (its R, depth and divergence)"),
    "t_recurrence": ("1", f"recurrence time T_R of the ideal homogeneous chain (Eq. 1), {_TIME}"),
    "ideal_return": ("1", f"the {_SHARE} of the ideal chain at its own T_R"),
    "leak": ("1", "proxy: share of the sine-mode-1 state outside the array's own mode 1"),
    "own_R": ("1", f"R measured with the start and the measure of coordinates start, measure ({_SHARE})"),
    "own_depth": ("1", "depth measured with the start and the measure of coordinates start, measure"),
    "own_class_code": ("1", "class of the draw with the start and the measure of coordinates start, measure"),
    "own_diverged": ("1", "whether the run with the start and the measure of coordinates start, measure diverged"),
    "draw": ("1", "draw index d of the ensemble (setting, draws, master seed)"),
    "bag": ("1", "bag of parts: draw index d of the ensemble (setting, bags, seed)"),
    "percent": ("percent", "tolerance tau: parameters drawn from N(1, tau/300) clipped to [1 - tau/100, 1 + tau/100]"),
    "n": ("1", "number of moving oscillators N (fixed ends)"),
    "alpha": ("1", "nonlinearity alpha of the FPUT-alpha chain"),
    "amplitude": ("1", "amplitude A of the initially excited mode"),
    "mode": ("1", "initially excited mode k"),
    "terms": (None, "terms the tolerance enters: both, linear or nonlinear"),
    "coupling": (None, "coupling: symmetric (Eq. 2) or asymmetric (Eq. 5)"),
    "variant": (None, "model variant: equation and the terms the tolerance enters"),
    "placement": (None, "how the measured parts are placed along the chain"),
    "start": (None, "initial state: the sine mode 1 or the array's own mode 1"),
    "measure": (None, "mode energies measured in the sine modes or in the array's own modes"),
    "run": (None, "one run of a solver: the method and its step or tolerances"),
    "method": (None, "integrator: a splitting scheme of fpulib or a method of SciPy's solve_ivp"),
    "t": ("1", f"sample time, {_TIME}"),
    "k": ("1", "mode number k of the mode energy E_k"),
    "energies": ("1", "mode energies E_k = (dQ_k/dt^2 + omega_k^2 Q_k^2) / 2 of the lowest modes"),
    "total": ("1", "harmonic energy sum_k E_k over all N modes"),
    "h_error": ("1", "relative energy error |H(t) - H(0)| / H(0) of the chain's Hamiltonian"),
    "dt": ("1", f"nominal step of a splitting scheme, {_TIME} (NaN for a SciPy method)"),
    "rtol": ("1", "relative tolerance of a SciPy method (NaN for a splitting scheme)"),
    "atol": ("1", "absolute tolerance of a SciPy method (NaN for a splitting scheme)"),
    "used_dt": ("1", f"step a splitting scheme used (the nominal one fitted to the samples), {_TIME}"),
    "seconds": ("s", "wall time of the run (best of 3 for runs under 2 s)"),
    "load": ("1", "1-minute load average of the machine at the end of the run"),
    "nfev": ("1", "force evaluations of the run"),
    "status": ("1", "how the run ended: 0 reached its end (fpulib.engine.status.Status)"),
    "n_valid": ("1", "samples of the run (the rest is NaN)"),
}
#: Variables that hold class codes, and variables that hold 0/1 divergence flags.
CLASS_CODE_VARS = ("class_code", "own_class_code")
DIVERGED_VARS = ("diverged", "own_diverged")


def _flag_word(label: str) -> str:
    return label.replace(" ", "_")


def class_labels(codes) -> np.ndarray:
    """The class labels of an array of class codes (``""`` for :data:`NOT_COMPUTED`), as a string array."""
    codes = np.asarray(codes)
    labels = np.array([*CLASSES, ""], dtype=object)
    return labels[np.where(codes < 0, len(CLASSES), codes)].astype(str)


def describe(ds, *, title: str, source: str):
    """Give ``ds`` (in place, and return it) the CF attributes of a dataset of fpulib.

    Global: ``Conventions`` (:data:`CONVENTIONS`), ``title``, ``source`` (fpulib's version and
    ``source``, the command that makes the file), ``references`` (:data:`REFERENCES`: the paper's DOI
    and arXiv id) and ``license`` (:data:`LICENSE`).  Every variable and coordinate gets its
    ``units`` (numbers only) and ``long_name`` from :data:`VARIABLES`; a variable not in it is a
    ``ValueError`` (so nothing is written undescribed).  Class codes get ``flag_values`` (-1 and
    the codes of :data:`fpulib.ensembles.recurrence.CLASSES`) and ``flag_meanings``
    (``not_computed recurrence weak broken no_exchange diverged``); divergence flags get 0/1 and
    ``finite diverged``.  The global attribute ``classes`` is the JSON list of the class labels.
    """
    import json

    from .. import __version__

    unknown = [name for name in ds.variables if name not in VARIABLES]
    if unknown:
        raise ValueError(f"describe: variable(s) {unknown} have no units and long_name in VARIABLES")
    ds.attrs.update(
        {
            "Conventions": CONVENTIONS,
            "title": title,
            "source": f"fpulib {__version__}: {source}",
            "references": REFERENCES,
            "license": LICENSE,
            "classes": json.dumps(list(CLASSES)),
        }
    )
    for name, var in ds.variables.items():
        units, long_name = VARIABLES[name]
        var.attrs["long_name"] = long_name
        if units is not None and var.dtype.kind in "biuf":
            var.attrs["units"] = units
        if name in CLASS_CODE_VARS:
            var.attrs["flag_values"] = np.arange(NOT_COMPUTED, len(CLASSES), dtype=np.int8)
            var.attrs["flag_meanings"] = " ".join(["not_computed", *map(_flag_word, CLASSES)])
        elif name in DIVERGED_VARS:
            var.attrs["flag_values"] = np.array([0, 1], dtype=np.int8)
            var.attrs["flag_meanings"] = "finite diverged"
    return ds


#: The first bytes of a netCDF 3 file (classic, 64-bit offsets, CDF-5).
NETCDF3_MAGIC = (b"CDF\x01", b"CDF\x02", b"CDF\x05")


class DatasetError(ValueError):
    """A file that is not the dataset it should be; the message names the path and what to do."""


class DatasetMissingError(FileNotFoundError, ValueError):
    """A dataset file that does not exist (both a ``FileNotFoundError`` and a ``ValueError``)."""


class RecheckError(AssertionError):
    """A recomputed draw or bag differs from the stored one (the message names the cell, the draw and the value)."""


def check_bits(where: str, name: str, stored, recomputed) -> None:
    """Raise :class:`RecheckError` naming ``where`` and ``name`` unless ``recomputed`` equals ``stored`` bit for bit.

    Floats are compared as the bytes of their float64 (so ``0.0`` and ``-0.0`` differ, and two NaNs are
    equal: a draw that diverged stores NaN); integers, booleans and strings with ``==``.  The comparison
    of :class:`Comparison` where a file was made with this process's numerics fingerprint, and of its
    discrete values everywhere.
    """
    if isinstance(stored, float | np.floating) or isinstance(recomputed, float | np.floating):
        a, b = np.float64(stored), np.float64(recomputed)
        same = a.tobytes() == b.tobytes() or (np.isnan(a) and np.isnan(b))
    else:
        same = stored == recomputed
    if not same:
        raise RecheckError(f"{where}: {name} recomputed {recomputed!r} != committed {stored!r} (not bit for bit)")


class Comparison:
    """How a recheck compares recomputed values with a committed file's, and what it found.

    ``made`` is the :class:`~fpulib.ensembles.numerics.Numerics` the file records (``None``: it records
    none, being older than the fingerprint); ``here`` this process's (default
    :func:`~fpulib.ensembles.numerics.fingerprint`).  Where the two are equal the comparison is
    ``exact``: every value must be equal bit for bit (:func:`check_bits`).  Otherwise a float that
    depends on ``n`` sites may differ by :func:`~fpulib.ensembles.numerics.rounding_bound` ``(n, scale)``
    and no more; discrete values (classes, codes, counts, sample times: ``n=None``) must still be equal.
    :attr:`kind` names the comparison for the page ("equal bit for bit" or "equal within ...").
    """

    def __init__(self, made: numerics.Numerics | None, here: numerics.Numerics | None = None):
        self.made = made
        self.here = numerics.fingerprint() if here is None else here
        self.exact = made is not None and made == self.here
        self.compared = 0  # float values compared
        self.differing = 0  # of which not bit for bit (within the bound)
        self.worst = 0.0  # the largest |difference| / bound among them

    @classmethod
    def of(cls, attrs) -> Comparison:
        """The comparison for a dataset with attributes ``attrs`` (a dict or an xarray ``attrs``)."""
        return cls(numerics.Numerics.from_attrs(attrs))

    def part(self) -> Comparison:
        """A new comparison of the same two fingerprints, for one part of a recheck (:meth:`add` it back)."""
        return Comparison(self.made, self.here)

    def add(self, part: Comparison) -> None:
        """Count what the comparison ``part`` (of :meth:`part`) found as found by this one."""
        self.compared += part.compared
        self.differing += part.differing
        self.worst = max(self.worst, part.worst)

    @property
    def why(self) -> str:
        """The fields of the two fingerprints that differ, or that the file records none; empty where exact."""
        if self.exact:
            return ""
        if self.made is None:
            return "the file records no numerics fingerprint"
        return "made with other numerics: " + ", ".join(
            f"{k} {a!r} there, {b!r} here" for k, (a, b) in self.made.differences(self.here).items()
        )

    @property
    def kind(self) -> str:
        """``"equal bit for bit"``, or ``"equal within 8·N·ε of their scale (<why>)"`` (what was checked)."""
        if self.exact:
            return "equal bit for bit"
        bits = f"; {self.compared - self.differing} of {self.compared} values bit for bit" if self.compared else ""
        return f"equal within {numerics.ULPS_PER_SITE}·N·ε of their scale ({self.why}{bits})"

    def value(self, where: str, name: str, stored, recomputed, *, n: int | None = None, scale: float = 1.0) -> None:
        """Compare one value; :class:`RecheckError` naming ``where`` and ``name`` if it differs too much.

        ``n`` (the sites the value depends on) and ``scale`` (its magnitude: 1 for a share or a relative
        error, ``Σ E_k(0)`` for a mode energy, T_R for a time) set the bound where the comparison is not
        exact; ``n=None`` asks for equality in every case.
        """
        if self.exact or n is None or not isinstance(stored, float | np.floating):
            check_bits(where, name, stored, recomputed)
            return
        a, b = float(stored), float(recomputed)
        self.compared += 1
        if np.float64(a).tobytes() == np.float64(b).tobytes() or (np.isnan(a) and np.isnan(b)):
            return
        bound = numerics.rounding_bound(n, scale)
        diff = abs(a - b)
        if not diff <= bound:  # NaN against a number fails here too
            raise RecheckError(
                f"{where}: {name} recomputed {b!r} != committed {a!r}: they differ by {diff:.3g}, more than the "
                f"rounding bound {bound:.3g} ({numerics.ULPS_PER_SITE}·{n}·ε·{abs(scale):.3g}) allowed where "
                f"{self.why}"
            )
        self.differing += 1
        self.worst = max(self.worst, diff / bound if bound else 0.0)

    def array(self, where: str, name: str, stored, recomputed, *, n: int | None = None, scale: float = 1.0) -> None:
        """:meth:`value` for every item of two float arrays of one shape (the first failure is named by its index)."""
        stored, recomputed = np.asarray(stored, dtype=np.float64), np.asarray(recomputed, dtype=np.float64)
        if stored.shape != recomputed.shape:
            raise RecheckError(f"{where}: {name} recomputed with shape {recomputed.shape} != committed {stored.shape}")
        same = stored.reshape(-1).view(np.uint64) == recomputed.reshape(-1).view(np.uint64)
        same |= np.isnan(stored.reshape(-1)) & np.isnan(recomputed.reshape(-1))
        if not self.exact and n is not None:
            self.compared += int(same.sum())  # the rest are counted by value()
        for i in np.flatnonzero(~same):
            at = tuple(int(j) for j in np.unravel_index(i, stored.shape))
            count = f" ({int((~same).sum())} values differ)" if self.exact or n is None else ""
            self.value(f"{where} at index {at}{count}", name, stored[at], recomputed[at], n=n, scale=scale)


def committed_comparisons(data_dir=None) -> dict[str, Comparison]:
    """``{file name: Comparison}`` of every committed dataset (``data/*.nc`` unless ``data_dir``), read from its attributes.

    What each file's recheck compares on this machine, before anything is recomputed: bit for bit, or
    within the rounding bound and why (``python -m fpulib numerics`` prints it).
    """
    import xarray as xr

    folder = DATA_DIR if data_dir is None else Path(data_dir)
    out = {}
    for path in sorted(folder.glob("*.nc")):
        with xr.open_dataset(path, engine="scipy") as ds:
            out[path.name] = Comparison.of(dict(ds.attrs))
    return out


def git_hash() -> str | None:
    """The checkout's ``git rev-parse HEAD``, or ``None`` outside a git checkout (bounded: 5 s)."""
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            cwd=Path(__file__).resolve().parent,
            capture_output=True,
            text=True,
            timeout=5,
            check=False,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None if out.returncode == 0 else None


def provenance() -> dict:
    """``{"fpulib_version", "git_hash"}`` of the engine writing a dataset (``"unknown"`` outside git)."""
    from .. import __version__

    return {"fpulib_version": __version__, "git_hash": git_hash() or "unknown"}


def writable_folder(folder: Path, what: str) -> None:
    """Raise :class:`DatasetError` unless ``folder`` exists, is a folder and a file can be made in it."""
    if not folder.exists():
        raise DatasetError(f"{what}: folder {folder} does not exist; create it or give another path")
    if not folder.is_dir():
        raise DatasetError(f"{what}: {folder} is not a folder (it is a file); give another path")
    probe = folder / f".fpulib-probe-{os.getpid()}-{uuid.uuid4().hex[:8]}"
    try:
        fd = os.open(probe, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    except OSError as exc:
        raise DatasetError(
            f"{what}: folder {folder} is not writable ({exc.strerror}); give a path in a folder you can write"
        ) from None
    os.close(fd)
    os.unlink(probe)


def check_output(path, *, suffix: str | None = ".nc", name: str = "out") -> Path:
    """``path`` as a :class:`~pathlib.Path`, checked as an output file before any work (module docstring)."""
    if not isinstance(path, str | os.PathLike):
        from .._validate import ParameterTypeError

        raise ParameterTypeError(f"{name} must be a path (str or PathLike), got {path!r}")
    path = Path(path)
    if suffix is not None and path.suffix != suffix:
        raise DatasetError(f"{name} {path}: must be a netCDF file name ending in {suffix}; rename it")
    if path.is_dir():
        raise DatasetError(f"{name} {path} is a folder; give a file name (ending in {suffix or 'a suffix'})")
    writable_folder(path.parent, f"{name} {path}")
    return path


def write_netcdf(ds, path, *, name: str = "out", check=None) -> Path:
    """Write ``ds`` to ``path`` as netCDF 3 (``scipy`` engine) through a temporary file renamed at the end.

    ``check`` (a function of a path, e.g. the kind's loader) reads the temporary file *before* the
    rename: if it raises, the temporary file is removed, the file at ``path`` is left as it was, and
    the error is raised again naming ``path`` and saying that nothing was written.  A failure (a full
    disk: ``OSError``) likewise removes the temporary file and raises ``OSError`` naming ``path``.
    Temporary files that a killed writer of ``path`` left (its process is gone) are removed first.
    """
    path = check_output(path, suffix=None, name=name)
    with written_beside(path, "tmp", Path.unlink, f"cannot write {path}", "give another path") as tmp:
        ds.to_netcdf(tmp, engine="scipy", format="NETCDF3_64BIT")
        if check is not None:
            try:
                check(tmp)
            except (ValueError, TypeError) as exc:  # DatasetError is a ValueError
                text = str(exc).replace(str(tmp), str(path))
                raise type(exc)(f"{text} (nothing was written: {path} is as it was)") from None
        os.replace(tmp, path)
    return path


@contextmanager
def written_beside(path: Path, tag: str, remove, failure: str, advice: str):
    """A temporary name beside ``path`` (``.{name}.{tag}-{pid}-{random}``) to write into and then rename onto it.

    First the temporaries of ``path`` and ``tag`` that a killed writer left (its process is gone) are removed
    with ``remove``; at the end the temporary is removed if it is still there (the rename did not happen).
    An ``OSError`` on the way is one ``OSError`` "``failure``: why; free space there or ``advice``".
    """
    for stale in path.parent.glob(f".{glob_escape(path.name)}.{tag}-*"):
        pid = stale.name.rsplit(f".{tag}-", 1)[-1].split("-", 1)[0]
        if pid.isdigit() and int(pid) != os.getpid() and not process_alive(int(pid)):
            with suppress(OSError):  # the writer is gone: its half-written file is nobody's
                remove(stale)
    tmp = path.with_name(f".{path.name}.{tag}-{os.getpid()}-{uuid.uuid4().hex[:8]}")
    try:
        yield tmp
    except OSError as exc:
        raise OSError(exc.errno, f"{failure}: {exc.strerror}; free space there or {advice}") from None
    finally:
        if tmp.exists():
            with suppress(OSError):
                remove(tmp)


def process_alive(pid: int) -> bool:
    """Whether process ``pid`` runs (another user's process counts as running)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:
        return True
    return True


def open_netcdf(path, *, what: str, regenerate: str | None = None):
    """The netCDF 3 file ``path``, loaded into memory; :class:`DatasetError` if it is not one.

    ``what`` names the kind of dataset in the messages; ``regenerate``, when given, the command
    that makes the file again (a missing file raises :class:`!DatasetMissingError` naming it).
    """
    import xarray as xr

    path = Path(path)
    redo = f"regenerate it with: {regenerate}" if regenerate else "restore it (git checkout) or make it again"
    if not path.exists():
        raise DatasetMissingError(f"the {what} {path} does not exist; {redo}")
    if not path.is_file():
        raise DatasetError(f"the {what} {path} is not a file (a folder?); give the .nc file")
    try:
        with open(path, "rb") as f:
            head = f.read(4)
    except OSError as exc:
        raise DatasetError(f"cannot read the {what} {path}: {exc.strerror}") from None
    if head not in NETCDF3_MAGIC:
        raise DatasetError(f"the {what} {path} is not a netCDF 3 file (it starts with {head!r}); {redo}")
    try:
        with xr.open_dataset(path, engine="scipy") as ds:
            return ds.load()
    except Exception as exc:  # scipy's reader: ValueError, TypeError, IndexError, OSError on a damaged file
        raise DatasetError(
            f"the {what} {path} is not a netCDF file that can be read in full (truncated or damaged: "
            f"{type(exc).__name__}: {exc}); {redo}"
        ) from None


def check_dataset(
    ds,
    path,
    *,
    what: str,
    variables=(),
    attributes=(),
    unit_interval=(),
    codes: dict | None = None,
    labels: dict | None = None,
    flags=(),
    layout: dict | None = None,
    sizes: dict | None = None,
    floats=(),
):
    """Raise :class:`DatasetError` naming ``path`` unless ``ds`` is the kind of dataset ``what`` says.

    ``variables`` and ``attributes`` must be present; ``layout`` maps a variable to the dimensions it
    must have, in order, and ``sizes`` a dimension to its length (as the file's own attributes give
    it: its draws, its bags); the variables of ``floats`` must be floating point; the variables of
    ``unit_interval`` must lie in [0, 1] (NaN allowed: not computed); ``codes`` maps an integer
    variable to its allowed codes, ``labels`` a string variable to its allowed labels; ``flags`` must
    be 0/1 or booleans.  Returns ``ds``; the error names the first mismatch.
    """
    redo = "restore it (git checkout) or make it again"
    missing = [v for v in variables if v not in ds.variables]
    if missing:
        raise DatasetError(
            f"the {what} {path} lacks the variable(s) {', '.join(map(repr, missing))}: it is not one, or "
            f"it is damaged; {redo}"
        )
    absent = [a for a in attributes if a not in ds.attrs]
    if absent:
        raise DatasetError(
            f"the {what} {path} lacks the attribute(s) {', '.join(map(repr, absent))}: it is not one, or "
            f"it is damaged; {redo}"
        )
    for v, dims in (layout or {}).items():
        if tuple(ds[v].dims) != tuple(dims):
            raise DatasetError(
                f"the {what} {path}: {v} has the dimensions {tuple(ds[v].dims)}, not {tuple(dims)}: the file is "
                f"damaged (renamed or reordered dimensions); {redo}"
            )
    for dim, size in (sizes or {}).items():
        if ds.sizes.get(dim) != size:
            raise DatasetError(
                f"the {what} {path} holds {ds.sizes.get(dim, 0)} along {dim!r} where its attributes say {size}: "
                f"the file is damaged or cut short; {redo}"
            )
    for v in floats:
        if ds[v].dtype.kind != "f":
            raise DatasetError(
                f"the {what} {path}: {v} is stored as {ds[v].dtype}, not as floating point: the file is damaged; {redo}"
            )
    for v in unit_interval:
        x = np.asarray(ds[v].values, dtype=float)
        bad = np.flatnonzero(~(np.isnan(x) | ((x >= 0) & (x <= 1))))
        if bad.size:
            at = np.unravel_index(bad[0], x.shape)
            raise DatasetError(
                f"the {what} {path}: {v} must lie in [0, 1] (or be NaN), got {x[at]!r} at {tuple(map(int, at))} "
                f"({bad.size} value(s) out of range): the file is damaged; {redo}"
            )
    for v, allowed in (codes or {}).items():
        x = np.asarray(ds[v].values)
        bad = np.flatnonzero(~np.isin(x, list(allowed)))
        if bad.size:
            raise DatasetError(
                f"the {what} {path}: {v} holds code {x.ravel()[bad[0]]!r}, not one of the declared class codes "
                f"{sorted(allowed)} ({bad.size} value(s)): the file is damaged; {redo}"
            )
    for v, allowed in (labels or {}).items():
        x = np.asarray(ds[v].values).astype(str)
        bad = np.flatnonzero(~np.isin(x, list(allowed)))
        if bad.size:
            raise DatasetError(
                f"the {what} {path}: {v} holds the class {x.ravel()[bad[0]]!r}, not one of {sorted(allowed)} "
                f"({bad.size} value(s)): the file is damaged; {redo}"
            )
    for v in flags:
        x = np.asarray(ds[v].values)
        if x.dtype != bool and not np.isin(x, (0, 1)).all():
            raise DatasetError(f"the {what} {path}: {v} must be 0 or 1: the file is damaged; {redo}")
    return ds
