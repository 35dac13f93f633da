"""The vector environment: sub-environment i is the single environment seeded seed + i, NEXT_STEP
autoreset, its arrays reused, and stepping released from the GIL."""

import threading
import time

import gymnasium
import numpy as np

import coach_rl  # noqa: F401


def single_trajectory(seed, actions, short):
    env = gymnasium.make("CoachRL-v0", **short)
    obs, _ = env.reset(seed=seed)
    out, done = [obs.copy()], False
    for a in actions:
        if done:
            obs, _ = env.reset()
            out.append(("reset", obs.copy()))
            done = False
            continue
        obs, reward, terminated, truncated, _ = env.step(a)
        out.append((obs.copy(), np.float32(reward), truncated))
        done = truncated
    return out


def test_sub_environment_i_is_the_single_environment_with_seed_plus_i_across_autoresets(short):
    n, seed, steps = 3, 40, 11
    rng = np.random.default_rng(0)
    actions = rng.integers(0, 27, size=(steps, n))
    envs = gymnasium.make_vec("CoachRL-v0", num_envs=n, vectorization_mode="vector_entry_point", **short)
    obs, _ = envs.reset(seed=seed)
    got = [[obs[i].copy()] for i in range(n)]
    for t in range(steps):
        obs, rew, term, trunc, _ = envs.step(actions[t])
        assert not term.any()
        for i in range(n):
            got[i].append((obs[i].copy(), rew[i], bool(trunc[i])))
    for i in range(n):
        want = single_trajectory(seed + i, actions[:, i], short)
        assert np.array_equal(got[i][0], want[0])
        resets = 0
        for g, w in zip(got[i][1:], want[1:]):
            if isinstance(w[0], str):
                resets += 1
                assert np.array_equal(g[0], w[1]), "NEXT_STEP: the step after the end is the next episode's reset"
                assert g[1] == 0.0 and g[2] is False
            else:
                assert np.array_equal(g[0], w[0]) and g[1] == w[1] and g[2] == w[2]
        assert resets == 2, "4-step halves: two autoresets in 11 steps"


def test_the_arrays_a_step_returns_are_reused_with_copy_false_and_copied_by_default(short):
    envs = gymnasium.make_vec(
        "CoachRL-v0", num_envs=2, vectorization_mode="vector_entry_point", copy=False, **short
    )
    envs.reset(seed=0)
    first = envs.step(np.zeros(2, dtype=np.int64))
    second = envs.step(np.ones(2, dtype=np.int64))
    for a, b in zip(first[:4], second[:4]):
        assert a is b
    copying = gymnasium.make_vec("CoachRL-v0", num_envs=2, vectorization_mode="vector_entry_point", **short)
    copying.reset(seed=0)
    a, b = copying.step(np.zeros(2, dtype=np.int64)), copying.step(np.zeros(2, dtype=np.int64))
    assert not np.shares_memory(a[0], b[0])


def test_two_vector_environments_step_in_parallel_from_two_threads():
    def make():
        envs = gymnasium.make_vec(
            "CoachRL-v0", num_envs=2, vectorization_mode="vector_entry_point", threads=1, half_secs=600.0
        )
        envs.reset(seed=1)
        return envs

    def run(envs, steps=200):
        for _ in range(steps):
            envs.step(np.zeros(2, dtype=np.int64))

    a, b = make(), make()
    # Serialised by the GIL, both would take 2x one at best; released, about 1x on two cores. A
    # noisy machine can slow one attempt, never make a serialised one pass, so take the best.
    ratios = []
    for _ in range(5):
        start = time.perf_counter()
        run(a)
        one = time.perf_counter() - start
        threads = [threading.Thread(target=run, args=(e,)) for e in (a, b)]
        start = time.perf_counter()
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        ratios.append((time.perf_counter() - start) / one)
        if ratios[-1] < 1.6:
            return
    assert False, f"two in parallel took {', '.join(f'{r:.2f}' for r in ratios)} x one, never under 1.6 x"


def test_continuous_actions_and_bad_shapes(short):
    envs = gymnasium.make_vec(
        "CoachRL-v0", num_envs=2, vectorization_mode="vector_entry_point", action="continuous", **short
    )
    envs.reset(seed=3)
    obs, *_ = envs.step(envs.action_space.sample())
    assert obs.shape == (2, coach_rl.OBS_DIM)
    try:
        envs.step(np.zeros((2, 3), dtype=np.float32) * np.nan)
    except ValueError as e:
        assert "finite" in str(e)
    else:
        raise AssertionError("NaN actions must be refused")
