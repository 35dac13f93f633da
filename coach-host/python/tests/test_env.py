"""CoachRL-v0 as gymnasium sees it: its own checker, determinism, the spaces and bad input."""

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import coach_rl


def test_gymnasium_check_env_passes_for_both_action_kinds(short):
    for action in ("discrete", "continuous"):
        env = gymnasium.make("CoachRL-v0", action=action, render_mode="rgb_array", **short)
        check_env(env.unwrapped, skip_render_check=False)


def test_a_seeded_reset_replays_the_same_episode(short):
    env = gymnasium.make("CoachRL-v0", **short)

    def play(seed):
        obs, _ = env.reset(seed=seed)
        out = [obs.copy()]
        for k in range(3):
            obs, reward, terminated, truncated, info = env.step(k)
            out += [obs.copy(), np.float32(reward)]
        return out

    a, b = play(5), play(5)
    assert all(np.array_equal(x, y) for x, y in zip(a, b))
    assert not np.array_equal(play(6)[1], a[1])


def test_steps_carry_the_info_the_issue_names(short):
    env = gymnasium.make("CoachRL-v0", opponent="ball-coach", **short)
    obs, info = env.reset(seed=2)
    assert obs.shape == (coach_rl.OBS_DIM,) and obs.dtype == np.float32
    assert info["learner"] == "yellow"
    total, truncated, steps = 0.0, False, 0
    while not truncated:
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert terminated is False
        assert set(info) >= {"goals_for", "goals_against", "penalties", "frames", "reward_terms"}
        assert abs(sum(info["reward_terms"].values()) - reward) < 1e-4
        total += reward
        steps += 1
    assert steps == 4, "one decision a second in a 4 s half"
    assert env.unwrapped.score()[0] >= 0


def test_render_draws_the_field():
    env = gymnasium.make("CoachRL-v0", render_mode="rgb_array")
    env.reset(seed=1)
    img = env.render()
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3 and img.shape[1] == 480
    assert len(np.unique(img.reshape(-1, 3), axis=0)) >= 5, "field, lines, goals, both teams and the ball"


def test_bad_input_raises_value_error_not_a_crash(short):
    with pytest.raises(ValueError, match="opponent|unknown|team"):
        gymnasium.make("CoachRL-v0", opponent="nobody")
    with pytest.raises(ValueError, match="episode"):
        gymnasium.make("CoachRL-v0", episode="forever")
    with pytest.raises(ValueError, match="mlp"):
        gymnasium.make("CoachRL-v0", opponent="onnx:models/ddpg.onnx")
    env = gymnasium.make("CoachRL-v0", **short)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="0..27"):
        env.step(27)
    cont = gymnasium.make("CoachRL-v0", action="continuous", **short)
    cont.reset(seed=0)
    with pytest.raises(ValueError, match="finite"):
        cont.step(np.array([np.nan, 0.0, 0.0], dtype=np.float32))


def _three_steps_against_ball_coach(short, **vision):
    """The observations of a short episode's first three decisions against ball-coach."""
    env = gymnasium.make("CoachRL-v0", opponent="ball-coach", **short, **vision)
    obs, _ = env.reset(seed=3)
    out = [obs.copy()]
    for k in range(3):
        obs, reward, terminated, truncated, info = env.step(k)
        out.append(obs.copy())
    return np.stack(out)


def test_vision_dropout_changes_the_episode_and_an_unreachable_one_is_refused(short):
    def play(**vision):
        return _three_steps_against_ball_coach(short, **vision)

    gaps = play(vision_dropout=0.3, vision_gap_frames=5)
    assert np.array_equal(play(vision_dropout=0.3, vision_gap_frames=5), gaps)
    assert not np.array_equal(play(), gaps), "the teams see stand-ins where objects are missing"
    assert np.array_equal(play(vision_dropout=0.0), play())
    with pytest.raises(ValueError, match="outside 0..=0.9"):
        gymnasium.make("CoachRL-v0", vision_dropout=0.95)
    with pytest.raises(ValueError, match="cannot be reached"):
        coach_rl.CoachRLVectorEnv(num_envs=2, vision_dropout=0.8, vision_gap_frames=2)
    with pytest.raises(ValueError, match="at least 1 frame"):
        coach_rl.parallel_env(vision_dropout=0.1, vision_gap_frames=0.5)


def test_vision_latency_changes_the_episode_and_too_long_a_one_is_refused(short):
    def play(**vision):
        return _three_steps_against_ball_coach(short, **vision)

    late = play(vision_latency_frames=3)
    assert np.array_equal(play(vision_latency_frames=3), late)
    assert not np.array_equal(play(), late), "the teams play on frames taken 3 frames before"
    assert np.array_equal(play(vision_latency_frames=0), play())
    with pytest.raises(ValueError, match="longest latency, 60 frames"):
        gymnasium.make("CoachRL-v0", vision_latency_frames=61)
    with pytest.raises(ValueError, match="longest latency"):
        coach_rl.CoachRLVectorEnv(num_envs=2, vision_latency_frames=100)
    with pytest.raises(ValueError, match="longest latency"):
        coach_rl.parallel_env(vision_latency_frames=61)
    with pytest.raises(OverflowError):
        gymnasium.make("CoachRL-v0", vision_latency_frames=-1)


def test_a_vision_lead_changes_the_late_episode_and_too_long_a_one_is_refused(short):
    def play(**vision):
        return _three_steps_against_ball_coach(short, vision_latency_frames=3, **vision)

    led = play(vision_lead_ms=50)
    assert np.array_equal(play(vision_lead_ms=50), led)
    assert not np.array_equal(play(), led), "both teams act on the world carried 50 ms forward"
    with pytest.raises(ValueError, match="longest lead"):
        gymnasium.make("CoachRL-v0", vision_lead_ms=201)
    with pytest.raises(ValueError, match="longest lead"):
        coach_rl.parallel_env(vision_lead_ms=1000)


def test_a_shipped_compiled_model_plays_as_the_opponent(short):
    from conftest import REPO

    blob = REPO / "models" / "ddpg.mlp"
    env = gymnasium.make("CoachRL-v0", opponent=f"onnx:{blob}", **short)
    env.reset(seed=0)
    env.step(0)


def test_a_copy_steps_on_as_the_original_and_apart_from_it():
    env = coach_rl.CoachRLEnv(opponent="ball-coach", episode="half", half_secs=10.0)
    env.reset(seed=3)
    for k in range(2):
        env.step(k)
    twin, spare = env.copy(), env.copy()
    played = [env.step(k) for k in (5, 9, 13)]
    for k, (obs, reward, _, truncated, _) in zip((5, 9, 13), played):
        twin_obs, twin_reward, _, twin_truncated, _ = twin.step(k)
        assert np.array_equal(obs, twin_obs) and reward == twin_reward and truncated == twin_truncated
    assert env.score() == twin.score()
    for _ in range(3):
        twin.step(26)
    spare_obs, *_ = spare.step(5)
    assert np.array_equal(spare_obs, played[0][0]), "stepping one copy leaves the others alone"
    assert not np.array_equal(twin.step(0)[0], env.step(0)[0]), "the copies played on differently"
