"""Workspace, singularity, tension-feasibility and sensitivity analysis (the paper's future work).

``python -m cprd_gym.experiments.analysis --out DIR`` writes PNG heatmaps over the box at several heights and a
Markdown summary (``DIR/analysis.md``): the condition number of J_d, the static segment tensions that
hold the carrier (and where some segment would have to push), the voltage needed to hold, and the
voltage needed to move at the paper's peak speed against the paper's peak wind, compared with u_max.
It also tabulates how Example 1's tracking error changes with carrier mass, u_max, load_share, the
PD gains and the wind amplitude, and how Example 1 changes with elastic ropes of stiffness EA.
"""

from __future__ import annotations

import argparse
import io
from pathlib import Path

import numpy as np

from cprd_gym.atomic import atomic_write
from cprd_gym.experiments.cli import int_in
from cprd_gym.experiments.paper import metrics, run_example
from cprd_gym.physics.dynamics import load_force, load_torque, segment_tensions
from cprd_gym.physics.kinematics import jacobian, jacobian_dot_p_dot
from cprd_gym.physics.params import CPRDParams
from cprd_gym.physics.trajectory import PAPER_PEAK_SPEED

HEIGHTS = (-0.2, -0.6, -1.0, -1.4, -1.8)
PAPER_WIND_PEAK = 200.0  # max of 100 (sin 4 pi t + sin 32 pi t) is just below 200 N
PAPER_DIRECTION = np.array([0.6, -0.6, -0.7]) / 1.1  # the paper's line, p_end - p_start
CRITERIA = 5


def _directions(n: int = 26) -> np.ndarray:
    """Unit vectors toward the 26 neighbours of a cube cell (axes, face and space diagonals)."""
    g = np.array([(i, j, k) for i in (-1, 0, 1) for j in (-1, 0, 1) for k in (-1, 0, 1) if (i, j, k) != (0, 0, 0)])
    return (g / np.linalg.norm(g, axis=1)[:, None])[:n]


def pose_metrics(p: np.ndarray, params: CPRDParams, speed: float = PAPER_PEAK_SPEED, wind: float = PAPER_WIND_PEAK):
    """Criteria at one pose: cond(J_d), min static tension (N), hold |u| (V), and the largest |u| (V) to
    move at ``speed`` against a +-``wind`` N x-force, over 26 directions and along the paper's line."""
    J = jacobian(p, params)
    cond = float(np.linalg.cond(J))
    F_hold = load_force(np.zeros(3), np.zeros(3), params)
    M_hold = load_torque(p, F_hold, params)
    tension = float(np.min(segment_tensions(M_hold, params)))
    u_hold = float(np.max(np.abs(params.S_v * M_hold)))

    def moving(directions: np.ndarray) -> float:
        worst = 0.0
        for d in directions:
            v = speed * d
            theta_dot = J @ v
            jd = jacobian_dot_p_dot(p, v, params)
            for w in (-wind, wind):
                F = load_force(np.zeros(3), np.array([w, 0.0, 0.0]), params)
                u = params.G_v * jd + params.L_v * theta_dot + params.S_v * load_torque(p, F, params)
                worst = max(worst, float(np.max(np.abs(u))))
        return worst

    return cond, tension, u_hold, moving(_directions()), moving(PAPER_DIRECTION[None, :])


def workspace_maps(params: CPRDParams, nx: int = 33, ny: int = 23, heights=HEIGHTS, margin: float = 0.05):
    xs = np.linspace(margin, params.d - margin, nx)
    ys = np.linspace(margin, params.s - margin, ny)
    maps = np.zeros((len(heights), CRITERIA, ny, nx))
    for h, z in enumerate(heights):
        for j, y in enumerate(ys):
            for i, x in enumerate(xs):
                maps[h, :, j, i] = pose_metrics(np.array([x, y, z]), params)
    return xs, ys, maps


def summary_table(maps: np.ndarray, params: CPRDParams, heights=HEIGHTS, cond_limit: float = 100.0) -> str:
    lines = [
        f"| z (m) | cond(J_d) median / max | cond <= {cond_limit:g} (%) | all segments taut at rest (%) "
        f"| hold voltage <= u_max (%) | move at {PAPER_PEAK_SPEED} m/s vs {PAPER_WIND_PEAK:g} N wind <= u_max, "
        "any direction (%) | same, along the paper's line (%) |",
        "|---|---|---|---|---|---|---|",
    ]
    slices = [(f"{z:g}", maps[h]) for h, z in enumerate(heights)]
    slices.append(("all", maps.transpose(1, 0, 2, 3).reshape(CRITERIA, -1)))
    for label, (cond, ten, hold, move, line) in slices:
        lines.append(
            f"| {label} | {np.median(cond):.1f} / {cond.max():.1f} | {100 * np.mean(cond <= cond_limit):.0f} "
            f"| {100 * np.mean(ten > 0):.0f} | {100 * np.mean(hold <= params.u_max):.0f} "
            f"| {100 * np.mean(move <= params.u_max):.0f} | {100 * np.mean(line <= params.u_max):.0f} |"
        )
    return "\n".join(lines) + "\n"


SENSITIVITY = {
    "carrier_mass": (5.0, 10.0, 15.0, 20.0),
    "u_max": (8.0, 10.0, 12.0, 16.0, 24.0),
    "load_share": (0.5, 0.75, 1.0),
    "K_lp": (2100.0, 4200.0, 8400.0),
    "K_lv": (65.0, 130.0, 260.0),
    "wind_amplitude": (0.0, 50.0, 100.0, 150.0, 200.0),
}


def sensitivity(log_every: int = 10) -> dict[str, list[dict]]:
    """Example 1's tracking figures as one parameter at a time moves from the paper's value."""
    out: dict[str, list[dict]] = {}
    for name, values in SENSITIVITY.items():
        rows = []
        for value in values:
            log = run_example(1, log_every=log_every, **{name: value})
            m = metrics(log)
            rows.append({"value": value, **m, "status": int(log["status"])})
        out[name] = rows
    return out


def sensitivity_table(results: dict[str, list[dict]]) -> str:
    lines = [
        "| parameter | value | Cartesian RMSE (mm) | max (mm) | max time saturated (%) | min tension (N) |",
        "|---|---|---|---|---|---|",
    ]
    for name, rows in results.items():
        for r in rows:
            lines.append(
                f"| {name} | {r['value']:g} | {r['cartesian_rmse_mm']:.3f} | {r['cartesian_max_mm']:.3f} "
                f"| {max(r['saturated_pct']):.1f} | {r['min_tension_N']:.1f} |"
            )
    return "\n".join(lines) + "\n"


ELASTIC_STIFFNESS = (1e4, 3e4, 1e5, 3e5, 1e6, 1e7, 1e8)
ELASTIC_WINDS = (0.0, 50.0, 100.0)


def elastic_study(log_every: int = 10) -> list[dict]:
    """Example 1 with elastic ropes (load_share = 1) across rope stiffness EA and wind amplitude,
    next to the rigid model: tracking error, deviation from the rigid run, tensions, slack."""
    from cprd_gym.physics.kernel import STATUS_NAMES

    rows = []
    for wind in ELASTIC_WINDS:
        rigid = run_example(1, wind_amplitude=wind, log_every=log_every, load_share=1.0)
        m = metrics(rigid)
        rows.append(
            {
                "wind": wind,
                "EA": float("inf"),
                **m,
                "deviation_mm": 0.0,
                "slack_pct": float(100 * np.mean(np.min(rigid["tensions"], axis=1) < 0)),
                "end": "",
            }
        )
        for ea in ELASTIC_STIFFNESS:
            log = run_example(
                1, wind_amplitude=wind, log_every=log_every, load_share=1.0, rope_model="elastic", rope_stiffness=ea
            )
            n = len(log["p"])
            rows.append(
                {
                    "wind": wind,
                    "EA": ea,
                    **metrics(log),
                    "deviation_mm": float(1e3 * np.max(np.linalg.norm(log["p"] - rigid["p"][:n], axis=1))),
                    "slack_pct": float(100 * np.mean(np.min(log["tensions"], axis=1) <= 0)),
                    "end": STATUS_NAMES.get(int(log["status"]), "") or "",
                }
            )
    return rows


def elastic_table(rows: list[dict]) -> str:
    lines = [
        "| wind amplitude (N) | ropes (EA, N) | Cartesian RMSE (mm) | max deviation from rigid (mm) "
        "| min tension (N) | slack (% of time) | ended early |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        ropes = "rigid" if not np.isfinite(r["EA"]) else f"{r['EA']:.0e}"
        lines.append(
            f"| {r['wind']:g} | {ropes} | {r['cartesian_rmse_mm']:.3f} | {r['deviation_mm']:.3f} "
            f"| {r['min_tension_N']:.1f} | {r['slack_pct']:.1f} | {r['end'] or '-'} |"
        )
    return "\n".join(lines) + "\n"


def plot_elastic(out: Path, rows: list[dict]) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 3.6))
    for wind in ELASTIC_WINDS:
        sel = [r for r in rows if r["wind"] == wind and np.isfinite(r["EA"]) and not r["end"]]
        ax.loglog([r["EA"] for r in sel], [r["deviation_mm"] for r in sel], "o-", label=f"wind {wind:g} N")
    ax.set(
        xlabel="rope stiffness EA [N]",
        ylabel="max deviation from rigid [mm]",
        title="Example 1, elastic ropes (load_share = 1): convergence to the rigid model",
    )
    ax.legend(fontsize=8)
    fig.tight_layout()
    path = out / "elastic.png"
    atomic_write(path, _png(fig))
    plt.close(fig)
    return path


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    return buf.getvalue()


def plot_maps(out: Path, xs, ys, maps, params: CPRDParams, heights=HEIGHTS) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm, TwoSlopeNorm

    titles = (
        "cond(J_d)",
        "min static segment tension [N]",
        "hold |u| max [V]",
        "move |u| max, any direction [V]",
        "move |u| max, paper's line [V]",
    )
    fig, axes = plt.subplots(CRITERIA, len(heights), figsize=(3.2 * len(heights), 12.5), squeeze=False)
    for c in range(CRITERIA):
        data = maps[:, c]
        for h, z in enumerate(heights):
            ax = axes[c, h]
            if c == 0:
                norm = LogNorm(vmin=max(data.min(), 1.0), vmax=data.max())
                cmap = "viridis"
            elif c == 1:
                norm = TwoSlopeNorm(vcenter=0.0, vmin=min(data.min(), -1.0), vmax=max(data.max(), 1.0))
                cmap = "RdBu"
            else:
                norm = TwoSlopeNorm(vcenter=params.u_max, vmin=0.0, vmax=max(data.max(), params.u_max + 1))
                cmap = "coolwarm"
            im = ax.pcolormesh(xs, ys, data[h], norm=norm, cmap=cmap, shading="auto")
            if c >= 2:
                ax.contour(xs, ys, data[h], levels=[params.u_max], colors="k", linewidths=0.8)
            if c == 1:
                ax.contour(xs, ys, data[h], levels=[0.0], colors="k", linewidths=0.8)
            ax.set(aspect="equal", title=f"{titles[c]}\nz = {z:g} m", xlabel="x [m]", ylabel="y [m]")
            ax.title.set_fontsize(8)
            fig.colorbar(im, ax=ax, shrink=0.7)
    fig.suptitle(f"CPR-D workspace maps (carrier {params.carrier_mass:g} kg, u_max = {params.u_max:g} V; black: limit)")
    fig.tight_layout()
    path = out / "workspace_maps.png"
    atomic_write(path, _png(fig))
    plt.close(fig)
    return [path]


def plot_sensitivity(out: Path, results: dict[str, list[dict]]) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(results), figsize=(3.0 * len(results), 3.0))
    for ax, (name, rows) in zip(axes, results.items(), strict=True):
        ax.plot([r["value"] for r in rows], [r["cartesian_rmse_mm"] for r in rows], "o-")
        ax.set(xlabel=name, ylabel="Example 1 RMSE [mm]", yscale="log")
    fig.suptitle("Sensitivity of Example 1 (one parameter at a time, others at the paper's values)")
    fig.tight_layout()
    path = out / "sensitivity.png"
    atomic_write(path, _png(fig))
    plt.close(fig)
    return path


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        prog="python -m cprd_gym.experiments.analysis",
        description="Workspace and sensitivity analysis of the CPR-D model.",
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=Path("out/analysis"),
        help="folder for the maps and analysis.md (default out/analysis)",
    )
    parser.add_argument(
        "--resolution",
        type=int_in(3, 400),
        default=33,
        metavar="N (3-400)",
        help="grid points along x (y scales with the box)",
    )
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    params = CPRDParams()
    ny = max(3, round(args.resolution * params.s / params.d))
    xs, ys, maps = workspace_maps(params, args.resolution, ny)
    plot_maps(args.out, xs, ys, maps, params)
    sens = sensitivity()
    plot_sensitivity(args.out, sens)
    elastic = elastic_study()
    plot_elastic(args.out, elastic)
    text = (
        "## Workspace maps (fraction of each horizontal slice that meets the criterion)\n\n"
        + summary_table(maps, params)
        + "\n## Sensitivity of Example 1\n\n"
        + sensitivity_table(sens)
        + "\n## Example 1 with elastic ropes\n\n"
        + elastic_table(elastic)
    )
    atomic_write(args.out / "analysis.md", text.encode())
    print(text)
    print(f"wrote {args.out}/analysis.md, workspace_maps.png, sensitivity.png, elastic.png")


if __name__ == "__main__":
    main()
