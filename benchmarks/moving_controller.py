"""A hand-written controller for Moving-v0 and Sliding-v0: what a solved policy scores.

Usage::

    python benchmarks/moving_controller.py [--episodes N] [--first-seed S] [--env Moving-v0 ...]

At rest it turns to face the target (one turn, or two for a target behind), then accelerates to
a cruising speed of 2, coasts (a zero acceleration) and brakes when its stopping distance reaches
the target; once at rest inside the target, one more brake ends the episode. It never turns
while moving, so Sliding's momentum does not matter and both domains give the same figure. It
reads only the wrapped observation of ``pamdp.wrappers.target_frame.TargetFrameObservation``
(the target ahead, to the left, and its bearing), i.e. what the presets' agents observe.

It prints the mean return and success rate: the yardstick for the learned policies (DI-engine
stops its gym-hybrid training at an evaluation return of 1.8).
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np

import pamdp  # noqa: F401  (registers the environments)
from pamdp.envs.moving import ACCELERATE, BREAK, TURN
from pamdp.wrappers.target_frame import TargetFrameObservation

CRUISE_SPEED = 2.0
#: Braking starts when the distance left is within this margin of the stopping distance.
MARGIN = 0.03


def act(obs: np.ndarray, delta_t: float = 0.005, break_value: float = 0.1) -> tuple:
    """The controller's action for one wrapped observation."""
    speed, distance, bearing = float(obs[2]), float(obs[7]), float(obs[12]) * np.pi
    none, zero = np.zeros(0, np.float32), np.zeros(1, np.float32)
    # Braking from speed s covers about delta_t · (s²/(2·break_value) + s).
    stopping = delta_t * (speed * speed / (2 * break_value) + speed)
    if speed == 0.0 and distance < 0.095:
        return BREAK, (zero, zero, none)
    if speed == 0.0 and abs(bearing) > 1e-3:
        turn = np.clip(bearing / (np.pi / 2), -1.0, 1.0)
        return TURN, (zero, np.array([turn], np.float32), none)
    if distance < stopping + MARGIN or (speed > 0.0 and abs(bearing) > 0.5):
        return BREAK, (zero, zero, none)
    thrust = min(1.0, (CRUISE_SPEED - speed) / 0.5) if speed < CRUISE_SPEED else 0.0
    return ACCELERATE, (np.array([thrust], np.float32), zero, none)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--env", nargs="+", default=["Moving-v0", "Sliding-v0"])
    parser.add_argument("--episodes", type=int, default=1000)
    parser.add_argument("--first-seed", type=int, default=0)
    args = parser.parse_args()
    print("| env | episodes | mean return | success rate |\n|---|---:|---:|---:|")
    for env_id in args.env:
        env = TargetFrameObservation(gym.make(env_id))
        returns, successes = [], []
        for episode in range(args.episodes):
            obs, _ = env.reset(seed=args.first_seed + episode)
            total, done, info = 0.0, False, {}
            while not done:
                obs, reward, terminated, truncated, info = env.step(act(obs))
                total += float(reward)
                done = terminated or truncated
            returns.append(total)
            successes.append(bool(info["is_success"]))
        print(f"| {env_id} | {args.episodes} | {np.mean(returns):.3f} | {np.mean(successes):.3f} |")


if __name__ == "__main__":
    main()
