"""Reproduction of the paper's two Examples (Section 3), figures and tables.

``python -m cprd_gym.experiments.paper --out DIR`` writes PNG figures equivalent to the paper's Figs. 6, 7a-f,
8a-f, 9 and 10a-b and a Markdown table per Example (``DIR/examples.md``).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from cprd_gym.atomic import atomic_path, atomic_write
from cprd_gym.experiments.cli import int_in
from cprd_gym.physics.disturbances import Disturbance
from cprd_gym.physics.params import CPRDParams
from cprd_gym.physics.simulator import ControllerConfig, simulate
from cprd_gym.physics.trajectory import paper_line

EXAMPLES = {1: "coupled", 2: "uncoupled"}


def run_example(
    n: int,
    wind_amplitude: float = 100.0,
    feedforward: bool = False,
    log_every: int = 1,
    **param_overrides: object,
) -> dict[str, np.ndarray]:
    """Simulate the paper's Example ``n`` (1: coupled reference frame, 2: uncoupled J_d(+)).

    :param wind_amplitude: amplitude A of the paper's wind [A (sin 4 pi t + sin 32 pi t), 0, 0] N.
    :param feedforward: add the nominal voltage u^o to the PD (not in the paper).
    :param log_every: keep one log row every this many 0.1 ms substeps.
    :param param_overrides: :class:`CPRDParams` fields to change (e.g. ``carrier_mass=12``).
    :returns: the run's log (see :func:`cprd_gym.physics.simulator.run`), time along axis 0, including
        ``t``, ``p``, ``p_ref``, ``theta``, ``theta_ref``, ``u``, ``u_ref``, ``F_m``.
    """
    if n not in EXAMPLES:
        raise ValueError(f"Example n must be one of {sorted(EXAMPLES)}, got {n!r}")
    params = CPRDParams().replace(**param_overrides) if param_overrides else CPRDParams()
    return simulate(
        params,
        paper_line(),
        Disturbance.paper(wind_amplitude),
        ControllerConfig(frame=EXAMPLES[n], feedforward=feedforward),
        log_every=log_every,
    )


def metrics(log: dict[str, np.ndarray]) -> dict[str, float | list[float]]:
    """Tracking figures of one run: Cartesian RMSE / max (mm), motor error (mrad), saturation (%)."""
    err = np.linalg.norm(log["p"] - log["p_ref"], axis=1)
    motor = log["theta"] - log["theta_ref"]
    return {
        "cartesian_rmse_mm": float(1e3 * np.sqrt(np.mean(err**2))),
        "cartesian_max_mm": float(1e3 * np.max(err)),
        "motor_rms_mrad": (1e3 * np.sqrt(np.mean(motor**2, axis=0))).tolist(),
        "motor_max_mrad": (1e3 * np.max(np.abs(motor), axis=0)).tolist(),
        "saturated_pct": (100.0 * np.mean(log["saturated"], axis=0)).tolist(),
        "min_tension_N": float(np.min(log["tensions"])),
    }


def markdown_table(results: dict[int, dict]) -> str:
    def triple(v: list[float], fmt: str) -> str:
        return " / ".join(format(x, fmt) for x in v)

    lines = [
        "| Example | reference frame | Cartesian RMSE (mm) | Cartesian max (mm) | motor RMS error 1/2/3 (mrad) "
        "| motor max error 1/2/3 (mrad) | time saturated 1/2/3 (%) | min segment tension (N) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for n, m in results.items():
        lines.append(
            f"| {n} | {EXAMPLES[n]} | {m['cartesian_rmse_mm']:.2f} | {m['cartesian_max_mm']:.2f} "
            f"| {triple(m['motor_rms_mrad'], '.2f')} | {triple(m['motor_max_mrad'], '.2f')} "
            f"| {triple(m['saturated_pct'], '.1f')} | {m['min_tension_N']:.1f} |"
        )
    return "\n".join(lines) + "\n"


def _save(fig, path: Path) -> None:
    """Write a figure atomically (:func:`cprd_gym.atomic.atomic_path`)."""
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)


def make_figures(out: Path, logs: dict[int, dict[str, np.ndarray]], params: CPRDParams) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    axes_xyz = ("x", "y", "z")
    log1 = logs[1]
    t = log1["t"]

    fig, ax = plt.subplots(1, 3, figsize=(14, 3.6))
    for k in range(3):
        ax[0].plot(t, log1["p_ref"][:, k], label=f"{axes_xyz[k]}$^o$")
        ax[2].plot(t, log1["p_dot_ref"][:, k], label=f"$\\dot {axes_xyz[k]}^o$")
    ax[1].plot(t, np.linalg.norm(log1["p_dot_ref"], axis=1))
    ax[0].set(title="(a) reference position", xlabel="t [s]", ylabel="[m]")
    ax[1].set(title="(b) reference composite speed", xlabel="t [s]", ylabel="[m/s]")
    ax[2].set(title="(c) reference velocity components", xlabel="t [s]", ylabel="[m/s]")
    ax[0].legend()
    ax[2].legend()
    fig.suptitle("Fig. 6: reference trajectory (Examples 1, 2)")
    fig.tight_layout()
    _save(fig, out / "fig6_reference.png")
    written.append(out / "fig6_reference.png")
    plt.close(fig)

    for n, log in logs.items():
        fig, ax = plt.subplots(2, 3, figsize=(15, 7.5))
        ax = ax.ravel()
        force = log["M_d"] / params.R
        force_ref = log["M_d_ref"] / params.R
        panels = [
            ("(a) carrier position", log["p_ref"], log["p"], "[m]", axes_xyz),
            ("(b) motor shaft angle", log["theta_ref"], log["theta"], "[rad]", ("θ1", "θ2", "θ3")),
            ("(c) load force F_d = M_d / R", force_ref, force, "[N]", ("F1", "F2", "F3")),
        ]
        for i, (title, ref, real, unit, names) in enumerate(panels):
            for k in range(3):
                line = ax[i].plot(log["t"], real[:, k], label=f"{names[k]} real")[0]
                ax[i].plot(log["t"], ref[:, k], "--", color=line.get_color(), label=f"{names[k]} reference")
            ax[i].set(title=title, xlabel="t [s]", ylabel=unit)
            ax[i].legend(fontsize=7, ncol=2)
        for k in range(3):
            ax[3].plot(log["t"], 1e3 * (log["p"][:, k] - log["p_ref"][:, k]), label=f"Δ{axes_xyz[k]}")
            ax[4].plot(log["t"], 1e3 * (log["theta"][:, k] - log["theta_ref"][:, k]), label=f"Δθ{k + 1}")
            line = ax[5].plot(log["t"], log["u"][:, k], label=f"u{k + 1} real")[0]
            ax[5].plot(log["t"], log["u_ref"][:, k], "--", color=line.get_color(), label=f"u{k + 1}$^o$ reference")
        ax[5].axhline(params.u_max, color="k", lw=0.6, ls=":")
        ax[5].axhline(-params.u_max, color="k", lw=0.6, ls=":", label="±u_max")
        ax[3].set(title="(d) carrier deviation p - p$^o$", xlabel="t [s]", ylabel="[mm]")
        ax[4].set(title="(e) motor deviation θ - θ$^o$", xlabel="t [s]", ylabel="[mrad]")
        ax[5].set(title="(f) control voltage", xlabel="t [s]", ylabel="[V]")
        for a in ax[3:]:
            a.legend(fontsize=7, ncol=2)
        fig.suptitle(
            f"Fig. {6 + n}: Example {n} ({EXAMPLES[n]} reference frame), paper wind, u_max = {params.u_max:g} V"
        )
        fig.tight_layout()
        name = out / f"fig{6 + n}_example{n}.png"
        _save(fig, name)
        written.append(name)
        plt.close(fig)

    fig, ax = plt.subplots(figsize=(7, 3.2))
    for k in range(3):
        ax.plot(t, log1["wind"][:, k], label=f"W{axes_xyz[k]}")
    ax.set(title="Fig. 9: perturbation force at the carrier", xlabel="t [s]", ylabel="[N]")
    ax.legend()
    fig.tight_layout()
    _save(fig, out / "fig9_wind.png")
    written.append(out / "fig9_wind.png")
    plt.close(fig)

    fig, ax = plt.subplots(1, 2, figsize=(12, 3.6))
    for i, (n, log) in enumerate(logs.items()):
        ax[i].plot(log["t"], log["F_m"], label="F_m real")
        ax[i].plot(log["t"], log["F_m_ref"], "--", label="F_m reference")
        ax[i].set(title=f"({'ab'[i]}) Example {n}", xlabel="t [s]", ylabel="[N]")
        ax[i].legend()
    fig.suptitle("Fig. 10: force F_m in the m direction (each parallel rope carries F_m / 2)")
    fig.tight_layout()
    _save(fig, out / "fig10_Fm.png")
    written.append(out / "fig10_Fm.png")
    plt.close(fig)
    return written


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        prog="python -m cprd_gym.paper", description="Reproduce the paper's Examples 1 and 2."
    )
    parser.add_argument("--out", type=Path, default=Path("out/paper"), help="folder for PNGs and examples.md")
    parser.add_argument(
        "--log-every",
        type=int_in(1, 1000),  # the metrics need rows: 1000 leaves 40 of each 4 s example
        default=10,
        metavar="N (1-1000)",
        help="log one row every N substeps (1 = 10 kHz)",
    )
    args = parser.parse_args(argv)
    logs = {n: run_example(n, log_every=args.log_every) for n in EXAMPLES}
    results = {n: metrics(log) for n, log in logs.items()}
    files = make_figures(args.out, logs, CPRDParams())
    table = markdown_table(results)
    md = args.out / "examples.md"
    atomic_write(md, table)
    print(table)
    for f in [*files, md]:
        print(f"wrote {f}")


if __name__ == "__main__":
    main()
