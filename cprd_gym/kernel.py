"""Compiled 10 kHz closed loop: plant dynamics, reference frame, local PD, saturation and wind.

Everything a substep needs is passed as flat float64 arrays whose layouts are defined below
(``P_*`` plant, ``Q_*`` controller model, ``S_*`` state, ``A_*`` per-call outputs, ``LOG_*`` log
channels). :func:`advance_batch` advances B independent systems by ``n_sub`` substeps in one call and
allocates only a few scratch values per call, never per substep.

The plant and the controller hold separate models of the rig: the plant is the truth, the
controller's reference frame (inverse kinematics, Jacobian, nominal voltage) uses its own anchors,
radii and motor constants, so calibration error can be simulated. Encoders measure the true motor
angles plus a constant offset (set by homing at the start pose).

Equations: see :mod:`cprd_gym.dynamics` (the numpy reference this kernel is tested against).
Integration: semi-implicit Euler at dt, as in the paper's 10 kHz loop. Rope models: ``rigid`` (the
paper; the motor angles follow the carrier's pose and the accelerations come from one exact 3x3 solve)
or ``elastic`` (motors and carrier each have their own state, coupled by spring-damper ropes with
explicit forces; ``n_inner`` semi-implicit Euler steps of dt / n_inner per control substep, chosen by
:func:`cprd_gym.simulator.elastic_inner_steps` so that stiff ropes stay stable while the PD and the
wind are held for the 10 kHz substep). An actuation delay of ``delay`` whole substeps shifts every
residual the agent sends by that much.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .trajectory import MAX_SEGMENTS, SEGMENT_WIDTH


def _layout(*names: tuple[str, int]) -> tuple[dict[str, slice | int], int]:
    out: dict[str, slice | int] = {}
    i = 0
    for name, width in names:
        out[name] = i if width == 1 else slice(i, i + width)
        i += width
    return out, i


# Plant vector -------------------------------------------------------------------------------------
PLANT, NP = _layout(
    ("anchors", 12),
    ("R", 3),
    ("Gv", 3),
    ("Lv", 3),
    ("Sv", 3),
    ("Rr", 3),
    ("CE", 3),
    ("mc", 1),
    ("share", 1),
    ("g", 1),
    ("umax", 1),
    ("dt", 1),
    ("box", 3),
    ("margin", 1),
    ("z_min", 1),
    ("det_min", 1),
    ("elastic", 1),
    ("EA", 1),
    ("tau", 1),
    ("n_inner", 1),
    ("delay", 1),
)
# Controller (reference frame) vector ---------------------------------------------------------------
CTRL, NQ = _layout(
    ("anchors", 12),
    ("R", 3),
    ("Gv", 3),
    ("Lv", 3),
    ("Sv", 3),
    ("mc", 1),
    ("share", 1),
    ("g", 1),
    ("Kp", 3),
    ("Kv", 3),
    ("coupled", 1),
    ("feedforward", 1),
    ("offset", 3),
)
# State vector ------------------------------------------------------------------------------------
# theta / theta_dot are the motors' own state, used by the elastic rope model only (the rigid model
# derives them from the carrier's pose); rate_prev / du_prev are the residuals still in the actuator
# pipeline when the plant has an actuation delay.
STATE, NS = _layout(
    ("p", 3),
    ("pd", 3),
    ("theta_ref", 3),
    ("step", 1),
    ("segment", 1),
    ("status", 1),
    ("theta", 3),
    ("theta_dot", 3),
    ("rate_prev", 3),
    ("du_prev", 3),
)
_S_TH, _S_THD = STATE["theta"].start, STATE["theta_dot"].start
_S_RATE_PREV, _S_DU_PREV = STATE["rate_prev"].start, STATE["du_prev"].start
# Per-call outputs --------------------------------------------------------------------------------
AUX, NA = _layout(
    ("p_ref", 3),
    ("pd_ref", 3),
    ("theta", 3),
    ("theta_dot", 3),
    ("theta_ref", 3),
    ("theta_dot_ref", 3),
    ("u", 3),
    ("u_pd", 3),
    ("sat_frac", 3),
    ("mse", 1),
    ("max_err", 1),
    ("min_tension", 1),
    ("slack_frac", 1),
    ("energy", 1),
    ("wind", 3),
    ("motor_mse", 1),
    ("substeps", 1),
    ("status", 1),
    ("u_nominal", 3),
    ("tensions", 4),
)
# Log channels ------------------------------------------------------------------------------------
LOG, NLOG = _layout(
    ("t", 1),
    ("p", 3),
    ("p_ref", 3),
    ("theta", 3),
    ("theta_ref", 3),
    ("theta_dot", 3),
    ("theta_dot_ref", 3),
    ("u", 3),
    ("u_ref", 3),
    ("F_m", 1),
    ("wind", 3),
    ("tensions", 4),
    ("p_dot", 3),
    ("p_dot_ref", 3),
    ("u_pd", 3),
    ("M_d", 3),
    ("M_d_ref", 3),
    ("F_m_ref", 1),
)

STATUS_OK, STATUS_NONFINITE, STATUS_LEFT_BOX, STATUS_ANCHOR_PLANE, STATUS_SINGULAR = 0, 1, 2, 3, 4
STATUS_NAMES = {
    STATUS_OK: "",
    STATUS_NONFINITE: "non_finite_state",
    STATUS_LEFT_BOX: "left_workspace",
    STATUS_ANCHOR_PLANE: "near_anchor_plane",
    STATUS_SINGULAR: "singular_pose",
}

# Integer offsets for numba (a slice's start), so the kernel reads named fields.
_P_A, _P_R, _P_GV, _P_LV, _P_SV, _P_RR, _P_CE = (PLANT[k].start for k in ("anchors", "R", "Gv", "Lv", "Sv", "Rr", "CE"))
_P_MC, _P_SH, _P_G, _P_UMAX, _P_DT = (PLANT[k] for k in ("mc", "share", "g", "umax", "dt"))
_P_BOX, _P_MARGIN, _P_ZMIN, _P_DETMIN = PLANT["box"].start, PLANT["margin"], PLANT["z_min"], PLANT["det_min"]
_P_ELASTIC, _P_EA, _P_TAU, _P_NINNER, _P_DELAY = (PLANT[k] for k in ("elastic", "EA", "tau", "n_inner", "delay"))
_Q_A, _Q_R, _Q_GV, _Q_LV, _Q_SV = (CTRL[k].start for k in ("anchors", "R", "Gv", "Lv", "Sv"))
_Q_MC, _Q_SH, _Q_G, _Q_COUPLED, _Q_FF = (CTRL[k] for k in ("mc", "share", "g", "coupled", "feedforward"))
_Q_KP, _Q_KV, _Q_OFF = CTRL["Kp"].start, CTRL["Kv"].start, CTRL["offset"].start
_A = {k: (v.start if isinstance(v, slice) else v) for k, v in AUX.items()}
_L = {k: (v.start if isinstance(v, slice) else v) for k, v in LOG.items()}
A_P_REF, A_PD_REF, A_TH, A_THD, A_THR, A_THDR = (
    _A[k] for k in ("p_ref", "pd_ref", "theta", "theta_dot", "theta_ref", "theta_dot_ref")
)
A_U, A_UPD, A_SAT, A_MSE, A_MAXE, A_MINT = (_A[k] for k in ("u", "u_pd", "sat_frac", "mse", "max_err", "min_tension"))
A_SLACK, A_EN, A_W, A_MMSE, A_NSUB, A_STATUS, A_UNOM, A_T = (
    _A[k] for k in ("slack_frac", "energy", "wind", "motor_mse", "substeps", "status", "u_nominal", "tensions")
)
L_T, L_P, L_PR, L_TH, L_THR, L_THD, L_THDR, L_U, L_UR, L_FM, L_W, L_TEN, L_PD, L_PDR, L_UPD = (
    _L[k]
    for k in (
        "t",
        "p",
        "p_ref",
        "theta",
        "theta_ref",
        "theta_dot",
        "theta_dot_ref",
        "u",
        "u_ref",
        "F_m",
        "wind",
        "tensions",
        "p_dot",
        "p_dot_ref",
        "u_pd",
    )
)
L_MD, L_MDR, L_FMR = _L["M_d"], _L["M_d_ref"], _L["F_m_ref"]
SW = SEGMENT_WIDTH


@njit(cache=True, inline="always", error_model="numpy", fastmath={"contract", "arcp", "nsz", "reassoc"})
def _segment(traj, hint, seg):
    """Cache the constants of move ``hint``: t0, T, t_acc, length, v_max, a, unit direction, p0."""
    base = 1 + hint * SW
    dx, dy, dz = traj[base + 6] - traj[base + 3], traj[base + 7] - traj[base + 4], traj[base + 8] - traj[base + 5]
    length = math.sqrt(dx * dx + dy * dy + dz * dz)
    T, ta = traj[base + 1], traj[base + 2]
    seg[0], seg[1], seg[2], seg[3] = traj[base], T, ta, length
    seg[4] = length / (T - ta)
    seg[5] = seg[4] / ta
    inv = 1.0 / length if length > 0.0 else 0.0
    seg[6], seg[7], seg[8] = dx * inv, dy * inv, dz * inv
    seg[9], seg[10], seg[11] = traj[base + 3], traj[base + 4], traj[base + 5]


@njit(cache=True, inline="always", error_model="numpy", fastmath={"contract", "arcp", "nsz", "reassoc"})
def _reference(t, traj, hint, seg, out):
    """Trapezoidal reference at t: writes p, p_dot, p_ddot into out[0:9]; returns the segment hint."""
    nseg = int(traj[0])
    moved = False
    while hint + 1 < nseg and t >= traj[1 + (hint + 1) * SW]:
        hint += 1
        moved = True
    if moved:
        _segment(traj, hint, seg)
    T, ta, length, vmax, acc = seg[1], seg[2], seg[3], seg[4], seg[5]
    tau = t - seg[0]
    if tau < 0.0:
        tau = 0.0
    if tau > T:
        tau = T
    s = length
    sd = 0.0
    sdd = 0.0
    if tau < ta:
        s = 0.5 * acc * tau * tau
        sd = acc * tau
        sdd = acc
    elif tau < T - ta:
        s = 0.5 * acc * ta * ta + vmax * (tau - ta)
        sd = vmax
    elif tau < T:
        r = T - tau
        s = length - 0.5 * acc * r * r
        sd = acc * r
        sdd = -acc
    for k in range(3):
        out[k] = seg[9 + k] + s * seg[6 + k]
        out[3 + k] = sd * seg[6 + k]
        out[6 + k] = sdd * seg[6 + k]
    return hint


@njit(cache=True, inline="always", error_model="numpy", fastmath={"contract", "arcp", "nsz", "reassoc"})
def _geometry(p0, p1, p2, v0, v1, v2, vec, a0, r0, L, U, J, jd):
    """Lengths, unit vectors, J = diag(1/R) C U and Jdot p_dot at p for velocity v.

    Anchors start at vec[a0], radii at vec[r0]. Fills L (4), U (4x3), J (3x3), jd (3).
    """
    vv = v0 * v0 + v1 * v1 + v2 * v2
    for j in range(4):
        x = p0 - vec[a0 + 3 * j]
        y = p1 - vec[a0 + 3 * j + 1]
        z = p2 - vec[a0 + 3 * j + 2]
        lj = math.sqrt(x * x + y * y + z * z)
        il = 1.0 / lj
        L[j] = lj
        U[j, 0] = x * il
        U[j, 1] = y * il
        U[j, 2] = z * il
        along = U[j, 0] * v0 + U[j, 1] * v1 + U[j, 2] * v2
        U[j, 3] = (vv - along * along) * il  # column 3 holds the Jdot contribution of segment j
        U[j, 4] = along  # column 4 holds L_dot_j
    i1, i2, i3 = 1.0 / vec[r0], 1.0 / vec[r0 + 1], 1.0 / vec[r0 + 2]
    for k in range(3):
        hm = U[1, k] + U[2, k]
        mn = U[2, k] + U[3, k]
        J[0, k] = hm * i1
        J[1, k] = mn * i2
        J[2, k] = (U[0, k] + hm + U[3, k]) * i3
    jd[0] = (U[1, 3] + U[2, 3]) * i1
    jd[1] = (U[2, 3] + U[3, 3]) * i2
    jd[2] = (U[0, 3] + U[1, 3] + U[2, 3] + U[3, 3]) * i3


@njit(cache=True, inline="always", error_model="numpy", fastmath={"contract", "arcp", "nsz", "reassoc"})
def _lengths(p0, p1, p2, v0, v1, v2, vec, a0, L, Ld):
    """Lengths L_j and their rates L_dot_j = u_j . v (all the coupled reference frame needs)."""
    for j in range(4):
        x = p0 - vec[a0 + 3 * j]
        y = p1 - vec[a0 + 3 * j + 1]
        z = p2 - vec[a0 + 3 * j + 2]
        lj = math.sqrt(x * x + y * y + z * z)
        L[j] = lj
        Ld[j] = (x * v0 + y * v1 + z * v2) / lj


@njit(cache=True, inline="always", error_model="numpy", fastmath={"contract", "arcp", "nsz", "reassoc"})
def _solve3(M, b, x):
    """x = M^-1 b by cofactors (M 3x3, well conditioned in the workspace)."""
    c00 = M[1, 1] * M[2, 2] - M[1, 2] * M[2, 1]
    c01 = M[1, 2] * M[2, 0] - M[1, 0] * M[2, 2]
    c02 = M[1, 0] * M[2, 1] - M[1, 1] * M[2, 0]
    det = M[0, 0] * c00 + M[0, 1] * c01 + M[0, 2] * c02
    idet = 1.0 / det
    x[0] = (
        c00 * b[0] + (M[0, 2] * M[2, 1] - M[0, 1] * M[2, 2]) * b[1] + (M[0, 1] * M[1, 2] - M[0, 2] * M[1, 1]) * b[2]
    ) * idet
    x[1] = (
        c01 * b[0] + (M[0, 0] * M[2, 2] - M[0, 2] * M[2, 0]) * b[1] + (M[0, 2] * M[1, 0] - M[0, 0] * M[1, 2]) * b[2]
    ) * idet
    x[2] = (
        c02 * b[0] + (M[0, 1] * M[2, 0] - M[0, 0] * M[2, 1]) * b[1] + (M[0, 0] * M[1, 1] - M[0, 1] * M[1, 0]) * b[2]
    ) * idet
    return det


@njit(cache=True, inline="always", error_model="numpy", fastmath={"contract", "arcp", "nsz", "reassoc"})
def _rope_force(x, k, v0, v1, v2, state, plant, J, ea, tau):
    """(generalized force, strain) of elastic rope coordinate k spanning the geometric length x."""
    r = plant[_P_R + k]
    xd = r * (J[k, 0] * v0 + J[k, 1] * v1 + J[k, 2] * v2)
    ell = r * state[_S_TH + k]
    stretch = x - ell
    return ea / ell * (stretch + tau * (xd - r * state[_S_THD + k])), stretch / ell


@njit(cache=True, inline="always", error_model="numpy", fastmath={"contract", "arcp", "nsz", "reassoc"})
def _elastic_step(p0, p1, p2, v0, v1, v2, state, plant, u, wind, L, U, J, jd, ten, fm, acc, thdd):
    """Elastic ropes: segment tensions, carrier and motor accelerations at the current state.

    Rope coordinate k has paid out the unstretched length l_k = R_k theta_k and spans x_k = (C L(p))_k;
    its spring-damper gives the generalized force f_k = (EA / l_k) (s_k + tau ds_k/dt), s_k = x_k - l_k.
    Like the rigid model's, f_k may be negative (motors 1 and 2 wind one side and unwind the other);
    what must not be negative is a segment tension T = C^T f. A segment that would push goes slack:
    its tension is 0, the carrier feels -sum_j T_j u_j of the remaining ones, and the winches feel the
    generalized forces closest to those tensions, (C C^T)^-1 C T. All taut, the winches feel the
    potential-consistent f_k + EA eps_k^2 / 2 (-dV/dl of V = EA s^2 / (2 l)), so that the undamped,
    frictionless system conserves energy exactly; the extra term is O(eps) relative (< 1e-3 here).
    Fills L, U, J, jd (geometry at p), ten (segment tensions), fm (winch forces), acc and thdd;
    returns the number of slack segments.
    """
    _geometry(p0, p1, p2, v0, v1, v2, plant, _P_A, _P_R, L, U, J, jd)
    ea = plant[_P_EA]
    tau = plant[_P_TAU]
    f0, e0 = _rope_force(L[1] + L[2], 0, v0, v1, v2, state, plant, J, ea, tau)
    f1, e1 = _rope_force(L[2] + L[3], 1, v0, v1, v2, state, plant, J, ea, tau)
    f2, e2 = _rope_force(L[0] + L[1] + L[2] + L[3], 2, v0, v1, v2, state, plant, J, ea, tau)
    ten[0] = f2
    ten[1] = f0 + f2
    ten[2] = f0 + f1 + f2
    ten[3] = f1 + f2
    slack = 0
    for j in range(4):
        if ten[j] < 0.0:
            ten[j] = 0.0
            slack += 1
    if slack == 0:
        fm[0] = f0 + 0.5 * ea * e0 * e0
        fm[1] = f1 + 0.5 * ea * e1 * e1
        fm[2] = f2 + 0.5 * ea * e2 * e2
    else:
        fm[0] = 0.5 * (ten[1] + ten[2] - ten[0] - ten[3])
        fm[1] = 0.5 * (ten[2] + ten[3] - ten[0] - ten[1])
        fm[2] = 0.75 * ten[0] + 0.25 * (ten[1] - ten[2] + ten[3])
    mc = plant[_P_MC]
    for c in range(3):
        pull = ten[0] * U[0, c] + ten[1] * U[1, c] + ten[2] * U[2, c] + ten[3] * U[3, c]
        acc[c] = (wind[c] - pull) / mc
    acc[2] -= plant[_P_G]
    for k in range(3):
        thdd[k] = (u[k] - plant[_P_LV + k] * state[_S_THD + k] + plant[_P_SV + k] * plant[_P_R + k] * fm[k]) / plant[
            _P_GV + k
        ]
    return slack


@njit(cache=True, error_model="numpy", fastmath={"contract", "arcp", "nsz", "reassoc"})
def advance(state, plant, ctrl, traj, spec, gust, du, dth, dth_rate, n_sub, aux, log, log_every):
    """Advance one system by up to ``n_sub`` substeps (stops early on a failure status).

    :param state: (NS,) system state, updated in place.
    :param plant, ctrl: (NP,), (NQ,) packed true plant and controller model.
    :param traj: packed :class:`~cprd_gym.trajectory.Trajectory`.
    :param spec, gust: packed disturbance (see :mod:`cprd_gym.disturbances`).
    :param du: (3,) voltage residual added to the PD output before saturation [V].
    :param dth: (3,) residual added to the PD's motor-angle reference at the first substep [rad].
    :param dth_rate: (3,) rate of that residual [rad/s]: it ramps as dth + dth_rate (t - t_start), so a
        new residual never steps. The rate is deliberately not added to the PD's velocity reference:
        residuals driven by noisy measurements would be differentiated into K_lv-amplified chatter,
        while the velocity term now damps fast residual changes.
    :param aux: (NA,) outputs of this call (last-substep values and chunk statistics).
    :param log: (n_log, NLOG) log rows, one every ``log_every`` substeps; pass an empty (0, NLOG) array
        to disable logging.
    """
    Lp = np.empty(4)
    Up = np.empty((4, 5))
    Jp = np.empty((3, 3))
    jdp = np.empty(3)
    Lq = np.empty(4)
    Ldq = np.empty(4)
    Uq = np.empty((4, 5))
    Jq = np.empty((3, 3))
    jdq = np.empty(3)
    M = np.empty((3, 3))
    b = np.empty(3)
    acc = np.empty(3)
    ref = np.empty(9)
    seg = np.empty(12)
    thr = np.empty(3)
    thdr = np.empty(3)
    unom = np.zeros(3)
    mdn = np.zeros(3)
    md = np.zeros(3)
    u = np.empty(3)
    upd = np.empty(3)
    thd = np.empty(3)
    th = np.empty(3)
    ten = np.empty(4)
    wind = np.empty(3)
    rope_t = np.zeros(4)  # elastic model: segment tensions
    rope_fm = np.zeros(3)  # elastic model: force of each rope on its winch
    thdd_e = np.zeros(3)  # elastic model: motor accelerations
    elastic = plant[_P_ELASTIC] > 0.5
    n_inner = int(plant[_P_NINNER]) if elastic else 1
    delay = int(plant[_P_DELAY])

    dt = plant[_P_DT]
    mc = plant[_P_MC]
    share = plant[_P_SH]
    g = plant[_P_G]
    umax = plant[_P_UMAX]
    coupled = ctrl[_Q_COUPLED] > 0.5
    ff = ctrl[_Q_FF] > 0.5
    n_log = log.shape[0]
    do_nominal = ff or n_log > 0
    has_sine = spec[10] > 0.5
    n_gust = int(spec[9])
    w1 = 2.0 * math.pi * spec[6]
    w2 = 2.0 * math.pi * spec[7]
    box_d, box_s, box_v = plant[_P_BOX], plant[_P_BOX + 1], plant[_P_BOX + 2]
    margin = plant[_P_MARGIN]
    z_min = plant[_P_ZMIN]

    irq0, irq1, irq2 = 1.0 / ctrl[_Q_R], 1.0 / ctrl[_Q_R + 1], 1.0 / ctrl[_Q_R + 2]
    ir0, ir1, ir2 = 1.0 / plant[_P_R], 1.0 / plant[_P_R + 1], 1.0 / plant[_P_R + 2]
    jr = np.empty(3)  # reflected rotor inertia / share
    drive = np.empty(3)  # 1 / (share S_v)
    inv_sv = np.empty(3)
    inv_rr = np.empty(3)
    rope = np.empty(3)  # 1 / (share R)
    for k in range(3):
        jr[k] = plant[_P_GV + k] / plant[_P_SV + k] / share
        drive[k] = 1.0 / (share * plant[_P_SV + k])
        inv_sv[k] = 1.0 / plant[_P_SV + k]
        inv_rr[k] = 1.0 / plant[_P_RR + k]
        rope[k] = 1.0 / (share * plant[_P_R + k])

    p0, p1, p2 = state[0], state[1], state[2]
    v0, v1, v2 = state[3], state[4], state[5]
    step = state[9]
    hint = int(state[10])
    status = int(state[11])
    _segment(traj, hint, seg)

    sat0 = 0.0
    sat1 = 0.0
    sat2 = 0.0
    sq_sum = 0.0
    max_err = 0.0
    min_t = math.inf
    slack = 0.0
    energy = 0.0
    mot_sq = 0.0
    done = 0
    for i in range(n_sub):
        if status != 0:
            break
        t = step * dt
        # Reference frame (controller's model) -----------------------------------------------------
        hint = _reference(t, traj, hint, seg, ref)
        if coupled:
            _lengths(ref[0], ref[1], ref[2], ref[3], ref[4], ref[5], ctrl, _Q_A, Lq, Ldq)
        if do_nominal or not coupled:
            _geometry(ref[0], ref[1], ref[2], ref[3], ref[4], ref[5], ctrl, _Q_A, _Q_R, Lq, Uq, Jq, jdq)
        if coupled:
            thr[0] = (Lq[1] + Lq[2]) * irq0
            thr[1] = (Lq[2] + Lq[3]) * irq1
            thr[2] = (Lq[0] + Lq[1] + Lq[2] + Lq[3]) * irq2
            thdr[0] = (Ldq[1] + Ldq[2]) * irq0
            thdr[1] = (Ldq[2] + Ldq[3]) * irq1
            thdr[2] = (Ldq[0] + Ldq[1] + Ldq[2] + Ldq[3]) * irq2
        else:
            for k in range(3):
                thr[k] = state[6 + k]
                thdr[k] = Jq[k, k] * ref[3 + k]
        if do_nominal:
            share_q = ctrl[_Q_SH]
            mcq = ctrl[_Q_MC]
            f0 = mcq * ref[6]
            f1 = mcq * ref[7]
            f2 = mcq * (ref[8] + ctrl[_Q_G])
            if coupled:
                for k in range(3):
                    for c in range(3):
                        M[k, c] = Jq[c, k]  # J^T
                b[0], b[1], b[2] = f0, f1, f2
                _solve3(M, b, acc)
                for k in range(3):
                    thdd = Jq[k, 0] * ref[6] + Jq[k, 1] * ref[7] + Jq[k, 2] * ref[8] + jdq[k]
                    mdn[k] = share_q * acc[k]
                    unom[k] = ctrl[_Q_GV + k] * thdd + ctrl[_Q_LV + k] * thdr[k] + ctrl[_Q_SV + k] * mdn[k]
            else:
                fk = (f0, f1, f2)
                for k in range(3):
                    thdd = Jq[k, k] * ref[6 + k]
                    mdn[k] = share_q * fk[k] / Jq[k, k]
                    unom[k] = ctrl[_Q_GV + k] * thdd + ctrl[_Q_LV + k] * thdr[k] + ctrl[_Q_SV + k] * mdn[k]
        # Plant geometry and measured motor state --------------------------------------------------
        if elastic:
            for k in range(3):
                th[k] = state[_S_TH + k] + ctrl[_Q_OFF + k]
                thd[k] = state[_S_THD + k]
        else:
            _geometry(p0, p1, p2, v0, v1, v2, plant, _P_A, _P_R, Lp, Up, Jp, jdp)
            th[0] = (Lp[1] + Lp[2]) * ir0 + ctrl[_Q_OFF]
            th[1] = (Lp[2] + Lp[3]) * ir1 + ctrl[_Q_OFF + 1]
            th[2] = (Lp[0] + Lp[1] + Lp[2] + Lp[3]) * ir2 + ctrl[_Q_OFF + 2]
            for k in range(3):
                thd[k] = Jp[k, 0] * v0 + Jp[k, 1] * v1 + Jp[k, 2] * v2
        # Local PD (2.19), residuals (delayed by `delay` substeps), saturation ----------------------
        for k in range(3):
            e0 = thr[k] - th[k]
            mot_sq += e0 * e0
            if i >= delay:
                e = e0 + dth[k] + dth_rate[k] * ((i - delay) * dt)
                duk = du[k]
            else:  # the previous ramp and voltage residual are still in the actuator's pipeline
                e = e0 + dth[k] + state[_S_RATE_PREV + k] * ((i - delay) * dt)
                duk = state[_S_DU_PREV + k]
            upd[k] = ctrl[_Q_KP + k] * e + ctrl[_Q_KV + k] * (thdr[k] - thd[k])
            if ff:
                upd[k] += unom[k]
            uk = upd[k] + duk
            if uk > umax:
                uk = umax
            elif uk < -umax:
                uk = -umax
            u[k] = uk
        sat0 += abs(u[0]) >= umax
        sat1 += abs(u[1]) >= umax
        sat2 += abs(u[2]) >= umax
        # Disturbance -------------------------------------------------------------------------------
        wind[0], wind[1], wind[2] = spec[0], spec[1], spec[2]
        if has_sine:
            sw = math.sin(w1 * t) + math.sin(w2 * t)
            wind[0] += spec[3] * sw
            wind[1] += spec[4] * sw
            wind[2] += spec[5] * sw
        if n_gust > 0:
            kf = t / spec[8]
            kg = int(kf)
            if kg > n_gust - 2:
                kg = n_gust - 2
                kf = kg + 1.0
            fr = kf - kg
            for k in range(3):
                wind[k] += gust[kg, k] * (1.0 - fr) + gust[kg + 1, k] * fr
        if elastic:
            # Elastic ropes: explicit forces; integrated below (n_inner steps of dt / n_inner)
            n_slack = _elastic_step(
                p0, p1, p2, v0, v1, v2, state, plant, u, wind, Lp, Up, Jp, jdp, rope_t, rope_fm, acc, thdd_e
            )
            for k in range(3):
                md[k] = -plant[_P_R + k] * rope_fm[k]
            for j in range(4):
                ten[j] = rope_t[j]
        else:
            # Coupled dynamics, solved exactly: (mc I + J^T diag(Jr/share) J) p_ddot = J^T drive + mc g + W
            for k in range(3):
                b[k] = (u[k] - plant[_P_LV + k] * thd[k] - plant[_P_GV + k] * jdp[k]) * drive[k]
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
            # Rope tensions from the motor balance (2.8): M_d = (u - G_v theta_ddot - L_v theta_dot) / S_v
            for k in range(3):
                thdd = Jp[k, 0] * acc[0] + Jp[k, 1] * acc[1] + Jp[k, 2] * acc[2] + jdp[k]
                md[k] = (u[k] - plant[_P_GV + k] * thdd - plant[_P_LV + k] * thd[k]) * inv_sv[k]
                b[k] = -md[k] * rope[k]  # generalized rope force f_k
            ten[0] = b[2]
            ten[1] = b[0] + b[2]
            ten[2] = b[0] + b[1] + b[2]
            ten[3] = b[1] + b[2]
            n_slack = 0
        tmin = min(min(ten[0], ten[1]), min(ten[2], ten[3]))
        if tmin < min_t:
            min_t = tmin
        if tmin < 0.0 or n_slack > 0:
            slack += 1.0
        # Statistics --------------------------------------------------------------------------------
        ex, ey, ez = p0 - ref[0], p1 - ref[1], p2 - ref[2]
        e2 = ex * ex + ey * ey + ez * ez
        sq_sum += e2
        if e2 > max_err:
            max_err = e2
        for k in range(3):
            energy += u[k] * (u[k] - plant[_P_CE + k] * thd[k]) * inv_rr[k]
        if n_log > 0 and i % log_every == 0 and i // log_every < n_log:
            row = log[i // log_every]
            row[L_T] = t
            fx = mc * acc[0] - wind[0]
            fy = mc * acc[1] - wind[1]
            fz = mc * (acc[2] + g) - wind[2]
            row[L_FM] = -(Up[2, 0] * fx + Up[2, 1] * fy + Up[2, 2] * fz)
            # F_m of the reference frame: nominal load force (no wind) on the model's m direction at p^o
            mq = ctrl[_Q_MC]
            row[L_FMR] = (
                -(
                    (ref[0] - ctrl[_Q_A + 6]) * mq * ref[6]
                    + (ref[1] - ctrl[_Q_A + 7]) * mq * ref[7]
                    + (ref[2] - ctrl[_Q_A + 8]) * mq * (ref[8] + ctrl[_Q_G])
                )
                / Lq[2]
            )
            for k in range(3):
                row[L_P + k] = (p0, p1, p2)[k]
                row[L_PR + k] = ref[k]
                row[L_PD + k] = (v0, v1, v2)[k]
                row[L_PDR + k] = ref[3 + k]
                row[L_TH + k] = th[k]
                row[L_THR + k] = thr[k]
                row[L_THD + k] = thd[k]
                row[L_THDR + k] = thdr[k]
                row[L_U + k] = u[k]
                row[L_UR + k] = unom[k]
                row[L_UPD + k] = upd[k]
                row[L_W + k] = wind[k]
                row[L_MD + k] = md[k]
                row[L_MDR + k] = mdn[k]
            for j in range(4):
                row[L_TEN + j] = ten[j]
        # Integrate (semi-implicit Euler) and check the new state -----------------------------------
        if not coupled:
            for k in range(3):
                state[6 + k] += thdr[k] * dt
        h = dt / n_inner  # the rigid model and default elastic ropes take one step of dt
        for r in range(n_inner):
            if r > 0:  # elastic ropes only: re-evaluate the rope forces at the inner state
                _elastic_step(
                    p0, p1, p2, v0, v1, v2, state, plant, u, wind, Lp, Up, Jp, jdp, rope_t, rope_fm, acc, thdd_e
                )
            v0 += acc[0] * h
            v1 += acc[1] * h
            v2 += acc[2] * h
            p0 += v0 * h
            p1 += v1 * h
            p2 += v2 * h
            if elastic:
                for k in range(3):
                    state[_S_THD + k] += thdd_e[k] * h
                    state[_S_TH + k] += state[_S_THD + k] * h
        step += 1.0
        done += 1
        det_j = (
            Jp[0, 0] * (Jp[1, 1] * Jp[2, 2] - Jp[1, 2] * Jp[2, 1])
            - Jp[0, 1] * (Jp[1, 0] * Jp[2, 2] - Jp[1, 2] * Jp[2, 0])
            + Jp[0, 2] * (Jp[1, 0] * Jp[2, 1] - Jp[1, 1] * Jp[2, 0])
        )
        if not (
            math.isfinite(p0)
            and math.isfinite(p1)
            and math.isfinite(p2)
            and math.isfinite(v0)
            and math.isfinite(v1)
            and math.isfinite(v2)
        ):
            status = 1
        elif p0 < margin or p0 > box_d - margin or p1 < margin or p1 > box_s - margin or p2 < -box_v + margin:
            status = 2
        elif p2 > -z_min:
            status = 3
        elif abs(det_j) < plant[_P_DETMIN]:
            status = 4

    if status == 0 or math.isfinite(p0 + p1 + p2 + v0 + v1 + v2):
        state[0], state[1], state[2] = p0, p1, p2
        state[3], state[4], state[5] = v0, v1, v2
    state[9] = step
    state[10] = hint
    state[11] = status
    for k in range(3):  # what the actuator pipeline holds for the next call's first `delay` substeps
        state[_S_RATE_PREV + k] = dth_rate[k]
        state[_S_DU_PREV + k] = du[k]
    n = max(done, 1)
    for k in range(3):
        aux[A_P_REF + k] = ref[k]
        aux[A_PD_REF + k] = ref[3 + k]
        aux[A_TH + k] = th[k]
        aux[A_THD + k] = thd[k]
        aux[A_THR + k] = thr[k]
        aux[A_THDR + k] = thdr[k]
        aux[A_U + k] = u[k]
        aux[A_UPD + k] = upd[k]
        aux[A_W + k] = wind[k]
        aux[A_UNOM + k] = unom[k]
    for j in range(4):
        aux[A_T + j] = ten[j]
    aux[A_SAT] = sat0 / n
    aux[A_SAT + 1] = sat1 / n
    aux[A_SAT + 2] = sat2 / n
    aux[A_MSE] = sq_sum / n
    aux[A_MAXE] = math.sqrt(max_err)
    aux[A_MINT] = min_t
    aux[A_SLACK] = slack / n
    aux[A_EN] = energy * dt
    aux[A_MMSE] = mot_sq / (3 * n)
    aux[A_NSUB] = done
    aux[A_STATUS] = status
    return done


NLOG_CONST = NLOG


@njit(cache=True, error_model="numpy", fastmath={"contract", "arcp", "nsz", "reassoc"})
def advance_batch(states, plants, ctrls, trajs, specs, gusts, du, dth, dth_rate, n_sub, aux):
    """Advance B independent systems (row b of every array) by ``n_sub`` substeps each."""
    empty_log = np.empty((0, NLOG_CONST))
    for b in range(states.shape[0]):
        advance(
            states[b],
            plants[b],
            ctrls[b],
            trajs[b],
            specs[b],
            gusts[b],
            du[b],
            dth[b],
            dth_rate[b],
            n_sub,
            aux[b],
            empty_log,
            1,
        )


@njit(cache=True, error_model="numpy", fastmath={"contract", "arcp", "nsz", "reassoc"})
def ar1_filter(noise, a, x0):
    """x[0] = x0, x[k] = a x[k-1] + noise[k]: the Gauss-Markov recursion, compiled."""
    x = np.empty_like(noise)
    x[0] = x0
    for k in range(1, noise.shape[0]):
        for c in range(noise.shape[1]):
            x[k, c] = a * x[k - 1, c] + noise[k, c]
    return x


# ==================================================================================================
# Batched task step (observation, residuals, reward). It lives in this file on purpose: numba's
# on-disk cache only watches the source file of each compiled function, so code that inlines the
# kernel must sit in the kernel's file, or an edit here would leave a stale compiled copy behind.
# ==================================================================================================
# Observation scales: each entry is divided by its scale, then clipped to +-OBS_CLIP.
E_POS, E_VEL, E_TH, E_THD = 0.01, 0.2, 0.01, 0.1
E_VREF, E_PREVIEW1, E_PREVIEW2, E_WIND = 0.5, 0.05, 0.15, 100.0
OBS_CLIP = 10.0
PREVIEW_NEAR, PREVIEW_FAR = 0.1, 0.3  # reference preview horizons in the observation [s]

_S_STEP = STATE["step"]
_S_STATUS = STATE["status"]
_P_DT = PLANT["dt"]
_P_UMAX = PLANT["umax"]
_P_BOX = PLANT["box"].start


@njit(cache=True, error_model="numpy")
def _reference_at(traj, t, seg, out):
    """Reference at an arbitrary time t (segment found from the start; ``seg`` is scratch)."""
    hint = 0
    nseg = int(traj[0])
    while hint + 1 < nseg and t >= traj[1 + (hint + 1) * SW]:
        hint += 1
    _segment(traj, hint, seg)
    _reference(t, traj, hint, seg, out)


@njit(cache=True, error_model="numpy")
def _observe(states, plants, trajs, aux, residual, noise, steps, pos_noise, vel_noise, duration, privileged, out):
    ref1 = np.empty(9)
    ref2 = np.empty(9)
    seg = np.empty(12)
    for b in range(out.shape[0]):
        st = states[b]
        ax = aux[b]
        pl = plants[b]
        o = out[b]
        t = st[_S_STEP] * pl[_P_DT]
        _reference_at(trajs[b], t + PREVIEW_NEAR, seg, ref1)
        _reference_at(trajs[b], t + PREVIEW_FAR, seg, ref2)
        umax = pl[_P_UMAX]
        box0 = _P_BOX
        j = min(steps[b], noise.shape[1] - 1)
        for k in range(3):
            p_meas = st[k] + pos_noise * noise[b, j, k]
            v_meas = st[3 + k] + vel_noise * noise[b, j, 3 + k]
            half = 0.5 * pl[box0 + k]
            centre = half if k < 2 else -half
            o[k] = (p_meas - ax[A_P_REF + k]) / E_POS
            o[3 + k] = (v_meas - ax[A_PD_REF + k]) / E_VEL
            o[6 + k] = (ax[A_TH + k] - ax[A_THR + k]) / E_TH
            o[9 + k] = (ax[A_THD + k] - ax[A_THDR + k]) / E_THD
            o[12 + k] = (ax[A_P_REF + k] - centre) / half
            o[15 + k] = ax[A_PD_REF + k] / E_VREF
            o[18 + k] = (ref1[k] - ax[A_P_REF + k]) / E_PREVIEW1
            o[21 + k] = (ref2[k] - ax[A_P_REF + k]) / E_PREVIEW2
            o[24 + k] = ax[A_UPD + k] / umax
            o[27 + k] = ax[A_SAT + k]
            o[30 + k] = residual[b, k]
            if privileged:
                o[34 + k] = ax[A_W + k] / E_WIND
        o[33] = min(t / duration, 1.0)
        for j in range(o.shape[0]):
            v = o[j]
            if not math.isfinite(v):
                o[j] = 0.0
            elif v > OBS_CLIP:
                o[j] = OBS_CLIP
            elif v < -OBS_CLIP:
                o[j] = -OBS_CLIP


# Column layout of TaskBatch.mem: one contiguous row per system, so that a step is one cheap call.
MEM, MEM_WIDTH = _layout(
    ("state", NS),
    ("plant", NP),
    ("ctrl", NQ),
    ("traj", 1 + MAX_SEGMENTS * SW),
    ("spec", 11),
    ("aux", NA),
    ("du", 3),
    ("dth", 3),
    ("dth_rate", 3),
    ("residual", 3),
    ("prev_action", 3),
)
_M = {k: (v.start, v.stop) for k, v in MEM.items()}
M_S0, M_S1 = _M["state"]
M_P0, M_P1 = _M["plant"]
M_Q0, M_Q1 = _M["ctrl"]
M_T0, M_T1 = _M["traj"]
M_W0, M_W1 = _M["spec"]
M_A0, M_A1 = _M["aux"]
M_DU, M_DTH, M_RATE, M_RES, M_PREV = (
    _M["du"][0],
    _M["dth"][0],
    _M["dth_rate"][0],
    _M["residual"][0],
    _M["prev_action"][0],
)
# Layout of the per-batch configuration vector.
MODE_SETPOINT, MODE_VOLTAGE, MODE_CARTESIAN, MODE_INTEGRAL = 0, 1, 2, 3
CFG, CFG_WIDTH = _layout(
    ("mode", 1),
    ("alpha", 1),
    ("period", 1),
    ("n_sub", 1),
    ("num", 1),
    ("shadow", 1),
    ("pos_noise", 1),
    ("vel_noise", 1),
    ("duration", 1),
    ("privileged", 1),
    ("bound", 3),
    ("weights", 6),
    ("cartesian_rate", 1),
    ("integral_gain", 1),
    ("integral_log_range", 1),
)


@njit(cache=True, error_model="numpy")
def _task_step(actions, mem, gusts, noise, cfg, steps, clipped, obs, terms, reward):
    """One agent step for every system: actions -> residuals -> kernel -> observation and reward.

    Returns False (changing nothing) when an action is not finite.
    """
    mode = int(cfg[0])
    alpha, period = cfg[1], cfg[2]
    cart_step = cfg[19] * period  # largest change of the Cartesian offset per step [m]
    n_sub, num = int(cfg[3]), int(cfg[4])
    shadow = cfg[5] > 0.5
    w_track, e_scale, w_effort, w_rate, w_sat, w_fail = cfg[13], cfg[14], cfg[15], cfg[16], cfg[17], cfg[18]
    for b in range(num):
        for k in range(3):
            if not math.isfinite(actions[b, k]):
                return False
    Lq = np.empty(4)
    Uq = np.empty((4, 5))
    Jq = np.empty((3, 3))
    jdq = np.empty(3)
    for b in range(num):
        row = mem[b]
        was_clipped = False
        for k in range(3):
            a = actions[b, k]
            if a > 1.0:
                a = 1.0
                was_clipped = True
            elif a < -1.0:
                a = -1.0
                was_clipped = True
            actions[b, k] = a
            res = row[M_RES + k]
            if mode == MODE_CARTESIAN:
                new = min(1.0, max(-1.0, res + a * cart_step / cfg[10 + k]))
            elif mode == MODE_INTEGRAL:
                # the action sets the gain of an integral loop on the camera error the agent just saw;
                # never negative (positive feedback), so no action can destabilise the outer loop
                if cfg[21] > 0.0:  # log map: k = integral_gain * exp(range (a - 1)), no dead zone
                    gain = cfg[20] * math.exp(cfg[21] * (a - 1.0))
                else:
                    gain = cfg[20] * max(a, 0.0)
                new = min(1.0, max(-1.0, res - gain * obs[b, k] * E_POS * period / cfg[10 + k]))
            else:
                new = res + alpha * (a - res)
            if mode == MODE_VOLTAGE:
                row[M_DU + k] = new * cfg[10 + k]
            elif mode == MODE_SETPOINT:
                row[M_DTH + k] = res * cfg[10 + k]
                row[M_RATE + k] = (new - res) * cfg[10 + k] / period
            row[M_RES + k] = new
        if mode == MODE_CARTESIAN or mode == MODE_INTEGRAL:
            # first-order map through the model's Jacobian at the reference: J_nom(p^o) dp. Unlike
            # IK(p^o + dp) - IK(p^o) it reaches every motor offset (Example 2 needs ones no nearby pose has).
            ctrl = row[M_Q0:M_Q1]
            p_ref = row[M_A0 + A_P_REF : M_A0 + A_P_REF + 3]
            _geometry(p_ref[0], p_ref[1], p_ref[2], 0.0, 0.0, 0.0, ctrl, _Q_A, _Q_R, Lq, Uq, Jq, jdq)
            for k in range(3):
                target = Jq[k, 0] * row[M_RES] * cfg[10] + Jq[k, 1] * row[M_RES + 1] * cfg[11]
                target += Jq[k, 2] * row[M_RES + 2] * cfg[12]
                start = row[M_DTH + k] + row[M_RATE + k] * period  # where the last ramp ended
                row[M_DTH + k] = start
                row[M_RATE + k] = (target - start) / period
        clipped[b] += was_clipped
    failed_before = np.empty(num, dtype=np.bool_)
    for b in range(num):  # the failure penalty is charged on the step that fails, not on later ones
        failed_before[b] = mem[b, M_S0 + _S_STATUS] != 0.0
    empty_log = np.empty((0, NLOG_CONST))
    for b in range(mem.shape[0]):
        row = mem[b]
        advance(
            row[M_S0:M_S1],
            row[M_P0:M_P1],
            row[M_Q0:M_Q1],
            row[M_T0:M_T1],
            row[M_W0:M_W1],
            gusts[b],
            row[M_DU : M_DU + 3],
            row[M_DTH : M_DTH + 3],
            row[M_RATE : M_RATE + 3],
            n_sub,
            row[M_A0:M_A1],
            empty_log,
            1,
        )
    for b in range(num):
        steps[b] += 1
    _observe(
        mem[:num, M_S0:M_S1],
        mem[:num, M_P0:M_P1],
        mem[:num, M_T0:M_T1],
        mem[:num, M_A0:M_A1],
        mem[:num, M_RES : M_RES + 3],
        noise,
        steps,
        cfg[6],
        cfg[7],
        cfg[8],
        cfg[9] > 0.5,
        obs,
    )
    for b in range(num):
        row = mem[b]
        track = -w_track * math.log1p(math.sqrt(row[M_A0 + A_MSE]) / e_scale)
        improvement = 0.0
        if shadow:
            improvement = w_track * math.log1p(math.sqrt(mem[num + b, M_A0 + A_MSE]) / e_scale) + track
            track = 0.0
        effort = 0.0
        rate = 0.0
        for k in range(3):
            effort += actions[b, k] * actions[b, k]
            d = actions[b, k] - row[M_PREV + k]
            rate += d * d
            row[M_PREV + k] = actions[b, k]
        sat = (row[M_A0 + A_SAT] + row[M_A0 + A_SAT + 1] + row[M_A0 + A_SAT + 2]) / 3.0
        terms[b, 0] = track
        terms[b, 1] = improvement
        terms[b, 2] = -w_effort * effort / 3.0
        terms[b, 3] = -w_rate * rate / 3.0
        terms[b, 4] = -w_sat * sat
        terms[b, 5] = -w_fail if row[M_S0 + _S_STATUS] != 0.0 and not failed_before[b] else 0.0
        reward[b] = terms[b, 0] + terms[b, 1] + terms[b, 2] + terms[b, 3] + terms[b, 4] + terms[b, 5]
    return True
