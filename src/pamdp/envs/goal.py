"""Robot Soccer Goal (``Goal-v0``): a Gymnasium 1.x port of the parameterised-action domain of
Masson, Ranchod & Konidaris (2016), as packaged in C. Bester's gym-goal for the MP-DQN paper.

The dynamics follow the original frame for frame, including its order of floating-point
operations and of random draws, so that a port driven by the same deterministic generator
reproduces the original's transitions. The state is kept in plain Python floats (float64) rather
than small NumPy arrays, which makes a step more than ten times faster than the original.
"""

from __future__ import annotations

import functools
import math
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from pamdp.envs.contract import (
    ENDED,
    NOT_STARTED,
    RUNNING,
    action_index,
    parameter_shape_ok,
    step_refused,
)
from pamdp.envs.rendering import check_render_mode

# Entity configurations (the goalie uses the player's).
PLAYER_POWER_RATE = 0.006
PLAYER_SIZE = 0.9
PLAYER_RAND = 0.1
PLAYER_ACCEL_MAX = 1.0
PLAYER_SPEED_MAX = 1.0
PLAYER_DECAY = 0.4
BALL_POWER_RATE = 0.027
BALL_SIZE = 0.4
BALL_RAND = 0.05
BALL_ACCEL_MAX = 2.7
BALL_SPEED_MAX = 2.7
BALL_DECAY = 0.94

MIN_POWER = -100.0
MAX_POWER = 100.0
KICKABLE = PLAYER_SIZE + 0.7
CATCHABLE = 2.0
CATCH_PROBABILITY = 1.0
INERTIA_MOMENT = 5.0
PITCH_LENGTH = 40.0
PITCH_WIDTH = 30.0
GOAL_AREA_LENGTH = 5.5
GOAL_AREA_WIDTH = 18.32
GOAL_WIDTH = 14.02
GOAL_DEPTH = 2.44

GOAL_LINE_X = PITCH_LENGTH / 2
HALF_PITCH_WIDTH = PITCH_WIDTH / 2
HALF_GOAL_WIDTH = GOAL_WIDTH / 2
HALF_GOAL_AREA_WIDTH = GOAL_AREA_WIDTH / 2
GOAL_AREA_FRONT_X = GOAL_LINE_X - GOAL_AREA_LENGTH
NET_BACK_X = GOAL_LINE_X + GOAL_DEPTH
SHOOT_TARGET_X = GOAL_LINE_X + BALL_SIZE
GOALIE_INTERCEPT_Y = HALF_GOAL_WIDTH + CATCHABLE
BALL_STOP = 1 - BALL_DECAY  # 0.06000000000000005, not 0.06
BALL_START_OFFSET = KICKABLE - 1e-12
PLAYER_PAIR_SIZE = PLAYER_SIZE + PLAYER_SIZE
PLAYER_BALL_SIZE = PLAYER_SIZE + BALL_SIZE
FACING_TOLERANCE = math.pi / 8
DASH_POWER = 10.0
GOALIE_INTERCEPT_POWER = 20.0
GOALIE_CHASE_POWER = 8.0
KICK_TO_STOP_SPEED = 0.1
MAX_TIME = 100
_BALL_RAND_SPREAD = BALL_RAND - -BALL_RAND  # high - low of the angle-noise draws
_PLAYER_RAND_SPREAD = PLAYER_RAND - -PLAYER_RAND

#: The observation bounds, in the order of :meth:`GoalEnv.state_vector`.
SCALE = np.array([20, 30, 2, 2, 2 * np.pi, 20, 30, 2, 2, 2 * np.pi, 20, 30, 6, 6], dtype=np.float64)
SHIFT = np.array([0, 15, 1, 1, np.pi, 0, 15, 1, 1, np.pi, 0, 15, 3, 3], dtype=np.float64)
LOW = -SHIFT
HIGH = SCALE - SHIFT

#: Parameter bounds of kick-to (x, y), shoot-goal-left (h) and shoot-goal-right (h).
PARAMETER_LOW = (
    np.array([0.0, -HALF_PITCH_WIDTH]),
    np.array([-HALF_GOAL_WIDTH]),
    np.array([-HALF_GOAL_WIDTH]),
)
PARAMETER_HIGH = (
    np.array([PITCH_LENGTH, HALF_PITCH_WIDTH]),
    np.array([HALF_GOAL_WIDTH]),
    np.array([HALF_GOAL_WIDTH]),
)
_PARAMETER_SHAPES = ((2,), (1,), (1,))
_ACTION_NAMES = ("kick_to", "shoot_goal_left", "shoot_goal_right")
_ACTION_FORM = (
    "(k, (kick_to[2], shoot_goal_left[1], shoot_goal_right[1])) "
    "with an integer k in {0, 1, 2} and parameter arrays of shapes (2,), (1,), (1,) "
    "(the shots' parameters may be scalars)"
)
_EXPECTED_ACTION = f"expected an action {_ACTION_FORM}"

# Rendering: 20 pixels per metre, y not flipped.
PIXELS_PER_METRE = 20
WINDOW_WIDTH = int(PIXELS_PER_METRE * NET_BACK_X)
WINDOW_HEIGHT = int(PIXELS_PER_METRE * PITCH_WIDTH)
GRASS = (0, 125, 0)
WHITE = (255, 255, 255)
BLACK = (0, 0, 0)
RED = (255, 0, 0)

_sqrt = math.sqrt
_atan2 = math.atan2
_cos = math.cos
_sin = math.sin
_PI = math.pi
_TWO_PI = 2 * math.pi


def _kick_angle(y: float, x: float) -> float:
    # The original aims kicks with NumPy's arctan2 (all other angles use the C library's atan2).
    # On CPUs where NumPy vectorises it (AVX-512), it can differ from math.atan2 in the last bit.
    return float(np.arctan2(y, x))


@functools.cache
def _uniform_is_affine() -> bool:
    """Whether ``Generator.uniform(low, high[, size])`` equals ``low + (high - low) * random()``
    bit for bit here, one ``random()`` per value, so the two may be used interchangeably.

    NumPy implements it that way; the check guards against a build that fuses or reorders it.
    """
    checker = np.random.default_rng(20160212)
    bounds = [*checker.uniform(0.0, 3.0, size=256).tolist(), 0.0, 0.05, 0.1, 15.0]
    uniform_rng, random_rng = np.random.default_rng(1), np.random.default_rng(1)
    for high in bounds:
        spread = high - -high
        if uniform_rng.uniform(-high, high) != -high + spread * random_rng.random():
            return False
        pair = uniform_rng.uniform(-high, high, size=2).tolist()
        if pair != [-high + spread * random_rng.random(), -high + spread * random_rng.random()]:
            return False
    return True


#: ``random()`` values drawn at a time, and the most one frame uses (kick or dash: 3, goalie: 3,
#: catch: 1).
_DRAW_BLOCK = 128
_DRAWS_PER_FRAME = 7


def _has_no_buffered_half(bit_generator: np.random.PCG64) -> bool:
    """Whether ``bit_generator`` holds no half of a 64-bit output kept for a later 32-bit draw
    (``PCG64.advance`` would drop it), so that rewinding it gives exactly its earlier state."""
    state = bit_generator.state
    return not state["has_uint32"] and not state["uinteger"]


def goal_distance(x: float, y: float) -> float:
    """The distance penalty of a terminal ball position (x, y), with the original's asymmetry.

    In front of the goal line it is the distance to the nearest point of the goal mouth. Behind
    it, the original uses ``y - 7.01`` above the goal but ``7.01 - y`` below it.
    """
    if x < GOAL_LINE_X:
        if y < -HALF_GOAL_WIDTH:
            dx, dy = x - GOAL_LINE_X, y + HALF_GOAL_WIDTH
            return _sqrt(dx * dx + dy * dy)
        if y > HALF_GOAL_WIDTH:
            dx, dy = x - GOAL_LINE_X, y - HALF_GOAL_WIDTH
            return _sqrt(dx * dx + dy * dy)
        return GOAL_LINE_X - x
    if y < -HALF_GOAL_WIDTH:
        return HALF_GOAL_WIDTH - y
    if y > HALF_GOAL_WIDTH:
        return y - HALF_GOAL_WIDTH
    return 0.0


def _bound(value: float, low: float, high: float) -> float:
    if value < low:
        return low
    if value > high:
        return high
    return value


class GoalEnv(gym.Env):
    r"""Robot Soccer Goal: a striker must score past a goalkeeper with parameterised kicks.

    The domain of Masson, Ranchod & Konidaris (2016), in the gym-goal version of Bester et al.
    (2019) used to benchmark P-DQN and MP-DQN. Only the attacking half of a 40 × 30 m pitch is
    modelled: x runs from the halfway line (0) to the goal line (20) and y from -15 to 15. The
    goal mouth is ``x = 20, |y| <= 7.01``, the net reaches back to ``x = 22.44``. The player
    starts on the halfway line at a uniformly random height, facing the goal centre with the
    ball just inside kicking range in front of it; the goalie starts on the line from the ball
    to the goal centre at the front of the goal area. Each action runs the simulation for
    several frames. In every frame the player acts, the goalie moves towards the ball's line of
    travel (or its predicted rest point), all bodies move and decelerate, overlapping bodies are
    pushed apart with their velocities reversed, and the episode ends if the ball is in the net,
    within the goalie's reach (a catch), or out of the field.

    .. rubric:: Action space

    ``Tuple(Discrete(3), Tuple(Box([0, -15], [40, 15]), Box([-7.01], [7.01]),
    Box([-7.01], [7.01])))``, all float32. An action is ``(k, (p0, p1, p2))``; only ``p_k`` is
    read, converted to float64 and clipped to the float64 bounds. The shots' parameters may
    also be scalars.

    - ``k = 0``, *kick-to* ``(x, y)``: dribble towards the ball (turn to face it, then dash) and
      kick it so that it would roll to the target, then wait until it is kickable again and
      slower than 0.1. As in the original, the target is ``(x, x)``: ``y`` has no effect.
    - ``k = 1``, *shoot-goal-left* ``(h)`` and ``k = 2``, *shoot-goal-right* ``(h)``: kick
      towards ``(20.4, h)``, chasing the ball between kicks, until the episode ends. The two
      actions are identical; published agents only initialise them differently.

    Actions of the wrong structure raise :class:`TypeError` or :class:`ValueError`, a non-finite
    chosen parameter raises :class:`ValueError`.

    .. rubric:: Observation space

    ``Box(LOW, HIGH, (14,), float32)``, unscaled: ``[player x, player y, player v_x, player v_y,
    player orientation, goalie x, goalie y, goalie v_x, goalie v_y, goalie orientation,
    ball x, ball y, ball v_x, ball v_y]`` with ``LOW = [0, -15, -1, -1, -π, 0, -15, -1, -1, -π,
    0, -15, -3, -3]`` and ``HIGH = [20, 15, 1, 1, π, 20, 15, 1, 1, π, 20, 15, 3, 3]``.

    The observation is **not clipped** and can leave these bounds: the player can be pushed
    behind the halfway line (x < 0), its orientation is only ever changed additively and is never
    wrapped to [-π, π], and a terminal ball can lie in the net (x up to about 22.44) or beyond the
    field. The original never clipped either, and clipping would change what agents see. The
    bounds are kept because the published agents scale the observations with exactly these
    values. (Gymnasium's environment checker may therefore warn that an observation is outside
    the space.) The internal state is float64; only the emitted copy is float32.

    .. rubric:: Rewards

    0 for every non-terminal step; +50 when the ball ends in the net; otherwise, at a catch, when
    the ball leaves the field, or at the time limit, minus the distance from the ball to the goal
    mouth (behind the goal line, ``y - 7.01`` above the goal but ``7.01 - y`` below it, a quirk
    of the original kept on purpose). Rewards are Python floats.

    .. rubric:: Episode end

    ``terminated`` is ``True`` when the ball is in the net, caught or out of the field, and on
    the 100th step of an episode. That step simulates nothing, consumes no randomness and pays
    ``-distance``: the 100-step limit is part of the task (a terminal payoff standing for the
    final outcome), not a truncation, so ``truncated`` is always ``False`` and
    ``info["time_limit"]`` is ``True`` on that step for users who prefer truncation semantics.
    ``info["is_success"]`` says whether the step scored (the ball is in the net).
    ``info["frames"]`` is the number of frames simulated by the step (0 at reset and on the
    time-limit step); ``info["steps"]``, its earlier name, is kept as an alias. ``step`` before
    the first ``reset``, or after a step that terminated, raises
    :class:`gymnasium.error.ResetNeeded` (the original simulated on).

    .. rubric:: Quirks kept on purpose

    They define the published benchmark: kick-to aims at ``(x, x)``; kick aims are measured from
    the player, not the ball; angle noise is multiplicative in the absolute (unwrapped) angle;
    shoot-goal always ends the episode; the goalie's catch consumes a random draw although it
    always succeeds within reach.

    .. rubric:: Randomness

    All noise comes from ``self.np_random`` (``uniform(low, high)``, ``uniform(low, high,
    size=2)`` and ``random()``), in the original's order: one draw at reset and 3 to 5 per frame.
    ``__init__`` makes no draw.

    .. rubric:: Rendering

    ``render_mode="rgb_array"`` returns the current state as a (600, 448, 3) uint8 image;
    ``render_mode="human"`` shows every simulated frame at 120 frames per second. Both need
    pygame (``pip install 'pamdp[render]'``), which is imported only when rendering is requested.

    Example::

        >>> import gymnasium as gym
        >>> import pamdp  # registers Goal-v0
        >>> env = gym.make("Goal-v0")
        >>> obs, info = env.reset(seed=0)
        >>> obs.shape, info["frames"]
        ((14,), 0)
        >>> obs, reward, terminated, truncated, info = env.step((1, ([0.0, 0.0], [6.0], [0.0])))
        >>> terminated, truncated, info["frames"] > 0
        (True, False, True)
        >>> env.close()

    References:

    - W. Masson, P. Ranchod and G. Konidaris, "Reinforcement Learning with Parameterized
      Actions", AAAI 2016.
    - C. J. Bester, S. D. James and G. D. Konidaris, "Multi-Pass Q-Networks for Deep
      Reinforcement Learning with Parameterised Action Spaces", arXiv:1905.04388, 2019; their
      Gym port is https://github.com/cycraig/gym-goal.

    :param render_mode: ``None``, ``"human"`` or ``"rgb_array"``.
    """

    #: ``success_name``: what reports call the rate of ``info["is_success"]`` (a goal scored).
    metadata: ClassVar[dict[str, Any]] = {
        "render_modes": ["human", "rgb_array"],
        "render_fps": 120,
        "success_name": "P(goal)",
    }

    def __init__(self, render_mode: str | None = None) -> None:
        self.render_mode = check_render_mode(render_mode, self.metadata["render_modes"])
        self.observation_space = spaces.Box(
            LOW.astype(np.float32), HIGH.astype(np.float32), (14,), np.float32
        )
        self.action_space = spaces.Tuple(
            (
                spaces.Discrete(3),
                spaces.Tuple(
                    tuple(
                        spaces.Box(
                            low.astype(np.float32), high.astype(np.float32), dtype=np.float32
                        )
                        for low, high in zip(PARAMETER_LOW, PARAMETER_HIGH, strict=True)
                    )
                ),
            )
        )
        self._time = 0  # steps since reset
        self._status = NOT_STARTED
        self._state = [0.0] * 14
        # Human rendering replays every frame: (player x, y, o, goalie x, y, o, ball x, y).
        self._snapshots: list[tuple[float, ...]] | None = [] if render_mode == "human" else None
        self._canvas: Any = None
        self._window: Any = None

    # ----------------------------------------------------------------------------- Gymnasium API

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self._time = 0
        self._status = RUNNING
        y0 = float(self.np_random.uniform(-HALF_PITCH_WIDTH, HALF_PITCH_WIDTH))
        px, py = 0.0, y0
        po = _atan2(0.0 - py, GOAL_LINE_X - px)
        bx = px + BALL_START_OFFSET * _cos(po)
        by = py + BALL_START_OFFSET * _sin(po)
        gx, gy = _keeper_target(bx, by)
        go = _atan2(by - gy, bx - gx)
        self._state = [px, py, 0.0, 0.0, po, gx, gy, 0.0, 0.0, go, bx, by, 0.0, 0.0]
        if self._snapshots is not None:
            self._snapshots.clear()
            self._snapshots.append((px, py, po, gx, gy, go, bx, by))
        if self.render_mode == "human":
            self.render()
        return np.array(self._state, dtype=np.float32), {"frames": 0, "steps": 0}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._status != RUNNING:
            raise step_refused("Goal-v0", self._status)
        kick, target_x, target_y = self._parse_action(action)
        self._time += 1
        if self._time == MAX_TIME:
            self._status = ENDED
            state = self._state
            reward = -goal_distance(state[10], state[11])
            return (
                np.array(state, dtype=np.float32),
                reward,
                True,
                False,
                {"frames": 0, "steps": 0, "time_limit": True, "is_success": False},
            )
        frames, reward, terminated = self._simulate(kick, target_x, target_y)
        if terminated:
            self._status = ENDED
        if self.render_mode == "human":
            self.render()
        info = {
            "frames": frames,
            "steps": frames,
            "time_limit": False,
            "is_success": terminated and reward > 0.0,
        }
        return np.array(self._state, dtype=np.float32), reward, terminated, False, info

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn(
                "You are calling render method without specifying any render mode. "
                'You can specify the render_mode at initialization, e.g. gym.make("Goal-v0", '
                'render_mode="rgb_array")'
            )
            return None
        from pamdp.envs import rendering

        if self._canvas is None:
            self._canvas = rendering.Canvas(WINDOW_WIDTH, WINDOW_HEIGHT)
        if self.render_mode == "rgb_array":
            s = self._state
            self._draw((s[0], s[1], s[4], s[5], s[6], s[9], s[10], s[11]))
            return self._canvas.pixels()
        if self._window is None:
            self._window = rendering.Window("Robot Soccer Goal", self.metadata["render_fps"])
        assert self._snapshots is not None
        for snapshot in self._snapshots:
            self._draw(snapshot)
            self._window.show(self._canvas)
        self._snapshots.clear()
        return None

    def close(self) -> None:
        if self._window is not None:
            self._window.close()
            self._window = None
        self._canvas = None

    # ----------------------------------------------------------------------------- test hooks

    def state_vector(self) -> np.ndarray:
        """The float64 state, in the order of the observation (see the class docstring)."""
        return np.array(self._state, dtype=np.float64)

    def set_state(self, state: Any) -> None:
        """Load a state given in the order of the observation. The step counter is unchanged.

        :param state: 14 numbers (array-like).
        """
        values = np.asarray(state, dtype=np.float64)
        if values.shape != (14,):
            raise ValueError(f"expected a state of shape (14,), got shape {values.shape}")
        self._state = values.tolist()

    # ----------------------------------------------------------------------------- internals

    @staticmethod
    def _parse_action(action: Any) -> tuple[bool, float, float]:
        """Validate an action and return (is kick-to, target x, target y) in float64."""
        try:
            k, parameters = action
            n_parameters = len(parameters)
        except (TypeError, ValueError) as e:
            raise TypeError(f"{_EXPECTED_ACTION}; got {action!r}") from e
        k = action_index(k, _ACTION_NAMES, _ACTION_FORM)
        if n_parameters != 3:
            raise ValueError(f"{_EXPECTED_ACTION}; got {n_parameters} parameter arrays")
        for i in (0, 1, 2):
            if i != k and not parameter_shape_ok(np.shape(parameters[i]), _PARAMETER_SHAPES[i]):
                raise ValueError(
                    f"{_EXPECTED_ACTION}; parameter {i} has shape {np.shape(parameters[i])}"
                )
        try:
            chosen = np.asarray(parameters[k], dtype=np.float64)
        except (TypeError, ValueError) as e:
            raise TypeError(f"{_EXPECTED_ACTION}; parameter {k} is not numeric") from e
        if not parameter_shape_ok(chosen.shape, _PARAMETER_SHAPES[k]):
            raise ValueError(f"{_EXPECTED_ACTION}; parameter {k} has shape {chosen.shape}")
        values = chosen.reshape(-1).tolist()
        if not all(map(math.isfinite, values)):
            raise ValueError(f"parameter {k} of the action must be finite, got {values}")
        if k == 0:
            x = _bound(values[0], 0.0, PITCH_LENGTH)
            # The kick-to target is (x, x): the original broadcasts x against the position.
            return True, x, x
        h = _bound(values[0], -HALF_GOAL_WIDTH, HALF_GOAL_WIDTH)
        return False, SHOOT_TARGET_X, h

    def _simulate(self, kick_to: bool, tx: float, ty: float) -> tuple[int, float, bool]:
        """Run frames until the action completes or the episode ends.

        The entity logic of the original is inlined here on local floats, in its order of
        operations and of random draws; constants are bound to locals for speed.

        For a plain :class:`numpy.random.Generator` over ``PCG64`` (Gymnasium's; checked by
        exact types) the uniform draws are computed from ``random()`` values as NumPy computes
        them, ``low + (high - low) * random()`` per value, and the ``random()`` values are drawn
        in blocks (``random(size=n)`` gives the same values as ``n`` calls, at a fraction of the
        cost). The draws the step did not use are then given back by rewinding the generator
        (``PCG64.advance(-unused)``): the same values, and the generator ends in the same state,
        as with the literal calls. Any other object assigned to ``np_random`` (a subclass, a test
        stub, another bit generator, or one holding half of a 64-bit draw from a 32-bit one)
        gets the literal ``uniform(low, high)``, ``uniform(-rho, rho, size=2)`` and ``random()``
        calls, looked up on ``self.np_random`` at each draw.
        """
        px, py, pvx, pvy, po, gx, gy, gvx, gvy, go, bx, by, bvx, bvy = self._state
        rng = self.np_random
        bit_generator = getattr(rng, "bit_generator", None)
        exact = (
            type(rng) is np.random.Generator
            and type(bit_generator) is np.random.PCG64
            and _uniform_is_affine()
            and _has_no_buffered_half(bit_generator)
        )
        # The block of random() values of this step, and the next one to use: each frame makes
        # at most _DRAWS_PER_FRAME draws, so the block is topped up at the start of a frame.
        draws: list[float] = rng.random(_DRAW_BLOCK).tolist() if exact else []
        i = 0
        snapshots = self._snapshots
        sqrt, atan2, cos, sin = _sqrt, _atan2, _cos, _sin
        pi, two_pi = _PI, _TWO_PI
        kickable, catchable, goal_x, net_x = KICKABLE, CATCHABLE, GOAL_LINE_X, NET_BACK_X
        half_goal, half_pitch = HALF_GOAL_WIDTH, HALF_PITCH_WIDTH
        ball_stop, ball_power_rate, player_power_rate = (
            BALL_STOP,
            BALL_POWER_RATE,
            PLAYER_POWER_RATE,
        )
        ball_rand, player_rand = BALL_RAND, PLAYER_RAND
        ball_rand_spread, player_rand_spread = _BALL_RAND_SPREAD, _PLAYER_RAND_SPREAD
        ball_accel, ball_speed = BALL_ACCEL_MAX, BALL_SPEED_MAX
        player_accel, player_speed_max = PLAYER_ACCEL_MAX, PLAYER_SPEED_MAX
        player_decay, ball_decay = PLAYER_DECAY, BALL_DECAY
        pair_size, player_ball_size = PLAYER_PAIR_SIZE, PLAYER_BALL_SIZE
        intercept_y, stop_speed = GOALIE_INTERCEPT_Y, KICK_TO_STOP_SPEED
        frames = 0
        while True:
            frames += 1
            if exact and len(draws) - i < _DRAWS_PER_FRAME:
                draws = draws[i:] + rng.random(_DRAW_BLOCK).tolist()
                i = 0

            # --- Player: kick towards the target if the ball is kickable, else go to the ball.
            dx, dy = px - bx, py - by
            d_player_ball = sqrt(dx * dx + dy * dy)
            phi = atan2(by - py, bx - px)
            if d_player_ball <= kickable:
                offset = phi - po
                while offset > pi:
                    offset -= two_pi
                while offset < -pi:
                    offset += two_pi
                kick_power = 1.0 - 0.25 * abs(offset) / pi - 0.25 * d_player_ball / kickable
                ax = ball_stop * (tx - px) - bvx
                ay = ball_stop * (ty - py) - bvy
                power = sqrt(ax * ax + ay * ay) / (kick_power * ball_power_rate)
                theta = _kick_angle(ay, ax)
                if power > MAX_POWER:  # power >= 0, so only the upper bound can apply
                    power = MAX_POWER
                power *= kick_power
                direction = po + (theta - po)
                if exact:
                    angle = (1.0 + (-ball_rand + ball_rand_spread * draws[i])) * direction
                    i += 1
                else:
                    angle = (1.0 + self.np_random.uniform(-ball_rand, ball_rand)) * direction
                rho = ball_rand * sqrt(bvx * bvx + bvy * bvy)
                if exact:
                    low = -rho
                    spread = rho - low
                    nx = low + spread * draws[i]
                    ny = low + spread * draws[i + 1]
                    i += 2
                else:
                    nx, ny = self.np_random.uniform(-rho, rho, size=2).tolist()
                magnitude = power * ball_power_rate
                ax = magnitude * cos(angle) + nx
                ay = magnitude * sin(angle) + ny
                if ax < -ball_accel:
                    ax = -ball_accel
                elif ax > ball_accel:
                    ax = ball_accel
                if ay < -ball_accel:
                    ay = -ball_accel
                elif ay > ball_accel:
                    ay = ball_accel
                bvx += ax
                bvy += ay
                if bvx < -ball_speed:
                    bvx = -ball_speed
                elif bvx > ball_speed:
                    bvx = ball_speed
                if bvy < -ball_speed:
                    bvy = -ball_speed
                elif bvy > ball_speed:
                    bvy = ball_speed
            else:
                player_speed = sqrt(pvx * pvx + pvy * pvy)
                offset = po - phi
                while offset > pi:
                    offset -= two_pi
                while offset < -pi:
                    offset += two_pi
                if abs(offset) < FACING_TOLERANCE:
                    # Dash along the raw, unwrapped orientation.
                    if exact:
                        angle = (1.0 + (-player_rand + player_rand_spread * draws[i])) * po
                        i += 1
                    else:
                        angle = (1.0 + self.np_random.uniform(-player_rand, player_rand)) * po
                    rho = player_rand * player_speed
                    if exact:
                        low = -rho
                        spread = rho - low
                        nx = low + spread * draws[i]
                        ny = low + spread * draws[i + 1]
                        i += 2
                    else:
                        nx, ny = self.np_random.uniform(-rho, rho, size=2).tolist()
                    magnitude = DASH_POWER * player_power_rate
                    ax = magnitude * cos(angle) + nx
                    ay = magnitude * sin(angle) + ny
                    if ax < -player_accel:
                        ax = -player_accel
                    elif ax > player_accel:
                        ax = player_accel
                    if ay < -player_accel:
                        ay = -player_accel
                    elif ay > player_accel:
                        ay = player_accel
                    pvx += ax
                    pvy += ay
                    if pvx < -player_speed_max:
                        pvx = -player_speed_max
                    elif pvx > player_speed_max:
                        pvx = player_speed_max
                    if pvy < -player_speed_max:
                        pvy = -player_speed_max
                    elif pvy > player_speed_max:
                        pvy = player_speed_max
                else:
                    # Turn to face the ball; the faster the player, the smaller the turn.
                    offset = phi - po
                    while offset > pi:
                        offset -= two_pi
                    while offset < -pi:
                        offset += two_pi
                    po = po + offset / (1.0 + INERTIA_MOMENT * player_speed)

            # --- Goalie: intercept the ball's line of travel if it heads for the goal, else
            # run to the ball's predicted rest point.
            ex = bx + bvx / ball_stop
            ey = by + bvy / ball_stop
            ddx = ex - bx
            g = (ey - by) / ddx if ddx != 0.0 else 0.0
            c = by - g * bx
            y_goal = g * PITCH_LENGTH / 2 + c
            if ex > goal_x and -intercept_y <= y_goal <= intercept_y and g != 0.0:
                g2 = -1 / g
                c2 = gy - g2 * gx
                x_star = (c2 - c) / (g - g2)
                go = atan2(g * x_star + c - gy, x_star - gx)
                magnitude = GOALIE_INTERCEPT_POWER * player_power_rate
            else:
                go = atan2(ey - gy, ex - gx)
                magnitude = GOALIE_CHASE_POWER * player_power_rate
            if exact:
                angle = (1.0 + (-player_rand + player_rand_spread * draws[i])) * go
                i += 1
            else:
                angle = (1.0 + self.np_random.uniform(-player_rand, player_rand)) * go
            rho = player_rand * sqrt(gvx * gvx + gvy * gvy)
            if exact:
                low = -rho
                spread = rho - low
                nx = low + spread * draws[i]
                ny = low + spread * draws[i + 1]
                i += 2
            else:
                nx, ny = self.np_random.uniform(-rho, rho, size=2).tolist()
            ax = magnitude * cos(angle) + nx
            ay = magnitude * sin(angle) + ny
            if ax < -player_accel:
                ax = -player_accel
            elif ax > player_accel:
                ax = player_accel
            if ay < -player_accel:
                ay = -player_accel
            elif ay > player_accel:
                ay = player_accel
            gvx += ax
            gvy += ay
            if gvx < -player_speed_max:
                gvx = -player_speed_max
            elif gvx > player_speed_max:
                gvx = player_speed_max
            if gvy < -player_speed_max:
                gvy = -player_speed_max
            elif gvy > player_speed_max:
                gvy = player_speed_max

            # --- Move and decelerate: player, goalie, ball.
            px += pvx
            py += pvy
            pvx *= player_decay
            pvy *= player_decay
            gx += gvx
            gy += gvy
            gvx *= player_decay
            gvy *= player_decay
            bx += bvx
            by += bvy
            bvx *= ball_decay
            bvy *= ball_decay

            # --- One collision pass: (player, goalie), (player, ball), (goalie, ball). Each pair
            # is pushed apart along the line of centres and both velocities are reversed.
            dx, dy = px - gx, py - gy
            distance = sqrt(dx * dx + dy * dy)
            if distance < pair_size:
                delta = (pair_size - distance) / 2
                angle_12 = atan2(gy - py, gx - px)
                angle_21 = atan2(py - gy, px - gx)
                px += delta * cos(angle_21)
                py += delta * sin(angle_21)
                gx += delta * cos(angle_12)
                gy += delta * sin(angle_12)
                pvx, pvy, gvx, gvy = -pvx, -pvy, -gvx, -gvy
            dx, dy = px - bx, py - by
            distance = sqrt(dx * dx + dy * dy)
            if distance < player_ball_size:
                delta = (player_ball_size - distance) / 2
                angle_12 = atan2(by - py, bx - px)
                angle_21 = atan2(py - by, px - bx)
                px += delta * cos(angle_21)
                py += delta * sin(angle_21)
                bx += delta * cos(angle_12)
                by += delta * sin(angle_12)
                pvx, pvy, bvx, bvy = -pvx, -pvy, -bvx, -bvy
            dx, dy = gx - bx, gy - by
            d_goalie_ball = sqrt(dx * dx + dy * dy)
            if d_goalie_ball < player_ball_size:
                delta = (player_ball_size - d_goalie_ball) / 2
                angle_12 = atan2(by - gy, bx - gx)
                angle_21 = atan2(gy - by, gx - bx)
                gx += delta * cos(angle_21)
                gy += delta * sin(angle_21)
                bx += delta * cos(angle_12)
                by += delta * sin(angle_12)
                gvx, gvy, bvx, bvy = -gvx, -gvy, -bvx, -bvy
                dx, dy = gx - bx, gy - by
                d_goalie_ball = sqrt(dx * dx + dy * dy)

            if snapshots is not None:
                snapshots.append((px, py, po, gx, gy, go, bx, by))

            # --- Terminal check: goal; else a catch (always drawn for) or the ball out of field.
            if goal_x <= bx <= net_x and -half_goal <= by <= half_goal:
                reward, done = 50.0, True
                break
            if exact:
                catch_draw = draws[i]
                i += 1
            else:
                catch_draw = self.np_random.random()
            if (catch_draw <= CATCH_PROBABILITY and d_goalie_ball < catchable) or not (
                0.0 <= bx <= goal_x and -half_pitch <= by <= half_pitch
            ):
                reward, done = -goal_distance(bx, by), True
                break

            if kick_to:
                dx, dy = px - bx, py - by
                if (
                    sqrt(dx * dx + dy * dy) <= kickable
                    and sqrt(bvx * bvx + bvy * bvy) <= stop_speed
                ):
                    reward, done = 0.0, False
                    break

        if exact and len(draws) > i:
            bit_generator.advance(i - len(draws))  # give back the draws this step did not use
        self._state = [px, py, pvx, pvy, po, gx, gy, gvx, gvy, go, bx, by, bvx, bvy]
        return frames, reward, done

    def _draw(self, snapshot: tuple[float, ...]) -> None:
        px, py, po, gx, gy, go, bx, by = snapshot
        canvas = self._canvas
        draw, surface = canvas.draw, canvas.surface

        def pixel(x: float, y: float) -> tuple[int, int]:
            return int(PIXELS_PER_METRE * x), int(PIXELS_PER_METRE * (y + HALF_PITCH_WIDTH))

        def radius(metres: float) -> int:
            return int(PIXELS_PER_METRE * metres)

        canvas.fill(GRASS)
        goal_x = pixel(GOAL_LINE_X, 0.0)[0]
        area_x, area_top = pixel(GOAL_AREA_FRONT_X, -HALF_GOAL_AREA_WIDTH)
        area_bottom = area_top + radius(GOAL_AREA_WIDTH)
        net_x = pixel(NET_BACK_X, 0.0)[0]
        centre_y = pixel(0.0, 0.0)[1]
        net_half = radius(HALF_GOAL_WIDTH)
        draw.line(surface, WHITE, (goal_x, 0), (goal_x, WINDOW_HEIGHT))
        draw.line(surface, WHITE, (area_x, area_top), (area_x, area_bottom))
        draw.line(surface, WHITE, (area_x, area_top), (goal_x, area_top))
        draw.line(surface, WHITE, (area_x, area_bottom), (goal_x, area_bottom))
        draw.line(surface, WHITE, (goal_x, centre_y - net_half), (net_x, centre_y - net_half))
        draw.line(surface, WHITE, (goal_x, centre_y + net_half), (net_x, centre_y + net_half))
        for x, y, o, colour, reach in ((px, py, po, WHITE, KICKABLE), (gx, gy, go, RED, CATCHABLE)):
            centre = pixel(x, y)
            draw.circle(surface, colour, centre, radius(PLAYER_SIZE))
            tip = pixel(x + PLAYER_SIZE * _cos(o), y + PLAYER_SIZE * _sin(o))
            draw.line(surface, BLACK, centre, tip)
            draw.circle(surface, WHITE, centre, radius(reach), 1)
        draw.circle(surface, BLACK, pixel(bx, by), radius(BALL_SIZE))


def _keeper_target(bx: float, by: float) -> tuple[float, float]:
    """The goalie's start: on the line from the ball to the goal centre, inside the goal area."""
    g = -by / (GOAL_LINE_X - bx)
    c = by - g * bx
    if bx < GOAL_AREA_FRONT_X:
        x = bx
    elif by < -HALF_GOAL_AREA_WIDTH:
        x = (-HALF_GOAL_AREA_WIDTH - c) / g
    else:
        x = (HALF_GOAL_AREA_WIDTH - c) / g
    x = _bound(x, GOAL_AREA_FRONT_X, GOAL_LINE_X)
    return x, _bound(g * x + c, -HALF_GOAL_AREA_WIDTH, HALF_GOAL_AREA_WIDTH)
