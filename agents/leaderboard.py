"""The leaderboard: standard algorithms on two tracks, five training seeds each, beside the classical rows.

``python -m agents.leaderboard run --track structured|raw [--algos ...] [--seeds 0-4] [--storage URL]`` trains
and evaluates the track's cells (algorithm x training seed) on the study machinery of :mod:`agents.study`
(Optuna RDB storage: SQLite by default, PostgreSQL for several machines; a killed worker's cell is redone,
a finished one is never lost, a done one is not run again). ``python -m agents.leaderboard report`` merges the
storage's finished cells into ``docs/leaderboard/results.csv`` and regenerates ``docs/leaderboard/leaderboard.md``
and its plots from the CSV files alone (a fresh clone reports without rerunning). ``evaluate`` scores one saved
model as a cell (``run --reevaluate`` does so for every kept model of a track), and ``submit`` adds an
outside result (a CSV of the same columns, or five model zips), checked against the protocol
(``docs/leaderboard/protocol.md``).

The tracks (:data:`TRACKS`) are defined here and nowhere else: the training id, the step budget (the same for
every algorithm of the track) and the evaluation ids. Every cell is evaluated on the benchmark's test seeds
(:data:`agents.evaluation.episodes.TEST_SEED0` + i, :data:`EPISODES` per scenario) against the classical rows scored on
the same episodes (computed once per machine and kept under ``runs/leaderboard/``).
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import json
import math
import os
import platform
import shlex
import socket
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from agents.evaluation.tracks import (  # noqa: F401 - re-exported: the command's names
    ALGOS,
    CACHE_DIR,
    CLASSICAL_COLUMNS,
    CLASSICAL_CSV,
    CLASSICAL_ROLES,
    COLUMNS,
    CONFIG_DIR,
    CURVE_COLUMNS,
    CURVES_CSV,
    DEFAULT_STORAGE,
    DOCS,
    EPISODES,
    KEY,
    MAX_COMMITTED_MODEL,
    MODELS_DIR,
    RESULTS_CSV,
    ROOT,
    SEEDS,
    TRACKS,
    Track,
    complete_cells,
    read_csv,
    row_algorithm,
    seed0,
    write_csv,
)


class LeaderboardError(ValueError):
    """Bad input: one line, exit 2, before any work or any file."""


# ---------------------------------------------------------------------------------------------------------------------
# Evaluation of one model


def classical_digest() -> str:
    """A digest of what the classical rows depend on: the gains, the classical controllers and the env."""
    digest = hashlib.sha256()
    for part in [ROOT / "configs" / "classical_gains.yaml", *sorted((ROOT / "agents" / "control").glob("*.py")),
                 *sorted((ROOT / "cprd_gym").rglob("*.py"))]:  # fmt: skip
        digest.update(part.read_bytes())
    return digest.hexdigest()[:12]


def classical_records(episodes: int, first_seed: int, cache_dir: Path = CACHE_DIR) -> list[dict]:
    """The classical ladder's episode records on the evaluation episodes, computed once and cached."""
    from agents.evaluation.episodes import SCENARIO_IDS, default_controllers, run_benchmark
    from agents.training.persist import atomic_write

    path = Path(cache_dir) / f"classical_{first_seed}_{episodes}_{classical_digest()}.json"
    if path.is_file():
        return json.loads(path.read_text())
    records, _ = run_benchmark(default_controllers(), episodes, SCENARIO_IDS, seed0=first_seed,
                               make_plots=False, with_randomization=False)  # fmt: skip
    for r in records:
        r.pop("trace", None)
    atomic_write(path, json.dumps(records))
    return records


def classical_rows(records: list[dict]) -> list[dict]:
    """The four classical rows per scenario (PD, PD+FF, the one-tuning controller, the oracle)."""
    from agents.control.ladder import label, load_gains
    from agents.evaluation import report
    from agents.evaluation.episodes import SCENARIO_IDS

    gains = load_gains()
    rows = report.summarise(records, SCENARIO_IDS)
    by = {(r["scenario"], r["controller"]): r for r in rows}
    one = label(gains["one_tuning_best"]["kind"], gains["one_tuning_best"]["gain"])
    first = min(e["seed"] for e in records)
    out = []
    for scen in SCENARIO_IDS:
        oracle = gains["oracle"].get(scen)  # none for a scenario the gain sweep has not seen
        names = ("PD", "PD+FF", one, label(oracle["kind"], oracle["gain"]) if oracle else None)
        for role, name in zip(CLASSICAL_ROLES, names, strict=True):
            r = by.get((scen, name))
            if r is None:
                continue
            out.append({"scenario": scen, "role": role, "controller": name, "episodes": r["episodes"],
                        "seed0": first, "rmse_mm": r["rmse_mm"], "rmse_vs_pd": r["rmse_vs_pd"],
                        "failures": int(round(r["failed"] * r["episodes"]))})  # fmt: skip
    return out


def check_formulation(env_kwargs: dict[str, Any], track: Track, where: str) -> None:
    """A model's carried formulation must be its track's (the training id's registered one)."""
    from agents.training.persist import TASK_KEYS
    from cprd_gym.envs.registration import registered_formulation
    from cprd_gym.task.config import TaskConfig

    want = TaskConfig.from_kwargs(registered_formulation(track.train_id))
    got = TaskConfig.from_kwargs({k: v for k, v in env_kwargs.items() if k in TaskConfig.names()})
    keys = [k for k in TASK_KEYS if k in TaskConfig.names() and getattr(want, k) is not None]  # None: per scenario
    diff = [k for k in keys if getattr(want, k) != getattr(got, k)]
    if diff:
        raise LeaderboardError(f"{where}: not the {track.name} track's formulation ({track.train_id}): {diff} differ")


def evaluate_model(model_path: Path, track: Track, episodes: int = EPISODES, first_seed: int | None = None,
                   cache_dir: Path = CACHE_DIR) -> dict[str, dict]:  # fmt: skip
    """A saved model's figures per evaluation id of ``track``: mean RMSE over the episodes, its ratios to PD,
    to the one-tuning controller and to the oracle on the same episodes, saturation, slack, failures."""
    from agents.evaluation import report
    from agents.evaluation.episodes import SCENARIO_IDS, load_model, run_episode
    from cprd_gym.task.formulation import benchmark_scenario

    first_seed = seed0() if first_seed is None else first_seed
    agent = load_model(model_path)
    check_formulation(agent.env_kwargs, track, f"model {model_path}")
    classical = classical_records(episodes, first_seed, cache_dir)
    bars = {(r["scenario"], r["role"]): r["rmse_vs_pd"] for r in classical_rows(classical)}
    records = list(classical)
    for scen in SCENARIO_IDS:
        records += [run_episode(scen, agent, first_seed + i) for i in range(episodes)]
    rows = report.summarise(records, SCENARIO_IDS)
    tasks = {benchmark_scenario(t): t for t in track.eval_ids}
    out = {}
    for row in rows:
        if row["controller"] != agent.name:
            continue
        out[tasks[row["scenario"]]] = {
            "scenario": row["scenario"],
            "rmse_mm": float(row["rmse_mm"]),
            "rmse_vs_pd": float(row["rmse_vs_pd"]),
            "rmse_vs_one": float(row["rmse_vs_pd"]) / bars.get((row["scenario"], "one tuning"), math.nan),
            "rmse_vs_oracle": float(row["rmse_vs_pd"]) / bars.get((row["scenario"], "oracle"), math.nan),
            "saturation_pct": float(row["saturation_pct"]),
            "slack_pct": float(row["slack_pct"]),
            "failures": int(round(row["failed"] * row["episodes"])),
            "episodes": int(row["episodes"]),
        }
    return out


# ---------------------------------------------------------------------------------------------------------------------
# Cells on the study machinery


def machine() -> str:
    """The machine a figure was measured on: cores and the compiled kernel's host CPU."""
    try:
        from llvmlite import binding

        cpu = binding.get_host_cpu_name()
    except Exception:  # noqa: BLE001 - the core count stands alone
        cpu = platform.machine()
    return f"{os.cpu_count()} cores, {cpu}"


def code_version() -> str:
    """The repository's commit (``+dirty`` when the work tree differs from it outside ``docs/leaderboard``, where
    ``report`` writes the leaderboard's own results), or ``unknown`` outside git."""
    try:
        head = subprocess.run(["git", "rev-parse", "--short=12", "HEAD"], cwd=ROOT, capture_output=True, text=True,
                              check=True).stdout.strip()  # fmt: skip
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "--", ".",
                                ":(exclude)docs/leaderboard"], cwd=ROOT, capture_output=True, text=True,
                               check=True).stdout.strip()  # fmt: skip
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return head + ("+dirty" if dirty else "")


def study_name(track: Track, algo: str, seed: int, timesteps: int, episodes: int) -> str:
    """One study per cell, so that any subset of algorithms and seeds can be run without a grid conflict."""
    off = "" if (timesteps, episodes) == (track.timesteps, EPISODES) else f"-{timesteps}steps-{episodes}ep"
    return f"leaderboard-{track.name}-{algo}-seed{seed}{off}"


def cell_grid(track: Track, row: str, seed: int, timesteps: int, episodes: int) -> dict[str, Any]:
    """The study grid of one cell (stored with the study; a changed config file is a grid conflict). A tuned
    row (``ppo-tuned``) trains its algorithm with its own file and names the row in the grid."""
    config_file = f"{CONFIG_DIR}/{row}.yaml"
    config = (ROOT / config_file).read_bytes()
    algo = row_algorithm(row)
    grid = {
        "algos": [algo], "envs": [track.train_id], "seeds": [seed], "timesteps": timesteps, "episodes": episodes,
        "scenarios": list(track.eval_ids), "sets": [], "config_dir": CONFIG_DIR,
        "config_sha256": hashlib.sha256(config).hexdigest(), "track": track.name, "seed0": seed0(),
    }  # fmt: skip
    if row != algo:
        grid |= {"row": row, "config_file": config_file}
    return grid


def grid_row(grid: dict[str, Any]) -> str:
    """The leaderboard row of a cell's grid: its tuned row's name, else its algorithm."""
    return grid.get("row", grid["algos"][0])


def cell_command(grid: dict[str, Any], threads: int) -> str:
    """The exact commands that reproduce a cell: its training, then its evaluation."""
    from agents.study import train_argv

    algo, env_id, seed, row = grid["algos"][0], grid["envs"][0], grid["seeds"][0], grid_row(grid)
    log_dir = "runs/leaderboard" + ("" if row == algo else f"/{row}")  # its own folder: the run names its algorithm
    train = ["python", "train.py", *train_argv((algo, env_id, seed), grid, Path(log_dir), threads)]
    train = [a.replace(f"{ROOT}/", "") for a in train if a != "--no-progress"]
    model = f"{log_dir}/{env_id}__{algo}__{seed}__*/best/best_model.zip"
    evaluate = ["python", "-m", "agents.leaderboard", "evaluate", "--track", grid["track"], "--algo", row,
                "--seed", str(seed), "--episodes", str(grid["episodes"])]  # fmt: skip
    return f"{shlex.join(train)} && {shlex.join(evaluate)} --model {model}"


def read_curve(run_dir: Path) -> list[list[float]]:
    """The run's evaluation curve: [step, RMSE / PD, member score] per periodic evaluation."""
    from agents.training.callbacks import member_score

    path = run_dir / "eval" / "tracking.csv"
    if not path.is_file():
        return []
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    out = []
    for r in rows:
        members = [float(v) for k, v in r.items() if k.startswith("vs_base:")]
        out.append([int(r["timesteps"]), float(r["rmse_vs_pd"]), member_score(members) if members else math.nan])
    return out


def keep_model(model_path: Path, track: Track, algo: str, seed: int, timesteps: int) -> str:
    """Copy a cell's kept model under ``docs/leaderboard/models/`` when it is small enough to commit; the
    path recorded for it (relative to the repository root when kept there)."""
    from agents.training.persist import atomic_write

    data = model_path.read_bytes()
    if len(data) > MAX_COMMITTED_MODEL or timesteps != track.timesteps:
        return str(model_path)
    target = MODELS_DIR / track.name / f"{algo}_seed{seed}.zip"
    atomic_write(target, data)
    return str(target.relative_to(ROOT))


def make_cell_evaluation(track: Track, threads: int, cache_dir: Path = CACHE_DIR):
    """The study's per-cell evaluation hook: the cell's figures plus what the results table records (the code
    version is the worker's, read when the hook is made: the code it runs)."""
    code = code_version()

    def evaluate(run_dir: Path, grid: dict[str, Any], trial) -> tuple[str, dict[str, dict]]:
        t0 = time.time()
        best = run_dir / "best" / "best_model.zip"
        model_path = best if best.is_file() else run_dir / "final_model.zip"
        figures = evaluate_model(model_path, track, grid["episodes"], grid["seed0"], cache_dir)
        algo, seed = grid_row(grid), grid["seeds"][0]
        trial.set_user_attr("eval_seconds", round(time.time() - t0, 1))
        trial.set_user_attr("model_sha256", hashlib.sha256(model_path.read_bytes()).hexdigest())
        trial.set_user_attr("kept_model", keep_model(model_path, track, algo, seed, grid["timesteps"]))
        trial.set_user_attr("curve", read_curve(run_dir))
        trial.set_user_attr("machine", machine())
        trial.set_user_attr("code", code)
        trial.set_user_attr("threads", threads)
        trial.set_user_attr("command", cell_command(grid, threads))
        trial.set_user_attr("date", time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()))
        return str(model_path.relative_to(run_dir)), figures

    return evaluate


def open_cell(storage, track: Track, algo: str, seed: int, timesteps: int, episodes: int, create: bool):
    """The cell's study and grid (``None`` when ``create`` is false and the study does not exist)."""
    from agents.study import StudyError, load_grid_study

    grid = cell_grid(track, algo, seed, timesteps, episodes)
    name = study_name(track, algo, seed, timesteps, episodes)
    if not create:
        try:
            return load_grid_study(storage, name, None)
        except StudyError:
            return None
    return load_grid_study(storage, name, grid)


def recorded_cells(results: Path, track: Track, timesteps: int, episodes: int) -> set[tuple[str, int]]:
    """The cells of ``track`` complete in the results table (a fresh storage on another machine then runs only
    the cells the table lacks)."""
    return complete_cells(read_csv(results), track, timesteps, episodes)


def run_cells(args: argparse.Namespace) -> int:
    """Work on the track's cells (in order: algorithm, then seed) until each is complete or given up."""
    import optuna

    from agents.study import cell_states, check_cells, given_up_cells, open_storage, run_worker

    track = TRACKS[args.track]
    have = recorded_cells(args.results, track, args.timesteps, args.episodes)
    cells = [(a, s) for a in args.algos for s in args.seeds if (a, s) not in have]
    if have & {(a, s) for a in args.algos for s in args.seeds}:
        print(f"[leaderboard {track.name}] {len(args.algos) * len(args.seeds) - len(cells)} cell(s) already in "
              f"{args.results}: not run again", flush=True)  # fmt: skip
    for algo in args.algos:  # train.py's own checks, before any study is made
        check_cells(cell_grid(track, algo, args.seeds[0], args.timesteps, args.episodes), args.runs_dir, args.threads)
    storage = open_storage(args.storage, heartbeat=args.heartbeat)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    evaluate = make_cell_evaluation(track, args.threads)
    t0, did, note = time.time(), 0, False
    while True:
        pending = []
        for algo, seed in cells:
            study, grid = open_cell(storage, track, algo, seed, args.timesteps, args.episodes, create=True)
            n = run_worker(study, grid, args.runs_dir, args.threads, poll=5.0, evaluate=evaluate, wait=False)
            did += n
            done, _ = cell_states(study, grid)
            if not done and not given_up_cells(study, grid):
                pending.append((algo, seed))
        if not pending:
            break
        if not note:
            print(f"[leaderboard {track.name}] {len(pending)} cell(s) running elsewhere; waiting", flush=True)
            note = True
        time.sleep(min(5.0, float(args.heartbeat)))
    print(f"[leaderboard {track.name}] no cell left: this worker did {did} cell(s) in {time.time() - t0:.0f} s")
    return 0


# ---------------------------------------------------------------------------------------------------------------------
# The results table


def fmt(value: Any) -> str:
    """A CSV cell: floats with 6 significant digits (what the report reads back)."""
    if isinstance(value, float):
        return "nan" if math.isnan(value) else f"{value:.6g}"
    return str(value)


def cell_rows(track: Track, algo: str, seed: int, timesteps: int, figures: dict[str, dict], meta: dict) -> list[dict]:
    """The results table's rows of one cell: one per evaluation id."""
    rows = []
    for task in track.eval_ids:
        fig = figures[task]
        row = {"track": track.name, "algo": algo, "seed": seed, "train_env": track.train_id, "timesteps": timesteps,
               "task": task, "seed0": meta["seed0"], **{k: fig[k] for k in fig}}  # fmt: skip
        row.update({k: meta.get(k, "") for k in COLUMNS if k not in row})
        rows.append({k: fmt(v) for k, v in row.items()})
    return rows


def storage_rows(storage) -> tuple[list[dict], list[dict]]:
    """The results rows and curve rows of every complete leaderboard cell in ``storage``."""
    import optuna

    from agents.study import collect

    rows, curves = [], []
    for summary in optuna.get_all_study_summaries(storage):
        if not summary.study_name.startswith("leaderboard-"):
            continue
        study = optuna.load_study(study_name=summary.study_name, storage=storage)
        grid = study.user_attrs.get("cprd_grid")
        if not grid or grid.get("track") not in TRACKS:
            continue
        track, algo = TRACKS[grid["track"]], grid_row(grid)
        for (_algo, _env, seed), t in collect(study, grid)["kept"].items():
            a = t.user_attrs
            meta = {"seed0": grid["seed0"], "train_seconds": a.get("train_seconds", ""), "host": a.get("host", ""),
                    "eval_seconds": a.get("eval_seconds", ""), "threads": a.get("threads", ""),
                    "machine": a.get("machine", ""), "date": a.get("date", ""), "code": a.get("code", ""),
                    "model": a.get("kept_model", ""), "model_sha256": a.get("model_sha256", ""),
                    "source": "leaderboard run", "command": a.get("command", "")}  # fmt: skip
            rows += cell_rows(track, algo, seed, grid["timesteps"], a["figures"], meta)
            for step, ratio, score in a.get("curve", []):
                curves.append({"track": track.name, "algo": algo, "seed": seed, "timesteps": grid["timesteps"],
                               "step": step, "rmse_vs_pd": fmt(ratio), "member_score": fmt(score)})  # fmt: skip
    return rows, curves


def merge(path: Path, columns: tuple[str, ...], key: tuple[str, ...], new: list[dict]) -> int:
    """Upsert ``new`` rows into the CSV at ``path`` by ``key`` (atomic); the number of rows added or changed."""
    old = read_csv(path)
    table = {tuple(r[k] for k in key): r for r in old}
    changed = 0
    for r in new:
        r = {c: str(r.get(c, "")) for c in columns}
        k = tuple(r[c] for c in key)
        changed += table.get(k) != r
        table[k] = r
    if changed or not path.is_file():
        order = {t: i for i, t in enumerate(TRACKS)}
        rows = sorted(table.values(), key=lambda r: (order.get(r.get("track"), 9), *(r.get(c, "") for c in key[1:])))
        write_csv(path, columns, rows)
    return changed


def export(storage_url: str, results: Path = RESULTS_CSV, curves: Path = CURVES_CSV, classical: Path = CLASSICAL_CSV,
           cache_dir: Path = CACHE_DIR) -> int:  # fmt: skip
    """Merge the storage's complete cells (and the cached classical rows) into the CSV files."""
    from agents.study import open_storage

    storage = open_storage(storage_url)
    rows, curve_rows = storage_rows(storage)
    n = merge(results, COLUMNS, KEY, rows)
    merge(curves, CURVE_COLUMNS, ("track", "algo", "seed", "timesteps", "step"), curve_rows)
    export_classical(classical, cache_dir)
    return n


def export_classical(path: Path = CLASSICAL_CSV, cache_dir: Path = CACHE_DIR) -> None:
    """``classical.csv``: the classical rows of every evaluation-episode set cached for the current gains and
    code (left as it is when there is none)."""
    rows = []
    for cache in sorted(Path(cache_dir).glob(f"classical_*_{classical_digest()}.json")):
        rows += [{k: fmt(v) for k, v in r.items()} for r in classical_rows(json.loads(cache.read_text()))]
    if rows:
        write_csv(path, CLASSICAL_COLUMNS, rows)


# ---------------------------------------------------------------------------------------------------------------------
# Outside results and re-evaluation


def check_protocol(rows: list[dict], track: Track, where: str) -> None:
    """An outside result must be the protocol's: the track's training id and budget, the five seeds, every
    evaluation id, the evaluation episodes and seeds."""
    for c in COLUMNS:
        if rows and c not in rows[0]:
            raise LeaderboardError(f"{where}: missing column {c!r} (the columns are those of {RESULTS_CSV.name})")
    want = {
        "track": track.name, "train_env": track.train_id, "timesteps": str(track.timesteps),
        "episodes": str(EPISODES), "seed0": str(seed0()),
    }  # fmt: skip
    for r in rows:
        for k, v in want.items():
            if str(r[k]) != v:
                raise LeaderboardError(f"{where}: {k} must be {v} (the protocol's), got {r[k]!r}")
    for algo in {r["algo"] for r in rows}:
        mine = [r for r in rows if r["algo"] == algo]
        seeds = sorted({int(r["seed"]) for r in mine})
        if seeds != list(SEEDS):
            raise LeaderboardError(f"{where}: {algo}: training seeds must be {list(SEEDS)}, got {seeds}")
        for s in SEEDS:
            tasks = sorted(r["task"] for r in mine if int(r["seed"]) == s)
            if tasks != sorted(track.eval_ids):
                raise LeaderboardError(f"{where}: {algo} seed {s}: needs one row per id of {list(track.eval_ids)}")
    if not rows:
        raise LeaderboardError(f"{where}: no rows")


def model_timesteps(path: Path) -> int:
    """The step count a saved SB3 model was trained for."""
    import zipfile

    with zipfile.ZipFile(path) as z:
        return int(json.loads(z.read("data"))["num_timesteps"])


def model_rows(track: Track, name: str, models: dict[int, Path], episodes: int, source: str,
               cache_dir: Path = CACHE_DIR, threads: int = 1) -> list[dict]:  # fmt: skip
    """Evaluate one model per training seed; the results rows (the budget read from each zip,
    :func:`recorded_budget`)."""
    rows = []
    for seed, path in sorted(models.items()):
        t0 = time.time()
        figures = evaluate_model(path, track, episodes, seed0(), cache_dir)
        meta = {"seed0": seed0(), "eval_seconds": round(time.time() - t0, 1), "threads": threads,
                "host": socket.gethostname(), "machine": machine(), "date": time.strftime("%Y-%m-%d %H:%M UTC"),
                "code": code_version(), "model": str(path), "source": source,
                "model_sha256": hashlib.sha256(Path(path).read_bytes()).hexdigest()}  # fmt: skip
        rows += cell_rows(track, name, seed, recorded_budget(track, model_timesteps(path)), figures, meta)
    return rows


def recorded_budget(track: Track, steps: int) -> int:
    """The step count a model's rows record: the track's budget when the model is within the protocol's
    allowance of it (a last batch or rollout may overrun by at most 1 %), else the model's own."""
    return track.timesteps if track.timesteps <= steps <= 1.01 * track.timesteps else steps


def submit(args: argparse.Namespace) -> int:
    """Add an outside result (a CSV of the results' columns, or one model zip per protocol seed)."""
    track = TRACKS[args.track]
    if args.csv is not None:
        rows = read_csv(args.csv)
        check_protocol(rows, track, f"--csv {args.csv}")
        check_name_free({r["algo"] for r in rows}, args.results, f"--csv {args.csv}")
        rows = [{**r, "source": "submitted"} for r in rows]
    else:
        check_name_free({args.name}, args.results, "--name")
        models = parse_models(args.model, track)
        rows = model_rows(track, args.name, models, EPISODES, "submitted")
        check_protocol(rows, track, "--model")
    n = merge(args.results, COLUMNS, KEY, rows)
    print(f"{args.results}: {n} row(s) added or changed; run `python -m agents.leaderboard report` to redraw")
    return 0


def check_name_free(names: set[str], results: Path, where: str) -> None:
    """An outside result may not take a name of the leaderboard's own rows (every track's, run or not)."""
    own = {row for t in TRACKS.values() for row in t.rows}
    own |= {r["algo"] for r in read_csv(results) if r["source"] != "submitted"}
    if names & own:
        raise LeaderboardError(f"{where}: algo name(s) {sorted(names & own)} are the leaderboard's own rows")


def parse_models(specs: list[str], track: Track) -> dict[int, Path]:
    """``SEED=PATH`` per protocol seed, each file a model trained for the track's budget (checked up front)."""
    models: dict[int, Path] = {}
    for spec in specs:
        seed, sep, path = spec.partition("=")
        if not sep or not seed.isdigit():
            raise LeaderboardError(f"--model {spec!r}: expected SEED=PATH (e.g. 0=runs/x/best/best_model.zip)")
        if not Path(path).is_file():
            raise LeaderboardError(f"--model {spec!r}: no such file")
        models[int(seed)] = Path(path)
    if sorted(models) != list(SEEDS):
        raise LeaderboardError(f"--model: one model per training seed {list(SEEDS)} is needed, got {sorted(models)}")
    for seed, path in models.items():
        steps = model_timesteps(path)
        if recorded_budget(track, steps) != track.timesteps:
            raise LeaderboardError(f"--model {seed}={path}: trained for {steps} steps; the {track.name} track's "
                                   f"budget is {track.timesteps} (at most 1 % more)")  # fmt: skip
    return models


def reevaluate(args: argparse.Namespace) -> int:
    """Score the kept model of every cell of the results table again (e.g. with another episode count),
    keeping each cell's training record; the new rows are merged into the table."""
    track = TRACKS[args.track]
    old = [r for r in read_csv(args.results) if r["track"] == track.name and r["source"] == "leaderboard run"
           and r["algo"] in args.algos and int(r["seed"]) in args.seeds]  # fmt: skip
    cells = {(r["algo"], int(r["seed"]), r["timesteps"]): r for r in old}
    rows = []
    for (algo, seed, steps), r in sorted(cells.items()):
        path = ROOT / r["model"] if not Path(r["model"]).is_absolute() else Path(r["model"])
        if not path.is_file():
            print(f"warning: {algo} seed {seed}: model {r['model']} is not on this machine; skipped", file=sys.stderr)
            continue
        t0 = time.time()
        figures = evaluate_model(path, track, args.episodes, seed0())
        meta = {**r, "eval_seconds": round(time.time() - t0, 1), "date": time.strftime("%Y-%m-%d %H:%M UTC")}
        rows += cell_rows(track, algo, seed, int(steps), figures, meta)
        print(f"[leaderboard {track.name}] {algo} seed {seed}: re-evaluated on {args.episodes} episode(s)", flush=True)
    merge(args.results, COLUMNS, KEY, rows)
    return 0


def evaluate_one(args: argparse.Namespace) -> int:
    """``evaluate``: one saved model scored as a cell; its rows printed (``--out`` writes them to a CSV)."""
    track = TRACKS[args.track]
    path = Path(args.model[0])
    if not path.is_file():
        raise LeaderboardError(f"--model {path}: no such file")
    rows = model_rows(track, args.algo, {args.seed: path}, args.episodes, "evaluate")
    if args.out is not None:  # merged: one file gathers the five seeds' evaluations for `submit --csv`
        merge(args.out, COLUMNS, KEY, rows)
    for r in rows:
        print(f"{r['task']}: RMSE {r['rmse_mm']} mm, RMSE/PD {r['rmse_vs_pd']}, RMSE/one tuning {r['rmse_vs_one']}, "
              f"RMSE/oracle {r['rmse_vs_oracle']}, failures {r['failures']}/{r['episodes']}")  # fmt: skip
    return 0


# ---------------------------------------------------------------------------------------------------------------------
# Command line


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    from agents.study import parse_seeds

    p = argparse.ArgumentParser(prog="python -m agents.leaderboard", description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="train and evaluate a track's cells")
    ev = sub.add_parser("evaluate", help="score one saved model as a cell")
    sm = sub.add_parser("submit", help="add an outside result to the table")
    rep = sub.add_parser("report", help="merge finished cells into results.csv; regenerate leaderboard.md")
    st = sub.add_parser("status", help="every cell's state in the storage")
    for q in (run, ev, sm):
        q.add_argument("--track", required=True, help=f"one of {list(TRACKS)}")
    run.add_argument("--algos", nargs="+", default=None,
                     help=f"rows: algorithms or tuned files (default the track's: {' '.join(ALGOS)}, then its tuned)")
    run.add_argument("--seeds", default="0-4", help="training seeds (default 0-4, the protocol's)")
    run.add_argument("--timesteps", type=int, default=None, help="steps per cell (default: the track's budget)")
    for q in (run, ev):
        q.add_argument("--episodes", type=int, default=EPISODES, help=f"evaluation episodes (default {EPISODES})")
    run.add_argument("--reevaluate", action="store_true", help="score every kept model again; no training")
    run.add_argument("--runs-dir", type=Path, default=Path("runs/leaderboard"), help="parent of run folders")
    run.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")
    run.add_argument("--heartbeat", type=int, default=30, help="heartbeat period [s] (default 30)")
    for q in (run, rep, st):
        q.add_argument("--storage", default=DEFAULT_STORAGE, help=f"Optuna RDB URL (default {DEFAULT_STORAGE})")
    ev.add_argument("--algo", required=True, help="the row's name")
    ev.add_argument("--seed", type=int, required=True, help="the model's training seed")
    ev.add_argument("--model", nargs=1, required=True, help="saved model zip")
    ev.add_argument("--out", type=Path, default=None, help="CSV file the rows are added to (one per seed and task)")
    sm.add_argument("--name", default=None, help="the row's algorithm name (with --model)")
    sm.add_argument("--csv", type=Path, default=None, help="CSV of the results' columns")
    sm.add_argument("--model", nargs="+", default=[], metavar="SEED=PATH", help="one model zip per training seed")
    for q in (run, sm, rep, st):
        q.add_argument("--results", type=Path, default=RESULTS_CSV, help=argparse.SUPPRESS)
    rep.add_argument("--out", type=Path, default=DOCS, help="folder of leaderboard.md (default docs/leaderboard)")
    rep.add_argument("--no-storage", action="store_true", help="report from the CSV files only")
    args = p.parse_args(argv)
    try:
        if getattr(args, "track", None) is not None and args.track not in TRACKS:
            raise LeaderboardError(f"--track {args.track!r}: valid: {list(TRACKS)}")
        if args.command == "run":
            check_run_args(args, parse_seeds)
        if args.command == "evaluate" and not 1 <= args.episodes <= 1_000_000:
            raise LeaderboardError(f"--episodes {args.episodes}: must be in [1, 1000000]")
        if args.command == "submit" and (args.csv is None) == (not args.model):
            raise LeaderboardError("submit: give --csv FILE or --model SEED=PATH ... (one of them)")
        if args.command == "submit" and args.model and not args.name:
            raise LeaderboardError("submit --model: --name NAME is needed (the row's algorithm name)")
    except ValueError as exc:
        p.exit(2, f"{p.prog}: error: {exc}\n")
    return args


def check_run_args(args: argparse.Namespace, parse_seeds) -> None:
    track = TRACKS[args.track]
    args.algos = list(dict.fromkeys(args.algos or track.rows))
    for row in args.algos:
        if row not in track.rows:  # each a file of CONFIG_DIR and a known algorithm (the tests check)
            raise LeaderboardError(f"--algos {row!r}: valid on the {track.name} track: {sorted(track.rows)}")
    args.seeds = parse_seeds(args.seeds)
    args.timesteps = track.timesteps if args.timesteps is None else args.timesteps
    for name, value, lo in (("--timesteps", args.timesteps, 1), ("--episodes", args.episodes, 1),
                            ("--threads", args.threads, 1), ("--heartbeat", args.heartbeat, 1)):  # fmt: skip
        if value < lo:
            raise LeaderboardError(f"{name} {value}: must be >= {lo}")


def main(argv: list[str] | None = None) -> int:
    from agents.study import StudyError

    args = parse_args(argv)
    try:
        if args.command == "run" and args.reevaluate:
            return reevaluate(args)
        if args.command == "run":
            return run_cells(args)
        if args.command == "evaluate":
            return evaluate_one(args)
        if args.command == "submit":
            return submit(args)
        if args.command == "status":
            return status(args.storage, args.results)
        from agents.evaluation.leaderboard_report import write_report

        if not args.no_storage and storage_present(args.storage):
            n = export(args.storage, args.results)
            print(f"{args.results}: {n} row(s) added or changed from {args.storage}")
        readme = ROOT / "README.md" if args.out.resolve() == DOCS.resolve() else None
        write_report(args.results, args.out, readme, log=lambda line: print(f"[leaderboard report] {line}", flush=True))
        print(f"wrote {args.out / 'leaderboard.md'}" + (" and the leaderboard summary of README.md" if readme else ""))
        return 0
    except (LeaderboardError, StudyError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


def cell_state(storage, track: Track, algo: str, seed: int) -> str:
    """``done`` (with its date), ``running`` (its worker and start), ``waiting``, ``failed N x`` or ``-``."""
    from optuna.trial import TrialState

    from agents.study import collect

    found = open_cell(storage, track, algo, seed, track.timesteps, EPISODES, create=False)
    if found is None:
        return "-"
    study, grid = found
    kept = collect(study, grid)["kept"]
    if kept:
        t = next(iter(kept.values()))
        return f"done {t.datetime_complete:%Y-%m-%d %H:%M} ({t.user_attrs.get('seconds', 0) / 60:.0f} min)"
    trials = study.get_trials(deepcopy=False)
    failed = sum(t.state == TrialState.FAIL for t in trials)
    note = f", {failed} failed trial(s)" if failed else ""
    running = [t for t in trials if t.state == TrialState.RUNNING]
    if running:
        t = running[-1]
        return f"running on {t.user_attrs.get('worker', '?')} since {t.datetime_start:%H:%M}{note}"
    return ("waiting" if any(t.state == TrialState.WAITING for t in trials) else "not started") + note


def status(url: str, results: Path = RESULTS_CSV) -> int:
    """Print every protocol cell's state (track x algorithm x seed): in the results table, or in the storage."""
    import optuna

    from agents.study import open_storage

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    storage = open_storage(url) if storage_present(url) else None  # a missing SQLite file is not made
    done = total = 0
    for track in TRACKS.values():
        recorded = recorded_cells(results, track, track.timesteps, EPISODES)
        for algo in track.rows:
            for seed in SEEDS:
                state = cell_state(storage, track, algo, seed) if storage is not None else "-"
                if (algo, seed) in recorded and not state.startswith("done"):
                    state = f"done (in {results.name})"
                done += state.startswith("done")
                total += 1
                print(f"{track.name:10s} {algo:9s} seed {seed}: {state}")
    print(f"{done}/{total} protocol cells done")
    return 0


def storage_present(url: str) -> bool:
    """A default SQLite file that does not exist is no storage (a fresh clone reports from the CSV files)."""
    if url.startswith("sqlite:///"):
        return Path(url.removeprefix("sqlite:///")).is_file()
    return True


if __name__ == "__main__":
    sys.exit(main())
