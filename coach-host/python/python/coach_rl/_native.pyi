"""Type stubs of the Rust extension module (coach-host/python/src)."""

from typing import Optional

import numpy as np
import numpy.typing as npt

OBS_DIM: int
OBS_VERSION: int
FORMATION_COUNT: int
EPISODE_SEED_STRIDE: int
FORMATIONS: list[str]

Info = dict[str, object]

class Env:
    def __init__(
        self,
        opponent: str = "balanced",
        episode: str = "match",
        action: str = "discrete",
        half_secs: float = 300.0,
        decision_frames: int = 60,
        vision_dropout: float = 0.0,
        vision_gap_frames: float = 3.0,
        vision_latency_frames: int = 0,
        vision_lead_ms: int = 0,
    ) -> None: ...
    def reset(self, seed: Optional[int] = None) -> npt.NDArray[np.float32]: ...
    def step(self, action: int | npt.NDArray[np.float32]) -> tuple[npt.NDArray[np.float32], float, bool, Info]: ...
    def copy(self) -> "Env": ...
    def learner(self) -> str: ...
    def score(self) -> tuple[int, int]: ...
    def render(self, width: int = 480) -> npt.NDArray[np.uint8]: ...

class VecEnv:
    num_envs: int
    threads: int
    def __init__(
        self,
        num_envs: int,
        opponent: str = "balanced",
        episode: str = "match",
        action: str = "discrete",
        half_secs: float = 300.0,
        decision_frames: int = 60,
        threads: int = 0,
        vision_dropout: float = 0.0,
        vision_gap_frames: float = 3.0,
        vision_latency_frames: int = 0,
        vision_lead_ms: int = 0,
    ) -> None: ...
    def reset(self, obs: npt.NDArray[np.float32], seed: Optional[int] = None) -> None: ...
    def step(
        self,
        actions: npt.NDArray[np.int64] | npt.NDArray[np.float32],
        obs: npt.NDArray[np.float32],
        rewards: npt.NDArray[np.float32],
        terminated: npt.NDArray[np.bool_],
        truncated: npt.NDArray[np.bool_],
        events: npt.NDArray[np.int32],
        terms: npt.NDArray[np.float32],
    ) -> None: ...
    def learners(self) -> list[str]: ...

class SelfPlay:
    def __init__(
        self,
        episode: str = "match",
        action: str = "discrete",
        half_secs: float = 300.0,
        decision_frames: int = 60,
        vision_dropout: float = 0.0,
        vision_gap_frames: float = 3.0,
        vision_latency_frames: int = 0,
        vision_lead_ms: int = 0,
    ) -> None: ...
    def reset(self, seed: Optional[int] = None) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float32]]: ...
    def step(
        self, yellow: int | npt.NDArray[np.float32], blue: int | npt.NDArray[np.float32]
    ) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float32], float, float, bool, Info, Info]: ...
    def score(self) -> tuple[int, int]: ...
    def render(self, width: int = 480) -> npt.NDArray[np.uint8]: ...
