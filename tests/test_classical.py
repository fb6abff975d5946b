"""The classical ladder, its gain sweep, the benchmark's best-classical bars and figures over seeds."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from agents import classical
from agents.control import ladder
from agents.evaluation import report
from agents.evaluation.episodes import SCENARIO_IDS, default_controllers, run_benchmark

ROOT = Path(__file__).resolve().parents[1]


def test_committed_gains_file_holds_the_argmin_of_its_own_table():
    data = ladder.load_gains()
    chosen = classical.choose(data["table"])
    for key in ("one_tuning", "one_tuning_best", "per_scenario", "oracle"):
        assert data[key] == chosen[key], key
    scenarios = {r["scenario"] for r in data["table"]}
    assert scenarios == set(SCENARIO_IDS)  # tuned on all five benchmark scenarios
    assert data["seeds"].startswith(str(classical.SWEEP_SEED0))  # training seeds, not the evaluation seeds


def test_choose_picks_the_least_geometric_mean_and_disqualifies_failures():
    def row(scenario, kind, gain, ratio, failures=0):
        return {"scenario": scenario, "kind": kind, "gain": gain, "rmse_mm": ratio, "rmse_vs_pd": ratio,
                "failures": failures}  # fmt: skip

    table = [row(s, "PD", None, 1.0) for s in "ab"] + [row(s, "PD+FF", None, 0.9) for s in "ab"]
    table += [row("a", "PD+I", 1.0, 0.5), row("b", "PD+I", 1.0, 1.2)]  # geometric mean 0.77
    table += [row("a", "PD+I", 5.0, 0.1), row("b", "PD+I", 5.0, 0.01, failures=1)]  # best, but fails on b
    table += [row("a", "PD+FF+I", 1.0, 0.7), row("b", "PD+FF+I", 1.0, 0.95)]
    choice = classical.choose(table)
    assert choice["one_tuning_best"]["kind"] == "PD+I" and choice["one_tuning_best"]["gain"] == 1.0
    assert choice["per_scenario"]["a"]["PD+I"] == 5.0 and choice["per_scenario"]["b"]["PD+I"] == 1.0
    assert choice["oracle"]["a"] == {"kind": "PD+I", "gain": 5.0}
    assert choice["oracle"]["b"] == {"kind": "PD+FF", "gain": None}  # the failed rung is not an oracle


def test_sweep_cli_writes_a_consistent_file(tmp_path):
    out = tmp_path / "gains.yaml"
    assert classical.main(["--episodes", "1", "--gains", "1,5", "--out", str(out)]) == 0
    data = yaml.safe_load(out.read_text())
    assert {r["gain"] for r in data["table"]} == {None, 1.0, 5.0}
    assert data["one_tuning_best"] == classical.choose(data["table"])["one_tuning_best"]


def test_sweep_rejects_bad_arguments_before_any_work(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "agents.classical", "--episodes", "0", "--out", str(tmp_path / "g.yaml")],
        capture_output=True, text=True, cwd=ROOT, timeout=60,
    )  # fmt: skip
    assert proc.returncode == 2 and "--episodes" in proc.stderr and not any(tmp_path.iterdir())
    proc = subprocess.run(
        [sys.executable, "-m", "agents.classical", "--gains", "1,-2", "--out", str(tmp_path / "g.yaml")],
        capture_output=True, text=True, cwd=ROOT, timeout=60,
    )  # fmt: skip
    assert proc.returncode == 2 and "--gains" in proc.stderr and not any(tmp_path.iterdir())


def test_ladder_labels_and_per_scenario_rungs():
    ctrls = default_controllers()
    names = [c.name for c in ctrls]
    gains = ladder.load_gains()
    one = gains["one_tuning"]
    assert names[:4] == ["PD", "PD+FF", f"PD+I k={one['PD+I']:g}", f"PD+FF+I k={one['PD+FF+I']:g}"]
    for scen in SCENARIO_IDS:
        for kind in ladder.INTEGRAL_KINDS:
            name = ladder.label(kind, gains["per_scenario"][scen][kind])
            ctrl = next(c for c in ctrls if c.name == name)
            assert ctrl.scenarios is None or scen in ctrl.scenarios
    with pytest.raises(ValueError, match="one of"):
        ladder.policy_for("PID")
    with pytest.raises(ValueError, match="gain > 0"):
        ladder.policy_for("PD+I", -1.0)


def test_benchmark_report_names_both_best_classical_bars(tmp_path):
    ctrls = default_controllers(("CPRD-Paper1-v0",))
    _, rows = run_benchmark(ctrls, 1, ("CPRD-Paper1-v0",), tmp_path, make_plots=False, with_randomization=False)
    text = (tmp_path / "benchmark.md").read_text()
    assert "best classical" in text
    for label in ("| PD |", "| PD+FF |", "| PD+I k=", "| PD+FF+I k="):
        assert label in text
    gains = ladder.load_gains()
    oracle = ladder.label(**gains["oracle"]["CPRD-Paper1-v0"])
    by_name = {r["controller"]: r for r in rows}
    assert by_name[oracle]["rmse_vs_best_oracle"] == pytest.approx(1.0)
    assert (tmp_path / "seeds.csv").is_file()


def test_seed_statistics_are_rliable_intervals_around_the_median():
    stats = report.seed_statistics([0.2, 0.3, 0.9])
    assert stats["median"] == pytest.approx(0.3)
    assert stats["median_lo"] <= 0.3 <= stats["median_hi"]
    assert stats["iqm_lo"] <= stats["iqm"] <= stats["iqm_hi"]
    assert report.seed_statistics([0.2, 0.3, 0.9]) == stats  # seeded bootstrap: reproducible


def test_the_fast_aggregates_equal_rliables_bit_for_bit():
    """The report's IQM and probability of improvement replace rliable's scipy calls inside the bootstrap: they
    must give rliable's values exactly (ties, identical samples, any shape), or the intervals would move."""
    from rliable import metrics

    from agents.evaluation.leaderboard_report import improvement_probability

    rng = np.random.default_rng(0)
    for case in range(200):
        runs_x, runs_y, tasks = (int(v) for v in rng.integers(1, 7, size=3))
        x = np.round(rng.random((runs_x, tasks)), 1)  # rounded: ties occur
        y = x.copy() if case % 5 == 0 else np.round(rng.random((runs_y, tasks)), 1)
        assert report.interquartile_mean(x) == metrics.aggregate_iqm(x)
        assert improvement_probability(x, y) == metrics.probability_of_improvement(x, y)


def test_one_run_per_task_gives_rliables_degenerate_interval_without_resampling():
    import warnings

    from rliable import library as rly
    from rliable import metrics

    matrix = np.array([[0.7, 0.3, 1.2]])

    def aggregate(x):
        return np.array([metrics.aggregate_median(x), metrics.aggregate_iqm(x)])

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FutureWarning)
        point, interval = rly.get_interval_estimates(
            {"a": matrix}, aggregate, reps=50, random_state=np.random.RandomState(0)
        )
    expected = report.interval_record(*point["a"], interval["a"])
    assert report.task_statistics(matrix.tolist()) == expected
    assert report.seed_statistics([0.4]) == {k: 0.4 for k in expected}


def test_verdict_counts_a_win_only_when_the_interval_clears_the_bar():
    assert report.verdict(0.1, 0.4, 0.5) == "win"
    assert report.verdict(0.1, 0.6, 0.5) == "tie"
    assert report.verdict(0.6, 0.7, 0.5) == "loss"


def test_agent_groups_score_each_seed_and_check_safety():
    episodes, rows = [], []
    for name, ratio, failed in (("PD", 1.0, False), ("A #0", 0.5, False), ("A #1", 0.7, False), ("A #2", 1.2, True)):
        for seed in (1, 2):
            episodes.append({"scenario": "s", "controller": name, "label": name.split()[0], "seed": seed,
                             "rmse_mm": ratio, "failed": failed})  # fmt: skip
        rows.append({"scenario": "s", "controller": name, "label": name.split()[0], "rmse_vs_pd": ratio,
                     "kind": "classical" if name == "PD" else "learned"})  # fmt: skip
    bars = {"s": report.Bars("PD", 1.0, "PD", 1.0)}
    (group,) = report.agent_groups(episodes, rows, bars, randomized=False)
    assert group["seeds"] == 3 and group["scores"] == [0.5, 0.7, 1.2]
    assert group["median"] == pytest.approx(0.7)
    assert not group["safe"] and group["extra_failures"] == [0, 0, 2]
    assert math.isclose(group["vs_one"], 0.7) and group["verdict_one"] == "tie"
    assert np.isfinite(group["iqm"]) and "vs_reference" not in group
    rows.append({"scenario": "s", "controller": "guarded", "label": "guarded", "rmse_vs_pd": 1.4, "kind": "reference"})
    (group,) = report.agent_groups(episodes, rows, bars, randomized=False)
    assert group["reference"] == "guarded" and math.isclose(group["vs_reference"], 0.5)
    assert group["verdict_reference"] == "win" and "| guarded" not in report.groups_table([group])
    assert "| 0.500 [" in report.groups_table([group])


def test_safety_is_judged_per_episode_and_the_report_shows_the_tails():
    """A seed whose mean RMSE is PD's but which is twice as bad on one episode in ten is not safe: the 95th
    percentile of its per-episode ratios exceeds SAFE_P95; the tables give median, p95 and the worst episode."""
    episodes = []
    for seed in range(20):
        for name, rmse in (("PD", 1.0), ("A #0", 1.9 if seed in (3, 11) else 0.9), ("A #1", 0.8)):
            episodes.append({"scenario": "s", "controller": name, "label": name.split()[0], "seed": seed,
                             "rmse_mm": rmse, "failed": False})  # fmt: skip
    blank = {m: [0.0] * 3 if m == "saturation_pct" else 0.0 for m in report.METRICS}
    filled = [blank | e for e in episodes]
    rows = report.summarise(filled, ("s",))
    for row in rows:
        row["kind"] = "classical" if row["controller"] == "PD" else "learned"
    a0 = next(r for r in rows if r["controller"] == "A #0")
    assert a0["rmse_vs_pd"] == pytest.approx(1.0) and a0["ratio_median"] == pytest.approx(0.9)
    assert a0["ratio_p95"] == pytest.approx(1.9) and a0["ratio_worst"] == pytest.approx(1.9)
    assert a0["ratio_worst_seed"] == 3
    (group,) = report.agent_groups(episodes, rows, {}, randomized=False)
    assert group["scores"] == pytest.approx([1.0, 0.8]) and group["p95s"] == pytest.approx([1.9, 0.8])
    assert not group["safe"] and group["worst_seeds"] == [3, 0]
    assert f"NO (p95 > {report.SAFE_P95})" in report.groups_table([group])
    assert "| 0.900, 1.900, 1.900 (3) |" in report.controller_table(rows, episodes)


def test_the_benchmark_runs_enough_episodes_and_a_fixed_scenario_once(tmp_path, monkeypatch):
    from agents import benchmark
    from agents.evaluation.episodes import episodes_of, randomized

    seen = {}

    def fake_run(controllers, episodes, scenarios, out, **kwargs):
        seen["episodes"] = episodes
        out.mkdir(parents=True, exist_ok=True)
        (out / "benchmark.md").write_text("report")
        return None, []

    monkeypatch.setattr(benchmark, "run_benchmark", fake_run)
    benchmark.main(["--scenario", "CPRD-v0", "--out", str(tmp_path / "b")])
    assert seen["episodes"] >= 50
    pd = default_controllers()[0]
    assert episodes_of("CPRD-Paper1-v0", pd, 50) == 1 and episodes_of("CPRD-Paper1-v0", randomized(pd), 50) == 50
    assert episodes_of("CPRD-Elastic-v1", pd, 50) == 50


def test_the_ladder_ends_with_the_guarded_reference_row_which_is_no_bar():
    from agents.control.ladder import GUARDED_REFERENCE_ACTION
    from cprd_gym.task.formulation import DEFAULT_FORMULATION

    *ladder, reference = default_controllers()
    assert reference.kind == "reference" and reference.name == "guarded PD+FF+I k=7"
    assert reference.env_kwargs == DEFAULT_FORMULATION and all(c.kind == "classical" for c in ladder)
    action, _ = reference.policy.predict(np.zeros(30, np.float32))
    np.testing.assert_array_equal(action, np.float32([GUARDED_REFERENCE_ACTION] * 3))


def test_models_under_one_label_are_numbered_seeds_and_name_clashes_are_refused(tmp_path, monkeypatch):
    from agents import benchmark
    from agents.benchmark import expand_models
    from agents.control.controller import Controller
    from agents.control.pd import PDPolicy

    for run in ("r0", "r1", "r2"):
        (tmp_path / run).mkdir()
        (tmp_path / run / "best_model.zip").write_bytes(b"")
    monkeypatch.setattr(
        benchmark,
        "load_model",
        lambda p: Controller("SAC (best/best_model)", PDPolicy(), kind="learned", source=str(p)),
    )
    ctrls = expand_models([f"SAC={tmp_path}/r[01]/best_model.zip", f"SAC={tmp_path}/r2/best_model.zip"])
    assert [c.name for c in ctrls] == ["SAC #0", "SAC #1", "SAC #2"] and {c.label for c in ctrls} == {"SAC"}
    with pytest.raises(ValueError, match="pooled"):
        expand_models([f"{tmp_path}/r0/best_model.zip", f"{tmp_path}/r1/best_model.zip"])
    with pytest.raises(ValueError, match="no model matches"):
        expand_models([f"SAC={tmp_path}/none*/x.zip"])


def test_benchmark_cli_rejects_an_unknown_scenario_in_one_line(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "agents.benchmark", "--scenario", "Nope", "--out", str(tmp_path / "b")],
        capture_output=True, text=True, cwd=ROOT, timeout=120,
    )  # fmt: skip
    assert proc.returncode == 2 and "not a benchmark scenario" in proc.stderr and "Traceback" not in proc.stderr
    assert not (tmp_path / "b").exists()


def test_benchmark_seed_sets_are_disjoint_and_chosen_by_flag(tmp_path, monkeypatch):
    from agents import benchmark
    from agents.evaluation.episodes import EVAL_SEED0, SEED_RANGE, TEST_SEED0, VALIDATION_SEED0

    starts = sorted((VALIDATION_SEED0, EVAL_SEED0, TEST_SEED0))
    assert all(b - a >= SEED_RANGE for a, b in zip(starts, starts[1:], strict=False))
    seen = {}

    def fake_run(controllers, episodes, scenarios, out, **kwargs):
        seen.update(seed0=kwargs["seed0"], header=kwargs["header"])
        out.mkdir(parents=True, exist_ok=True)
        (out / "benchmark.md").write_text("report")
        return None, []

    monkeypatch.setattr(benchmark, "run_benchmark", fake_run)
    benchmark.main(["--test", "--episodes", "2", "--scenario", "CPRD-v0", "--out", str(tmp_path / "t")])
    assert seen["seed0"] == TEST_SEED0 and f"test seeds {TEST_SEED0} .. {TEST_SEED0 + 1}" in seen["header"]
    benchmark.main(["--validation", "--episodes", "1", "--scenario", "CPRD-v0", "--out", str(tmp_path / "v")])
    assert seen["seed0"] == VALIDATION_SEED0


def test_benchmark_cli_refuses_two_seed_sets_and_too_many_episodes_in_one_line(tmp_path):
    cases = {"two seed sets": ["--validation", "--test"], "--episodes must be in": ["--episodes", "1000001"]}
    for message, extra in cases.items():
        proc = subprocess.run(
            [sys.executable, "-m", "agents.benchmark", *extra, "--out", str(tmp_path / "b")],
            capture_output=True, text=True, cwd=ROOT, timeout=120,
        )  # fmt: skip
        assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1, proc.stderr
        assert message in proc.stderr and not (tmp_path / "b").exists()


def test_a_single_episode_row_prints_its_mean_without_an_interval():
    """A paper Example runs once: its row gives the mean alone, never "± nan"."""
    blank = {m: [0.0] * 3 if m == "saturation_pct" else 0.0 for m in report.METRICS}
    episodes = [blank | {"scenario": "s", "controller": name, "seed": 0, "rmse_mm": 2.0, "failed": False}
                for name in ("PD", "A")]  # fmt: skip
    table = report.controller_table(report.summarise(episodes, ("s",)), episodes)
    assert "nan" not in table and "| 2.00 |" in table
