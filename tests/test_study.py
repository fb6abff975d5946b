"""agents.study on SQLite and on a real PostgreSQL server (two workers, one killed), and agents.tune.

The PostgreSQL test starts its own server (initdb + pg_ctl as the ``postgres`` system user, on
127.0.0.1 and a free port, in a temporary folder) and stops it at the end. Without PostgreSQL it
fails, saying how to install it.
"""

from __future__ import annotations

import contextlib
import csv
import glob
import os
import shlex
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest
import yaml

from agents import study

ROOT = Path(__file__).resolve().parents[1]
SMALL = ["--set", "buffer_size=2000", "--set", "batch_size=32", "--set", "eval_episodes=1", "--set", "n_envs=2"]
GRID = ["--algo", "sac", "--env", "CPRD-Paper1-v0", "--seeds", "0-2", "--timesteps", "200", "--episodes", "1",
        "--scenario", "CPRD-Paper1-v0", *SMALL]  # fmt: skip
FIGURE_COLUMNS = ["algo", "train_env", "seed", "scenario", *study.FIGURES]
INSTALL_HINT = (
    "PostgreSQL 15 is needed for this test (initdb and pg_ctl under /usr/lib/postgresql/<version>/bin): "
    "install it with `apt-get update && apt-get install -y postgresql` (.ci/run does this)"
)


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "agents.study", *args], cwd=ROOT, capture_output=True, text=True, timeout=300
    )


def figures(csv_path: Path) -> list[dict[str, str]]:
    with open(csv_path) as f:
        return [{k: row[k] for k in FIGURE_COLUMNS} for row in csv.DictReader(f)]


def table_lines(md_path: Path) -> list[str]:
    return [line for line in md_path.read_text().splitlines() if line.startswith("|")]


def load(storage_url: str, name: str):
    storage = study.open_storage(storage_url)
    return study.load_grid_study(storage, name, None)


# ---------------------------------------------------------------------------------------------------------------------
# PostgreSQL server


def postgres_bindir() -> Path | None:
    found = sorted(glob.glob("/usr/lib/postgresql/*/bin/initdb"), key=lambda p: int(Path(p).parts[-3]))
    if found:
        return Path(found[-1]).parent
    initdb = shutil.which("initdb")
    return Path(initdb).parent if initdb else None


def as_postgres(cmd: list[str]) -> list[str]:
    """The server refuses to run as root: run as the ``postgres`` system user when we are root."""
    if os.geteuid() != 0:
        return cmd
    if shutil.which("runuser"):
        return ["runuser", "-u", "postgres", "--", *cmd]
    return ["su", "postgres", "-c", shlex.join(cmd)]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def postgres_url():
    bindir = postgres_bindir()
    if bindir is None:
        pytest.fail(INSTALL_HINT)
    root = Path(tempfile.mkdtemp(prefix="cprd-pg-"))
    data = root / "data"
    if os.geteuid() == 0:
        shutil.chown(root, "postgres", "postgres")
    port = free_port()

    def pg(*cmd: str) -> None:
        subprocess.run(as_postgres([str(bindir / cmd[0]), *cmd[1:]]), check=True, capture_output=True, timeout=120)

    pg("initdb", "-D", str(data), "-A", "trust", "-U", "postgres", "--no-sync")
    opts = f"-c listen_addresses=127.0.0.1 -p {port} -k {root} -c fsync=off"
    pg("pg_ctl", "-D", str(data), "-l", str(root / "server.log"), "-w", "-o", opts, "start")
    try:
        pg("createdb", "-h", "127.0.0.1", "-p", str(port), "-U", "postgres", "cprd_study")
        yield f"postgresql://postgres@127.0.0.1:{port}/cprd_study"
    finally:
        subprocess.run(as_postgres([str(bindir / "pg_ctl"), "-D", str(data), "-m", "immediate", "stop"]),
                       capture_output=True, timeout=60)  # fmt: skip
        shutil.rmtree(root, ignore_errors=True)


# ---------------------------------------------------------------------------------------------------------------------
# SQLite: the single-worker reference


@pytest.fixture(scope="module")
def sqlite_study(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("sqlite")
    url = f"sqlite:///{tmp / 'studies.db'}"
    done = run_cli("run", "--study", "grid", *GRID, "--storage", url, "--runs-dir", str(tmp / "runs"))
    assert done.returncode == 0, done.stderr
    rep = run_cli("report", "--study", "grid", "--storage", url, "--out", str(tmp / "report"))
    assert rep.returncode == 0, rep.stderr
    return url, tmp


def test_sqlite_grid_one_record_per_cell_and_report(sqlite_study):
    url, tmp = sqlite_study
    st, grid = load(url, "grid")
    info = study.collect(st, grid)
    assert sorted(info["kept"]) == [("sac", "CPRD-Paper1-v0", s) for s in (0, 1, 2)]
    assert info["duplicates"] == [] and info["missing"] == []
    for t in info["kept"].values():
        run_dir = Path(t.user_attrs["run_dir"])
        assert (run_dir / "config.yaml").is_file() and (run_dir / t.user_attrs["model"]).is_file()
        fig = t.user_attrs["figures"]["CPRD-Paper1-v0"]
        assert fig["rmse_mm"] > 0 and fig["episodes"] == 1 and 0 < fig["rmse_vs_pd"] < 10
        config = yaml.safe_load((run_dir / "config.yaml").read_text())
        assert config["eval_freq"] == 200 and config["learning_starts"] == 100  # scaled to the 200-step budget
        assert (run_dir / "eval").is_dir()  # the scaled evaluation period evaluated at least once
    md = (tmp / "report" / "study.md").read_text()
    assert "| sac | CPRD-Paper1-v0 | CPRD-Paper1-v0 | 3 |" in md and "duplicates discarded: 0" in md
    assert len(figures(tmp / "report" / "per_seed.csv")) == 3
    assert (tmp / "report" / "spread.png").stat().st_size > 1000
    # A second worker on a finished study returns at once, training nothing.
    again = run_cli("run", "--study", "grid", *GRID, "--storage", url, "--runs-dir", str(tmp / "runs"))
    assert again.returncode == 0 and "did 0 cell(s)" in again.stdout


@pytest.mark.parametrize(
    "change, message",
    [
        (["--seeds", "3-1"], "--seeds '3-1'"),
        (["--seeds", "x"], "--seeds 'x'"),
        (["--seeds", "0-3"], "exists with another grid"),
        (["--storage", "postgresql://nobody@127.0.0.1:1/none"], "--storage"),
        (["--algo", "nope"], "--algo 'nope'"),
        (["--set", "gamma=5"], "sac on CPRD-Paper1-v0: config key gamma=5"),
        (["--threads", "0"], "--threads 0: must be >= 1"),
    ],
)
def test_bad_input_is_one_line_exit_2_before_training(sqlite_study, tmp_path, capsys, change, message):
    url, _ = sqlite_study
    args = ["run", "--study", "grid", *GRID, "--storage", url, "--runs-dir", str(tmp_path / "runs"), *change]
    assert study.main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and message in err[0]
    assert not (tmp_path / "runs").exists()


def test_a_config_train_would_refuse_is_refused_before_the_study_exists(tmp_path, capsys):
    db = tmp_path / "s.db"
    base = ["run", "--study", "new", "--algo", "sac", "--seeds", "0", "--storage", f"sqlite:///{db}",
            "--timesteps", "10"]  # fmt: skip
    for change, message in [
        (["--env", "CPRD-Paper1-v0", "--set", "gamma=5"], "config key gamma=5"),
        (["--env", "CPRD-Mix-v1", "--set", "n_envs=2"], "config key n_envs must be >= 3 for CPRD-Mix-v1"),
        (["--env", "CPRD-Paper1-v0", "--set", "no_such_key=1"], "unknown config key 'no_such_key'"),
    ]:
        assert study.main([*base, *change]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("error: ") and message in err[0]
        assert not db.exists()  # the storage was never opened: a corrected run starts the study afresh


def fake_cell_hooks(monkeypatch, trained: list, fails=lambda cell: False, during=lambda: None):
    """``train_cell`` and ``evaluate_run`` stand-ins (the worker loop is under test, not training);
    ``during`` runs inside each training, after the cell is recorded in ``trained``."""

    def train_cell(cell, grid, log_dir, threads):
        trained.append(cell)
        during()
        if fails(cell):
            raise RuntimeError(f"train.main(...) returned 2 for {cell}")
        (log_dir / "run").mkdir()
        return log_dir / "run"

    def evaluate_run(run_dir, episodes, scenarios):
        return "final_model.zip", {"CPRD-Paper1-v0": {k: 1.0 for k in study.FIGURES}}

    monkeypatch.setattr(study, "train_cell", train_cell)
    monkeypatch.setattr(study, "evaluate_run", evaluate_run)


def test_a_cell_that_always_fails_is_given_up_after_max_retry(tmp_path, monkeypatch, capsys):
    grid = {"algos": ["sac"], "envs": ["CPRD-Paper1-v0"], "seeds": [0, 1], "timesteps": 10, "episodes": 1,
            "scenarios": ["CPRD-Paper1-v0"], "sets": []}  # fmt: skip
    storage = study.open_storage(f"sqlite:///{tmp_path / 's.db'}", heartbeat=30)
    st, grid = study.load_grid_study(storage, "g", grid)
    bad, good = ("sac", "CPRD-Paper1-v0", 0), ("sac", "CPRD-Paper1-v0", 1)
    trained: list = []
    fake_cell_hooks(monkeypatch, trained, fails=lambda cell: cell == bad)
    assert study.run_worker(st, grid, tmp_path / "runs", 1, poll=0.1) == 1  # survives the failures, returns
    assert trained.count(bad) == 1 + study.MAX_RETRY and trained.count(good) == 1
    info = study.collect(st, grid)
    assert sorted(info["kept"]) == [good] and info["given_up"] == [bad] and info["missing"] == []
    assert len(info["failed"]) == 1 + study.MAX_RETRY
    assert all("returned 2" in t.user_attrs["error"] for t in st.get_trials() if t.state.name == "FAIL")
    # Another worker does not queue it again; the report lists it as failed.
    study.queue_missing_cells(st, grid)
    assert not [t for t in st.get_trials() if t.state.name == "WAITING"]
    assert study.run_worker(st, grid, tmp_path / "runs", 1, poll=0.1) == 0 and len(trained) == 2 + study.MAX_RETRY
    study.write_report(st, grid, "test", tmp_path / "report")
    md = (tmp_path / "report" / "study.md").read_text()
    given_up = f"given up after {1 + study.MAX_RETRY} failed trials each, no record): sac/CPRD-Paper1-v0/0."
    assert given_up in md


def test_study_intervals_are_the_benchmarks():
    import numpy as np

    from agents.evaluation import report

    scores = [0.61, 0.93, 0.74, 1.12, 0.88]
    state = np.random.get_state()
    st = report.seed_statistics(scores)
    assert study.fmt_estimate(scores) == (
        f"{st['median']:.3f} [{st['median_lo']:.3f}, {st['median_hi']:.3f}]",
        f"{st['iqm']:.3f} [{st['iqm_lo']:.3f}, {st['iqm_hi']:.3f}]",
    )
    assert report.seed_statistics(scores) == st  # seeded: the benchmark and a study print the same interval
    matrix = [[0.6, 0.9], [0.7, 1.1], [0.8, 1.0]]  # seeds x scenarios
    across = report.task_statistics(matrix)
    assert across["median_lo"] <= across["median"] <= across["median_hi"] and across == report.task_statistics(matrix)
    assert study.fmt_estimate([], per_task=False, scores=matrix)[1].startswith(f"{across['iqm']:.3f} [")
    after = np.random.get_state()
    assert after[1].tolist() == state[1].tolist() and after[2] == state[2]  # the global generator is left as it was


def test_a_worker_declared_stale_while_alive_moves_on_and_its_cell_is_redone(tmp_path, monkeypatch):
    """A worker starved of CPU for longer than the grace period is failed by another worker: it must not
    crash, its result is not recorded, and the re-queued cell ends with one complete record."""
    from optuna.trial import TrialState

    grid = {"algos": ["sac"], "envs": ["CPRD-Paper1-v0"], "seeds": [0, 1], "timesteps": 10, "episodes": 1,
            "scenarios": ["CPRD-Paper1-v0"], "sets": []}  # fmt: skip
    storage = study.open_storage(f"sqlite:///{tmp_path / 's.db'}", heartbeat=30)
    st, grid = study.load_grid_study(storage, "g", grid)
    trained = []

    def declared_stale_by_another_worker():
        if len(trained) == 1:  # what another worker's fail_stale_trials does to a trial without heartbeat
            (mine,) = st.get_trials(states=(TrialState.RUNNING,))
            storage.set_trial_state_values(mine._trial_id, TrialState.FAIL)
            storage.get_heartbeat_stale_trial_callback()(st, storage.get_trial(mine._trial_id))

    fake_cell_hooks(monkeypatch, trained, during=declared_stale_by_another_worker)
    assert study.run_worker(st, grid, tmp_path / "runs", 1, poll=0.1) == 2
    info = study.collect(st, grid)
    cells = [("sac", "CPRD-Paper1-v0", 0), ("sac", "CPRD-Paper1-v0", 1)]
    assert sorted(info["kept"]) == cells and info["duplicates"] == [] and len(info["failed"]) == 1
    assert sorted(trained) == [cells[0], cells[0], cells[1]]


# ---------------------------------------------------------------------------------------------------------------------
# PostgreSQL: two workers at once, one killed in a cell


def wait_for_training(url: str, pid: int, timeout: float = 120) -> int:
    """The trial number of a cell that worker ``pid`` is training (its run folder exists)."""
    from optuna.trial import TrialState

    deadline = time.time() + timeout
    while time.time() < deadline:
        try:
            st, _ = load(url, "grid")
        except study.StudyError:
            st = None
        for t in st.get_trials(deepcopy=False, states=(TrialState.RUNNING,)) if st else ():
            log_dir = t.user_attrs.get("log_dir")
            if t.user_attrs.get("worker", "").endswith(f":{pid}") and log_dir and glob.glob(f"{log_dir}/*/config.yaml"):
                return t.number
        time.sleep(0.2)
    raise AssertionError(f"worker {pid} never started training a cell")


def test_postgres_two_workers_one_killed_match_sqlite(postgres_url, sqlite_study, tmp_path):
    _, sqlite_tmp = sqlite_study
    cmd = [sys.executable, "-m", "agents.study", "run", "--study", "grid", *GRID, "--storage", postgres_url,
           "--runs-dir", str(tmp_path / "runs"), "--heartbeat", "2"]  # fmt: skip
    victim = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    survivor = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        killed_trial = wait_for_training(postgres_url, victim.pid)
        victim.send_signal(signal.SIGKILL)
        victim.wait(timeout=30)
        out, _ = survivor.communicate(timeout=240)
    finally:
        for p in (victim, survivor):
            if p.poll() is None:
                p.kill()
    assert survivor.returncode == 0, out
    st, grid = load(postgres_url, "grid")
    info = study.collect(st, grid)
    assert sorted(info["kept"]) == [("sac", "CPRD-Paper1-v0", s) for s in (0, 1, 2)] and info["missing"] == []
    trials = {t.number: t for t in st.get_trials(deepcopy=False)}
    assert trials[killed_trial].state.name == "FAIL"  # detected stale through its heartbeat
    killed_cell = study.cell_of(trials[killed_trial])
    redo = info["kept"][killed_cell]
    # Optuna's heartbeat callback queued the cell again. When both workers started at once and each queued the grid,
    # a duplicate waiting trial of the cell may be claimed first; the retry then yields to it (one record either way).
    assert any(killed_trial in t.system_attrs.get("retry_history", []) for t in trials.values())
    assert redo.number > killed_trial and redo.user_attrs["worker"].endswith(f":{survivor.pid}")
    assert redo.user_attrs["run_dir"] != trials[killed_trial].user_attrs.get("run_dir")  # from scratch
    report = tmp_path / "report"
    rep = run_cli("report", "--study", "grid", "--storage", postgres_url, "--out", str(report))
    assert rep.returncode == 0, rep.stderr
    # Deterministic training (same seed, one thread): the same figures as the single-worker SQLite run.
    assert figures(report / "per_seed.csv") == figures(sqlite_tmp / "report" / "per_seed.csv")
    assert table_lines(report / "study.md") == table_lines(sqlite_tmp / "report" / "study.md")
    assert f"duplicates discarded: {len(info['duplicates'])}" in (report / "study.md").read_text()


# ---------------------------------------------------------------------------------------------------------------------
# agents.tune


def test_tune_writes_a_config_that_train_takes_unchanged(tmp_path, capsys):
    import optuna

    import train
    from agents import tune

    url = f"sqlite:///{tmp_path / 'tune.db'}"
    best = tmp_path / "best.yaml"
    args = ["--study", "t", "--algo", "sac", "--env", "CPRD-Paper1-v0", "--trials", "2", "--timesteps", "200",
            "--episodes", "1", "--evaluations", "2", "--storage", url, "--out", str(best),
            "--set", "buffer_size=2000", "--set", "n_envs=2"]  # fmt: skip
    assert tune.main(args) == 0
    st = optuna.load_study(study_name="t", storage=url)
    assert len(st.trials) == 2 and all(len(t.intermediate_values) == 2 for t in st.trials)  # the pruner's input
    written = yaml.safe_load(best.read_text())
    chosen, tuned = written["default"], st.best_trial.user_attrs["config"]
    assert written["env"] == "CPRD-Paper1-v0"  # the id it was tuned on, which train.py takes without --env
    assert chosen["env_kwargs"]["action_mode"] == st.best_trial.params["action_mode"]
    assert chosen["learning_rate"] == st.best_trial.params["learning_rate"]
    # the training budget of the config it tuned (configs/sac.yaml), not the trials' 200 steps
    sac = yaml.safe_load((ROOT / "configs" / "sac.yaml").read_text())["default"]
    budget = {k: sac[k] for k in ("n_timesteps", "eval_freq", "learning_starts")}
    assert tuned["n_timesteps"] == 200 and {k: chosen[k] for k in budget} == budget
    assert {k: v for k, v in chosen.items() if k not in budget} == {k: v for k, v in tuned.items() if k not in budget}
    as_train = train.parse_args(["--algo", "sac", "--config", str(best)])
    assert train.resolve_config(as_train, train.config_env(as_train))[0]["n_timesteps"] == budget["n_timesteps"]
    runs = tmp_path / "runs"
    argv = ["--algo", "sac", "--config", str(best), "--timesteps", "200", "--log-dir", str(runs), "--no-progress",
            "--no-benchmark"]  # fmt: skip
    assert train.main(argv) == 0
    (run_dir,) = runs.iterdir()
    resolved = yaml.safe_load((run_dir / "config.yaml").read_text())
    assert resolved["env"] == "CPRD-Paper1-v0" and run_dir.name.startswith("CPRD-Paper1-v0__sac__0__")
    assert resolved["learning_rate"] == chosen["learning_rate"] and resolved["n_timesteps"] == 200
    # Other settings under the same name, or a grid run on a tuning study: one line, exit 2.
    capsys.readouterr()
    assert tune.main([*args, "--seed", "1"]) == 2
    assert "exists with other settings (seed)" in capsys.readouterr().err
    assert study.main(["run", "--study", "t", "--algo", "sac", "--seeds", "0", "--storage", url]) == 2
    assert "is not a study grid" in capsys.readouterr().err


def test_tune_on_the_training_mixture(tmp_path, capsys):
    import optuna

    from agents import tune

    url = f"sqlite:///{tmp_path / 'tune.db'}"
    args = ["--study", "m", "--algo", "sac", "--env", "CPRD-Mix-v1", "--trials", "1", "--timesteps", "60",
            "--episodes", "1", "--evaluations", "1", "--storage", url, "--out", str(tmp_path / "best.yaml"),
            "--set", "buffer_size=1000", "--set", "batch_size=16"]  # fmt: skip
    assert tune.main([*args, "--set", "n_envs=2"]) == 2  # one system per member of the mixture at least
    assert "config key n_envs must be >= 3 for CPRD-Mix-v1" in capsys.readouterr().err
    assert tune.main([*args, "--set", "n_envs=3"]) == 0
    (trial,) = optuna.load_study(study_name="m", storage=url).trials
    assert trial.state.name == "COMPLETE" and trial.user_attrs["config"]["n_envs"] == 3 and trial.value > 0


@pytest.mark.parametrize("algo", ["sac", "td3", "tqc", "ppo"])
def test_tune_for_a_leaderboard_track_keeps_the_formulation_of_the_track(algo):
    """``--search algorithm`` samples the algorithm and the network only; ``all`` adds the formulation."""
    import optuna
    import yaml

    from agents import tune

    base = yaml.safe_load((ROOT / "configs" / "leaderboard" / f"{algo}.yaml").read_text())["default"]
    for search, has_env in (("algorithm", False), ("all", True)):
        trial = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=0)).ask()
        config = tune.trial_config(trial, base, algo, 1000, search)
        assert ("env_kwargs" in config) == has_env, search
        assert config["n_timesteps"] == 1000 and "net_arch" in config["policy_kwargs"]
        assert not any(k.startswith(("action_mode", "agent_period", "observe")) for k in trial.params) or has_env


def test_tune_search_refuses_an_unknown_value_in_one_line(capsys):
    from agents import tune

    with pytest.raises(SystemExit) as exc:
        tune.parse_args(["--study", "s", "--algo", "ppo", "--trials", "1", "--out", "b.yaml", "--search", "env"])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--search" in err and "'algorithm'" in err


def test_tune_callback_stops_a_pruned_trial():
    import optuna

    from agents import tune

    class AlwaysPrune:
        def __init__(self) -> None:
            self.reports = []

        def report(self, value, step):
            self.reports.append((step, value))

        def should_prune(self):
            return True

    trial = AlwaysPrune()
    train = study.import_train()
    config = {**train.load_config("sac", "CPRD-Paper1-v0", None, []), "n_timesteps": 400, "n_envs": 2,
              "learning_starts": 50, "buffer_size": 1000, "batch_size": 32}  # fmt: skip
    with pytest.raises(optuna.TrialPruned):
        tune.train_trial(trial, config, "sac", "CPRD-Paper1-v0", 0, lambda model, kw: 1.0, n_reports=4)
    assert trial.reports == [(100, 1.0)]  # stopped at the first report, a quarter of the way


def test_a_study_worker_stopped_by_sigterm_exits_143_without_traceback_and_fails_its_trial(tmp_path):
    url = f"sqlite:///{tmp_path / 's.db'}"
    args = ["run", "--study", "s", "--algo", "sac", "--env", "CPRD-Paper1-v0", "--seeds", "0", "--timesteps", "100000",
            "--episodes", "1", "--scenario", "CPRD-Paper1-v0", *SMALL, "--storage", url,
            "--runs-dir", str(tmp_path)]  # fmt: skip
    proc = subprocess.Popen([sys.executable, "-m", "agents.study", *args], cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env={**os.environ, "PYTHONUNBUFFERED": "1"})  # fmt: skip
    try:
        assert next(line for line in iter(proc.stdout.readline, "") if line.startswith("run folder"))
        time.sleep(2.0)  # training
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=120)
    finally:
        proc.kill()
    assert proc.returncode == 143 and "Traceback" not in err, err
    assert "stopped by SIGTERM" in err
    (trial,) = load(url, "s")[0].trials
    assert trial.state.name == "FAIL"  # queued again by the next worker, at once


def test_a_tune_worker_stopped_by_sigterm_fails_its_trial_at_once(tmp_path):
    import optuna

    url = f"sqlite:///{tmp_path / 't.db'}"
    args = ["--study", "t", "--algo", "sac", "--env", "CPRD-Paper1-v0", "--trials", "1", "--timesteps", "100000",
            "--episodes", "1", "--evaluations", "1", "--storage", url, "--out", str(tmp_path / "best.yaml"),
            "--set", "buffer_size=2000", "--set", "n_envs=2"]  # fmt: skip
    proc = subprocess.Popen([sys.executable, "-m", "agents.tune", *args], cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)  # fmt: skip
    try:
        deadline = time.time() + 180
        while time.time() < deadline and proc.poll() is None:
            with contextlib.suppress(Exception):  # no database or study yet
                if optuna.load_study(study_name="t", storage=url).trials:
                    break
            time.sleep(0.5)
        time.sleep(3.0)  # training
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=120)
    finally:
        proc.kill()
    assert proc.returncode == 143 and "Traceback" not in err, err
    (trial,) = optuna.load_study(study_name="t", storage=url).trials
    assert trial.state.name == "FAIL" and not (tmp_path / "best.yaml").exists()


def test_tune_for_a_track_samples_ppo_rollouts_that_divide_the_budget_of_the_track():
    """PPO stops at the end of a rollout: on a track every sampled rollout must end exactly at the budget."""
    import optuna
    import yaml

    from agents import tune
    from agents.evaluation.tracks import TRACKS

    base = yaml.safe_load((ROOT / "configs" / "leaderboard" / "ppo.yaml").read_text())["default"]
    trial = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=0)).ask()
    tune.trial_config(trial, base, "ppo", 1000, "algorithm")
    assert list(trial.distributions["n_steps"].choices) == tune.TRACK_PPO_STEPS
    assert list(trial.distributions["batch_size"].choices) == tune.TRACK_PPO_BATCHES
    tune.check_track_rollouts(base)
    with pytest.raises(tune.StudyError, match="n_envs 16 with --search algorithm"):
        tune.check_track_rollouts({**base, "n_envs": 16})
    systems = base["n_envs"]
    for track in TRACKS.values():
        for steps in tune.TRACK_PPO_STEPS:
            rollout = systems * steps
            assert track.timesteps % rollout == 0, (track.name, steps)
            assert all(rollout % batch == 0 for batch in tune.TRACK_PPO_BATCHES), steps


def test_a_failed_tuning_episode_scores_worse_than_any_finished_one():
    """A failed episode's RMSE covers only the steps it ran: a configuration that loses the camera early must
    not look good to the search."""
    from agents import tune

    finished = {"failed": False, "rmse_mm": 30.0}
    failed_early = {"failed": True, "rmse_mm": 1.0}
    assert tune.episode_score(finished, 10.0) == 3.0
    assert tune.episode_score(failed_early, 10.0) == tune.FAILED_EPISODE_SCORE > 3.0
    assert tune.episode_score({"failed": True, "rmse_mm": 2000.0}, 10.0) == 200.0  # never above a finished 150x
    assert tune.episode_score({"failed": False, "rmse_mm": 1500.0}, 10.0) == 150.0
