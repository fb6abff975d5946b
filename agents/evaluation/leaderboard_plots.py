"""The leaderboard's plots: rliable performance profiles and learning curves per track (PNG, atomic writes)."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from agents.evaluation.tracks import Track

TAU_RANGE = (0.005, 2.0)  # RMSE / PD thresholds, widened to the worst score of the plot


def profile_taus(ratios: list[np.ndarray]) -> np.ndarray:
    """81 thresholds, log-spaced from 0.005 to 2 or, past it, to 1.1 x the worst RMSE / PD, so that every
    profile reaches 1 inside the plot."""
    worst = max((float(np.max(r)) for r in ratios if np.size(r)), default=TAU_RANGE[1])
    return np.geomspace(TAU_RANGE[0], max(TAU_RANGE[1], 1.1 * worst), 81)


def _save(fig, path: Path) -> None:
    import matplotlib.pyplot as plt

    from agents.training.persist import atomic_write

    buf = io.BytesIO()
    fig.tight_layout()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    atomic_write(path, buf.getvalue())


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def profile_plot(track: Track, groups: dict[str, dict[str, dict[int, dict]]], path: Path,
                 references: dict[str, list[float]] | None = None) -> bool:  # fmt: skip
    """rliable's performance profile per algorithm: the fraction of (seed, task) runs with RMSE / PD <= tau,
    with its 95 % stratified-bootstrap band (``groups``: ``{label: {task: {seed: row}}}``); False when no
    algorithm has every task. ``references``: a classical controller's RMSE / PD per task, drawn as its
    profile (dashed, grey)."""
    import warnings

    from rliable import library as rly

    scores = {}
    for label, tasks in groups.items():
        seeds = sorted(set.intersection(*(set(tasks.get(t, {})) for t in track.eval_ids)))
        if seeds:
            scores[label] = -np.array([[float(tasks[t][s]["rmse_vs_pd"]) for t in track.eval_ids] for s in seeds])
    if not scores:
        return False
    taus = profile_taus([-v for v in scores.values()] + [np.asarray(r) for r in (references or {}).values()])
    state = np.random.get_state()
    np.random.seed(0)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", FutureWarning)
            point, ci = rly.create_performance_profile(scores, -taus, reps=2000)
    finally:
        np.random.set_state(state)
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 3.8))
    for i, label in enumerate(scores):
        ax.plot(taus, point[label], color=f"C{i}", label=label)
        ax.fill_between(taus, ci[label][0], ci[label][1], color=f"C{i}", alpha=0.2)
    for j, (name, ratios) in enumerate((references or {}).items()):
        frac = [np.mean(np.asarray(ratios) <= t) for t in taus]
        ax.plot(taus, frac, color=str(0.2 + 0.25 * j), ls="--", lw=1.0, label=name)
    ax.axvline(1.0, color="k", lw=0.8, ls=":")
    ax.set(xscale="log", xlabel="tau (RMSE / PD)", ylabel="fraction of runs with RMSE / PD <= tau",
           title=f"Performance profiles, {track.name} track (seeds x tasks)")  # fmt: skip
    ax.legend(fontsize=7)
    _save(fig, path)
    return True


def learning_curve_plot(track: Track, curves: list[dict[str, str]], path: Path) -> bool:
    """Per algorithm: the median over seeds of the periodic evaluations' member score (geometric mean over the
    training mixture's members of RMSE / the zero action's) against env steps, with the interquartile band."""
    mine = [c for c in curves if c["track"] == track.name]
    if not mine:
        return False
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 3.8))
    labels = list(dict.fromkeys((c["algo"], c["timesteps"]) for c in mine))
    for i, (algo, budget) in enumerate(labels):
        sel = [c for c in mine if (c["algo"], c["timesteps"]) == (algo, budget)]
        steps = sorted({int(c["step"]) for c in sel})
        by_step = [[float(c["member_score"]) for c in sel if int(c["step"]) == s] for s in steps]
        med = [np.median(v) for v in by_step]
        lo, hi = [np.percentile(v, 25) for v in by_step], [np.percentile(v, 75) for v in by_step]
        n = len({c["seed"] for c in sel})
        name = algo if int(budget) == track.timesteps else f"{algo} ({budget} steps)"
        ax.plot(steps, med, color=f"C{i}", marker=".", label=f"{name} ({n} seeds)")
        ax.fill_between(steps, lo, hi, color=f"C{i}", alpha=0.2)
    ax.axhline(1.0, color="k", lw=0.8, ls="--")
    ax.set(xlabel="env steps", ylabel="member score (1 = the zero action)",
           title=f"Learning curves, {track.name} track (median, IQR band)")  # fmt: skip
    ax.legend(fontsize=7)
    _save(fig, path)
    return True
