"""Train a coach with Ray RLlib on CoachRL-v0's vector environment, and measure how many
environment steps a second the EnvRunners sample.

    python rllib_coach.py --algo ppo|dqn [--action continuous] --env-runners 2 --iterations 5 [--address auto] [--export model.onnx]

Each EnvRunner is a Ray actor holding one CoachRLVectorEnv (`--envs-per-runner` sub-environments
stepped in Rust, one thread each). With `--address auto` it joins the cluster `ray start` made (see
coach-host/python/README.md); without, it starts a local Ray. `--export` writes the trained
policy as coach-rl's ONNX (a chain of Gemm and Relu with coach's metadata), which
`coach play --yellow onnx:PATH` plays. PPO's and DQN's networks here are plain MLPs (no dueling, no
shared value layers) for that reason. DQN and discrete PPO export their action scores (mapping
`q`: the formation of the highest). Continuous PPO (`--action continuous`, three values through
coach-core's DDPG mapping) exports the mean of its Gaussian through a tanh (mapping `ddpg`);
RLlib clips the mean to [-1, 1] instead, so a mean within 0.015 of a role threshold (±0.34) can
map to the neighbouring role.
"""

import argparse
import json
import time

import numpy as np
import ray
from ray.rllib.algorithms.dqn import DQNConfig
from ray.rllib.algorithms.ppo import PPOConfig

import coach_rl


def config(args):
    # RLlib keeps each step's arrays in its episodes, so the vector env must hand out copies.
    env_config = {
        "opponent": args.opponent, "episode": "half", "half_secs": args.half_secs, "action": args.action,
        "threads": 1, "copy": True,
    }
    if args.algo == "ppo":
        c = PPOConfig().training(train_batch_size_per_learner=args.batch, minibatch_size=256, num_epochs=4, lr=3e-4)
        c = c.rl_module(model_config={"fcnet_hiddens": [128, 128], "fcnet_activation": "relu", "vf_share_layers": False})
    else:
        c = DQNConfig().training(
            train_batch_size_per_learner=256, dueling=False, double_q=True, n_step=1, lr=5e-4,
            replay_buffer_config={"type": "PrioritizedEpisodeReplayBuffer", "capacity": 100_000},
        )
        c = c.rl_module(model_config={"fcnet_hiddens": [128, 128], "fcnet_activation": "relu", "head_fcnet_hiddens": []})
    return (
        c.environment("coach_rl:CoachRL-v0", env_config=env_config)
        .env_runners(
            num_env_runners=args.env_runners,
            num_envs_per_env_runner=args.envs_per_runner,
            gym_env_vectorize_mode="vector_entry_point",
            num_cpus_per_env_runner=1,
        )
        .learners(num_learners=0)
    )


def linear_layers(module):
    """The Linear layers of the policy's network, in order, as (weight, bias) arrays."""
    import torch

    layers = [m for m in module.modules() if isinstance(m, torch.nn.Linear)]
    return [(l.weight.detach().cpu().numpy(), l.bias.detach().cpu().numpy()) for l in layers]


def export_onnx(algo, args, path):
    """The policy (PPO: the action logits; DQN: the Q-values) as coach-rl's ONNX MLP."""
    import onnx
    from onnx import TensorProto, helper, numpy_helper

    module = algo.get_module()
    if args.algo == "ppo":
        parts = [module.encoder.actor_encoder, module.pi]
    else:
        parts = [module.encoder, module.af]
    layers = [l for part in parts for l in linear_layers(part)]
    continuous = args.action == "continuous"
    if continuous:
        w, b = layers[-1]
        layers[-1] = (w[:3], b[:3])  # the Gaussian's means; the log-stds follow them
    nodes, inits, current = [], [], "obs"
    for i, (w, b) in enumerate(layers):
        inits += [numpy_helper.from_array(w.astype(np.float32), f"w{i}"), numpy_helper.from_array(b.astype(np.float32), f"b{i}")]
        out = "outputs" if i + 1 == len(layers) and not continuous else f"gemm{i}"
        nodes.append(helper.make_node("Gemm", [current, f"w{i}", f"b{i}"], [out], transB=1))
        current = out
        if i + 1 < len(layers):
            nodes.append(helper.make_node("Relu", [current], [f"relu{i}"]))
            current = f"relu{i}"
    if continuous:
        nodes.append(helper.make_node("Tanh", [current], ["outputs"]))
        current = "outputs"
    outputs = layers[-1][0].shape[0]
    graph = helper.make_graph(
        nodes, "coach", [helper.make_tensor_value_info("obs", TensorProto.FLOAT, [1, coach_rl.OBS_DIM])],
        [helper.make_tensor_value_info(current, TensorProto.FLOAT, [1, outputs])], inits,
    )
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)])
    model.ir_version = 8
    mapping = "ddpg" if continuous else "q"
    for key, value in (("coach.mapping", mapping), ("coach.obs_version", str(coach_rl.OBS_VERSION))):
        entry = model.metadata_props.add()
        entry.key, entry.value = key, value
    onnx.save(model, path)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--algo", choices=["ppo", "dqn"], default="ppo")
    p.add_argument("--action", choices=["discrete", "continuous"], default="discrete")
    p.add_argument("--env-runners", type=int, default=1)
    p.add_argument("--envs-per-runner", type=int, default=4)
    p.add_argument("--iterations", type=int, default=5)
    p.add_argument("--batch", type=int, default=4000)
    p.add_argument("--half-secs", type=float, default=60.0)
    p.add_argument("--opponent", default="balanced")
    p.add_argument("--address", default=None)
    p.add_argument("--export", default=None)
    args = p.parse_args()
    ray.init(address=args.address, include_dashboard=False)
    algo = config(args).build_algo()
    rows, sampled_before, start = [], 0, time.perf_counter()
    for it in range(args.iterations):
        t = time.perf_counter()
        result = algo.train()
        runners = result["env_runners"]
        sampled = runners["num_env_steps_sampled_lifetime"]
        ret = runners.get("episode_return_mean", float("nan"))
        sampling = result.get("timers", {}).get("env_runner_sampling_timer", float("nan"))
        rows.append({"iteration": it + 1, "env_steps": int(sampled - sampled_before),
                     "seconds": round(time.perf_counter() - t, 3), "sampling_seconds": round(float(sampling), 3),
                     "episode_return_mean": float(ret)})
        sampled_before = sampled
        print(json.dumps(rows[-1]), flush=True)
    later = rows[1:] or rows
    steps = sum(r["env_steps"] for r in later)
    total = steps / max(sum(r["seconds"] for r in later), 1e-9)
    # PPO samples, then learns; DQN's timer does not cover its sampling, so it gets no figure.
    sampled_for = sum(r["sampling_seconds"] for r in later)
    sampling = round(steps / sampled_for, 1) if args.algo == "ppo" and sampled_for > 0 else None
    print(json.dumps({"algo": args.algo, "action": args.action, "env_runners": args.env_runners, "envs_per_runner": args.envs_per_runner,
                      "env_steps_per_sec": round(total, 1), "env_steps_per_sampling_sec": sampling,
                      "note": "iterations after the first; the first includes start-up"}))
    if args.export:
        export_onnx(algo, args, args.export)
        print(f"exported {args.export}")
    algo.stop()
    ray.shutdown()


if __name__ == "__main__":
    main()
