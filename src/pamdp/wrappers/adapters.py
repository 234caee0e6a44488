"""Adapters from other common PAMDP action layouts to the nested one pamdp uses."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces


class SharedParameters(gym.ActionWrapper):
    """Expose an environment with one parameter ``Box`` shared by all actions,
    ``Tuple(Discrete(K), Box(P))``, as ``Tuple(Discrete(K), Tuple(Box_0, ..., Box_{K-1}))``.

    Many PAMDP environments (gym-hybrid's Moving and Sliding, for example) hand every action
    the same parameter vector and let each action read the entries it needs. Say which entries
    each action reads with ``action_parameters``; each action then gets a ``Box`` of just those
    entries, and the others are filled with ``fill`` (clipped into the shared bounds) before
    the vector reaches the environment. Without ``action_parameters`` every action gets the
    whole shared ``Box``.

    :param env: an environment with action space ``Tuple(Discrete(K), Box)``, ``Box`` flat.
    :param action_parameters: for each action, the indices of the shared vector it reads.
    :param fill: the value of the entries the chosen action does not read.

    Example::

        >>> import gymnasium as gym, numpy as np
        >>> from gymnasium import spaces
        >>> from pamdp.wrappers import SharedParameters
        >>> class Moving(gym.Env):   # accelerate(a), turn(θ), brake()
        ...     action_space = spaces.Tuple((spaces.Discrete(3),
        ...                                  spaces.Box(np.array([0, -1]), np.array([1, 1]))))
        ...     observation_space = spaces.Box(-1, 1, (2,))
        >>> env = SharedParameters(Moving(), action_parameters=[[0], [1], []])
        >>> env.action_space[1][1]
        Box(-1.0, 1.0, (1,), float32)
        >>> env.action((1, (np.array([0.5]), np.array([-0.25]), np.zeros(0))))
        (1, array([ 0.  , -0.25], dtype=float32))
    """

    def __init__(
        self,
        env: gym.Env,
        action_parameters: Sequence[Sequence[int]] | None = None,
        fill: float = 0.0,
    ) -> None:
        super().__init__(env)
        space = env.action_space
        if not (
            isinstance(space, spaces.Tuple)
            and len(space.spaces) == 2
            and isinstance(space.spaces[0], spaces.Discrete)
            and isinstance(space.spaces[1], spaces.Box)
            and len(space.spaces[1].shape) == 1
        ):
            raise TypeError(
                "SharedParameters expects the action space Tuple(Discrete(K), Box(P)) with one "
                f"flat Box shared by all actions, got {space!r}."
            )
        discrete, shared = space.spaces
        n_actions, size = int(discrete.n), shared.shape[0]
        if action_parameters is None:
            action_parameters = [list(range(size))] * n_actions
        if len(action_parameters) != n_actions:
            raise ValueError(
                f"action_parameters must list the parameter indices of each of the {n_actions} "
                f"actions, got {len(action_parameters)} lists."
            )
        self._indices = [np.asarray(ix, dtype=np.int64).reshape(-1) for ix in action_parameters]
        for k, ix in enumerate(self._indices):
            if ix.size and (ix.min() < 0 or ix.max() >= size):
                raise ValueError(
                    f"action_parameters[{k}] = {ix.tolist()} indexes outside the shared "
                    f"Box of size {size}."
                )
        self._shared = shared
        self._fill = np.clip(np.full(size, fill, shared.dtype), shared.low, shared.high)
        boxes = tuple(
            spaces.Box(shared.low[ix], shared.high[ix], (ix.size,), shared.dtype)
            for ix in self._indices
        )
        self.action_space = spaces.Tuple((discrete, spaces.Tuple(boxes)))

    def action(self, action: Any) -> tuple[int, np.ndarray]:
        k, params = action
        k = int(k)
        vector = self._fill.copy()
        vector[self._indices[k]] = np.asarray(params[k], self._shared.dtype).reshape(-1)
        return k, vector
