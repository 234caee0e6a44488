"""The Platform domain (Masson, Ranchod & Konidaris, 2016) as a Gymnasium 1.x environment.

A faithful port of C. Bester's ``gym-platform`` ``Platform-v0``: with the same action sequence
and the same random numbers it gives the same observations, rewards, termination flags and frame
counts. The physics runs in plain Python floats (IEEE float64), in the original order of
operations; only the observation is cast to float32.
"""

from __future__ import annotations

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
    scalar_parameter,
    step_refused,
)
from pamdp.envs.rendering import check_render_mode

# Constants of the original. Every value is exact in float64; the derived ones are computed with
# the original's expressions so that they round the same way.
DT = 0.05
PLATFORM_HEIGHT = 40.0
PLAYER_WIDTH, PLAYER_HEIGHT = 20.0, 30.0  # the player and the enemies share this size
PLATFORMS = ((0.0, 250.0), (475.0, 275.0), (985.0, 50.0))  # (left x, width); all at y = 0
PLATFORM_BOTTOM = 0.0
PLATFORM_TOP = PLATFORM_BOTTOM + PLATFORM_HEIGHT
RIGHT_BOUND = 985.0 + 50.0  # right edge of platform 3 (TOTAL_WIDTH)
MAX_PLATFORM_WIDTH = 275.0
MAX_GAP = 235.0
MAX_HEIGHT = 1.0
ENEMY_SPEED = 30.0
ENEMY_NOISE_SCALE = 0.5 * DT  # ENEMY_NOISE * DT
PLAYER_NOISE_SCALE = 0.5 * DT  # PLAYER_NOISE * DT
MAX_DX, MAX_DY = 100.0, 200.0
MAX_DX_ON = 70.0
MAX_DDX = (MAX_DX - MAX_DX_ON) / DT
MAX_DDY = MAX_DY / DT
JUMP_DEV = 1.0  # HOP_DEV = LEAP_DEV
HOP_DY0, LEAP_DY0 = 35.0, 25.0
VELOCITY_DECAY = 0.99
GRAVITY = 9.8
RUN_DURATION = 1.0

RUN, HOP, LEAP = 0, 1, 2
ACTION_NAMES = ("run", "hop", "leap")
PARAMETERS_MIN = (0.0, 0.0, 0.0)
PARAMETERS_MAX = (30.0, 720.0, 430.0)
# Per jump action: JumpTo's "time" T = 2 h / g + 1 (not in frame units) and its take-off impulse h.
JUMP_TIME = {HOP: (2.0 * HOP_DY0) / GRAVITY + 1.0, LEAP: (2.0 * LEAP_DY0) / GRAVITY + 1.0}
JUMP_DY0 = {HOP: HOP_DY0, LEAP: LEAP_DY0}

# Enemy patrol intervals [L, R] = [left, left + width - enemy width] on platforms 1 and 2.
ENEMY1_LEFT, ENEMY1_RIGHT = 0.0, 0.0 + 250.0 - PLAYER_WIDTH
ENEMY2_LEFT, ENEMY2_RIGHT = 475.0, 475.0 + 275.0 - PLAYER_WIDTH
ENEMY_Y = PLATFORM_TOP
# Enemy 2 is the active (moving and observed) one when the player's x is strictly beyond this.
ENEMY2_ZONE = 475.0

# Observation scaling: o = (f + SHIFT) / SCALE for f = [x, u, e, d, wd1, wd2, gap, pos, diff].
OBS_SHIFT = (PLAYER_WIDTH, 0.0, 0.0, ENEMY_SPEED, 0.0, 0.0, 0.0, 0.0, 0.0)
OBS_SCALE = (
    RIGHT_BOUND + PLAYER_WIDTH,
    MAX_DX,
    RIGHT_BOUND,
    2.0 * ENEMY_SPEED,
    MAX_PLATFORM_WIDTH,
    MAX_PLATFORM_WIDTH,
    MAX_GAP,
    RIGHT_BOUND,
    MAX_HEIGHT,
)


def _scaled_platform_features(wd1: float, wd2: float, gap: float, pos: float) -> tuple:
    features = (wd1, wd2, gap, pos, 0.0)
    pairs = zip(features, OBS_SHIFT[4:], OBS_SCALE[4:], strict=True)
    return tuple((f + shift) / scale for f, shift, scale in pairs)


# Scaled (wd1, wd2, gap, pos, diff) for a player before platform 2, on platform 2, on platform 3.
PLATFORM_FEATURES_1 = _scaled_platform_features(250.0, 275.0, 225.0, 0.0)
PLATFORM_FEATURES_2 = _scaled_platform_features(275.0, 50.0, 235.0, 475.0)
PLATFORM_FEATURES_3 = _scaled_platform_features(50.0, 0.0, 0.0, 985.0)

EXPECTED_ACTION = (
    "(k, (p_run, p_hop, p_leap)) with k an int in {0: run, 1: hop, 2: leap} and each p_* a "
    "float array of shape (1,) (or a scalar), e.g. (1, (np.array([0.0]), np.array([300.0]), "
    "np.array([0.0]))); the flat form (k, p_run, p_hop, p_leap) is also accepted"
)

# Rendering: a 1035 x 300 window; a world box (x, y, w, h) is drawn with top row 250 - y - h.
SCREEN_WIDTH, SCREEN_HEIGHT = int(RIGHT_BOUND), 300
SCREEN_GROUND = 250
BACKGROUND_COLOUR = (255, 255, 255)
PLATFORM_COLOUR = (41, 30, 30)
PLAYER_COLOUR = (106, 43, 130)
ENEMY_COLOUR = (76, 76, 76)
ENEMY_BAND_COLOUR = (255, 0, 21)


def _decollide(
    x: float, y: float, v: float, left: float, width: float
) -> tuple[float, float, float]:
    """Push the player out of the platform at (``left``, 0) of size (``width``, 40).

    :return: the new ``(x, y, v)``; the caller zeroes ``u`` after any platform collision.
    """
    if x < left:
        cx = left - PLAYER_WIDTH
    elif x > left + width - PLAYER_WIDTH:
        cx = left + width
    else:
        cx = x
    if y < PLATFORM_BOTTOM:
        cy = PLATFORM_BOTTOM - PLAYER_HEIGHT
    elif y > PLATFORM_BOTTOM + PLATFORM_HEIGHT - PLAYER_HEIGHT:
        cy = PLATFORM_BOTTOM + PLATFORM_HEIGHT
    else:
        cy = y
    if cx == x:
        return x, cy, 0.0
    if cy == y:
        return cx, y, v
    if abs(x - cx) < abs(y - cy):
        return cx, y, v
    return x, cy, 0.0


class PlatformEnv(gym.Env):
    """The Platform domain: run and jump across three platforms, avoiding two enemies.

    The player starts on the left of the first of three platforms separated by two gaps. An
    enemy patrols each of the first two platforms. Each agent step picks one parameterised
    action, which the simulator plays out over several 0.05 s frames:

    - **run** ``(0, p)``: accelerate by ``p`` per frame for 1 s (20 frames), ``p`` in [0, 30];
    - **hop** ``(1, p)``: jump (take-off impulse 35) towards a horizontal target ``p`` in [0, 720],
      until the player lands;
    - **leap** ``(2, p)``: a lower, flatter jump (impulse 25), ``p`` in [0, 430], until landing.

    Velocity and enemy motion are noisy. Only the enemy on the player's side of x = 475 moves.

    **Action space**:
    ``Tuple(Discrete(3), Tuple(Box([0], [30]), Box([0], [720]), Box([0], [430])))`` (float32).
    Only the chosen action's parameter is read, converted to float64 and clipped to its bounds;
    the others are ignored. The flat form ``(k, p_run, p_hop, p_leap)`` of the MP-DQN
    wrappers is also accepted, and parameters may be scalars. A malformed action raises
    :class:`TypeError` or :class:`ValueError` and a non-finite chosen parameter
    :class:`ValueError`.

    **Observation space**: ``Box(0, 1, (9,), float32)``: the player's x position and horizontal
    speed, the observed enemy's x position and signed speed, and four features of the current
    platform (its width, the next platform's width, the gap between them, its left x) plus an
    unused height difference (always 0), each scaled to [0, 1].

    **Reward**: the player's net horizontal displacement over the step divided by the total
    width 1035 (not a sum over frames). An episode's return is therefore its final x over 1035,
    and 1.0 when the player reaches the right edge. There is no death penalty.

    **Termination**: ``terminated`` when the player falls below the platform tops, touches an
    enemy, or reaches the right edge x = 1035 (even in mid-air). The environment itself never
    truncates; ``gym.make("Platform-v0")`` adds the original's 200-step ``TimeLimit``.

    **Info**: ``info["frames"]``, the number of simulator frames of the step (0 after reset);
    ``info["is_success"]``, whether the player has reached the right edge (the goal).

    **Episodes**: ``step`` before the first ``reset``, or after a step that terminated, raises
    :class:`gymnasium.error.ResetNeeded` (the original simulated on).

    **Randomness**: every draw goes through ``self.np_random.normal`` as in the original (two
    per frame, one more on a take-off frame); ``reset`` itself is deterministic.

    **Bounds**: the declared ``Box(0, 1)`` bounds hold for every reachable state; the original
    declared the same space but returned float64 values, and kept the frame count in the
    observation (as ``Discrete(200)``); here the observation is float32 and the frame count is in
    ``info``.

    Example:

    Example::

        >>> import gymnasium as gym, numpy as np, pamdp
        >>> env = gym.make("Platform-v0")
        >>> obs, info = env.reset(seed=0)
        >>> action = (0, (np.array([20.0], np.float32), np.zeros(1, np.float32),
        ...               np.zeros(1, np.float32)))  # run with parameter 20
        >>> obs, reward, terminated, truncated, info = env.step(action)
        >>> info["frames"]
        20

    References: W. Masson, P. Ranchod and G. Konidaris (2016), "Reinforcement Learning with
    Parameterized Actions", AAAI; C. Bester's gym-platform port
    (https://github.com/cycraig/gym-platform).

    :param render_mode: ``None``, ``"rgb_array"`` (``render()`` returns a (300, 1035, 3) uint8
        frame) or ``"human"`` (a pygame window that replays each step's frames at 20 FPS).
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["human", "rgb_array"], "render_fps": 20}

    def __init__(self, render_mode: str | None = None) -> None:
        self.render_mode = check_render_mode(render_mode, self.metadata["render_modes"])
        self.observation_space = spaces.Box(0.0, 1.0, shape=(9,), dtype=np.float32)
        self.action_space = spaces.Tuple(
            (
                spaces.Discrete(3),
                spaces.Tuple(
                    tuple(
                        spaces.Box(np.float32(low), np.float32(high), shape=(1,), dtype=np.float32)
                        for low, high in zip(PARAMETERS_MIN, PARAMETERS_MAX, strict=True)
                    )
                ),
            )
        )
        self._canvas: Any = None
        self._window: Any = None
        # Start-of-frame (x, y, e1, e2) of the last step, recorded only for "human" replay.
        self._frame_history: list[tuple[float, float, float, float]] | None = (
            [] if render_mode == "human" else None
        )
        self._status = NOT_STARTED
        self._set_initial_state()

    def _set_initial_state(self) -> None:
        self._x, self._y, self._u, self._v = 0.0, PLATFORM_TOP, 0.0, 0.0
        self._e1, self._d1 = ENEMY1_RIGHT, -ENEMY_SPEED
        self._e2, self._d2 = ENEMY2_RIGHT, -ENEMY_SPEED

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)  # seeds np_random only if a seed is given
        self._set_initial_state()
        self._status = RUNNING
        if self._frame_history is not None:
            self._frame_history.clear()
        if self.render_mode == "human":
            self.render()
        return self._observation(), {"frames": 0}

    def _parse_action(self, action: Any) -> tuple[int, float]:
        """Validate ``action``; return the action index and its float64 parameter, clipped."""
        if not isinstance(action, (tuple, list)):
            raise TypeError(f"Expected a Platform action {EXPECTED_ACTION}; got {action!r}.")
        if len(action) == 2:
            k, parameters = action
            if not isinstance(parameters, (tuple, list, np.ndarray)) or len(parameters) != 3:
                raise ValueError(
                    f"Expected 3 parameter arrays (run, hop, leap) in a Platform action "
                    f"{EXPECTED_ACTION}; got {parameters!r}."
                )
        elif len(action) == 4:
            k, parameters = action[0], action[1:]
        else:
            raise ValueError(
                f"Expected a Platform action {EXPECTED_ACTION}; got a sequence of length "
                f"{len(action)}: {action!r}."
            )
        k = action_index(k, ACTION_NAMES, EXPECTED_ACTION)
        for i, parameter in enumerate(parameters):
            shape = np.shape(parameter)
            if not parameter_shape_ok(shape, (1,)):
                raise ValueError(
                    f"The parameter of action {i} ({ACTION_NAMES[i]}) must have shape (1,) "
                    f"(or be a scalar); got shape {shape}. Expected {EXPECTED_ACTION}."
                )
        chosen = parameters[k]
        value = scalar_parameter(chosen, k, ACTION_NAMES, EXPECTED_ACTION)
        low, high = PARAMETERS_MIN[k], PARAMETERS_MAX[k]
        return k, low if value < low else (high if value > high else value)

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._status != RUNNING:
            raise step_refused("Platform-v0", self._status)
        k, parameter = self._parse_action(action)
        # Looked up once per step: reset (which may replace the generator) cannot run mid-step.
        normal = self.np_random.normal
        history = self._frame_history
        if history is not None:
            history.clear()

        x, y, u, v = self._x, self._y, self._u, self._v
        e1, d1, e2, d2 = self._e1, self._d1, self._e2, self._d2
        x_start = x
        is_run = k == RUN
        if not is_run:
            dy0 = JUMP_DY0[k]
            jump_time = JUMP_TIME[k]
            max_target_speed = MAX_DY - dy0
        run_time_left = RUN_DURATION
        frames = 0
        while True:
            if history is not None:
                history.append((x, y, e1, e2))

            # on_platforms: above some platform (inclusive, overhang of one player width) and
            # standing exactly on its top. The platforms are at y = 0, so y - 0.0 is y.
            on_ground = y == PLATFORM_TOP and (
                -PLAYER_WIDTH <= x <= 250.0
                or -PLAYER_WIDTH <= x - 475.0 <= 275.0
                or -PLAYER_WIDTH <= x - 985.0 <= 50.0
            )

            # Action (run, or a jump's take-off) on the ground, otherwise fall.
            if not on_ground:
                ax, ay = 0.0, -GRAVITY
            elif is_run:
                ax, ay = parameter / DT, 0.0
            else:
                target = parameter / jump_time - u
                if target < -MAX_DDX:
                    target = -MAX_DDX
                elif target > max_target_speed:
                    target = max_target_speed
                noise_x, noise_y = normal(0.0, JUMP_DEV, 2).tolist()
                ax, ay = (target - abs(noise_x)) / DT, (dy0 - abs(noise_y)) / DT

            # Accelerate(ax, ay).
            if ax < -MAX_DDX:
                ax = -MAX_DDX
            elif ax > MAX_DDX:
                ax = MAX_DDX
            if ay < -MAX_DDY:
                ay = -MAX_DDY
            elif ay > MAX_DDY:
                ay = MAX_DDY
            u = u + ax * DT
            v = v + ay * DT
            u = u - abs(normal(0.0, PLAYER_NOISE_SCALE))
            if u < -MAX_DX:
                u = -MAX_DX
            elif u > MAX_DX:
                u = MAX_DX
            if v < -MAX_DY:
                v = -MAX_DY
            elif v > MAX_DY:
                v = MAX_DY
            if u < 0.0:
                u = 0.0
            if on_ground and u > MAX_DX_ON:
                u = MAX_DX_ON

            # The active enemy is chosen from x before this frame's movement.
            enemy2_active = x > ENEMY2_ZONE

            x = x + u * DT
            y = y + v * DT
            if x < 0.0:
                x = 0.0
            elif x > RIGHT_BOUND:
                x = RIGHT_BOUND
            u = VELOCITY_DECAY * u

            if enemy2_active:
                if not ENEMY2_LEFT < e2 < ENEMY2_RIGHT:
                    d2 = -d2
                d2 = d2 + normal(0.0, ENEMY_NOISE_SCALE)
                if d2 < -ENEMY_SPEED:
                    d2 = -ENEMY_SPEED
                elif d2 > ENEMY_SPEED:
                    d2 = ENEMY_SPEED
                e2 = e2 + d2 * DT
                if e2 < ENEMY2_LEFT:
                    e2 = ENEMY2_LEFT
                elif e2 > ENEMY2_RIGHT:
                    e2 = ENEMY2_RIGHT
            else:
                if not ENEMY1_LEFT < e1 < ENEMY1_RIGHT:
                    d1 = -d1
                d1 = d1 + normal(0.0, ENEMY_NOISE_SCALE)
                if d1 < -ENEMY_SPEED:
                    d1 = -ENEMY_SPEED
                elif d1 > ENEMY_SPEED:
                    d1 = ENEMY_SPEED
                e1 = e1 + d1 * DT
                if e1 < ENEMY1_LEFT:
                    e1 = ENEMY1_LEFT
                elif e1 > ENEMY1_RIGHT:
                    e1 = ENEMY1_RIGHT

            # Platform de-collision, in order; each test sees the earlier corrections.
            if -PLAYER_HEIGHT < y < PLATFORM_TOP:
                for left, width in PLATFORMS:
                    if left - PLAYER_WIDTH < x < left + width and -PLAYER_HEIGHT < y < PLATFORM_TOP:
                        x, y, v = _decollide(x, y, v, left, width)
                        u = 0.0

            reward = (x - x_start) / RIGHT_BOUND
            terminal = (
                y < PLATFORM_TOP
                or (e1 - PLAYER_WIDTH < x < e1 + PLAYER_WIDTH and 10.0 < y < 70.0)
                or (e2 - PLAYER_WIDTH < x < e2 + PLAYER_WIDTH and 10.0 < y < 70.0)
            )
            if x >= RIGHT_BOUND:
                terminal = True
                reward = (RIGHT_BOUND - x_start) / RIGHT_BOUND
            frames += 1
            if terminal:
                break
            if is_run:
                run_time_left = run_time_left - DT
                if not run_time_left > 0.0:
                    break
            elif y == PLATFORM_TOP and (
                -PLAYER_WIDTH <= x <= 250.0
                or -PLAYER_WIDTH <= x - 475.0 <= 275.0
                or -PLAYER_WIDTH <= x - 985.0 <= 50.0
            ):
                break  # landed

        self._x, self._y, self._u, self._v = x, y, u, v
        self._e1, self._d1, self._e2, self._d2 = e1, d1, e2, d2
        if terminal:
            self._status = ENDED
        if self.render_mode == "human":
            self.render()
        info = {"frames": frames, "is_success": x >= RIGHT_BOUND}
        return self._observation(), reward, terminal, False, info

    def _features(self) -> list[float]:
        """The scaled observation as Python floats (float64)."""
        x = self._x
        if x > ENEMY2_ZONE:
            e, d = self._e2, self._d2
        else:
            e, d = self._e1, self._d1
        if x < 475.0:
            platform = PLATFORM_FEATURES_1
        elif x < 985.0:
            platform = PLATFORM_FEATURES_2
        else:
            platform = PLATFORM_FEATURES_3
        return [
            (x + OBS_SHIFT[0]) / OBS_SCALE[0],
            (self._u + OBS_SHIFT[1]) / OBS_SCALE[1],
            (e + OBS_SHIFT[2]) / OBS_SCALE[2],
            (d + OBS_SHIFT[3]) / OBS_SCALE[3],
            *platform,
        ]

    def _observation(self) -> np.ndarray:
        return np.array(self._features(), dtype=np.float32)

    def state_vector(self) -> np.ndarray:
        """Test hook: the current observation in float64, before the float32 cast.

        The reference traces record the original's float64 observations; comparing this vector
        checks the physics to full precision.
        """
        return np.array(self._features(), dtype=np.float64)

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn(
                "PlatformEnv.render() was called without a render_mode; create the environment "
                'with gym.make("Platform-v0", render_mode="rgb_array") or "human".'
            )
            return None
        if self.render_mode == "rgb_array":
            self._draw(self._x, self._y, self._e1, self._e2)
            return self._canvas.pixels()
        from pamdp.envs.rendering import Window

        if self._window is None:
            self._window = Window("Platform-v0", self.metadata["render_fps"])
        for positions in self._frame_history or ():
            self._draw(*positions)
            self._window.show(self._canvas)
        self._draw(self._x, self._y, self._e1, self._e2)
        self._window.show(self._canvas)
        return None

    def _draw(self, x: float, y: float, e1: float, e2: float) -> None:
        """Draw the scene with the player at (``x``, ``y``) and the enemies at ``e1``, ``e2``."""
        if self._canvas is None:
            from pamdp.envs.rendering import Canvas

            self._canvas = Canvas(SCREEN_WIDTH, SCREEN_HEIGHT)
        canvas = self._canvas
        surface, draw = canvas.surface, canvas.draw

        def box(bx: float, by: float, width: float, height: float) -> tuple[int, int, int, int]:
            top = SCREEN_GROUND - by - height
            return (round(bx), round(top), round(width), round(height))

        canvas.fill(BACKGROUND_COLOUR)
        for left, width in PLATFORMS:
            draw.rect(surface, PLATFORM_COLOUR, box(left, PLATFORM_BOTTOM, width, PLATFORM_HEIGHT))
        draw.rect(surface, PLAYER_COLOUR, box(x, y, PLAYER_WIDTH, PLAYER_HEIGHT))
        for enemy_x in (e1, e2):
            draw.rect(surface, ENEMY_COLOUR, box(enemy_x, ENEMY_Y, PLAYER_WIDTH, PLAYER_HEIGHT))
            band_y = ENEMY_Y + PLAYER_HEIGHT / 2 - 3
            draw.rect(surface, ENEMY_BAND_COLOUR, box(enemy_x, band_y, PLAYER_WIDTH, 6))

    def close(self) -> None:
        if self._window is not None:
            self._window.close()
            self._window = None
        self._canvas = None
