"""Env throughput: ``gymnasium.make`` single env and the native vector env, next to the C limit.

Called by ``python -m cprd_gym.experiments.bench`` (or ``python -m cprd_gym.experiments.env_bench``).
"""

from __future__ import annotations

import time

import gymnasium as gym
import numpy as np

from cprd_gym.experiments.c_limit import CLoop, paired_rounds


def single_env_steps_per_second(env_id: str = "CPRD-v0", steps: int = 20_000, with_resets: bool = True) -> float:
    """Steps/s of ``gymnasium.make(env_id, agent_period=0.01)`` (100 substeps a step, default wrappers), one
    timing of ``steps`` steps (:func:`print_env_bench` repeats it in rounds)."""
    env = gym.make(env_id, agent_period=0.01)
    env.reset(seed=0)
    timed_steps(env, 50)  # warm-up
    env.reset(seed=1)
    rate = timed_steps(env, steps, with_resets)
    env.close()
    return rate


def timed_steps(env: gym.Env, steps: int, with_resets: bool = False, stepper: gym.Env | None = None) -> float:
    """Steps/s of ``steps`` zero-action calls of ``stepper.step`` (``env``'s by default), ``env`` reset whenever
    an episode ends; without ``with_resets`` (the steady state) the resets are off the clock."""
    stepper = stepper or env
    action = np.zeros(3, dtype=np.float32)
    paused, t0 = 0.0, time.perf_counter()
    for _ in range(steps):
        _, _, terminated, truncated, _ = stepper.step(action)
        if terminated or truncated:
            if with_resets:
                env.reset()
            else:  # steady state: the steps of whole episodes, their resets off the clock
                t1 = time.perf_counter()
                env.reset()
                paused += time.perf_counter() - t1
    return steps / (time.perf_counter() - t0 - paused)


def vector_env_steps_per_second(env_id: str = "CPRD-v0", num_envs: int = 64, steps: int = 300) -> float:
    """Env-steps/s of the native vector env (``gymnasium.make_vec``, agent_period=0.01), one timing of
    ``steps`` steps (:func:`print_env_bench` repeats it in rounds)."""
    venv = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point", agent_period=0.01)
    venv.reset(seed=0)
    actions = np.zeros((num_envs, 3), dtype=np.float32)
    for _ in range(5):
        venv.step(actions)
    t0 = time.perf_counter()
    for _ in range(steps):
        venv.step(actions)
    rate = steps * num_envs / (time.perf_counter() - t0)
    venv.close()
    return rate


def print_env_bench(loop: CLoop | None, substeps: int = 100, repeats: int = 3) -> dict[str, float]:
    """Print the env rates next to the C limit (1e9 / (substeps x C ns per substep) steps/s), each round
    timing the C loop and then every env figure back to back (:func:`paired_rounds`); returns each
    steady-state rate as a fraction of that limit, the best round's (empty without the C loop)."""
    rates = {  # steps/s, as ns per substep of the same work for paired_rounds
        "gymnasium.make('CPRD-v0', agent_period=0.01), steady state": lambda: single_env_steps_per_second(
            with_resets=False
        ),
        "same, with resets": lambda: single_env_steps_per_second(with_resets=True),
        "native vector env, N = 64, per env-step": vector_env_steps_per_second,
    }
    measures = {name: (lambda rate=rate: 1e9 / (substeps * rate())) for name, rate in rates.items()}
    results = paired_rounds(loop, measures, repeats)
    print(f"\nC limit: 1e9 / ({substeps} x the C loop's ns per substep) steps/s, the C loop timed in each round")
    print(
        f"{'env':62s} {'steps/s':>10s} {'x C limit':>10s} {'median':>7s}  (fraction within one round, {repeats} rounds)"
    )
    for name, (ns, *ratio) in results.items():
        fraction = f"{1.0 / ratio[0]:10.2f} {1.0 / ratio[1]:7.2f}" if ratio else f"{'n/a':>10s} {'n/a':>7s}"
        print(f"{name:62s} {1e9 / (substeps * ns):10,.0f} {fraction}")
    if loop is None:
        return {}
    single, vector = results[next(iter(rates))], results["native vector env, N = 64, per env-step"]
    return {"single env": 1.0 / single[1], "vector env": 1.0 / vector[1]}


if __name__ == "__main__":
    print_env_bench(CLoop.build())
