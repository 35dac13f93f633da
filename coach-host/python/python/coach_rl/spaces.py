"""The observation and action spaces every coach-rl environment shares."""

import numpy as np
from gymnasium import spaces

from ._native import FORMATION_COUNT, OBS_DIM


def observation_space() -> spaces.Box:
    """coach-core's stacked observation: OBS_DIM float32 values."""
    return spaces.Box(low=-np.inf, high=np.inf, shape=(OBS_DIM,), dtype=np.float32)


def check_render_mode(render_mode, modes) -> None:
    """Refuses a render mode the environment does not have."""
    if render_mode is not None and render_mode not in modes:
        raise ValueError(f"render_mode must be None or one of {list(modes)}, not {render_mode!r}")


def native_action(action: str, value):
    """One team's action as the native module takes it: an int, or 3 float32 values."""
    if action == "continuous":
        return np.asarray(value, dtype=np.float32).reshape(3)
    return int(value)


def action_space(action: str) -> spaces.Space:
    """A formation index (``"discrete"``) or three values in [-1, 1] through coach-core's DDPG
    mapping (``"continuous"``)."""
    if action == "discrete":
        return spaces.Discrete(FORMATION_COUNT)
    if action == "continuous":
        return spaces.Box(low=-1.0, high=1.0, shape=(3,), dtype=np.float32)
    raise ValueError(f"action must be 'discrete' or 'continuous', not {action!r}")
