"""``CoachRL-v0``: one coach-rl match as a gymnasium environment.

The learner chooses its team's formation once a decision interval (60 frames, one a second, by
default); its three robots then play the roles through coach-core's skills until the next
decision. The opponent is a team named as on the ``coach`` command line (``balanced``,
``offensive``, ``heavily-offensive``, ``ball-coach``, ``formation:GDA``, ``onnx:PATH.mlp``).
Matches end only by the clock, so an episode ends with ``truncated`` and never ``terminated``.
The learner plays yellow for even episode seeds and blue for odd ones. With ``vision_dropout``
each object (ball, robot) is missing from that fraction of the vision frames, in gaps of
``vision_gap_frames`` on average, and both teams bridge the gaps with coach-core's vision hold,
as ``coach play --vision-dropout`` does. With ``vision_latency_frames`` every frame reaches both
teams that many frames after it was taken, as ``coach play --vision-latency-frames`` plays, and
with ``vision_lead_ms`` both teams carry each frame's world that far forward before acting, as
``coach run --vision-lead-ms`` does.
"""

import copy
from typing import Any, Optional

import gymnasium

from . import _native
from .spaces import action_space, check_render_mode, native_action, observation_space


class CoachRLEnv(gymnasium.Env):
    """See the module docstring. ``info`` holds the step's goals for and against, penalties
    committed, frames played, the learner's colour and the reward by term."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 1}

    def __init__(
        self,
        opponent: str = "balanced",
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
        self._native = _native.Env(
            opponent,
            episode,
            action,
            half_secs,
            decision_frames,
            vision_dropout,
            vision_gap_frames,
            vision_latency_frames,
            vision_lead_ms,
        )
        self.observation_space = observation_space()
        self.action_space = action_space(action)
        self._action = action
        self.metadata = dict(self.metadata, render_fps=max(1, round(60 / decision_frames)))

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        super().reset(seed=seed)
        if seed is None and not hasattr(self, "_started"):
            seed = int(self.np_random.integers(0, 2**63))
        self._started = True
        obs = self._native.reset(seed)
        return obs, {"learner": self._native.learner()}

    def step(self, action: Any):
        obs, reward, truncated, info = self._native.step(native_action(self._action, action))
        return obs, float(reward), False, truncated, info

    def render(self):
        if self.render_mode == "rgb_array":
            return self._native.render()
        return None

    def score(self):
        """The score so far: (learner, opponent)."""
        return self._native.score()

    def copy(self) -> "CoachRLEnv":
        """An independent copy as it stands: the same match at the same frame, which steps on
        exactly as this one would, so a planner can try actions on copies. The gymnasium
        ``np_random`` generator is copied too."""
        twin = copy.copy(self)
        twin._native = self._native.copy()
        twin._np_random = copy.deepcopy(self._np_random)
        return twin
