"""The leaderboard's tracks and table layout, defined once: what ``agents.leaderboard`` runs and reports and
what its documentation states (``docs/leaderboard/protocol.md``; a test keeps the two equal)."""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs" / "leaderboard"
RESULTS_CSV = DOCS / "results.csv"
CURVES_CSV = DOCS / "curves.csv"
CLASSICAL_CSV = DOCS / "classical.csv"
MODELS_DIR = DOCS / "models"
CONFIG_DIR = "configs/leaderboard"  # relative to the repository root, so that every machine's grid is equal
DEFAULT_STORAGE = "sqlite:///runs/leaderboard.db"
CACHE_DIR = Path("runs") / "leaderboard"
MAX_COMMITTED_MODEL = 1_500_000  # bytes: a kept model larger than this stays in its run folder (sha256 recorded)


@dataclass(frozen=True)
class Track:
    """One leaderboard track.

    :param name: the track's name (``--track``).
    :param train_id: the registered id every cell trains on (it carries the formulation).
    :param timesteps: env steps per cell, the same for every algorithm.
    :param eval_ids: the registered ids a cell is scored on, one per benchmark scenario, in the benchmark's
        order (each has the training id's formulation; the benchmark runs its scenario with it).
    :param summary: one line for the documentation.
    :param tuned: the track's tuned rows beside :data:`ALGOS`: each a hyperparameter file
        ``configs/leaderboard/<row>.yaml`` tuned with ``agents.tune`` for this track, its algorithm the name's
        part before ``-`` (:func:`row_algorithm`).
    """

    name: str
    train_id: str
    timesteps: int
    eval_ids: tuple[str, ...]
    summary: str
    tuned: tuple[str, ...] = ()

    @property
    def rows(self) -> tuple[str, ...]:
        """The learned rows the track's grid runs: the four algorithms' files, then its tuned ones."""
        return ALGOS + self.tuned


def row_algorithm(row: str) -> str:
    """The algorithm of a leaderboard row: ``ppo-tuned`` -> ``ppo`` (a row is its hyperparameter file's name)."""
    return row.split("-", 1)[0]


def _tracks() -> dict[str, Track]:
    from cprd_gym.task.formulation import TASK_IDS
    from cprd_gym.task.scenarios import ENV_IDS

    return {
        "structured": Track(
            "structured",
            "CPRD-Mix-v1",
            150_000,  # configs/sac.yaml's n_timesteps (a test keeps them equal)
            tuple(TASK_IDS),
            "the default formulation: the action sets the gain of a guarded integral loop on top of PD + u^o, "
            "every 50 ms, observation errors_context",
        ),
        "raw": Track(
            "raw",
            "CPRD-Raw-Mix-v1",
            150_000,  # the structured track's: the same number of gradient updates per cell
            tuple(ENV_IDS),
            "the scenario ids' own formulation: a Cartesian residual on the PD's reference every 10 ms, "
            "the full observation",
            tuned=("ppo-tuned",),
        ),
    }


TRACKS: dict[str, Track] = _tracks()
ALGOS = ("sac", "td3", "tqc", "ppo")
SEEDS = (0, 1, 2, 3, 4)  # the protocol's training seeds
EPISODES = 50  # evaluation episodes per scenario


def seed0() -> int:
    """The first evaluation seed: the benchmark's test seeds."""
    from agents.evaluation.episodes import TEST_SEED0

    return TEST_SEED0


COLUMNS = (
    "track", "algo", "seed", "train_env", "timesteps", "task", "scenario", "episodes", "seed0",
    "rmse_mm", "rmse_vs_pd", "rmse_vs_one", "rmse_vs_oracle", "saturation_pct", "slack_pct", "failures",
    "train_seconds", "eval_seconds", "threads", "host", "machine", "date", "code", "model", "model_sha256",
    "source", "command",
)  # fmt: skip
KEY = ("track", "algo", "seed", "timesteps", "episodes", "seed0", "task")
CURVE_COLUMNS = ("track", "algo", "seed", "timesteps", "step", "rmse_vs_pd", "member_score")
CLASSICAL_COLUMNS = ("scenario", "role", "controller", "episodes", "seed0", "rmse_mm", "rmse_vs_pd", "failures")
CLASSICAL_ROLES = ("PD", "PD+FF", "one tuning", "oracle")


def read_csv(path: Path) -> list[dict[str, str]]:
    if not Path(path).is_file():
        return []
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def write_csv(path: Path, columns: tuple[str, ...], rows: list[dict[str, Any]]) -> None:
    from agents.training.persist import atomic_write

    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=columns, lineterminator="\n", extrasaction="ignore")
    writer.writeheader()
    writer.writerows(rows)
    atomic_write(Path(path), buf.getvalue())


def complete_cells(rows: list[dict[str, str]], track: Track, timesteps: int, episodes: int) -> set[tuple[str, int]]:
    """The (algo, seed) cells of ``track`` run by the leaderboard at ``timesteps`` and ``episodes`` on the test
    seeds whose rows cover every evaluation id."""
    tasks: dict[tuple[str, int], set[str]] = {}
    for r in rows:
        if (r["track"], r["source"], r["timesteps"], r["episodes"], r["seed0"]) == (
            track.name, "leaderboard run", str(timesteps), str(episodes), str(seed0())
        ):  # fmt: skip
            tasks.setdefault((r["algo"], int(r["seed"])), set()).add(r["task"])
    return {cell for cell, got in tasks.items() if got >= set(track.eval_ids)}
