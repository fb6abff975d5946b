"""Scenario definitions: what varies from episode to episode, and how one episode is drawn.

A :class:`Scenario` is a frozen description (task layer, dm_control style); :func:`draw_episode`
turns it and a ``numpy.random.Generator`` into the plant, the controller's model, the reference and
the disturbance of one episode. All randomness comes from that generator.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .disturbances import Disturbance
from .dynamics import ideal_voltage_along
from .params import CPRDParams
from .simulator import ControllerConfig
from .trajectory import Trajectory, paper_line, random_point_to_point


@dataclass(frozen=True)
class Scenario:
    """One benchmark task.

    :param name: short id used in tables.
    :param duration: episode length [s].
    :param trajectory: ``"paper"`` (the paper's line) or ``"random"`` (point-to-point moves).
    :param speed: peak-speed range of random moves [m/s].
    :param feasible_fraction: a random reference is accepted only when the ideal system needs at most
        this fraction of u_max along it (otherwise its moves are slowed down and it is checked again).
    :param wind: ``"none"``, ``"paper"`` or ``"gusts"``.
    :param gust_intensity: standard deviation of the gust force per axis [N].
    :param gust_mean: the steady part of the gusts is uniform in +-gust_mean per axis [N].
    :param gust_bandwidth: corner frequency of the gusts [Hz].
    :param frame: the PD's reference frame, ``"coupled"`` or ``"uncoupled"`` (Example 2).
    :param feedforward: the PD adds the nominal voltage u^o.
    :param u_max: voltage limit of this task [V].
    :param mass_spread: relative uniform spread of the carrier mass (0.05 = +-5 %).
    :param motor_spread: relative uniform spread of each motor constant, per motor.
    :param anchor_error: standard deviation of the anchor positions in x, y (z gets a third) [m],
        unknown to the PD's reference frame.
    :param radius_error: relative standard deviation of the effective winch radii, unknown to the PD.
    :param position_noise: camera position noise (standard deviation per axis) [m].
    :param velocity_noise: carrier velocity estimate noise (standard deviation per axis) [m/s].
    :param setpoint_bound: default bound of the setpoint residual per motor [rad].
    :param params: the nominal rig (paper values unless changed).
    """

    name: str
    duration: float = 8.0
    trajectory: str = "random"
    speed: tuple[float, float] = (0.2, 0.5)
    feasible_fraction: float = 0.6
    wind: str = "gusts"
    gust_intensity: tuple[float, float, float] = (20.0, 20.0, 8.0)
    gust_mean: tuple[float, float, float] = (15.0, 15.0, 0.0)
    gust_bandwidth: float = 0.5
    frame: str = "coupled"
    feedforward: bool = False
    u_max: float = 12.0
    mass_spread: float = 0.0
    motor_spread: float = 0.0
    anchor_error: float = 0.0
    radius_error: float = 0.0
    position_noise: float = 0.0
    velocity_noise: float = 0.0
    setpoint_bound: tuple[float, float, float] = (0.5, 0.5, 0.5)
    params: CPRDParams = field(default_factory=CPRDParams)

    def __post_init__(self) -> None:
        if self.trajectory not in ("paper", "random"):
            raise ValueError(f"Scenario.trajectory must be 'paper' or 'random', got {self.trajectory!r}")
        if self.wind not in ("none", "paper", "gusts"):
            raise ValueError(f"Scenario.wind must be 'none', 'paper' or 'gusts', got {self.wind!r}")
        if self.duration <= 0:
            raise ValueError(f"Scenario.duration must be > 0 s, got {self.duration}")
        ControllerConfig(frame=self.frame)  # validates the frame name

    @property
    def nominal(self) -> CPRDParams:
        return self.params.replace(u_max=self.u_max)


@dataclass(frozen=True)
class Episode:
    """Everything one episode needs, drawn from a :class:`Scenario`."""

    plant: CPRDParams
    controller: ControllerConfig
    trajectory: Trajectory
    disturbance: Disturbance
    randomised: dict[str, float | list[float]]


def _spread(rng: np.random.Generator, value, rel: float) -> tuple[float, float, float]:
    return tuple(float(v) * (1.0 + rng.uniform(-rel, rel)) for v in np.broadcast_to(value, 3))


def draw_plant(scenario: Scenario, rng: np.random.Generator) -> CPRDParams:
    """The true rig of one episode: nominal with randomised mass, motors and calibration error."""
    nominal = scenario.nominal
    changes: dict[str, object] = {}
    if scenario.mass_spread > 0:
        changes["carrier_mass"] = nominal.carrier_mass * (
            1.0 + rng.uniform(-scenario.mass_spread, scenario.mass_spread)
        )
    if scenario.motor_spread > 0:
        for name in ("rotor_resistance", "back_emf", "torque_constant", "viscous_friction", "rotor_inertia"):
            changes[name] = _spread(rng, getattr(nominal, name), scenario.motor_spread)
    if scenario.anchor_error > 0:
        err = rng.normal(0.0, scenario.anchor_error, size=(4, 3)) * np.array([1.0, 1.0, 1.0 / 3.0])
        changes["anchor_offsets"] = tuple(
            tuple(row) for row in np.clip(err, -3 * scenario.anchor_error, 3 * scenario.anchor_error)
        )
    if scenario.radius_error > 0:
        rel = np.clip(rng.normal(0.0, scenario.radius_error, 3), -3 * scenario.radius_error, 3 * scenario.radius_error)
        changes["winch_radius"] = tuple(np.asarray(nominal.winch_radius) * (1.0 + rel))
    return nominal.replace(**changes) if changes else nominal


def peak_voltage_ratio(trajectory: Trajectory, params: CPRDParams, rate: float = 50.0) -> float:
    """Peak |u^o| / u_max that the ideal (model-exact, windless) system needs along the reference,
    sampled at ``rate`` Hz (the trapezoid's voltage is smooth within each phase)."""
    t = np.arange(0.0, trajectory.duration, 1.0 / rate)
    p, v, a = trajectory(t)
    return float(np.max(np.abs(ideal_voltage_along(p, v, a, params))) / params.u_max)


def draw_trajectory(scenario: Scenario, rng: np.random.Generator) -> Trajectory:
    if scenario.trajectory == "paper":
        return paper_line(duration=scenario.duration)
    lo, hi = scenario.speed
    for _ in range(8):
        traj = random_point_to_point(rng, scenario.nominal, scenario.duration, speed=(lo, hi))
        if peak_voltage_ratio(traj, scenario.nominal) <= scenario.feasible_fraction:
            return traj
        lo, hi = 0.8 * lo, 0.8 * hi
    return random_point_to_point(rng, scenario.nominal, scenario.duration, speed=(0.1, 0.15))


def draw_disturbance(scenario: Scenario, rng: np.random.Generator) -> Disturbance:
    if scenario.wind == "none":
        return Disturbance.none()
    if scenario.wind == "paper":
        return Disturbance.paper()
    mean = rng.uniform(-1.0, 1.0, 3) * np.asarray(scenario.gust_mean)
    return Disturbance.gusts(mean=tuple(mean), intensity=scenario.gust_intensity, bandwidth=scenario.gust_bandwidth)


def draw_episode(scenario: Scenario, rng: np.random.Generator) -> Episode:
    plant = draw_plant(scenario, rng)
    controller = ControllerConfig(frame=scenario.frame, feedforward=scenario.feedforward, model=scenario.nominal)
    trajectory = draw_trajectory(scenario, rng)
    disturbance = draw_disturbance(scenario, rng)
    return Episode(plant, controller, trajectory, disturbance, randomised_values(plant))


def randomised_values(plant: CPRDParams) -> dict[str, float | list[float]]:
    """The plant values a scenario may randomise, as plain numbers (returned in the reset info)."""
    return {
        "carrier_mass": plant.carrier_mass,
        "winch_radius": list(plant.winch_radius),
        "anchor_offsets": np.asarray(plant.anchor_offsets).ravel().tolist(),
        "rotor_resistance": list(plant.rotor_resistance),
        "back_emf": list(plant.back_emf),
        "torque_constant": list(plant.torque_constant),
        "viscous_friction": list(plant.viscous_friction),
        "rotor_inertia": list(plant.rotor_inertia),
    }


SCENARIOS: dict[str, Scenario] = {
    "default": Scenario(
        name="CPRD-v0",
        duration=8.0,
        mass_spread=0.05,
        motor_spread=0.03,
        anchor_error=0.03,
        radius_error=0.02,
        position_noise=0.002,
        velocity_noise=0.01,
        setpoint_bound=(0.25, 0.25, 0.25),
    ),
    "paper1": Scenario(name="CPRD-Paper1-v0", duration=4.0, trajectory="paper", wind="paper", frame="coupled"),
    "paper2": Scenario(
        name="CPRD-Paper2-v0",
        duration=4.0,
        trajectory="paper",
        wind="paper",
        frame="uncoupled",
        setpoint_bound=(1.5, 3.0, 8.0),
    ),
    "saturating": Scenario(
        name="CPRD-Saturating-v0",
        duration=6.0,
        speed=(0.7, 1.1),
        feasible_fraction=1.1,
        u_max=8.0,
        gust_intensity=(60.0, 60.0, 20.0),
        gust_mean=(30.0, 30.0, 0.0),
        gust_bandwidth=2.0,
        position_noise=0.002,
        velocity_noise=0.01,
    ),
}
