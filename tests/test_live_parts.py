"""The page's parts reader (kernel/web/fpulive_parts.js) reads what fpulib's reads, and refuses what it refuses.

One table of files, good and bad (the cases of tests/test_parts.py and tests/test_surfaces.py among them), is
read by :func:`fpulib.studies.parts.read_parts` and by the JavaScript reader in Node (``tests/live_parts.mjs``):
the values equal bit for bit, or the error messages equal character for character.  A second table runs
:func:`fpulib.studies.parts.plan_parts` up to its first simulation (the count rules, the normalisation) and the
JavaScript's ``planInputs``: N, the relative values, the scales, the implied tolerance and the placements
"sorted" and "pairing" (ties and odd counts included) equal bit for bit, or the messages do.  Skipped without
node (failed under ``CI=true``).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from test_surfaces import PARTS_BAD, PARTS_GOOD

from fpulib.engine.tolerances import MAX_PERCENT
from fpulib.studies import parts
from fpulib.studies.parts import MAX_FILE_BYTES, MAX_PARTS, plan_parts, read_parts

ROOT = Path(__file__).resolve().parent.parent
DRIVER = Path(__file__).resolve().parent / "live_parts.mjs"
LIMITS = {"maxParts": MAX_PARTS, "maxFileBytes": MAX_FILE_BYTES, "maxPercent": MAX_PERCENT}


def _node() -> str:
    node = shutil.which("node")
    if node is None:
        if os.environ.get("CI"):
            pytest.fail("node not found (CI must have it: the live panels' tests run in Node)")
        pytest.skip("node not found")
    return node


def _rng_parts(m: int, seed: int, spread: float = 0.03, scale: float = 1.0) -> bytes:
    v = scale * (1 + spread * np.random.default_rng(seed).standard_normal(m))
    return "".join(f"{x!r}\n" for x in v.tolist()).encode()


#: (id, bytes): files read_parts reads or refuses, beyond tests/test_surfaces.py's
READ_CASES = [
    *[(f"surfaces-{i}", b) for i, b, _ in PARTS_GOOD],
    *[(f"surfaces-{i}", b) for i, b, _ in PARTS_BAD],
    # tests/test_parts.py
    ("parts-column", b"# capacitors, nF\nvalue\n1.01\n\n0.99  # a comment\n 1.0 \n"),
    ("parts-row-header", b"c1, c2, c3, c4\n100.5, 99.5, 101, 98,\n"),
    ("parts-comment-only", b"# only a comment\n\n"),
    ("parts-abc", b"1.0\n1.1\nabc\n"),
    ("parts-x-field", b"1.0, x, 2.0\n"),
    ("parts-wide-second", b"1.0\n2.0, 3.0\n"),
    ("parts-binary", b"\xff\xfe\x00\x01"),
    ("parts-decimal-comma-third", b"1.0\n1.01\n1,02\n"),
    ("dotless-i-inf", "1.0\nınf\n1.01\n".encode()),  # not a number in either reader (re.ASCII; JS's /i)
    # separators, quotes, comments
    ("sep-declared", b"sep=;\n1,01;0,99\n"),
    ("sep-declared-comma-row", b"sep=,\n1,01\n"),
    ("sep-declared-tab", b"sep=\\t\n1,5\t0,5\n"),
    ("mixed-semicolon-tab", b"1.0;2.0\n3.0\t4.0\n"),
    ("mixed-one-line", b"1.0;2.0\t3.0\n"),
    ("quoted-decimal-commas", b'"1,01","0,99"\n'),
    ("quoted-thousands", b'"1,020.5","998.5"\n'),
    ("quoted-ambiguous", b'"1,020"\n'),
    ("quoted-escape", b'"1.0""x"\n'),
    ("quote-unclosed", b'1.0\n"0.99\n'),
    ("text-after-quote", b'"1.0" x, 2.0\n'),
    ("hash-in-quotes", b'"#1",1.0\n2.0,3.0\n'),
    ("slash-comment", b"1.01 // C1\n0.99 // C2\n"),
    ("ambiguous-one-comma", b"1,01\n"),
    ("ambiguous-two-ints", b"1,5\n"),
    ("ambiguous-superscript", "1,\u00b2\n".encode()),
    ("unambiguous-row", b"1,2,3\n"),
    ("decimal-comma-exponent", b"1,5e-3;2,0E+1\n"),
    ("comma-mixes-semicolon", b"1,0.5;2\n"),
    ("empty-field-comma", b"1.0,,2.0\n"),
    ("numbers-forms", b"1.\n.5\n+1.0\n-.5e1\n1e+05\n"),
    ("infinity-word", b"1.0\nInfinity\n"),
    ("nan-row", b"1.0;NaN\n"),
    ("apostrophe-field", b"1.0\nit's\n"),
    ("both-quotes-field", b'1.0\nit\'s "x"\n'),
    ("nbsp-inside", "1.0\n1\u00a02\n".encode()),
    ("nbsp-around", "\u00a01.0\u00a0\n2.0\n".encode()),
    ("bom-inside", "1.0\n\ufeff2.0\n".encode()),
    ("two-boms", "\ufeff\ufeff1.0\n".encode()),
    ("astral", "1.0\n\U0001d7d9\n".encode()),
    ("unicode-lines", "1.0\u20282.0\x0c3.0\x1c4.0\n".encode()),
    ("cr-only", b"1.0\r2.0\r3.0\r"),
    ("control-char", b"1.0\n2\x07\n"),
    ("many-values-row", b";".join(f"{1 + i / 1000!r}".encode() for i in range(300)) + b"\n"),
    # encodings
    ("utf16-be", "1.0\n".encode("utf-16-be").join([b"\xfe\xff", b""])),
    ("bom-then-bad", b"\xef\xbb\xbf1.0\n\xff\n"),
    ("truncated-end", b"1.0\n\xe2\x82"),
    ("truncated-4", b"1.0\n\xf0\x9f\x98"),
    ("overlong-e0", b"1.0\n\xe0\x80\x80\n"),
    ("surrogate-ed", b"1.0\n\xed\xa0\x80\n"),
    ("above-f4", b"1.0\n\xf4\x90\x80\x80\n"),
    ("start-c0", b"\xc0\xaf\n"),
    ("bad-continuation", b"1.0\n\xc3\x28\n"),
    ("latin1-mid", b"1.0\n2.0 \xb5F\n"),
    ("utf8-micro-header", "\u00b5F\n1.0\n2.0\n".encode()),
    # the size limit
    ("over-max-bytes", None),
]


def _write(tmp: Path, key: str, raw: bytes | None) -> Path:
    p = tmp / f"{key}.csv"
    if raw is None:  # MAX_FILE_BYTES + 1 bytes: a column of values
        line = b"1.000000\n"
        p.write_bytes(line * (MAX_FILE_BYTES // len(line) + 1))
        assert p.stat().st_size > MAX_FILE_BYTES
    else:
        p.write_bytes(raw)
    return p


def _run(cases: list[dict], tmp: Path) -> list[dict]:
    path = tmp / "cases.json"
    path.write_text(json.dumps({"limits": LIMITS, "cases": cases}))
    out = subprocess.run([_node(), str(DRIVER), str(path)], capture_output=True, text=True, timeout=300, check=False)
    assert out.returncode == 0, out.stderr[-3000:]
    return json.loads(out.stdout)


def _bits(a) -> bytes:
    return np.asarray(a, dtype=float).tobytes()


def test_the_reader_table_in_node_equals_read_parts(tmp_path):
    files = {key: _write(tmp_path, key, raw) for key, raw in READ_CASES}
    names = {key: ("bonds" if i % 5 == 4 else "values") for i, (key, _) in enumerate(READ_CASES)}
    got = _run([{"kind": "read", "file": str(p), "name": names[k], "path": str(p)} for k, p in files.items()], tmp_path)
    bad, kinds = [], {"good": 0, "bad": 0}
    for (key, p), g in zip(files.items(), got, strict=True):
        try:
            want = read_parts(p, name=names[key])
        except (ValueError, TypeError) as exc:
            kinds["bad"] += 1
            if g.get("error") != str(exc) or (g.get("type") == "TypeError") != isinstance(exc, TypeError):
                bad.append(f"{key}: fpulib {type(exc).__name__}: {exc}\n{'':{len(key)}}  page {g}")
            continue
        kinds["good"] += 1
        if "values" not in g or _bits(g["values"]) != want.tobytes():
            bad.append(f"{key}: fpulib {want.tolist()}, page {g}")
    assert not bad, "\n".join(bad)
    assert len(READ_CASES) >= 40 and kinds["good"] >= 15 and kinds["bad"] >= 30, kinds


def test_the_byte_of_a_bad_file_after_a_bom_is_counted_from_the_files_start(tmp_path):
    """utf-8-sig counts its error offset after the BOM; the message names the file's own byte (and the page's too)."""
    p = _write(tmp_path, "bom", b"\xef\xbb\xbf1.0\n\xff\n")
    with pytest.raises(ValueError, match=r"invalid start byte at byte 7, line 2: 0xff"):
        read_parts(p)


def test_a_changed_message_is_seen(tmp_path):
    """The comparison can fail: the page's message for another file name differs."""
    p = _write(tmp_path, "abc", b"1.0\nabc\n")
    (g,) = _run([{"kind": "read", "file": str(p), "name": "values", "path": "other.csv"}], tmp_path)
    with pytest.raises(ValueError) as info:
        read_parts(p)
    assert g["error"] != str(info.value) and g["error"] == str(info.value).replace(str(p), "other.csv")


class _Measured:
    """What evaluate_placement returns, without a run: plan_parts' inputs are what the table compares."""

    def __init__(self):
        self.metrics = {"sine": [type("M", (), {"R": 0.5, "depth": 0.1, "diverged": False, "label": "weak"})()]}

    def R(self, measure="sine", span=1):
        return 0.5


#: (id, values bytes or None, bonds bytes or None, coupling, terms, n, normalize)
PLAN_CASES = [
    ("eq2-8", _rng_parts(8, 1), None, "symmetric", "both", None, True),
    ("eq2-16-units", _rng_parts(16, 2, scale=4.7e-9), None, "symmetric", "both", None, True),
    ("eq2-32", _rng_parts(32, 3, 0.05), None, "symmetric", "linear", None, True),
    ("eq2-9-odd", _rng_parts(9, 4), None, "symmetric", "nonlinear", None, True),
    ("eq2-ties", b"1.0\n1.02\n0.98\n1.0\n1.02\n0.98\n1.0\n", None, "symmetric", "both", None, True),
    ("eq2-all-equal", b"5\n5\n5\n5\n5\n", None, "symmetric", "both", None, True),
    ("eq2-300", _rng_parts(300, 5), None, "symmetric", "both", None, True),
    ("eq2-512", _rng_parts(512, 6, 0.1), None, "symmetric", "both", 512, True),
    ("eq2-huge-values", b"1e308\n1.7e308\n1.5e308\n", None, "symmetric", "both", None, True),
    ("eq2-not-normalized", b"1.01\n0.99\n1.0\n", None, "symmetric", "both", None, False),
    ("eq5-both-16", _rng_parts(16, 7), _rng_parts(17, 8), "asymmetric", "both", 16, True),
    ("eq5-both-11", _rng_parts(11, 9), _rng_parts(12, 10), "asymmetric", "both", None, True),
    ("eq5-linear", _rng_parts(12, 11), None, "asymmetric", "linear", None, True),
    ("eq5-nonlinear", None, _rng_parts(33, 12), "asymmetric", "nonlinear", None, True),
    # refused
    ("none-given", None, None, "symmetric", "both", None, True),
    ("bonds-for-eq2", _rng_parts(8, 1), _rng_parts(9, 1), "symmetric", "both", None, True),
    ("values-for-eq5-nonlinear", _rng_parts(8, 1), _rng_parts(9, 1), "asymmetric", "nonlinear", None, True),
    ("bonds-missing", _rng_parts(8, 1), None, "asymmetric", "both", None, True),
    ("values-missing", None, _rng_parts(9, 1), "asymmetric", "both", None, True),
    ("bonds-count", _rng_parts(8, 1), _rng_parts(8, 1), "asymmetric", "both", None, True),
    ("one-value", b"1.0\n", None, "symmetric", "both", None, True),
    ("too-many", _rng_parts(MAX_PARTS + 1, 1), None, "symmetric", "both", None, True),
    ("one-bond", None, b"1.0\n", "asymmetric", "nonlinear", None, True),
    ("wrong-n", _rng_parts(9, 1), None, "symmetric", "both", 8, True),
    ("wrong-n-eq5", _rng_parts(9, 1), _rng_parts(10, 1), "asymmetric", "both", 8, True),
    ("n-too-small", _rng_parts(9, 1), None, "symmetric", "both", 1, True),
    ("zero-value", b"1.0\n0\n1.0\n", None, "symmetric", "both", None, True),
    ("negative-value", b"1.0\n1.1\n-0.5\n", None, "symmetric", "both", None, True),
    ("subnormal", b"1e-310\n2e-310\n", None, "symmetric", "both", None, True),
    ("tolerance-100", b"1\n1\n1000\n", None, "symmetric", "both", None, True),
    ("tolerance-nominal", b"1.0\n2.5\n", None, "symmetric", "both", None, False),
    ("bad-bonds-file", _rng_parts(8, 1), b"1.0\nx\n", "asymmetric", "both", None, True),
]


def _plan(case, files):
    key, _v, _b, coupling, terms, n, normalize = case
    seen = []

    def fake(setting, si, bo, **kw):
        seen.append(setting)
        return _Measured()

    mp = pytest.MonkeyPatch()
    mp.setattr(parts, "evaluate_placement", fake)
    try:
        return plan_parts(
            files[key][0], bonds=files[key][1], n=n, coupling=coupling, terms=terms, normalize=normalize,
            draws=0, search_steps=0,
        )  # fmt: skip
    finally:
        mp.undo()


def test_the_plan_table_in_node_equals_plan_parts_inputs(tmp_path):
    files = {}
    for key, v, b, *_ in PLAN_CASES:
        files[key] = tuple(
            None if raw is None else _write(tmp_path, f"{key}-{w}", raw) for w, raw in (("v", v), ("b", b))
        )
    cases = [
        {"kind": "plan", "values": None if files[k][0] is None else str(files[k][0]),
         "bonds": None if files[k][1] is None else str(files[k][1]),
         "valuesPath": None if files[k][0] is None else str(files[k][0]),
         "bondsPath": None if files[k][1] is None else str(files[k][1]),
         "coupling": c, "terms": t, "n": n, "normalize": z}
        for k, _v, _b, c, t, n, z in PLAN_CASES
    ]  # fmt: skip
    got = _run(cases, tmp_path)
    bad, kinds = [], {"good": 0, "bad": 0}
    for case, g in zip(PLAN_CASES, got, strict=True):
        key = case[0]
        try:
            plan = _plan(case, files)
        except (ValueError, TypeError) as exc:
            kinds["bad"] += 1
            if g.get("error") != str(exc):
                bad.append(f"{key}: fpulib {type(exc).__name__}: {exc}\n{'':{len(key)}}  page {g}")
            continue
        kinds["good"] += 1
        if "error" in g:
            bad.append(f"{key}: the page refused it: {g['error']}")
            continue
        if g["n"] != plan.setting.n or g["percent"] != plan.percent:
            bad.append(f"{key}: N/percent {g['n']}/{g['percent']!r} != {plan.setting.n}/{plan.percent!r}")
        for bag, want in (("sites", plan.sites), ("bonds", plan.bonds)):
            if (want is None) != (g[bag] is None) or (want is not None and _bits(g[bag]) != want.tobytes()):
                bad.append(f"{key}: relative {bag} differ")
            if want is not None and g["scale"][bag] != plan.scale[bag]:
                bad.append(f"{key}: scale of {bag} {g['scale'][bag]!r} != {plan.scale[bag]!r}")
        for name in ("sorted", "pairing"):
            for bag, want in zip(("sites", "bonds"), plan.placements[name], strict=True):
                have = g["placements"][name][bag]
                if (want is None) != (have is None) or (want is not None and _bits(have) != want.tobytes()):
                    bad.append(f"{key}: placement {name!r} of {bag} differs")
    assert not bad, "\n".join(bad)
    assert kinds["good"] >= 14 and kinds["bad"] >= 15, kinds


# ----------------------------------------------------------------------------- the tool end to end (wasm kernel)
#: (id, values bytes or None, bonds bytes or None, coupling, terms, alpha): what the page plans
RUN_CASES = [
    ("eq2-8", _rng_parts(8, 21), None, "symmetric", "both", 0.25),
    ("eq2-16", _rng_parts(16, 22, 0.05), None, "symmetric", "both", 0.25),
    ("eq2-32", _rng_parts(32, 23), None, "symmetric", "both", 0.25),
    ("eq2-12-linear", _rng_parts(12, 24, 0.1), None, "symmetric", "linear", -0.3),
    ("eq2-9-nonlinear", _rng_parts(9, 25, 0.1), None, "symmetric", "nonlinear", 0.25),
    ("eq5-both-16", _rng_parts(16, 26), _rng_parts(17, 27), "asymmetric", "both", 0.25),
    ("eq5-nonlinear-10", None, _rng_parts(11, 28, 0.05), "asymmetric", "nonlinear", 0.25),
    ("eq5-linear-24-wide", _rng_parts(24, 29, 0.15), None, "asymmetric", "linear", 0.5),
]


@pytest.fixture(scope="module")
def assets(tmp_path_factory):
    import sys

    from test_wasm_kernel import _need_tools, build_wasm

    sys.path.insert(0, str(ROOT / "tools"))
    import live_assets

    _need_tools()
    out = live_assets.write(tmp_path_factory.mktemp("fpulive"))
    build_wasm(out)
    return out


@pytest.mark.slow
def test_the_tools_R_of_each_placement_equals_plan_parts(assets, tmp_path):
    """What the page computes (reader, placements, worker, wasm kernel) against plan_parts(draws=0, search_steps=0)."""
    from test_live_core import SMOOTHING_BOUND

    from fpulib.ensembles.recurrence import EXCHANGE_THRESHOLD
    from fpulib.studies.own_modes import SPAN_MARGIN
    from fpulib.viz.live_parts import PARTS_SPANS

    files = {}
    for key, v, b, *_ in RUN_CASES:
        files[key] = tuple(
            None if raw is None else _write(tmp_path, f"{key}-{w}", raw) for w, raw in (("v", v), ("b", b))
        )
    cfg = {
        "assets": str(assets), "limits": LIMITS, "spanMargin": SPAN_MARGIN, "spans": list(PARTS_SPANS),
        "exchange": EXCHANGE_THRESHOLD,
        "cases": [
            {"values": None if files[k][0] is None else str(files[k][0]),
             "bonds": None if files[k][1] is None else str(files[k][1]), "coupling": c, "terms": t, "alpha": a}
            for k, _v, _b, c, t, a in RUN_CASES
        ],
    }  # fmt: skip
    path = tmp_path / "run.json"
    path.write_text(json.dumps(cfg))
    out = subprocess.run(
        [_node(), str(DRIVER.with_name("live_parts_run.mjs")), str(path)],
        capture_output=True, text=True, timeout=900, check=False,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr[-3000:]
    got = json.loads(out.stdout)
    bad, exact, labels = [], 0, set()
    for (key, *_rest, coupling, terms, alpha), g in zip(RUN_CASES, got, strict=True):
        plan = plan_parts(
            files[key][0], bonds=files[key][1], coupling=coupling, terms=terms, alpha=alpha, draws=0, search_steps=0
        )
        assert plan.spans == PARTS_SPANS
        if "error" in g or g["n"] != plan.setting.n or g["best"] != plan.best:
            bad.append(f"{key}: page {g.get('error') or (g['n'], g['best'])} != {plan.setting.n}, {plan.best}")
            continue
        for p in g["placements"]:
            for k, r in enumerate(p["R"]):
                r, w = np.nan if r is None else r, plan.R[p["name"]][k]
                if np.isnan(r) != np.isnan(w) or (not np.isnan(w) and abs(r - w) > SMOOTHING_BOUND):
                    bad.append(f"{key} {p['name']} span {plan.spans[k]}: R {r!r} != {w!r}")
                exact += r == w or (np.isnan(r) and np.isnan(w))
            labels.add(p["labels"][0])
    assert not bad, "\n".join(bad)
    assert len(labels) >= 2, labels  # the table sees more than one class
    print(f"{exact} of {2 * 3 * len(RUN_CASES)} R values bit for bit; classes {sorted(labels)}")


def test_the_tools_div_carries_fpulibs_limits_and_the_example():
    import html

    from fpulib.ensembles.recurrence import EXCHANGE_THRESHOLD
    from fpulib.studies.own_modes import SPAN_MARGIN
    from fpulib.viz.live_parts import PARTS_PLACEMENTS, PARTS_SPANS, live_parts

    out = live_parts('value\n1.01\n0.99 # it\'s "C2"\n')
    for attr, value in (
        ("max-parts", MAX_PARTS),
        ("max-file-bytes", MAX_FILE_BYTES),
        ("max-percent", repr(MAX_PERCENT)),
        ("span-margin", repr(SPAN_MARGIN)),
        ("exchange", repr(EXCHANGE_THRESHOLD)),
        ("spans", json.dumps(list(PARTS_SPANS))),
        ("placements", json.dumps(list(PARTS_PLACEMENTS))),
        ("example", 'value\n1.01\n0.99 # it\'s "C2"\n'),
    ):
        assert f'data-{attr}="{html.escape(str(value))}"' in out, attr
    import inspect

    from fpulib.viz.live_parts import PARTS_ALPHA

    defaults = inspect.signature(plan_parts).parameters
    assert PARTS_PLACEMENTS == parts.CANDIDATES[:3]
    assert PARTS_SPANS == defaults["spans"].default and PARTS_ALPHA == defaults["alpha"].default
    assert f'data-alpha="{PARTS_ALPHA!r}"' in out
    assert 'class="fpu-parts-print"' in out and "HTML version of this page has the parts tool" in out


@pytest.mark.parametrize(
    ("example", "error", "match"),
    [
        (b"1.0\n", TypeError, "example must be a str"),
        ("1.0\n" * (MAX_FILE_BYTES // 4 + 1), ValueError, "at most MAX_FILE_BYTES"),
    ],
)
def test_the_tool_refuses_an_example_the_page_could_not_read(example, error, match):
    from fpulib.viz.live_parts import live_parts

    with pytest.raises(error, match=match):
        live_parts(example)
