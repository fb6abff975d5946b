"""Train a residual agent on a CPR-D scenario: ``python train.py --algo sac``.

Reads ``configs/<algo>.yaml`` (keyed by env id, with a ``default:`` entry), trains on the native
batched env through SB3's VecEnv adapter, evaluates periodically and keeps the best model, writes
atomic checkpoints (with the replay buffer), saves the resolved config and the command in
``runs/<env>__<algo>__<seed>__<time>/``, and finally benchmarks the model against PD.
"""

from __future__ import annotations

import argparse
import os
import shlex
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import yaml

CONFIG_DIR = Path(__file__).resolve().parent / "configs"
RUN_KEYS = {"n_timesteps", "n_envs", "env_kwargs", "normalize", "eval_freq", "eval_episodes", "checkpoint_freq"}
MODEL_KEYS = {"zero_init_policy", "initial_log_std"}  # handled by agents.algos.make_model


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    from agents.algos import ALGOS

    p = argparse.ArgumentParser(description="Train a residual RL agent on top of the CPR-D PD loop.")
    p.add_argument("--algo", required=True, choices=sorted(ALGOS), help="algorithm")
    p.add_argument("--env", default="CPRD-v0", help="registered env id (default CPRD-v0)")
    p.add_argument("--timesteps", type=int, default=None, help="total env steps (default: from the config)")
    p.add_argument("--seed", type=int, default=0, help="training seed (env i gets seed + i)")
    p.add_argument("--n-envs", type=int, default=None, help="parallel systems in the batched env")
    p.add_argument("--config", type=Path, default=None, help="YAML config (default configs/<algo>.yaml)")
    p.add_argument("--log-dir", type=Path, default=Path("runs"), help="parent folder of run folders")
    p.add_argument("--device", default="cpu", help="torch device")
    p.add_argument("--threads", type=int, default=None, help="torch CPU threads (default: up to 2)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a config key (YAML value)")
    p.add_argument("--resume", type=Path, default=None, help="checkpoint .zip to continue from")
    p.add_argument("--no-benchmark", action="store_true", help="skip the final benchmark")
    p.add_argument("--benchmark-episodes", type=int, default=5, help="episodes per scenario in the final benchmark")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p.parse_args(argv)


def load_config(algo: str, env_id: str, path: Path | None, overrides: list[str]) -> dict[str, Any]:
    """The config for (algo, env): the file's ``default`` entry updated by its ``env_id`` entry and
    ``--set`` overrides. Unknown keys are rejected by name before anything is trained."""
    import inspect

    from agents.algos import algo_class

    path = path or CONFIG_DIR / f"{algo}.yaml"
    if not path.is_file():
        raise ValueError(f"config file {path} not found")
    data = yaml.safe_load(path.read_text()) or {}
    if not isinstance(data, dict) or "default" not in data:
        raise ValueError(f"{path}: must be a mapping with a 'default:' entry (and optional env-id entries)")
    config = dict(data["default"] or {})
    config.update(data.get(env_id) or {})
    for item in overrides:
        if "=" not in item:
            raise ValueError(f"--set expects KEY=VALUE, got {item!r}")
        key, value = item.split("=", 1)
        target = config
        *parents, leaf = key.split(".")
        for part in parents:
            target = target.setdefault(part, {})
        target[leaf] = yaml.safe_load(value)
    cls = algo_class(algo)
    valid = set(inspect.signature(cls.__init__).parameters) - {"self", "env", "kwargs"} | RUN_KEYS | MODEL_KEYS
    unknown = sorted(set(config) - valid)
    if unknown:
        raise ValueError(f"unknown config key(s) {unknown} for {algo}; valid: {sorted(valid)}")
    return config


def atomic_save(model, path: Path) -> None:
    """model.save into a temporary file beside ``path``, then rename."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=".zip")
    os.close(fd)
    model.save(tmp)
    os.replace(tmp, path)


def write_text_atomic(path: Path, text: str) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    with os.fdopen(fd, "w") as f:
        f.write(text)
    os.replace(tmp, path)


def atomic_pickle(obj, path: Path) -> None:
    import pickle

    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    with os.fdopen(fd, "wb") as f:
        pickle.dump(obj, f)
    os.replace(tmp, path)


def make_callbacks(run_dir: Path, config: dict, eval_env, progress: bool):
    from stable_baselines3.common.callbacks import BaseCallback, CallbackList, ProgressBarCallback

    from agents.callbacks import TrackingEvalCallback

    class AtomicCheckpoint(BaseCallback):
        """Every ``freq`` env steps: model (and replay buffer / normalisation) saved atomically."""

        def __init__(self, freq: int) -> None:
            super().__init__()
            self.freq = freq
            self.last = 0

        def _on_step(self) -> bool:
            if self.num_timesteps - self.last >= self.freq:
                self.last = self.num_timesteps
                save_all(self.model, run_dir / "checkpoints" / "latest")
            return True

    n_envs = config["n_envs"]
    callbacks = [
        AtomicCheckpoint(int(config.get("checkpoint_freq", 20_000))),
        TrackingEvalCallback(
            eval_env,
            env_kwargs=config.get("env_kwargs") or {},
            n_eval_episodes=int(config.get("eval_episodes", 4)),
            eval_freq=max(1, int(config.get("eval_freq", 10_000)) // n_envs),
            best_model_save_path=str(run_dir / "best"),
            log_path=str(run_dir / "eval"),
            deterministic=True,
            verbose=0,
        ),
    ]
    if progress:
        callbacks.append(ProgressBarCallback())
    return CallbackList(callbacks)


def save_all(model, stem: Path) -> None:
    """``stem``.zip, plus the replay buffer and VecNormalize statistics when there are any."""
    stem.parent.mkdir(parents=True, exist_ok=True)
    atomic_save(model, stem.with_suffix(".zip"))
    if hasattr(model, "replay_buffer") and model.replay_buffer is not None:
        fd, tmp = tempfile.mkstemp(dir=stem.parent, prefix=".buffer.", suffix=".pkl")
        os.close(fd)
        model.save_replay_buffer(tmp)
        os.replace(tmp, stem.parent / f"{stem.name}_replay_buffer.pkl")
    env = model.get_env()
    from stable_baselines3.common.vec_env import VecNormalize

    if isinstance(env, VecNormalize):
        atomic_pickle(env, stem.parent / "vecnormalize.pkl")


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    import gymnasium as gym

    import cprd_gym  # noqa: F401 - registers the env ids

    if args.env.split(":")[-1] not in gym.registry or not args.env.split(":")[-1].startswith("CPRD"):
        ids = sorted(k for k in gym.registry if k.startswith("CPRD"))
        print(f"error: unknown env id {args.env!r}; valid: {ids}", file=sys.stderr)
        return 2
    env_id = args.env.split(":")[-1]
    try:
        config = load_config(args.algo, env_id, args.config, args.set)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if args.timesteps is not None:
        config["n_timesteps"] = args.timesteps
    if args.n_envs is not None:
        config["n_envs"] = args.n_envs
    config.setdefault("n_envs", 8)
    config.setdefault("n_timesteps", 100_000)
    if args.resume is not None and not args.resume.is_file():
        print(f"error: --resume {args.resume}: no such checkpoint", file=sys.stderr)
        return 2

    import torch
    from stable_baselines3.common.utils import set_random_seed
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from agents.algos import ALGOS, OFF_POLICY, make_model
    from cprd_gym.mixture import MIXTURES
    from cprd_gym.vector import make_sb3_vec_env

    torch.set_num_threads(args.threads or max(1, min(2, os.cpu_count() or 1)))
    set_random_seed(args.seed)
    stamp = time.strftime("%Y%m%d-%H%M%S")
    run_dir = args.log_dir / f"{env_id}__{args.algo}__{args.seed}__{stamp}"
    run_dir.mkdir(parents=True, exist_ok=False)
    env_kwargs = dict(config.get("env_kwargs") or {})
    base_env = make_sb3_vec_env(env_id, config["n_envs"], seed=args.seed, **env_kwargs)
    if base_env.task.action_mode == "setpoint":
        # Pin the action scale, so that evaluation on other scenarios keeps this agent's units.
        env_kwargs.setdefault("setpoint_bound", base_env.task.bound.tolist())
    config["env_kwargs"] = env_kwargs
    resolved = {"algo": args.algo, "env": env_id, "seed": args.seed, **config}
    write_text_atomic(run_dir / "config.yaml", yaml.safe_dump(resolved, sort_keys=False))
    write_text_atomic(run_dir / "command.txt", shlex.join([sys.executable, *sys.argv]) + "\n")
    print(f"run folder: {run_dir}")
    env = VecMonitor(base_env)
    n_eval_envs = len(MIXTURES.get(env_id, (env_id,)))  # a mixture evaluates every member
    eval_env = VecMonitor(
        make_sb3_vec_env(env_id, n_eval_envs, seed=500_000 + args.seed, fixed_episodes=True, **env_kwargs)
    )
    if config.get("normalize"):
        stats = args.resume.parent / "vecnormalize.pkl" if args.resume is not None else None
        if stats is not None and stats.is_file():  # continue with the checkpoint's statistics
            env = VecNormalize.load(str(stats), env)
        else:
            env = VecNormalize(env, norm_reward=False, clip_obs=10.0)
        eval_env = VecNormalize(eval_env, norm_reward=False, clip_obs=10.0, training=False)
    hyper = {k: v for k, v in config.items() if k not in RUN_KEYS}
    if args.resume is not None:
        model = ALGOS[args.algo].load(
            str(args.resume), env=env, device=args.device, tensorboard_log=str(run_dir / "tb")
        )
        buffer = args.resume.parent / f"{args.resume.stem}_replay_buffer.pkl"
        if args.algo in OFF_POLICY and buffer.is_file():
            model.load_replay_buffer(str(buffer))
        print(f"resumed from {args.resume} at {model.num_timesteps} steps")
    else:
        model = make_model(
            args.algo, env, hyper, seed=args.seed, device=args.device, tensorboard_log=str(run_dir / "tb"), verbose=0
        )
    callbacks = make_callbacks(run_dir, config, eval_env, progress=not args.no_progress)
    remaining = max(0, int(config["n_timesteps"]) - (model.num_timesteps if args.resume else 0))
    t0 = time.time()
    try:
        model.learn(
            total_timesteps=remaining, callback=callbacks, reset_num_timesteps=args.resume is None, tb_log_name="run"
        )
    except KeyboardInterrupt:
        print("\ninterrupted: saving the latest model", file=sys.stderr)
        save_all(model, run_dir / "final_model")
        return 130
    elapsed = time.time() - t0
    save_all(model, run_dir / "final_model")
    write_text_atomic(
        run_dir / "timing.yaml",
        yaml.safe_dump(
            {
                "train_seconds": round(elapsed, 1),
                "timesteps": int(model.num_timesteps),
                "steps_per_second": round(remaining / max(elapsed, 1e-9), 1),
            }
        ),
    )
    print(f"trained {model.num_timesteps} steps in {elapsed:.0f} s; model in {run_dir / 'final_model.zip'}")
    if not args.no_benchmark:
        from agents.benchmark import default_controllers, load_model, run_benchmark

        best = run_dir / "best" / "best_model.zip"
        chosen = best if best.is_file() else run_dir / "final_model.zip"
        controllers = [*default_controllers(), load_model(chosen)]
        run_benchmark(controllers, args.benchmark_episodes, out=run_dir / "benchmark")
        print((run_dir / "benchmark" / "benchmark.md").read_text())
        print(f"benchmark written to {run_dir / 'benchmark'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
