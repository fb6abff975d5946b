"""agents.leaderboard: the tracks, a tiny cell on the study machinery, its reproduction command, the report,
outside results checked against the protocol, and the committed table against the committed CSV."""

from __future__ import annotations

import csv
import glob
import hashlib
import os
import shlex
import shutil
import subprocess
import sys
import time
from pathlib import Path

import gymnasium as gym
import pytest
import yaml

from agents import leaderboard as lb
from agents.evaluation.leaderboard_report import (
    SUMMARY_BEGIN,
    SUMMARY_END,
    committed_digest,
    replace_summary,
    summary,
    table_numbers,
    write_report,
)

ROOT = Path(__file__).resolve().parents[1]
FIGURES = ("rmse_mm", "rmse_vs_pd", "rmse_vs_one", "rmse_vs_oracle", "saturation_pct", "slack_pct", "failures")


def test_tracks_are_defined_once_and_the_protocol_page_states_them():
    import cprd_gym  # noqa: F401
    from agents.training.algos import ALGOS as ALGORITHMS
    from cprd_gym.envs.registration import registered_formulation
    from cprd_gym.task.formulation import DEFAULT_FORMULATION, benchmark_scenario
    from cprd_gym.task.scenarios import ENV_IDS

    sac = yaml.safe_load((ROOT / "configs" / "sac.yaml").read_text())["default"]
    assert lb.TRACKS["structured"].timesteps == sac["n_timesteps"]
    assert registered_formulation(lb.TRACKS["structured"].train_id) == DEFAULT_FORMULATION
    assert registered_formulation(lb.TRACKS["raw"].train_id) == {}  # the scenario ids' own: the env defaults
    protocol = (ROOT / "docs" / "leaderboard" / "protocol.md").read_text()
    for track in lb.TRACKS.values():
        assert track.train_id in gym.registry
        assert [benchmark_scenario(t) for t in track.eval_ids] == list(ENV_IDS)
        ids = ", ".join(f"`{t}`" for t in track.eval_ids)
        assert f"| `{track.train_id}` | {track.timesteps} | {ids} |" in protocol, track.name
    for track in lb.TRACKS.values():  # each row's own file, with no formulation of its own (the track's id has it)
        for row in track.rows:
            assert lb.row_algorithm(row) in ALGORITHMS, row
            config = yaml.safe_load((ROOT / lb.CONFIG_DIR / f"{row}.yaml").read_text())
            assert "env_kwargs" not in config["default"] and set(config) >= {"default", track.train_id}, row
            if row.startswith("ppo"):  # PPO stops at the end of a rollout: exactly the budget
                assert track.timesteps % (config["default"]["n_envs"] * config["default"]["n_steps"]) == 0, row


def test_the_committed_table_is_the_committed_csv():
    """leaderboard.md names the sha256 of the results.csv it was generated from, and prints its point
    estimates; an edit of either without `python -m agents.leaderboard report` fails here."""
    docs = ROOT / "docs" / "leaderboard"
    markdown = (docs / "leaderboard.md").read_text()
    assert committed_digest(markdown) == hashlib.sha256((docs / "results.csv").read_bytes()).hexdigest()
    rows = lb.read_csv(docs / "results.csv")
    lines = markdown.splitlines()
    for key, text in table_numbers(rows).items():
        track, label, task = key.split("|")
        section = lines[lines.index(f"## The {track} track") :]
        head = next(line for line in section if line.startswith("| row |")).split(" | ")
        row = next(line for line in section if line.startswith(f"| {label} |")).split(" | ")
        assert row[head.index(task)] == text, key
    for r in rows:  # every committed model is the one its row names
        path = ROOT / r["model"]
        if r["source"] == "leaderboard run" and not Path(r["model"]).is_absolute():
            assert hashlib.sha256(path.read_bytes()).hexdigest() == r["model_sha256"], r["model"]


def test_the_readme_summary_is_the_committed_csv():
    """README's leaderboard block is what the report writes from the committed results.csv."""
    readme = (ROOT / "README.md").read_text()
    block = readme.split(SUMMARY_BEGIN + "\n")[1].split(SUMMARY_END)[0]
    assert block == summary(ROOT / "docs" / "leaderboard" / "results.csv") + "\n"
    assert replace_summary(readme, "x") != readme
    with pytest.raises(ValueError, match="summary markers"):
        replace_summary("no markers here", "x")


def test_a_fixed_example_run_once_is_a_classical_bar_for_any_episode_count():
    from agents.evaluation.leaderboard_report import classical_scores

    row = {"role": "PD", "controller": "PD", "seed0": "4000000", "rmse_mm": "1", "rmse_vs_pd": "1", "failures": "0"}
    rows = [{**row, "scenario": "CPRD-Paper1-v0", "episodes": "1"}, {**row, "scenario": "CPRD-v0", "episodes": "1"},
            {**row, "scenario": "CPRD-Saturating-v0", "episodes": "50"}]  # fmt: skip
    assert sorted(classical_scores(rows, 50)) == [("CPRD-Paper1-v0", "PD"), ("CPRD-Saturating-v0", "PD")]


def test_a_row_with_failed_episodes_or_missing_seeds_is_never_a_tasks_leader():
    from agents.evaluation.leaderboard_report import headline_table, headroom_table
    from cprd_gym.task.formulation import benchmark_scenario

    track = lb.TRACKS["structured"]
    base = {"track": "structured", "timesteps": str(track.timesteps), "episodes": str(lb.EPISODES),
            "seed0": str(lb.seed0()), "source": "leaderboard run"}  # fmt: skip
    rows = [
        {**base, "algo": algo, "seed": str(seed), "task": task, "rmse_vs_pd": score, "failures": fails}
        for task in track.eval_ids
        for algo, score, fails, seeds in (("fails", "0.1", "50", lb.SEEDS), ("runs", "0.5", "0", lb.SEEDS),
                                          ("two-seeds", "0.2", "0", (0, 1)))
        for seed in seeds
    ]
    bars = {(benchmark_scenario(t), role): {"rmse_vs_pd": "1", "failures": "0", "episodes": "50", "controller": role}
            for t in track.eval_ids for role in lb.CLASSICAL_ROLES}  # fmt: skip
    assert "| fails | " + " | ".join(["0.100 (5) failed 250/250"] * 5) in "\n".join(headline_table(track, rows, bars))
    leaders = [line.split(" | ")[1] for line in headroom_table(track, rows, bars)[2:]]
    assert leaders == ["runs (0.500)"] * 5  # not "fails" (failed episodes), not "two-seeds" (not all five seeds)


def run(*args: str) -> int:
    return lb.main(list(args))


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    """One structured SAC cell of 300 steps, scored on 1 episode per scenario, in a temporary folder."""
    tmp = tmp_path_factory.mktemp("leaderboard")
    cwd = os.getcwd()
    os.chdir(tmp)  # the classical rows' cache (runs/leaderboard) goes here
    try:
        storage = f"sqlite:///{tmp}/lb.db"
        cell = ["--track", "structured", "--algos", "sac", "--seeds", "0", "--timesteps", "300", "--episodes", "1"]
        assert run("run", *cell, "--storage", storage, "--runs-dir", str(tmp / "runs")) == 0
        runs = glob.glob(str(tmp / "runs" / "studies" / "*" / "*" / "*" / "config.yaml"))
        assert run("run", *cell, "--storage", storage, "--runs-dir", str(tmp / "runs")) == 0  # done: not rerun
        assert glob.glob(str(tmp / "runs" / "studies" / "*" / "*" / "*" / "config.yaml")) == runs
        (tmp / "docs").mkdir()
        results = tmp / "docs" / "results.csv"
        docs = tmp / "docs"
        lb.export(storage, results, docs / "curves.csv", docs / "classical.csv", Path("runs/leaderboard"))
        fresh = f"sqlite:///{tmp}/fresh.db"  # another machine: a new storage, the committed table
        assert run("run", *cell, "--storage", fresh, "--runs-dir", str(tmp / "runs"), "--results", str(results)) == 0
        assert glob.glob(str(tmp / "runs" / "studies" / "*" / "*" / "*" / "config.yaml")) == runs
        yield tmp, results
    finally:
        os.chdir(cwd)


def test_a_cell_is_recorded_once_with_its_command_and_the_command_gives_its_figures(tiny):
    tmp, results = tiny
    rows = lb.read_csv(results)
    assert [r["task"] for r in rows] == sorted(lb.TRACKS["structured"].eval_ids)
    assert {r["timesteps"] for r in rows} == {"300"} and {r["episodes"] for r in rows} == {"1"}
    assert all(r["train_seconds"] and r["host"] and r["machine"] and r["model_sha256"] for r in rows)
    train, evaluate = rows[0]["command"].split(" && ")
    argv = shlex.split(train)
    argv[argv.index("--log-dir") + 1] = str(tmp / "again")
    subprocess.run([sys.executable, *argv[1:]], cwd=ROOT, check=True, capture_output=True, timeout=300)
    model = glob.glob(str(tmp / "again" / "*" / "best" / "best_model.zip"))
    argv = shlex.split(evaluate.split(" --model ")[0])
    out = tmp / "again.csv"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    subprocess.run([sys.executable, *argv[1:], "--model", *model, "--out", str(out)], cwd=tmp, env=env, check=True,
                   capture_output=True, timeout=300)  # fmt: skip
    again = {r["task"]: r for r in lb.read_csv(out)}
    for r in rows:  # same seed and threads: the same figures (the same bits, printed to 6 digits)
        assert {k: again[r["task"]][k] for k in FIGURES} == {k: r[k] for k in FIGURES}, r["task"]


def test_report_marks_off_protocol_cells_and_redraws_from_the_csv_files(tiny):
    tmp, results = tiny
    text = write_report(results, tmp / "docs")
    assert "| sac (300 steps, 1 episodes: off protocol) |" in text
    assert committed_digest(text) == hashlib.sha256(results.read_bytes()).hexdigest()
    assert (tmp / "docs" / "profiles_structured.png").is_file() and (tmp / "docs" / "curves_structured.png").is_file()
    assert "No cell of this track is in `results.csv` yet." in text  # the raw track


def test_reevaluate_scores_the_kept_models_again_without_training(tiny):
    tmp, results = tiny
    copy = shutil.copy(results, tmp / "reevaluated.csv")
    runs = sorted(glob.glob(str(tmp / "runs" / "**" / "config.yaml"), recursive=True))
    cell = ["--track", "structured", "--algos", "sac", "--seeds", "0", "--episodes", "2"]
    assert run("run", *cell, "--reevaluate", "--results", str(copy)) == 0
    assert sorted(glob.glob(str(tmp / "runs" / "**" / "config.yaml"), recursive=True)) == runs  # nothing trained
    rows = lb.read_csv(copy)
    first, second = ([r for r in rows if r["episodes"] == n] for n in ("1", "2"))
    assert len(first) == len(second) == 5
    assert {r["train_seconds"] for r in second} == {r["train_seconds"] for r in first}  # the training record kept
    assert [r["rmse_vs_pd"] for r in second] != [r["rmse_vs_pd"] for r in first]


def test_a_cell_whose_worker_died_is_redone_and_recorded_once(tmp_path, monkeypatch):
    from agents import study

    monkeypatch.chdir(tmp_path)
    url = f"sqlite:///{tmp_path}/lb.db"
    storage = study.open_storage(url, heartbeat=1)
    cell, grid = lb.open_cell(storage, lb.TRACKS["structured"], "sac", 1, 300, 1, create=True)
    study.queue_missing_cells(cell, grid)
    trial = cell.ask()  # a worker claims the cell, sends one heartbeat and dies
    storage.record_heartbeat(trial._trial_id)
    time.sleep(3.5)  # past the grace period (3 heartbeats)
    args = ["--track", "structured", "--algos", "sac", "--seeds", "1", "--timesteps", "300", "--episodes", "1"]
    assert run("run", *args, "--storage", url, "--runs-dir", str(tmp_path / "runs"), "--heartbeat", "1") == 0
    info = study.collect(cell, grid)
    assert list(info["kept"]) == [("sac", "CPRD-Mix-v1", 1)] and info["failed"] == [trial.number]


def test_status_counts_the_cells_of_the_committed_table_on_a_fresh_storage(tmp_path, capsys):
    rows = [r for r in lb.read_csv(lb.RESULTS_CSV) if r["source"] == "leaderboard run"]
    table = write(
        tmp_path / "results.csv", [r for r in rows if (r["track"], r["algo"], r["seed"]) == ("structured", "sac", "0")]
    )
    assert run("status", "--storage", f"sqlite:///{tmp_path}/fresh.db", "--results", str(table)) == 0
    out = capsys.readouterr().out
    assert "structured sac       seed 0: done (in results.csv)" in out and "structured sac       seed 1: -" in out
    assert "raw        ppo-tuned seed 4: -" in out and "structured ppo-tuned" not in out
    assert out.rstrip().endswith("1/45 protocol cells done")
    assert not (tmp_path / "fresh.db").exists()  # a missing SQLite storage is not made by a look at it


def protocol_rows(rows: list[dict]) -> list[dict]:
    """The tiny cell's rows dressed as a five-seed protocol submission."""
    track = lb.TRACKS["structured"]
    return [{**r, "algo": "outside", "seed": str(s), "timesteps": str(track.timesteps), "episodes": str(lb.EPISODES)}
            for s in lb.SEEDS for r in rows]  # fmt: skip


def write(path: Path, rows: list[dict]) -> Path:
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=lb.COLUMNS)
        w.writeheader()
        w.writerows(rows)
    return path


@pytest.mark.parametrize(
    "change, message",
    [
        ({"timesteps": "100000"}, "timesteps must be 150000"),
        ({"train_env": "CPRD-v0"}, "train_env must be CPRD-Mix-v1"),
        ({"episodes": "10"}, "episodes must be 50"),
    ],
)
def test_an_outside_csv_off_the_protocol_is_refused_and_a_good_one_added(tiny, change, message, capsys):
    tmp, results = tiny
    good = protocol_rows(lb.read_csv(results))
    before = results.read_bytes()
    bad = write(tmp / "bad.csv", [{**good[0], **change}, *good[1:]])
    assert run("submit", "--track", "structured", "--csv", str(bad), "--results", str(results)) == 2
    assert message in capsys.readouterr().err and results.read_bytes() == before
    four = write(tmp / "four.csv", [r for r in good if r["seed"] != "4"])
    assert run("submit", "--track", "structured", "--csv", str(four), "--results", str(results)) == 2
    assert "training seeds must be [0, 1, 2, 3, 4]" in capsys.readouterr().err
    assert run("submit", "--track", "structured", "--csv", str(write(tmp / "ok.csv", good)),
               "--results", str(results)) == 0  # fmt: skip
    added = [r for r in lb.read_csv(results) if r["algo"] == "outside"]
    assert len(added) == 25 and {r["source"] for r in added} == {"submitted"}
    results.write_bytes(before)


def test_outside_models_need_one_per_protocol_seed_at_the_budget(tiny, capsys):
    tmp, results = tiny
    model = glob.glob(str(tmp / "runs" / "studies" / "*" / "*" / "*" / "best" / "best_model.zip"))[0]
    specs = [f"{s}={model}" for s in lb.SEEDS]
    assert run("submit", "--track", "structured", "--name", "ppo-tuned", "--model", *specs) == 2
    assert "['ppo-tuned'] are the leaderboard's own rows" in capsys.readouterr().err  # a row of the raw track
    assert run("submit", "--track", "structured", "--name", "x", "--model", *specs[:4]) == 2
    assert "one model per training seed [0, 1, 2, 3, 4]" in capsys.readouterr().err
    assert run("submit", "--track", "structured", "--name", "x", "--model", *specs) == 2
    assert "trained for 300 steps; the structured track's budget is 150000" in capsys.readouterr().err
    assert run("evaluate", "--track", "raw", "--algo", "x", "--seed", "0", "--episodes", "1", "--model", model) == 2
    assert "not the raw track's formulation" in capsys.readouterr().err


@pytest.mark.parametrize(
    "args, message",
    [
        (["run", "--track", "fast"], "--track 'fast': valid: ['structured', 'raw']"),
        (["run", "--track", "raw", "--algos", "a2c"], "raw track: ['ppo', 'ppo-tuned', 'sac', 'td3', 'tqc']"),
        (["run", "--track", "structured", "--algos", "ppo-tuned"], "'ppo-tuned': valid on the structured track"),
        (["run", "--track", "raw", "--seeds", "3-1"], "range 3-1 is empty"),
        (["run", "--track", "raw", "--timesteps", "0"], "--timesteps 0: must be >= 1"),
        (["submit", "--track", "raw"], "give --csv FILE or --model SEED=PATH"),
    ],
)
def test_bad_input_is_one_line_exit_2(args, message, capsys, tmp_path):
    with pytest.raises(SystemExit) as exc:
        lb.main([*args, "--results", str(tmp_path / "r.csv")] if args[0] == "submit" else args)
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]
    assert not (tmp_path / "r.csv").exists()


def test_the_performance_profile_reaches_the_worst_score_of_its_rows():
    """The raw track scores up to tens of PD: its profiles must not be cut at a fixed tau."""
    import numpy as np

    from agents.evaluation.leaderboard_plots import TAU_RANGE, profile_taus

    assert profile_taus([np.array([[0.1, 0.9]])])[-1] == TAU_RANGE[1]
    taus = profile_taus([np.array([[0.5, 28.8]]), np.array([78.0])])
    assert taus[0] == TAU_RANGE[0] and taus[-1] >= 78.0 and len(taus) == 81


def test_a_tuned_row_trains_its_algorithm_with_its_own_file_in_its_own_folder(tmp_path, monkeypatch):
    """``ppo-tuned`` is a row of the raw track: PPO trained with ``ppo-tuned.yaml``; its cells, command and
    results are named by the row, and the four algorithms' grids are unchanged by it (their stored studies
    stay valid)."""
    track = lb.TRACKS["raw"]
    assert track.rows == (*lb.ALGOS, "ppo-tuned") and lb.TRACKS["structured"].rows == lb.ALGOS
    assert "row" not in lb.cell_grid(track, "ppo", 0, 150_000, 50)
    grid = lb.cell_grid(track, "ppo-tuned", 0, 150_000, 50)
    assert grid["algos"] == ["ppo"] and grid["config_file"] == "configs/leaderboard/ppo-tuned.yaml"
    train, evaluate = lb.cell_command(grid, 1).split(" && ")
    assert "--algo ppo --env CPRD-Raw-Mix-v1" in train and "--config configs/leaderboard/ppo-tuned.yaml" in train
    assert "--log-dir runs/leaderboard/ppo-tuned " in train and "--algo ppo-tuned" in evaluate
    assert "runs/leaderboard/ppo-tuned/CPRD-Raw-Mix-v1__ppo__0__*/best/best_model.zip" in evaluate
    monkeypatch.chdir(tmp_path)
    url = f"sqlite:///{tmp_path}/lb.db"
    cell = ["--track", "raw", "--algos", "ppo-tuned", "--seeds", "0", "--timesteps", "1500", "--episodes", "1"]
    assert run("run", *cell, "--storage", url, "--runs-dir", str(tmp_path / "runs")) == 0
    (config,) = glob.glob(str(tmp_path / "runs" / "studies" / "*" / "*" / "*" / "config.yaml"))
    assert yaml.safe_load(Path(config).read_text())["n_steps"] == 125  # the tuned file's, not ppo.yaml's 250
    results = tmp_path / "results.csv"
    lb.export(url, results, tmp_path / "curves.csv", tmp_path / "classical.csv", Path("runs/leaderboard"))
    assert {(r["algo"], r["track"]) for r in lb.read_csv(results)} == {("ppo-tuned", "raw")}


def test_the_code_version_is_dirty_for_code_changes_not_for_the_leaderboards_own_results(tmp_path, monkeypatch):
    """A worker that ran ``report`` in its checkout changed docs/leaderboard only: its cells' code is the commit's."""

    def git(*args: str) -> None:
        subprocess.run(["git", "-c", "user.name=t", "-c", "user.email=t@t", *args], cwd=tmp_path, check=True,
                       capture_output=True)  # fmt: skip

    (tmp_path / "docs" / "leaderboard").mkdir(parents=True)
    (tmp_path / "docs" / "leaderboard" / "results.csv").write_text("a\n")
    (tmp_path / "train.py").write_text("x = 1\n")
    git("init", "-q")
    git("add", ".")
    git("commit", "-qm", "c")
    monkeypatch.setattr(lb, "ROOT", tmp_path)
    clean = lb.code_version()
    (tmp_path / "docs" / "leaderboard" / "results.csv").write_text("a\nb\n")
    assert lb.code_version() == clean and "+" not in clean
    (tmp_path / "train.py").write_text("x = 2\n")
    assert lb.code_version() == clean + "+dirty"


def test_a_model_within_the_allowance_records_the_tracks_budget_so_its_rows_pass_the_protocol():
    """The protocol lets a last rollout overrun by 1 %: such a model's rows must then be the protocol's."""
    track = lb.TRACKS["raw"]
    assert lb.recorded_budget(track, 150_000) == lb.recorded_budget(track, 151_500) == 150_000
    assert lb.recorded_budget(track, 151_501) == 151_501 and lb.recorded_budget(track, 300) == 300
