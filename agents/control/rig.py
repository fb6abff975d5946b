"""What a real rig runs around an exported residual policy (numpy, no torch; the context filter and the
guard reuse the env's own code, ``cprd_gym.task.batch.CONTEXT_TAU`` and ``cprd_gym.task.guard``, so cprd_gym is needed).

The ONNX file written by ``python -m agents.export`` maps one observation (float32, shape (1, n)) to
one action (float32, shape (1, 3), in [-1, 1]); observation normalisation is inside it. Around it,
every agent period, the rig does what the env does (``cprd_gym.physics.kernel.observe_batch`` and ``task_step``):

1. :func:`raw_fields`: its measurements, in SI units, into the observation's physical fields;
2. :func:`build_observation`: each field divided by its scale, clipped to +-clip, non-finite entries
   set to 0, the fields the policy was trained with selected in their order (all of it from the
   model's metadata, :class:`RigSpec`);
3. the policy: ``action = session.run(None, {"observation": obs[None]})[0][0]``;
4. :class:`Guard` (models trained with ``integral_guard=True``): the action of a held loop becomes 0 (gain 0;
   the same filters as the env's, :mod:`cprd_gym.task.guard`, on the rig's samples);
5. :class:`ResidualLoop`: the action drives the residual the PD gets over the next period, as in the
   env: ``integral`` and ``cartesian`` modes integrate a Cartesian offset dp of the reference (the PD's
   motor-angle reference gets J_model(p_ref) dp, ramped linearly across the period), ``setpoint`` a
   filtered motor-angle offset (ramped), ``voltage`` a filtered voltage added before saturation.

The paper's PD keeps running at its own rate (10 kHz) on the motor-angle reference theta^o plus the
offset; with a zero action the loop adds nothing, so the rig falls back to the PD.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

METADATA_PREFIX = "cprd."
# The modes whose residual is a Cartesian offset dp of the reference.
OFFSET_MODES = ("integral", "cartesian")
# Metadata of models exported before 2026-12-22 that this rig cannot run, with the value at which each
# changed nothing (docs/research/retired-options.md; such a model needs that revision's agents/rig.py).
RETIRED_ACTION_KEYS = {"integral_log_range": 0.0, "integral_dead_zone": 0.0, "integral_base_gain": 0.0}


@dataclass(frozen=True)
class RigSpec:
    """The conventions a rig must follow, as stored in the exported model's metadata.

    :param fields: observation fields in order: dicts with ``name``, ``size``, ``meaning``, ``unit``,
        ``scale`` (observation entry = value / scale, then clipped).
    :param clip: observation clip (entries are in [-clip, clip]).
    :param action_mode: ``integral``, ``cartesian``, ``setpoint`` or ``voltage``.
    :param bound: per-axis bound of the residual (m, m, rad, rad or V by mode).
    :param agent_period: seconds between two policy calls.
    :param cartesian_rate: offset rate at action 1 in ``cartesian`` mode [m/s].
    :param integral_gain: largest integral gain in ``integral`` mode [1/s]: k = integral_gain max(a, 0).
    :param alpha: filter coefficient of ``setpoint`` / ``voltage`` modes (1 = no filter).
    :param integral_guard: the model was trained with the env's integral guard: run :class:`Guard`.
    :param integral_axes: ``"shared"``: one gain for the three axes, from the mean of the clipped action
        (:meth:`ResidualLoop.step` takes it); ``"independent"``: a gain per axis.
    :param integral_engage_limit: the guard's latch [m] (``action.guard.engage_limit_m``); None: the
        guard's default (models exported before 2026-12-18).
    :param integral_period: sampling period of the ``integral`` mode's loop [s] (0: the agent period);
        with a shorter one the loop also integrates at the camera samples inside each agent period
        (:meth:`ResidualLoop.integrate`).
    :param extra: every other metadata entry (env id and arguments, PD gains, u_max, ...).
    """

    fields: tuple[dict, ...]
    clip: float
    action_mode: str
    bound: np.ndarray
    agent_period: float
    cartesian_rate: float
    integral_gain: float
    alpha: float
    extra: dict = field(default_factory=dict)
    integral_period: float = 0.0
    integral_guard: bool = False
    integral_engage_limit: float | None = None
    integral_axes: str = "independent"

    @property
    def ramp_period(self) -> float:
        """Seconds between two updates of the residual: the integral loop's sampling period, else the agent's."""
        if self.action_mode == "integral" and self.integral_period > 0:
            return self.integral_period
        return self.agent_period

    @property
    def integral_samples(self) -> int:
        """Camera samples the integral loop uses per agent period (1 + the :meth:`ResidualLoop.integrate` calls)."""
        return round(self.agent_period / self.ramp_period)

    @property
    def obs_dim(self) -> int:
        return sum(int(f["size"]) for f in self.fields)

    def field_slice(self, name: str) -> slice:
        """Columns of field ``name`` in the observation."""
        start = 0
        for f in self.fields:
            if f["name"] == name:
                return slice(start, start + int(f["size"]))
            start += int(f["size"])
        raise KeyError(f"observation has no field {name!r}; it has {[f['name'] for f in self.fields]}")

    @classmethod
    def from_metadata(cls, metadata: Mapping[str, str]) -> RigSpec:
        """From the ONNX model's metadata (``cprd.*`` keys, JSON values)."""
        meta = {k[len(METADATA_PREFIX) :]: json.loads(v) for k, v in metadata.items() if k.startswith(METADATA_PREFIX)}
        obs, action = meta.pop("observation"), meta.pop("action")
        retired = {k: v for k, v in action.items() if k in RETIRED_ACTION_KEYS and (v or 0.0) != RETIRED_ACTION_KEYS[k]}
        guard_gate = (action.get("guard") or {}).get("residual_gate", "engaged_saturation")
        if action["mode"] == "integral_setpoint" or retired or guard_gate != "engaged_saturation":
            raise ValueError(
                f"this model was exported with a retired formulation ({action['mode']}, {retired or guard_gate}); "
                "run it with the rig of revision 9d00fa8"
            )
        return cls(
            fields=tuple(obs["fields"]),
            clip=float(obs["clip"]),
            action_mode=action["mode"],
            bound=np.asarray(action["bound"], dtype=np.float64),
            agent_period=float(meta.pop("agent_period")),
            cartesian_rate=float(action["cartesian_rate"]),
            integral_gain=float(action["integral_gain"]),
            alpha=float(action["alpha"]),
            extra=meta,
            integral_period=float(action.get("integral_period") or 0.0),
            integral_guard=bool(action.get("integral_guard", False)),
            integral_engage_limit=(action.get("guard") or {}).get("engage_limit_m"),
            integral_axes=str(action.get("integral_axes", "independent")),
        )

    @classmethod
    def from_onnx(cls, path: str) -> RigSpec:
        import onnxruntime

        session = onnxruntime.InferenceSession(str(path), providers=["CPUExecutionProvider"])
        return cls.from_metadata(session.get_modelmeta().custom_metadata_map)


def raw_fields(
    p_meas: np.ndarray,
    v_meas: np.ndarray,
    p_ref: np.ndarray,
    v_ref: np.ndarray,
    p_ref_near: np.ndarray,
    p_ref_far: np.ndarray,
    theta: np.ndarray,
    theta_dot: np.ndarray,
    theta_ref: np.ndarray,
    theta_dot_ref: np.ndarray,
    u_pd: np.ndarray,
    u_max: float,
    saturation: np.ndarray,
    residual: np.ndarray,
    t: float,
    duration: float,
    box: np.ndarray,
    wind: np.ndarray | None = None,
) -> dict[str, np.ndarray]:
    """The observation's fields in physical units, from one period's measurements.

    :param p_meas: camera-measured carrier position [m] (frame: anchors at z = 0, box [0, d] x [0, s] x [-v, 0]).
    :param v_meas: measured carrier velocity [m/s].
    :param p_ref: reference position p^o(t) [m]; ``v_ref`` its velocity [m/s].
    :param p_ref_near: p^o(t + 0.1 s) [m]; ``p_ref_far``: p^o(t + 0.3 s) [m].
    :param theta: encoder motor angles [rad]; ``theta_dot`` their rates [rad/s].
    :param theta_ref: the PD's reference theta^o [rad] (without the residual); ``theta_dot_ref`` [rad/s].
    :param u_pd: the PD's output at the end of the last period [V]: K_lp (theta^o + motor offset - theta) +
        K_lv (theta_dot^o - theta_dot), plus u^o with feedforward, before the voltage residual and
        saturation; ``u_max`` the limit [V].
    :param saturation: fraction of the last period each motor was saturated.
    :param residual: the :class:`ResidualLoop`'s current residual / bound.
    :param t: time since the start of the task [s]; ``duration`` its length [s].
    :param box: workspace size (d, s, v) [m].
    :param wind: wind force on the carrier [N] (only for privileged policies).
    """
    half = 0.5 * np.asarray(box, dtype=np.float64)
    centre = np.array([half[0], half[1], -half[2]])
    p_ref = np.asarray(p_ref, dtype=np.float64)
    out = {
        "pos_error": np.asarray(p_meas) - p_ref,
        "vel_error": np.asarray(v_meas) - np.asarray(v_ref),
        "motor_error": np.asarray(theta) - np.asarray(theta_ref),
        "motor_rate_error": np.asarray(theta_dot) - np.asarray(theta_dot_ref),
        "ref_position": (p_ref - centre) / half,
        "ref_velocity": np.asarray(v_ref),
        "preview_0.1s": np.asarray(p_ref_near) - p_ref,
        "preview_0.3s": np.asarray(p_ref_far) - p_ref,
        "pd_command": np.asarray(u_pd) / u_max,
        "saturation": np.asarray(saturation),
        "residual": np.asarray(residual),
        "phase": np.array([min(t / duration, 1.0)]),
    }
    if wind is not None:
        out["wind"] = np.asarray(wind)
    return {k: np.asarray(v, dtype=np.float64).reshape(-1) for k, v in out.items()}


def build_observation(fields: Mapping[str, np.ndarray], spec: RigSpec) -> np.ndarray:
    """The policy's observation (float32, shape (obs_dim,)) from :func:`raw_fields`' output."""
    parts = []
    for f in spec.fields:
        if f["name"] not in fields:
            raise KeyError(
                f"observation field {f['name']!r} missing (the policy needs {[g['name'] for g in spec.fields]})"
            )
        parts.append(np.asarray(fields[f["name"]], dtype=np.float64) / float(f["scale"]))
    obs = np.concatenate(parts)
    obs = np.where(np.isfinite(obs), obs, 0.0)
    return np.clip(obs, -spec.clip, spec.clip).astype(np.float32)


class ContextFilter:
    """The context fields (``error_trend``, ``error_roughness``) of observation sets that have them:
    the camera error as the policy observes it (scaled and clipped), low-passed over CONTEXT_TAU, and
    the RMS of its change per period, low-passed the same way (``cprd_gym.task.batch.TaskBatch``).

    Call :meth:`reset` with the first period's ``pos_error`` [m], then :meth:`update` with each later
    period's, before building the observation; the returned fields are in metres.
    """

    def __init__(self, spec: RigSpec) -> None:
        from cprd_gym.task.batch import CONTEXT_TAU

        self.scale = next(float(f["scale"]) for f in spec.fields if f["name"] == "error_trend")
        self.clip = spec.clip
        self.alpha = spec.agent_period / (CONTEXT_TAU + spec.agent_period)
        self.reset(np.zeros(3))

    def _observed(self, pos_error: np.ndarray) -> np.ndarray:
        return np.clip(np.asarray(pos_error, dtype=np.float64) / self.scale, -self.clip, self.clip)

    def reset(self, pos_error: np.ndarray) -> dict[str, np.ndarray]:
        self.trend = np.zeros(3)
        self.roughness_sq = np.zeros(3)
        self.last = self._observed(pos_error)
        return self.fields()

    def update(self, pos_error: np.ndarray) -> dict[str, np.ndarray]:
        error = self._observed(pos_error)
        self.trend += self.alpha * (error - self.trend)
        self.roughness_sq += self.alpha * ((error - self.last) ** 2 - self.roughness_sq)
        self.last = error
        return self.fields()

    def fields(self) -> dict[str, np.ndarray]:
        return {"error_trend": self.trend * self.scale, "error_roughness": np.sqrt(self.roughness_sq) * self.scale}


class Guard:
    """The ``integral`` mode's runtime guard (:mod:`cprd_gym.task.guard`) on one rig's samples.

    Call :meth:`reset` with the first period's samples, then per period: ``action = guard.gate(policy
    action)`` before :meth:`ResidualLoop.step`, and :meth:`update` with the samples at the end of the
    period (what the next observation is built from). The PD's model (anchors, drum radii) defaults to
    the one in the model's metadata (``pd_model``); a rig passes its own calibrated model.

    :param spec: the exported model's :class:`RigSpec` (``integral_guard`` true).
    :param anchors: the PD model's anchors K, H, M, N [m] (4 x 3), the frame of :func:`raw_fields`.
    :param radii: the PD model's drum radii [m] (3).
    """

    def __init__(self, spec: RigSpec, anchors: np.ndarray | None = None, radii: np.ndarray | None = None) -> None:
        from cprd_gym.task.guard import ENGAGE_LIMIT, IntegralGuard

        if not spec.integral_guard:
            raise ValueError("Guard is for models exported with integral_guard=True (spec.integral_guard is false)")
        model = spec.extra.get("pd_model", {})
        self.anchors = np.asarray(model.get("anchors") if anchors is None else anchors, dtype=np.float64)
        self.radii = np.asarray(model.get("R") if radii is None else radii, dtype=np.float64)
        if self.anchors.shape != (4, 3) or self.radii.shape != (3,):
            raise ValueError(
                f"anchors must be 4 x 3 and radii 3 values, got {self.anchors.shape} and {self.radii.shape}"
            )
        limit = ENGAGE_LIMIT if spec.integral_engage_limit is None else float(spec.integral_engage_limit)
        self.filters = IntegralGuard(1, spec.agent_period, limit)

    @staticmethod
    def _measurement(p_meas, v_meas, p_ref, theta_dot, saturation):
        from cprd_gym.task.guard import Measurement

        p_meas = np.asarray(p_meas, dtype=np.float64).reshape(1, 3)
        return Measurement(
            position=p_meas,
            position_error=p_meas - np.asarray(p_ref, dtype=np.float64).reshape(1, 3),
            velocity=np.asarray(v_meas, dtype=np.float64).reshape(1, 3),
            motor_rate=np.asarray(theta_dot, dtype=np.float64).reshape(1, 3),
            saturation=np.asarray(saturation, dtype=np.float64).reshape(1, 3),
        )

    def reset(self, p_meas, v_meas, p_ref, theta_dot, saturation) -> None:
        """A new run: the first period's camera position [m] and velocity [m/s] (with their noise,
        unclipped), reference [m], encoder motor rates [rad/s] and saturated fractions."""
        first = self._measurement(p_meas, v_meas, p_ref, theta_dot, saturation)
        self.filters.reset_with(0, self.anchors, self.radii, first)

    def update(self, p_meas, v_meas, p_ref, theta_dot, saturation) -> None:
        """The samples at the end of a period (the arguments of :meth:`reset`)."""
        self.filters.update(self._measurement(p_meas, v_meas, p_ref, theta_dot, saturation))

    @property
    def holding(self) -> bool:
        """Whether the integral loop is held now (the env's ``info["integral_guard_holding"]``)."""
        return bool(self.filters.holding[0])

    def gate(self, action: np.ndarray) -> np.ndarray:
        """The action the loop gets: the action of gain 0 (zero) while held, else the policy's."""
        if self.holding:
            return np.zeros(3)
        return np.asarray(action, dtype=np.float64).reshape(3)


class ResidualLoop:
    """The loop an action drives, per agent period (``cprd_gym.physics.kernel.task_step``, one system).

    State: ``residual`` (the applied residual / bound, in [-1, 1] for the Cartesian modes) and, for the
    motor-angle modes, the ramp of the PD's motor-angle offset. Per period call :meth:`step` with the
    action, the observation the policy just saw and (Cartesian modes) the PD model's full Jacobian J_d
    at the current reference p_ref (also when its reference frame is uncoupled); then, over the next
    period, add to the PD:

    * ``integral`` / ``cartesian`` / ``setpoint``: to the motor-angle reference
      theta^o the offset ``ramp_start + ramp_rate * s`` for s in [0, period) (its rate is not fed to the PD's velocity
      reference);
    * ``voltage``: ``voltage_offset`` [V] to the PD's voltage, before saturation.

    In ``integral`` mode with an ``integral_period`` shorter than the agent period, the ramp lasts one
    integral period, and at each further camera sample of the agent period (``spec.integral_samples
    - 1`` of them) call :meth:`integrate` with the camera error and the Jacobian there; the gain stays
    the one the last action chose.

    :param spec: the exported model's :class:`RigSpec`.
    """

    def __init__(self, spec: RigSpec) -> None:
        self.spec = spec
        self.pos_error = spec.field_slice("pos_error") if spec.action_mode == "integral" else None
        self.reset()

    def reset(self) -> None:
        self.residual = np.zeros(3)
        self.previous = np.zeros(3)
        self._ramp_start = np.zeros(3)
        self._ramp_rate = np.zeros(3)
        self._gain = np.zeros(3)

    def step(self, action: np.ndarray, observation: np.ndarray, jacobian: np.ndarray | None = None) -> np.ndarray:
        """Advance by one period; returns the new residual / bound (also in ``self.residual``).

        :param action: the policy's output (clipped to [-1, 1]).
        :param observation: the observation the policy just saw (``integral`` mode reads its error).
        :param jacobian: the PD model's J_d at p_ref (3x3, [1/m]); required in the Cartesian and loop modes.
        """
        spec = self.spec
        if jacobian is None and spec.action_mode in OFFSET_MODES:
            raise ValueError(f"step needs the model Jacobian at p_ref in {spec.action_mode!r} mode")
        a = np.clip(np.asarray(action, dtype=np.float64).reshape(3), -1.0, 1.0)
        if not np.all(np.isfinite(a)):
            raise ValueError(f"action must be finite, got {a.tolist()}")
        if spec.action_mode == "integral" and spec.integral_axes == "shared":
            a = np.full(3, a.mean())  # as the env: clip, then one gain from the mean (a held loop's is off)
        self.previous = self.residual.copy()
        if spec.action_mode == "cartesian":
            new = np.clip(self.residual + a * spec.cartesian_rate * spec.agent_period / spec.bound, -1.0, 1.0)
        elif spec.action_mode == "integral":
            # the gain is never negative: no action turns the loop into positive feedback
            error = np.asarray(observation, dtype=np.float64)[self.pos_error] * self._pos_scale
            self._gain = spec.integral_gain * np.maximum(a, 0.0)
            new = self._integrated(error)
        elif spec.action_mode in ("setpoint", "voltage"):
            new = self.residual + spec.alpha * (a - self.residual)
        else:
            raise ValueError(
                f"action mode must be integral, cartesian, setpoint or voltage, got {spec.action_mode!r}"
            )
        self.residual = new
        self._update_ramp(jacobian)
        return new

    def integrate(self, pos_error: np.ndarray, jacobian: np.ndarray) -> np.ndarray:
        """One further sample of the ``integral`` loop inside an agent period: the camera error [m]
        measured now (clipped like the observed one) under the gain of the last :meth:`step`."""
        spec = self.spec
        if spec.action_mode != "integral" or spec.integral_samples < 2:
            raise ValueError("integrate is for the integral mode with an integral_period shorter than the agent period")
        clip = spec.clip * self._pos_scale
        error = np.clip(np.asarray(pos_error, dtype=np.float64).reshape(3), -clip, clip)
        self.previous = self.residual.copy()
        self.residual = self._integrated(error)
        self._update_ramp(jacobian)
        return self.residual

    def _integrated(self, error: np.ndarray) -> np.ndarray:
        """The residual after one sample of the integral loop on ``error`` [m] under the current gain."""
        spec = self.spec
        return np.clip(self.residual - self._gain * error * spec.ramp_period / spec.bound, -1.0, 1.0)

    @property
    def _pos_scale(self) -> float:
        return float(next(f["scale"] for f in self.spec.fields if f["name"] == "pos_error"))

    @property
    def cartesian_offset(self) -> np.ndarray:
        """Offset dp of the Cartesian reference [m] (``integral`` / ``cartesian`` modes)."""
        return self.residual * self.spec.bound

    @property
    def voltage_offset(self) -> np.ndarray:
        """Voltage added to the PD before saturation [V] (``voltage`` mode)."""
        return self.residual * self.spec.bound if self.spec.action_mode == "voltage" else np.zeros(3)

    @property
    def ramp_start(self) -> np.ndarray:
        """Motor-angle offset at the start of the coming period [rad]."""
        return self._ramp_start

    @property
    def ramp_rate(self) -> np.ndarray:
        """Its rate over the coming period [rad/s]."""
        return self._ramp_rate

    def _update_ramp(self, jacobian: np.ndarray | None) -> None:
        spec = self.spec
        if spec.action_mode == "setpoint":
            self._ramp_start = self.previous * spec.bound
            self._ramp_rate = (self.residual - self.previous) * spec.bound / spec.agent_period
        elif spec.action_mode in OFFSET_MODES:
            target = np.asarray(jacobian, dtype=np.float64) @ self.cartesian_offset  # J_d dp, first order in dp
            start = self._ramp_start + self._ramp_rate * spec.ramp_period  # where the last ramp ended
            self._ramp_start, self._ramp_rate = start, (target - start) / spec.ramp_period
