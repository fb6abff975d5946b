"""Physical parameters of the CPR-D robot (SI units, paper values as defaults).

Every constant the simulator uses lives in :class:`CPRDParams`. Values the paper does not give are
documented assumptions (see the field comments and ``MODEL.md``).
"""

from __future__ import annotations

import dataclasses
import numbers
from dataclasses import dataclass, field

import numpy as np

Triple = tuple[float, float, float]

# Segment-to-motor incidence (2.5): motor 1 winds h+m, motor 2 m+n, motor 3 k+h+m+n.
ROPE_INCIDENCE = np.array([[0, 1, 1, 0], [0, 0, 1, 1], [1, 1, 1, 1]], dtype=np.float64)
SEGMENT_NAMES = ("k", "h", "m", "n")
ROPE_MODELS = ("rigid", "elastic")
TRIPLE_FIELDS = ("winch_radius", "rotor_resistance", "back_emf", "torque_constant", "viscous_friction", "rotor_inertia")


def _real(value: object) -> float:
    """``value`` as a float; a ``TypeError`` for what is not a real number (str, bool, None, ...)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (numbers.Real, np.floating, np.integer)):
        raise TypeError(f"expected a number, got {value!r} ({type(value).__name__})")
    return float(value)


def _triple(value: float | Triple) -> Triple:
    if np.ndim(value) == 0:
        return (_real(value),) * 3
    out = tuple(_real(v) for v in np.asarray(value, dtype=object).ravel())
    if len(out) != 3 or np.ndim(value) != 1:
        raise ValueError(f"expected a scalar or 3 values, got {np.shape(value)}")
    return out  # type: ignore[return-value]


@dataclass(frozen=True)
class CPRDParams:
    """Constants of one CPR-D rig.

    Geometry: the four anchors are the upper corners of the box ``[0, d] x [0, s] x [-v, 0]`` (z up),
    K = (0,0,0), H = (d,0,0), M = (d,s,0), N = (0,s,0), each displaced by ``anchor_offsets`` (a real
    rig's calibration error; zero in the paper).

    Motor constants are per motor (3-tuples; a scalar is broadcast). Paper: Heinzmann SL100F with
    HFUC14-50-2A-GR gear, identical motors.

    :param d: box length along x [m] (paper 3.2).
    :param s: box width along y [m] (paper 2.2).
    :param v: box height, the carrier lives in z in [-v, 0) [m] (paper 2.0).
    :param winch_radius: winch radii R_1..R_3 [m] (paper 0.15).
    :param rotor_resistance: R_r [Ohm] (paper 0.917).
    :param back_emf: C_E [V/(rad/s)] (paper 3.3942).
    :param torque_constant: C_M [Nm/A] (paper 2.5194).
    :param viscous_friction: B_C [Nm/(rad/s)] (paper 0.0670).
    :param rotor_inertia: J_r, rotor plus gear box [kg m^2] (paper 1.5859).
    :param K_lp: PD position gain [V/rad] (paper 4200).
    :param K_lv: PD velocity gain [V/(rad/s)] (paper 130).
    :param carrier_mass: camera carrier mass [kg]. Assumption: the paper gives none; 10 kg.
    :param u_max: motor voltage limit [V]. Assumption: the paper reports saturation but no limit; 12 V
        makes Example 1 touch saturation under the paper's wind.
    :param load_share: the paper's diamond factor in O_d = diamond (J_d^T)^-1 (2.17); 0.5 in the paper
        (two parallel ropes). 1.0 is the value for which virtual work (2.14) holds exactly.
    :param dt: integration and local PD period [s] (paper 1e-4).
    :param g: gravitational acceleration [m/s^2].
    :param anchor_offsets: displacement of anchors K, H, M, N from the box corners [m], 4x3.
    :param rope_model: ``"rigid"`` (the paper: rope coordinates follow the geometry exactly) or
        ``"elastic"``: each motor has its own state (theta, theta_dot) and each rope is a spring-damper
        between the unstretched length it has paid out, R_k theta_k, and the geometric length
        x_k = (C L(p))_k, with generalized force f_k = EA (x_k - R_k theta_k) / (R_k theta_k) + damping.
        The segments carry T = C^T f; a segment that would push goes slack and carries nothing. The
        carrier is a point mass pulled by the segment tensions; every motor carries its rope's full
        force (the elastic model has no ``load_share``: its rigid limit is ``load_share = 1``).
    :param rope_stiffness: axial stiffness EA of each rope [N]. Assumption: 1e5 N, a 2-3 mm synthetic
        fibre (Dyneema-class) rope; a rope of length l then has spring rate EA / l.
    :param rope_damping: Kelvin-Voigt time constant tau of the rope material [s]: damping force
        (EA / l) tau * d(stretch)/dt. Assumption: 2e-3 s, i.e. 3-10 % of critical damping on the
        carrier's rope modes (5.5-16 Hz at the box centre; zeta = omega tau / 2).
    """

    d: float = 3.2
    s: float = 2.2
    v: float = 2.0
    winch_radius: Triple = (0.15, 0.15, 0.15)
    rotor_resistance: Triple = (0.917, 0.917, 0.917)
    back_emf: Triple = (3.3942, 3.3942, 3.3942)
    torque_constant: Triple = (2.5194, 2.5194, 2.5194)
    viscous_friction: Triple = (0.0670, 0.0670, 0.0670)
    rotor_inertia: Triple = (1.5859, 1.5859, 1.5859)
    K_lp: float = 4200.0
    K_lv: float = 130.0
    carrier_mass: float = 10.0
    u_max: float = 12.0
    load_share: float = 0.5
    dt: float = 1e-4
    g: float = 9.81
    anchor_offsets: tuple[Triple, Triple, Triple, Triple] = field(
        default=((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    )
    rope_model: str = "rigid"
    rope_stiffness: float = 1.0e5
    rope_damping: float = 2.0e-3

    def __post_init__(self) -> None:
        for name in TRIPLE_FIELDS:
            try:
                object.__setattr__(self, name, _triple(getattr(self, name)))
            except (TypeError, ValueError) as exc:
                raise ValueError(f"CPRDParams.{name}: {exc}") from None
        for f in dataclasses.fields(self):
            if f.name in TRIPLE_FIELDS or f.name in ("anchor_offsets", "rope_model"):
                continue
            try:
                object.__setattr__(self, f.name, _real(getattr(self, f.name)))
            except TypeError as exc:
                raise ValueError(f"CPRDParams.{f.name}: {exc}") from None
        if not isinstance(self.rope_model, str):
            raise ValueError(f"CPRDParams.rope_model must be one of {ROPE_MODELS}, got {self.rope_model!r}")
        raw = np.asarray(self.anchor_offsets)
        if raw.dtype.kind not in "iuf":
            raise ValueError(f"CPRDParams.anchor_offsets must be 4x3 numbers [m], got {self.anchor_offsets!r}")
        offsets = raw.astype(np.float64)
        if offsets.shape != (4, 3):
            raise ValueError(f"CPRDParams.anchor_offsets must be 4x3 (anchors K,H,M,N), got {offsets.shape}")
        object.__setattr__(self, "anchor_offsets", tuple(tuple(float(x) for x in row) for row in offsets))
        self._validate()

    def _validate(self) -> None:
        if self.rope_model not in ROPE_MODELS:
            raise ValueError(f"CPRDParams.rope_model must be one of {ROPE_MODELS}, got {self.rope_model!r}")
        positive = (
            "d",
            "s",
            "v",
            "K_lp",
            "K_lv",
            "carrier_mass",
            "u_max",
            "dt",
            "g",
            "winch_radius",
            "rotor_resistance",
            "back_emf",
            "torque_constant",
            "rotor_inertia",
            "rope_stiffness",
        )
        for f in dataclasses.fields(self):
            if f.name == "rope_model":
                continue
            values = np.ravel(np.asarray(getattr(self, f.name), dtype=np.float64))
            if not np.all(np.isfinite(values)):
                raise ValueError(f"CPRDParams.{f.name} must be finite, got {getattr(self, f.name)!r}")
            if f.name in positive and np.any(values <= 0.0):
                raise ValueError(f"CPRDParams.{f.name} must be > 0, got {getattr(self, f.name)!r}")
        if np.any(np.asarray(self.viscous_friction) < 0.0):
            raise ValueError(f"CPRDParams.viscous_friction must be >= 0, got {self.viscous_friction!r}")
        if self.rope_damping < 0.0:
            raise ValueError(f"CPRDParams.rope_damping must be >= 0 s, got {self.rope_damping!r}")
        if not 0.0 < self.load_share <= 1.0:
            raise ValueError(f"CPRDParams.load_share must be in (0, 1], got {self.load_share!r}")
        if self.dt > 1e-2:
            raise ValueError(f"CPRDParams.dt must be in (0, 0.01] s, got {self.dt!r}")
        if np.max(np.abs(self.anchor_offsets)) > 0.25 * min(self.d, self.s):
            raise ValueError(
                f"CPRDParams.anchor_offsets must stay within 0.25*min(d, s) = {0.25 * min(self.d, self.s)} m"
            )

    # Derived quantities -------------------------------------------------------------------------
    @property
    def anchors(self) -> np.ndarray:
        """Anchor positions K, H, M, N as a (4, 3) array [m]."""
        corners = np.array([[0, 0, 0], [self.d, 0, 0], [self.d, self.s, 0], [0, self.s, 0]], dtype=np.float64)
        return corners + np.asarray(self.anchor_offsets)

    @property
    def G_v(self) -> np.ndarray:
        """Motor inertia characteristic G_v = J_r R_r / C_M (2.9) [V s^2/rad]."""
        return np.asarray(self.rotor_inertia) * np.asarray(self.rotor_resistance) / np.asarray(self.torque_constant)

    @property
    def L_v(self) -> np.ndarray:
        """Motor damping characteristic L_v = R_r B_C / C_M + C_E (2.9) [V s/rad]."""
        return np.asarray(self.rotor_resistance) * np.asarray(self.viscous_friction) / np.asarray(
            self.torque_constant
        ) + np.asarray(self.back_emf)

    @property
    def S_v(self) -> np.ndarray:
        """Motor geometric characteristic S_v = R_r / C_M (2.9) [V/(N m)]."""
        return np.asarray(self.rotor_resistance) / np.asarray(self.torque_constant)

    @property
    def R(self) -> np.ndarray:
        """Winch radii as an array [m]."""
        return np.asarray(self.winch_radius, dtype=np.float64)

    @property
    def box_low(self) -> np.ndarray:
        return np.array([0.0, 0.0, -self.v])

    @property
    def box_high(self) -> np.ndarray:
        return np.array([self.d, self.s, 0.0])

    def replace(self, **changes: object) -> CPRDParams:
        """A copy with some fields changed (validated); unknown names raise ``ValueError``."""
        names = {f.name for f in dataclasses.fields(self)}
        unknown = sorted(set(changes) - names)
        if unknown:
            raise ValueError(f"unknown CPRDParams field(s) {unknown}; valid fields: {sorted(names)}")
        return dataclasses.replace(self, **changes)

    def in_box(self, p: np.ndarray, margin: float = 0.0) -> bool:
        """True when ``p`` lies inside the workspace box shrunk by ``margin`` (z strictly below 0)."""
        p = np.asarray(p, dtype=np.float64)
        lo = self.box_low + margin
        hi = self.box_high - margin
        return bool(np.all(np.isfinite(p)) and np.all(p >= lo) and np.all(p <= hi) and p[2] < 0.0)

    def check_position(self, p: np.ndarray, name: str = "p", margin: float = 0.0) -> np.ndarray:
        """Validate a carrier position, raising ``ValueError`` with the allowed box when outside."""
        arr = np.asarray(p, dtype=np.float64)
        if arr.shape != (3,):
            raise ValueError(f"{name} must have shape (3,), got {arr.shape}")
        if not self.in_box(arr, margin):
            raise ValueError(
                f"{name}={arr.tolist()} is outside the workspace: allowed x in [{margin:g}, {self.d - margin:g}], "
                f"y in [{margin:g}, {self.s - margin:g}], z in [{-self.v + margin:g}, {-max(margin, 0.0):g}) m"
            )
        return arr


def paper_params(**overrides: object) -> CPRDParams:
    """The paper's rig with the documented defaults, optionally overridden by field name."""
    return CPRDParams().replace(**overrides) if overrides else CPRDParams()


__all__ = ["CPRDParams", "ROPE_INCIDENCE", "ROPE_MODELS", "SEGMENT_NAMES", "paper_params"]
