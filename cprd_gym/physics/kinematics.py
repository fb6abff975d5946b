"""KinCPRD-Solver: rope lengths, motor angles, Jacobian and forward kinematics (paper Sec. 2).

Plain numpy, one pose at a time; the compiled kernel (:mod:`cprd_gym.physics.kernel`) implements the same
formulas and is tested against these functions.

Convention: ``theta = C @ L(p) / R`` exactly (no per-motor offset), with C the incidence of (2.5).
"""

from __future__ import annotations

import numpy as np

from cprd_gym.physics.params import ROPE_INCIDENCE, CPRDParams


class KinematicsError(ValueError):
    """Forward kinematics failed: no convergence, or the pose left the workspace."""


def _pose(p: np.ndarray) -> np.ndarray:
    arr = np.asarray(p, dtype=np.float64)
    if arr.shape != (3,):
        raise ValueError(f"p must have shape (3,), got {arr.shape}")
    return arr


def rope_lengths(p: np.ndarray, params: CPRDParams) -> np.ndarray:
    """Segment lengths L = [k, h, m, n] (2.1) [m]."""
    return np.linalg.norm(_pose(p)[None, :] - params.anchors, axis=1)


def unit_vectors(p: np.ndarray, params: CPRDParams) -> np.ndarray:
    """Rows u_j = (p - A_j) / L_j, unit vectors from each anchor to the carrier, shape (4, 3)."""
    r = _pose(p)[None, :] - params.anchors
    return r / np.linalg.norm(r, axis=1)[:, None]


def motor_angles(p: np.ndarray, params: CPRDParams) -> np.ndarray:
    """Inverse kinematics theta(p) = C L(p) / R, integrated from (2.5) [rad]."""
    return ROPE_INCIDENCE @ rope_lengths(p, params) / params.R


def jacobian(p: np.ndarray, params: CPRDParams, coupled: bool = True) -> np.ndarray:
    """J_d of (2.6), theta_dot = J_d p_dot, [1/m], shape (3, 3).

    :param coupled: ``False`` returns the diagonal J_d(+) of Example 2 (3.1): J_d with its
        off-diagonal entries set to zero.
    """
    J = (ROPE_INCIDENCE @ unit_vectors(p, params)) / params.R[:, None]
    return J if coupled else np.diag(np.diag(J))


def jacobian_dot_p_dot(p: np.ndarray, p_dot: np.ndarray, params: CPRDParams) -> np.ndarray:
    """The term Jdot_d p_dot of theta_ddot = J_d p_ddot + Jdot_d p_dot [rad/s^2]."""
    U = unit_vectors(p, params)
    L = rope_lengths(p, params)
    v = np.asarray(p_dot, dtype=np.float64)
    along = U @ v
    return ROPE_INCIDENCE @ ((v @ v - along**2) / L) / params.R


def forward_kinematics(
    theta: np.ndarray,
    params: CPRDParams,
    p_guess: np.ndarray | None = None,
    tol: float = 1e-12,
    max_iter: int = 50,
) -> np.ndarray:
    """Carrier position p with motor_angles(p) = theta, by damped Newton on J_d.

    :param theta: motor angles [rad], shape (3,).
    :param p_guess: starting point; the box centre (at mid height) when ``None``.
    :raises KinematicsError: no convergence within ``max_iter``, or the iterate left the workspace.
    """
    target = np.asarray(theta, dtype=np.float64)
    if target.shape != (3,) or not np.all(np.isfinite(target)):
        raise ValueError(f"theta must be 3 finite values, got {theta!r}")
    p = np.array([params.d / 2, params.s / 2, -params.v / 2]) if p_guess is None else _pose(p_guess).copy()
    for _ in range(max_iter):
        residual = motor_angles(p, params) - target
        if np.max(np.abs(residual)) < tol:
            return p
        step = np.linalg.solve(jacobian(p, params), residual)
        scale = 1.0
        while scale > 1e-4:  # backtrack to stay strictly below the anchor plane
            candidate = p - scale * step
            if candidate[2] < 0.0:
                break
            scale *= 0.5
        p = candidate
        if not params.in_box(p, margin=-0.5 * min(params.d, params.s)):
            raise KinematicsError(
                f"forward kinematics left the workspace at p={p.tolist()} for theta={target.tolist()}"
            )
    residual = motor_angles(p, params) - target
    if np.max(np.abs(residual)) < max(tol, 1e-9):
        return p
    raise KinematicsError(
        f"forward kinematics did not converge in {max_iter} iterations (residual {np.max(np.abs(residual)):.3g} rad)"
    )


def condition_number(p: np.ndarray, params: CPRDParams) -> float:
    """2-norm condition number of J_d at p (grows without bound as z -> 0)."""
    return float(np.linalg.cond(jacobian(p, params)))
