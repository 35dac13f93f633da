//! The training environment: its decision interval, whole matches, each reward term, the
//! reset/step contract, determinism and parallel environments.

use super::*;
use coach_core::field::Vec2;
use coach_core::observation::OBS_DIM;

fn short() -> EnvConfig {
    EnvConfig { half_secs: 20.0, episode: EpisodeLength::Half, ..EnvConfig::default() }
}

#[test]
fn only_the_deployed_decision_interval_can_be_trained() {
    assert!(EnvConfig::default().check_deployable().is_ok());
    let err = EnvConfig { decision_frames: 30, ..EnvConfig::default() }.check_deployable().unwrap_err();
    assert!(err.contains("decide every 60 frames"), "{err}");
}

/// The default config with `field` set to `value` as a config file would give it; checks that
/// the default config does not write the field at all (so configs without it read as before).
fn config_with(field: &str, value: serde_json::Value) -> EnvConfig {
    let mut text = serde_json::to_value(EnvConfig::default()).unwrap();
    assert!(text.get(field).is_none(), "a config without {field} is written as before");
    text[field] = value;
    serde_json::from_value(text).unwrap()
}

/// The observations of the learner's first `steps` decisions in a 2 × 5 s match against
/// ball-coach.
fn first_observations(config: &EnvConfig, steps: usize) -> Vec<Observation> {
    let (mut env, _) = CoachEnv::new(EnvConfig { half_secs: 5.0, ..config.clone() }, 3, &TeamSpec::BallCoach);
    (0..steps).map(|_| env.step(Formation::OFFENSIVE).obs).collect()
}

#[test]
fn vision_dropout_is_optional_in_a_config_checked_and_played() {
    let config = config_with("vision_dropout", serde_json::json!({ "fraction": 0.1 }));
    assert_eq!(config.vision_dropout, Dropout { fraction: 0.1, ..Dropout::OFF });
    assert!(config.check_deployable().is_ok());
    let bad = EnvConfig { vision_dropout: Dropout { fraction: 0.9, mean_gap_frames: 1.0 }, ..EnvConfig::default() };
    assert!(bad.check_deployable().unwrap_err().contains("cannot be reached"));
    let plain = first_observations(&EnvConfig::default(), 5);
    assert_ne!(first_observations(&config, 5), plain, "the learner sees the gaps' stand-ins");
}

#[test]
fn vision_latency_is_optional_in_a_config_checked_and_played() {
    let config = config_with("vision_latency_frames", serde_json::json!(2));
    assert_eq!(config.vision_latency_frames, 2);
    assert!(config.check_deployable().is_ok());
    assert_eq!(config.match_and_coach(4).0.vision_latency_frames, 2);
    let bad = EnvConfig { vision_latency_frames: 61, ..EnvConfig::default() };
    assert!(bad.check_deployable().unwrap_err().contains("longest latency, 60 frames"));
    let plain = first_observations(&EnvConfig::default(), 3);
    assert_ne!(first_observations(&config, 3), plain, "the learner sees late frames");
}

#[test]
fn a_vision_lead_is_optional_in_a_config_checked_and_played_by_both_teams() {
    let config = EnvConfig { vision_latency_frames: 2, ..config_with("vision_lead_us", serde_json::json!(33_000)) };
    assert!(config.check_deployable().is_ok());
    assert_eq!(config.match_and_coach(4).0.vision_lead_us, [33_000; 2]);
    let bad = EnvConfig { vision_lead_us: 200_001, ..EnvConfig::default() };
    let refusal = bad.check_deployable().unwrap_err();
    assert!(refusal.contains("a vision lead of 200.001 ms is more than the longest lead, 200 ms"), "{refusal}");
    let (mut env, _) = CoachEnv::new(EnvConfig { half_secs: 5.0, ..config.clone() }, 3, &TeamSpec::BallCoach);
    env.step(Formation::OFFENSIVE);
    assert_eq!(env.learner_coach().config().vision_lead_us, 33_000, "the learner leads too");
    let late = EnvConfig { vision_lead_us: 0, ..config.clone() };
    assert_ne!(first_observations(&config, 3), first_observations(&late, 3), "the teams act on the world led forward");
}

#[test]
fn a_whole_match_changes_sides_and_starts_the_learner_over_at_half_time() {
    let config = EnvConfig { half_secs: 10.0, ..EnvConfig::default() };
    assert_eq!(config.episode, EpisodeLength::Match, "whole matches by default");
    let (mut env, _) = CoachEnv::new(config, 6, &TeamSpec::BallCoach);
    let side = env.game().referee().side(env.learner());
    let mut steps = Vec::new();
    loop {
        let expected = *env.observation();
        let s = env.step(Formation::OFFENSIVE);
        let crate::team::TeamPolicy::Imposed(p) = env.learner_coach().policy() else { unreachable!() };
        assert_eq!(p.last_observation, Some(expected), "a step's observation is what its decision saw");
        steps.push((s.info.frames, env.game().referee().half()));
        if s.truncated {
            break;
        }
        assert!(steps.len() < 100, "a 2 × 10 s match must end");
    }
    assert!(env.game().finished());
    assert_ne!(env.game().referee().side(env.learner()), side, "sides changed at half time");
    assert_eq!(env.learner_coach().stats().decisions, steps.len() as u64, "one decision a step");
    let half_time = steps.iter().position(|(_, half)| *half >= 2).expect("a second half");
    for (i, (frames, _)) in steps.iter().enumerate() {
        assert!(*frames >= 1 && *frames <= 60, "{steps:?}");
        if i != half_time && i + 1 != steps.len() {
            assert_eq!(*frames, 60, "only the step cut by half time and the last may be short: {steps:?}");
        }
    }
    assert!(steps.iter().map(|(f, _)| f).sum::<u32>() >= 1200, "both halves of play: {steps:?}");
}

#[test]
fn a_decision_that_changes_roles_is_charged_when_the_weight_asks() {
    let reward = RewardWeights { role_change: -0.01, ..RewardWeights::default() };
    let (mut env, _) = CoachEnv::new(EnvConfig { reward, ..short() }, 2, &TeamSpec::Fixed(Formation::BALANCED));
    let first = env.step(Formation::HEAVILY_OFFENSIVE);
    assert!((first.info.terms.role_changes + 0.02).abs() < 1e-6, "GDA → AAA changes two robots: {first:?}");
    let same = env.step(Formation::HEAVILY_OFFENSIVE);
    assert_eq!(same.info.terms.role_changes, 0.0);
    let (mut paper, _) = CoachEnv::new(short(), 2, &TeamSpec::Fixed(Formation::BALANCED));
    assert_eq!(paper.step(Formation::HEAVILY_OFFENSIVE).info.terms.role_changes, 0.0, "off by default");
}

#[test]
fn reset_and_step_follow_the_contract() {
    let (mut env, obs) = CoachEnv::new(short(), 2, &TeamSpec::Fixed(Formation::BALANCED));
    assert_eq!(obs.len(), OBS_DIM);
    assert!(obs.iter().all(|v| v.is_finite()));
    let mut steps = 0;
    let mut frames = 0;
    loop {
        let s = env.step(Formation::HEAVILY_OFFENSIVE);
        steps += 1;
        frames += s.info.frames;
        assert!(s.reward.is_finite());
        assert!((s.reward - s.info.terms.total()).abs() < 1e-4);
        if s.truncated {
            break;
        }
        assert_eq!(s.info.frames, 60);
        assert!(steps < 100, "a 20 s half must end");
    }
    assert_eq!(steps, 20, "a 20 s half is twenty one-second decisions");
    assert_eq!(frames, 1200);
    let again = env.reset(2, &TeamSpec::Fixed(Formation::BALANCED));
    assert_eq!(again, obs, "the same seed starts the same way");
}

#[test]
fn a_seeded_episode_is_deterministic() {
    let run = || {
        let (mut env, _) = CoachEnv::new(short(), 5, &TeamSpec::Fixed(Formation::OFFENSIVE));
        let mut trace = Vec::new();
        for i in 0..10u8 {
            let s = env.step(Formation::from_index(i * 2).unwrap());
            trace.push((s.reward.to_bits(), s.obs.iter().map(|v| v.to_bits()).collect::<Vec<_>>()));
        }
        trace
    };
    assert_eq!(run(), run());
}

fn balanced_env() -> CoachEnv {
    CoachEnv::new(short(), 4, &TeamSpec::Fixed(Formation::BALANCED)).0
}

#[test]
fn a_goal_scored_is_worth_a_hundred() {
    let mut env = balanced_env();
    assert_eq!(env.learner(), TeamColor::Yellow, "yellow defends -x in the first half");
    env.arrange(|p| p.place_ball(Vec2::new(0.74, 0.0), Vec2::new(1.5, 0.0)));
    let s = env.step(Formation::HEAVILY_OFFENSIVE);
    assert_eq!((s.info.goals_for, s.info.goals_against), (1, 0));
    assert_eq!(s.info.terms.goals, 100.0);
}

#[test]
fn a_goal_conceded_costs_a_hundred() {
    let mut env = balanced_env();
    env.arrange(|p| p.place_ball(Vec2::new(-0.74, 0.0), Vec2::new(-1.5, 0.0)));
    let s = env.step(Formation::HEAVILY_OFFENSIVE);
    assert_eq!(s.info.goals_against, 1);
    assert_eq!(s.info.terms.goals, -100.0);
}

#[test]
fn a_penalty_committed_costs_thirty_five() {
    let mut env = balanced_env();
    env.arrange(|p| {
        // Two robots in the area with the ball, which then leaves it: VSSReferee's call.
        p.place_ball(Vec2::new(-0.66, 0.0), Vec2::new(1.0, 0.0));
        p.place_robot(0, Vec2::new(-0.71, 0.12), 0.0);
        p.place_robot(1, Vec2::new(-0.66, -0.14), 0.0);
    });
    let s = env.step("GGD".parse().unwrap());
    assert!(s.info.penalties >= 1, "{:?}", s.info);
    assert_eq!(s.info.terms.penalties, -35.0 * f32::from(s.info.penalties));
}

#[test]
fn moving_the_ball_toward_the_opponent_goal_is_rewarded() {
    let mut env = balanced_env();
    env.arrange(|p| {
        for i in 0..6 {
            p.place_robot(i, Vec2::new(-0.5 + 0.2 * i as f32, -0.6), 0.0);
        }
        p.place_ball(Vec2::new(-0.2, 0.3), Vec2::new(0.8, 0.0));
    });
    let s = env.step("DDD".parse().unwrap());
    assert!(s.info.terms.potential > 0.0, "{:?}", s.info.terms);
    assert_eq!(s.info.goals_for + s.info.goals_against, 0);
}

#[test]
fn parallel_environments_match_sequential_ones() {
    let config = short();
    let opponents = [TeamSpec::Fixed(Formation::BALANCED), TeamSpec::Fixed(Formation::HEAVILY_OFFENSIVE)];
    let (mut vec_env, _) = VecEnv::new(&config, &[10, 11], &opponents);
    let par = vec_env.step(&[Formation::BALANCED, Formation::OFFENSIVE]);
    let (mut a, _) = CoachEnv::new(config.clone(), 10, &opponents[0]);
    let (mut b, _) = CoachEnv::new(config, 11, &opponents[1]);
    assert_eq!(par[0].obs, a.step(Formation::BALANCED).obs);
    assert_eq!(par[1].obs, b.step(Formation::OFFENSIVE).obs);
    assert_eq!(vec_env.envs()[1].learner(), TeamColor::Blue);
}
