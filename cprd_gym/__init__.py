"""cprd-gym: the CPR-D cable-suspended camera robot as a physics package and Gymnasium benchmark."""

from .disturbances import Disturbance
from .params import CPRDParams, paper_params
from .simulator import ControllerConfig, Safety, build_system, run, simulate
from .trajectory import Move, Trajectory, paper_line, random_point_to_point

__version__ = "0.1.0"

ENV_IDS = {
    "CPRD-v0": "default",
    "CPRD-Paper1-v0": "paper1",
    "CPRD-Paper2-v0": "paper2",
    "CPRD-Saturating-v0": "saturating",
    "CPRD-Elastic-v0": "elastic",
}


def _register() -> None:
    import gymnasium as gym

    from .scenarios import SCENARIOS

    for env_id, key in ENV_IDS.items():
        if env_id in gym.registry:
            continue
        steps = round(SCENARIOS[key].duration / 0.01)
        gym.register(
            id=env_id,
            entry_point="cprd_gym.env:CPRDEnv",
            vector_entry_point="cprd_gym.vector:CPRDVectorEnv",
            max_episode_steps=steps,
            kwargs={"scenario": key},
        )
    from .mixture import MIXTURES
    from .tasks import DEFAULT_FORMULATION, TASK_IDS

    period = DEFAULT_FORMULATION["agent_period"]
    for env_id, members in MIXTURES.items():
        if env_id not in gym.registry:
            steps = max(round(SCENARIOS[gym.registry[m].kwargs["scenario"]].duration / period) for m in members)
            gym.register(
                id=env_id,
                entry_point="cprd_gym.mixture:CPRDMixtureEnv",
                vector_entry_point=None,
                max_episode_steps=steps,
                kwargs={"members": members, **DEFAULT_FORMULATION},
            )
    for env_id, scenario_id in TASK_IDS.items():
        if env_id not in gym.registry:
            key = ENV_IDS[scenario_id]
            gym.register(
                id=env_id,
                entry_point="cprd_gym.env:CPRDEnv",
                vector_entry_point="cprd_gym.vector:CPRDVectorEnv",
                max_episode_steps=round(SCENARIOS[key].duration / period),
                kwargs={"scenario": key, **DEFAULT_FORMULATION},
            )


_register()

__all__ = [
    "ENV_IDS",
    "CPRDParams",
    "ControllerConfig",
    "Disturbance",
    "Move",
    "Safety",
    "Trajectory",
    "build_system",
    "paper_line",
    "paper_params",
    "random_point_to_point",
    "run",
    "simulate",
]
