"""``CoachRLVectorEnv``: N coach-rl matches stepped together in Rust.

Made by ``gymnasium.make_vec("CoachRL-v0", num_envs=N, vectorization_mode="vector_entry_point")``.
Every step runs all sub-environments on the environment's own thread pool with the GIL
released, and writes into arrays allocated once. By default (``copy=True``, as gymnasium's own
vector environments) a step returns copies of them; with ``copy=False`` it returns the arrays
themselves, the same objects every step, overwritten by the next one: no copy, but whatever keeps
them (a replay buffer, RLlib's episodes) must copy them first. Autoreset is gymnasium's
NEXT_STEP. Sub-environment ``i`` of ``reset(seed=s)`` plays the episodes a single ``CoachRL-v0``
reset with ``s + i`` plays.
"""

from typing import Optional

import gymnasium
import numpy as np
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from . import _native
from .spaces import action_space, observation_space

TERMS = ("potential", "goals", "penalties", "faults", "role_changes")
EVENTS = ("goals_for", "goals_against", "penalties", "frames")


class CoachRLVectorEnv(gymnasium.vector.VectorEnv):
    """See the module docstring. ``infos`` holds, per sub-environment, the step's events
    (goals for and against, penalties, frames) and ``reward_terms`` by name."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(
        self,
        num_envs: int = 1,
        opponent: str = "balanced",
        episode: str = "match",
        action: str = "discrete",
        half_secs: float = 300.0,
        decision_frames: int = 60,
        threads: int = 0,
        copy: bool = True,
        render_mode: Optional[str] = None,
        vision_dropout: float = 0.0,
        vision_gap_frames: float = 3.0,
        vision_latency_frames: int = 0,
        vision_lead_ms: int = 0,
    ):
        if render_mode is not None:
            raise ValueError("the vector environment does not render; use CoachRL-v0 with render_mode='rgb_array'")
        self.num_envs = num_envs
        self._native = _native.VecEnv(
            num_envs,
            opponent,
            episode,
            action,
            half_secs,
            decision_frames,
            threads,
            vision_dropout,
            vision_gap_frames,
            vision_latency_frames,
            vision_lead_ms,
        )
        self.single_observation_space = observation_space()
        self.single_action_space = action_space(action)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self.render_mode = None
        self._continuous = action == "continuous"
        self._copy = copy
        n = num_envs
        self._obs = np.zeros((n, _native.OBS_DIM), dtype=np.float32)
        self._rewards = np.zeros(n, dtype=np.float32)
        self._terminated = np.zeros(n, dtype=np.bool_)
        self._truncated = np.zeros(n, dtype=np.bool_)
        self._events = np.zeros((n, len(EVENTS)), dtype=np.int32)
        self._terms = np.zeros((n, len(TERMS)), dtype=np.float32)

    @property
    def threads(self) -> int:
        """Worker threads stepping the sub-environments."""
        return self._native.threads

    def reset(self, *, seed=None, options: Optional[dict] = None):
        if isinstance(seed, (list, tuple)):
            if list(seed) != [seed[0] + i for i in range(self.num_envs)]:
                raise ValueError("sub-environment i takes seed + i: give one int, or [s, s + 1, ...]")
            seed = seed[0]
        if seed is not None:
            self._np_random, _ = gymnasium.utils.seeding.np_random(seed)
        self._native.reset(self._obs, None if seed is None else int(seed))
        self._terminated[:] = False
        self._truncated[:] = False
        return self._out(self._obs), {"learner": np.array(self._native.learners())}

    def step(self, actions):
        if self._continuous:
            actions = np.ascontiguousarray(actions, dtype=np.float32).reshape(self.num_envs, 3)
        else:
            actions = np.ascontiguousarray(actions, dtype=np.int64).reshape(self.num_envs)
        self._native.step(
            actions, self._obs, self._rewards, self._terminated, self._truncated, self._events, self._terms
        )
        infos = {name: self._events[:, k] for k, name in enumerate(EVENTS)}
        infos["reward_terms"] = {name: self._terms[:, k] for k, name in enumerate(TERMS)}
        return (
            self._out(self._obs),
            self._out(self._rewards),
            self._out(self._terminated),
            self._out(self._truncated),
            infos,
        )

    def _out(self, array: np.ndarray) -> np.ndarray:
        return array.copy() if self._copy else array
