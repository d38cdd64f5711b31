"""Gymnasium's Pendulum-v1 on given actions, for tests/pendulum.rs.

Reads one JSON object from stdin: {"theta": θ, "theta_dot": θ̇, "actions":
[u, ...]}; sets the unwrapped environment to that state after a reset and
steps the registered environment (with its TimeLimit) on each torque, as
float64. Prints one JSON line per step: the observation, the reward, the
truncation flag and the unwrapped state (θ, θ̇) after it.
"""

import json
import sys

import gymnasium as gym
import numpy as np


def main() -> None:
    job = json.load(sys.stdin)
    env = gym.make("Pendulum-v1")
    env.reset(seed=0)
    env.unwrapped.state = np.array([job["theta"], job["theta_dot"]], dtype=np.float64)
    for u in job["actions"]:
        obs, reward, terminated, truncated, _ = env.step(np.array([u], dtype=np.float64))
        th, thdot = env.unwrapped.state
        print(json.dumps({
            "obs": [float(x) for x in obs],
            "reward": float(reward),
            "terminated": bool(terminated),
            "truncated": bool(truncated),
            "state": [float(th), float(thdot)],
            "version": gym.__version__,
        }))
        if terminated or truncated:
            break


if __name__ == "__main__":
    main()
