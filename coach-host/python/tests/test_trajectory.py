"""A Python trajectory is the Rust environment's, bit for bit: the episode of
tests/tests/env_trajectory.rs played through gymnasium, against the digest both suites check
(tests/expected/env_trajectory.digest)."""

import gymnasium
import numpy as np
from conftest import REPO

import coach_rl  # noqa: F401  (registers CoachRL-v0)

FNV_OFFSET = 0xCBF29CE484222325
FNV_PRIME = 0x100000001B3
MASK = (1 << 64) - 1


def fnv1a(digest, data: bytes) -> int:
    for b in data:
        digest = ((digest ^ b) * FNV_PRIME) & MASK
    return digest


def f32_bytes(values) -> bytes:
    return np.asarray(values, dtype="<f4").tobytes()


def test_the_trajectory_of_seed_12345_matches_the_rust_digest():
    expected = (REPO / "tests" / "expected" / "env_trajectory.digest").read_text()
    env = gymnasium.make("CoachRL-v0", opponent="ball-coach", episode="half", half_secs=20.0, decision_frames=60)
    obs, _ = env.reset(seed=12345)
    digest = fnv1a(FNV_OFFSET, f32_bytes(obs))
    k, truncated = 0, False
    while not truncated:
        obs, reward, terminated, truncated, _ = env.step((7 * k + 3) % 27)
        digest = fnv1a(digest, f32_bytes(obs) + f32_bytes([reward]) + bytes([int(truncated)]))
        k += 1
    assert f"{digest:016x} {k} steps\n" == expected
