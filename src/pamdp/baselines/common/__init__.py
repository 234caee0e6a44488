"""What the bespoke baselines share, one concern a module:

- :mod:`~pamdp.baselines.common.preprocessing`: what the agent sees (the published wrapper
  stack applied inside the agent: Goal features, state scaling);
- :mod:`~pamdp.baselines.common.base`: :class:`BaselineAgent` (stepping the environment, the
  training loop with periodic evaluation, checkpoints);
- :mod:`~pamdp.baselines.common.off_policy`: :class:`OffPolicyAgent`, the loop of P-DQN,
  MP-DQN, PA-DDPG and Hybrid SAC, and :class:`NoisyExplorationAgent`, the ε and OU exploration
  of the first three (with their configurations' shared fields);
- :mod:`~pamdp.baselines.common.buffers`, :mod:`~pamdp.baselines.common.noise`,
  :mod:`~pamdp.baselines.common.layers`: the replay buffer, exploration, network pieces.
"""

from pamdp.baselines.common.base import BaselineAgent, as_tuples, normalise_config
from pamdp.baselines.common.buffers import ReplayBuffer
from pamdp.baselines.common.layers import (
    clone_module,
    hard_update,
    invert_gradients,
    linear,
    passthrough_layer,
    resolve_device,
    soft_update,
    trainable_pairs,
)
from pamdp.baselines.common.noise import OrnsteinUhlenbeckNoise, epsilon_at, epsilon_decayed
from pamdp.baselines.common.off_policy import (
    NoisyExplorationAgent,
    NoisyExplorationConfig,
    OffPolicyAgent,
    OffPolicyConfig,
)
from pamdp.baselines.common.preprocessing import (
    ObservationPipeline,
    StackConfig,
    goal_features,
)

__all__ = [
    "BaselineAgent",
    "NoisyExplorationAgent",
    "NoisyExplorationConfig",
    "ObservationPipeline",
    "OffPolicyAgent",
    "OffPolicyConfig",
    "OrnsteinUhlenbeckNoise",
    "ReplayBuffer",
    "StackConfig",
    "as_tuples",
    "clone_module",
    "epsilon_at",
    "epsilon_decayed",
    "goal_features",
    "hard_update",
    "invert_gradients",
    "linear",
    "normalise_config",
    "passthrough_layer",
    "resolve_device",
    "soft_update",
    "trainable_pairs",
]
