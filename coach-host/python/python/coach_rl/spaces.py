"""The observation and action spaces every coach-rl environment shares."""

import numpy as np
from gymnasium import spaces

from ._native import FORMATION_COUNT, OBS_DIM


def observation_space() -> spaces.Box:
    """coach-core's stacked observation: OBS_DIM float32 values."""
    return spaces.Box(low=-np.inf, high=np.inf, shape=(OBS_DIM,), dtype=np.float32)


def action_space(action: str) -> spaces.Space:
    """A formation index (``"discrete"``) or three values in [-1, 1] through coach-core's DDPG
    mapping (``"continuous"``)."""
    if action == "discrete":
        return spaces.Discrete(FORMATION_COUNT)
    if action == "continuous":
        return spaces.Box(low=-1.0, high=1.0, shape=(3,), dtype=np.float32)
    raise ValueError(f"action must be 'discrete' or 'continuous', not {action!r}")
