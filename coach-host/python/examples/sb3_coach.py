"""Train a coach with Stable-Baselines3 on CoachRL-v0 and report its steps a second.

    python sb3_coach.py --algo dqn|ppo [--steps N] [--envs K] [--opponent balanced]

SB3 drives the gymnasium environment itself (its DummyVecEnv of K single environments, stepped
one after another in Python), so this measures coach-rl as SB3 users meet it; the Rust-side
vector environment is for RLlib and custom loops. Prints one JSON line: environment steps a second over
the run, learning included.
"""

import argparse
import json
import time

import gymnasium
from stable_baselines3 import DQN, PPO
from stable_baselines3.common.env_util import make_vec_env

import coach_rl  # noqa: F401


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--algo", choices=["dqn", "ppo"], default="dqn")
    p.add_argument("--steps", type=int, default=20_000)
    p.add_argument("--envs", type=int, default=4)
    p.add_argument("--opponent", default="balanced")
    p.add_argument("--half-secs", type=float, default=60.0)
    args = p.parse_args()
    kwargs = {"opponent": args.opponent, "episode": "half", "half_secs": args.half_secs}
    env = make_vec_env(lambda: gymnasium.make("CoachRL-v0", **kwargs), n_envs=args.envs, seed=0)
    if args.algo == "dqn":
        model = DQN("MlpPolicy", env, learning_starts=1000, train_freq=4, verbose=0, seed=0,
                    policy_kwargs={"net_arch": [128, 128]})
    else:
        model = PPO("MlpPolicy", env, n_steps=512, batch_size=256, verbose=0, seed=0,
                    policy_kwargs={"net_arch": [128, 128]})
    start = time.perf_counter()
    model.learn(total_timesteps=args.steps)
    seconds = time.perf_counter() - start
    print(json.dumps({"algo": args.algo, "envs": args.envs, "steps": args.steps,
                      "env_steps_per_sec": round(args.steps / seconds, 1)}))


if __name__ == "__main__":
    main()
