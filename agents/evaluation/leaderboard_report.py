"""The leaderboard's report: ``docs/leaderboard/leaderboard.md`` and its plots, from the CSV files alone.

Per track and task, every algorithm's median and interquartile mean (IQM) of RMSE / PD over its training
seeds with 95 % stratified-bootstrap intervals (rliable, through :func:`agents.evaluation.report.seed_statistics`),
beside the classical rows scored on the same evaluation episodes (PD, PD + u^o, the one-tuning controller,
the per-scenario oracle); the aggregate over tasks; the headroom to the oracle per task; rliable's
probability of improvement (each algorithm over PD and over the one-tuning controller) and performance
profiles; a learning-curve plot per track. ``python -m agents.leaderboard report`` calls :func:`write_report`.
"""

from __future__ import annotations

import hashlib
import io
import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from agents.evaluation.report import interquartile_mean as iqm
from agents.evaluation.tracks import (
    CLASSICAL_CSV,
    CLASSICAL_ROLES,
    CURVES_CSV,
    EPISODES,
    SEEDS,
    TRACKS,
    Track,
    complete_cells,
    read_csv,
    seed0,
)

DIGEST_LINE = "Generated from `results.csv` sha256 "
HEADLINE_LEGEND = (
    'seeds in brackets; lower is better; 1 = PD; "failed F/N": F of the N evaluation episodes (all seeds '
    "together) ended early, and their RMSE covers only the steps they ran"
)
LEADER_LEGEND = (
    "the best algorithm is the lowest IQM among the rows with all five seeds and no failed episode on the task; "
    "best / one tuning below 1: it beats the one-tuning controller; best / oracle above 1: the headroom left to "
    "the oracle"
)
SUMMARY_BEGIN = "<!-- leaderboard summary: written by python -m agents.leaderboard report -->"
SUMMARY_END = "<!-- end of the leaderboard summary -->"


def group_label(row: dict[str, str], track: Track) -> str:
    """An algorithm's row name: its name, marked when its cells are not the protocol's."""
    if (int(row["timesteps"]), int(row["episodes"]), int(row["seed0"])) == (track.timesteps, EPISODES, seed0()):
        return row["algo"]
    return f"{row['algo']} ({row['timesteps']} steps, {row['episodes']} episodes: off protocol)"


def groups_of(rows: list[dict[str, str]], track: Track) -> dict[str, dict[str, dict[int, dict]]]:
    """``{label: {task: {seed: row}}}`` of one track's rows, labels in first-seen order."""
    out: dict[str, dict[str, dict[int, dict]]] = {}
    for r in rows:
        if r["track"] == track.name:
            out.setdefault(group_label(r, track), {}).setdefault(r["task"], {})[int(r["seed"])] = r
    return out


def point_estimates(rows: list[dict[str, str]], track: Track) -> dict[tuple[str, str], tuple[int, float, float]]:
    """Per (label, task): seeds, median and IQM of RMSE / PD (the numbers the tables print)."""
    out = {}
    for label, tasks in groups_of(rows, track).items():
        for task, by_seed in tasks.items():
            x = [float(r["rmse_vs_pd"]) for r in by_seed.values()]
            out[label, task] = (len(x), float(np.median(x)), iqm(x))
    return out


def failed_episodes(rows: list[dict[str, str]], track: Track) -> dict[tuple[str, str], tuple[int, int]]:
    """Per (label, task): failed and evaluated episodes over the seeds."""
    out = {}
    for label, tasks in groups_of(rows, track).items():
        for task, by_seed in tasks.items():
            sel = by_seed.values()
            out[label, task] = (sum(int(r["failures"]) for r in sel), sum(int(r["episodes"]) for r in sel))
    return out


def failure_note(failed: int, episodes: int) -> str:
    """`` failed F/N`` after a score whose episodes did not all run to the end ('' when none failed)."""
    return f" failed {failed}/{episodes}" if failed else ""


def classical_scores(classical: list[dict[str, str]], episodes: int) -> dict[tuple[str, str], dict]:
    """``{(scenario, role): row}`` of the classical rows on ``episodes`` evaluation episodes (a fixed scenario,
    one of the paper's Examples, is run once by the benchmark: its one episode stands for any number)."""
    from cprd_gym.task.scenarios import ENV_IDS, SCENARIOS

    def counts(r: dict[str, str]) -> bool:
        fixed = r["scenario"] in ENV_IDS and SCENARIOS[ENV_IDS[r["scenario"]]].draws_nothing
        return int(r["episodes"]) == episodes or (fixed and int(r["episodes"]) == 1)

    return {(r["scenario"], r["role"]): r for r in classical if counts(r)}


def interval_text(values: list[float]) -> tuple[str, str]:
    from agents.evaluation.report import seed_statistics

    st = seed_statistics(values)
    return (f"{st['median']:.3f} [{st['median_lo']:.3f}, {st['median_hi']:.3f}]",
            f"{st['iqm']:.3f} [{st['iqm_lo']:.3f}, {st['iqm_hi']:.3f}]")  # fmt: skip


def task_table(track: Track, rows: list[dict[str, str]], bars: dict[tuple[str, str], dict]) -> list[str]:
    """Per task: every algorithm's median / IQM of RMSE / PD with intervals, beside the classical rows."""
    from cprd_gym.task.formulation import benchmark_scenario

    out = ["| task | row | seeds | RMSE / PD median [95 % CI] | RMSE / PD IQM [95 % CI] | RMSE (mm) IQM "
           "| IQM RMSE / one tuning | IQM RMSE / oracle | failures | saturation (%) | slack (%) |",
           "|---|---|---|---|---|---|---|---|---|---|---|"]  # fmt: skip
    groups = groups_of(rows, track)
    for task in track.eval_ids:
        scen = benchmark_scenario(task)
        for label, tasks in groups.items():
            sel = list(tasks.get(task, {}).values())
            if not sel:
                continue
            med, mean = interval_text([float(r["rmse_vs_pd"]) for r in sel])
            col = {k: iqm([float(r[k]) for r in sel]) for k in ("rmse_mm", "rmse_vs_one", "rmse_vs_oracle")}
            fails = f"{sum(int(r['failures']) for r in sel)}/{sum(int(r['episodes']) for r in sel)}"
            sat = np.mean([float(r["saturation_pct"]) for r in sel])
            slack = np.mean([float(r["slack_pct"]) for r in sel])
            out.append(f"| {task} | {label} | {len(sel)} | {med} | {mean} | {col['rmse_mm']:.3f} "
                       f"| {col['rmse_vs_one']:.3f} | {col['rmse_vs_oracle']:.3f} | {fails} | {sat:.2f} "
                       f"| {slack:.2f} |")  # fmt: skip
        for role in CLASSICAL_ROLES:
            b = bars.get((scen, role))
            if b is not None:
                out.append(f"| {task} | *{role}*: {b['controller']} | - | {float(b['rmse_vs_pd']):.3f} | "
                           f"{float(b['rmse_vs_pd']):.3f} | {float(b['rmse_mm']):.3f} | | | "
                           f"{b['failures']}/{b['episodes']} | | |")  # fmt: skip
    return out


def headline_table(track: Track, rows: list[dict[str, str]], bars: dict[tuple[str, str], dict]) -> list[str]:
    """IQM of RMSE / PD per task (seeds in brackets) and over all tasks, beside the classical rows."""
    from agents.evaluation.report import task_statistics
    from cprd_gym.task.formulation import benchmark_scenario

    est, failed = point_estimates(rows, track), failed_episodes(rows, track)
    head = "| row | " + " | ".join(track.eval_ids) + " | all tasks: IQM [95 % CI] |"
    out = [head, "|---" * (len(track.eval_ids) + 2) + "|"]
    for label, tasks in groups_of(rows, track).items():
        cells = []
        for task in track.eval_ids:
            n, _, m = est.get((label, task), (0, math.nan, math.nan))
            cells.append(f"{m:.3f} ({n}){failure_note(*failed[label, task])}" if n else "-")
        seeds = sorted(set.intersection(*(set(tasks.get(t, {})) for t in track.eval_ids)))
        overall = "-"
        if seeds:
            st = task_statistics([[float(tasks[t][s]["rmse_vs_pd"]) for t in track.eval_ids] for s in seeds])
            overall = f"{st['iqm']:.3f} [{st['iqm_lo']:.3f}, {st['iqm_hi']:.3f}]"
        out.append(f"| {label} | " + " | ".join(cells) + f" | {overall} |")
    for role in CLASSICAL_ROLES:
        cells = [bars.get((benchmark_scenario(t), role)) for t in track.eval_ids]
        if any(cells):
            text = [f"{float(b['rmse_vs_pd']):.3f}{failure_note(int(b['failures']), int(b['episodes']))}" if b
                    else "- (no sweep)" for b in cells]  # fmt: skip
            names = sorted({b["controller"] for b in cells if b})
            overall = f"{iqm([float(b['rmse_vs_pd']) for b in cells]):.3f}" if all(cells) else "-"
            out.append(f"| *{role}* ({', '.join(names)}) | " + " | ".join(text) + f" | {overall} |")
    return out


def headroom_table(track: Track, rows: list[dict[str, str]], bars: dict[tuple[str, str], dict]) -> list[str]:
    """Per task: the best algorithm by IQM, its ratio to the one-tuning controller and to the oracle."""
    from cprd_gym.task.formulation import benchmark_scenario

    est, failed = point_estimates(rows, track), failed_episodes(rows, track)
    out = ["| task | best algorithm (IQM RMSE / PD) | one tuning | oracle | best / one tuning | best / oracle "
           "(headroom) |", "|---|---|---|---|---|---|"]  # fmt: skip
    for task in track.eval_ids:
        scen = benchmark_scenario(task)
        cand = [(m, label) for (label, t), (n, _, m) in est.items()
                if t == task and n == len(SEEDS) and not failed[label, t][0]]  # fmt: skip
        one, oracle = bars.get((scen, "one tuning")), bars.get((scen, "oracle"))
        if not cand or one is None or oracle is None:
            continue
        best = min(m for m, _ in cand)
        label = ", ".join(sorted(name for m, name in cand if f"{m:.3f}" == f"{best:.3f}"))  # ties as printed
        o, q = float(one["rmse_vs_pd"]), float(oracle["rmse_vs_pd"])
        out.append(f"| {task} | {label} ({best:.3f}) | {o:.3f} | {q:.3f} | {best / o:.3f} | {best / q:.3f} |")
    return out


def improvement_table(track: Track, rows: list[dict[str, str]], bars: dict[tuple[str, str], dict]) -> list[str]:
    """rliable's probability of improvement over tasks, with its 95 % stratified-bootstrap interval."""
    from cprd_gym.task.formulation import benchmark_scenario

    out = ["| algorithm | seeds | P(better than PD) [95 % CI] | P(better than the one-tuning controller) [95 % CI] |",
           "|---|---|---|---|"]  # fmt: skip
    for label, tasks in groups_of(rows, track).items():
        seeds = sorted(set.intersection(*(set(tasks.get(t, {})) for t in track.eval_ids)))
        if len(seeds) < 2:
            continue
        x = np.array([[float(tasks[t][s]["rmse_vs_pd"]) for t in track.eval_ids] for s in seeds])
        cells = []
        for role in ("PD", "one tuning"):
            ref = [bars.get((benchmark_scenario(t), role)) for t in track.eval_ids]
            if not all(ref):
                cells.append("-")
                continue
            y = np.tile([float(b["rmse_vs_pd"]) for b in ref], (len(seeds), 1))
            p, lo, hi = probability_of_improvement(x, y)
            cells.append(f"{p:.2f} [{lo:.2f}, {hi:.2f}]")
        out.append(f"| {label} | {len(seeds)} | " + " | ".join(cells) + " |")
    return out


def probability_of_improvement(x: np.ndarray, y: np.ndarray) -> tuple[float, float, float]:
    """P(a run of ``x`` has a lower RMSE / PD than one of ``y``) averaged over tasks (rliable's, on negated
    scores: lower is better here), with a seeded 95 % stratified-bootstrap interval."""
    import warnings

    from rliable import library as rly

    from agents.evaluation.report import BOOTSTRAP_REPS

    state = np.random.get_state()
    np.random.seed(0)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", FutureWarning)
            point, ci = rly.get_interval_estimates(
                {"pair": [-x, -y]}, improvement_probability, reps=BOOTSTRAP_REPS,
                random_state=np.random.RandomState(0),
            )  # fmt: skip
    finally:
        np.random.set_state(state)
    return float(np.ravel(point["pair"])[0]), float(np.ravel(ci["pair"])[0]), float(np.ravel(ci["pair"])[1])


def improvement_probability(scores_x: np.ndarray, scores_y: np.ndarray) -> float:
    """rliable's ``metrics.probability_of_improvement`` (runs x tasks; higher is better): per task the
    Mann-Whitney U of ``x`` over ``y`` divided by the pairs, ties counting one half, averaged over tasks. The same
    values, computed in one array operation instead of a scipy call per task (the bootstrap calls it 5000
    times per pair)."""
    if not (np.all(np.isfinite(scores_x)) and np.all(np.isfinite(scores_y))):
        return math.nan  # as rliable's Mann-Whitney gives
    x, y = scores_x[:, None, :], scores_y[None, :, :]
    return float(np.mean((x > y) + 0.5 * (x == y), axis=(0, 1)).mean())


def wall_time_lines(track: Track, rows: list[dict[str, str]]) -> list[str]:
    """Per algorithm: cells, median and total training time, the machines and thread counts."""
    out = ["| algorithm | cells | training time per cell, median (s) | training + evaluation, all cells (h) "
           "| machine | threads | dates |", "|---|---|---|---|---|---|---|"]  # fmt: skip
    for label, tasks in groups_of(rows, track).items():
        cells = {s: r for by_seed in tasks.values() for s, r in by_seed.items()}
        train = [float(r["train_seconds"]) for r in cells.values() if r["train_seconds"] not in ("", "nan")]
        total = sum(float(r["train_seconds"] or 0) + float(r["eval_seconds"] or 0) for r in cells.values())
        machines = ", ".join(sorted({r["machine"] for r in cells.values() if r["machine"]})) or "-"
        threads = ", ".join(sorted({r["threads"] for r in cells.values() if r["threads"]})) or "-"
        dates = sorted(r["date"] for r in cells.values() if r["date"])
        when = f"{dates[0]} .. {dates[-1]}" if dates else "-"
        med = f"{np.median(train):.0f}" if train else "-"
        out.append(f"| {label} | {len(cells)} | {med} | {total / 3600:.2f} | {machines} | {threads} | {when} |")
    return out


def track_tables(rows: list[dict[str, str]], bars: dict[tuple[str, str], dict]) -> dict[str, tuple[list, list]]:
    """Per track: its headline and headroom tables, made once for leaderboard.md and the README's summary."""
    return {t.name: (headline_table(t, rows, bars), headroom_table(t, rows, bars)) for t in TRACKS.values()}


def track_section(
    track: Track, rows: list[dict], bars: dict, tables: tuple[list, list], curves: list[dict], out: Path
) -> list[str]:
    from cprd_gym.envs.registration import registered_formulation
    from cprd_gym.task.formulation import benchmark_scenario

    headline, headroom = tables
    n_ep = next(iter(bars.values()))["episodes"] if bars else "-"
    lines = [
        f"## The {track.name} track",
        "",
        f"{track.summary[0].upper() + track.summary[1:]}. Training id `{track.train_id}` (registered formulation "
        f"`{registered_formulation(track.train_id) or 'the env defaults'}`), {track.timesteps} env steps per cell "
        f"for every algorithm; evaluation ids {', '.join(f'`{t}`' for t in track.eval_ids)}; classical rows on "
        f"{n_ep} episodes per scenario (the paper's fixed Examples once: their episodes are all the same).",
        "",
    ]
    lines += [f"**IQM of RMSE / PD over training seeds** ({HEADLINE_LEGEND}):", ""]
    lines += headline + [""]
    if not any(r["track"] == track.name for r in rows):
        return lines + ["No cell of this track is in `results.csv` yet.", ""]
    lines += ["**Per task**: median and IQM over seeds with 95 % stratified-bootstrap intervals (rliable); the "
              "classical rows (in italics) are single deterministic controllers on the same episodes.", ""]  # fmt: skip
    lines += task_table(track, rows, bars) + ["", f"**Headroom to the per-scenario oracle** ({LEADER_LEGEND}):", ""]
    lines += headroom + ["", "**Probability of improvement** (rliable, over tasks):", ""]
    lines += improvement_table(track, rows, bars) + ["", "**Wall time** (training with its periodic evaluations; "
                                                     "then the evaluation):", ""]  # fmt: skip
    lines += wall_time_lines(track, rows) + [""]
    from agents.evaluation.leaderboard_plots import learning_curve_plot, profile_plot

    references = {}
    for role in ("PD+FF", "one tuning", "oracle"):
        ref = [bars.get((benchmark_scenario(t), role)) for t in track.eval_ids]
        if all(ref):
            references[role] = [float(b["rmse_vs_pd"]) for b in ref]
    if profile_plot(track, groups_of(rows, track), out / f"profiles_{track.name}.png", references):
        lines += [f"![performance profiles, {track.name} track](profiles_{track.name}.png)", ""]
    if learning_curve_plot(track, curves, out / f"curves_{track.name}.png"):
        lines += [f"![learning curves, {track.name} track](curves_{track.name}.png)", ""]
    return lines


def write_report(
    results: Path, out: Path, readme: Path | None = None, log: Callable[[str], None] | None = None
) -> str:
    """Regenerate ``leaderboard.md`` and the plots in ``out`` from ``results`` and the CSV files beside it (and
    the summary block of ``readme``, when given); ``log`` gets a line as each track's section is done."""
    from agents.training.persist import atomic_write

    start = time.monotonic()

    rows = read_csv(results)
    bars = classical_bars(read_csv(Path(results).parent / CLASSICAL_CSV.name))
    tables = track_tables(rows, bars)
    curves = read_csv(Path(results).parent / CURVES_CSV.name)
    digest = hashlib.sha256(Path(results).read_bytes()).hexdigest() if Path(results).is_file() else "(none)"
    lines = [
        "# CPR-D leaderboard",
        "",
        f"{DIGEST_LINE}`{digest}` by `python -m agents.leaderboard report`; the protocol is "
        "[protocol.md](protocol.md). Scores are RMSE / PD: each model's mean tracking RMSE over the evaluation "
        f"episodes ({EPISODES} per scenario, the benchmark's test seeds {seed0()} + i) over PD's on the same "
        f"episodes. Training seeds {list(SEEDS)}; every cell's exact command is in `results.csv`.",
        "",
    ]
    for track in TRACKS.values():
        lines += track_section(track, rows, bars, tables[track.name], curves, Path(out))
        if log is not None:
            log(f"{track.name} track: tables, intervals and plots done ({time.monotonic() - start:.0f} s)")
    text = "\n".join(lines) + "\n"
    atomic_write(Path(out) / "leaderboard.md", text)
    if readme is not None:
        write_summary(results, readme, tables)
    return text


def classical_bars(classical: list[dict[str, str]]) -> dict[tuple[str, str], dict]:
    """The classical rows on the protocol's episodes (or, for a table without them, on the most episodes)."""
    return classical_scores(classical, EPISODES) or classical_scores(
        classical, max((int(r["episodes"]) for r in classical), default=0)
    )


def summary(results: Path, tables: dict[str, tuple[list, list]] | None = None) -> str:
    """Every track's headline table (IQM of RMSE / PD per task, beside the classical rows) and its leader per
    task against the one-tuning controller and the oracle: the README's. ``tables``: :func:`track_tables` of
    ``results``, when already made."""
    rows = read_csv(results)
    if tables is None:
        tables = track_tables(rows, classical_bars(read_csv(Path(results).parent / CLASSICAL_CSV.name)))
    done = {t.name: len({c for c in complete_cells(rows, t, t.timesteps, EPISODES) if c[0] in t.rows})
            for t in TRACKS.values()}  # fmt: skip
    cells = sum(len(t.rows) for t in TRACKS.values()) * len(SEEDS)
    lines = [f"Protocol cells in the table: {sum(done.values())} of {cells} "
             f"({', '.join(f'{name} {n}' for name, n in done.items())}); scores are IQMs over training seeds "
             f"({HEADLINE_LEGEND}).", ""]  # fmt: skip
    for track in TRACKS.values():
        lines += [f"**{track.name.capitalize()} track** (train on `{track.train_id}`):", ""]
        headline, headroom = tables[track.name]
        lines += headline + [""]
        if any(r["track"] == track.name for r in rows):
            lines += [f"The leader per task ({LEADER_LEGEND}):", ""]
            lines += headroom + [""]
    return "\n".join(lines)


def replace_summary(text: str, block: str) -> str:
    """``text`` with what stands between the summary markers replaced by ``block``."""
    head, sep, rest = text.partition(SUMMARY_BEGIN + "\n")
    _, sep2, tail = rest.partition(SUMMARY_END)
    if not (sep and sep2):
        raise ValueError(f"the summary markers {SUMMARY_BEGIN!r} ... {SUMMARY_END!r} are missing")
    return head + sep + block + "\n" + sep2 + tail


def write_summary(results: Path, readme: Path, tables: dict[str, tuple[list, list]] | None = None) -> None:
    """Rewrite the summary block of ``readme`` from ``results`` (atomically; only when it changes)."""
    from agents.training.persist import atomic_write

    text = Path(readme).read_text()
    new = replace_summary(text, summary(results, tables))
    if new != text:
        atomic_write(Path(readme), new)


def committed_digest(markdown: str) -> str | None:
    """The ``results.csv`` digest a generated ``leaderboard.md`` names."""
    for line in io.StringIO(markdown):
        if line.startswith(DIGEST_LINE):
            return line[len(DIGEST_LINE) :].split("`")[1]
    return None


def table_numbers(rows: list[dict[str, Any]]) -> dict[str, str]:
    """Per track, label and task: the headline IQM text the report prints (for the consistency test)."""
    out = {}
    for track in TRACKS.values():
        failed = failed_episodes(rows, track)
        for (label, task), (n, _, m) in point_estimates(rows, track).items():
            out[f"{track.name}|{label}|{task}"] = f"{m:.3f} ({n}){failure_note(*failed[label, task])}"
    return out
