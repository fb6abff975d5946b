"""Where the kernel's gap to the C loop is: per substep or per call.

``python scripts/kernel_call_probe.py [--rounds 3]`` times, in each round and back to back, the C loop
(``../shared/bench/limit.c``, as ``python -m cprd_gym.bench`` compiles it), the rigid-rope kernel at 100
substeps a call (what the envs run at ``agent_period=0.01``) and at 10 000 (the substep alone), and at
1 substep a call; it prints each ratio to the C loop and the fixed cost of one call (ns at 1 substep a
call minus ns per substep at 10 000). README: "Speed".
"""

from __future__ import annotations

import argparse

from cprd_gym.experiments.bench import kernel_single_ns
from cprd_gym.experiments.c_limit import c_limit_ns
from cprd_gym.physics.params import CPRDParams


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3, choices=range(1, 21), metavar="N (1-20)")
    args = parser.parse_args(argv)
    params = CPRDParams()
    for r in range(args.rounds):
        c = c_limit_ns()
        if c is None:
            parser.exit(2, f"{parser.prog}: error: no C loop (gcc or ../shared/bench/limit.c missing)\n")
        at_100 = kernel_single_ns(params, 100)
        at_10k = kernel_single_ns(params, 10_000)
        at_1 = kernel_single_ns(params, 1, total=200_000)
        print(
            f"round {r}: C {c:.1f} ns/substep; kernel {at_100:.1f} ns at 100 substeps a call ({at_100 / c:.2f}x C), "
            f"{at_10k:.1f} at 10 000 ({at_10k / c:.2f}x C); one call costs {at_1 - at_10k:.0f} ns",
            flush=True,
        )


if __name__ == "__main__":
    main()
