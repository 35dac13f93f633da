"""Self-play as a PettingZoo ``ParallelEnv``: agents ``yellow`` and ``blue``, each choosing its
team's formation once a decision interval in the same match. Rewards are each team's own
coach-core reward terms. Episodes end by the clock: every agent is truncated at once, then the
agent list empties, as PettingZoo's parallel API expects.
"""

import functools
from typing import Optional

import numpy as np
from pettingzoo import ParallelEnv

from . import _native
from .spaces import action_space, check_render_mode, native_action, observation_space

AGENTS = ["yellow", "blue"]


class CoachRLParallelEnv(ParallelEnv):
    """See the module docstring."""

    metadata = {"name": "coach_rl_selfplay_v0", "render_modes": ["rgb_array"], "render_fps": 1}

    def __init__(
        self,
        episode: str = "match",
        action: str = "discrete",
        render_mode: Optional[str] = None,
        half_secs: float = 300.0,
        decision_frames: int = 60,
        vision_dropout: float = 0.0,
        vision_gap_frames: float = 3.0,
        vision_latency_frames: int = 0,
        vision_lead_ms: int = 0,
    ):
        check_render_mode(render_mode, self.metadata["render_modes"])
        self.render_mode = render_mode
        self._native = _native.SelfPlay(
            episode,
            action,
            half_secs,
            decision_frames,
            vision_dropout,
            vision_gap_frames,
            vision_latency_frames,
            vision_lead_ms,
        )
        self._action = action
        self.possible_agents = list(AGENTS)
        self.agents = []
        self._rng = np.random.default_rng()

    @functools.lru_cache(maxsize=None)
    def observation_space(self, agent):
        return observation_space()

    @functools.lru_cache(maxsize=None)
    def action_space(self, agent):
        return action_space(self._action)

    def reset(self, seed: Optional[int] = None, options: Optional[dict] = None):
        if seed is None and not hasattr(self, "_started"):
            seed = int(self._rng.integers(0, 2**63))
        self._started = True
        yellow, blue = self._native.reset(seed)
        self.agents = list(AGENTS)
        return {"yellow": yellow, "blue": blue}, {a: {} for a in AGENTS}

    def step(self, actions):
        if not self.agents:
            raise ValueError("the episode is over: call reset()")
        y, b = (native_action(self._action, actions[a]) for a in AGENTS)
        obs_y, obs_b, rew_y, rew_b, truncated, info_y, info_b = self._native.step(y, b)
        observations = {"yellow": obs_y, "blue": obs_b}
        rewards = {"yellow": float(rew_y), "blue": float(rew_b)}
        terminations = {a: False for a in AGENTS}
        truncations = {a: bool(truncated) for a in AGENTS}
        infos = {"yellow": info_y, "blue": info_b}
        if truncated:
            self.agents = []
        return observations, rewards, terminations, truncations, infos

    def render(self):
        if self.render_mode == "rgb_array":
            return self._native.render()
        return None

    def score(self):
        """The score so far: (yellow, blue)."""
        return self._native.score()
