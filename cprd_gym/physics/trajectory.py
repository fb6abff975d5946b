"""Reference trajectories: sequences of straight trapezoidal-speed moves with holds in between.

A :class:`Trajectory` gives p, p_dot, p_ddot at any t (numpy, vectorised) and packs into a flat
array that the compiled kernel evaluates at every 10 kHz substep.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cprd_gym.physics.kernel import MAX_SEGMENTS, MOVE, SEGMENT_WIDTH, TRAJ_MOVES, TRAJ_N_MOVES, TRAJ_WIDTH
from cprd_gym.physics.params import CPRDParams

PAPER_START = (0.3, 1.8, -0.2)
PAPER_END = (0.9, 1.2, -0.9)
PAPER_PEAK_SPEED = 0.494
PAPER_MOVE_TIME = 3.0
PAPER_DURATION = 4.0


@dataclass(frozen=True)
class Move:
    """Straight move from ``p0`` to ``p1`` starting at ``t0``, lasting ``duration`` s, with equal
    acceleration and deceleration phases of ``t_acc`` s (trapezoidal speed)."""

    p0: tuple[float, float, float]
    p1: tuple[float, float, float]
    t0: float
    duration: float
    t_acc: float

    def __post_init__(self) -> None:
        if not (self.duration > 0 and 0 < self.t_acc <= 0.5 * self.duration):
            raise ValueError(
                f"Move needs duration > 0 and 0 < t_acc <= duration/2, got duration={self.duration}, t_acc={self.t_acc}"
            )

    @property
    def length(self) -> float:
        return float(np.linalg.norm(np.subtract(self.p1, self.p0)))

    @property
    def peak_speed(self) -> float:
        return self.length / (self.duration - self.t_acc)

    @classmethod
    def with_peak_speed(cls, p0, p1, t0: float, duration: float, peak_speed: float) -> Move:
        """Move whose trapezoid reaches ``peak_speed`` [m/s] and ends after ``duration`` [s]."""
        length = float(np.linalg.norm(np.subtract(p1, p0)))
        t_acc = duration - length / peak_speed
        if not 0 < t_acc <= duration / 2:
            raise ValueError(
                f"peak_speed={peak_speed} m/s cannot cover {length:.3f} m in {duration} s with a trapezoid; "
                f"allowed range ({length / duration:.4f}, {2 * length / duration:.4f}] m/s"
            )
        return cls(tuple(map(float, p0)), tuple(map(float, p1)), float(t0), float(duration), float(t_acc))


class Trajectory:
    """Piecewise reference made of :class:`Move` s (sorted, non-overlapping, chained end to start).

    Before the first move and after the last one the reference holds still.

    :param moves: the moves, in time order.
    :param duration: nominal episode length [s] (at least the end of the last move).
    """

    def __init__(self, moves: list[Move], duration: float | None = None) -> None:
        if not moves:
            raise ValueError("a Trajectory needs at least one Move")
        if len(moves) > MAX_SEGMENTS:
            raise ValueError(f"at most {MAX_SEGMENTS} moves per trajectory, got {len(moves)}")
        for a, b in zip(moves, moves[1:], strict=False):
            if b.t0 < a.t0 + a.duration - 1e-12:
                raise ValueError("moves overlap in time")
            if not np.allclose(a.p1, b.p0):
                raise ValueError("each move must start where the previous one ended")
        self.moves = list(moves)
        end = moves[-1].t0 + moves[-1].duration
        self.duration = float(end if duration is None else duration)
        if self.duration < end - 1e-12:
            raise ValueError(f"duration={self.duration} s ends before the last move ({end} s)")

    @property
    def start(self) -> np.ndarray:
        return np.asarray(self.moves[0].p0, dtype=np.float64)

    @property
    def end(self) -> np.ndarray:
        return np.asarray(self.moves[-1].p1, dtype=np.float64)

    def __call__(self, t: float | np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Reference position [m], velocity [m/s] and acceleration [m/s^2] at time(s) t."""
        t = np.asarray(t, dtype=np.float64)
        scalar = t.ndim == 0
        t = np.atleast_1d(t)
        p = np.tile(self.start, (t.size, 1))
        v = np.zeros_like(p)
        a = np.zeros_like(p)
        for m in self.moves:
            tau = t - m.t0
            active = tau >= 0
            if not np.any(active):
                continue
            s, sd, sdd = _trapezoid(np.clip(tau[active], 0.0, m.duration), m)
            e = (np.asarray(m.p1) - np.asarray(m.p0)) / max(m.length, 1e-300)
            p[active] = np.asarray(m.p0) + s[:, None] * e
            v[active] = sd[:, None] * e
            a[active] = sdd[:, None] * e
        if scalar:
            return p[0], v[0], a[0]
        return p, v, a

    def pack(self) -> np.ndarray:
        """Flat float64 array for the kernel: [n_moves, then one ``kernel.MOVE`` record per move]."""
        out = np.zeros(TRAJ_WIDTH)
        out[TRAJ_N_MOVES] = len(self.moves)
        for i, m in enumerate(self.moves):
            record = out[TRAJ_MOVES + i * SEGMENT_WIDTH : TRAJ_MOVES + (i + 1) * SEGMENT_WIDTH]
            for name, value in (("t0", m.t0), ("duration", m.duration), ("t_acc", m.t_acc), ("p0", m.p0), ("p1", m.p1)):
                record[MOVE[name]] = value
        return out


def _trapezoid(tau: np.ndarray, m: Move) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    length, T, ta = m.length, m.duration, m.t_acc
    vmax = length / (T - ta)
    acc = vmax / ta
    s = np.where(
        tau < ta,
        0.5 * acc * tau**2,
        np.where(tau < T - ta, 0.5 * acc * ta**2 + vmax * (tau - ta), length - 0.5 * acc * (T - tau) ** 2),
    )
    sd = np.where(tau < ta, acc * tau, np.where(tau < T - ta, vmax, acc * (T - tau)))
    sdd = np.where(tau < ta, acc, np.where(tau < T - ta, 0.0, -acc))
    sdd = np.where(tau >= T, 0.0, sdd)
    return s, sd, sdd


def paper_line(duration: float = PAPER_DURATION, move_time: float = PAPER_MOVE_TIME) -> Trajectory:
    """The paper's line (0.3, 1.8, -0.2) -> (0.9, 1.2, -0.9) m, peak 0.494 m/s, then hold."""
    move = Move.with_peak_speed(PAPER_START, PAPER_END, 0.0, move_time, PAPER_PEAK_SPEED)
    return Trajectory([move], duration)


def random_point_to_point(
    rng: np.random.Generator,
    params: CPRDParams,
    duration: float,
    margin: float = 0.3,
    z_top: float = 0.25,
    speed: tuple[float, float] = (0.2, 0.5),
    hold: tuple[float, float] = (0.3, 1.0),
    min_distance: float = 0.3,
    start: np.ndarray | None = None,
) -> Trajectory:
    """Random chain of point-to-point moves inside the box shrunk by ``margin``.

    Targets are uniform in ``[margin, d-margin] x [margin, s-margin] x [-v+margin, -z_top]``; each
    move's peak speed is uniform in ``speed`` [m/s] with an acceleration phase of a quarter of the
    move, and each move is followed by a hold uniform in ``hold`` [s]. Moves are added until
    ``duration`` is covered.
    """
    lo = np.array([margin, margin, -params.v + margin])
    hi = np.array([params.d - margin, params.s - margin, -z_top])
    if np.any(lo >= hi):
        raise ValueError(f"margin={margin} m and z_top={z_top} m leave no room in the box")
    p = rng.uniform(lo, hi) if start is None else np.asarray(start, dtype=np.float64)
    t = 0.0
    moves: list[Move] = []
    while t < duration and len(moves) < MAX_SEGMENTS:
        target = rng.uniform(lo, hi)
        for _ in range(20):
            if np.linalg.norm(target - p) >= min_distance:
                break
            target = rng.uniform(lo, hi)
        v = rng.uniform(*speed)
        length = float(np.linalg.norm(target - p))
        move_time = length / v / 0.75  # cruise for half the move, t_acc = move_time / 4
        moves.append(Move(tuple(p), tuple(target), t, move_time, move_time / 4))
        t += move_time + rng.uniform(*hold)
        p = target
    return Trajectory(moves, max(duration, moves[-1].t0 + moves[-1].duration))
