"""The rope models: rigid ropes (the paper: one exact 3x3 solve for the accelerations) and elastic
ropes (spring-damper segments that may go slack, integrated in ``n_inner`` steps per substep)."""

from __future__ import annotations

import math

import numpy as np

from .geometry import _geometry, _solve3
from .jit import kernel_jit
from .layouts import *  # noqa: F403 (the packed layouts: every UPPER_CASE name here)


@kernel_jit(inline="always")
def _rope_force(x, k, v0, v1, v2, state, plant, J, ea, tau):
    """(generalized force, strain) of elastic rope coordinate k spanning the geometric length x."""
    r = plant[P_R + k]
    xd = r * (J[k, 0] * v0 + J[k, 1] * v1 + J[k, 2] * v2)
    ell = r * state[S_THETA + k]
    stretch = x - ell
    return ea / ell * (stretch + tau * (xd - r * state[S_THETA_DOT + k])), stretch / ell


# Slack segments of elastic ropes. Segment j (k, h, m, n) is spanned by the rope coordinates of column j of the
# incidence C of (2.5) (rows: rope 1 = h + m, rope 2 = m + n, rope 3 = k + h + m + n); SLACK_SETS lists every
# set of one to three segments that may be slack at once (-1 pads), four slack segments being no different from
# three (both leave f = 0, C having rank 3).
SEGMENT_ROPES = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [1.0, 1.0, 1.0], [0.0, 1.0, 1.0]])
SLACK_SETS = np.array(
    [[0, -1, -1], [1, -1, -1], [2, -1, -1], [3, -1, -1], [0, 1, -1], [0, 2, -1], [0, 3, -1], [1, 2, -1],
     [1, 3, -1], [2, 3, -1], [0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]], dtype=np.int64
)


@kernel_jit(inline="always")
def _gram(a, b, k0, k1, k2):
    """c_a^T diag(k) c_b for segments a, b."""
    ca, cb = SEGMENT_ROPES[a], SEGMENT_ROPES[b]
    return k0 * ca[0] * cb[0] + k1 * ca[1] * cb[1] + k2 * ca[2] * cb[2]


@kernel_jit(inline="always")
def _slack_candidate(row, e0, e1, e2, k0, k1, k2, r, g, sigma):
    """(f0, f1, f2, violation) when the segments of SLACK_SETS[row] are slack: their slack lengths
    sigma solve (C_S^T K C_S) sigma = -C_S^T K e and f = K (e + C_S sigma); violation > 0 says by how
    much a sigma or a taut segment's tension C^T f is negative (0: the KKT point); r, g, sigma are
    scratch (3, 3 x 3, 3)."""
    s = SLACK_SETS[row]
    for i in range(3):
        r[i] = 0.0
        if s[i] >= 0:
            c = SEGMENT_ROPES[s[i]]
            r[i] = -(k0 * c[0] * e0 + k1 * c[1] * e1 + k2 * c[2] * e2)
    for i in range(3):
        for j in range(3):
            if s[i] < 0 or s[j] < 0:  # a padded entry: identity, its sigma is 0
                g[i, j] = 1.0 if i == j else 0.0
            else:
                g[i, j] = _gram(s[i], s[j], k0, k1, k2)
    _solve3(g, r, sigma)
    y0, y1, y2 = 0.0, 0.0, 0.0
    worst = 0.0
    for i in range(3):
        if s[i] >= 0:
            c = SEGMENT_ROPES[s[i]]
            y0 += c[0] * sigma[i]
            y1 += c[1] * sigma[i]
            y2 += c[2] * sigma[i]
            worst = max(worst, -sigma[i])
    f0, f1, f2 = k0 * (e0 + y0), k1 * (e1 + y1), k2 * (e2 + y2)
    for j in range(4):
        if j != s[0] and j != s[1] and j != s[2]:
            c = SEGMENT_ROPES[j]
            worst = max(worst, -(c[0] * f0 + c[1] * f1 + c[2] * f2) / (k0 + k1 + k2))
    return f0, f1, f2, worst


@kernel_jit()
def slack_rope_forces(e0, e1, e2, k0, k1, k2, ten):
    """Generalized rope forces with slack segments: (f0, f1, f2, number of slack segments).

    Rope coordinate k has spring rate k_k = EA / l_k and effective stretch e_k (stretch plus tau times
    its rate). A slack segment j is one whose rope is longer than its chord by sigma_j >= 0, so
    every rope coordinate through it takes up sigma_j more rope: the ropes take the slack lengths that
    minimise the strain energy sum_k k_k (e + C sigma)_k^2 / 2, so f = K (e + C sigma), every segment
    tension T = C^T f is >= 0 and a slack segment's is 0 (the KKT conditions of that minimum). The
    carrier's force is then the gradient of a potential: without damping, slack conserves energy.
    Called only when some segment of the taut solution (sigma = 0) would push; fills ``ten`` with T.
    """
    best, b0, b1, b2 = math.inf, 0.0, 0.0, 0.0
    r, g, sigma = np.empty(3), np.empty((3, 3)), np.empty(3)
    for row in range(SLACK_SETS.shape[0]):
        f0, f1, f2, worst = _slack_candidate(row, e0, e1, e2, k0, k1, k2, r, g, sigma)
        if SLACK_SETS[row, 2] >= 0:  # three slack segments leave no force at all (C_S is invertible)
            f0, f1, f2 = 0.0, 0.0, 0.0
        if worst < best:
            best, b0, b1, b2 = worst, f0, f1, f2
            if worst <= 0.0:
                break
    ten[0] = b2
    ten[1] = b0 + b2
    ten[2] = b0 + b1 + b2
    ten[3] = b1 + b2
    slack = 0
    scale = 1e-12 * (k0 * abs(e0) + k1 * abs(e1) + k2 * abs(e2))  # rounding of the slack solve
    for j in range(4):
        if ten[j] <= scale:
            ten[j] = 0.0
            slack += 1
    return b0, b1, b2, slack


@kernel_jit(inline="always")
def _elastic_step(p0, p1, p2, v0, v1, v2, state, plant, inv_r, u, wind, L, U, J, jd, ten, fm, acc, thdd):
    """Elastic ropes: segment tensions, carrier and motor accelerations at the current state.

    Rope coordinate k has paid out the unstretched length l_k = R_k theta_k and spans x_k = (C L(p))_k;
    its spring-damper gives the generalized force f_k = (EA / l_k) (s_k + tau ds_k/dt), s_k = x_k - l_k.
    Like the rigid model's, f_k may be negative (motors 1 and 2 wind one side and unwind the other);
    what must not be negative is a segment tension T = C^T f. Where some segment would push, it goes
    slack: its rope is longer than its chord, so every rope coordinate through it takes up more rope,
    and the forces are those of :func:`slack_rope_forces` (T >= 0, 0 on the slack segments, the strain
    energy's minimum). The carrier feels -sum_j T_j u_j, the winches f_k + EA eps_k^2 / 2 with eps_k
    the coordinate's strain net of slack (-dV/dl of V = EA s^2 / (2 l)), so that the undamped,
    frictionless system conserves energy exactly, taut or slack; the extra term is O(eps) relative.
    Fills L, U, J, jd (geometry at p; ``inv_r`` the plant's inverse drum radii), ten (segment tensions),
    fm (winch forces), acc and thdd; returns the number of slack segments.
    """
    _geometry(p0, p1, p2, v0, v1, v2, plant, P_ANCHORS, inv_r, L, U, J, jd, False, L)
    ea = plant[P_EA]
    tau = plant[P_TAU]
    f0, e0 = _rope_force(L[1] + L[2], 0, v0, v1, v2, state, plant, J, ea, tau)
    f1, e1 = _rope_force(L[2] + L[3], 1, v0, v1, v2, state, plant, J, ea, tau)
    f2, e2 = _rope_force(L[0] + L[1] + L[2] + L[3], 2, v0, v1, v2, state, plant, J, ea, tau)
    ten[0] = f2
    ten[1] = f0 + f2
    ten[2] = f0 + f1 + f2
    ten[3] = f1 + f2
    slack = 0
    if ten[0] < 0.0 or ten[1] < 0.0 or ten[2] < 0.0 or ten[3] < 0.0:
        k0 = ea / (plant[P_R] * state[S_THETA])
        k1 = ea / (plant[P_R + 1] * state[S_THETA + 1])
        k2 = ea / (plant[P_R + 2] * state[S_THETA + 2])
        g0, g1, g2, slack = slack_rope_forces(f0 / k0, f1 / k1, f2 / k2, k0, k1, k2, ten)
        # the strain net of slack: the spring part of each coordinate's force, less what slack took off
        e0 += (g0 - f0) / k0 / (plant[P_R] * state[S_THETA])
        e1 += (g1 - f1) / k1 / (plant[P_R + 1] * state[S_THETA + 1])
        e2 += (g2 - f2) / k2 / (plant[P_R + 2] * state[S_THETA + 2])
        f0, f1, f2 = g0, g1, g2
    fm[0] = f0 + 0.5 * ea * e0 * e0
    fm[1] = f1 + 0.5 * ea * e1 * e1
    fm[2] = f2 + 0.5 * ea * e2 * e2
    mc = plant[P_MC]
    for c in range(3):
        pull = ten[0] * U[0, c] + ten[1] * U[1, c] + ten[2] * U[2, c] + ten[3] * U[3, c]
        acc[c] = (wind[c] - pull) / mc
    acc[2] -= plant[P_G]
    for k in range(3):
        thdd[k] = (u[k] - plant[P_LV + k] * state[S_THETA_DOT + k] + plant[P_SV + k] * plant[P_R + k] * fm[k]) / plant[
            P_GV + k
        ]
    return slack


@kernel_jit(inline="always")
def _rigid_dynamics(u, thd, plant, Jp, jdp, jr, drive, inv_sv, inv_sr, mc, g, wind, M, b, acc, md, ten):
    """Rigid ropes: (mc I + J^T diag(Jr/share) J) p_ddot = J^T drive + mc g + W, solved exactly, and the
    segment tensions from the motor balance (2.8), M_d = (u - G_v theta_ddot - L_v theta_dot) / S_v."""
    for k in range(3):
        b[k] = (u[k] - plant[P_LV + k] * thd[k] - plant[P_GV + k] * jdp[k]) * drive[k]
    for r in range(3):
        for c in range(r, 3):
            s_ = Jp[0, r] * Jp[0, c] * jr[0] + Jp[1, r] * Jp[1, c] * jr[1] + Jp[2, r] * Jp[2, c] * jr[2]
            if r == c:
                s_ += mc
            M[r, c] = s_
            M[c, r] = s_
    rhs0 = Jp[0, 0] * b[0] + Jp[1, 0] * b[1] + Jp[2, 0] * b[2] + wind[0]
    rhs1 = Jp[0, 1] * b[0] + Jp[1, 1] * b[1] + Jp[2, 1] * b[2] + wind[1]
    rhs2 = Jp[0, 2] * b[0] + Jp[1, 2] * b[1] + Jp[2, 2] * b[2] + wind[2] - mc * g
    b[0], b[1], b[2] = rhs0, rhs1, rhs2
    _solve3(M, b, acc)
    for k in range(3):
        thdd = Jp[k, 0] * acc[0] + Jp[k, 1] * acc[1] + Jp[k, 2] * acc[2] + jdp[k]
        md[k] = (u[k] - plant[P_GV + k] * thdd - plant[P_LV + k] * thd[k]) * inv_sv[k]
        b[k] = -md[k] * inv_sr[k]  # generalized rope force f_k
    ten[0] = b[2]
    ten[1] = b[0] + b[2]
    ten[2] = b[0] + b[1] + b[2]
    ten[3] = b[1] + b[2]


@kernel_jit(inline="always")
def _elastic_dynamics(
    p0, p1, p2, v0, v1, v2, state, plant, u, wind, plant_geometry, rope_t, rope_fm, acc, thdd, md, ten
):
    """Elastic ropes: explicit spring-damper forces (integrated in n_inner steps); returns slack count.
    ``plant_geometry`` = (L, U, J, jd, inverse drum radii)."""
    Lp, Up, Jp, jdp, inv_r = plant_geometry
    n_slack = _elastic_step(
        p0, p1, p2, v0, v1, v2, state, plant, inv_r, u, wind, Lp, Up, Jp, jdp, rope_t, rope_fm, acc, thdd
    )
    for k in range(3):
        md[k] = -plant[P_R + k] * rope_fm[k]
    for j in range(4):
        ten[j] = rope_t[j]
    return n_slack


@kernel_jit(inline="always")
def _integrate(p0, p1, p2, v0, v1, v2, state, plant, elastic, n_inner, h, u, wind, plant_geometry, rope, acc):
    """Semi-implicit Euler over one substep in ``n_inner`` steps of h (elastic ropes re-evaluate their
    forces at each inner state); ``plant_geometry`` = (L, U, J, jd, inverse drum radii), ``rope`` =
    (tensions, winch forces, motor accelerations)."""
    Lp, Up, Jp, jdp, inv_r = plant_geometry
    rope_t, rope_fm, thdd = rope
    for r in range(n_inner):
        if r > 0:  # elastic ropes only: re-evaluate the rope forces at the inner state
            _elastic_step(
                p0, p1, p2, v0, v1, v2, state, plant, inv_r, u, wind, Lp, Up, Jp, jdp, rope_t, rope_fm, acc, thdd
            )
        v0 += acc[0] * h
        v1 += acc[1] * h
        v2 += acc[2] * h
        p0 += v0 * h
        p1 += v1 * h
        p2 += v2 * h
        if elastic:
            for k in range(3):
                state[S_THETA_DOT + k] += thdd[k] * h
                state[S_THETA + k] += state[S_THETA_DOT + k] * h
    return p0, p1, p2, v0, v1, v2
