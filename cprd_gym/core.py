"""Batched task layer: N residual-control episodes stepped by one compiled kernel call.

:class:`TaskBatch` owns the packed arrays of N systems (plus N PD-only shadow systems when the
reward compares against PD), turns actions into residuals, steps the kernel, and computes
observations, reward terms, termination and info. :class:`~cprd_gym.env.CPRDEnv` is this with N = 1,
:class:`~cprd_gym.vector.CPRDVectorEnv` and the SB3 adapter use it with N > 1.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from . import kernel as K
from .disturbances import GUST_DT
from .dynamics import ideal_voltage_along
from .kernel import (
    CFG,
    CFG_WIDTH,
    E_POS,
    MEM,
    MEM_WIDTH,
    OBS_CLIP,
    OBS_DIM,
    OBS_FIELDS,
    PRIVILEGED_FIELD,
    S_STATUS,
    S_STEP,
    TERM_NAMES,
    _observe,
    _task_step,
)
from .kinematics import jacobian, motor_angles
from .scenarios import SCENARIOS, Episode, Randomization, Scenario, draw_episode, randomised_values
from .simulator import Safety, build_system

ACTION_MODES = ("cartesian", "integral", "setpoint", "voltage")
INTEGRAL_MAPS = ("linear", "log")
# log map of the integral mode: k = integral_gain * exp(INTEGRAL_LOG_RANGE (a - 1)), so a = -1, 0, 1 give
# integral_gain / 400, / 20 and x 1 (0.05, 1 and 20 /s for integral_gain = 20)
INTEGRAL_LOG_RANGE = 0.5 * math.log(400.0)
MODE_CODES = {
    "cartesian": K.MODE_CARTESIAN,
    "integral": K.MODE_INTEGRAL,
    "setpoint": K.MODE_SETPOINT,
    "voltage": K.MODE_VOLTAGE,
}
REWARD_MODES = ("tracking", "pd_relative")
_STATE_P, _AUX_P_REF, _AUX_THETA = K.STATE["p"], K.AUX["p_ref"], K.AUX["theta"]
_AUX_THETA_REF, _AUX_U, _AUX_SAT = K.AUX["theta_ref"], K.AUX["u"], K.AUX["sat_frac"]
# The observation's fields (OBS_FIELDS, PRIVILEGED_FIELD, OBS_DIM) and the reward terms (TERM_NAMES) are
# declared in kernel.py, beside the compiled code that fills them.
# Context fields, filtered from the camera error over the last CONTEXT_TAU seconds by the task layer
# (a rig computes them from the same camera samples): they tell a steady bias, which integral action
# removes, from noise, lag and sway, which it amplifies.
CONTEXT_TAU = 0.5
POS_ERROR = slice(K.O_POS_ERROR, K.O_POS_ERROR + 3)  # the camera error the context fields filter
CONTEXT_FIELDS = (
    ("error_trend", 3, "camera position error, low-passed (time constant 0.5 s)", "m", E_POS),
    ("error_roughness", 3, "RMS change of the camera error per agent step, low-passed (0.5 s)", "m", E_POS),
)
CONTEXT_NAMES = tuple(f[0] for f in CONTEXT_FIELDS)
# Observation sets: "errors" drops what says where the robot is and when (reference position, PD
# command, saturation, phase), so that a policy must act on tracking errors and cannot key on the
# task's layout. (A policy trained where motors never saturate leaves its saturation weights
# untrained; measured: an SAC agent trained on CPRD-v0 answered Paper1's saturation with offsets.)
_ERRORS = (
    "pos_error",
    "vel_error",
    "motor_error",
    "motor_rate_error",
    "ref_velocity",
    "preview_0.1s",
    "preview_0.3s",
)
OBSERVATION_SETS = {
    "full": tuple(f[0] for f in OBS_FIELDS),
    "errors": (*_ERRORS, "residual"),
    # "errors" plus the saturation of the last period: what a policy trained where motors saturate
    # (a mixture with CPRD-Saturating-v0) needs to see when integral action hurts.
    "errors_sat": (*_ERRORS, "saturation", "residual"),
    # "errors_sat" plus the context fields (bias vs noise, lag and sway), which the task layer appends last
    "errors_context": (*_ERRORS, "saturation", "residual", *CONTEXT_NAMES),
}


def observation_columns(observe: str, privileged: bool) -> np.ndarray:
    """Columns of the full observation that the observation set ``observe`` keeps."""
    if observe not in OBSERVATION_SETS:
        raise ValueError(f"observe must be one of {sorted(OBSERVATION_SETS)}, got {observe!r}")
    start, cols = 0, []
    for name, size, *_ in OBS_FIELDS:
        if name in OBSERVATION_SETS[observe]:
            cols.extend(range(start, start + size))
        start += size
    if privileged:
        cols.extend(range(OBS_DIM, OBS_DIM + PRIVILEGED_FIELD[1]))
    return np.asarray(cols, dtype=np.int64)


@dataclass(frozen=True)
class RewardWeights:
    """Weights of the named reward terms (all terms are <= 0 except ``improvement``).

    :param tracking: weight of -log(1 + e / error_scale), e the RMS Cartesian error over the period.
    :param error_scale: error at which the tracking penalty is log 2 per unit weight [m].
    :param effort: weight of -mean(a^2) (normalised residual).
    :param rate: weight of -mean((a - a_prev)^2), against chattering.
    :param saturation: weight of -mean fraction of the period the motors were saturated.
    :param failure: penalty when the episode terminates on a failure.
    """

    tracking: float = 1.0
    error_scale: float = 0.005
    effort: float = 0.02
    rate: float = 0.1
    saturation: float = 1.0
    failure: float = 50.0


class TaskBatch:
    """N residual-control episodes of one scenario, stepped together.

    :param scenario: a :class:`Scenario` or the key of one in ``SCENARIOS``.
    :param num: number of systems.
    :param agent_period: seconds per agent step; a whole multiple of the physics dt.
    :param action_mode: ``"cartesian"`` (the action is the rate of an offset dp of the Cartesian
        reference; the PD's motor-angle reference gets J_model(p^o) dp, first order in dp),
        ``"setpoint"`` (residual added to the PD's motor-angle reference) or ``"voltage"`` (residual
        added to the PD's voltage before saturation).
    :param setpoint_bound: bound of the setpoint residual per motor [rad] (None: the scenario's).
    :param voltage_bound: bound of the voltage residual [V].
    :param residual_smoothing: time constant of the first-order filter between the agent's action
        and the applied residual in ``setpoint`` and ``voltage`` modes [s]; 0 applies the action
        directly. Motor-angle residuals (``setpoint``, ``cartesian``) ramp linearly across each period.
    :param cartesian_bound: largest Cartesian offset per axis in ``cartesian`` mode [m].
    :param cartesian_rate: offset rate at action +-1 in ``cartesian`` mode [m/s]; the offset integrates
        the action, so it cannot chatter faster than this.
    :param integral_gain: largest gain of the ``integral`` mode [1/s]: there the action a sets, per
        axis, the gain k = integral_gain * max(a, 0) of an integral loop on the camera error as the
        agent observed it (clipped at +-10 cm), d(dp)/dt = -k e_measured (a <= 0: the PD alone), with
        the same offset bound and Jacobian map as ``cartesian``. The gain is never negative, so no
        action, however far outside the training distribution, turns the outer loop into positive
        feedback (measured: with a signed gain, PPO trained on CPRD-v0 answered Paper1 with negative
        gains, 73x PD's error).
    :param integral_map: how the ``integral`` mode maps an action to a gain: ``"linear"``
        (k = integral_gain * max(a, 0), above) or ``"log"`` (k = integral_gain * exp(3.0 (a - 1)), from
        integral_gain / 400 at a = -1 through integral_gain / 20 at a = 0 to integral_gain at a = 1:
        no dead zone, so every action moves the gain, and relative steps of the gain are equally cheap).
    :param integral_dead_zone: with the ``"linear"`` map, the action up to which the gain is exactly 0:
        k = integral_gain * max(a - integral_dead_zone, 0) / (1 - integral_dead_zone), in [0, 1). A
        wide exact-zero region makes "no integral action" a range of outputs rather than a point, so a
        policy need not hit 0 precisely to leave a scenario where integral action hurts alone.
    :param integral_period: sampling period of the ``integral`` mode's loop [s]; None: the agent
        period. With a shorter one the agent still chooses the gain once per agent period, and the
        loop integrates the camera error sampled every ``integral_period`` under that gain (each
        sample with its own sensor noise), as a rig's inner loop at the camera rate would; a fixed
        action a is then exactly the classical PD(+FF)+I loop of gain integral_gain * a at that rate.
        Must divide the agent period into a whole number of whole substeps; the other action modes
        ignore it.
    :param reward: ``"tracking"`` or ``"pd_relative"`` (improvement over a PD-only shadow rollout).
    :param weights: :class:`RewardWeights`.
    :param privileged: observe the wind force.
    :param safety: failure thresholds.
    :param feedforward: override the scenario's PD feedforward (PD + u^o baseline).
    :param observe: observation set, ``"full"`` (every field of ``OBS_FIELDS``) or ``"errors"``
        (without the reference position, the PD command, saturation and the phase; ``OBSERVATION_SETS``).
    :param randomize: domain randomisation at every reset (:class:`~cprd_gym.scenarios.Randomization`):
        None or False (off), True (the documented defaults) or a mapping of its fields.
    """

    def __init__(
        self,
        scenario: Scenario | str = "default",
        num: int = 1,
        agent_period: float = 0.01,
        action_mode: str = "cartesian",
        setpoint_bound: float | tuple[float, float, float] | None = None,
        voltage_bound: float = 5.0,
        residual_smoothing: float = 0.03,
        cartesian_bound: float = 1.0,
        cartesian_rate: float = 0.3,
        integral_gain: float = 10.0,
        integral_map: str = "linear",
        integral_period: float | None = None,
        integral_dead_zone: float = 0.0,
        reward: str = "tracking",
        weights: RewardWeights | None = None,
        privileged: bool = False,
        safety: Safety | None = None,
        feedforward: bool | None = None,
        randomize: bool | dict | Randomization | None = None,
        observe: str = "full",
    ) -> None:
        if isinstance(scenario, str):
            if scenario not in SCENARIOS:
                raise ValueError(f"unknown scenario {scenario!r}; valid: {sorted(SCENARIOS)}")
            scenario = SCENARIOS[scenario]
        if not isinstance(scenario, Scenario):
            raise ValueError(f"scenario must be a Scenario or one of {sorted(SCENARIOS)}, got {scenario!r}")
        for name, value in (("feedforward", feedforward), ("privileged", privileged)):
            if not (isinstance(value, (bool, np.bool_)) or (name == "feedforward" and value is None)):
                allowed = "True, False or None" if name == "feedforward" else "True or False"
                raise ValueError(f"{name} must be {allowed}, got {value!r}")
        if not isinstance(num, (int, np.integer)) or isinstance(num, bool):
            raise ValueError(f"num (number of envs) must be an integer >= 1, got {num!r}")
        for name, value in (
            ("agent_period", agent_period),
            ("voltage_bound", voltage_bound),
            ("residual_smoothing", residual_smoothing),
            ("cartesian_bound", cartesian_bound),
            ("cartesian_rate", cartesian_rate),
            ("integral_gain", integral_gain),
        ):
            if not _is_finite_number(value):
                raise ValueError(f"{name} must be a finite number, got {value!r}")
        if feedforward is not None:
            scenario = dataclasses.replace(scenario, feedforward=bool(feedforward))
        self.scenario = scenario
        dt = scenario.params.dt
        longest = min(MAX_AGENT_PERIOD, scenario.duration)
        if agent_period > longest + 1e-12:
            raise ValueError(
                f"agent_period must be in (0, {longest:g}] s (at most 1 s and the episode's {scenario.duration:g} s), "
                f"got {agent_period!r}"
            )
        n_sub = round(agent_period / dt)
        if not (agent_period > 0 and n_sub >= 1 and abs(n_sub * dt - agent_period) < 1e-9 * max(agent_period, 1.0)):
            raise ValueError(f"agent_period must be a positive whole multiple of dt = {dt} s, got {agent_period!r}")
        if integral_map not in INTEGRAL_MAPS:
            raise ValueError(f"integral_map must be one of {INTEGRAL_MAPS}, got {integral_map!r}")
        if action_mode not in ACTION_MODES:
            raise ValueError(f"action_mode must be one of {ACTION_MODES}, got {action_mode!r}")
        slices = _integral_slices(integral_period, agent_period, n_sub, action_mode)
        if not (_is_finite_number(integral_dead_zone) and 0.0 <= integral_dead_zone < 1.0):
            raise ValueError(f"integral_dead_zone must be a number in [0, 1), got {integral_dead_zone!r}")
        if integral_dead_zone > 0 and integral_map != "linear":
            raise ValueError(f"integral_dead_zone needs integral_map='linear' got {integral_map!r}")
        if reward not in REWARD_MODES:
            raise ValueError(f"reward must be one of {REWARD_MODES}, got {reward!r}")
        raw = np.asarray(scenario.setpoint_bound if setpoint_bound is None else setpoint_bound)
        if raw.dtype.kind not in "iuf" or raw.shape not in ((), (3,)):
            raise ValueError(f"setpoint_bound must be None, a number or 3 numbers > 0 rad, got {setpoint_bound!r}")
        bound = np.broadcast_to(raw.astype(np.float64), 3).copy()
        if not np.all(np.isfinite(bound)) or np.any(bound <= 0):
            raise ValueError(f"setpoint_bound must be > 0 rad, got {setpoint_bound!r}")
        if not (math.isfinite(voltage_bound) and voltage_bound > 0):
            raise ValueError(f"voltage_bound must be > 0 V, got {voltage_bound!r}")
        for name, value in (
            ("cartesian_bound", cartesian_bound),
            ("cartesian_rate", cartesian_rate),
            ("integral_gain", integral_gain),
        ):
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be > 0, got {value!r}")
        if not (math.isfinite(residual_smoothing) and residual_smoothing >= 0):
            raise ValueError(f"residual_smoothing must be >= 0 s, got {residual_smoothing!r}")
        if num < 1:
            raise ValueError(f"num must be >= 1, got {num}")
        self.randomization = Randomization.from_arg(randomize)
        if self.randomization is not None and self.randomization.delay >= n_sub // slices:
            raise ValueError(
                f"randomize.delay must be < the agent period (or integral_period) in substeps ({n_sub // slices}), "
                f"got {self.randomization.delay}"
            )
        self.num = num
        self.agent_period = n_sub * dt
        self.n_sub = n_sub
        self.action_mode = action_mode
        self.bound = {
            "setpoint": bound,
            "voltage": np.full(3, float(voltage_bound)),
            "cartesian": np.full(3, float(cartesian_bound)),
            "integral": np.full(3, float(cartesian_bound)),
        }[action_mode]
        self.cartesian_rate = float(cartesian_rate)
        self.alpha = 1.0 if residual_smoothing == 0 else self.agent_period / (residual_smoothing + self.agent_period)
        self.weights = _checked_weights(weights or RewardWeights())
        self.privileged = privileged
        self.safety = safety or Safety(margin=0.0, z_min=0.05)
        self.obs_columns = observation_columns(observe, privileged)
        full_dim = OBS_DIM + (PRIVILEGED_FIELD[1] if privileged else 0)
        self._all_columns = len(self.obs_columns) == full_dim
        self.with_context = any(name in OBSERVATION_SETS[observe] for name in CONTEXT_NAMES)
        self.obs_dim = len(self.obs_columns) + (6 if self.with_context else 0)
        self.context_alpha = agent_period / (CONTEXT_TAU + agent_period)
        self.error_trend = np.zeros((num, 3))
        self.error_roughness_sq = np.zeros((num, 3))
        self.last_error = np.zeros((num, 3))
        self.observe = observe
        self.max_steps = int(math.ceil(scenario.duration / self.agent_period - 1e-9))
        self._dt = scenario.params.dt
        self.shadow = reward == "pd_relative"
        rows = num * (2 if self.shadow else 1)
        n_gust = int(math.ceil(scenario.duration / GUST_DT)) + 2
        self.mem = np.zeros((rows, MEM_WIDTH))
        view = {name: self.mem[:, sl] for name, sl in MEM.items()}
        self.states, self.plants, self.ctrls = view["state"], view["plant"], view["ctrl"]
        self.trajs, self.specs, self.aux = view["traj"], view["spec"], view["aux"]
        self.du, self.dth, self.dth_rate = view["du"], view["dth"], view["dth_rate"]
        self.residual = view["residual"][:num]  # applied residual / bound
        self.prev_action = view["prev_action"][:num]
        self.gusts = np.zeros((rows, n_gust, 3))
        self.steps = np.zeros(num, dtype=np.int64)
        self.full_obs = np.zeros((num, full_dim), dtype=np.float64)
        self.noise = np.zeros((num, self.max_steps + 1, 6))
        self.integral_slices = slices
        self.integral_period = self.agent_period / slices
        # camera noise of the integral loop's samples inside each agent period (slice 0 is the observation's)
        self.slice_noise = np.zeros((num, self.max_steps + 1, slices, 3) if slices > 1 else (num, 1, 1, 3))
        self.terms = np.zeros((num, len(TERM_NAMES)))
        self.reward = np.zeros(num)
        w = self.weights
        self.cfg = K.pack(
            CFG,
            CFG_WIDTH,
            mode=MODE_CODES[action_mode],
            alpha=self.alpha,
            period=self.agent_period,
            n_sub=n_sub,
            num=num,
            shadow=self.shadow,
            pos_noise=1.0,  # sensor noise is drawn pre-scaled per episode (see _draw_noise)
            vel_noise=1.0,
            duration=scenario.duration,
            privileged=privileged,
            bound=self.bound,
            weights=(w.tracking, w.error_scale, w.effort, w.rate, w.saturation, w.failure),
            cartesian_rate=self.cartesian_rate,
            integral_gain=float(integral_gain),
            integral_slices=slices,
            integral_dead_zone=float(integral_dead_zone),
        )
        self.integral_map = integral_map
        self.cfg[CFG["integral_log_range"]] = INTEGRAL_LOG_RANGE if integral_map == "log" else 0.0
        self.episodes: list[Episode | None] = [None] * num
        self.clipped = np.zeros(num, dtype=np.int64)

    # Reset ----------------------------------------------------------------------------------------
    def reset_one(self, i: int, rng: np.random.Generator, options: dict | None = None) -> None:
        """Draw and install a new episode in slot i (options may pin trajectory, disturbance, plant)."""
        options = dict(options or {})
        unknown = sorted(set(options) - {"trajectory", "disturbance", "plant", "disturbance_seed"})
        if unknown:
            raise ValueError(
                f"unknown reset option(s) {unknown}; valid: disturbance, disturbance_seed, plant, trajectory"
            )
        # drawn even when pinned: the seed's stream stays the same
        ep = draw_episode(self.scenario, rng, self.randomization)
        changes = {key: options[key] for key in ("trajectory", "disturbance", "plant") if options.get(key) is not None}
        if "plant" in changes:
            changes["randomised"] = randomised_values(changes["plant"], self.scenario, ep.noise_factor, ep.delay)
        if changes:
            ep = dataclasses.replace(ep, **changes)
        gust_rng = (
            rng if options.get("disturbance_seed") is None else np.random.default_rng(options["disturbance_seed"])
        )
        system = build_system(
            ep.plant,
            ep.trajectory,
            ep.disturbance,
            ep.controller,
            gust_rng,
            safety=self.safety,
            duration=self.scenario.duration,
            delay=ep.delay,
        )
        rows = [i, i + self.num] if self.shadow else [i]
        for r in rows:
            self.states[r] = system.state
            self.plants[r] = system.plant
            self.ctrls[r] = system.ctrl
            self.trajs[r] = system.traj
            self.specs[r] = system.spec
            self.gusts[r, : len(system.gust)] = system.gust[: self.gusts.shape[1]]
            self.aux[r] = self._initial_aux(ep, system.gust)
        self.episodes[i] = ep
        self.residual[i] = 0.0
        self.prev_action[i] = 0.0
        self.steps[i] = 0
        self.clipped[i] = 0
        self.du[rows] = 0.0
        self.dth[rows] = 0.0
        self.dth_rate[rows] = 0.0
        self._draw_noise(rng, i, ep.noise_factor)
        _observe(
            self.states[i : i + 1],
            self.plants[i : i + 1],
            self.trajs[i : i + 1],
            self.aux[i : i + 1],
            self.residual[i : i + 1],
            self.noise[i : i + 1],
            self.steps[i : i + 1],
            1.0,
            1.0,
            self.scenario.duration,
            self.privileged,
            self.full_obs[i : i + 1],
        )
        self.error_trend[i] = 0.0
        self.error_roughness_sq[i] = 0.0
        self.last_error[i] = self.full_obs[i, POS_ERROR]

    def _update_context(self) -> None:
        """Low-pass the camera error (its observed, scaled value) and its per-step change."""
        error = self.full_obs[:, POS_ERROR]
        a = self.context_alpha
        self.error_trend += a * (error - self.error_trend)
        self.error_roughness_sq += a * ((error - self.last_error) ** 2 - self.error_roughness_sq)
        self.last_error[:] = error

    def _initial_aux(self, ep: Episode, gust: np.ndarray) -> np.ndarray:
        """Observables at t = 0: the carrier rests on the start of its reference (homed encoders)."""
        aux = np.zeros(K.NA)
        model = ep.controller.model or ep.plant
        p, v, a = ep.trajectory(np.array([0.0]))
        theta = motor_angles(p[0], model)
        aux[K.AUX["p_ref"]] = p[0]
        aux[K.AUX["pd_ref"]] = v[0]
        aux[K.AUX["theta"]] = theta
        aux[K.AUX["theta_ref"]] = theta
        aux[K.AUX["theta_dot_ref"]] = jacobian(p[0], model, ep.controller.frame == "coupled") @ v[0]
        if ep.controller.feedforward:
            aux[K.AUX["u_pd"]] = ideal_voltage_along(p, v, a, model)[0]
        aux[K.AUX["wind"]] = ep.disturbance.evaluate(np.array([0.0]), gust)[0]
        return aux

    def _draw_noise(self, rng: np.random.Generator, i: int, factor: float = 1.0) -> None:
        """Sensor noise of a whole episode in metres and m/s, drawn at reset (one row per agent step)."""
        if self.scenario.position_noise > 0 or self.scenario.velocity_noise > 0:
            self.noise[i] = rng.standard_normal(self.noise[i].shape)
            self.noise[i, :, :3] *= self.scenario.position_noise * factor
            self.noise[i, :, 3:] *= self.scenario.velocity_noise * factor
            if self.integral_slices > 1:  # drawn after the observation's noise: without slices the stream is unchanged
                self.slice_noise[i] = rng.standard_normal(self.slice_noise[i].shape)
                self.slice_noise[i] *= self.scenario.position_noise * factor

    def _task_step(self, actions: np.ndarray) -> bool:
        """One compiled call for every system; False (nothing changed) when an action is not finite."""
        stepped = _task_step(
            actions,
            self.mem,
            self.gusts,
            self.noise,
            self.slice_noise,
            self.cfg,
            self.steps,
            self.clipped,
            self.full_obs,
            self.terms,
            self.reward,
        )
        if stepped and self.with_context:
            self._update_context()
        return stepped

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Advance every system by one agent period; returns reward, terminated, truncated.

        Observations are in :attr:`obs`, reward terms in ``self.terms`` (columns ``TERM_NAMES``).
        """
        a = np.array(actions, dtype=np.float64).reshape(self.num, 3)
        if not self._task_step(a):
            raise ValueError(f"action must be finite (no NaN or inf), got {np.asarray(actions).tolist()!r}")
        terminated = self.states[: self.num, S_STATUS] != 0.0
        truncated = (self.steps >= self.max_steps) & ~terminated
        return self.reward, terminated, truncated

    def step_one(self, action) -> tuple[float, bool, bool]:
        """:meth:`step` for a batch of one, returning plain Python values (the single env's hot path)."""
        a = np.array(action, dtype=np.float64).reshape(1, 3)
        if not self._task_step(a):
            raise ValueError(f"action must be finite (no NaN or inf), got {np.asarray(action).tolist()!r}")
        terminated = bool(self.mem[0, K.M_STATUS] != K.STATUS_OK)
        return float(self.reward[0]), terminated, (not terminated) and int(self.steps[0]) >= self.max_steps

    @property
    def obs(self) -> np.ndarray:
        """Current observations (num, obs_dim), float64: the selected columns of ``full_obs`` and, for
        observation sets with context fields, the error trend and roughness (clipped like the rest)."""
        obs = self.full_obs if self._all_columns else self.full_obs[:, self.obs_columns]
        if self.with_context:
            context = np.concatenate([self.error_trend, np.sqrt(self.error_roughness_sq)], axis=1)
            obs = np.concatenate([obs, np.clip(context, -OBS_CLIP, OBS_CLIP)], axis=1)
        return obs

    @property
    def status(self) -> np.ndarray:
        return self.states[: self.num, S_STATUS].astype(np.int64)

    def reward_terms(self, i: int) -> dict[str, float]:
        return dict(zip(TERM_NAMES, self.terms[i].tolist(), strict=True))

    def info_arrays(self) -> dict[str, np.ndarray]:
        """Per-system info (leading axis = system): positions (m), angles (rad), voltages (V), time (s)."""
        n = self.num
        ax = self.aux[:n].copy()
        st = self.states[:n].copy()
        info = {
            "t": st[:, S_STEP] * self.scenario.params.dt,
            "p": st[:, K.STATE["p"]],
            "p_ref": ax[:, K.AUX["p_ref"]],
            "theta": ax[:, K.AUX["theta"]],
            "theta_ref": ax[:, K.AUX["theta_ref"]],
            "u": ax[:, K.AUX["u"]],
            "saturation_fraction": ax[:, K.AUX["sat_frac"]],
            "saturated": ax[:, K.AUX["sat_frac"]] > 0,
            "tracking_error": np.sqrt(ax[:, K.A_MSE]),
            "max_error": ax[:, K.A_MAXE],
            "motor_error": np.sqrt(ax[:, K.A_MMSE]),
            "energy": ax[:, K.A_EN],
            "slack": ax[:, K.A_SLACK] > 0,
            "slack_fraction": ax[:, K.A_SLACK],
            "min_tension": ax[:, K.A_MINT],
            "clipped_actions": self.clipped.copy(),
        }
        if self.shadow:
            info["pd_tracking_error"] = np.sqrt(self.aux[n:, K.A_MSE])
        return info

    def info_one(self, i: int) -> dict:
        """Info of system i as plain values (the single env's info dict; the single env's hot path)."""
        ax = self.aux[i].copy()
        st = self.states[i]
        vals = ax.tolist()
        saturation = ax[_AUX_SAT]
        info = {
            "t": st[S_STEP] * self._dt,
            "p": st[_STATE_P].copy(),
            "p_ref": ax[_AUX_P_REF],
            "theta": ax[_AUX_THETA],
            "theta_ref": ax[_AUX_THETA_REF],
            "u": ax[_AUX_U],
            "saturation_fraction": saturation,
            "saturated": saturation > 0,
            "tracking_error": math.sqrt(vals[K.A_MSE]),
            "max_error": vals[K.A_MAXE],
            "motor_error": math.sqrt(vals[K.A_MMSE]),
            "energy": vals[K.A_EN],
            "slack": vals[K.A_SLACK] > 0,
            "slack_fraction": vals[K.A_SLACK],
            "min_tension": vals[K.A_MINT],
            "clipped_actions": int(self.clipped[i]),
            "termination_reason": K.STATUS_NAMES.get(int(vals[K.A_STATUS]), ""),
        }
        if self.shadow:
            info["pd_tracking_error"] = math.sqrt(self.aux[self.num + i, K.A_MSE])
        return info


MAX_AGENT_PERIOD = 1.0  # [s]; also never longer than the episode


def _integral_slices(integral_period: object, agent_period: float, n_sub: int, action_mode: str) -> int:
    """Samples of the integral loop per agent period (1 when ``integral_period`` is None)."""
    if integral_period is None:
        return 1
    if not _is_finite_number(integral_period) or integral_period <= 0:
        raise ValueError(f"integral_period must be None or a number > 0 s, got {integral_period!r}")
    if action_mode != "integral":  # the other modes have no integral loop (a registered formulation may carry it)
        return 1
    slices = round(agent_period / integral_period)
    if slices < 1 or abs(slices * integral_period - agent_period) > 1e-9 * agent_period or n_sub % slices:
        raise ValueError(
            f"integral_period must divide agent_period ({agent_period:g} s) into whole substeps, "
            f"got {integral_period!r}"
        )
    return slices


def _is_finite_number(value: object) -> bool:
    return (
        isinstance(value, (int, float, np.integer, np.floating))
        and not isinstance(value, bool)
        and math.isfinite(value)
    )


def _checked_weights(weights: RewardWeights) -> RewardWeights:
    """Every reward weight a finite number >= 0, the error scale > 0."""
    for name in RewardWeights.__dataclass_fields__:
        value = getattr(weights, name)
        if not _is_finite_number(value) or value < 0 or (name == "error_scale" and value == 0):
            rule = "> 0 m" if name == "error_scale" else ">= 0"
            raise ValueError(f"reward_weights.{name} must be a finite number {rule}, got {value!r}")
    return weights


def task_from_env_kwargs(num: int, kwargs: dict) -> TaskBatch:
    """A :class:`TaskBatch` from the env's keyword arguments (``reward_weights`` as a plain mapping).

    Shared by the single env, the native vector env and the SB3 adapter, so all three accept exactly
    the same arguments; an unknown one raises ``ValueError`` listing the valid ones.
    """
    import inspect

    kwargs = dict(kwargs)
    kwargs.pop("render_mode", None)
    weights = kwargs.pop("reward_weights", None)
    valid = set(inspect.signature(TaskBatch.__init__).parameters) - {"self", "num", "weights", "safety"}
    unknown = sorted(set(kwargs) - valid)
    if unknown:
        raise ValueError(f"unknown CPRD env argument(s) {unknown}; valid: {sorted(valid | {'reward_weights'})}")
    if weights is not None:
        if not isinstance(weights, dict):
            raise ValueError(f"reward_weights must be a mapping of {sorted(RewardWeights.__dataclass_fields__)}")
        fields = set(RewardWeights.__dataclass_fields__)
        bad = sorted(set(weights) - fields)
        if bad:
            raise ValueError(f"unknown reward weight(s) {bad}; valid: {sorted(fields)}")
        kwargs["weights"] = RewardWeights(**weights)
    return TaskBatch(num=num, **kwargs)


def termination_reason(status: int) -> str:
    """Name of a kernel status code ("" while the episode runs)."""
    return K.STATUS_NAMES.get(int(status), f"status_{status}")
