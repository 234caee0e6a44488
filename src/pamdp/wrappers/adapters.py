"""Adapters from other common PAMDP action layouts to the nested one pamdp uses.

- :class:`SharedParameters`: one parameter ``Box`` shared by all actions,
  ``Tuple(Discrete(K), Box(P))`` (gym-hybrid's original layout);
- :class:`OneOfParameters`: Gymnasium's direct sum ``OneOf((Box_0, ..., Box_{K-1}))``, where an
  action is ``(k, x_k)``. Every entry point (``HybridPolicy``, ``PamdpToMdp``, ``make_views``,
  the baselines, ``pamdp train``) applies it itself, through :func:`as_pamdp_env`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from pamdp.envs.contract import action_index
from pamdp.spaces import one_of_parameter_boxes


class SharedParameters(gym.ActionWrapper, gym.utils.RecordConstructorArgs):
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
        gym.utils.RecordConstructorArgs.__init__(
            self, action_parameters=action_parameters, fill=fill
        )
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


class OneOfParameters(gym.ActionWrapper, gym.utils.RecordConstructorArgs):
    """Expose an environment whose action space is Gymnasium's ``OneOf((S_0, ..., S_{K-1}))``
    as ``Tuple(Discrete(K), Tuple(Box_0, ..., Box_{K-1}))``.

    ``OneOf`` is the direct sum of its subspaces: an action is ``(k, x)`` with ``x`` in ``S_k``.
    Each ``S_k`` must be a ``Box`` (the parameters of action ``k``) or ``Discrete(1)`` (an action
    without parameters, which gets an empty ``Box``). The nested action ``(k, (p_0, ...,
    p_{K-1}))`` reaches the environment as ``(k, p_k)``, cast to ``S_k``'s dtype and shape; the
    other parameters are dropped. Transitions are otherwise the environment's own.

    :param env: an environment with a ``OneOf`` action space.
    :raises TypeError: if the action space is not a ``OneOf`` of such subspaces.

    Example::

        >>> import gymnasium as gym, numpy as np
        >>> from gymnasium import spaces
        >>> from pamdp.wrappers import OneOfParameters
        >>> class Dash(gym.Env):   # run(speed), jump(dx, dy), stop()
        ...     action_space = spaces.OneOf((spaces.Box(0, 1, (1,)), spaces.Box(-1, 1, (2,)),
        ...                                  spaces.Discrete(1)))
        ...     observation_space = spaces.Box(-1, 1, (2,))
        >>> env = OneOfParameters(Dash())
        >>> env.action_space[1][2].shape
        (0,)
        >>> env.action((1, (np.array([0.5]), np.array([0.25, -0.5]), np.zeros(0))))
        (1, array([ 0.25, -0.5 ], dtype=float32))
        >>> env.action((2, (np.array([0.5]), np.zeros(2), np.zeros(0))))
        (2, np.int64(0))
    """

    def __init__(self, env: gym.Env) -> None:
        gym.utils.RecordConstructorArgs.__init__(self)
        super().__init__(env)
        space = env.action_space
        if not isinstance(space, spaces.OneOf):
            raise TypeError(
                f"OneOfParameters expects a gymnasium.spaces.OneOf action space, got {space!r}."
            )
        self._one_of = space
        self.action_space = self.pamdp_space(space)

    @staticmethod
    def pamdp_space(space: spaces.OneOf) -> spaces.Tuple:
        """The nested PAMDP action space this adapter exposes for the ``OneOf`` ``space``."""
        boxes = one_of_parameter_boxes(space)
        return spaces.Tuple((spaces.Discrete(len(boxes)), spaces.Tuple(boxes)))

    def action(self, action: Any) -> tuple[int, Any]:
        return one_of_action(self._one_of, action)


def one_of_action(space: spaces.OneOf, action: Any) -> tuple[int, Any]:
    """The ``OneOf`` action ``(k, x_k)`` of the nested PAMDP action ``(k, (p_0, ..., p_{K-1}))``.

    This is :class:`OneOfParameters`' rule, also used by :func:`pamdp.make_views` for a
    ``VecEnv`` of ``OneOf`` environments.

    :raises TypeError: if ``k`` is not an integer (a ``bool`` is refused).
    :raises ValueError: if ``k`` is out of range or ``p_k`` does not have the size of ``S_k``.
    """
    k, parameters = action
    names = [f"action {i}" for i in range(len(space.spaces))]
    k = action_index(k, names, "(k, (p_0, ..., p_{K-1})), nested PAMDP parameters")
    subspace = space.spaces[k]
    if isinstance(subspace, spaces.Discrete):
        return k, np.int64(subspace.start)
    value = np.asarray(parameters[k], subspace.dtype)
    if value.size != int(np.prod(subspace.shape)):
        raise ValueError(
            f"The parameters of action {k} must fit {subspace!r}; got shape {value.shape}."
        )
    return k, value.reshape(subspace.shape)


def as_pamdp_env(env: gym.Env) -> gym.Env:
    """``env`` with the nested PAMDP action layout: wrapped in :class:`OneOfParameters` if its
    action space is a ``OneOf``, else ``env`` itself (other spaces are left for
    :func:`pamdp.check_pamdp_action_space` to accept or explain).

    Every entry point that makes or receives environments calls this, so ``OneOf``
    environments are accepted wherever a PAMDP is.
    """
    if isinstance(env.action_space, spaces.OneOf):
        return OneOfParameters(env)
    return env
