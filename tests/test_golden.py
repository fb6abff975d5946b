"""Behaviour is unchanged: seeded episodes through every env path are bit-identical to the golden file on
the CPU kind that recorded it, and within ``OTHER_MACHINE_RTOL`` on any other (a warning says so).

The golden file is written by ``tests/golden/make_golden.py`` (read its docstring before regenerating it).
"""

from __future__ import annotations

import importlib.util
import warnings
from pathlib import Path

import numpy as np
import pytest

_SPEC = importlib.util.spec_from_file_location("make_golden", Path(__file__).parent / "golden" / "make_golden.py")
make_golden = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(make_golden)


@pytest.fixture(scope="module")
def golden_and_now():
    with np.load(make_golden.GOLDEN) as golden:
        stored = {name: golden[name] for name in golden.files}
    return stored, make_golden.episodes()


# On another CPU kind than the golden file's, last bits may differ (see make_golden.machine: up to 2.4e-9
# of an array's largest value, measured for a target without FMA while the kernel took fastmath flags);
# there every array must agree to this tolerance instead, and the SHA-256 of a full-resolution log,
# which no tolerance can compare, is left to its thinned log. A behaviour change moves far more.
OTHER_MACHINE_RTOL = 1e-8
HASH_SUFFIX = "full_log_sha256"


def beyond_tolerance(stored: np.ndarray, now: np.ndarray, rtol: float = OTHER_MACHINE_RTOL) -> bool:
    """True when ``now`` differs from ``stored`` by more than ``rtol`` of the array's largest magnitude
    (NaN where NaN, same shape)."""
    stored, now = np.asarray(stored), np.asarray(now)
    if stored.shape != now.shape or stored.dtype.kind != "f":
        return make_golden.digest(stored) != make_golden.digest(now)
    if not np.array_equal(np.isnan(stored), np.isnan(now)):
        return True
    scale = np.nanmax(np.abs(stored), initial=0.0)
    return bool(np.nanmax(np.abs(stored - now), initial=0.0) > rtol * scale)


def test_every_recorded_array_is_bit_identical_to_the_golden_file(golden_and_now):
    golden, now = golden_and_now
    keys = golden["keys"].tolist()
    assert sorted(now) == keys, (
        f"recorded quantities changed: missing {sorted(set(keys) - set(now))[:10]}, "
        f"new {sorted(set(now) - set(keys))[:10]}"
    )
    differing = [k for k, d in zip(keys, golden["digests"], strict=True) if make_golden.digest(now[k]) != d]
    if str(golden["machine"]) != make_golden.machine():
        warnings.warn(
            f"golden file recorded on {golden['machine']}, this is {make_golden.machine()}: "
            f"arrays compared to {OTHER_MACHINE_RTOL:g} of their largest value, not bit for bit",
            stacklevel=1,
        )
        differing = [
            k for k in differing if not k.endswith(HASH_SUFFIX) and beyond_tolerance(golden[f"full:{k}"], now[k])
        ]
    details = []
    for key in differing[:20]:
        full = golden[f"full:{key}"]
        if full.shape == np.shape(now[key]) and full.dtype.kind == "f":
            details.append(f"{key}: max |diff| {np.nanmax(np.abs(full - now[key])):.3g}")
        else:
            details.append(key)
    assert not differing, f"{len(differing)} of {len(keys)} arrays differ from the golden file:\n" + "\n".join(details)


def test_the_tolerance_of_another_machine_catches_more_than_last_bits():
    a = np.array([1.0, -2.0, np.nan, 300.0])
    assert not beyond_tolerance(a, a * (1 + 1e-13))
    assert beyond_tolerance(a, a + np.array([0.0, 1e-5, 0.0, 0.0]))
    assert beyond_tolerance(a, np.array([1.0, -2.0, 0.0, 300.0]))
    assert beyond_tolerance(a, a[:3])


def test_the_golden_file_covers_every_id_mode_rope_model_and_randomisation(golden_and_now):
    golden, _ = golden_and_now
    import cprd_gym
    from cprd_gym.task.scenarios import SCENARIOS

    keys = set(golden["keys"].tolist())
    assert {SCENARIOS[key].params.rope_model for key in cprd_gym.ENV_IDS.values()} == {"rigid", "elastic"}
    for path in ("make", "make_vec", "sb3"):
        for env_id in cprd_gym.ENV_IDS:
            for mode in make_golden.MODES:
                for randomize in (False, True):
                    prefix = f"{path}/{env_id}/{mode}/randomize={randomize}/"
                    assert {prefix + "obs", prefix + "reward"} <= keys
                    assert any(k.startswith(prefix + "info.reward_terms.") for k in keys)
    from cprd_gym.task.formulation import TASK_IDS

    for task_id in TASK_IDS:
        for randomize in (False, True):
            prefix = f"make/{task_id}/default_formulation/randomize={randomize}/"
            assert {prefix + "obs", prefix + "info.integral_guard_holding"} <= keys
    assert {"example/1/p", "example/2/p"} <= keys
    assert all(f"simulate/{name}/p" in keys for name in SCENARIOS)


def test_the_digest_tells_bit_level_changes_apart():
    a = np.linspace(0.0, 1.0, 7)
    b = a.copy()
    b[3] = np.nextafter(b[3], 2.0)
    assert make_golden.digest(a) != make_golden.digest(b)
    assert make_golden.digest(a) != make_golden.digest(a.reshape(7, 1))
    assert make_golden.digest(np.array([0.0, np.nan])) == make_golden.digest(np.array([-0.0, np.nan]))
