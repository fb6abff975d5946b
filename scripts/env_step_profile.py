"""Where a single env step's time goes, part by part (``gymnasium.make("CPRD-v0", agent_period=0.01)``).

``python scripts/env_step_profile.py [--calls 5000]`` times, best of 5 rounds of ``--calls`` calls each,
the whole step through Gymnasium's default wrappers, the unwrapped ``CPRDEnv.step``, the task's
``step_one`` (the compiled task step and its Python call), and the parts ``CPRDEnv.step`` adds: the
info dict, the reward-term dict and the float32 observation. The episode is kept running (its step
counter is reset after each step, as ``python -m cprd_gym.bench`` does for its steady-state figure).
README: "Speed".
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import cprd_gym  # noqa: F401 - registers the env ids


def best_us(fn, calls: int, rounds: int = 5) -> float:
    times = []
    for _ in range(rounds):
        t0 = time.perf_counter()
        for _ in range(calls):
            fn()
        times.append((time.perf_counter() - t0) / calls * 1e6)
    return min(times)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=5000, choices=range(100, 100_001), metavar="N (100-100000)")
    args = parser.parse_args(argv)
    env = gym.make("CPRD-v0", agent_period=0.01)
    env.reset(seed=0)
    unwrapped, action = env.unwrapped, np.zeros(3, np.float32)
    task = unwrapped.task

    def keep_running(step):
        def run():
            step(action)
            task.steps[:] = 0

        return run

    parts = {
        "env.step (default wrappers)": keep_running(env.step),
        "CPRDEnv.step (unwrapped)": keep_running(unwrapped.step),
        "task.step_one (compiled task step + its Python)": keep_running(task.step_one),
        "task.info_one (the info dict)": lambda: task.info_one(0),
        "task.reward_terms (info['reward_terms'])": lambda: task.reward_terms(0),
        "observation as float32": lambda: task.obs[0].astype(np.float32),
        "resetting the step counter (in the first three)": lambda: task.steps.__setitem__(slice(None), 0),
    }
    for name, fn in parts.items():
        print(f"{name:50s} {best_us(fn, args.calls):6.2f} us", flush=True)


if __name__ == "__main__":
    main()
