"""pamdp: parameterised-action MDPs solved with ordinary Stable-Baselines3 agents."""

from pamdp.envs import register_envs

__version__ = "0.1.0"

register_envs()
