"""The benchmark's learned-control task, registered so that a third party gets what the tables report.

The scenario ids (``CPRD-v0`` ...) keep the env's own defaults (PD inner loop, ``cartesian`` action
mode, 10 ms, full observation), on which ``agents.benchmark`` evaluates every controller with the
arguments that controller declares. The **default training formulation** of ``configs/sac.yaml``
(``DEFAULT_FORMULATION``: integral action with the gain as the action on top of PD + feedforward, the
loop sampling the camera every 10 ms under the gain chosen every 50 ms and held by the runtime guard
where it would hurt (``cprd_gym.task.guard``), one gain for the three axes (``integral_axes="shared"``,
since 2026-12-18), the ``errors_context`` observation, reward relative to that PD + feedforward) is
registered as its own ids: ``CPRD-Mix-v1`` (the training mixture) and, per benchmark scenario,
``TASK_IDS`` (``CPRD-Gain-v0``, ``CPRD-Paper1-Gain-v0`` ...). A zero action there is PD + u^o.
``CPRD-Raw-Mix-v1`` mixes the same members with the scenario ids' own formulation
(``RAW_FORMULATION``: the env defaults, a Cartesian residual on the PD's reference every 10 ms with
the full observation; the leaderboard's raw track trains on it).
"""

from __future__ import annotations

from typing import Any

from cprd_gym.task.config import TaskConfig

DEFAULT_FORMULATION: dict[str, Any] = {
    "action_mode": "integral",
    "observe": "errors_context",
    "agent_period": 0.05,
    "integral_period": 0.01,
    "integral_guard": True,
    "integral_axes": "shared",
    "feedforward": True,
    "reward": "pd_relative",
    "reward_weights": {"error_scale": 0.0002},
}

TASK_IDS: dict[str, str] = {
    "CPRD-Gain-v0": "CPRD-v0",
    "CPRD-Paper1-Gain-v0": "CPRD-Paper1-v0",
    "CPRD-Paper2-Gain-v0": "CPRD-Paper2-v0",
    "CPRD-Saturating-Gain-v0": "CPRD-Saturating-v0",
    "CPRD-Elastic-Gain-v1": "CPRD-Elastic-v1",
}


# The scenario ids' own formulation: the env's defaults, so its agent period is TaskConfig's default.
RAW_FORMULATION: dict[str, Any] = {}
RAW_AGENT_PERIOD: float = TaskConfig.agent_period

MIXTURES: dict[str, tuple[str, ...]] = {
    "CPRD-Mix-v1": ("CPRD-v0", "CPRD-Saturating-v0", "CPRD-Elastic-v1"),
    "CPRD-Raw-Mix-v1": ("CPRD-v0", "CPRD-Saturating-v0", "CPRD-Elastic-v1"),
}
# Each mixture's registered formulation and agent period (a missing id has the default formulation).
MIXTURE_FORMULATIONS: dict[str, tuple[dict[str, Any], float]] = {
    "CPRD-Raw-Mix-v1": (RAW_FORMULATION, RAW_AGENT_PERIOD),
}


def members_of(env_id: str) -> tuple[str, ...]:
    """The member scenario ids of a mixture id."""
    env_id = env_id.split(":")[-1]
    if env_id not in MIXTURES:
        raise ValueError(f"unknown mixture id {env_id!r}; valid: {sorted(MIXTURES)}")
    return MIXTURES[env_id]


def benchmark_scenario(env_id: str) -> str:
    """The benchmark scenario id behind any registered CPR-D id: itself for a scenario id, the scenario
    of a task id (``CPRD-Gain-v0`` -> ``CPRD-v0``), a training mixture's first member."""
    env_id = env_id.split(":")[-1]
    env_id = TASK_IDS.get(env_id, env_id)
    return MIXTURES.get(env_id, (env_id,))[0]
