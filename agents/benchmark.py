"""Learned vs classical control on a fixed evaluation suite: the command line.

``python -m agents.benchmark [--model [LABEL=]PATH_OR_GLOB ...] [--episodes N] [--out DIR]`` evaluates
the classical ladder (PD, PD+FF, PD+I, PD+FF+I with the integral gains of
``configs/classical_gains.yaml``: one tuning for all scenarios, and one per scenario), the guarded
loop at a constant gain as a reference row (no bar), and every given model on each benchmark
scenario with the fixed evaluation seeds of :mod:`agents.evaluation.episodes`. Several
models under one label (``--model "SAC=runs/*__sac__*/best/best_model.zip"``) are the training
seeds of that label: each is scored on its own, and the report gives the median and IQM over them
(:mod:`agents.evaluation.report`). Every controller is evaluated twice: as the scenario defines it, and with
the env's domain randomisation (``randomize=True``; rows marked ``[rand]``, compared with
``PD [rand]``); ``--no-randomization`` skips the second.
"""

from __future__ import annotations

import dataclasses
import glob
import os
import shlex
import sys
import time
from pathlib import Path

from agents.evaluation.episodes import (
    DEFAULT_EPISODES,
    EVAL_SEED0,
    SCENARIO_IDS,
    SEED_RANGE,
    TEST_SEED0,
    VALIDATION_SEED0,
    Controller,
    default_controllers,
    load_model,
    run_benchmark,
)
from cprd_gym.experiments.cli import OneLineParser, check_output, command


def expand_models(specs: list[str]) -> list[Controller]:
    """``[LABEL=]PATH_OR_GLOB`` specs -> one controller per matching model. Models under one label (from
    one glob or several flags) are that label's seeds, named ``LABEL #0``, ``LABEL #1`` ...; an unlabelled
    model is its own label. Two models that would share a name (and so be pooled) are an error."""
    entries: list[tuple[str, Controller]] = []
    for spec in specs:
        label, sep, pattern = spec.partition("=")
        if not sep:
            label, pattern = "", spec
        paths = sorted(glob.glob(pattern)) if glob.has_magic(pattern) else [pattern]
        if not paths:
            raise ValueError(f"--model {spec}: no model matches {pattern!r}")
        entries.extend((label, load_model(path)) for path in paths)
    counts: dict[str, int] = {}
    for label, _ in entries:
        counts[label] = counts.get(label, 0) + 1
    out, seen, index = [], {}, {}
    for label, ctrl in entries:
        if label:
            k = index[label] = index.get(label, -1) + 1
            ctrl = dataclasses.replace(ctrl, name=label if counts[label] == 1 else f"{label} #{k}", label=label)
        if ctrl.name in seen:
            raise ValueError(
                f"--model: {seen[ctrl.name]} and {ctrl.source} would both be {ctrl.name!r} (and be pooled); "
                "give them labels (LABEL=PATH; one label over several models makes them seeds of that label)"
            )
        seen[ctrl.name] = ctrl.source
        out.append(ctrl)
    return out


@command("agents.benchmark")
def main(argv: list[str] | None = None) -> int:
    parser = OneLineParser(
        prog="python -m agents.benchmark", description="Benchmark learned residual agents against classical control."
    )
    parser.add_argument(
        "--model",
        action="append",
        default=[],
        help="saved SB3 model (.zip), optionally LABEL=PATH; PATH may be a glob (the seeds of LABEL); repeatable",
    )
    parser.add_argument(
        "--episodes",
        type=int,
        default=DEFAULT_EPISODES,
        help=f"evaluation episodes per scenario (default {DEFAULT_EPISODES}; a fixed scenario runs once unrandomised)",
    )
    parser.add_argument("--scenario", action="append", default=None, help=f"subset of {list(SCENARIO_IDS)}")
    parser.add_argument("--out", type=Path, default=Path("out/benchmark"), help="output folder")
    parser.add_argument("--no-plots", action="store_true", help="write the tables only, no figures")
    parser.add_argument(
        "--validation",
        action="store_true",
        help=f"evaluate on the validation seeds {VALIDATION_SEED0} + i (to choose between candidates) instead of "
        f"the evaluation seeds {EVAL_SEED0} + i (headline figures)",
    )
    parser.add_argument(
        "--test",
        action="store_true",
        help=f"evaluate on the test seeds {TEST_SEED0} + i: once per adopted default, after its choice, to "
        "confirm figures whose choice was made on the evaluation seeds",
    )
    parser.add_argument(
        "--no-randomization", action="store_true", help="skip the second pass with the env's domain randomisation"
    )
    args = parser.parse_args(argv)

    def fail(message: str):  # one line, exit 2, before anything is evaluated
        parser.exit(2, f"error: {message}\n")

    if args.validation and args.test:
        fail("--validation and --test name two seed sets; give at most one")
    if not 1 <= args.episodes <= SEED_RANGE:
        fail(f"--episodes must be in [1, {SEED_RANGE}] (each seed set is {SEED_RANGE} wide), got {args.episodes}")
    try:
        check_output("--out", args.out, folder=True)
    except ValueError as exc:
        fail(str(exc))
    scenarios = tuple(args.scenario or SCENARIO_IDS)
    seed_set = "validation" if args.validation else "test" if args.test else "evaluation"
    seed0 = {"validation": VALIDATION_SEED0, "test": TEST_SEED0, "evaluation": EVAL_SEED0}[seed_set]
    try:
        unknown = [s for s in scenarios if s not in SCENARIO_IDS]
        if unknown:
            raise ValueError(f"--scenario {unknown}: not a benchmark scenario; valid: {list(SCENARIO_IDS)}")
        controllers = default_controllers(scenarios)
        controllers.extend(expand_models(args.model))
        command = shlex.join(["python", "-m", "agents.benchmark", *(argv if argv is not None else sys.argv[1:])])
        header = report_header(command, seed_set, seed0, args.episodes)
        _, rows = run_benchmark(
            controllers,
            args.episodes,
            scenarios,
            args.out,
            make_plots=not args.no_plots,
            with_randomization=not args.no_randomization,
            header=header,
            seed0=seed0,
        )
    except (ValueError, OSError) as exc:
        fail(str(exc))
    print((args.out / "benchmark.md").read_text())
    print(
        f"wrote {args.out}/benchmark.md, episodes.json, episodes.csv, seeds.csv"
        + ("" if args.no_plots else " and plots")
    )
    return 0


def report_header(command: str, seed_set: str, seed0: int, episodes: int) -> str:
    """The report's title and how it was made: the command, date, CPU cores, torch threads and seeds."""
    return (
        "# Benchmark: learned vs classical control\n\n"
        f"Command: `{command}`; "
        f"{time.strftime('%Y-%m-%d %H:%M %Z')}; {os.cpu_count()} CPU cores, torch threads "
        f"{_torch_threads()}; {seed_set} seeds {seed0} .. "
        f"{seed0 + episodes - 1}.\n"
    )


def _torch_threads() -> int:
    import torch

    return torch.get_num_threads()


if __name__ == "__main__":
    sys.exit(main())
