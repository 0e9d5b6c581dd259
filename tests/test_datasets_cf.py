"""Every committed dataset describes itself: opened with plain xarray, without fpulib, each number says
what it is (the CF conventions, written by :func:`fpulib.scale.datasets.describe`).

The check runs in a fresh interpreter that cannot import fpulib at all, so it sees only what the files
hold.  It requires the global attributes ``Conventions``, ``title``, ``source``, ``references`` (with the
paper's DOI) and ``license``; a ``long_name`` on every variable and coordinate and ``units`` on every
numeric one; ``flag_values`` and ``flag_meanings`` of equal length on the class codes and the
divergence flags; and one label encoding across the files (integer codes, the same ``classes`` JSON
list and the same flag meanings).  A second test shows the check failing on a file that lacks them.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from fpulib.scale import datasets

ROOT = Path(__file__).resolve().parents[1]
FILES = sorted((ROOT / "data").glob("*.nc"))

CHECK = r"""
import importlib.abc, json, sys
class NoFpulib(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path, target=None):
        if name.split(".")[0] == "fpulib":
            raise ImportError("plain xarray only")
sys.meta_path.insert(0, NoFpulib())
import numpy as np, xarray as xr
problems, encodings = [], set()
for path in sys.argv[1:]:
    ds = xr.open_dataset(path)
    for key in ("Conventions", "title", "source", "references", "license", "classes"):
        if not str(ds.attrs.get(key, "")).strip():
            problems.append(f"{path}: no global attribute {key}")
    if not str(ds.attrs.get("Conventions", "")).startswith("CF-"):
        problems.append(f"{path}: Conventions is not CF")
    if "10.1103/PhysRevE.98.062210" not in str(ds.attrs.get("references", "")):
        problems.append(f"{path}: references lack the paper's DOI")
    for name, var in ds.variables.items():
        if not str(var.attrs.get("long_name", "")).strip():
            problems.append(f"{path}: {name} has no long_name")
        if var.dtype.kind in "biuf" and not str(var.attrs.get("units", "")).strip():
            problems.append(f"{path}: {name} has no units")
        if name.endswith("class_code") or name.endswith("diverged"):
            values = np.ravel(var.attrs.get("flag_values", []))
            meanings = str(var.attrs.get("flag_meanings", "")).split()
            if not len(values) or len(values) != len(meanings):
                problems.append(f"{path}: {name} lacks matching flag_values and flag_meanings")
            if not np.isin(np.unique(var.values), values).all():
                problems.append(f"{path}: {name} holds a value that is not among its flag_values")
            if name.endswith("class_code"):
                if var.dtype.kind not in "iu":
                    problems.append(f"{path}: {name} is not an integer code")
                encodings.add((tuple(int(v) for v in values), tuple(meanings), str(ds.attrs.get("classes"))))
        if var.dtype.kind in "OSU" and name not in ds.coords and not name.endswith(("terms", "coupling")):
            problems.append(f"{path}: {name} stores labels as strings; classes are stored as codes")
    try:
        if not isinstance(json.loads(ds.attrs.get("classes", "null")), list):
            raise ValueError
    except ValueError:
        problems.append(f"{path}: its classes attribute is not a JSON list")
if len(encodings) > 1:
    problems.append(f"the files encode class labels in {len(encodings)} different ways: {sorted(encodings)}")
print(json.dumps(problems))
"""


def plain_xarray_problems(paths) -> list[str]:
    out = subprocess.run(
        [sys.executable, "-c", CHECK, *map(str, paths)],
        cwd="/",
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert out.returncode == 0, out.stderr[-3000:]
    return json.loads(out.stdout)


def test_there_are_committed_datasets():
    assert {p.name for p in FILES} >= {"design_128.nc", "design_256.nc", "design_512.nc", "recovery.nc"}


@pytest.mark.slow
def test_every_committed_dataset_is_self_described_in_plain_xarray():
    assert plain_xarray_problems(FILES) == []


@pytest.mark.slow  # several seconds: make unit runs it, make unit-fast does not
def test_the_check_fails_on_a_dataset_that_does_not_describe_itself(tmp_path):
    import xarray as xr

    bare = xr.Dataset(
        {
            "R": (("draw",), np.array([0.9, 0.4])),
            "class_code": (("draw",), np.array([0, 2], dtype=np.int8)),
            "class": (("draw",), np.array(["recurrence", "broken"], dtype=object)),
        },
        coords={"draw": np.arange(2, dtype=np.int32)},
        attrs={"classes": "recurrence,weak,broken,no exchange,diverged"},
    )
    datasets.write_netcdf(bare, tmp_path / "bare.nc")
    problems = plain_xarray_problems([tmp_path / "bare.nc"])
    for expected in (
        "no global attribute Conventions",
        "references lack the paper's DOI",
        "R has no long_name",
        "R has no units",
        "class_code lacks matching flag_values and flag_meanings",
        "class stores labels as strings",
    ):
        assert any(expected in p for p in problems), (expected, problems)
    described = datasets.describe(bare.drop_vars("class"), title="t", source="s")
    datasets.write_netcdf(described, tmp_path / "described.nc")
    assert plain_xarray_problems([tmp_path / "described.nc"]) == []
    # two files with different label encodings are refused together
    other = described.copy()
    other.attrs["classes"] = "recurrence,weak,broken,no exchange,diverged"
    datasets.write_netcdf(other, tmp_path / "other.nc")
    assert any("different ways" in p for p in plain_xarray_problems([tmp_path / "described.nc", tmp_path / "other.nc"]))


def test_describe_refuses_a_variable_it_cannot_describe():
    import xarray as xr

    with pytest.raises(ValueError, match="'mystery'"):
        datasets.describe(xr.Dataset({"mystery": ("x", [1.0])}), title="t", source="s")


def test_class_labels_decode_the_codes():
    codes = np.array([[0, 1, -1], [4, 3, 2]], dtype=np.int8)
    assert datasets.class_labels(codes).tolist() == [
        ["recurrence", "weak", ""],
        ["diverged", "no exchange", "broken"],
    ]


def test_check_bits_is_bit_for_bit():
    datasets.check_bits("cell", "R", 0.5, np.float64(0.5))
    datasets.check_bits("cell", "R", float("nan"), np.nan)  # a diverged draw stores NaN
    datasets.check_bits("cell", "class_code", 2, 2)
    for stored, recomputed in ((0.5, np.nextafter(0.5, 1.0)), (0.0, -0.0), (0.5, np.nan), (2, 1)):
        with pytest.raises(datasets.RecheckError, match=r"cell: R recomputed .* != committed .* \(not bit for bit\)"):
            datasets.check_bits("cell", "R", stored, recomputed)


def test_written_beside_removes_a_dead_writers_temporary_even_in_a_bracketed_name_and_keeps_a_live_ones(tmp_path):
    from fpulib.scale.datasets import written_beside

    path = tmp_path / "run[1].nc"  # glob metacharacters in the name
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    child.wait()
    dead = tmp_path / f".run[1].nc.tmp-{child.pid}-deadbeef"
    live = tmp_path / f".run[1].nc.tmp-{os.getppid()}-cafecafe"
    dead.write_bytes(b"half")
    live.write_bytes(b"half")
    with written_beside(path, "tmp", Path.unlink, f"cannot write {path}", "give another path") as tmp:
        tmp.write_bytes(b"whole")
        os.replace(tmp, path)
    assert path.read_bytes() == b"whole" and not dead.exists() and live.exists()
    with pytest.raises(OSError, match=r"cannot write .*run\[1\]\.nc: .*; free space there or give another path"):
        with written_beside(path, "tmp", Path.unlink, f"cannot write {path}", "give another path") as tmp:
            tmp.write_bytes(b"part")
            raise OSError(28, "No space left on device")
    assert not tmp.exists() and path.read_bytes() == b"whole"  # the temporary is gone, the file as it was
