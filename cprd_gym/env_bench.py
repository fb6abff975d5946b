"""Env throughput: ``gymnasium.make`` single env and the native vector env, next to the C limit.

Called by ``python -m cprd_gym.bench`` (or ``python -m cprd_gym.env_bench``).
"""

from __future__ import annotations

import time

import gymnasium as gym
import numpy as np

from . import ENV_IDS  # noqa: F401 - registers the ids


def single_env_steps_per_second(env_id: str = "CPRD-v0", steps: int = 20_000, with_resets: bool = True) -> float:
    env = gym.make(env_id)
    env.reset(seed=0)
    action = np.zeros(3, dtype=np.float32)
    for _ in range(50):
        env.step(action)
    env.reset(seed=1)
    t0 = time.perf_counter()
    resets = 0
    for _ in range(steps):
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            if with_resets:
                env.reset()
            else:
                env.unwrapped.task.steps[:] = 0  # keep stepping the same episode (steady-state rate)
            resets += 1
    return steps / (time.perf_counter() - t0)


def vector_env_steps_per_second(env_id: str = "CPRD-v0", num_envs: int = 64, steps: int = 300) -> float:
    venv = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point")
    venv.reset(seed=0)
    actions = np.zeros((num_envs, 3), dtype=np.float32)
    for _ in range(5):
        venv.step(actions)
    t0 = time.perf_counter()
    for _ in range(steps):
        venv.step(actions)
    return steps * num_envs / (time.perf_counter() - t0)


def print_env_bench(c_ns: float | None, substeps: int = 100) -> None:
    c_rate = 1e9 / (c_ns * substeps) if c_ns else None
    rows = [
        ("gymnasium.make('CPRD-v0'), steady state", single_env_steps_per_second(with_resets=False)),
        ("gymnasium.make('CPRD-v0'), with resets", single_env_steps_per_second(with_resets=True)),
        ("native vector env, N = 64, per env-step", vector_env_steps_per_second()),
    ]
    print()
    if c_rate:
        print(f"C limit at {substeps} substeps per step: {c_rate:,.0f} steps/s")
    print(f"{'env':45s} {'steps/s':>12s} {'C / this':>9s}")
    for name, rate in rows:
        ratio = f"{c_rate / rate:9.2f}" if c_rate else "      n/a"
        print(f"{name:45s} {rate:12,.0f} {ratio}")


if __name__ == "__main__":
    from .bench import c_limit_ns

    print_env_bench(c_limit_ns())
