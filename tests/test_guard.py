"""The ``integral`` mode's runtime guard (cprd_gym.task.guard, env argument ``integral_guard``)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from cprd_gym import CPRDParams
from cprd_gym.physics.kinematics import jacobian
from cprd_gym.task import guard
from cprd_gym.task.batch import TaskBatch

GUARDED = {"action_mode": "integral", "observe": "errors_context", "agent_period": 0.05, "feedforward": True,
           "integral_period": 0.01, "integral_guard": True}  # fmt: skip


def rollout(env_id: str, kwargs: dict, action: float, steps: int, seed: int = 3):
    env = gym.make(env_id, **kwargs)
    env.reset(seed=seed)
    rows = []
    for _ in range(steps):
        obs, _, terminated, truncated, info = env.step(np.full(3, action, np.float32))
        rows.append((obs, env.unwrapped.task.residual[0].copy(), info.get("integral_guard_holding")))
        if terminated or truncated:
            break
    return rows


def test_the_encoder_velocity_is_the_inverse_jacobian_of_the_pds_model():
    params = CPRDParams(anchor_offsets=((0.01, 0.0, 0.0), (0.0, -0.02, 0.0), (0.0, 0.0, 0.01), (0.02, 0.01, 0.0)))
    g = guard.IntegralGuard(2, 0.05)
    g.anchors[:] = params.anchors
    g.radii[:] = params.R
    rng = np.random.default_rng(0)
    p = np.array([params.d, params.s, -params.v]) * rng.uniform(0.3, 0.7, (2, 3))
    rate = rng.normal(size=(2, 3))
    got = g._encoder_velocity(slice(None), p, rate)
    for b in range(2):
        np.testing.assert_allclose(got[b], np.linalg.solve(jacobian(p[b], params), rate[b]), rtol=1e-12)


def test_held_from_the_reset_and_on_elastic_ropes_a_gain_changes_nothing():
    """The loop waits for a bias (and the sway filter starts above its limit): the first steps of any
    episode are the PD + u^o's whatever the gain; on CPRD-Elastic-v0 the sway keeps the loop held, so the
    largest gain moves the offset by less than a tenth of what it does there unguarded."""
    zero = rollout("CPRD-v0", GUARDED, 0.0, 5)
    full = rollout("CPRD-v0", GUARDED, 1.0, 5)
    assert all(np.array_equal(x[0], y[0]) for x, y in zip(zero, full, strict=True)) and all(h for *_, h in full)
    elastic = rollout("CPRD-Elastic-v0", GUARDED, 1.0, 200)
    held = np.mean([h for *_, h in elastic])
    assert held > 0.9, held
    free = rollout("CPRD-Elastic-v0", {**GUARDED, "integral_guard": False}, 1.0, 200)
    assert np.abs([r for _, r, _ in elastic]).max() < 0.1 * np.abs([r for _, r, _ in free]).max()


def test_where_the_camera_and_the_encoders_agree_the_loop_acts():
    rows = rollout("CPRD-v0", GUARDED, 1.0, 200)
    holding = np.array([h for *_, h in rows])
    assert holding[:5].all() and not holding[-50:].any()  # engaged by the calibration bias
    assert np.abs(rows[-1][1]).max() > 1e-3  # the offset moved
    unguarded = rollout("CPRD-v0", {**GUARDED, "integral_guard": False}, 1.0, 1)
    assert not np.array_equal(unguarded[0][1], rows[0][1])  # without the guard the first step already integrates


def test_the_guard_state_restarts_with_every_episode_and_in_a_batch():
    env = gym.make("CPRD-v0", **GUARDED)
    episodes = []
    for _ in range(2):  # the same env, reset with the same seed: the engaged latch and filters start again
        env.reset(seed=3)
        episodes.append([env.step(np.full(3, 0.8, np.float32))[0] for _ in range(100)])
    assert all(np.array_equal(x, y) for x, y in zip(*episodes, strict=True))
    assert env.unwrapped.task.guard.engaged[0]  # it engaged: equal episodes mean that reset released it
    batch = TaskBatch("default", 2, **{k: v for k, v in GUARDED.items()})
    assert batch.guard is not None and batch.guard.holding.all()
    assert TaskBatch("default", 1, **{**GUARDED, "action_mode": "cartesian"}).guard is None  # other modes ignore it


def test_bad_guard_arguments_name_the_parameter():
    with pytest.raises(ValueError, match="integral_guard must be True or False"):
        gym.make("CPRD-v0", **{**GUARDED, "integral_guard": "yes"})
    with pytest.raises(ValueError, match="integral_guard needs integral_map='linear'"):
        gym.make("CPRD-v0", **{**GUARDED, "integral_map": "log"})


def test_a_base_gain_makes_zero_action_the_guarded_loop_of_that_gain():
    """integral_base_gain b: a = 0 is the loop of gain b (the linear map's a = b / integral_gain, to the
    float32 action's rounding), a = -1 gain 0 (what the guard applies while it holds), a = 1 integral_gain."""
    based = {**GUARDED, "integral_base_gain": 7.0}
    for based_action, plain_action in ((0.0, 0.7), (1.0, 1.0), (-1.0, 0.0)):
        with_base = rollout("CPRD-v0", based, based_action, 120)
        plain = rollout("CPRD-v0", GUARDED, plain_action, 120)
        for (_, residual_b, held_b), (_, residual_p, held_p) in zip(with_base, plain, strict=True):
            np.testing.assert_allclose(residual_b, residual_p, rtol=0, atol=1e-9)
            assert held_b == held_p
    assert any(not held for *_, held in with_base) and any(held for *_, held in with_base)
    assert TaskBatch("default", 1, **based).guard.off_action == -1.0
    with pytest.raises(ValueError, match="integral_base_gain must be a number in"):
        gym.make("CPRD-v0", **{**GUARDED, "integral_base_gain": 10.0})
    with pytest.raises(ValueError, match="integral_base_gain needs integral_map='linear' and integral_dead_zone=0"):
        gym.make("CPRD-v0", **{**based, "integral_dead_zone": 0.2})
