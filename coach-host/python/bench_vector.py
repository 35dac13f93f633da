"""Steps a second of CoachRLVectorEnv from Python, against `coach bench sim`'s decisions a second.

    python bench_vector.py [--coach PATH] [--seconds S]

Each vector step is one decision of each sub-environment (60 simulated frames: physics, both
teams' coach loops and skills, the referee), so steps a second x num_envs is directly comparable
with `coach bench sim`'s frames a second / 60, the same work in a Rust loop on one core. Whole
matches (300 s halves), random discrete actions, against `balanced`, with ``copy=False`` (the
arrays handed back as they are; the default copies them, a few microseconds a step).
"""

import argparse
import json
import os
import subprocess
import time

import gymnasium
import numpy as np

import coach_rl  # noqa: F401


def measure(num_envs: int, threads: int, seconds: float) -> float:
    envs = gymnasium.make_vec(
        "CoachRL-v0", num_envs=num_envs, vectorization_mode="vector_entry_point", threads=threads, copy=False
    )
    envs.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(5):
        envs.step(rng.integers(0, 27, size=num_envs))
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        envs.step(rng.integers(0, 27, size=num_envs))
        steps += 1
    return steps * num_envs / (time.perf_counter() - start)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--coach", default=os.path.join(os.path.dirname(__file__), "../../target/release/coach"))
    parser.add_argument("--seconds", type=float, default=5.0)
    args = parser.parse_args()
    sim = json.loads(subprocess.run([args.coach, "bench", "sim", "--matches", "2", "--json"], check=True,
                                    capture_output=True, text=True).stdout)
    decisions = sim["frames_per_sec"] / 60
    print(f"coach bench sim: {sim['frames_per_sec']:.0f} frames/s on one core = {decisions:.0f} decisions/s")
    for threads in (1, 0):
        for n in (1, 2, 4, 8):
            sps = measure(n, threads, args.seconds)
            cores = "1 thread" if threads == 1 else f"{os.cpu_count()} threads"
            print(f"vector env, {n} envs, {cores}: {sps:.0f} env steps/s ({sps / decisions:.2f} x coach bench sim)")


if __name__ == "__main__":
    main()
