"""gym-hybrid's ``Moving-v0`` and ``Sliding-v0`` as Gymnasium 1.x environments.

Exact ports of T. Hirtz's gym-hybrid (commit 2256181, with the corrected Sliding vector sum of
b5f12e3): with the same actions and the same random numbers they give the same observations
(before the float32 cast), rewards and end flags. The physics runs on Python floats (IEEE
float64) in the original's order of operations, with NumPy's ``cos``, ``sin`` and ``arctan2``
as in the original (they can differ from :mod:`math`'s in the last bit).

The two environments share everything except how the agent moves: in Moving the velocity
always points along the heading, in Sliding the agent keeps its momentum and the heading is only
the direction of thrust.
"""

from __future__ import annotations

import math
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from pamdp.envs.contract import (
    ENDED,
    NOT_STARTED,
    RUNNING,
    scalar_parameter,
    split_action,
    step_refused,
)
from pamdp.envs.rendering import check_render_mode

ACCELERATE, TURN, BREAK = 0, 1, 2
ACTION_NAMES = ("accelerate", "turn", "break")
FIELD_SIZE = 1.0
TARGET_RADIUS = 0.1
TARGET_LIMIT = FIELD_SIZE - TARGET_RADIUS  # the double 0.9
TWO_PI = 2 * math.pi
# The two reset draws (§8 of the spec): (x_T, y_T, radius), then (x, y, θ).
TARGET_LOW = np.array([-TARGET_LIMIT, -TARGET_LIMIT, TARGET_RADIUS])
TARGET_HIGH = np.array([TARGET_LIMIT, TARGET_LIMIT, TARGET_RADIUS])
AGENT_LOW = np.array([-FIELD_SIZE, -FIELD_SIZE, 0.0])
AGENT_HIGH = np.array([FIELD_SIZE, FIELD_SIZE, TWO_PI])
ACTION_LAYOUTS = ("pamdp", "shared")
_SIZES = (1, 1, 0)  # parameter sizes of accelerate, turn, break

EXPECTED_ACTION = (
    "(k, (p_accelerate, p_turn, p_break)) with k an int in {0: accelerate, 1: turn, 2: break}, "
    "p_accelerate and p_turn float arrays of shape (1,) (or scalars) and p_break of shape (0,), "
    "e.g. (0, (np.array([0.5]), np.array([0.0]), np.zeros(0))); the original's shared vector "
    "(k, [p_accelerate, p_turn]) is also accepted"
)

# Rendering: the field [-1, 1]^2 at 200 px per unit, world y up.
SCREEN_SIZE = 400
PIXELS_PER_UNIT = 200.0
BACKGROUND = (255, 255, 255)
AGENT_COLOUR = (26, 77, 230)  # the original's (0.1, 0.3, 0.9), x 255 rounded half up
TARGET_COLOUR = (255, 128, 128)  # (1, 0.5, 0.5)
HEADING_COLOUR = (0, 0, 0)
AGENT_RADIUS_PX = 10
TARGET_RADIUS_PX = 20
HEADING_TRIANGLE_PX = ((20.0, 0.0), (12.0, 8.0), (12.0, -8.0))  # in the agent's frame

_cos, _sin, _arctan2, _sqrt = np.cos, np.sin, np.arctan2, np.sqrt


class _GymHybridEnv(gym.Env):
    """Everything Moving and Sliding share; subclasses define :meth:`_act`.

    The docstrings of :class:`MovingEnv` and :class:`SlidingEnv` describe the task.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["human", "rgb_array"], "render_fps": 10}
    env_id: ClassVar[str] = ""

    def __init__(
        self,
        max_turn: float = math.pi / 2,
        max_acceleration: float = 0.5,
        delta_t: float = 0.005,
        max_step: int = 200,
        penalty: float = 0.001,
        break_value: float = 0.1,
        seed: int | None = None,
        render_mode: str | None = None,
        action_layout: str = "pamdp",
    ) -> None:
        self.render_mode = check_render_mode(render_mode, self.metadata["render_modes"])
        for name, value in (
            ("max_turn", max_turn),
            ("max_acceleration", max_acceleration),
            ("delta_t", delta_t),
            ("penalty", penalty),
            ("break_value", break_value),
        ):
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} must be a finite number >= 0, got {value!r}.")
        if isinstance(max_step, bool) or not isinstance(max_step, int) or max_step < 1:
            raise ValueError(f"max_step must be a positive int, got {max_step!r}.")
        if action_layout not in ACTION_LAYOUTS:
            raise ValueError(
                f"action_layout must be one of {ACTION_LAYOUTS}, got {action_layout!r}."
            )
        self.max_turn = float(max_turn)
        self.max_acceleration = float(max_acceleration)
        self.delta_t = float(delta_t)
        self.max_step = max_step
        self.penalty = float(penalty)
        self.break_value = float(break_value)
        self.action_layout = action_layout
        self._first_seed = seed

        v_max = self.max_acceleration * (max_step + 1)
        reach = FIELD_SIZE + self.delta_t * v_max  # the last step may leave the field
        low = [-reach, -reach, 0.0, -1.0, -1.0, -TARGET_LIMIT, -TARGET_LIMIT, 0.0, 0.0, 0.0]
        high = [
            reach, reach, v_max, 1.0, 1.0, TARGET_LIMIT, TARGET_LIMIT,
            math.sqrt(2.0) * (reach + TARGET_LIMIT), 1.0, (max_step + 1) / max_step,
        ]  # fmt: skip
        self.observation_space = spaces.Box(
            np.array(low, np.float32), np.array(high, np.float32), dtype=np.float32
        )
        if action_layout == "shared":
            parameters: spaces.Space = spaces.Box(
                np.array([0.0, -1.0], np.float32), np.array([1.0, 1.0], np.float32)
            )
        else:
            parameters = spaces.Tuple(
                (
                    spaces.Box(0.0, 1.0, (1,), np.float32),
                    spaces.Box(-1.0, 1.0, (1,), np.float32),
                    spaces.Box(0.0, 0.0, (0,), np.float32),
                )
            )
        self.action_space = spaces.Tuple((spaces.Discrete(3), parameters))

        self._status = NOT_STARTED
        self._x = self._y = self._s = self._theta = 0.0
        self._phi = 0.0  # Sliding's direction of motion; set here only, as in the original
        self._cos_theta, self._sin_theta = 1.0, 0.0
        self._xt = self._yt = 0.0
        self._d = 0.0  # distance to the target, kept for the next step's shaping term
        self._t = 0
        self._canvas: Any = None
        self._window: Any = None

    # --- Gymnasium API ----------------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        if seed is None and self._first_seed is not None and self._status == NOT_STARTED:
            seed = self._first_seed  # the original's constructor seed seeds the first reset
        super().reset(seed=seed)
        self._t = 0
        xt, yt, _ = self.np_random.uniform(TARGET_LOW, TARGET_HIGH).tolist()
        x, y, theta = self.np_random.uniform(AGENT_LOW, AGENT_HIGH).tolist()
        self._xt, self._yt = xt, yt
        self._x, self._y, self._theta, self._s = x, y, theta, 0.0
        self._cos_theta, self._sin_theta = float(_cos(theta)), float(_sin(theta))
        dx, dy = x - xt, y - yt
        self._d = math.sqrt(dx * dx + dy * dy)
        self._status = RUNNING
        if self.render_mode == "human":
            self.render()
        return self._observation(), {}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._status != RUNNING:
            raise step_refused(self.env_id, self._status)
        k, value = self._parse_action(action)
        d_prev = self._d
        self._t = t = self._t + 1
        self._act(k, value)
        dx, dy = self._x - self._xt, self._y - self._yt
        self._d = d = math.sqrt(dx * dx + dy * dy)
        success = d < TARGET_RADIUS and self._s == 0.0
        out_of_field = False
        time_limit = False
        if success:
            reward = ((d_prev - d) - self.penalty) + 1.0
        elif abs(self._x) > FIELD_SIZE or abs(self._y) > FIELD_SIZE or t > self.max_step:
            reward = -1.0
            out_of_field = abs(self._x) > FIELD_SIZE or abs(self._y) > FIELD_SIZE
            time_limit = not out_of_field
        else:
            reward = (d_prev - d) - self.penalty
        terminated = success or out_of_field or time_limit
        if terminated:
            self._status = ENDED
        if self.render_mode == "human":
            self.render()
        info = {"is_success": success, "time_limit": time_limit, "out_of_field": out_of_field}
        return self._observation(), reward, terminated, False, info

    def _act(self, k: int, value: float) -> None:
        """Apply primitive ``k`` with its clipped amount ``value``, including the move."""
        raise NotImplementedError

    # --- actions ----------------------------------------------------------------------------
    def _parse_action(self, action: Any) -> tuple[int, float]:
        """``(k, a)`` with ``a`` the acceleration (k = 0), the rotation (k = 1) or 0.0 (k = 2),
        clipped as the original clips it."""
        k, parameters = split_action(action, ACTION_NAMES, EXPECTED_ACTION, self.env_id)
        n = len(parameters)
        if n == 3:  # (p_accelerate, p_turn, p_break)
            for i, parameter in enumerate(parameters):
                shape = np.shape(parameter)
                if shape != (_SIZES[i],) and not (shape == () and i < 2):
                    size = "shape (1,) (or be a scalar)" if i < 2 else "shape (0,)"
                    raise ValueError(
                        f"The parameter of action {i} ({ACTION_NAMES[i]}) must have {size}; got "
                        f"shape {shape}. Expected {EXPECTED_ACTION}."
                    )
            if k == BREAK:
                return k, 0.0
            chosen = parameters[k]
        elif n in (1, 2):  # the original's shared vector: entry k if it has two, else entry 0
            if np.shape(parameters) != (n,):
                raise ValueError(
                    f"A shared parameter vector must be flat, got shape {np.shape(parameters)}. "
                    f"Expected {EXPECTED_ACTION}."
                )
            if k == BREAK:
                return k, 0.0
            chosen = parameters[k if n == 2 else 0]
        elif n == 0 and k == BREAK:
            return k, 0.0
        else:
            raise ValueError(
                f"Expected a {self.env_id} action {EXPECTED_ACTION}; got {n} parameters: "
                f"{action!r}."
            )
        p = scalar_parameter(chosen, k, ACTION_NAMES, EXPECTED_ACTION)
        if k == ACCELERATE:
            return k, self.max_acceleration * max(min(p, 1.0), 0.0)
        return k, self.max_turn * max(min(p, 1.0), -1.0)

    # --- observation ------------------------------------------------------------------------
    def _features(self) -> list[float]:
        d = self._d
        return [
            self._x, self._y, self._s, self._cos_theta, self._sin_theta, self._xt, self._yt, d,
            0.0 if d > TARGET_RADIUS else 1.0, self._t / self.max_step,
        ]  # fmt: skip

    def _observation(self) -> np.ndarray:
        return np.array(self._features(), dtype=np.float32)

    def state_vector(self) -> np.ndarray:
        """Test hook: the current observation in float64, before the float32 cast."""
        return np.array(self._features(), dtype=np.float64)

    # --- rendering --------------------------------------------------------------------------
    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn(
                f"{type(self).__name__}.render() was called without a render_mode; create the "
                f'environment with gym.make("{self.env_id}", render_mode="rgb_array") or "human".'
            )
            return None
        self._draw()
        if self.render_mode == "rgb_array":
            return self._canvas.pixels()
        from pamdp.envs.rendering import Window

        if self._window is None:
            self._window = Window(self.env_id, self.metadata["render_fps"])
        self._window.show(self._canvas)
        return None

    def _draw(self) -> None:
        """Draw the current state: the target, then the agent and its heading θ on top."""
        if self._canvas is None:
            from pamdp.envs.rendering import Canvas

            self._canvas = Canvas(SCREEN_SIZE, SCREEN_SIZE)
        canvas = self._canvas
        surface, draw = canvas.surface, canvas.draw

        def pixel(x: float, y: float) -> tuple[float, float]:
            return PIXELS_PER_UNIT * (1.0 + x), PIXELS_PER_UNIT * (1.0 - y)

        canvas.fill(BACKGROUND)
        draw.circle(surface, TARGET_COLOUR, pixel(self._xt, self._yt), TARGET_RADIUS_PX)
        cx, cy = pixel(self._x, self._y)
        draw.circle(surface, AGENT_COLOUR, (cx, cy), AGENT_RADIUS_PX)
        c, s = self._cos_theta, self._sin_theta
        # Rotate by θ in world axes (y up), then flip y for the image.
        triangle = [(cx + u * c - v * s, cy - (u * s + v * c)) for u, v in HEADING_TRIANGLE_PX]
        draw.polygon(surface, HEADING_COLOUR, triangle)

    def close(self) -> None:
        if self._window is not None:
            self._window.close()
            self._window = None
        self._canvas = None



class MovingEnv(_GymHybridEnv):
    """gym-hybrid's Moving: drive to a target disc and stop inside it; the agent always moves
    along its heading.

    The field is the square ``[-1, 1]^2``; the target is a disc of radius 0.1 whose centre is
    drawn uniformly in ``[-0.9, 0.9]^2``, and the agent starts at rest at a uniformly random
    position and heading. Each step applies one parameterised action and then moves the agent
    by ``delta_t · speed`` along its heading:

    - **accelerate** ``(0, a)``, ``a`` in [0, 1]: add ``0.5 · a`` to the speed;
    - **turn** ``(1, r)``, ``r`` in [-1, 1]: rotate the heading by ``r · π/2`` (the velocity
      turns with it);
    - **break** ``(2, ())``: reduce the speed by 0.1 (to 0 below 0.1).

    There is no friction and no maximum speed.

    **Action space**: ``Tuple(Discrete(3), Tuple(Box([0], [1]), Box([-1], [1]), Box(shape
    (0,))))`` (float32). Parameters are converted to float64 and clipped by the environment.
    The original's shared vector ``(k, [p_accelerate, p_turn])`` is accepted too, and with
    ``action_layout="shared"`` the environment declares the original's space
    ``Tuple(Discrete(3), Box([0, -1], [1, 1]))`` (then ``pamdp.SharedParameters(env,
    action_parameters=[[0], [1], []])`` gives back the nested layout). A malformed action
    raises :class:`TypeError` or :class:`ValueError`.

    **Observation space**: 10 float32 values ``[x, y, speed, cos θ, sin θ, x_T, y_T, distance,
    inside, t / 200]``, with ``inside`` 1 when the distance is at most 0.1. The declared
    ``Box`` contains every reachable value (the position leaves ``[-1, 1]`` only in the last
    observation of an episode that leaves the field; speeds can reach 100.5 in principle but
    stay below about 5 in practice). Nothing is clipped.

    **Reward**: the decrease of the distance to the target minus 0.001 per step; +1 more on
    success (always 0.999 in total, since the agent is at rest); a flat -1 for leaving the
    field or on the 201st step.

    **Termination**: ``terminated`` on success (distance < 0.1 and speed exactly 0), when the
    agent leaves the field, and on the 201st step (the original's time-out, part of the task:
    it pays -1 and ``t / 200`` is observed). ``truncated`` is always ``False``; the id is
    registered without a ``TimeLimit``.

    **Info** (every step): ``is_success``, ``time_limit`` (the step-201 time-out ended the
    episode), ``out_of_field``. ``reset`` returns an empty info.

    **Randomness**: ``reset`` makes exactly two ``self.np_random.uniform`` draws (the target,
    then the agent); ``step`` draws nothing. ``__init__`` makes no draw; its ``seed`` only
    seeds the first ``reset`` (the original's constructor argument).

    **Rendering**: ``"rgb_array"`` returns a (400, 400, 3) uint8 frame of the field (target
    pink, agent blue with a black heading triangle); ``"human"`` shows it at 10 FPS.

    Example::

        >>> import gymnasium as gym, numpy as np
        >>> import pamdp  # registers Moving-v0 and Sliding-v0
        >>> env = gym.make("Moving-v0")
        >>> obs, info = env.reset(seed=0)
        >>> action = (0, (np.array([1.0], np.float32), np.zeros(1, np.float32), np.zeros(0)))
        >>> obs, reward, terminated, truncated, info = env.step(action)   # accelerate fully
        >>> float(obs[2]), sorted(info)
        (0.5, ['is_success', 'out_of_field', 'time_limit'])

    Reference: T. Hirtz, gym-hybrid (https://github.com/thomashirtz/gym-hybrid), used by the
    P-DQN, MP-DQN and H-PPO configurations of DI-engine and by HyAR.

    :param max_turn: largest rotation per step (rad).
    :param max_acceleration: speed added by a full accelerate.
    :param delta_t: time step of the position update.
    :param max_step: step limit; the episode times out on step ``max_step + 1``.
    :param penalty: subtracted from the reward of every step that does not fail.
    :param break_value: speed removed by one break.
    :param seed: seed of the first ``reset`` if that one is given none.
    :param render_mode: ``None``, ``"rgb_array"`` or ``"human"``.
    :param action_layout: ``"pamdp"`` (nested, the default) or ``"shared"`` (the original's
        one shared ``Box``).
    """

    env_id = "Moving-v0"

    def _act(self, k: int, value: float) -> None:
        if k == TURN:
            self._theta = theta = (self._theta + value) % TWO_PI
            self._cos_theta, self._sin_theta = float(_cos(theta)), float(_sin(theta))
        elif k == ACCELERATE:
            self._s = self._s + value
        else:
            s = self._s
            self._s = 0.0 if s < self.break_value else s - self.break_value
        step = self.delta_t * self._s
        self._x = self._x + step * self._cos_theta
        self._y = self._y + step * self._sin_theta


class SlidingEnv(_GymHybridEnv):
    """gym-hybrid's Sliding: :class:`MovingEnv` with momentum.

    Everything (actions, observation, reward, termination, info, randomness, rendering) is as
    in :class:`MovingEnv` except the motion. The agent moves along its direction of motion φ,
    and its heading θ is only the direction of thrust:

    - **accelerate** adds the thrust vector (length ``0.5 · a``, direction θ) to the velocity
      (length ``speed``, direction φ);
    - **turn** rotates θ only: the agent keeps sliding along φ;
    - **break** reduces the speed as in Moving; when it reaches 0, φ becomes θ.

    The observation contains θ, not φ, so the direction of motion is observed only through the
    change of position.

    Example::

        >>> import gymnasium as gym, numpy as np
        >>> import pamdp
        >>> env = gym.make("Sliding-v0")
        >>> obs, info = env.reset(seed=0)
        >>> zero = np.zeros(1, np.float32)
        >>> _ = env.step((0, (np.ones(1, np.float32), zero, np.zeros(0))))   # accelerate
        >>> obs, *_ = env.step((1, (zero, np.ones(1, np.float32), np.zeros(0))))  # turn 90°
        >>> float(obs[2])   # the speed is unchanged: the agent slides on
        0.5

    The parameters are those of :class:`MovingEnv`.
    """

    env_id = "Sliding-v0"

    def _act(self, k: int, value: float) -> None:
        if k == TURN:
            self._theta = theta = (self._theta + value) % TWO_PI
            self._cos_theta, self._sin_theta = float(_cos(theta)), float(_sin(theta))
        elif k == ACCELERATE:
            s, theta = self._s, self._theta
            delta = self._phi - theta
            cos_delta = _cos(delta)
            self._s = float(_sqrt((value * value + s * s) + ((2.0 * value) * s) * cos_delta))
            self._phi = float(theta + _arctan2(s * _sin(delta), value + s * cos_delta))
        else:
            s = self._s
            self._s = s = 0.0 if s < self.break_value else s - self.break_value
            if s == 0.0:
                self._phi = self._theta
        step = self.delta_t * self._s
        phi = self._phi
        self._x = self._x + step * float(_cos(phi))
        self._y = self._y + step * float(_sin(phi))
