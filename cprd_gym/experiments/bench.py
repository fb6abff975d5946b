"""Speed benchmark: the compiled kernel (and the env, when available) next to the plain-C limit.

Run ``python -m cprd_gym.bench``. It compiles ``shared/bench/limit.c`` (beside the repository, or
``$CPRD_LIMIT_C``) with ``gcc -O2 -march=native`` in the same invocation, runs it, and prints ns
per 10 kHz substep for one system and per system in a batch of 64, both holding still under the paper's wind
as the C loop does;
the same two while the reference moves (the paper's line back and forth, work the C loop does not do:
no target); a pure-numpy loop of the same model; the two holding figures with elastic ropes; and the
ratios to C. The kernel figures run in rounds, each round timing the C loop
and then every kernel figure back to back; a ratio is taken within a round (best and median over the
rounds), since a shared machine's speed can drift by up to 2x within minutes. Without the C loop
(no ``limit.c`` or no gcc) it prints the timings alone and says in one line why the ratios are missing.
"""

from __future__ import annotations

import argparse
import os
import time
from types import ModuleType

import numpy as np

from cprd_gym.experiments.c_limit import CLoop, paired_rounds, unavailable_reason
from cprd_gym.experiments.env_bench import print_env_bench
from cprd_gym.physics import kernel as K
from cprd_gym.physics.disturbances import Disturbance
from cprd_gym.physics.dynamics import forward_acceleration
from cprd_gym.physics.kinematics import jacobian, motor_angles
from cprd_gym.physics.params import CPRDParams
from cprd_gym.physics.simulator import build_system
from cprd_gym.physics.trajectory import PAPER_END, PAPER_PEAK_SPEED, PAPER_START, Move, Trajectory

REFERENCES = ("hold", "moving")
MOVING_LEGS, LEG_TIME = 32, 3.0  # the moving plan: the paper's line back and forth, 96 s of motion
MOVING_SUBSTEPS = int(MOVING_LEGS * LEG_TIME / CPRDParams().dt)  # a system's most timed substeps on it


def benchmark_plan(reference: str, point: tuple[float, float, float]) -> Trajectory:
    """``"hold"``: still at ``point`` from the start (a zero-length move over the first 10 substeps), as the
    C loop holds still; ``"moving"``: the paper's line back and forth from its start (``point`` is then the
    paper's start), moving at every one of a system's first ``MOVING_SUBSTEPS`` substeps."""
    if reference == "hold":
        return Trajectory([Move(point, point, 0.0, 1e-3, 5e-4)], 1e6)
    if reference == "moving" and point == PAPER_START:
        ends = (PAPER_START, PAPER_END)
        legs = [
            Move.with_peak_speed(ends[i % 2], ends[1 - i % 2], LEG_TIME * i, LEG_TIME, PAPER_PEAK_SPEED)
            for i in range(MOVING_LEGS)
        ]
        return Trajectory(legs, 1e6)
    if reference == "moving":
        raise ValueError(f"the moving plan starts at the paper's start {PAPER_START}, got {point}")
    raise ValueError(f"reference must be one of {REFERENCES}, got {reference!r}")


def _system(params: CPRDParams, reference: str = "hold"):
    """A fresh benchmark system: rigid ropes under the paper's wind from the C loop's start point;
    elastic ropes (holding only) at a taut pose under a steady 20 N wind (real ropes go slack under the
    paper's 200 N wind at its start corner)."""
    if params.rope_model == "elastic":
        plan, wind = benchmark_plan(reference, (2.0, 1.4, -0.8)), Disturbance.steady((20.0, 10.0, 0.0))
    else:
        plan, wind = benchmark_plan(reference, PAPER_START), Disturbance.paper()
    return build_system(params, plan, wind, duration=1.0)


def _check_regime(reference: str, substeps: int) -> None:
    if reference == "moving" and substeps > MOVING_SUBSTEPS:
        raise ValueError(f"a system may run at most {MOVING_SUBSTEPS} substeps on the moving plan, got {substeps}")


def _check_ok(state: np.ndarray) -> None:
    if np.any(np.atleast_2d(state)[:, K.STATE["status"]] != 0):
        raise RuntimeError("benchmark system left the safe state: its timings would be wrong")


def kernel_single_ns(
    params: CPRDParams,
    substeps_per_call: int = 100,
    total: int = 2_000_000,
    kernel: ModuleType = K,
    reference: str = "hold",
) -> float:
    """ns per substep of one fresh system over ``total`` substeps (one timing); ``kernel`` is the module
    whose ``advance`` runs (another revision's, for ``research/kernel_ab_probe.py``), ``reference`` one of
    ``REFERENCES``."""
    _check_regime(reference, total)
    s = _system(params, reference)
    z = np.zeros(3)
    log = np.empty((0, K.NLOG))
    args = (s.state, s.plant, s.ctrl, s.traj, s.spec, s.gust, z, z, z)
    kernel.advance(*args, 1, s.aux, log, 1)  # compile / warm up
    calls = max(1, total // substeps_per_call)
    t0 = time.perf_counter()
    for _ in range(calls):
        kernel.advance(*args, substeps_per_call, s.aux, log, 1)
    ns = (time.perf_counter() - t0) / (calls * substeps_per_call) * 1e9
    _check_ok(s.state)
    return ns


def kernel_batch_ns(
    params: CPRDParams,
    batch: int = 64,
    substeps_per_call: int = 100,
    total: int = 2_000_000,
    kernel: ModuleType = K,
    reference: str = "hold",
) -> float:
    """ns per substep and system of ``batch`` fresh systems over ``total`` substeps in all (one timing),
    through ``kernel.advance_batch``; each system runs ``total / batch`` substeps (holding: the single
    system's regime, the hold; moving: a shorter stretch of the same motion than the single system's)."""
    _check_regime(reference, total // batch)
    systems = [_system(params, reference) for _ in range(batch)]
    arrays = [np.stack([getattr(s, a) for s in systems]) for a in ("state", "plant", "ctrl", "traj", "spec", "gust")]
    zero = np.zeros((batch, 3))
    aux = np.zeros((batch, K.NA))
    kernel.advance_batch(*arrays, zero, zero, zero, 1, aux)
    calls = max(1, total // (substeps_per_call * batch))
    t0 = time.perf_counter()
    for _ in range(calls):
        kernel.advance_batch(*arrays, zero, zero, zero, substeps_per_call, aux)
    ns = (time.perf_counter() - t0) / (calls * substeps_per_call * batch) * 1e9
    _check_ok(arrays[0])
    return ns


def numpy_loop_ns(params: CPRDParams, substeps: int = 2000) -> float:
    """The same closed loop written with the plain numpy functions of the package."""
    p = np.array([0.3, 1.8, -0.2])
    v = np.zeros(3)
    theta_ref = motor_angles(p, params)
    t0 = time.perf_counter()
    for i in range(substeps):
        t = i * params.dt
        wind = np.array([100.0 * (np.sin(4 * np.pi * t) + np.sin(32 * np.pi * t)), 0.0, 0.0])
        theta_dot = jacobian(p, params) @ v
        u = np.clip(
            params.K_lp * (theta_ref - motor_angles(p, params)) - params.K_lv * theta_dot, -params.u_max, params.u_max
        )
        v = v + forward_acceleration(p, v, u, wind, params) * params.dt
        p = p + v * params.dt
    return (time.perf_counter() - t0) / substeps * 1e9


# The speed targets: kernel time / C loop time at most, env rate / C limit at least.
TARGETS = {"kernel, 1 system": ("<=", 1.3), "kernel, batch of 64": ("<=", 1.1), "single env": (">=", 0.60),
           "vector env": (">=", 0.90)}  # fmt: skip


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m cprd_gym.bench", description=__doc__.splitlines()[0])
    parser.add_argument("--substeps", type=int, default=2_000_000, help="substeps timed per measurement")
    parser.add_argument("--repeats", type=int, default=5, help="rounds per figure; the best one counts")
    parser.add_argument("--no-env", action="store_true", help="skip the Gymnasium env measurements")
    args = parser.parse_args(argv)
    per_round = args.substeps // args.repeats if args.repeats >= 1 else 0
    if not 1 <= per_round <= MOVING_SUBSTEPS:
        parser.error(
            f"--substeps / --repeats (substeps per round) must be in 1..{MOVING_SUBSTEPS} (the moving plan's"
            f" length) with --repeats >= 1, got {args.substeps} / {args.repeats}"
        )
    print(f"{time.strftime('%Y-%m-%d %H:%M:%S %Z')}, load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    params = CPRDParams(u_max=48.0)  # the C loop's limit, so that neither saturates differently
    loop = CLoop.build()
    n, r = args.substeps, args.repeats
    elastic = params.replace(rope_model="elastic", load_share=1.0)
    measures = {  # each round: a fresh system, n / r substeps (the same stretch of simulated time every round)
        "kernel, 1 system, 100 substeps/call": lambda: kernel_single_ns(params, total=n // r),
        "kernel, batch of 64, per system": lambda: kernel_batch_ns(params, total=n // r),
        "moving reference, 1 system (no target)": lambda: kernel_single_ns(params, total=n // r, reference="moving"),
        "moving reference, batch of 64 (no target)": lambda: kernel_batch_ns(params, total=n // r, reference="moving"),
        "elastic ropes, 1 system, 100 substeps/call": lambda: kernel_single_ns(elastic, total=n // r),
        "elastic ropes, batch of 64, per system": lambda: kernel_batch_ns(elastic, total=n // r),
    }
    results = paired_rounds(loop, measures, r)
    numpy_ns = numpy_loop_ns(params)
    c_ns = loop.run() if loop is not None else None  # for the numpy loop (env figures pair their own)
    print(
        f"C limit (gcc -O2 -march=native): {c_ns:.1f} ns/substep"
        if c_ns
        else f"C limit: unavailable, so no ratios to C and no targets: {unavailable_reason()}"
    )
    print(
        f"{'what':45s} {'ns/substep':>12s} {'x C best':>9s} {'x C median':>11s}  (ratios within one round, {r} rounds)"
    )
    for name, (ns, *ratio) in results.items():
        cols = f"{ratio[0]:9.2f} {ratio[1]:11.2f}" if ratio else f"{'n/a':>9s} {'n/a':>11s}"
        print(f"{name:45s} {ns:12.1f} {cols}")
    numpy_ratio = f"{numpy_ns / c_ns:9.2f}" if c_ns else f"{'n/a':>9s}"
    print(f"{'pure numpy loop':45s} {numpy_ns:12.1f} {numpy_ratio}")
    ratios = {}
    if loop is not None:
        ratios = {
            "kernel, 1 system": results["kernel, 1 system, 100 substeps/call"][1],
            "kernel, batch of 64": results["kernel, batch of 64, per system"][1],
        }
    if not args.no_env:
        ratios |= print_env_bench(loop, repeats=r)
    if ratios:
        print(f"\n{'target':25s} {'ratio':>7s} {'bound':>8s}")
        for name, ratio in ratios.items():
            op, bound = TARGETS[name]
            met = ratio <= bound if op == "<=" else ratio >= bound
            print(f"{name:25s} {ratio:7.2f} {op + ' ' + str(bound):>8s}  {'met' if met else 'NOT met'}")
    print(f"load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
