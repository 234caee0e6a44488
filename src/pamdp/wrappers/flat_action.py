"""``FlatHybridAction``: a PAMDP's nested action as one flat ``Box`` ``[k, θ_flat]``, so that an
unmodified Stable-Baselines3 algorithm (with a hybrid policy, e.g. :class:`pamdp.baselines.HPPO`)
can act in it and store its actions in SB3's buffers."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from pamdp.spaces import PamdpAction, check_pamdp_action_space


class FlatHybridAction(gym.ActionWrapper):
    """Act in a PAMDP with one flat vector ``[k, θ_0, ..., θ_{P-1}]``.

    The action space becomes ``Box([0, -1, ..., -1], [K-1, 1, ..., 1])``: entry 0 is the
    discrete action ``k`` (rounded to the nearest integer and clipped to ``0..K-1``), the other
    ``P`` entries are *all* actions' parameters in ``[-1, 1]``, laid out as
    :class:`pamdp.ParameterLayout` says; they are clipped and mapped to the environment's bounds
    (:meth:`pamdp.ParameterLayout.to_env`), and only ``k``'s own slice has an effect.

    :param env: a PAMDP, ``Tuple(Discrete(K), Tuple(Box_0, ..., Box_{K-1}))``.
    :raises TypeError: if ``env``'s action space is not a PAMDP action space.

    Example::

        >>> import gymnasium as gym, numpy as np, pamdp
        >>> from pamdp.wrappers.flat_action import FlatHybridAction
        >>> env = FlatHybridAction(gym.make("PamdpBandit-v0"))
        >>> env.action_space
        Box([ 0. -1. -1.], [2. 1. 1.], (3,), float32)
        >>> env.action(np.array([0.0, 0.0, -1.0]))  # aim-right, θ = 5 (the middle of [0, 10])
        (0, (array([5.], dtype=float32), array([-1.], dtype=float32), array([], dtype=float32)))
    """

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self.layout = check_pamdp_action_space(env.action_space)
        dim = self.layout.dim
        self.action_space = spaces.Box(
            np.concatenate([[0.0], -np.ones(dim)]).astype(np.float32),
            np.concatenate([[self.layout.n_actions - 1.0], np.ones(dim)]).astype(np.float32),
            dtype=np.float32,
        )

    def action(self, action: Any) -> PamdpAction:
        """The nested PAMDP action of a flat one.

        :raises ValueError: for a vector of the wrong size or a non-finite ``k`` or parameter of
            the chosen action.
        """
        flat = np.asarray(action, np.float64).reshape(-1)
        if flat.shape != self.action_space.shape:
            raise ValueError(
                f"FlatHybridAction expects a vector [k, θ] of shape {self.action_space.shape}, "
                f"got shape {np.shape(action)}."
            )
        if not np.isfinite(flat[0]):
            raise ValueError(f"FlatHybridAction: the discrete action k is {flat[0]}.")
        k = int(np.clip(np.rint(flat[0]), 0, self.layout.n_actions - 1))
        params = self.layout.to_env(flat[1:])
        self.layout.check_finite(k, params, "FlatHybridAction's agent")
        return self.layout.action(k, params)
