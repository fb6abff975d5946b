"""Learned vs PD control on a fixed evaluation suite.

``python -m agents.benchmark [--model [LABEL=]PATH ...] [--episodes N] [--out DIR]`` evaluates PD, PD +
feedforward and every given model on each registered scenario with fixed evaluation seeds (disjoint
from training seeds). Every controller sees the same episodes: the seed fixes the reference, the
plant, the calibration error, the wind realisation and the sensor noise before any action is taken.
Every controller is evaluated twice: as the scenario defines it, and with the env's domain
randomisation (``randomize=True``: mass, motor constants, rope stiffness, sensor noise, actuation
delay; rows marked ``[rand]`` and compared with ``PD [rand]``); ``--no-randomization`` skips the second.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import io
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import yaml

import cprd_gym

from .pd import CartesianIntegralPolicy, PDFeedforwardPolicy, PDPolicy
from .persist import atomic_write

EVAL_SEED0 = 1_000_000
SCENARIO_IDS = tuple(cprd_gym.ENV_IDS)
RANDOMIZED_SUFFIX = " [rand]"
METRICS = ("rmse_mm", "max_mm", "motor_rms_mrad", "saturation_pct", "slack_pct", "energy_J", "return", "failed")


@dataclass
class Controller:
    """Anything with SB3's ``predict``, the env arguments it needs, and optional obs normalisation."""

    name: str
    policy: Any
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    obs_mean: np.ndarray | None = None
    obs_var: np.ndarray | None = None
    clip_obs: float = 10.0

    def act(self, obs: np.ndarray) -> np.ndarray:
        if self.obs_mean is not None:
            obs = np.clip((obs - self.obs_mean) / np.sqrt(self.obs_var + 1e-8), -self.clip_obs, self.clip_obs)
        action, _ = self.policy.predict(obs.astype(np.float32), deterministic=True)
        return action


def load_model(path: str | Path) -> Controller:
    """Load a saved SB3 model with the task formulation it carries (:func:`agents.persist.read_task`);
    a model saved as a unit is verified against its manifest first and its VecNormalize statistics are
    applied to the observations. A model without a task of its own needs its run folder's
    ``config.yaml``; with neither it is refused (``ValueError``)."""
    from .algos import ALGOS
    from .persist import UnitError, manifest_path, read_task_record, unit_part, verify_unit

    path = Path(path)
    if not path.exists() and path.with_suffix(".zip").exists():
        path = path.with_suffix(".zip")
    if not path.is_file():
        raise ValueError(f"--model {path}: no such model file")
    try:
        record = read_task_record(path)
        manifest = verify_unit(path) if manifest_path(path).is_file() else None
    except UnitError as exc:
        raise ValueError(f"--model {exc}") from None
    run_dir = next((d for d in (path.parent, path.parent.parent) if (d / "config.yaml").is_file()), None)
    zoo_dir = path.parent / path.stem  # rl-baselines3-zoo: logs/<algo>/<env>_<n>/<env>.zip and <env>/args.yml
    if record is not None:
        env_kwargs, algo = dict(record["env_kwargs"]), record.get("algo")
    elif run_dir is not None:
        config = yaml.safe_load((run_dir / "config.yaml").read_text()) or {}
        env_kwargs, algo = dict(config.get("env_kwargs") or {}), config.get("algo")
    elif (zoo_dir / "args.yml").is_file():
        zoo_args = _zoo_yaml(zoo_dir / "args.yml")
        env_kwargs, algo = dict(zoo_args.get("env_kwargs") or {}), zoo_args.get("algo")
        run_dir = zoo_dir
    else:
        raise ValueError(
            f"--model {path}: the model carries no task formulation and has no config.yaml in its run folder "
            "(its action mode, observation set and agent period are unknown); attach one with "
            "agents.persist.add_task(path, agents.persist.task_record(env_kwargs))"
        )
    candidates = [algo] if algo in ALGOS else list(ALGOS)
    model = None
    for name in candidates:
        try:
            model = ALGOS[name].load(str(path), device="cpu")
            algo = name
            break
        except Exception:  # noqa: BLE001 - try the next algorithm class
            continue
    if model is None:
        raise ValueError(f"--model {path}: not loadable by any of {candidates}")
    ctrl = Controller(f"{algo.upper()} ({path.parent.name}/{path.stem})", model, env_kwargs)
    if manifest is not None:
        part = unit_part(path, manifest, "vecnormalize")
        stats_files = [part] if part is not None else []
    else:
        stats_files = [path.parent / "vecnormalize.pkl", run_dir / "vecnormalize.pkl" if run_dir else None]
    for stats in stats_files:
        if stats is not None and stats.is_file():
            import pickle

            with open(stats, "rb") as f:
                vn = pickle.load(f)
            ctrl.obs_mean, ctrl.obs_var, ctrl.clip_obs = vn.obs_rms.mean, vn.obs_rms.var, vn.clip_obs
            break
    if ctrl.obs_mean is None and record is not None and record.get("normalized"):
        raise ValueError(f"--model {path}: trained with VecNormalize, but its vecnormalize.pkl is not beside it")
    return ctrl


class _ZooLoader(yaml.SafeLoader):
    """Safe YAML plus the ``OrderedDict`` tag that rl-baselines3-zoo writes into ``args.yml``."""


_ZooLoader.add_constructor(
    "tag:yaml.org,2002:python/object/apply:collections.OrderedDict",
    lambda loader, node: dict(loader.construct_sequence(node, deep=True)[0]),
)


def _zoo_yaml(path: Path) -> dict:
    try:
        data = yaml.load(path.read_text(), Loader=_ZooLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError as exc:
        raise ValueError(f"{path}: not readable ({' '.join(str(exc).split())})") from None
    return data if isinstance(data, dict) else {}


def run_episode(env_id: str, controller: Controller, seed: int, keep_trace: bool = False) -> dict[str, Any]:
    env = gym.make(env_id, **controller.env_kwargs)
    obs, _ = env.reset(seed=seed)
    sq, motor, energy, ret, max_err = [], [], 0.0, 0.0, 0.0
    sat = np.zeros(3)
    slack = 0.0
    trace_t, trace_e = [], []
    terminated = truncated = False
    steps = 0
    while not (terminated or truncated):
        obs, reward, terminated, truncated, info = env.step(controller.act(obs))
        sq.append(info["tracking_error"] ** 2)
        motor.append(info["motor_error"] ** 2)
        max_err = max(max_err, info["max_error"])
        sat += info["saturation_fraction"]
        slack += info["slack_fraction"]  # of the substeps: comparable across agent periods
        energy += info["energy"]
        ret += reward
        steps += 1
        if keep_trace:
            trace_t.append(info["t"])
            trace_e.append(1e3 * info["tracking_error"])
    env.close()
    out = {
        "scenario": env_id,
        "controller": controller.name,
        "seed": seed,
        "rmse_mm": 1e3 * math.sqrt(float(np.mean(sq))),
        "max_mm": 1e3 * max_err,
        "motor_rms_mrad": 1e3 * math.sqrt(float(np.mean(motor))),
        "saturation_pct": (100.0 * sat / steps).tolist(),
        "slack_pct": 100.0 * slack / steps,
        "energy_J": energy,
        "return": ret,
        "failed": bool(terminated),
        "termination_reason": info["termination_reason"],
        "steps": steps,
    }
    if keep_trace:
        out["trace"] = {"t": trace_t, "error_mm": trace_e}
    return out


def mean_ci(values: list[float]) -> tuple[float, float]:
    """Mean and half-width of a 95 % confidence interval (Student t)."""
    x = np.asarray(values, dtype=np.float64)
    if len(x) < 2:
        return float(x.mean()), float("nan")
    t95 = {2: 12.71, 3: 4.30, 4: 3.18, 5: 2.78, 6: 2.57, 7: 2.45, 8: 2.36, 9: 2.31, 10: 2.26}.get(
        len(x), 1.96 if len(x) > 30 else 2.1
    )
    return float(x.mean()), float(t95 * x.std(ddof=1) / math.sqrt(len(x)))


def summarise(episodes: list[dict]) -> list[dict]:
    rows = []
    keys = sorted(
        {(e["scenario"], e["controller"]) for e in episodes},
        key=lambda k: (SCENARIO_IDS.index(k[0]) if k[0] in SCENARIO_IDS else 99, k[1]),
    )
    pd_rmse = {}
    for scen, name in keys:
        eps = [e for e in episodes if e["scenario"] == scen and e["controller"] == name]
        row = {"scenario": scen, "controller": name, "episodes": len(eps)}
        for m in METRICS:
            vals = [np.mean(e[m]) if m == "saturation_pct" else float(e[m]) for e in eps]
            row[m], row[m + "_ci"] = mean_ci(vals)
        row["saturation_pct_per_motor"] = np.mean([e["saturation_pct"] for e in eps], axis=0).tolist()
        if name in ("PD", "PD" + RANDOMIZED_SUFFIX):
            pd_rmse[scen, name.endswith(RANDOMIZED_SUFFIX)] = row["rmse_mm"]
        rows.append(row)
    for row in rows:
        base = pd_rmse.get((row["scenario"], row["controller"].endswith(RANDOMIZED_SUFFIX)))
        row["rmse_vs_pd"] = row["rmse_mm"] / base if base else float("nan")
    return rows


def markdown(rows: list[dict]) -> str:
    out = [
        "| scenario | controller | RMSE (mm) | max error (mm) | motor RMS error (mrad) | saturated 1/2/3 (%) "
        "| slack (%) | energy (J) | return | failures | RMSE / PD |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        sat = " / ".join(f"{s:.1f}" for s in r["saturation_pct_per_motor"])
        out.append(
            f"| {r['scenario']} | {r['controller']} | {r['rmse_mm']:.2f} ± {r['rmse_mm_ci']:.2f} "
            f"| {r['max_mm']:.2f} ± {r['max_mm_ci']:.2f} | {r['motor_rms_mrad']:.2f} | {sat} "
            f"| {r['slack_pct']:.1f} | {r['energy_J']:.0f} | {r['return']:.1f} ± {r['return_ci']:.1f} "
            f"| {r['failed'] * r['episodes']:.0f}/{r['episodes']} "
            f"| {r['rmse_vs_pd']:.3f} |"
        )
    return "\n".join(out) + "\n"


def plots(out: Path, episodes: list[dict], rows: list[dict]) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    written = []
    scenarios = [s for s in SCENARIO_IDS if any(e["scenario"] == s for e in episodes)]
    controllers = list(dict.fromkeys(r["controller"] for r in rows))
    fig, ax = plt.subplots(figsize=(max(6, 2.2 * len(scenarios)), 3.8))
    width = 0.8 / max(len(controllers), 1)
    for j, name in enumerate(controllers):
        vals = [
            next((r["rmse_mm"] for r in rows if r["scenario"] == s and r["controller"] == name), np.nan)
            for s in scenarios
        ]
        errs = [
            next((r["rmse_mm_ci"] for r in rows if r["scenario"] == s and r["controller"] == name), np.nan)
            for s in scenarios
        ]
        ax.bar(np.arange(len(scenarios)) + j * width, vals, width, yerr=errs, label=name, capsize=2)
    ax.set_xticks(np.arange(len(scenarios)) + 0.4 - width / 2, scenarios, fontsize=8)
    ax.set(
        ylabel="Cartesian RMSE [mm] (log)", yscale="log", title="Tracking error per controller and scenario (95 % CI)"
    )
    ax.legend(fontsize=7)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    atomic_write(out / "rmse_bars.png", buf.getvalue())
    written.append(out / "rmse_bars.png")
    plt.close(fig)
    for s in scenarios:
        fig, ax = plt.subplots(figsize=(7, 3.2))
        for name in controllers:
            ep = next((e for e in episodes if e["scenario"] == s and e["controller"] == name and "trace" in e), None)
            if ep:
                ax.plot(ep["trace"]["t"], ep["trace"]["error_mm"], label=name, lw=1)
        ax.set(
            title=f"{s}: tracking error, first evaluation episode", xlabel="t [s]", ylabel="error [mm]", yscale="log"
        )
        ax.legend(fontsize=7)
        fig.tight_layout()
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=110)
        name = out / f"error_{s}.png"
        atomic_write(name, buf.getvalue())
        written.append(name)
        plt.close(fig)
    return written


def randomized(ctrl: Controller) -> Controller:
    """The same controller evaluated with the env's domain randomisation (``randomize=True``)."""
    return dataclasses.replace(
        ctrl, name=ctrl.name + RANDOMIZED_SUFFIX, env_kwargs={**ctrl.env_kwargs, "randomize": True}
    )


def run_benchmark(
    controllers: list[Controller],
    episodes: int = 10,
    scenarios: tuple[str, ...] = SCENARIO_IDS,
    out: Path | None = None,
    seed0: int = EVAL_SEED0,
    make_plots: bool = True,
    with_randomization: bool = True,
) -> tuple[list[dict], list[dict]]:
    """Evaluate every controller on every scenario; optionally write table, JSON, CSV and plots.

    With ``with_randomization`` every controller is evaluated a second time with the env's domain
    randomisation (rows suffixed ``[rand]``, compared with ``PD [rand]``), on the same seeds.
    """
    unknown = [s for s in scenarios if s not in gym.registry]
    if unknown:
        raise ValueError(f"unknown scenario id(s) {unknown}; valid: {list(SCENARIO_IDS)}")
    if with_randomization:
        controllers = list(controllers) + [randomized(c) for c in controllers]
    records = []
    for scen in scenarios:
        for ctrl in controllers:
            for i in range(episodes):
                records.append(run_episode(scen, ctrl, seed0 + i, keep_trace=i == 0))
    rows = summarise(records)
    if out is not None:
        out = Path(out)
        table = markdown(rows)
        atomic_write(out / "benchmark.md", table)
        slim = [{k: v for k, v in e.items() if k != "trace"} for e in records]
        atomic_write(out / "episodes.json", json.dumps({"summary": rows, "episodes": slim}, indent=1))
        buf = io.StringIO()
        writer = csv.DictWriter(buf, fieldnames=list(slim[0]))
        writer.writeheader()
        writer.writerows(slim)
        atomic_write(out / "episodes.csv", buf.getvalue())
        if make_plots:
            plots(out, records, rows)
    return records, rows


def default_controllers() -> list[Controller]:
    return [
        Controller("PD", PDPolicy(), dict(PDPolicy.env_kwargs)),
        Controller("PD+FF", PDFeedforwardPolicy(), dict(PDFeedforwardPolicy.env_kwargs)),
        Controller("PD+I(xyz)", CartesianIntegralPolicy(), dict(CartesianIntegralPolicy.env_kwargs)),
    ]


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description="Benchmark learned residual agents against the paper's PD.")
    parser.add_argument(
        "--model", action="append", default=[], help="saved SB3 model (.zip), optionally LABEL=PATH; repeatable"
    )
    parser.add_argument("--episodes", type=int, default=10, help="evaluation episodes per scenario")
    parser.add_argument("--scenario", action="append", default=None, help=f"subset of {list(SCENARIO_IDS)}")
    parser.add_argument("--out", type=Path, default=Path("out/benchmark"), help="output folder")
    parser.add_argument("--no-plots", action="store_true")
    parser.add_argument(
        "--no-randomization", action="store_true", help="skip the second pass with the env's domain randomisation"
    )
    args = parser.parse_args(argv)

    def fail(message: str):  # one line, exit 2, before anything is evaluated
        parser.exit(2, f"{parser.prog}: error: {message}\n")

    if args.episodes < 1:
        fail("--episodes must be >= 1")
    existing = next(p for p in (args.out, *args.out.parents) if p.exists())
    if not existing.is_dir():
        fail(f"--out {args.out}: {existing} is a file; give a folder (checked before anything is evaluated)")
    controllers = default_controllers()
    try:
        for spec in args.model:
            label, sep, path = spec.partition("=")
            ctrl = load_model(path if sep else spec)
            controllers.append(dataclasses.replace(ctrl, name=label) if sep else ctrl)
        _, rows = run_benchmark(
            controllers,
            args.episodes,
            tuple(args.scenario or SCENARIO_IDS),
            args.out,
            make_plots=not args.no_plots,
            with_randomization=not args.no_randomization,
        )
    except ValueError as exc:
        fail(str(exc))
    print(markdown(rows))
    print(f"wrote {args.out}/benchmark.md, episodes.json, episodes.csv" + ("" if args.no_plots else " and plots"))


if __name__ == "__main__":
    main()
