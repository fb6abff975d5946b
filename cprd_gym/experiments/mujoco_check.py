"""The elastic rope model against MuJoCo: statics, small oscillations, released and thrown carriers.

``python -m cprd_gym.experiments.mujoco_check --out docs/physics`` (needs the ``mujoco`` extra) writes
``mujoco_check.md`` (the comparison and convergence tables) and ``mujoco_release.png`` (the released
carrier's trajectory from both engines, overlaid). The functions here are also what ``tests/test_mujoco.py``
checks, at fewer timesteps.

The project's side is the compiled kernel with the winches held still
(:func:`cprd_gym.physics.simulator.held_winch_system`); MuJoCo's is
:mod:`cprd_gym.physics.mujoco_model`, whose docstring says what is mapped how.
"""

from __future__ import annotations

import argparse
import io
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cprd_gym.atomic import atomic_write
from cprd_gym.physics import dynamics as dyn
from cprd_gym.physics import kinematics as kin
from cprd_gym.physics import mujoco_model as mm
from cprd_gym.physics.params import CPRDParams
from cprd_gym.physics.simulator import held_winch_system, run

ELASTIC = CPRDParams(rope_model="elastic", load_share=1.0)
# A soft rope (a bungee: 11 cm static stretch of rope 3 at the centre) on which a 5 cm pull keeps all four
# segments taut; on the default rope (EA = 1e5 N) segments slacken beyond a few millimetres.
SOFT = ELASTIC.replace(rope_stiffness=2.0e3)
POSES = {
    "centre": (1.6, 1.1, -1.0),
    "near the x = 0 wall": (0.3, 1.1, -1.0),
    "low": (1.2, 0.8, -1.7),
    "high": (2.0, 1.4, -0.3),
}
PULL = (0.05, 0.0, 0.0)  # the release: 5 cm along x off the equilibrium
THROW = (0.0, 0.0, 1.5)  # the throw: 1.5 m/s straight up from rest at the centre
MODE_AMPLITUDE = 2e-5  # m per mode: the smallest taut range over the poses is 1e-4 m (mode 3 at the wall)


@dataclass(frozen=True)
class Case:
    """One released-carrier comparison: rig, pose, pull [m], start velocity [m/s], MuJoCo slack variant."""

    name: str
    params: CPRDParams
    pose: tuple[float, float, float]
    pull: tuple[float, float, float] = (0.0, 0.0, 0.0)
    velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)
    slack: str = "taut"


CASES = (
    Case("5 cm pull, soft rope, undamped", SOFT.replace(rope_damping=0.0), POSES["centre"], PULL),
    Case("5 cm pull, soft rope, tau = 20 ms", SOFT.replace(rope_damping=0.02), POSES["centre"], PULL),
    Case("5 cm pull, default rope (slackens), undamped", ELASTIC.replace(rope_damping=0.0), POSES["centre"], PULL,
         slack="rope"),
    Case("throw 1.5 m/s up, default rope, undamped", ELASTIC.replace(rope_damping=0.0), POSES["centre"],
         velocity=THROW, slack="rope"),
    Case("throw 1.5 m/s up, default rope, tau = 2 ms", ELASTIC, POSES["centre"], velocity=THROW, slack="rope"),
)


def project_tensions(params: CPRDParams, p: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Segment tensions k, h, m, n of the project's model, carrier at rest at p [N]."""
    return dyn.elastic_accelerations(p, np.zeros(3), theta, np.zeros(3), np.zeros(3), np.zeros(3), params)[2]


def statics(params: CPRDParams, pose: tuple[float, float, float], slack: str = "taut") -> dict[str, np.ndarray]:
    """Rest position and segment tensions of both engines, the winches holding the project's rest lengths
    for ``pose``. The project's equilibrium is ``pose`` itself (where its net force vanishes, checked by
    the caller); MuJoCo's is found from 1 cm away."""
    p = np.asarray(pose, dtype=np.float64)
    theta = dyn.elastic_rest_angles(p, params)
    model, data = mm.build(params, params.R * theta, slack)
    q = mm.settle(model, data, p + 0.01) if slack == "rope" else mm.equilibrium(model, data, p + 0.01)
    mm.net_force(model, data, q)
    return {
        "p": p,
        "T": project_tensions(params, p, theta),
        "p_ddot": dyn.elastic_accelerations(p, np.zeros(3), theta, np.zeros(3), np.zeros(3), np.zeros(3), params)[0],
        "p_mujoco": q,
        "T_mujoco": mm.segment_tensions(model, data),
    }


def crossing_frequency(t: np.ndarray, x: np.ndarray) -> float:
    """Frequency [Hz] of an oscillation from its upward zero crossings, located by linear interpolation."""
    i = np.flatnonzero((x[:-1] < 0.0) & (x[1:] >= 0.0))
    if len(i) < 2:
        raise ValueError("fewer than two upward zero crossings")
    crossings = t[i] - x[i] * (t[i + 1] - t[i]) / (x[i + 1] - x[i])
    return (len(crossings) - 1) / (crossings[-1] - crossings[0])


def modal_frequencies(
    params: CPRDParams, pose: tuple[float, float, float], duration: float = 2.0, mj_dt: float = 5e-4
) -> dict[str, np.ndarray]:
    """The three undamped modal frequencies [Hz], lowest first: the project's linearisation, the project's kernel
    response, MuJoCo's finite-difference linearisation and MuJoCo's response. The responses start
    displaced by ``MODE_AMPLITUDE`` along every linearised mode at once; each mode's frequency is read from
    the displacement projected on its shape (the modes are orthogonal: the mass matrix is m_c I)."""
    params = params.replace(rope_damping=0.0)  # damping would blur the fast mode within the run
    p = np.asarray(pose, dtype=np.float64)
    theta = dyn.elastic_rest_angles(p, params)
    omega2, modes = np.linalg.eigh(dyn.elastic_stiffness(p, theta, params) / params.carrier_mass)
    start = p + MODE_AMPLITUDE * modes.sum(axis=1)
    kernel = run(held_winch_system(params, start, None, theta), duration)
    model, data = mm.build(params, params.R * theta, "taut", "rk4", mj_dt)
    mj = mm.release(model, data, start, np.zeros(3), duration)
    mj_omega2 = np.linalg.eigvalsh(mm.stiffness(model, data, p) / params.carrier_mass)
    return {
        "linear": np.sqrt(omega2) / (2 * np.pi),
        "kernel": np.array([crossing_frequency(kernel["t"], (kernel["p"] - p) @ modes[:, i]) for i in range(3)]),
        "mujoco_linear": np.sqrt(mj_omega2) / (2 * np.pi),
        "mujoco": np.array([crossing_frequency(mj["t"], (mj["p"] - p) @ modes[:, i]) for i in range(3)]),
    }


def release(
    case: Case, dt: float = 1e-4, mj_dt: float | None = None, integrator: str = "rk4", duration: float = 2.0,
    log_every: int = 1,
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """(project log, MuJoCo log) of a released carrier, winches holding the rest lengths of ``case.pose``,
    the project's kernel at ``dt``, MuJoCo at ``mj_dt`` (default ``dt``); rows every ``log_every`` steps."""
    params = case.params.replace(dt=dt)
    p = np.asarray(case.pose, dtype=np.float64)
    theta = dyn.elastic_rest_angles(p, params)
    start, v0 = p + np.asarray(case.pull), np.asarray(case.velocity, dtype=np.float64)
    project = run(held_winch_system(params, start, v0, theta, duration), duration, log_every)
    h = dt if mj_dt is None else mj_dt
    model, data = mm.build(params, params.R * theta, case.slack, integrator, h)
    every = max(1, int(round(log_every * dt / h)))
    return project, mm.release(model, data, start, v0, duration, every)


def mujoco_cable_tension(spring: np.ndarray, damper: np.ndarray) -> np.ndarray:
    """Tension of MuJoCo's cable (a spatial tendon with ``springlength="0 L"``, MuJoCo >= 4.2) from its spring
    force S (positive when stretched) and damper force D (positive when lengthening), as MuJoCo documents it:
    0 when slack (S <= 0), S (1 + D / sqrt(S^2 + D^2)) for D <= 0, S (1 + 2 D / sqrt(4 S^2 + D^2)) for D > 0:
    pull-only, at most 3 S, and S + D only while abs(D) << S."""
    S = np.maximum(spring, 0.0)
    D = np.asarray(damper, dtype=np.float64)
    with np.errstate(invalid="ignore", divide="ignore"):
        shortening = S * (1.0 + D / np.sqrt(S * S + D * D))
        T = np.where(D <= 0.0, shortening, S * (1.0 + 2.0 * D / np.sqrt(4.0 * S * S + D * D)))
    return np.where(S > 0.0, T, 0.0)


def dead_band_reference(case: Case, dt: float = 1e-4, duration: float = 2.0) -> dict[str, np.ndarray]:
    """The project's rope geometry and integrator (semi-implicit Euler, numpy) with MuJoCo's slack law
    instead of its own: rope coordinate k pulls with :func:`mujoco_cable_tension` of its spring force
    k_k s_k and damper force k_k tau ds_k/dt, i.e. a dead band on the whole coordinate. Agreeing with
    MuJoCo's ``slack="rope"`` model where the project's kernel does not isolates the slack law as the
    cause of the difference."""
    params = case.params
    p = np.asarray(case.pose, dtype=np.float64)
    ell = params.R * dyn.elastic_rest_angles(p, params)
    rates = params.rope_stiffness / ell
    q, v = p + np.asarray(case.pull), np.asarray(case.velocity, dtype=np.float64).copy()
    n = int(round(duration / dt))
    out = {"t": np.arange(n) * dt, "p": np.empty((n, 3))}
    for i in range(n):
        out["p"][i] = q
        W = params.R[:, None] * kin.jacobian(q, params)  # rows: gradients of the rope coordinates
        f = mujoco_cable_tension(rates * (dyn.rope_coordinates(q, params) - ell), rates * params.rope_damping * (W @ v))
        v = v + dt * (-(W.T @ f) / params.carrier_mass + dyn.gravity(params))
        q = q + dt * v
    return out


def trajectory_error(case: Case, project: dict[str, np.ndarray], mujoco: dict[str, np.ndarray]) -> float:
    """Largest distance between the engines' carriers over the run, relative to the largest excursion from
    the equilibrium (the pull, or the throw's rise)."""
    n = min(len(project["p"]), len(mujoco["p"]))
    excursion = np.max(np.linalg.norm(project["p"][:n] - np.asarray(case.pose), axis=1))
    return float(np.max(np.linalg.norm(project["p"][:n] - mujoco["p"][:n], axis=1)) / excursion)


def _statics_table(out: io.StringIO) -> None:
    out.write("| pose | p (m) | project T k, h, m, n (N) | MuJoCo T (N) | max abs(dp) (m) | max abs(dT) (N) | "
              "rope variant: rest p (m) |\n|---|---|---|---|---|---|---|\n")
    for name, pose in POSES.items():
        taut = statics(ELASTIC, pose)
        rope = statics(ELASTIC, pose, "rope")
        out.write(
            f"| {name} | {tuple(round(x, 2) for x in pose)} | {', '.join(f'{t:.3f}' for t in taut['T'])} | "
            f"{', '.join(f'{t:.3f}' for t in taut['T_mujoco'])} | {np.max(np.abs(taut['p_mujoco'] - taut['p'])):.1e} | "
            f"{np.max(np.abs(taut['T_mujoco'] - taut['T'])):.1e} | "
            f"{tuple(round(float(x), 3) for x in rope['p_mujoco'])} |\n"
        )


def _modes_table(out: io.StringIO) -> None:
    out.write("\n| pose | linearisation (Hz) | project response (Hz) | MuJoCo linearisation (Hz) | "
              "MuJoCo response (Hz) | max rel. difference |\n|---|---|---|---|---|---|\n")
    for name, pose in POSES.items():
        f = modal_frequencies(ELASTIC, pose)
        spread = max(np.max(np.abs(f[k] / f["linear"] - 1.0)) for k in ("kernel", "mujoco_linear", "mujoco"))
        cells = " | ".join(", ".join(f"{x:.4f}" for x in f[k]) for k in ("linear", "kernel", "mujoco_linear", "mujoco"))
        out.write(f"| {name} | {cells} | {spread:.1e} |\n")


def _release_table(out: io.StringIO) -> None:
    out.write("\n| case | MuJoCo slack | max abs(dp) / excursion, MuJoCo RK4 | same, MuJoCo Euler | "
              "time of first 1 mm difference (s) | segments slack (% of time) | "
              "project's equations with MuJoCo's dead band vs MuJoCo Euler |\n|---|---|---|---|---|---|---|\n")
    for case in CASES:
        project, rk4 = release(case)
        _, euler = release(case, integrator="euler")
        d = np.linalg.norm(project["p"] - rk4["p"][: len(project["p"])], axis=1)
        first = f"{project['t'][np.argmax(d > 1e-3)]:.3f}" if np.any(d > 1e-3) else "never"
        slack = 100 * np.mean(np.any(project["tensions"] == 0.0, axis=1))
        isolated = f"{trajectory_error(case, dead_band_reference(case), euler):.1e}" if case.slack == "rope" else "-"
        out.write(f"| {case.name} | {case.slack} | {trajectory_error(case, project, rk4):.1e} | "
                  f"{trajectory_error(case, project, euler):.1e} | {first} | {slack:.0f} | {isolated} |\n")


CONVERGENCE_DTS = (4e-4, 2e-4, 1e-4, 5e-5, 2.5e-5)


def _convergence_table(out: io.StringIO) -> None:
    out.write("\n| timestep h (s), both engines | " + " | ".join(c.name for c in CASES[:2]) + " |\n|---|---|---|\n")
    for dt in CONVERGENCE_DTS:
        errs = []
        for case in CASES[:2]:
            project, mj = release(case, dt=dt, log_every=int(round(1e-3 / dt)))
            errs.append(f"{trajectory_error(case, project, mj):.2e}")
        out.write(f"| {dt:g} | " + " | ".join(errs) + " |\n")


def plot_release(path: Path) -> None:
    """Overlay of the released carrier (5 cm pull, soft rope, damped) and the throw, from both engines (and,
    for the throw, the project's geometry with MuJoCo's slack law, which MuJoCo's curve overlays)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 1, figsize=(9, 7), sharex=True)
    for ax, case, comp, label in ((axes[0], CASES[1], 0, "x - x_rest (mm)"), (axes[1], CASES[3], 2, "z - z_rest (mm)")):
        project, mj = release(case, log_every=10)
        ax.plot(project["t"], 1e3 * (project["p"][:, comp] - case.pose[comp]), lw=2.5, color="#9ecae1",
                label="cprd-gym kernel (semi-implicit Euler, h = 0.1 ms)")
        ax.plot(mj["t"], 1e3 * (mj["p"][:, comp] - case.pose[comp]), lw=1.0, ls="--", color="#d62728",
                label=f"MuJoCo (RK4, h = 0.1 ms, slack = {case.slack})")
        if case.slack == "rope":
            ref = dead_band_reference(case)
            ax.plot(ref["t"][::10], 1e3 * (ref["p"][::10, comp] - case.pose[comp]), lw=1.0, ls=":", color="k",
                    label="cprd-gym geometry with MuJoCo's cable (per-rope) slack law")
        ax.set_ylabel(label)
        ax.set_title(case.name, fontsize=10)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper right")
    axes[1].set_xlabel("t (s)")
    fig.suptitle("Released carrier, winches held: both engines", fontsize=11)
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=110)
    plt.close(fig)
    atomic_write(path, buffer.getvalue())


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("docs/physics"), help="folder for the table and the plot")
    args = parser.parse_args(argv)
    mm.mujoco_module()
    started = time.time()
    out = io.StringIO()
    _statics_table(out)
    _modes_table(out)
    _release_table(out)
    _convergence_table(out)
    args.out.mkdir(parents=True, exist_ok=True)
    atomic_write(args.out / "mujoco_check.md", out.getvalue().encode())
    plot_release(args.out / "mujoco_release.png")
    print(out.getvalue())
    print(f"wrote {args.out / 'mujoco_check.md'}, {args.out / 'mujoco_release.png'} in {time.time() - started:.0f} s")


if __name__ == "__main__":
    main()
