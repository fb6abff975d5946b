"""Stable-Baselines3 ``VecEnv`` over the native batched task (SB3 does not take gymnasium vector envs)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from cprd_gym.envs.registration import CPRD_ENTRY_POINT
from cprd_gym.physics.kernel import OBS_CLIP
from cprd_gym.task.batch import task_from_env_kwargs, termination_reason


class OneProcessVecEnv(VecEnv):
    """What SB3's ``VecEnv`` asks of an env whose sub-envs live in one process and share one object:
    attributes are the object's, no sub-env has methods of its own or wrappers."""

    def get_attr(self, attr_name: str, indices=None):
        return [getattr(self, attr_name, None) for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        setattr(self, attr_name, value)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs):
        raise AttributeError(f"{type(self).__name__} has no per-env method {method_name!r}")

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False for _ in self._get_indices(indices)]

    def _get_indices(self, indices):
        if indices is None:
            return range(self.num_envs)
        return [indices] if isinstance(indices, int) else indices


class CPRDSB3VecEnv(OneProcessVecEnv):
    """N CPR-D episodes for SB3, stepped in one compiled call; SB3 semantics (reset in the same step,
    ``terminal_observation`` and ``TimeLimit.truncated`` in the infos). Wrap it in ``VecMonitor`` for
    episode statistics.

    :param env_id: a registered CPR-D id (its registered kwargs are used, then ``kwargs``: the fields of
        :class:`~cprd_gym.task.config.TaskConfig`).
    :param n_envs: number of systems.
    :param seed: sub-env i is seeded with seed + i.
    :param fixed_episodes: re-seed on every ``reset()``, so that each evaluation replays the same
        episodes (use it for evaluation envs; training envs keep drawing new ones).
    """

    def __init__(
        self,
        env_id: str = "CPRD-v0",
        n_envs: int = 8,
        seed: int | None = None,
        fixed_episodes: bool = False,
        **kwargs: Any,
    ) -> None:
        env_id = env_id.split(":")[-1]
        ids = sorted(k for k, s in gym.registry.items() if s.entry_point == CPRD_ENTRY_POINT)
        if env_id not in ids:
            raise ValueError(f"env_id must be a registered CPR-D id {ids}, got {env_id!r}")
        spec = gym.registry[env_id]
        self.task = task_from_env_kwargs(n_envs, {**spec.kwargs, **kwargs})
        if spec.max_episode_steps is not None:  # registered for 10 ms steps: never past the scenario's end
            self.task.max_steps = min(self.task.max_steps, spec.max_episode_steps)
        self.env_id = env_id
        obs_space = spaces.Box(-OBS_CLIP, OBS_CLIP, (self.task.obs_dim,), np.float32)
        super().__init__(n_envs, obs_space, spaces.Box(-1.0, 1.0, (3,), np.float32))
        self.render_mode = None
        self._rngs = [seeding.np_random(None)[0] for _ in range(n_envs)]
        self._actions = np.zeros((n_envs, 3))
        self._has_reset = False
        if fixed_episodes and seed is None:
            raise ValueError("fixed_episodes=True needs a seed")
        self.fixed_seed = seed if fixed_episodes else None
        if seed is not None:
            self.seed(seed)

    def reset(self):
        if self.fixed_seed is not None:
            self.seed(self.fixed_seed)
        if self._seeds[0] is not None:  # set by VecEnv.seed(): sub-env i gets seed + i
            self._rngs = [seeding.np_random(s)[0] for s in self._seeds]
            self._reset_seeds()
        for i in range(self.num_envs):
            self.task.reset_one(i, self._rngs[i])
        self._has_reset = True
        return self.task.obs.astype(np.float32)

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions, dtype=np.float64).reshape(self.num_envs, 3)

    def step_wait(self):
        if not self._has_reset:
            raise RuntimeError("CPRDSB3VecEnv.step() called before reset(): call reset() first")
        task = self.task
        reward, terminated, truncated = task.step(self._actions)
        reward = reward.copy()
        arrays = task.info_arrays()
        status = task.status
        obs = task.obs.astype(np.float32)
        infos: list[dict[str, Any]] = []
        for i in range(self.num_envs):
            info = {k: v[i] for k, v in arrays.items()}
            info["reward_terms"] = task.reward_terms(i)
            info["termination_reason"] = termination_reason(status[i])
            if terminated[i] or truncated[i]:
                info["terminal_observation"] = obs[i].copy()
                info["TimeLimit.truncated"] = bool(truncated[i])
                task.reset_one(i, self._rngs[i])
                obs[i] = task.obs[i]
            infos.append(info)
        dones = terminated | truncated
        return obs, reward.astype(np.float32), dones, infos

    def close(self) -> None:
        pass
