"""Chapter 10's dataset (fpulib.studies.recovery): it holds what compare_placements / compare_own_modes compute,
survives the netCDF round trip bit for bit, and the recheck catches a changed value, naming where."""

import numpy as np
import pytest

from fpulib.ensembles.recurrence import CLASSES
from fpulib.scale.datasets import Comparison
from fpulib.studies import recovery as RC
from fpulib.studies.own_modes import compare_own_modes
from fpulib.studies.placement import compare_placements

TINY = {
    "sizes": (8, 10),
    "percents": (5.0, 10.0),
    "variants": ("Eq. 2 both", "Eq. 5 both"),
    "search_sizes": (8,),
    "own_sizes": (8,),
    "bags": 3,
    "seed": 4,
    "proxy_steps": 5,
    "R_steps": 1,
}


@pytest.fixture(scope="module")
def tiny():
    return RC.recovery_dataset(TINY, workers=2)


@pytest.mark.slow
def test_dataset_holds_the_monte_carlo(tiny):
    setting = RC.setting_of("Eq. 5 both", 10, 10.0)
    cmp = compare_placements(setting, 3, 4, placements=RC.CONFIG["placements"][:6], proxy_steps=5, workers=1)
    cell = tiny.sel(variant="Eq. 5 both", percent=10.0, n=10)
    for p in cmp.placements:
        np.testing.assert_array_equal(cell["R"].sel(placement=p).values, cmp.R[p])
        np.testing.assert_array_equal(cell["leak"].sel(placement=p).values, cmp.leak[p])
        codes = cell["class_code"].sel(placement=p).values
        assert [CLASSES[c] for c in codes] == list(cmp.labels[p])
    # the R search is computed at N = 8 only; elsewhere it is marked and NaN
    assert np.all(cell["class_code"].sel(placement="search (R)").values == RC.NOT_COMPUTED)
    assert np.all(np.isnan(cell["R"].sel(placement="search (R)").values))
    assert np.all(tiny["class_code"].sel(placement="search (R)", n=8).values >= 0)
    # the own-mode comparison is computed at N = 8 only; elsewhere it is marked and NaN
    assert np.all(cell["own_class_code"].values == RC.NOT_COMPUTED) and np.all(np.isnan(cell["own_R"].values))
    small = RC.setting_of("Eq. 5 both", 8, 10.0)
    own = compare_own_modes(small, 3, 4, workers=1)
    cell8 = tiny.sel(variant="Eq. 5 both", percent=10.0, n=8)
    for (start, measure), R in own.R.items():
        np.testing.assert_array_equal(cell8["own_R"].sel(start=start, measure=measure).values, R)
    # the paper's measurement of the drawn order is the random placement, bit for bit
    np.testing.assert_array_equal(
        cell8["own_R"].sel(start="sine", measure="sine").values, cell8["R"].sel(placement="random").values
    )
    codes = cell["class_code"]
    assert int((codes.sel(placement="random") != RC.NOT_COMPUTED).sum()) == 3
    assert sum(int((codes.sel(placement="sorted") == i).sum()) for i in range(len(CLASSES))) == 3
    for key in ("fpulib_version", "git_hash", "seed", "span", "method", "command"):
        assert key in tiny.attrs


def test_round_trip_and_recheck(tiny, tmp_path):
    path = RC.write_dataset(tiny, tmp_path / "r.nc")
    back = RC.load_dataset(path)
    for name in tiny.data_vars:
        np.testing.assert_array_equal(back[name].values, tiny[name].values)
    assert back.attrs["seed"] == 4 and list(back["placement"].values) == list(tiny["placement"].values)
    lines = RC.recheck(back, sample=2, seed=1)
    assert len(lines) == 2 and all("bit for bit" in line for line in lines)
    lines = RC.recheck(back, sample=1, seed=1, n=10)  # a larger N: placements only (no own modes there)
    assert "n=10" in lines[0] and "no own modes at this N" in lines[0]
    with pytest.raises(ValueError, match=r"n must be one of the dataset's sizes \[8, 10\]"):
        RC.recheck(back, n=12)


def test_recheck_names_a_corrupted_value(tiny):
    bad = tiny.copy(deep=True)
    at = (list(bad["placement"].values).index("sorted"), 1, 0, 0, 2)  # Eq. 5 both, ±5 %, N = 8, bag 2
    bad["R"].values[at] = np.nextafter(bad["R"].values[at], 2.0)  # one ulp
    RC.recheck(bad, picks=[(0, 0, 2), (1, 0, 1)])  # other bags: still equal
    with pytest.raises(RC.RecheckError, match=r"variant='Eq. 5 both', percent=5, n=8\), bag 2, placement 'sorted'.*R"):
        RC.recheck(bad, picks=[(1, 0, 2)])
    bad = tiny.copy(deep=True)
    bad["own_class_code"].values[1, 1, 0, 1, 0, 0] = 4 - bad["own_class_code"].values[1, 1, 0, 1, 0, 0] % 4
    with pytest.raises(RC.RecheckError, match=r"percent=10, n=8\), bag 0, start 'own', measure 'own'.*own_class_code"):
        RC.recheck(bad, picks=[(0, 1, 0)])


def test_missing_dataset_names_the_command(tmp_path):
    with pytest.raises(FileNotFoundError, match=r"python -m fpulib recovery --out data/recovery\.nc"):
        RC.load_dataset(tmp_path / "none.nc")


def test_bad_config():
    with pytest.raises(ValueError, match="config key 'draws' is not allowed"):
        RC.recovery_dataset({"draws": 3})
    with pytest.raises(ValueError, match="search_sizes"):
        RC.recovery_dataset({"sizes": (8,), "search_sizes": (16,), "own_sizes": (8,)})
    with pytest.raises(ValueError, match="own_sizes"):
        RC.recovery_dataset({"sizes": (8,), "search_sizes": (8,), "own_sizes": (16,)})
    with pytest.raises(ValueError, match="variant must be one of"):
        RC.recovery_dataset({"variants": ("Eq. 3",)})
    with pytest.raises(ValueError, match="bags must be >= 1"):
        RC.recovery_dataset({"bags": 0})
    with pytest.raises(ValueError, match="'placements'"):
        RC.recovery_dataset({"placements": ("shuffled",)})
    with pytest.raises(ValueError, match="percent"):
        RC.recovery_dataset({"percents": (150.0,)})


# --------------------------------------------------------------------------- statistics and the chapter's rules
def test_paired_test_against_hand_counts():
    from scipy.stats import binom

    rec, broken = CLASSES.index("recurrence"), CLASSES.index("broken")
    a = np.array([rec] * 7 + [broken] * 3 + [RC.NOT_COMPUTED])
    b = np.array([rec] * 2 + [broken] * 8 + [rec])
    Ra = np.where(a == rec, 0.9, 0.3)
    Rb = np.where(b == rec, 0.85, np.nan)  # the non-recurring b bags diverged: ranked lowest
    t = RC.paired_test(a, Ra, b, Rb)
    assert t["bags"] == 10 and (t["only_a"], t["only_b"]) == (5, 0)
    assert t["a"][:1] == (0.7,) and t["b"][3:] == (2, 10)
    assert t["p_mcnemar"] == pytest.approx(2 * binom.pmf(0, 5, 0.5))  # exact two-sided: 2 * 0.5^5
    assert t["median_b"] == -1.0  # 8 of 10 diverged
    with pytest.raises(ValueError, match="share no computed bag"):
        RC.paired_test(a[-1:], Ra[-1:], b[-1:], Rb[-1:])


def test_rules_of_chapter_10():
    from fpulib.claims import recovery as CR

    def t(frac, only_a, only_b, p, hi=None):
        return {
            "a": (frac, frac - 0.1, frac + 0.1 if hi is None else hi),
            "only_a": only_a,
            "only_b": only_b,
            "p_mcnemar": p,
        }

    assert CR.verdict_recovers(t(0.6, 50, 0, 1e-9)) == "agrees"
    assert CR.verdict_recovers(t(0.5, 50, 0, 1e-9)) == "partly"  # not *more* than half
    assert CR.verdict_recovers(t(0.6, 50, 0, 0.06)) == "disagrees"
    assert CR.verdict_recovers(t(0.6, 0, 50, 1e-9)) == "disagrees"  # significantly *fewer*
    rows = lambda *ts: {"rows": dict(zip(CR.RECOVERY_VARIANTS, ts, strict=True))}  # noqa: E731
    assert CR.verdict_recovers_everywhere(rows(*[t(0.6, 50, 0, 1e-9)] * 3)) == "agrees"
    assert CR.verdict_recovers_everywhere(rows(t(0.6, 50, 0, 1e-9), t(0.4, 5, 0, 0.06), t(0.4, 5, 0, 0.06))) == "partly"
    assert CR.verdict_recovers_everywhere(rows(*[t(0.4, 5, 0, 0.06)] * 3)) == "disagrees"
    assert CR.verdict_loss_is_dynamics(rows(*[t(0.1, 0, 0, 1, hi=0.49)] * 3)) == "agrees"
    assert (
        CR.verdict_loss_is_dynamics(rows(t(0.1, 0, 0, 1, hi=0.2), t(0.6, 0, 0, 1), t(0.1, 0, 0, 1, hi=0.5))) == "partly"
    )
    assert CR.verdict_loss_is_dynamics(rows(*[t(0.5, 0, 0, 1, hi=0.6)] * 3)) == "disagrees"


def test_chapter_10_statistic_on_the_tiny_dataset(tiny):
    from fpulib.claims import recovery as CR

    v = CR.stat_placement("sorted", cell=("Eq. 2 both", 5.0, 8))({"recovery": tiny})
    assert v == {**RC.placement_test(tiny, "Eq. 2 both", 5.0, 8, "sorted"), "text": v["text"]}
    assert "McNemar p" in v["text"] and f"of {TINY['bags']} bags" in v["text"]
    tau, text = RC.tau_crossing(tiny, "random", "Eq. 2 both", 8)
    assert np.isnan(tau) == (text.startswith(("below", "above")))


def test_cost_estimate_counts_the_runs(tiny):
    from fpulib.scale.grid import draw_seconds

    c = {**RC.CONFIG, **TINY}
    per_bag = {8: 6 + 2 * (TINY["R_steps"] + 1) + 1 + 2, 10: 6}  # placements, the R search and own modes at N = 8
    expected = sum(k * 3 * 2 * 2 * draw_seconds(n, RC.RUN_LENGTH) for n, k in per_bag.items()) / 3600
    assert RC.estimate_core_hours(TINY) == pytest.approx(expected)
    assert tiny.attrs["model_core_hours"] == pytest.approx(expected)
    # measured over modelled: the dataset's own wall clock and workers against its model (chapter 10's run time)
    scaled = {**tiny.attrs, "seconds": 2 * tiny.attrs["seconds"]}
    assert RC.cost_scale(tiny.assign_attrs(scaled)) == pytest.approx(2 * RC.cost_scale(tiny))
    assert RC.cost_scale(tiny) * expected * 3600 == pytest.approx(tiny.attrs["seconds"] * tiny.attrs["workers"])
    assert c["bags"] == 3


@pytest.mark.slow
def test_parts_widget_plans_pasted_values_and_shows_errors():
    from fpulib.studies.parts import plan_parts
    from fpulib.viz import recovery as VR

    assert VR.parse_values(" 1, 2\n3 ") == [1.0, 2.0, 3.0] and VR.parse_values("  ") is None
    with pytest.raises(ValueError, match=r"field 1 \(0-based\), '2x'"):
        VR.parse_values("1 2x")
    panel = VR.parts_widget(draws=3, search_steps=1)
    values, button = panel.children[0], panel.children[3]
    values.value = "1.0, 1.02, -0.98, 1.01, 0.99, 1.0, 1.03, 0.97"
    button.click()
    assert panel.state["plan"] is None and "must be > 0" in panel.state["error"]
    good = [1.0, 1.02, 0.98, 1.01, 0.99, 1.0, 1.03, 0.97]
    values.value = " ".join(map(str, good))
    button.click()
    plan = panel.state["plan"]
    direct = plan_parts(good, draws=3, search_steps=1)
    assert plan.best == direct.best and plan.R == direct.R and plan.p_recurrence == direct.p_recurrence
    text = VR.plan_summary(plan)
    assert f"{direct.R[direct.best][0]:.2f}" in text and "**(best)**" in text


@pytest.mark.slow
def test_figures_are_readable(tiny):
    import matplotlib.pyplot as plt
    from test_figures import assert_readable

    from fpulib.viz import recovery as VR

    assert_readable(VR.plot_recurrence_fractions(tiny))
    assert_readable(VR.plot_R_distributions(tiny, 5.0, 8))  # all seven placements
    assert_readable(VR.plot_own_modes(tiny))
    table = VR.fraction_table(tiny, 10)
    assert table.count("\n") == 1 + 2 * 2 and "—" in table  # the R search is not computed at N = 10
    plt.close("all")


@pytest.mark.slow
def test_a_killed_run_resumes_with_the_cells_it_finished(tmp_path, monkeypatch):
    # fault injection: the second cell dies (as a kill would); the rerun reads the first from the
    # results cache, computes only the rest, and gives the dataset of an uninterrupted run
    monkeypatch.setenv("FPULIB_CACHE_DIR", str(tmp_path / "cache"))
    config = {**TINY, "sizes": (8,), "variants": ("Eq. 2 both",), "bags": 2}
    calls = []
    real = RC.compare_placements

    def dies_on_the_second_cell(*args, **kwargs):
        calls.append(args[0])
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(RC, "compare_placements", dies_on_the_second_cell)
    with pytest.raises(KeyboardInterrupt):
        RC.recovery_dataset(config, workers=1)
    messages = []
    resumed = RC.recovery_dataset(config, workers=1, progress=messages.append)
    assert len(calls) == 3  # 1 + the killed one + only the missing cell on the rerun
    assert "read from the results cache" in messages[0] and "computed" in messages[1]
    assert resumed.attrs["resumed_cells"] == 1
    monkeypatch.setattr(RC, "compare_placements", real)
    monkeypatch.setenv("FPULIB_CACHE_DIR", str(tmp_path / "fresh"))
    fresh = RC.recovery_dataset(config, workers=2)
    assert fresh.attrs["resumed_cells"] == 0
    for name in fresh.data_vars:
        np.testing.assert_array_equal(resumed[name].values, fresh[name].values)
    # another config never reads these cells: one more bag recomputes everything
    monkeypatch.setenv("FPULIB_CACHE_DIR", str(tmp_path / "cache"))
    assert RC.recovery_dataset({**config, "bags": 3}, workers=1).attrs["resumed_cells"] == 0


def test_placement_levels_read_the_bags_as_a_design_grid(tiny):
    # the grid counts the same bags as the class codes, and τ_90 is chapter 09's tolerance_levels of it
    from fpulib.studies.design import tolerance_levels

    grid = RC.placement_grid(tiny, "sorted", "Eq. 5 both")
    k, m = grid.counts(0.8)
    for s, n in enumerate(tiny["n"].values):
        for j, p in enumerate(tiny["percent"].values):
            codes = tiny["class_code"].sel(placement="sorted", variant="Eq. 5 both", n=n, percent=p).values
            assert (k[s, j], m[s, j]) == RC.recurrence_fraction(codes)[3:]
    assert grid.coupling == "asymmetric" and list(grid.sizes) == [8, 10]
    levels = RC.placement_levels(tiny, ["random", "sorted"], "Eq. 5 both", n_boot=50)
    direct = tolerance_levels(grid, 0.9, n_boot=50)
    np.testing.assert_array_equal(levels["sorted"].tau, direct.tau)
    np.testing.assert_array_equal(levels["sorted"].low, direct.low)
    with pytest.raises(ValueError, match="placement must be one of"):
        RC.placement_grid(tiny, "shuffled")
    with pytest.raises(ValueError, match="variant must be one of"):
        RC.placement_grid(tiny, "sorted", "Eq. 3")


def test_scan_config_is_valid_and_its_file_is_named():
    c = RC.check_config(RC.SCAN_CONFIG)
    assert c["own_sizes"] == () and c["search_sizes"] == () and set(c["placements"]) <= set(RC.CONFIG["placements"])
    assert RC.SCAN_PATH.name == "recovery_scan.nc"
    with pytest.raises(FileNotFoundError, match="--scan"):
        RC.load_dataset(RC.SCAN_PATH.with_name("missing_scan.nc"), scan=True)


def test_level_ratio_is_a_paired_bootstrap(tiny):
    # the same bags resampled for both placements: a placement against itself is exactly 1, interval [1, 1]
    levels = RC.placement_levels(tiny, ["random", "sorted"], "Eq. 2 both", n_boot=40)
    again = RC.placement_levels(tiny, ["sorted"], "Eq. 2 both", n_boot=40)
    ratio, low, high = RC.level_ratio(levels["sorted"], again["sorted"])
    finite = np.isfinite(levels["sorted"].tau)
    assert np.all(ratio[finite] == 1.0) and np.all(low[finite] == 1.0) and np.all(high[finite] == 1.0)
    ratio, low, high = RC.level_ratio(levels["sorted"], levels["random"])
    np.testing.assert_array_equal(ratio, levels["sorted"].tau / levels["random"].tau)
    ok = np.isfinite(low)
    assert np.all(low[ok] <= high[ok])
    with pytest.raises(ValueError, match="same dataset"):
        RC.level_ratio(levels["sorted"], RC.placement_levels(tiny, ["random"], "Eq. 2 both", n_boot=20)["random"])


@pytest.mark.slow
def test_runs_over_disjoint_sizes_combine_into_the_whole(tiny, tmp_path, capsys):
    # N = 8 and N = 10 run apart (as on two machines) give, combined, the bits of the single run
    a = RC.recovery_dataset({**TINY, "sizes": (8,)}, workers=1)
    b = RC.recovery_dataset({**TINY, "sizes": (10,), "search_sizes": (), "own_sizes": ()}, workers=2)
    both = RC.combine_datasets([b, a])
    assert list(both["n"].values) == [8, 10]
    for name in tiny.data_vars:
        np.testing.assert_array_equal(both[name].values, tiny[name].values)
    assert both.attrs["seconds"] == pytest.approx(a.attrs["seconds"] + b.attrs["seconds"], abs=0.11)
    assert both.attrs["model_core_hours"] == pytest.approx(tiny.attrs["model_core_hours"])
    assert list(both.attrs["search_sizes"]) == [8] and list(both.attrs["own_sizes"]) == [8]
    assert both.attrs["combined_from"] == 2
    RC.recheck(both, sample=1, seed=2, n=10)
    # the same through the command line: the written file holds the bits of the single run
    from fpulib.cli import main

    pa, pb, out = (RC.write_dataset(a, tmp_path / "a.nc"), RC.write_dataset(b, tmp_path / "b.nc"), tmp_path / "ab.nc")
    assert main(["recovery-combine", str(pb), str(pa), "--out", str(out)]) == 0
    back = RC.load_dataset(out)
    for name in tiny.data_vars:
        np.testing.assert_array_equal(back[name].values, tiny[name].values)
    assert main(["recovery-combine", str(pa), str(pa), "--out", str(tmp_path / "aa.nc")]) == 2
    assert "disjoint" in capsys.readouterr().err
    assert main(["recovery-combine", str(pa), str(pb), "--out", str(pa)]) == 2
    assert "one of the parts" in capsys.readouterr().err and RC.load_dataset(pa)["n"].values.tolist() == [8]
    with pytest.raises(ValueError, match="disjoint"):
        RC.combine_datasets([a, a])
    with pytest.raises(ValueError, match="bags"):
        RC.combine_datasets(
            [a, RC.recovery_dataset({**TINY, "sizes": (10,), "bags": 2, "own_sizes": (), "search_sizes": ()})]
        )


def test_scheme_check_reruns_the_stored_bag(tiny):
    # with the default scheme it is the stored bag bit for bit; with another scheme it agrees to solver error
    R, label, same = RC.scheme_check(tiny, "sorted", "Eq. 2 both", 8, 5.0, 1, method="bm6")
    assert same.R == R and same.label == label
    R, label, other = RC.scheme_check(tiny, "sorted", "Eq. 2 both", 8, 5.0, 1, method="yoshida4")
    assert abs(other.R - R) < 1e-2 and other.R != R
    with pytest.raises(ValueError, match="has no 'search \\(R\\)'"):
        RC.scheme_check(tiny, "search (R)", "Eq. 2 both", 10, 5.0, 1)


def test_placements_at_computes_only_those_and_the_recheck_skips_the_rest():
    config = {**TINY, "sizes": (8,), "search_sizes": (), "placements_at": {8: ("random", "sorted")}, "bags": 2}
    ds = RC.recovery_dataset(config, workers=1)
    codes = ds["class_code"].sel(n=8)
    for p in ds["placement"].values:
        computed = bool((codes.sel(placement=p) != RC.NOT_COMPUTED).all())
        assert computed == (str(p) in ("random", "sorted"))
    assert ds.attrs["placements_at"] == "N = 8: random, sorted"
    lines = RC.recheck(ds, sample=2, seed=0)
    assert all("2 placements" in line for line in lines)
    with pytest.raises(ValueError, match="placements_at"):
        RC.recovery_dataset({**config, "placements_at": {8: ("shuffled",)}})


@pytest.mark.slow
@pytest.mark.parametrize("scan", [False, True], ids=["recovery.nc", "recovery_scan.nc"])
def test_committed_files_recheck_a_bag_at_n_128(scan):
    # the book rechecks bags at N = 32 and 64 at every build; one N = 128 bag of each committed file
    # (~5 CPU-s each) is rechecked here, which CI runs on every change
    ds = RC.load_dataset(scan=scan)
    lines = RC.recheck(ds, sample=1, seed=0, n=128)
    kind = "equal bit for bit" if Comparison.of(ds.attrs).exact else "equal within"  # the file's fingerprint
    assert len(lines) == 1 and "n=128" in lines[0] and kind in lines[0], lines
