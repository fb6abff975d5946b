"""Multi-seed studies on Optuna: ``python -m agents.study run|report``.

A study is a grid of cells (algo, training env, seed). Its state lives in an Optuna RDB storage: an
SQLite file by default (``sqlite:///runs/studies.db``), a PostgreSQL database when several machines
work on one study (``postgresql://user:password@host/db``; every worker is the same command with the
same ``--storage``). Nothing else is shared between workers, and there is no table of our own:

- every cell is an Optuna trial enqueued with fixed parameters; a worker claims one by popping a
  waiting trial (``study.optimize(n_trials=1)``, which the storage makes atomic);
- a running trial sends Optuna heartbeats; a worker killed in a cell stops sending them, and the
  next worker that looks (``fail_stale_trials``) marks its trial failed after the grace period;
  ``RetryHeartbeatStaleTrialCallback`` then enqueues the same cell again, done from scratch in a new
  run folder;
- a cell whose training or evaluation raises fails its trial and is queued again; after
  ``1 + MAX_RETRY`` failed trials (stale or crashed) it is given up, and the report lists it as failed;
- a worker returns when every cell has a complete trial or is given up (it waits while the last cells
  run elsewhere, so that it can take over any of them that goes stale);
- a cell that a race gave to two trials is trained once: the later claim yields (pruned, no
  training); should two complete anyway, the report keeps the first and counts the other.

Each cell trains with ``train.main`` (same run folders, configs and checkpoints as ``train.py``),
then evaluates the run's best model (else its final one) with :mod:`agents.benchmark` on the
benchmark's evaluation seeds against the classical ladder; the per-scenario figures and the run
folder are the trial's user attributes.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import os
import socket
import sys
import tempfile
import time
import warnings
from pathlib import Path
from typing import Any

from cprd_gym.atomic import Stopped
from cprd_gym.experiments.cli import MAX_SEED, OneLineParser, check_output, command, int_in, int_list

DEFAULT_STORAGE = "sqlite:///runs/studies.db"
GRID_ATTR = "cprd_grid"
CELL_KEYS = ("algo", "env", "seed")
FIGURES = (
    "rmse_mm",
    "rmse_vs_pd",
    "rmse_vs_best_one",
    "rmse_vs_best_oracle",
    "saturation_pct",
    "slack_pct",
    "failures",
    "episodes",
)
MAX_SEEDS = 1000  # training seeds per grid: far more than a study needs, few enough to enqueue at once
MAX_RETRY = 3  # a cell whose trials failed (stale or crashed) 1 + MAX_RETRY times is not queued again: listed failed


def import_train():
    """``train.py`` sits at the repository root, beside this package (not an installed module)."""
    root = str(Path(__file__).resolve().parents[1])
    if root not in sys.path:
        sys.path.insert(0, root)
    import train

    return train


class StudyError(ValueError):
    """Bad input or an unusable storage: reported as one line, exit 2, before any training."""


class CellFailed(RuntimeError):
    """A cell's training or evaluation raised: its trial fails, the worker goes on."""


# ---------------------------------------------------------------------------------------------------------------------
# Input and storage


def parse_seeds(text: str) -> list[int]:
    """``"0-4"`` -> [0, 1, 2, 3, 4]; ``"0,2,5"``; ``"3"``; ranges and lists combine (``"0-2,7"``); at most
    :data:`MAX_SEEDS` seeds, each a ``train.py`` seed (refused before a range is expanded)."""
    try:
        return int_list(text, "--seeds", 0, MAX_SEED, most=MAX_SEEDS)
    except ValueError as exc:
        raise StudyError(str(exc)) from None


def storage_url(url: str) -> str:
    """The SQLAlchemy URL: ``postgresql://`` goes through psycopg 3 when psycopg2 is not installed."""
    scheme, sep, rest = url.partition("://")
    if sep and scheme in ("postgresql", "postgres"):
        try:
            import psycopg2  # noqa: F401
        except ImportError:
            return f"postgresql+psycopg://{rest}"
    return url


def masked(url: str) -> str:
    try:
        from sqlalchemy.engine import make_url

        return make_url(url).render_as_string(hide_password=True)
    except Exception:  # noqa: BLE001 - an unparsable URL is shown as given
        return url


def sqlite_file(url: str, create: bool) -> None:
    """Check an SQLite storage's file before it is opened: with ``create``, its folder is made (it must be a
    writable folder); without, the file must exist (a reader creates nothing). :class:`StudyError` otherwise."""
    path = Path(url.removeprefix("sqlite:///"))
    if not create:
        if not path.is_file():
            raise StudyError(f"--storage {url}: no such database file {path} (nothing was created)")
        return
    try:
        check_output("--storage", path)
        path.parent.mkdir(parents=True, exist_ok=True)
    except (ValueError, OSError) as exc:
        raise StudyError(str(exc)) from None
    if path.exists() and not os.access(path, os.W_OK):
        raise StudyError(f"--storage {url}: {path} is read-only")


def open_storage(
    url: str, heartbeat: int | None = None, grace: int | None = None, retry: bool = True, create: bool = True
):
    """An Optuna ``RDBStorage`` on ``url`` (tables created if needed), with heartbeats when ``heartbeat``
    is given (and then, with ``retry``, a stale trial queued again); :class:`StudyError` if it cannot be
    reached. Without ``create`` an SQLite file must exist already (reports create nothing)."""
    import optuna

    url = storage_url(url)
    engine_kwargs: dict[str, Any] = {}
    if url.startswith("sqlite:///") and url != "sqlite:///:memory:":
        sqlite_file(url, create)
        engine_kwargs["connect_args"] = {"timeout": 60}  # workers on one file wait for each other's writes
    elif url.startswith("postgres"):
        engine_kwargs["connect_args"] = {"connect_timeout": 10}
    hb: dict[str, Any] = {}
    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)  # heartbeat API (since 2.8)
    if heartbeat is not None:
        hb = {"heartbeat_interval": heartbeat, "grace_period": grace or 3 * heartbeat}
        if retry:
            hb["heartbeat_stale_trial_callback"] = optuna.storages.RetryHeartbeatStaleTrialCallback(max_retry=MAX_RETRY)
    for attempt in range(5):
        try:
            return optuna.storages.RDBStorage(url, engine_kwargs=engine_kwargs, **hb)
        except Exception as exc:  # noqa: BLE001 - any driver error means: not usable
            if creation_race(exc) and attempt < 4:  # workers started at once on a new database
                time.sleep(0.5 * (attempt + 1))
                continue
            first = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
            raise StudyError(f"--storage {masked(url)}: cannot be used ({first})") from None
    raise AssertionError("unreachable")


def creation_race(exc: Exception) -> bool:
    """Whether ``exc`` comes from two processes creating Optuna's tables at the same time."""
    from sqlalchemy.exc import IntegrityError

    text = str(exc).lower()
    return isinstance(exc, IntegrityError) or "already exists" in text or "database is locked" in text


def load_grid_study(storage, name: str, grid: dict[str, Any] | None):
    """The study ``name`` with its grid; with ``grid``, created if missing and checked to hold that grid."""
    import optuna

    if grid is None:
        try:
            study = optuna.load_study(study_name=name, storage=storage)
        except KeyError:
            raise StudyError(f"--study {name!r}: no such study in this storage") from None
    else:
        study = optuna.create_study(study_name=name, storage=storage, load_if_exists=True, direction="minimize")
        if GRID_ATTR not in study.user_attrs and not (study.user_attrs or study.get_trials(deepcopy=False)):
            study.set_user_attr(GRID_ATTR, grid)  # a new study (a study made by another tool is left alone)
    stored = optuna.load_study(study_name=name, storage=storage).user_attrs.get(GRID_ATTR)
    if stored is None:
        raise StudyError(f"--study {name!r} exists but is not a study grid (made by another tool, e.g. agents.tune)")
    if grid is not None and stored != grid:
        diff = ", ".join(f"{k}: {stored.get(k)!r} there, {v!r} here" for k, v in grid.items() if stored.get(k) != v)
        raise StudyError(f"--study {name!r} exists with another grid ({diff}); use another --study name")
    return study, stored


def cells_of(grid: dict[str, Any]) -> list[tuple[str, str, int]]:
    return [(a, e, s) for a in grid["algos"] for e in grid["envs"] for s in grid["seeds"]]


def cell_of(trial) -> tuple[str, str, int] | None:
    """The (algo, env, seed) a trial was queued for (its fixed or recorded parameters), else None."""
    params = trial.system_attrs.get("fixed_params") or trial.params
    if not all(k in params for k in CELL_KEYS):
        return None
    return params["algo"], params["env"], int(params["seed"])


# ---------------------------------------------------------------------------------------------------------------------
# Training and evaluation of one cell


def config_path(algo: str, grid: dict[str, Any]) -> Path:
    """The config file of ``algo``'s cells: ``grid["config_file"]`` when the grid names one (a leaderboard row
    of its own file), else ``<grid["config_dir"]>/<algo>.yaml``, else ``configs/<algo>.yaml`` (relative to the
    repository root)."""
    root = Path(__file__).resolve().parents[1]
    if grid.get("config_file"):
        return root / grid["config_file"]
    folder = Path(grid.get("config_dir") or import_train().CONFIG_DIR)
    return (folder if folder.is_absolute() else root / folder) / f"{algo}.yaml"


def scaled_overrides(algo: str, env_id: str, timesteps: int | None, config_file: Path | None = None) -> list[str]:
    """``--set`` values that scale ``learning_starts`` and ``eval_freq`` down to a small step budget, so
    that a short cell still learns and evaluates once (at its end)."""
    import yaml

    train = import_train()
    if timesteps is None:
        return []
    data = yaml.safe_load((config_file or train.CONFIG_DIR / f"{algo}.yaml").read_text()) or {}
    config = {**(data.get("default") or {}), **(data.get(env_id) or {})}
    out = [f"eval_freq={min(int(config.get('eval_freq', 10_000)), timesteps)}"]
    if "learning_starts" in config:
        out.append(f"learning_starts={min(int(config['learning_starts']), max(1, timesteps // 2))}")
    return out


def train_argv(cell: tuple[str, str, int], grid: dict[str, Any], log_dir: Path, threads: int) -> list[str]:
    """The ``train.py`` command line of one cell."""
    algo, env_id, seed = cell
    argv = ["--algo", algo, "--env", env_id, "--seed", str(seed), "--log-dir", str(log_dir)]
    argv += ["--threads", str(threads), "--no-benchmark", "--no-progress"]
    if grid.get("config_dir"):
        argv += ["--config", str(config_path(algo, grid))]
    if grid["timesteps"] is not None:
        argv += ["--timesteps", str(grid["timesteps"])]
    for item in [*scaled_overrides(algo, env_id, grid["timesteps"], config_path(algo, grid)), *grid["sets"]]:
        argv += ["--set", item]
    return argv


def check_cells(grid: dict[str, Any], runs_dir: Path, threads: int) -> None:
    """Every cell's ``train.py`` arguments and config pass train.py's own checks (:class:`StudyError`
    otherwise), so that a bad ``--set`` is refused before the study is created."""
    train = import_train()
    for algo in grid["algos"]:
        for env_id in grid["envs"]:
            try:
                args = train.parse_args(train_argv((algo, env_id, max(grid["seeds"])), grid, runs_dir, threads))
                train.check_args(args)
                train.resolve_config(args, env_id)
            except ValueError as exc:
                raise StudyError(f"{algo} on {env_id}: {exc}") from None


def train_cell(cell: tuple[str, str, int], grid: dict[str, Any], log_dir: Path, threads: int) -> Path:
    """Train one cell with ``train.main``; returns the run folder it made under ``log_dir``."""
    train = import_train()
    argv = train_argv(cell, grid, log_dir, threads)
    rc = train.main(argv)
    if rc in (130, 143):  # SIGINT / SIGTERM during training: this worker stops (the cell is queued again)
        raise Stopped(rc - 128)
    if rc != 0:
        raise RuntimeError(f"train.main({' '.join(argv)}) returned {rc}")
    runs = [d for d in log_dir.iterdir() if (d / "config.yaml").is_file()]
    if len(runs) != 1:
        raise RuntimeError(f"expected one run folder in {log_dir}, found {[d.name for d in runs]}")
    return runs[0]


def evaluate_run(run_dir: Path, episodes: int, scenarios: tuple[str, ...]) -> tuple[str, dict[str, dict]]:
    """Benchmark the run's best model (else its final one) against the classical ladder; the model's
    file name and its figures per scenario (NaN for ratios the benchmark does not give)."""
    from agents.evaluation.episodes import default_controllers, load_model, run_benchmark

    best = run_dir / "best" / "best_model.zip"
    model_path = best if best.is_file() else run_dir / "final_model.zip"
    agent = load_model(model_path)
    _, rows = run_benchmark(
        [*default_controllers(), agent],
        episodes,
        scenarios,
        out=run_dir / "study_benchmark",
        make_plots=False,
        with_randomization=False,
    )
    figures = {}
    for row in rows:
        if row["controller"] != agent.name:
            continue
        figures[row["scenario"]] = {
            "rmse_mm": float(row["rmse_mm"]),
            "rmse_vs_pd": float(row.get("rmse_vs_pd", math.nan)),
            "rmse_vs_best_one": float(row.get("rmse_vs_best_one", math.nan)),
            "rmse_vs_best_oracle": float(row.get("rmse_vs_best_oracle", math.nan)),
            "saturation_pct": float(row["saturation_pct"]),
            "slack_pct": float(row["slack_pct"]),
            "failures": int(round(row["failed"] * row["episodes"])),
            "episodes": int(row["episodes"]),
        }
    return str(model_path.relative_to(run_dir)), figures


# ---------------------------------------------------------------------------------------------------------------------
# Worker


def failures_per_cell(study) -> dict[tuple[str, str, int], int]:
    """The number of failed (stale or crashed) trials of every cell that has any."""
    from optuna.trial import TrialState

    counts: dict[tuple[str, str, int], int] = {}
    for t in study.get_trials(deepcopy=False, states=(TrialState.FAIL,)):
        cell = cell_of(t)
        if cell is not None:
            counts[cell] = counts.get(cell, 0) + 1
    return counts


def given_up_cells(study, grid: dict[str, Any]) -> set[tuple[str, str, int]]:
    """The cells without a complete trial whose trials failed ``1 + MAX_RETRY`` times: not queued again."""
    failed = failures_per_cell(study)
    done, _ = cell_states(study, grid)
    return {c for c in cells_of(grid) if failed.get(c, 0) > MAX_RETRY and c not in done}


def queue_missing_cells(study, grid: dict[str, Any]) -> None:
    """Enqueue every cell that has no waiting, running or complete trial (a first worker, or a cell
    whose trial failed) and is not given up."""
    from optuna.trial import TrialState

    live = (TrialState.WAITING, TrialState.RUNNING, TrialState.COMPLETE)
    held = {cell_of(t) for t in study.get_trials(deepcopy=False, states=live)}
    given_up = given_up_cells(study, grid)
    for algo, env_id, seed in cells_of(grid):
        if (algo, env_id, seed) not in held | given_up:
            study.enqueue_trial({"algo": algo, "env": env_id, "seed": seed})


def benchmark_cell(run_dir: Path, grid: dict[str, Any], trial) -> tuple[str, dict[str, dict]]:
    """A cell's evaluation: :func:`evaluate_run` with the grid's episodes and scenarios."""
    return evaluate_run(run_dir, grid["episodes"], tuple(grid["scenarios"]))


def make_objective(study, grid: dict[str, Any], runs_dir: Path, threads: int, evaluate=benchmark_cell):
    """The objective that claims, trains and evaluates one cell; ``evaluate(run_dir, grid, trial)`` returns
    the model's file name and its figures per scenario (it may set more user attributes on ``trial``)."""
    import optuna
    from optuna.trial import TrialState

    def objective(trial: optuna.Trial) -> float:
        objective.current = trial.number
        frozen = study._storage.get_trial(trial._trial_id)
        cell = cell_of(frozen)
        if cell is None:  # another worker popped the waiting trial first: the sampler made this one
            raise optuna.TrialPruned("no queued cell left to claim")
        if failures_per_cell(study).get(cell, 0) > MAX_RETRY:  # e.g. a heartbeat retry of a given-up cell
            raise optuna.TrialPruned(f"cell {cell} failed {1 + MAX_RETRY} times: given up")
        for other in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE, TrialState.RUNNING)):
            if other.number == trial.number or cell_of(other) != cell:
                continue
            if other.state == TrialState.COMPLETE or other.number < trial.number:
                trial.set_user_attr("yielded_to", other.number)
                raise optuna.TrialPruned(f"cell {cell} already held by trial {other.number}")
        algo, env_id, seed = (trial.suggest_categorical(k, grid[k + "s"]) for k in CELL_KEYS)
        host = socket.gethostname()
        trial.set_user_attr("worker", f"{host}:{os.getpid()}")
        parent = runs_dir / "studies" / study.study_name
        parent.mkdir(parents=True, exist_ok=True)
        log_dir = Path(tempfile.mkdtemp(prefix=f"{algo}__{env_id}__{seed}__trial{trial.number}__", dir=parent))
        trial.set_user_attr("log_dir", str(log_dir.resolve()))
        print(f"[study {study.study_name}] trial {trial.number}: training {algo} on {env_id}, seed {seed}", flush=True)
        t0 = time.time()
        try:
            run_dir = train_cell((algo, env_id, seed), grid, log_dir, threads)
            trial.set_user_attr("train_seconds", round(time.time() - t0, 1))
            model, figures = evaluate(run_dir, grid, trial)
        except Exception as exc:  # noqa: BLE001 - the cell fails, the worker goes on to the next one
            error = f"{type(exc).__name__}: {exc}"
            print(f"warning: trial {trial.number} ({algo} on {env_id}, seed {seed}) failed: {error}", file=sys.stderr)
            trial.set_user_attr("error", error[:1000])
            raise CellFailed(error) from exc
        trial.set_user_attr("run_dir", str(run_dir.resolve()))
        trial.set_user_attr("host", host)
        trial.set_user_attr("model", model)
        trial.set_user_attr("seconds", round(time.time() - t0, 1))
        trial.set_user_attr("figures", figures)
        ratios = [f["rmse_vs_pd"] for f in figures.values() if math.isfinite(f["rmse_vs_pd"])]
        value = float(sum(ratios) / len(ratios)) if ratios else math.nan
        print(f"[study {study.study_name}] trial {trial.number}: done, mean RMSE/PD {value:.3f}", flush=True)
        objective.cells_done += 1
        return value

    objective.cells_done = 0
    objective.current = None
    return objective


def cell_states(study, grid: dict[str, Any]) -> tuple[set, int]:
    """The complete cells, and the number of waiting trials."""
    from optuna.trial import TrialState

    trials = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE, TrialState.WAITING))
    done = {cell_of(t) for t in trials if t.state == TrialState.COMPLETE and "figures" in t.user_attrs}
    return done, sum(t.state == TrialState.WAITING for t in trials)


def declared_stale(study, number: int | None) -> bool:
    """Whether this worker's trial ``number`` was failed by another worker while it was still running."""
    from optuna.trial import TrialState

    if number is None:
        return False
    trial = next((t for t in study.get_trials(deepcopy=False) if t.number == number), None)
    return trial is not None and trial.state == TrialState.FAIL


def run_worker(
    study, grid: dict[str, Any], runs_dir: Path, threads: int, poll: float, evaluate=benchmark_cell, wait: bool = True
) -> int:
    """Claim and do cells until every cell is complete (with ``wait=False``: until none is left to claim,
    without waiting for cells running elsewhere); returns the number of cells this worker did."""
    import optuna

    objective = make_objective(study, grid, runs_dir, threads, evaluate)
    cells = set(cells_of(grid))
    waiting_note = False
    while True:
        done, waiting = cell_states(study, grid)
        if cells <= done | given_up_cells(study, grid):
            return objective.cells_done
        if not waiting:
            optuna.storages.fail_stale_trials(study)  # a dead worker's cell is queued again by the retry callback
            queue_missing_cells(study, grid)
            done, waiting = cell_states(study, grid)
        if waiting:
            waiting_note = False
            try:  # optimize: stale-trial check, atomic claim of a waiting trial, heartbeat thread, tell
                study.optimize(objective, n_trials=1, catch=(CellFailed,))
            except (optuna.exceptions.UpdateFinishedTrialError, ValueError):
                if not declared_stale(study, objective.current):
                    raise
                print(
                    f"warning: trial {objective.current} was declared stale by another worker (no heartbeat for "
                    "the grace period); its cell is queued again",
                    file=sys.stderr,
                )
            continue
        if not wait:
            return objective.cells_done
        if not waiting_note:
            print(f"[study {study.study_name}] {len(cells - done)} cell(s) running elsewhere; waiting", flush=True)
            waiting_note = True
        time.sleep(poll)


# ---------------------------------------------------------------------------------------------------------------------
# Report


def collect(study, grid: dict[str, Any]) -> dict[str, Any]:
    """One complete record per cell (the first to complete), the duplicates discarded, the missing cells."""
    from optuna.trial import TrialState

    complete = [t for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)) if "figures" in t.user_attrs]
    complete.sort(key=lambda t: (t.datetime_complete, t.number))
    kept: dict[tuple, Any] = {}
    duplicates = []
    for t in complete:
        cell = cell_of(t)
        if cell in kept:
            duplicates.append(t.number)
        else:
            kept[cell] = t
    all_trials = study.get_trials(deepcopy=False)
    stale = [t.number for t in all_trials if t.state == TrialState.FAIL]
    yielded = [t.number for t in all_trials if t.state == TrialState.PRUNED]
    given_up = given_up_cells(study, grid)
    missing = [c for c in cells_of(grid) if c not in kept and c not in given_up]
    return {"kept": kept, "duplicates": duplicates, "failed": stale, "yielded": yielded, "missing": missing,
            "given_up": sorted(given_up)}  # fmt: skip


def per_seed_rows(kept: dict[tuple, Any]) -> list[dict[str, Any]]:
    rows = []
    for (algo, env_id, seed), t in sorted(kept.items()):
        for scenario, fig in t.user_attrs["figures"].items():
            rows.append(
                {
                    "algo": algo,
                    "train_env": env_id,
                    "seed": seed,
                    "scenario": scenario,
                    **{k: fig.get(k, math.nan) for k in FIGURES},
                    "trial": t.number,
                    "host": t.user_attrs.get("host", ""),
                    "run_dir": t.user_attrs.get("run_dir", ""),
                }
            )
    return rows


def fmt_estimate(values: list[float], per_task: bool = True, scores=None) -> tuple[str, str]:
    """Median and IQM with their 95 % intervals, as the benchmark computes them (:mod:`agents.evaluation.report`):
    over the seeds of one scenario (``values``), or over seeds x scenarios (``scores``, ``per_task=False``)."""
    import numpy as np

    from agents.evaluation.report import seed_statistics, task_statistics

    x = np.asarray(values if scores is None else scores, dtype=np.float64)
    if x.size == 0 or not np.all(np.isfinite(x)):
        return "n/a", "n/a"
    st = seed_statistics(x.ravel().tolist()) if per_task else task_statistics(x.reshape(len(x), -1).tolist())
    return (
        f"{st['median']:.3f} [{st['median_lo']:.3f}, {st['median_hi']:.3f}]",
        f"{st['iqm']:.3f} [{st['iqm_lo']:.3f}, {st['iqm_hi']:.3f}]",
    )


def summary_table(rows: list[dict[str, Any]]) -> str:
    import numpy as np

    out = [
        "| algo | trained on | scenario | seeds | RMSE (mm) median [95 % CI] | RMSE (mm) IQM [95 % CI] "
        "| RMSE / PD median [95 % CI] | RMSE / PD IQM [95 % CI] | RMSE / best classical (one tuning) IQM "
        "| RMSE / best classical (per scenario) IQM | saturation (%) | slack (%) | failures |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    groups = sorted({(r["algo"], r["train_env"]) for r in rows})
    for algo, env_id in groups:
        mine = [r for r in rows if r["algo"] == algo and r["train_env"] == env_id]
        scenarios = list(dict.fromkeys(r["scenario"] for r in mine))
        for scen in scenarios:
            sel = [r for r in mine if r["scenario"] == scen]
            rmse_med, rmse_iqm = fmt_estimate([r["rmse_mm"] for r in sel])
            pd_med, pd_iqm = fmt_estimate([r["rmse_vs_pd"] for r in sel])
            one = fmt_estimate([r["rmse_vs_best_one"] for r in sel])[1]
            oracle = fmt_estimate([r["rmse_vs_best_oracle"] for r in sel])[1]
            sat = np.mean([r["saturation_pct"] for r in sel])
            slack = np.mean([r["slack_pct"] for r in sel])
            fails = f"{sum(r['failures'] for r in sel)}/{sum(r['episodes'] for r in sel)}"
            out.append(
                f"| {algo} | {env_id} | {scen} | {len(sel)} | {rmse_med} | {rmse_iqm} | {pd_med} | {pd_iqm} "
                f"| {one} | {oracle} | {sat:.2f} | {slack:.2f} | {fails} |"
            )
        seeds = sorted({r["seed"] for r in mine})
        if len(scenarios) > 1:
            scores = [[next(r["rmse_vs_pd"] for r in mine if r["seed"] == s and r["scenario"] == c) for c in scenarios]
                      for s in seeds]  # fmt: skip
            pd_med, pd_iqm = fmt_estimate([], per_task=False, scores=scores)
            out.append(
                f"| {algo} | {env_id} | all ({len(scenarios)}) | {len(seeds)} | | | {pd_med} | {pd_iqm} | | | | | |"
            )
    return "\n".join(out) + "\n"


def spread_plot(rows: list[dict[str, Any]], path: Path) -> None:
    """RMSE / PD of every seed, per scenario and (algo, training env)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from agents.training.persist import atomic_write

    scenarios = list(dict.fromkeys(r["scenario"] for r in rows))
    groups = sorted({(r["algo"], r["train_env"]) for r in rows})
    fig, ax = plt.subplots(figsize=(max(6, 2.2 * len(scenarios)), 3.8))
    width = 0.8 / max(len(groups), 1)
    for j, (algo, env_id) in enumerate(groups):
        for i, scen in enumerate(scenarios):
            vals = [r["rmse_vs_pd"] for r in rows if (r["algo"], r["train_env"], r["scenario"]) == (algo, env_id, scen)]
            x = i + j * width + np.linspace(-0.25, 0.25, len(vals)) * width if len(vals) > 1 else [i + j * width]
            ax.scatter(x, vals, s=14, color=f"C{j}", label=f"{algo} ({env_id})" if i == 0 else None)
            if vals:
                ax.hlines(np.median(vals), i + j * width - 0.4 * width, i + j * width + 0.4 * width, color=f"C{j}")
    ax.axhline(1.0, color="k", lw=0.8, ls="--")
    ax.set_xticks(np.arange(len(scenarios)) + 0.4 - width / 2, scenarios, fontsize=8)
    ax.set(ylabel="RMSE / PD (per seed; line: median)", title="Per-seed spread (below 1: better than PD)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    atomic_write(path, buf.getvalue())


def learning_curves(kept: dict[tuple, Any], path: Path) -> str:
    """Learning curves over seeds (``agents.plot``); a line for study.md saying what was drawn."""
    runs: dict[str, list[Path]] = {}
    absent = 0
    for (algo, env_id, _), t in sorted(kept.items()):
        run = Path(t.user_attrs.get("run_dir", ""))
        if run.is_dir():
            runs.setdefault(f"{algo} ({env_id})", []).append(run)
        else:
            absent += 1
    if not runs:
        return "Learning curves: no run folder of this study is on this machine."
    try:
        from agents.plot import plot_learning_curves

        written = plot_learning_curves(runs, path)
    except Exception as exc:  # noqa: BLE001 - the figures above stand without the curves
        print(f"warning: learning curves not drawn: {exc}", file=sys.stderr)
        return f"Learning curves: not drawn ({type(exc).__name__}: {exc})."
    note = f" ({absent} run folder(s) are on other machines)" if absent else ""
    return f"Learning curves over seeds (band over seeds): ![curves]({Path(written).name}){note}"


def write_report(study, grid: dict[str, Any], storage_label: str, out: Path) -> dict[str, Any]:
    from agents.evaluation.report import BOOTSTRAP_REPS
    from agents.training.persist import atomic_write

    info = collect(study, grid)
    rows = per_seed_rows(info["kept"])
    buf = io.StringIO()
    fields = ["algo", "train_env", "seed", "scenario", *FIGURES, "trial", "host", "run_dir"]
    writer = csv.DictWriter(buf, fieldnames=fields)
    writer.writeheader()
    writer.writerows(rows)
    atomic_write(out / "per_seed.csv", buf.getvalue())
    n_cells = len(cells_of(grid))
    lines = [
        f"# Study `{study.study_name}`",
        "",
        f"Storage `{storage_label}`. Grid: algos {grid['algos']}, training envs {grid['envs']}, seeds {grid['seeds']}, "
        f"timesteps {grid['timesteps'] or 'from the config'}, overrides {grid['sets'] or 'none'}; evaluation: "
        f"{grid['episodes']} episode(s) per scenario on the benchmark's seeds, scenarios {grid['scenarios']}.",
        "",
        f"Cells: {len(info['kept'])}/{n_cells} complete, one record each; duplicates discarded: "
        f"{len(info['duplicates'])}{' (trials ' + str(info['duplicates']) + ')' if info['duplicates'] else ''}; "
        f"failed trials (stale or crashed; their cells queued again, at most {MAX_RETRY} times): "
        f"{len(info['failed'])}; "
        f"claims that yielded to an earlier one: {len(info['yielded'])}.",
    ]
    if info["given_up"]:
        cells = ", ".join("/".join(map(str, c)) for c in info["given_up"])
        lines.append(f"Failed cells (given up after {1 + MAX_RETRY} failed trials each, no record): {cells}.")
    if info["missing"]:
        lines.append(f"Missing cells: {', '.join('/'.join(map(str, c)) for c in info['missing'])}.")
    lines += [
        "",
        "Per algo, training env and evaluation scenario: median and interquartile mean (IQM) over seeds with "
        f"95 % stratified bootstrap intervals (rliable, {BOOTSTRAP_REPS} resamples, as in the benchmark); 'all' "
        "aggregates RMSE / PD over the scenarios (median of per-scenario means, IQM over all). Saturation and "
        "slack: means over seeds.",
        "",
    ]
    if rows:
        lines.append(summary_table(rows))
        spread_plot(rows, out / "spread.png")
        lines += ["![per-seed spread](spread.png)", "", learning_curves(info["kept"], out / "learning_curves.png")]
    lines.append("")
    atomic_write(out / "study.md", "\n".join(lines))
    counts = {k: v for k, v in info.items() if k != "kept"}
    atomic_write(out / "study.json", json.dumps({"grid": grid, "rows": rows, **counts}, indent=1))
    return info


# ---------------------------------------------------------------------------------------------------------------------
# Command line


def validate(args: argparse.Namespace) -> dict[str, Any]:
    """The grid of ``run``'s arguments; :class:`StudyError` on any bad value."""
    import gymnasium as gym

    import cprd_gym  # noqa: F401 - registers the env ids
    from agents.evaluation.episodes import SCENARIO_IDS
    from agents.training.algos import ALGOS

    for algo in args.algo:
        if algo not in ALGOS:
            raise StudyError(f"--algo {algo!r}: valid: {sorted(ALGOS)}")
    valid_envs = sorted(k for k in gym.registry if k.startswith("CPRD"))
    for env_id in args.env:
        if env_id not in valid_envs:
            raise StudyError(f"--env {env_id!r}: valid: {valid_envs}")
    for scen in args.scenario or ():
        if scen not in SCENARIO_IDS:
            raise StudyError(f"--scenario {scen!r}: valid: {list(SCENARIO_IDS)}")
    if args.timesteps is not None and args.timesteps < 1:
        raise StudyError(f"--timesteps {args.timesteps}: must be >= 1")
    if args.heartbeat < 1:
        raise StudyError(f"--heartbeat {args.heartbeat}: must be >= 1 (seconds)")
    if args.threads < 1:
        raise StudyError(f"--threads {args.threads}: must be >= 1")
    for item in args.set:
        if "=" not in item:
            raise StudyError(f"--set {item!r}: expected KEY=VALUE")
    grid = {
        "algos": list(dict.fromkeys(args.algo)),
        "envs": list(dict.fromkeys(args.env)),
        "seeds": parse_seeds(args.seeds),
        "timesteps": args.timesteps,
        "episodes": args.episodes,
        "scenarios": list(args.scenario or SCENARIO_IDS),
        "sets": list(args.set),
    }
    check_cells(grid, args.runs_dir, args.threads)
    return grid


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    from agents.evaluation.episodes import SEED_RANGE

    p = OneLineParser(prog="python -m agents.study", description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="work on a study's cells until none is left")
    run.add_argument("--study", required=True, help="study name")
    run.add_argument("--algo", nargs="+", required=True, help="algorithm(s)")
    run.add_argument("--env", nargs="+", default=["CPRD-v0"], help="training env id(s) (default CPRD-v0)")
    run.add_argument("--seeds", default="0-4", help=f"training seeds: 0-4, 0,2,5; at most {MAX_SEEDS} (default 0-4)")
    run.add_argument("--timesteps", type=int, default=None, help="env steps per cell (default: the config's)")
    run.add_argument(
        "--episodes", type=int_in(1, SEED_RANGE), default=10, help="evaluation episodes per scenario (default 10)"
    )
    run.add_argument("--scenario", nargs="+", default=None, help="evaluation scenarios (default: all)")
    run.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="config override for train.py")
    run.add_argument("--storage", default=DEFAULT_STORAGE, help=f"Optuna RDB URL (default {DEFAULT_STORAGE})")
    run.add_argument("--runs-dir", type=Path, default=Path("runs"), help="parent of run folders (default runs)")
    run.add_argument("--threads", type=int, default=1, help="torch threads per worker (default 1)")
    run.add_argument("--heartbeat", type=int, default=30, help="heartbeat period [s]; stale after 3x (default 30)")
    rep = sub.add_parser("report", help="write study.md, per_seed.csv and plots")
    rep.add_argument("--study", required=True, help="study name")
    rep.add_argument("--storage", default=DEFAULT_STORAGE, help=f"Optuna RDB URL (default {DEFAULT_STORAGE})")
    rep.add_argument("--out", type=Path, required=True, help="output folder")
    return p.parse_args(argv)


def quiet_stops() -> None:
    """No traceback in Optuna's log for a trial that a signal stopped (the command says so in one line)."""
    import logging

    class NoStopTraceback(logging.Filter):
        def filter(self, record: logging.LogRecord) -> bool:
            return not (record.exc_info and isinstance(record.exc_info[1], Stopped))

    logger = logging.getLogger("optuna.study._optimize")  # where Optuna logs a failed trial
    if not any(type(f).__name__ == "NoStopTraceback" for f in logger.filters):
        logger.addFilter(NoStopTraceback())


def storage_errors() -> tuple[type[BaseException], ...]:
    """The errors of a storage that cannot be read or written (e.g. a read-only database file)."""
    import optuna
    import sqlalchemy.exc

    return (optuna.exceptions.StorageInternalError, sqlalchemy.exc.SQLAlchemyError)


def storage_message(url: str, exc: BaseException) -> str:
    first = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
    return f"--storage {masked(url)}: cannot be used ({first})"


def open_study(args: argparse.Namespace):
    """The study of ``run`` (created if new) or of ``report`` (which creates nothing); :class:`StudyError`."""
    if args.command == "run":
        grid = validate(args)
        storage = open_storage(args.storage, heartbeat=args.heartbeat)
        return load_grid_study(storage, args.study, grid)
    try:
        check_output("--out", args.out, folder=True)
    except ValueError as exc:
        raise StudyError(str(exc)) from None
    storage = open_storage(args.storage, create=False)
    return load_grid_study(storage, args.study, None)


@command("agents.study")
def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    quiet_stops()
    try:
        study, grid = open_study(args)
        return run_or_report(args, study, grid)
    except StudyError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except storage_errors() as exc:
        print(f"error: {storage_message(args.storage, exc)}", file=sys.stderr)
        return 2


def run_or_report(args: argparse.Namespace, study, grid: dict[str, Any]) -> int:
    if args.command == "run":
        t0 = time.time()
        did = run_worker(study, grid, args.runs_dir, args.threads, poll=min(5.0, float(args.heartbeat)))
        print(f"[study {args.study}] no cell left: this worker did {did} cell(s) in {time.time() - t0:.0f} s")
        given_up = given_up_cells(study, grid)
        if given_up:
            cells = ", ".join("/".join(map(str, c)) for c in sorted(given_up))
            print(f"error: cell(s) failed {1 + MAX_RETRY} times and were given up: {cells}", file=sys.stderr)
            return 1
        return 0
    try:
        info = write_report(study, grid, masked(args.storage), args.out)
    except OSError as exc:
        raise StudyError(f"--out {args.out}: {exc.strerror or exc}") from None
    print(
        f"wrote {args.out / 'study.md'}: {len(info['kept'])}/{len(cells_of(grid))} cells, "
        f"{len(info['duplicates'])} duplicate(s) discarded"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
