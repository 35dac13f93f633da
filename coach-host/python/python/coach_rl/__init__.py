"""coach-rl from Python: the VSSS coach-training environment of coach-rl's Rust core.

``import coach_rl`` registers ``CoachRL-v0`` with gymnasium::

    env = gymnasium.make("CoachRL-v0", opponent="balanced", episode="match", action="discrete")
    envs = gymnasium.make_vec("CoachRL-v0", num_envs=8, vectorization_mode="vector_entry_point")

and offers self-play as a PettingZoo ``ParallelEnv`` (:func:`parallel_env`, needs pettingzoo).
Every step is coach-host's training environment, the one the Rust trainers use: the same seed and
actions give the same trajectory, bit for bit.
"""

import gymnasium

from . import _native
from ._native import EPISODE_SEED_STRIDE, FORMATION_COUNT, FORMATIONS, OBS_DIM, OBS_VERSION
from .env import CoachRLEnv
from .vector import CoachRLVectorEnv

__all__ = [
    "CoachRLEnv",
    "CoachRLVectorEnv",
    "parallel_env",
    "OBS_DIM",
    "OBS_VERSION",
    "FORMATION_COUNT",
    "FORMATIONS",
    "EPISODE_SEED_STRIDE",
]


def parallel_env(**kwargs):
    """Self-play, yellow's coach against blue's, as a PettingZoo ``ParallelEnv``."""
    from .parallel import CoachRLParallelEnv

    return CoachRLParallelEnv(**kwargs)


if "CoachRL-v0" not in gymnasium.registry:
    gymnasium.register(
        id="CoachRL-v0",
        entry_point="coach_rl.env:CoachRLEnv",
        vector_entry_point="coach_rl.vector:CoachRLVectorEnv",
    )
