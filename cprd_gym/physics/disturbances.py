"""Disturbance forces acting on the carrier: none, the paper's wind, constant, and random gusts.

A :class:`Disturbance` is the sum of a constant force, two sines (the paper's wind is
``W(t) = [100 (sin 4 pi t + sin 32 pi t), 0, 0]`` N) and a seeded random gust process. Gusts are a
first-order Gauss-Markov process per axis (the longitudinal Dryden form): a stationary coloured noise
with standard deviation ``gust_intensity`` [N] and corner frequency ``gust_bandwidth`` [Hz], sampled at
``GUST_RATE`` and linearly interpolated by the kernel at every substep. All randomness comes from the
``numpy.random.Generator`` passed to :meth:`Disturbance.sample`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cprd_gym.physics.kernel import SPEC, SPEC_WIDTH, ar1_filter, pack

GUST_DT = 1e-3  # gust samples every 1 ms; gust bandwidths are a few Hz at most


@dataclass(frozen=True)
class Disturbance:
    """Wind force model [N] (z up).

    :param constant: steady force (3,) [N].
    :param sine_amplitude: amplitude per axis of ``sin(2 pi f1 t) + sin(2 pi f2 t)`` [N].
    :param sine_freqs: (f1, f2) [Hz].
    :param gust_intensity: standard deviation of the gust force per axis [N].
    :param gust_bandwidth: corner frequency of the gust process [Hz].
    """

    constant: tuple[float, float, float] = (0.0, 0.0, 0.0)
    sine_amplitude: tuple[float, float, float] = (0.0, 0.0, 0.0)
    sine_freqs: tuple[float, float] = (2.0, 16.0)
    gust_intensity: tuple[float, float, float] = (0.0, 0.0, 0.0)
    gust_bandwidth: float = 0.5

    def __post_init__(self) -> None:
        for name in ("constant", "sine_amplitude", "gust_intensity"):
            value = np.asarray(getattr(self, name), dtype=np.float64)
            if value.shape != (3,) or not np.all(np.isfinite(value)):
                raise ValueError(f"Disturbance.{name} must be 3 finite values, got {getattr(self, name)!r}")
            object.__setattr__(self, name, tuple(float(x) for x in value))
        if np.any(np.asarray(self.gust_intensity) < 0):
            raise ValueError(f"Disturbance.gust_intensity must be >= 0, got {self.gust_intensity!r}")
        if not 0 < self.gust_bandwidth < 0.5 / GUST_DT:
            raise ValueError(
                f"Disturbance.gust_bandwidth must be in (0, {0.5 / GUST_DT}) Hz, got {self.gust_bandwidth}"
            )

    @classmethod
    def none(cls) -> Disturbance:
        return cls()

    @classmethod
    def paper(cls, amplitude: float = 100.0) -> Disturbance:
        """The paper's wind: [A (sin 4 pi t + sin 32 pi t), 0, 0] N with A = 100 N."""
        return cls(sine_amplitude=(amplitude, 0.0, 0.0), sine_freqs=(2.0, 16.0))

    @classmethod
    def steady(cls, force) -> Disturbance:
        return cls(constant=tuple(force))

    @classmethod
    def gusts(cls, mean=(0.0, 0.0, 0.0), intensity=(30.0, 30.0, 10.0), bandwidth: float = 0.5) -> Disturbance:
        return cls(constant=tuple(mean), gust_intensity=tuple(intensity), gust_bandwidth=bandwidth)

    @property
    def has_gusts(self) -> bool:
        return any(x > 0 for x in self.gust_intensity)

    def sample(self, rng: np.random.Generator | None, duration: float) -> tuple[np.ndarray, np.ndarray]:
        """Draw one realisation: (spec array for the kernel, gust samples (n, 3) at ``GUST_DT``)."""
        n = int(np.ceil(duration / GUST_DT)) + 2
        if self.has_gusts:
            if rng is None:
                raise ValueError("a Disturbance with gusts needs a numpy Generator to sample from")
            gust = gauss_markov(rng, n, np.asarray(self.gust_intensity), self.gust_bandwidth, GUST_DT)
        else:
            gust = np.zeros((n, 3))
        spec = pack(
            SPEC,
            SPEC_WIDTH,
            constant=self.constant,
            sine_amplitude=self.sine_amplitude,
            f1=self.sine_freqs[0],
            f2=self.sine_freqs[1],
            gust_dt=GUST_DT,
            n_gust=n if self.has_gusts else 0,
            has_sine=float(any(a != 0 for a in self.sine_amplitude)),
        )
        return spec, gust

    def evaluate(self, t: np.ndarray, gust: np.ndarray | None = None) -> np.ndarray:
        """Force at times t (numpy), given the gust samples of one realisation."""
        t = np.atleast_1d(np.asarray(t, dtype=np.float64))
        f1, f2 = self.sine_freqs
        w = np.asarray(self.constant) + np.outer(
            np.sin(2 * np.pi * f1 * t) + np.sin(2 * np.pi * f2 * t), self.sine_amplitude
        )
        if self.has_gusts and gust is not None:
            k = np.clip(t / GUST_DT, 0, len(gust) - 1.000001)
            i = np.floor(k).astype(int)
            frac = (k - i)[:, None]
            w = w + gust[i] * (1 - frac) + gust[i + 1] * frac
        return w


def gauss_markov(rng: np.random.Generator, n: int, sigma: np.ndarray, bandwidth: float, dt: float) -> np.ndarray:
    """Stationary first-order Gauss-Markov samples, exact discretisation, shape (n, 3)."""
    a = np.exp(-2 * np.pi * bandwidth * dt)
    noise = rng.standard_normal((n, 3)) * np.sqrt(1 - a * a)
    return ar1_filter(noise, a, rng.standard_normal(3)) * sigma
