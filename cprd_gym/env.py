"""Gymnasium environment: residual corrections on top of the paper's 10 kHz PD loop."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .core import TaskBatch
from .kernel import OBS_CLIP
from .scenarios import Scenario


class CPRDEnv(gym.Env):
    """CPR-D cable-suspended camera robot, residual control over the paper's PD.

    ## Description
    A camera carrier hangs from two ropes over the four upper corners of a 3.2 x 2.2 x 2.0 m box;
    three DC motors wind the ropes (Filipovic & Djuric, CPR-D). The full coupled model of the paper
    (kinematics, Jacobian, motor dynamics, load mapping, voltage saturation, wind) runs at 10 kHz
    together with the paper's local PD law (2.19), which always acts. Every ``agent_period`` the
    agent adds a **residual** to that PD; with a zero action the episode is exactly the PD-only
    closed loop of :func:`cprd_gym.simulate`. The task is to track a Cartesian reference better than
    the PD does, under wind, model error (calibration, uncoupled reference frame) and voltage limits.

    ## Action Space
    ``Box(-1, 1, (3,), float32)``, one entry per motor, scaled to the residual bound. Out-of-range
    actions are clipped (counted in ``info["clipped_actions"]``); NaN or infinite actions raise
    ``ValueError``. The action passes a first-order filter (``residual_smoothing`` seconds) before it
    is applied; the applied residual is observed.

    | mode | residual | default bound |
    |---|---|---|
    | ``setpoint`` (default) | added to the PD's motor-angle reference theta^o (*) | scenario's ``setpoint_bound`` |
    | ``voltage`` | added to the PD voltage before saturation | ``voltage_bound`` = 5 V |

    (*) it ramps linearly across the period and its rate is added to the PD's velocity reference.
    Scenario bounds: 0.25 rad (CPRD-v0), 0.5 rad (Paper1, Saturating), 1.5 / 3 / 8 rad (Paper2,
    whose uncoupled reference drifts by up to 5.3 rad from the coupled one).

    Inside the PD's K_lp = 4200 V/rad loop a voltage residual has little authority (5 V moves a motor
    about 1.2 mrad), so the setpoint mode is the default. The total voltage is always saturated at
    u_max.

    ## Observation Space
    ``Box(-10, 10, (34,), float32)`` (37 with ``privileged=True``); each entry is a physical
    quantity divided by its scale and clipped to +-10:

    | index | quantity | unit | scale |
    |---|---|---|---|
    | 0-2 | measured carrier position minus reference (camera, noisy) | m | 0.05 |
    | 3-5 | measured carrier velocity minus reference (noisy) | m/s | 0.2 |
    | 6-8 | motor angle minus the PD reference theta^o | rad | 0.01 |
    | 9-11 | motor rate minus reference rate | rad/s | 0.1 |
    | 12-14 | reference position (box centre 0, walls +-1) | - | 1 |
    | 15-17 | reference velocity | m/s | 0.5 |
    | 18-20 | reference preview p^o(t+0.1 s) - p^o(t) | m | 0.05 |
    | 21-23 | reference preview p^o(t+0.3 s) - p^o(t) | m | 0.15 |
    | 24-26 | PD command before residual and saturation / u_max | - | 1 |
    | 27-29 | fraction of the last period each motor was saturated | - | 1 |
    | 30-32 | applied residual / bound | - | 1 |
    | 33 | episode phase t / duration | - | 1 |
    | 34-36 | wind force (only with ``privileged=True``) | N | 100 |

    ## Rewards
    The reward is the sum of named terms, each returned in ``info["reward_terms"]``:

    | term | value | default weight |
    |---|---|---|
    | ``tracking`` | -w log(1 + e / 5 mm), e = RMS Cartesian error over the period | 1.0 |
    | ``improvement`` | (``reward="pd_relative"``, replaces tracking) w [log(1+e_PD/5mm) - log(1+e/5mm)] | 1.0 |
    | ``effort`` | -w mean(a^2) | 0.02 |
    | ``rate`` | -w mean((a_t - a_{t-1})^2), against chattering | 0.1 |
    | ``saturation`` | -w mean fraction of the period the motors were saturated | 1.0 |
    | ``failure`` | -w once, when the episode terminates on a failure | 50 |

    e_PD is the error of a PD-only shadow rollout driven by the same disturbance realisation.
    ``tracking`` is the default: it needs no shadow rollout (half the physics per step) and differs
    from ``pd_relative`` only by a term the agent cannot influence (PD's error depends on the episode's
    reference and wind alone), so both have the same optimal policy; ``pd_relative`` makes the return
    read as "better than PD" (> 0) or worse (< 0).

    ## Starting State
    The carrier rests at the start of its reference; the encoders are homed there. Per episode the
    scenario draws the reference (random feasible point-to-point moves or the paper's line), the wind
    realisation, the plant's parameters and its calibration error (see ``cprd_gym.scenarios``).

    ## Episode End
    Terminated when the carrier leaves the box, comes within 5 cm of the anchor plane, reaches a
    singular pose (|det J_d| < 1e-3), or its state stops being finite;
    ``info["termination_reason"]`` names it. Truncated at the scenario's duration (the registered
    time limit). No observation contains NaN.

    ## Arguments
    ``gymnasium.make("cprd_gym:CPRD-v0", scenario=..., agent_period=0.01, action_mode="setpoint",
    setpoint_bound=None, voltage_bound=5.0, residual_smoothing=0.03, reward="tracking",
    reward_weights=None, privileged=False, feedforward=None, render_mode=None)``; see
    :class:`cprd_gym.core.TaskBatch` for their meaning (``feedforward=True`` turns the inner loop into
    PD + u^o).

    ## Version History
    * v0: initial release (rigid ropes, the paper's model).
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 25}

    def __init__(
        self,
        scenario: Scenario | str = "default",
        agent_period: float = 0.01,
        action_mode: str = "setpoint",
        setpoint_bound: float | tuple[float, float, float] | None = None,
        voltage_bound: float = 5.0,
        residual_smoothing: float = 0.03,
        reward: str = "tracking",
        reward_weights: dict[str, float] | None = None,
        privileged: bool = False,
        feedforward: bool | None = None,
        render_mode: str | None = None,
    ) -> None:
        from .core import RewardWeights

        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None, got {render_mode!r}")
        weights = None
        if reward_weights is not None:
            valid = set(RewardWeights.__dataclass_fields__)
            unknown = sorted(set(reward_weights) - valid)
            if unknown:
                raise ValueError(f"unknown reward weight(s) {unknown}; valid: {sorted(valid)}")
            weights = RewardWeights(**reward_weights)
        self.task = TaskBatch(
            scenario,
            1,
            agent_period,
            action_mode,
            setpoint_bound,
            voltage_bound,
            residual_smoothing,
            reward,
            weights,
            privileged,
            feedforward=feedforward,
        )
        self.agent_period = self.task.agent_period
        self.render_mode = render_mode
        self.action_space = spaces.Box(-1.0, 1.0, (3,), np.float32)
        self.observation_space = spaces.Box(-OBS_CLIP, OBS_CLIP, (self.task.obs_dim,), np.float32)
        self._renderer = None
        self._trail: list[np.ndarray] = []

    @property
    def scenario(self) -> Scenario:
        return self.task.scenario

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        self.task.reset_one(0, self.np_random, options)
        self._trail = [self.task.states[0, 0:3].copy()]
        info = self.task.info_one(0)
        info["randomised"] = self.task.episodes[0].randomised
        return self.task.obs[0].astype(np.float32), info

    def step(self, action):
        task = self.task
        reward, terminated, truncated = task.step(action)
        info = task.info_one(0)
        info["reward_terms"] = task.reward_terms(0)
        if self.render_mode is not None:
            self._trail.append(info["p"])
        if self.render_mode == "human":
            self.render()
        return task.obs[0].astype(np.float32), float(reward[0]), bool(terminated[0]), bool(truncated[0]), info

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' or 'human'")
            return None
        from .render import Renderer

        if self._renderer is None:
            self._renderer = Renderer(self.scenario.nominal, human=self.render_mode == "human")
        ep = self.task.episodes[0]
        frame = self._renderer.draw(
            p=self.task.states[0, 0:3],
            p_ref=self.task.aux[0, 0:3],
            anchors=ep.plant.anchors,
            trajectory=ep.trajectory,
            trail=np.asarray(self._trail),
            t=float(self.task.states[0, 9] * self.scenario.params.dt),
        )
        return frame if self.render_mode == "rgb_array" else None

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
