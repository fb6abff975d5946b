"""The classical ladder's gain sweep: ``python -m agents.classical --out configs/classical_gains.yaml``.

It evaluates the integral loops (``PD+I``: PD plus integral action on the camera error; ``PD+FF+I``:
the same on top of the feedforward PD) over a grid of gains on **training seeds** (``SWEEP_SEED0 + i``,
never the benchmark's evaluation seeds) and writes the table and two choices:

* ``one_tuning``: the one (controller, gain) for all five scenarios that minimises the geometric
  mean over them of RMSE / PD (what a practitioner deploys without knowing the scenario);
* ``per_scenario``: per scenario, the (controller, gain) of least RMSE / PD over the whole ladder
  (an oracle: it knows the scenario).

The benchmark reads that file (:func:`agents.control.ladder.load_gains`) and evaluates every rung of
the ladder with both tunings; a test checks that the file holds the argmin of its own table.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from agents.control.controller import Controller
from agents.control.ladder import GAINS_FILE, INTEGRAL_KINDS, label, policy_for
from agents.evaluation.episodes import SCENARIO_IDS, run_episode
from agents.training.persist import atomic_write

SWEEP_SEED0 = 0  # training seeds: the benchmark evaluates on 3_000_000 + i, the eval callback on 500_000 + seed
SWEEP_GAINS = (0.5, 1.0, 2.0, 3.0, 5.0, 10.0, 20.0, 40.0, 80.0)


def sweep(
    episodes: int = 5, gains: tuple[float, ...] = SWEEP_GAINS, scenarios: tuple[str, ...] | None = None
) -> list[dict[str, Any]]:
    """Mean RMSE [mm] of every rung and gain on ``episodes`` training seeds per scenario."""
    scenarios = scenarios or SCENARIO_IDS
    rungs = [("PD", None), ("PD+FF", None)] + [(k, g) for k in INTEGRAL_KINDS for g in gains]
    table = []
    for scenario in scenarios:
        for kind, gain in rungs:
            policy, env_kwargs = policy_for(kind, gain)
            ctrl = Controller(label(kind, gain), policy, env_kwargs)
            runs = [run_episode(scenario, ctrl, SWEEP_SEED0 + i) for i in range(episodes)]
            table.append(
                {
                    "scenario": scenario,
                    "kind": kind,
                    "gain": gain,
                    "rmse_mm": float(np.mean([r["rmse_mm"] for r in runs])),
                    "failures": int(sum(r["failed"] for r in runs)),
                }
            )
    pd = {r["scenario"]: r["rmse_mm"] for r in table if r["kind"] == "PD"}
    for row in table:
        row["rmse_vs_pd"] = row["rmse_mm"] / pd[row["scenario"]]
    return table


def choose(table: list[dict[str, Any]]) -> dict[str, Any]:
    """The one-tuning and per-scenario choices of a sweep table (failures disqualify a rung)."""
    scenarios = list(dict.fromkeys(r["scenario"] for r in table))

    def score(rows):  # failures count as infinitely bad
        return (
            math.inf if any(r["failures"] for r in rows) else float(np.mean([math.log(r["rmse_vs_pd"]) for r in rows]))
        )

    by_rung: dict[tuple[str, float | None], list[dict]] = {}
    for row in table:
        by_rung.setdefault((row["kind"], row["gain"]), []).append(row)
    geomean = {rung: score(rows) for rung, rows in by_rung.items()}
    one_tuning = {}
    for kind in INTEGRAL_KINDS:
        best = min((r for r in geomean if r[0] == kind), key=lambda r: geomean[r])
        one_tuning[kind] = best[1]
    best_kind, best_gain = min(geomean, key=lambda r: geomean[r])
    per_scenario, oracle = {}, {}
    for scenario in scenarios:
        rows = [r for r in table if r["scenario"] == scenario and not r["failures"]]
        per_scenario[scenario] = {  # None: every gain of that kind failed there
            kind: min((r for r in rows if r["kind"] == kind), key=lambda r: r["rmse_mm"], default={"gain": None})[
                "gain"
            ]
            for kind in INTEGRAL_KINDS
        }
        best = min(rows, key=lambda r: r["rmse_mm"])
        oracle[scenario] = {"kind": best["kind"], "gain": best["gain"]}
    return {
        "one_tuning": one_tuning,
        "one_tuning_best": {"kind": best_kind, "gain": best_gain, "log_geomean_vs_pd": geomean[best_kind, best_gain]},
        "per_scenario": per_scenario,
        "oracle": oracle,
    }


def markdown(table: list[dict[str, Any]]) -> str:
    scenarios = list(dict.fromkeys(r["scenario"] for r in table))
    rungs = list(dict.fromkeys((r["kind"], r["gain"]) for r in table))
    lines = ["| controller | " + " | ".join(scenarios) + " | geometric mean |", "|---" * (len(scenarios) + 2) + "|"]
    for kind, gain in rungs:
        rows = [
            next(r for r in table if r["scenario"] == s and r["kind"] == kind and r["gain"] == gain) for s in scenarios
        ]
        cells = [f"{r['rmse_vs_pd']:.3f}" + (f" ({r['failures']} failed)" if r["failures"] else "") for r in rows]
        gm = math.exp(np.mean([math.log(r["rmse_vs_pd"]) for r in rows]))
        lines.append(f"| {label(kind, gain)} | " + " | ".join(cells) + f" | {gm:.3f} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m agents.classical",
        description="Sweep the integral gains of the classical ladder on training seeds.",
    )
    parser.add_argument("--episodes", type=int, default=5, help="training-seed episodes per scenario and gain (>= 1)")
    parser.add_argument("--out", type=Path, default=GAINS_FILE, help="YAML file the benchmark reads")
    parser.add_argument(
        "--gains", default=",".join(f"{g:g}" for g in SWEEP_GAINS), help="comma-separated integral gains > 0 [1/s]"
    )
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error(f"--episodes must be >= 1, got {args.episodes}")
    try:
        gains = tuple(float(g) for g in args.gains.split(","))
    except ValueError:
        parser.error(f"--gains must be comma-separated numbers > 0, got {args.gains!r}")
    if not all(math.isfinite(g) and g > 0 for g in gains):
        parser.error(f"--gains must be comma-separated numbers > 0, got {args.gains!r}")
    if args.out.exists() and not args.out.is_file():
        parser.error(f"--out {args.out}: exists and is not a file")
    table = sweep(args.episodes, gains)
    result = {
        "command": "python -m agents.classical " + " ".join(argv if argv is not None else sys.argv[1:]),
        "seeds": f"{SWEEP_SEED0} .. {SWEEP_SEED0 + args.episodes - 1}",
        **choose(table),
        "table": table,
    }
    atomic_write(args.out, yaml.safe_dump(result, sort_keys=False))
    print(markdown(table))
    print(f"one tuning for all scenarios: {result['one_tuning_best']}; per kind: {result['one_tuning']}")
    print(f"per-scenario oracle: {result['oracle']}")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
