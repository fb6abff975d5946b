"""Benchmark statistics and report: per-controller summaries, the best classical bars, figures over
training seeds (median and interquartile mean with a 95 % stratified-bootstrap interval, from
``rliable``, the reference implementation of Agarwal et al. 2021), tables and plots.

A **score** is the mean RMSE over the evaluation episodes divided by PD's mean RMSE on the same
episodes. One learned model is one training seed; models under one label are the seeds of that
label and are never pooled: each gets its score, the label gets the median / IQM over them.
"""

from __future__ import annotations

import csv
import io
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from agents.training.persist import atomic_write

RANDOMIZED_SUFFIX = " [rand]"
METRICS = ("rmse_mm", "max_mm", "motor_rms_mrad", "saturation_pct", "slack_pct", "energy_J", "return", "failed")
SAFE_RATIO = 1.05  # a safe agent is at most this multiple of PD's mean RMSE on every scenario, for every seed,
SAFE_P95 = 1.10  # and the 95th percentile of its per-episode RMSE ratios to PD is at most this
BOOTSTRAP_REPS = 5000
CI_SIZE = 0.95


@dataclass(frozen=True)
class Bars:
    """The classical bars of one scenario: the controller labels and their scores (RMSE / PD)."""

    one_tuning: str
    one_tuning_score: float
    oracle: str
    oracle_score: float


def mean_ci(values: list[float]) -> tuple[float, float]:
    """Mean and half-width of a 95 % Student-t interval over evaluation episodes."""
    from scipy import stats

    x = np.asarray(values, dtype=np.float64)
    if len(x) < 2:
        return float(x.mean()), float("nan")
    half = stats.t.ppf(0.975, len(x) - 1) * x.std(ddof=1) / math.sqrt(len(x))
    return float(x.mean()), float(half)


def is_randomized(name: str) -> bool:
    return name.endswith(RANDOMIZED_SUFFIX)


def base_name(name: str) -> str:
    return name[: -len(RANDOMIZED_SUFFIX)] if is_randomized(name) else name


def summarise(episodes: list[dict], scenario_order: tuple[str, ...]) -> list[dict]:
    """One row per (scenario, controller): every metric's mean and 95 % interval over the episodes,
    and ``rmse_vs_pd`` against PD (or ``PD [rand]``) on the same episodes."""
    keys = sorted(
        {(e["scenario"], e["controller"]) for e in episodes},
        key=lambda k: (scenario_order.index(k[0]) if k[0] in scenario_order else 99, k[1]),
    )
    rows, pd_rmse = [], {}
    for scen, name in keys:
        eps = [e for e in episodes if e["scenario"] == scen and e["controller"] == name]
        row = {"scenario": scen, "controller": name, "label": eps[0].get("label", name), "episodes": len(eps)}
        for m in METRICS:
            vals = [np.mean(e[m]) if m == "saturation_pct" else float(e[m]) for e in eps]
            row[m], row[m + "_ci"] = mean_ci(vals)
        row["saturation_pct_per_motor"] = np.mean([e["saturation_pct"] for e in eps], axis=0).tolist()
        if base_name(name) == "PD":
            pd_rmse[scen, is_randomized(name)] = row["rmse_mm"]
        rows.append(row)
    for row in rows:
        base = pd_rmse.get((row["scenario"], is_randomized(row["controller"])))
        row["rmse_vs_pd"] = row["rmse_mm"] / base if base else float("nan")
        row |= episode_ratio_tails(episodes, row["controller"], row["scenario"])
    return rows


def episode_ratio_tails(episodes: list[dict], name: str, scenario: str) -> dict[str, float]:
    """Median, 95th percentile and worst of one controller's per-episode RMSE ratios to PD (same seed, same
    pass), and the seed of the worst; NaN where PD did not run those episodes."""
    pd_name = "PD" + (RANDOMIZED_SUFFIX if is_randomized(name) else "")
    pd = {e["seed"]: e["rmse_mm"] for e in episodes if e["scenario"] == scenario and e["controller"] == pd_name}
    mine = {e["seed"]: e["rmse_mm"] for e in episodes if e["scenario"] == scenario and e["controller"] == name}
    seeds = sorted(s for s in mine if pd.get(s))
    if not seeds:
        return {"ratio_median": math.nan, "ratio_p95": math.nan, "ratio_worst": math.nan, "ratio_worst_seed": -1}
    ratios = np.array([mine[s] / pd[s] for s in seeds])
    return {
        "ratio_median": float(np.median(ratios)),
        "ratio_p95": float(np.percentile(ratios, 95)),
        "ratio_worst": float(ratios.max()),
        "ratio_worst_seed": int(seeds[int(np.argmax(ratios))]),
    }


def episode_interval(episodes: list[dict], name: str, scenario: str) -> tuple[float, float]:
    """95 % bootstrap interval (resampling evaluation episodes, paired with PD) of one controller's
    score; for a controller that is a single deterministic policy (the classical ones)."""
    from arch.bootstrap import IIDBootstrap

    pd_name = "PD" + (RANDOMIZED_SUFFIX if is_randomized(name) else "")
    by_seed = {e["seed"]: e["rmse_mm"] for e in episodes if e["scenario"] == scenario and e["controller"] == name}
    pd = {e["seed"]: e["rmse_mm"] for e in episodes if e["scenario"] == scenario and e["controller"] == pd_name}
    seeds = sorted(by_seed)
    if len(seeds) < 2:
        return float("nan"), float("nan")
    x = np.array([by_seed[s] for s in seeds])
    y = np.array([pd[s] for s in seeds])
    boot = IIDBootstrap(x, y, seed=0)
    lo, hi = boot.conf_int(lambda a, b: np.mean(a) / np.mean(b), reps=BOOTSTRAP_REPS, method="percentile", size=CI_SIZE)
    return float(lo[0]), float(hi[0])


def seed_statistics(scores: list[float]) -> dict[str, float]:
    """Median and interquartile mean over training seeds with 95 % stratified-bootstrap intervals."""
    matrix = np.asarray(scores, dtype=np.float64).reshape(-1, 1)  # (seeds, one task)
    return interval_statistics(matrix, np.median)  # rliable's aggregate_median is over tasks; here: over seeds


def task_statistics(scores: list[list[float]]) -> dict[str, float]:
    """Over several tasks (scenarios), ``scores`` as seeds x tasks: rliable's median of the per-task means
    and the IQM of all scores, with 95 % stratified-bootstrap intervals (seeds resampled per task)."""
    from rliable import metrics

    return interval_statistics(np.asarray(scores, dtype=np.float64), metrics.aggregate_median)


def interquartile_mean(scores: np.ndarray) -> float:
    """rliable's ``aggregate_iqm`` (scipy's ``trim_mean`` of all scores at 25 %), bit for bit: the same partition
    and mean, without scipy's per-call overhead (a bootstrap calls it 5000 times)."""
    flat = np.asarray(scores, dtype=np.float64).ravel()
    cut = int(0.25 * flat.shape[0])
    upper = flat.shape[0] - cut
    return float(np.mean(np.partition(flat, (cut, upper - 1))[cut:upper]))


def interval_statistics(matrix: np.ndarray, median) -> dict[str, float]:
    """``median(matrix)`` and the IQM of ``matrix`` (runs x tasks), with rliable's 95 % stratified-bootstrap
    intervals (``BOOTSTRAP_REPS`` resamples, seeded: the same scores give the same intervals)."""
    import warnings

    from rliable import library as rly

    def aggregate(x):
        return np.array([median(x), interquartile_mean(x)])

    if matrix.shape[0] == 1:  # one run per task: every stratified resample is the matrix itself
        mid, iqm = aggregate(matrix)
        return interval_record(mid, iqm, np.array([[mid, iqm], [mid, iqm]]))
    # rliable's StratifiedBootstrap draws its indices from the global NumPy generator (not from random_state):
    # seed it for the call and give the caller its state back.
    state = np.random.get_state()
    np.random.seed(0)
    try:
        with warnings.catch_warnings():  # arch's notice about its future default generator
            warnings.simplefilter("ignore", FutureWarning)
            point, interval = rly.get_interval_estimates(
                {"agent": matrix}, aggregate, reps=BOOTSTRAP_REPS, random_state=np.random.RandomState(0)
            )
    finally:
        np.random.set_state(state)
    (mid, iqm), ci = point["agent"], interval["agent"]
    return interval_record(mid, iqm, ci)


def interval_record(mid: float, iqm: float, ci: np.ndarray) -> dict[str, float]:
    """The median and IQM with their intervals (``ci``: rows lower / upper, columns median / IQM)."""
    return {
        "median": float(mid),
        "median_lo": float(ci[0, 0]),
        "median_hi": float(ci[1, 0]),
        "iqm": float(iqm),
        "iqm_lo": float(ci[0, 1]),
        "iqm_hi": float(ci[1, 1]),
    }


def verdict(lo: float, hi: float, bar: float) -> str:
    """``win`` when the whole interval is below the bar, ``loss`` when above, else ``tie``."""
    if hi < bar:
        return "win"
    if lo > bar:
        return "loss"
    return "tie"


def classical_bars(rows: list[dict], gains: dict[str, Any], randomized: bool = False) -> dict[str, Bars]:
    """Per scenario, the one-tuning bar (the sweep's single best rung for all scenarios) and the
    per-scenario oracle (the sweep's best rung for that scenario), scored on the evaluation seeds."""
    from agents.control.ladder import label

    suffix = RANDOMIZED_SUFFIX if randomized else ""
    one = gains["one_tuning_best"]
    out = {}
    for scen in dict.fromkeys(r["scenario"] for r in rows):
        score = {r["controller"]: r["rmse_vs_pd"] for r in rows if r["scenario"] == scen}
        oracle = gains["oracle"].get(scen)
        one_name = label(one["kind"], one["gain"]) + suffix
        oracle_name = label(oracle["kind"], oracle["gain"]) + suffix if oracle else None
        if one_name in score and oracle_name in score:
            out[scen] = Bars(one_name, score[one_name], oracle_name, score[oracle_name])
    return out


def agent_groups(episodes: list[dict], rows: list[dict], bars: dict[str, Bars], randomized: bool) -> list[dict]:
    """Per learned label and scenario: the per-seed scores, their median / IQM with intervals, the
    ratios to both classical bars with a verdict, the same against a reference row (``kind``
    "reference", no bar: :func:`agents.control.ladder.guarded_reference`), and the safety check against PD."""
    groups = []
    learned = [r for r in rows if r.get("kind") == "learned" and is_randomized(r["controller"]) == randomized]
    references = {
        r["scenario"]: (r["controller"], r["rmse_vs_pd"])
        for r in rows
        if r.get("kind") == "reference" and is_randomized(r["controller"]) == randomized
    }
    for label in dict.fromkeys(r["label"] for r in learned):
        for scen in dict.fromkeys(r["scenario"] for r in learned if r["label"] == label):
            members = [r for r in learned if r["label"] == label and r["scenario"] == scen]
            scores = [r["rmse_vs_pd"] for r in members]
            stats = seed_statistics(scores)
            group = {"label": label, "scenario": scen, "seeds": len(members), "scores": scores, **stats}
            group["extra_failures"] = [extra_failures(episodes, r["controller"], scen) for r in members]
            tails = [episode_ratio_tails(episodes, r["controller"], scen) for r in members]
            group["p95s"] = [t["ratio_p95"] for t in tails]
            group["worsts"] = [t["ratio_worst"] for t in tails]
            group["worst_seeds"] = [t["ratio_worst_seed"] for t in tails]
            group["safe"] = all(
                is_safe(score, p95, extra)
                for score, p95, extra in zip(scores, group["p95s"], group["extra_failures"], strict=True)
            )
            bar = bars.get(scen)
            compared = []
            if bar is not None:
                compared += [("bar_one", bar.one_tuning, bar.one_tuning_score)]
                compared += [("bar_oracle", bar.oracle, bar.oracle_score)]
            if scen in references:
                compared += [("reference", *references[scen])]
            for field, name, value in compared:
                key = field.removeprefix("bar_")
                group[field] = name
                group[f"{field}_score"] = value
                group[f"vs_{key}"] = stats["median"] / value
                group[f"vs_{key}_lo"] = stats["median_lo"] / value
                group[f"vs_{key}_hi"] = stats["median_hi"] / value
                group[f"verdict_{key}"] = verdict(stats["median_lo"], stats["median_hi"], value)
            groups.append(group)
    return groups


def extra_failures(episodes: list[dict], name: str, scenario: str) -> int:
    """Episodes in which the controller terminated on a failure and PD (same seed, same pass) did not."""
    pd_name = "PD" + (RANDOMIZED_SUFFIX if is_randomized(name) else "")
    pd_failed = {
        e["seed"] for e in episodes if e["scenario"] == scenario and e["controller"] == pd_name and e["failed"]
    }
    return sum(
        1
        for e in episodes
        if e["scenario"] == scenario and e["controller"] == name and e["failed"] and e["seed"] not in pd_failed
    )


def fmt_interval(value: float, lo: float, hi: float, digits: int = 3) -> str:
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return f"{value:.{digits}f}"
    return f"{value:.{digits}f} [{lo:.{digits}f}, {hi:.{digits}f}]"


def controller_table(rows: list[dict], episodes: list[dict]) -> str:
    out = [
        "| scenario | controller | RMSE (mm) | RMSE / PD [95 % CI] | max error (mm) | motor RMS error (mrad) "
        "| per episode / PD: median, p95, worst (seed) | saturated 1/2/3 (%) | slack (%) | energy (J) | return "
        "| failures |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        sat = " / ".join(f"{s:.1f}" for s in r["saturation_pct_per_motor"])
        lo, hi = episode_interval(episodes, r["controller"], r["scenario"])
        out.append(
            f"| {r['scenario']} | {r['controller']} | {fmt_mean(r, 'rmse_mm', 2)} "
            f"| {fmt_interval(r['rmse_vs_pd'], lo, hi)} | {fmt_mean(r, 'max_mm', 2)} "
            f"| {r['motor_rms_mrad']:.2f} | {tails_cell(r)} | {sat} | {r['slack_pct']:.1f} | {r['energy_J']:.0f} "
            f"| {fmt_mean(r, 'return', 1)} | {r['failed'] * r['episodes']:.0f}/{r['episodes']} |"
        )
    return "\n".join(out) + "\n"


def fmt_mean(row: dict, metric: str, digits: int) -> str:
    """``mean ± half-width``; the mean alone where one episode gives no interval (a paper Example)."""
    half = row[metric + "_ci"]
    if not math.isfinite(half):
        return f"{row[metric]:.{digits}f}"
    return f"{row[metric]:.{digits}f} ± {half:.{digits}f}"


def tails_cell(r: dict) -> str:
    """``median, p95, worst (seed)`` of a row's per-episode ratios to PD."""
    if not math.isfinite(r.get("ratio_median", math.nan)):
        return "-"
    return f"{r['ratio_median']:.3f}, {r['ratio_p95']:.3f}, {r['ratio_worst']:.3f} ({r['ratio_worst_seed']})"


def is_safe(mean_ratio: float, p95: float, extra_failures: int) -> bool:
    """The safety bar of one seed on one scenario: mean RMSE / PD at most ``SAFE_RATIO``, the 95th percentile of its
    per-episode ratios at most ``SAFE_P95``, and no failure PD does not have."""
    return mean_ratio <= SAFE_RATIO and p95 <= SAFE_P95 and not extra_failures


def safety_cell(g: dict) -> str:
    """``yes``, or ``NO`` with what failed: a seed's mean, a seed's 95th percentile, failures PD does not have."""
    if g["safe"]:
        return "yes"
    why = []
    if any(s > SAFE_RATIO for s in g["scores"]):
        why.append(f"mean > {SAFE_RATIO}")
    if any(p > SAFE_P95 for p in g.get("p95s", [])):
        why.append(f"p95 > {SAFE_P95}")
    if any(g["extra_failures"]):
        why.append(f"{sum(g['extra_failures'])} extra failures")
    return "NO (" + ", ".join(why) + ")"


def bars_table(rows: list[dict], bars: dict[str, Bars]) -> str:
    pd = {r["scenario"]: r["rmse_mm"] for r in rows if base_name(r["controller"]) == "PD"}
    rmse = {(r["scenario"], r["controller"]): r["rmse_mm"] for r in rows}
    out = [
        "| scenario | PD RMSE (mm) | best classical, one tuning for all scenarios | RMSE (mm) | / PD "
        "| best classical, tuned per scenario (oracle) | RMSE (mm) | / PD |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for scen, b in bars.items():
        out.append(
            f"| {scen} | {pd.get(scen, float('nan')):.2f} | {b.one_tuning} | {rmse[scen, b.one_tuning]:.2f} "
            f"| {b.one_tuning_score:.3f} | {b.oracle} | {rmse[scen, b.oracle]:.2f} | {b.oracle_score:.3f} |"
        )
    return "\n".join(out) + "\n"


def groups_table(groups: list[dict]) -> str:
    out = [
        "| scenario | agent | seeds | per-seed RMSE / PD | per-seed episode p95, worst | median [95 % CI] "
        "| IQM [95 % CI] | / best classical, one tuning | vs it | / best classical, per scenario | vs it "
        "| / reference (no bar) | vs it | safe |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for g in groups:
        per_seed = ", ".join(f"{s:.3f}" for s in g["scores"])
        tails = "; ".join(f"{p:.3f}, {w:.3f}" for p, w in zip(g.get("p95s", []), g.get("worsts", []), strict=True))
        safe = safety_cell(g)
        one = fmt_interval(g.get("vs_one", math.nan), g.get("vs_one_lo", math.nan), g.get("vs_one_hi", math.nan))
        oracle = fmt_interval(
            g.get("vs_oracle", math.nan), g.get("vs_oracle_lo", math.nan), g.get("vs_oracle_hi", math.nan)
        )
        reference = fmt_interval(
            g.get("vs_reference", math.nan), g.get("vs_reference_lo", math.nan), g.get("vs_reference_hi", math.nan)
        )
        out.append(
            f"| {g['scenario']} | {g['label']} | {g['seeds']} | {per_seed} | {tails or '-'} "
            f"| {fmt_interval(g['median'], g['median_lo'], g['median_hi'])} "
            f"| {fmt_interval(g['iqm'], g['iqm_lo'], g['iqm_hi'])} | {one} | {g.get('verdict_one', '-')} "
            f"| {oracle} | {g.get('verdict_oracle', '-')} | {reference} | {g.get('verdict_reference', '-')} | {safe} |"
        )
    return "\n".join(out) + "\n"


def gains_text(gains: dict[str, Any]) -> str:
    from agents.control.ladder import label

    one = gains["one_tuning_best"]
    lines = [
        f"Integral gains from `{gains.get('command', 'python -m agents.classical')}` on training seeds "
        f"{gains.get('seeds', '')} (never the evaluation seeds):",
        "* one tuning for all five scenarios (least geometric mean of RMSE / PD): "
        f"**{label(one['kind'], one['gain'])}** "
        f"(geometric mean {math.exp(one['log_geomean_vs_pd']):.3f}); per kind: "
        + ", ".join(f"{k} k={g:g}" for k, g in gains["one_tuning"].items()),
        "* tuned per scenario: "
        + "; ".join(
            f"{s}: " + ", ".join(f"{k} k={g:g}" for k, g in per.items()) + f" (best: {label(**gains['oracle'][s])})"
            for s, per in gains["per_scenario"].items()
        ),
    ]
    return "\n".join(lines) + "\n"


# the report's two passes: (randomised, title)
PASSES = ((False, "as the scenarios define them"), (True, "with domain randomisation"))


def report_markdown(
    rows: list[dict], episodes: list[dict], gains: dict[str, Any], header: str = ""
) -> tuple[str, list[dict]]:
    """The whole benchmark report, and the agent groups (both passes) it tabulates."""
    parts = [header, "## Classical gains\n", gains_text(gains)]
    groups = []
    for randomized, title in PASSES:
        pass_rows = [r for r in rows if is_randomized(r["controller"]) == randomized]
        if not pass_rows:
            continue
        bars = classical_bars(pass_rows, gains, randomized)
        pass_groups = agent_groups(episodes, pass_rows, bars, randomized)
        groups.extend({**g, "randomized": randomized} for g in pass_groups)
        parts += [f"## Best classical per scenario, {title}\n", bars_table(pass_rows, bars)]
        parts += agents_section(pass_groups, title)
        parts += [f"## All controllers, {title}\n", controller_table(pass_rows, episodes)]
    return "\n".join(parts), groups


def agents_section(groups: list[dict], title: str) -> list[str]:
    """The verdict of one pass: the agents' scores over training seeds against the classical bars."""
    if not groups:
        return []
    return [
        f"## Agents over training seeds, {title}\n",
        "Score: mean RMSE / PD's on the same episodes, per seed; median and IQM over seeds with 95 % "
        "stratified-bootstrap intervals (rliable); a win needs the whole interval below the bar, "
        f"else tie; safe: for every seed the mean RMSE <= {SAFE_RATIO} x PD's and the 95th percentile of the "
        f"per-episode ratios to PD <= {SAFE_P95}, and no failure PD does not have. The reference is the guarded "
        "loop at a constant gain (the default formulation's zero-learning controller), not a bar.\n",
        groups_table(groups),
    ]


def verdict_markdown(rows: list[dict], episodes: list[dict], gains: dict[str, Any]) -> str:
    """The report's verdict sections alone (:func:`agents_section` of each pass), as ``report_markdown`` has them."""
    parts = []
    for randomized, title in PASSES:
        pass_rows = [r for r in rows if is_randomized(r["controller"]) == randomized]
        if pass_rows:
            bars = classical_bars(pass_rows, gains, randomized)
            parts += agents_section(agent_groups(episodes, pass_rows, bars, randomized), title)
    return "\n".join(parts)


def figure_png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    return buf.getvalue()


def distinct_colours(n: int) -> list[tuple[float, float, float, float]]:
    """``n`` colours no two alike: tab10's ten hues, then tab20's lighter shade of each, then evenly spaced hues."""
    from matplotlib import colormaps

    tab20 = colormaps["tab20"].colors
    palette = [tab20[i] for i in range(0, 20, 2)] + [tab20[i] for i in range(1, 20, 2)]
    if n <= len(palette):
        return [(*c, 1.0) for c in palette[:n]]
    return [colormaps["hsv"](k / n) for k in range(n)]


def plots(out: Path, episodes: list[dict], rows: list[dict], groups: list[dict], write) -> list[Path]:
    """RMSE bars per controller, per-seed spread of every agent, first-episode error traces."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    written = []
    plain = [r for r in rows if not is_randomized(r["controller"])]
    scenarios = list(dict.fromkeys(r["scenario"] for r in plain))
    labels = list(dict.fromkeys(r["label"] for r in plain))
    fig, ax = plt.subplots(figsize=(max(6, 2.4 * len(scenarios)) + 2.5, 4.6), layout="constrained")
    width = 0.8 / max(len(labels), 1)
    for j, (lab, colour) in enumerate(zip(labels, distinct_colours(len(labels)), strict=True)):
        vals = [
            np.median([r["rmse_mm"] for r in plain if r["scenario"] == s and r["label"] == lab] or [np.nan])
            for s in scenarios
        ]
        ax.bar(np.arange(len(scenarios)) + j * width, vals, width, label=lab, color=colour)
    ax.set_xticks(np.arange(len(scenarios)) + 0.4 - width / 2, scenarios, fontsize=9)
    ax.set(ylabel="Cartesian RMSE [mm] (log; median over seeds)", yscale="log", title="Tracking error per controller")
    fig.legend(loc="outside right upper", fontsize=9, frameon=False)  # one entry a line, beside the axes
    write(out / "rmse_bars.png", figure_png(fig))
    written.append(out / "rmse_bars.png")
    plt.close(fig)
    plain_groups = [g for g in groups if not g.get("randomized")]
    if plain_groups:
        agents = list(dict.fromkeys(g["label"] for g in plain_groups))
        fig, ax = plt.subplots(figsize=(max(6, 2.4 * len(scenarios)), 4.0))
        for j, lab in enumerate(agents):
            for i, s in enumerate(scenarios):
                g = next((g for g in plain_groups if g["label"] == lab and g["scenario"] == s), None)
                if g is None:
                    continue
                x = i + (j - (len(agents) - 1) / 2) * 0.8 / max(len(agents), 1)
                ax.scatter([x] * len(g["scores"]), g["scores"], s=14, color=f"C{j}", label=lab if i == 0 else None)
                ax.errorbar(
                    x,
                    g["median"],
                    yerr=[[g["median"] - g["median_lo"]], [g["median_hi"] - g["median"]]],
                    fmt="_",
                    color=f"C{j}",
                    ms=14,
                    capsize=3,
                )
                if "bar_one" in g and j == 0:
                    ax.hlines(
                        g["bar_one_score"],
                        i - 0.4,
                        i + 0.4,
                        colors="k",
                        linestyles="--",
                        label="best classical, one tuning" if i == 0 else None,
                    )
                    ax.hlines(
                        g["bar_oracle_score"],
                        i - 0.4,
                        i + 0.4,
                        colors="grey",
                        linestyles=":",
                        label="best classical, per scenario" if i == 0 else None,
                    )
        ax.axhline(1.0, color="r", lw=0.8, label="PD")
        ax.set_xticks(range(len(scenarios)), scenarios, fontsize=8)
        ax.set(ylabel="RMSE / PD (log)", yscale="log", title="Per-seed scores (dots), median and 95 % CI")
        ax.legend(fontsize=6)
        fig.tight_layout()
        write(out / "seed_spread.png", figure_png(fig))
        written.append(out / "seed_spread.png")
        plt.close(fig)
    for s in scenarios:
        fig, ax = plt.subplots(figsize=(7, 3.2))
        for lab in labels:
            ep = next((e for e in episodes if e["scenario"] == s and e.get("label") == lab and "trace" in e), None)
            if ep:
                ax.plot(ep["trace"]["t"], ep["trace"]["error_mm"], label=lab, lw=1)
        ax.set(
            title=f"{s}: tracking error, first evaluation episode", xlabel="t [s]", ylabel="error [mm]", yscale="log"
        )
        ax.legend(fontsize=6)
        fig.tight_layout()
        name = out / f"error_{s}.png"
        write(name, figure_png(fig))
        written.append(name)
        plt.close(fig)
    return written


def write_outputs(
    out: Path, records: list[dict], rows: list[dict], gains: dict[str, Any] | None, make_plots: bool, header: str
) -> None:
    """benchmark.md, episodes.json / .csv, seeds.csv (one row per model and scenario) and plots."""
    if gains is not None:
        text, groups = report_markdown(rows, records, gains, header)
    else:
        text, groups = header + "\n" + controller_table(rows, records), []
    atomic_write(out / "benchmark.md", text)
    slim = [{k: v for k, v in e.items() if k != "trace"} for e in records]
    atomic_write(out / "episodes.json", json.dumps({"summary": rows, "groups": groups, "episodes": slim}, indent=1))
    atomic_write(out / "episodes.csv", csv_text(slim))
    seed_rows = [
        {
            "label": r["label"],
            "model": r["controller"],
            "scenario": r["scenario"],
            "score_rmse_vs_pd": r["rmse_vs_pd"],
            "rmse_mm": r["rmse_mm"],
            "rmse_vs_best_one": r.get("rmse_vs_best_one", math.nan),
            "rmse_vs_best_oracle": r.get("rmse_vs_best_oracle", math.nan),
            "ratio_median": r.get("ratio_median", math.nan),
            "ratio_p95": r.get("ratio_p95", math.nan),
            "ratio_worst": r.get("ratio_worst", math.nan),
            "ratio_worst_seed": r.get("ratio_worst_seed", -1),
            "failures": round(r["failed"] * r["episodes"]),
            "episodes": r["episodes"],
        }
        for r in rows
    ]
    atomic_write(out / "seeds.csv", csv_text(seed_rows))
    if make_plots:
        plots(out, records, rows, groups, atomic_write)


def csv_text(rows: list[dict]) -> str:
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(rows[0]))
    writer.writeheader()
    writer.writerows(rows)
    return buf.getvalue()
