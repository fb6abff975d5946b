"""Plain Gymnasium use: one env, the PD baseline, and a native vector env."""

import gymnasium as gym
import numpy as np

env = gym.make("cprd_gym:CPRD-v0")  # the "cprd_gym:" prefix imports and registers the package
obs, info = env.reset(seed=0)
errors = []
terminated = truncated = False
while not (terminated or truncated):
    obs, reward, terminated, truncated, info = env.step(np.zeros(3, dtype=np.float32))  # zero residual = PD
    errors.append(info["tracking_error"])
print(f"PD on CPRD-v0, seed 0: RMSE {1e3 * np.sqrt(np.mean(np.square(errors))):.2f} mm over {info['t']:.2f} s")

venv = gym.make_vec("cprd_gym:CPRD-v0", num_envs=64)  # native batched env: one compiled call per step
obs, _ = venv.reset(seed=0)
obs, rewards, terminated, truncated, infos = venv.step(np.zeros((64, 3), dtype=np.float32))
print(f"vector env: obs {obs.shape}, mean reward {rewards.mean():.3f}, autoreset {venv.metadata['autoreset_mode']}")
