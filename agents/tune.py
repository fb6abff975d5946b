"""Hyperparameter search with Optuna: ``python -m agents.tune --study NAME --algo sac --env CPRD-v0 --trials N
[--timesteps N] [--storage URL] --out best.yaml``.

TPE samples a configuration from the algorithm's search space (:data:`SEARCH_SPACES`), applied over the
algorithm's config (``configs/<algo>.yaml``, its ``default`` entry updated by the env's entry and
``--set``); the agent trains as ``train.py`` would (same env, model construction and seed), and an SB3
callback evaluates it every ``--timesteps / --evaluations`` steps and reports to the trial, so that the
median pruner stops a trial that is worse than the median of earlier trials at the same step.

Objective (minimised): the mean over ``--episodes`` evaluation episodes of the agent's RMSE divided by
PD's RMSE on the same episode (a failed episode counts as :data:`FAILED_EPISODE_SCORE`), at the trial's last
evaluation (at the end of training, as rl-zoo3 does: an early evaluation of a zero-initialised residual equals
PD and would hide a configuration that diverges). The tuning episodes use seeds ``2_000_000 + i``: disjoint
from the benchmark's (``3_000_000 + i``), from training (``seed + i``) and from ``train.py``'s evaluation
callback (``500_000 + seed``), so a tuned configuration is never selected on the episodes it is reported on.
On a training mixture (``CPRD-Mix-v1``) the agent trains on every member (``n_envs`` >= the number of
members) and each tuning episode runs on the member that its seed draws.

The storage works as in :mod:`agents.study` (SQLite by default, PostgreSQL for several machines; every
worker is the same command). A worker stopped by SIGINT or SIGTERM fails its trial at once and exits 130
or 143; a worker killed outright (SIGKILL) leaves its trial to Optuna's heartbeat, which fails it when a
worker starts a trial after the grace period.
``--trials`` is the total of finished (complete or pruned) trials of the study over all workers. Give
each worker its own ``--sampler-seed`` so that their first random samples differ.

``--search algorithm`` samples only the algorithm's settings and the network and keeps the env id's
formulation, as a leaderboard track needs (``--config configs/leaderboard/ALGO.yaml --env CPRD-Raw-Mix-v1``);
the default, ``all``, also samples the formulation (action mode, agent period, observation set).

``--out`` gets the best trial's full configuration as ``default:``, with the training budget of the config it
tuned (its ``n_timesteps``, ``eval_freq`` and ``learning_starts``, not the trials' ``--timesteps``), and the id it
was tuned on as ``env:``: ``python train.py --algo ALGO --config best.yaml`` trains that for real.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any

from agents.study import (
    DEFAULT_STORAGE,
    StudyError,
    declared_stale,
    import_train,
    masked,
    open_storage,
    quiet_stops,
    storage_errors,
    storage_message,
)
from cprd_gym.experiments.cli import OneLineParser, check_output, command, int_in, seed_int

TUNE_SEED0 = 2_000_000
TUNE_ATTR = "cprd_tune"
FAILED_EPISODE_SCORE = 100.0  # x PD, at the least: a failed episode never ranks above a finished one
DEFAULT_ENVS, DEFAULT_TIMESTEPS = 8, 100_000  # a config's n_envs and n_timesteps where it sets none
NET_ARCHS = {"64-64": [64, 64], "256-256": [256, 256], "400-300": [400, 300]}


def env_space(trial) -> dict[str, Any]:
    """The env formulation keys the project found to matter (docs/research/formulations.md, "What
    mattered"); for the integral mode also whether its loop samples the camera at the agent period or every
    10 ms (``integral_period``)."""
    action_mode = trial.suggest_categorical("action_mode", ["integral", "cartesian", "setpoint"])
    space = {
        "env_kwargs.action_mode": action_mode,
        "env_kwargs.agent_period": trial.suggest_categorical("agent_period", [0.01, 0.02, 0.05]),
        "env_kwargs.observe": trial.suggest_categorical("observe", ["errors", "errors_context", "full"]),
    }
    if action_mode == "integral":
        loop = trial.suggest_categorical("integral_loop", ["agent_period", "10ms"])
        space["env_kwargs.integral_period"] = 0.01 if loop == "10ms" else None
    return space


def off_policy_space(trial) -> dict[str, Any]:
    """The keys SAC and TD3 share (suggested first, in this order)."""
    return {
        "learning_rate": trial.suggest_float("learning_rate", 1e-4, 1e-3, log=True),
        "batch_size": trial.suggest_categorical("batch_size", [64, 128, 256]),
        "gamma": trial.suggest_categorical("gamma", [0.95, 0.98, 0.99]),
        "tau": trial.suggest_categorical("tau", [0.005, 0.01, 0.02]),
        "gradient_steps": trial.suggest_categorical("gradient_steps", [1, 2]),
    }


def net_and_env_space(trial, formulation: bool = True) -> dict[str, Any]:
    """The network size and, with ``formulation``, the env formulation (suggested last)."""
    net = {"policy_kwargs.net_arch": NET_ARCHS[trial.suggest_categorical("net_arch", sorted(NET_ARCHS))]}
    return {**net, **env_space(trial)} if formulation else net


def sac_space(trial, formulation: bool = True) -> dict[str, Any]:
    return {
        **off_policy_space(trial),
        "initial_log_std": trial.suggest_float("initial_log_std", -4.0, -1.0),
        **net_and_env_space(trial, formulation),
    }


def tqc_space(trial, formulation: bool = True) -> dict[str, Any]:
    return {
        **off_policy_space(trial),
        "initial_log_std": trial.suggest_float("initial_log_std", -4.0, -1.0),
        "top_quantiles_to_drop_per_net": trial.suggest_categorical("top_quantiles_to_drop_per_net", [0, 2, 5]),
        **net_and_env_space(trial, formulation),
    }


def td3_space(trial, formulation: bool = True) -> dict[str, Any]:
    return {
        **off_policy_space(trial),
        "action_noise": {"type": "normal", "sigma": trial.suggest_float("noise_sigma", 0.005, 0.1, log=True)},
        **net_and_env_space(trial, formulation),
    }


# On a leaderboard track PPO's rollout (12 systems x n_steps) must divide the track's 150 000 steps, so that
# PPO sees exactly the budget of the off-policy rows (SB3 stops at the end of a rollout), and the minibatch
# must divide the rollout.
TRACK_PPO_STEPS = [125, 250, 500]
TRACK_PPO_BATCHES = [250, 500, 1500]


def ppo_space(trial, formulation: bool = True) -> dict[str, Any]:
    steps, batches = ([64, 128, 256], [256, 512]) if formulation else (TRACK_PPO_STEPS, TRACK_PPO_BATCHES)
    return {
        "learning_rate": trial.suggest_float("learning_rate", 5e-5, 1e-3, log=True),
        "n_steps": trial.suggest_categorical("n_steps", steps),
        "batch_size": trial.suggest_categorical("batch_size", batches),
        "n_epochs": trial.suggest_categorical("n_epochs", [5, 10]),
        "gamma": trial.suggest_categorical("gamma", [0.95, 0.98, 0.99]),
        "gae_lambda": trial.suggest_categorical("gae_lambda", [0.9, 0.95, 0.98]),
        "clip_range": trial.suggest_categorical("clip_range", [0.1, 0.2, 0.3]),
        "policy_kwargs.log_std_init": trial.suggest_float("log_std_init", -3.0, -0.5),
        **net_and_env_space(trial, formulation),
    }


# Per algorithm: (trial, formulation) -> {dotted config key: value}. Keys with a dot go into nested mappings
# (``env_kwargs.action_mode`` -> ``env_kwargs: {action_mode: ...}``). Without ``formulation`` only the
# algorithm's settings and the network are searched: the env id's formulation stays (a leaderboard track's).
SEARCH_SPACES = {"sac": sac_space, "td3": td3_space, "tqc": tqc_space, "ppo": ppo_space}
SEARCHES = ("all", "algorithm")


def apply(config: dict[str, Any], values: dict[str, Any]) -> dict[str, Any]:
    out = {k: (dict(v) if isinstance(v, dict) else v) for k, v in config.items()}
    for key, value in values.items():
        target = out
        *parents, leaf = key.split(".")
        for part in parents:
            target = target.setdefault(part, {})
        target[leaf] = value
    return out


def trial_config(trial, base: dict[str, Any], algo: str, timesteps: int | None, search: str = "all") -> dict[str, Any]:
    config = apply(base, SEARCH_SPACES[algo](trial, formulation=search == "all"))
    if timesteps is not None:
        config["n_timesteps"] = timesteps
        config["eval_freq"] = min(int(config.get("eval_freq", 10_000)), timesteps)
        if "learning_starts" in config:
            config["learning_starts"] = min(int(config["learning_starts"]), max(1, timesteps // 2))
    config.setdefault("n_envs", DEFAULT_ENVS)
    config.setdefault("n_timesteps", DEFAULT_TIMESTEPS)
    return config


# ---------------------------------------------------------------------------------------------------------------------
# Training and evaluation of a trial


class TuningEvaluation:
    """RMSE / PD of a model on the tuning episodes (seeds ``TUNE_SEED0 + i``); PD's RMSE computed once."""

    def __init__(self, env_id: str, episodes: int) -> None:
        from agents.evaluation.episodes import default_controllers, run_episode

        self.env_id = env_id
        self.seeds = [TUNE_SEED0 + i for i in range(episodes)]
        pd = default_controllers()[0]
        self.pd_rmse = [run_episode(env_id, pd, s)["rmse_mm"] for s in self.seeds]

    def __call__(self, model, env_kwargs: dict[str, Any]) -> float:
        from stable_baselines3.common.vec_env import VecNormalize

        from agents.control.controller import Controller
        from agents.evaluation.episodes import run_episode

        ctrl = Controller("tuned", model, dict(env_kwargs))
        env = model.get_env()
        if isinstance(env, VecNormalize):
            ctrl.obs_mean, ctrl.obs_var, ctrl.clip_obs = env.obs_rms.mean, env.obs_rms.var, env.clip_obs
        episodes = [run_episode(self.env_id, ctrl, s) for s in self.seeds]
        ratios = [episode_score(e, pd) for e, pd in zip(episodes, self.pd_rmse, strict=True)]
        return float(sum(ratios) / len(ratios))


def episode_score(episode: dict[str, Any], pd_rmse_mm: float) -> float:
    """RMSE / PD of a tuning episode; a failed one scores at least :data:`FAILED_EPISODE_SCORE`, since its RMSE
    covers only the steps it ran and would favour a configuration that loses the camera early."""
    ratio = episode["rmse_mm"] / pd_rmse_mm
    return max(FAILED_EPISODE_SCORE, ratio) if episode["failed"] else ratio


def report_callback(trial, evaluate, env_kwargs: dict[str, Any], every: int):
    """An SB3 callback: every ``every`` env steps, evaluate and report to the trial; stop when pruned."""
    from stable_baselines3.common.callbacks import BaseCallback

    class ReportToTrial(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.last = 0
            self.values: list[float] = []
            self.pruned = False

        def report(self) -> None:
            self.last = self.num_timesteps
            value = evaluate(self.model, env_kwargs)
            self.values.append(value)
            trial.report(value, self.num_timesteps)
            self.pruned = trial.should_prune()

        def _on_step(self) -> bool:
            if self.num_timesteps - self.last >= every:
                self.report()
            return not self.pruned

        def _on_training_end(self) -> None:
            if not self.pruned and self.num_timesteps > self.last:
                self.report()

    return ReportToTrial()


def train_trial(trial, config: dict[str, Any], algo: str, env_id: str, seed: int, evaluate, n_reports: int) -> float:
    """Train like ``train.py`` (same env, model construction and seed); the value of the last evaluation."""
    import optuna
    from stable_baselines3.common.utils import set_random_seed
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from agents.training.algos import make_model
    from cprd_gym.envs.vector import make_sb3_vec_env

    train = import_train()
    set_random_seed(seed)
    env_kwargs = dict(config.get("env_kwargs") or {})
    env = VecMonitor(make_sb3_vec_env(env_id, int(config["n_envs"]), seed=seed, **env_kwargs))
    if config.get("normalize"):
        env = VecNormalize(env, norm_reward=False, clip_obs=10.0)
    hyper = {k: v for k, v in config.items() if k not in train.RUN_KEYS}
    model = make_model(algo, env, hyper, seed=seed, device="cpu", verbose=0)
    every = max(int(config["n_envs"]), int(config["n_timesteps"]) // n_reports)
    callback = report_callback(trial, evaluate, env_kwargs, every)
    model.learn(total_timesteps=int(config["n_timesteps"]), callback=callback)
    if callback.pruned:
        raise optuna.TrialPruned(f"pruned at {callback.last} steps")
    return callback.values[-1]


# ---------------------------------------------------------------------------------------------------------------------
# Command line


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    from agents.evaluation.episodes import EVAL_SEED0

    p = OneLineParser(prog="python -m agents.tune", description=__doc__.split("\n")[0])
    p.add_argument("--study", required=True, help="study name")
    p.add_argument("--algo", required=True, help=f"one of {sorted(SEARCH_SPACES)}")
    p.add_argument("--env", default="CPRD-v0", help="training env id (default CPRD-v0)")
    p.add_argument("--trials", type=int, required=True, help="finished trials of the study over all workers")
    p.add_argument("--timesteps", type=int, default=None, help="env steps per trial (default: the config's)")
    p.add_argument("--search", choices=SEARCHES, default="all",
                   help="all: the algorithm, the network and the env formulation (default); algorithm: the env id's "
                        "formulation kept, as a leaderboard track needs")  # fmt: skip
    most = EVAL_SEED0 - TUNE_SEED0  # the tuning seeds stop short of the benchmark's
    p.add_argument(
        "--episodes", type=int_in(1, most), default=5, help=f"tuning episodes per evaluation, <= {most} (default 5)"
    )
    p.add_argument("--evaluations", type=int, default=5, help="evaluations (pruning points) per trial (default 5)")
    p.add_argument("--seed", type=seed_int, default=0, help="training seed of every trial (default 0)")
    p.add_argument("--sampler-seed", type=seed_int, default=0, help="TPE's seed; one per worker (default 0)")
    p.add_argument("--config", type=Path, default=None, help="base config (default configs/<algo>.yaml)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a base config key")
    p.add_argument("--storage", default=DEFAULT_STORAGE, help=f"Optuna RDB URL (default {DEFAULT_STORAGE})")
    p.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")
    p.add_argument("--heartbeat", type=int, default=30, help="heartbeat period [s]; stale after 3x (default 30)")
    p.add_argument("--out", type=Path, required=True, help="YAML file for the best configuration")
    return p.parse_args(argv)


def validate(args: argparse.Namespace) -> dict[str, Any]:
    """The base config; :class:`StudyError` on any bad value."""
    import gymnasium as gym

    import cprd_gym  # noqa: F401 - registers the env ids

    if args.algo not in SEARCH_SPACES:
        raise StudyError(f"--algo {args.algo!r}: valid: {sorted(SEARCH_SPACES)}")
    valid_envs = sorted(k for k in gym.registry if k.startswith("CPRD"))
    if args.env not in valid_envs:
        raise StudyError(f"--env {args.env!r}: valid: {valid_envs}")
    for name in ("trials", "evaluations", "heartbeat", "threads"):
        if getattr(args, name) < 1:
            raise StudyError(f"--{name} {getattr(args, name)}: must be >= 1")
    if args.timesteps is not None and args.timesteps < 1:
        raise StudyError(f"--timesteps {args.timesteps}: must be >= 1")
    try:
        check_output("--out", args.out)
    except ValueError as exc:
        raise StudyError(str(exc)) from None
    train = import_train()
    as_train = argparse.Namespace(algo=args.algo, config=args.config, set=args.set, timesteps=args.timesteps)
    as_train.n_envs = None
    try:
        train.resolve_config(as_train, args.env)  # train.py's checks, e.g. a mixture's n_envs >= its members
        base = train.load_config(args.algo, args.env, args.config, args.set)
    except ValueError as exc:
        raise StudyError(str(exc)) from None
    if args.algo == "ppo" and args.search == "algorithm":
        check_track_rollouts(base)
    return base


def check_track_rollouts(base: dict[str, Any]) -> None:
    """On a track, every sampled PPO rollout (``n_envs`` x :data:`TRACK_PPO_STEPS`) must divide the config's
    budget and every minibatch the rollout."""
    envs, budget = int(base.get("n_envs", DEFAULT_ENVS)), int(base.get("n_timesteps", DEFAULT_TIMESTEPS))
    for steps in TRACK_PPO_STEPS:
        rollout = envs * steps
        if budget % rollout or any(rollout % b for b in TRACK_PPO_BATCHES):
            raise StudyError(f"--config: n_envs {envs} with --search algorithm: PPO's rollouts of {TRACK_PPO_STEPS} "
                             f"steps must divide n_timesteps {budget} and be divided by {TRACK_PPO_BATCHES}; "
                             "use n_envs 12")  # fmt: skip


def load_tune_study(storage, args: argparse.Namespace, base: dict[str, Any]):
    import optuna

    identity = {"algo": args.algo, "env": args.env, "timesteps": args.timesteps, "seed": args.seed,
                "episodes": args.episodes, "base": base}  # fmt: skip
    if args.search != "all":  # a stored study without "search" searched the whole space
        identity["search"] = args.search
    sampler = optuna.samplers.TPESampler(seed=args.sampler_seed)
    pruner = optuna.pruners.MedianPruner(n_startup_trials=3, n_warmup_steps=0)
    study = optuna.create_study(
        study_name=args.study, storage=storage, load_if_exists=True, direction="minimize", sampler=sampler,
        pruner=pruner,
    )  # fmt: skip
    if TUNE_ATTR not in study.user_attrs and not (study.user_attrs or study.get_trials(deepcopy=False)):
        study.set_user_attr(TUNE_ATTR, identity)  # a new study (a study made by another tool is left alone)
    stored = optuna.load_study(study_name=args.study, storage=storage).user_attrs.get(TUNE_ATTR)
    if stored is None:
        raise StudyError(f"--study {args.study!r} exists but is not a tuning study (e.g. an agents.study grid)")
    if stored != identity:
        diff = ", ".join(k for k in identity if stored.get(k) != identity[k])
        raise StudyError(f"--study {args.study!r} exists with other settings ({diff}); use another --study name")
    return study


# the keys a trial's budget (``--timesteps``) changes in the config it tunes (trial_config)
BUDGET_KEYS = ("n_timesteps", "eval_freq", "learning_starts")


def tuned_config(trial_config: dict[str, Any], base: dict[str, Any]) -> dict[str, Any]:
    """A trial's configuration with the training budget of the config it tuned (``base``) in place of the
    tuning budget: what ``train.py`` should train for real."""
    config = {k: v for k, v in trial_config.items() if k not in BUDGET_KEYS}
    config.update({k: base[k] for k in BUDGET_KEYS if k in base})
    return config


def write_best(study, path: Path, storage_label: str) -> Any:
    """The best trial's configuration as the ``default:`` of a config file naming the id it was tuned on
    (``env:``), with the tuned config's training budget: ``python train.py --algo ALGO --config PATH``."""
    import yaml

    from agents.training.persist import atomic_write

    best = study.best_trial
    identity = study.user_attrs[TUNE_ATTR]
    config = tuned_config(best.user_attrs["config"], identity["base"])
    budget = "" if identity["timesteps"] is None else f", {identity['timesteps']} steps per trial"
    header = (
        f"# Best of Optuna study {study.study_name!r} ({storage_label}): trial {best.number}, objective "
        f"{best.value:.4f} (mean RMSE / PD on the tuning episodes, seeds {TUNE_SEED0} + i{budget}).\n"
        f"# Use: python train.py --algo {identity['algo']} --config {path.name} (trains on {identity['env']} "
        f"for {config.get('n_timesteps', 'the default')} steps)\n"
    )
    data = {"env": identity["env"], "default": config}
    atomic_write(path, header + yaml.safe_dump(data, sort_keys=False))
    return best


@command("agents.tune")
def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    quiet_stops()
    try:
        base = validate(args)
        storage = open_storage(args.storage, heartbeat=args.heartbeat, retry=False)
        study = load_tune_study(storage, args, base)
        return tune(args, study, base)
    except StudyError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except storage_errors() as exc:
        print(f"error: {storage_message(args.storage, exc)}", file=sys.stderr)
        return 2


def tune(args: argparse.Namespace, study, base: dict[str, Any]) -> int:
    """Run trials until the study has ``--trials`` finished ones, then write the best configuration."""
    import optuna
    import torch
    from optuna.trial import TrialState

    torch.set_num_threads(args.threads)
    evaluate = TuningEvaluation(args.env, args.episodes)

    current: list[int] = []

    def objective(trial: optuna.Trial) -> float:
        current.append(trial.number)
        config = trial_config(trial, base, args.algo, args.timesteps, args.search)
        trial.set_user_attr("config", config)
        return train_trial(trial, config, args.algo, args.env, args.seed, evaluate, args.evaluations)

    finished = (TrialState.COMPLETE, TrialState.PRUNED)
    while len(study.get_trials(deepcopy=False, states=finished)) < args.trials:
        try:
            study.optimize(
                objective,
                n_trials=args.trials,
                callbacks=[optuna.study.MaxTrialsCallback(args.trials, states=finished)],
                catch=(ValueError, RuntimeError),  # a sampled configuration that cannot train fails alone
            )
            break
        except (optuna.exceptions.UpdateFinishedTrialError, ValueError):
            if not (current and declared_stale(study, current[-1])):
                raise
            print(f"warning: trial {current[-1]} was declared stale by another worker; going on", file=sys.stderr)
    if not any(t.state == TrialState.COMPLETE for t in study.get_trials(deepcopy=False)):
        print(f"error: no trial of study {args.study!r} completed; nothing written", file=sys.stderr)
        return 1
    try:
        best = write_best(study, args.out, masked(args.storage))
    except OSError as exc:
        raise StudyError(f"--out {args.out}: {exc.strerror or exc}") from None
    value = best.value if math.isfinite(best.value) else float("nan")
    print(f"best: trial {best.number}, mean RMSE / PD {value:.4f}; config written to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
