"""Self-play as a PettingZoo ParallelEnv."""

import numpy as np
from pettingzoo.test import parallel_api_test

import coach_rl


def test_pettingzoo_parallel_api_test_passes():
    parallel_api_test(coach_rl.parallel_env(episode="half", half_secs=30.0), num_cycles=100)


def test_both_sides_see_the_same_goals_from_opposite_ends():
    env = coach_rl.parallel_env(episode="half", half_secs=20.0)
    obs, _ = env.reset(seed=4)
    assert not np.array_equal(obs["yellow"], obs["blue"])
    scored = {"yellow": 0, "blue": 0}
    conceded = {"yellow": 0, "blue": 0}
    while env.agents:
        actions = {"yellow": 26, "blue": 5}
        obs, rewards, terms, truncs, infos = env.step(actions)
        for a in ("yellow", "blue"):
            scored[a] += infos[a]["goals_for"]
            conceded[a] += infos[a]["goals_against"]
    assert scored["yellow"] == conceded["blue"] and scored["blue"] == conceded["yellow"]
    assert env.score() == (scored["yellow"], scored["blue"])
