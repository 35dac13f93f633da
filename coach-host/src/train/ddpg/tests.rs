//! The DDPG learner: exploration noise, its schedule, TD3's target smoothing, and checkpoints.

use super::*;

#[test]
fn ou_noise_is_time_correlated_with_the_stationary_spread() {
    let mut rng = Pcg64Mcg::seed_from_u64(9);
    let mut ou = OuNoise::new(0.15);
    let xs: Vec<f32> = (0..200_000).map(|_| ou.sample(0.3, &mut rng)[0]).collect();
    let mean = xs.iter().sum::<f32>() / xs.len() as f32;
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f32>() / xs.len() as f32;
    // Stationary variance of x ← (1 − θ)x + σε is σ² / (1 − (1 − θ)²).
    let expected = 0.09 / (1.0 - 0.85f32 * 0.85);
    assert!(mean.abs() < 0.05, "mean {mean}");
    assert!((var - expected).abs() / expected < 0.05, "variance {var}, expected {expected}");
    let lag1 = xs.windows(2).map(|w| (w[0] - mean) * (w[1] - mean)).sum::<f32>() / (xs.len() - 1) as f32 / var;
    assert!((lag1 - 0.85).abs() < 0.02, "lag-1 correlation {lag1}, expected 1 − θ");
    ou.reset();
    assert_eq!(ou.state, [0.0; ACTION_DIM]);
}

#[test]
fn sigma_anneals_linearly_when_asked() {
    let c = DdpgConfig { episodes: 100, ou_sigma: 0.3, ou_sigma_end: 0.1, ..DdpgConfig::default() };
    assert!((sigma_at(&c, 0) - 0.3).abs() < 1e-6);
    assert!((sigma_at(&c, 50) - 0.2).abs() < 1e-6);
    assert!((sigma_at(&DdpgConfig::default(), 500) - 0.3).abs() < 1e-6, "the paper keeps σ fixed");
    let longer = DdpgConfig { ou_sigma_episodes: Some(200), ..c.clone() };
    assert!((sigma_at(&longer, 50) - 0.25).abs() < 1e-6, "σ follows the schedule, not the run");
    assert!((sigma_at(&longer, 100) - 0.2).abs() < 1e-6);
    let held = DdpgConfig { ou_sigma_episodes: Some(50), ..c };
    assert!((sigma_at(&held, 80) - 0.1).abs() < 1e-6, "σ is held at its end after the schedule");
}

#[test]
fn a_run_shorter_than_its_noise_schedule_plays_the_longer_runs_first_episodes() {
    let dir = std::env::temp_dir().join(format!("coach-ddpg-schedule-{}", std::process::id()));
    let long = DdpgConfig { episodes: 4, envs: 1, ou_sigma: 0.3, ou_sigma_end: 0.1, ..short_config() };
    let short = DdpgConfig { episodes: 2, ou_sigma_episodes: Some(4), ..long.clone() };
    let log = |name: &str, config: &DdpgConfig| {
        short_run(&dir, name, config);
        let text = std::fs::read_to_string(dir.join(name).join("ddpg.train.jsonl")).unwrap();
        text.lines()
            .map(|l| {
                let mut v: serde_json::Value = serde_json::from_str(l).unwrap();
                v.as_object_mut().unwrap().remove("wall_seconds");
                v
            })
            .collect::<Vec<_>>()
    };
    let (long_log, short_log) = (log("long", &long), log("short", &short));
    assert_eq!(short_log.len(), 2);
    assert_eq!(short_log[..], long_log[..2], "the first episodes repeat line for line");
    let own_schedule = log("own", &DdpgConfig { ou_sigma_episodes: None, ..short.clone() });
    assert_ne!(own_schedule[1]["exploration"], short_log[1]["exploration"], "a 2-episode schedule anneals faster");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn target_smoothing_is_clipped_kept_in_range_and_reproducible() {
    let config = DdpgConfig { target_noise: 5.0, target_noise_clip: 0.5, ..DdpgConfig::default() };
    let row = [0.9f32, -0.9, 0.0];
    let actions = || Tensor::new(&[row; 200], &candle_core::Device::Cpu).unwrap();
    let draw = |seed| {
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        smoothed(actions(), &config, &mut rng).unwrap().to_vec2::<f32>().unwrap()
    };
    let noisy = draw(4);
    assert_eq!(noisy, draw(4), "the noise comes from the run's generator");
    assert_ne!(noisy, draw(5));
    for r in &noisy {
        for (x, a) in r.iter().zip(row) {
            assert!((-1.0..=1.0).contains(x), "{x} left the actor's range");
            assert!((x - a).abs() <= 0.5 + 1e-6, "{x} moved more than the clip from {a}");
        }
    }
    let at_clip = noisy.iter().filter(|r| (r[2].abs() - 0.5).abs() < 1e-6).count();
    assert!(at_clip > 150, "σ = 10 × the clip puts most samples on it, {at_clip} of 200 did");
}

#[test]
fn twin_critics_are_checkpointed_and_a_mismatched_checkpoint_is_refused() {
    let dir = std::env::temp_dir().join(format!("coach-ddpg-ckpt-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let twin = DdpgConfig { hidden: vec![8], twin_critics: true, ..DdpgConfig::default() };
    let saved = build_nets(&twin).unwrap();
    let path = dir.join("run.ckpt");
    let state = Checkpoint {
        algorithm: "ddpg".into(),
        config: twin.clone(),
        episode: 2,
        total_steps: 5,
        gradient_steps: 1,
        selection: Selection::default(),
    };
    save_checkpoint(&path, &saved, &state).unwrap();
    let other_seed = DdpgConfig { seed: 2, ..twin.clone() };
    let loaded = build_nets(&other_seed).unwrap();
    let second_critic = |n: &Nets| n.twin.as_ref().unwrap().0.forward_one(&[0.1; OBS_DIM + ACTION_DIM]).unwrap();
    assert_ne!(second_critic(&saved), second_critic(&loaded));
    assert_eq!(load_checkpoint(&path, &other_seed, &loaded).unwrap().episode, 2);
    assert_eq!(second_critic(&saved), second_critic(&loaded), "the second critic resumes too");
    let single = DdpgConfig { twin_critics: false, ..twin.clone() };
    let err = load_checkpoint(&path, &single, &build_nets(&single).unwrap()).unwrap_err().to_string();
    assert!(err.contains("twin_critics"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_run_without_a_twin_draws_the_papers_weights() {
    let paper = DdpgConfig { hidden: vec![8], ..DdpgConfig::default() };
    let td3 = DdpgConfig { twin_critics: true, ..paper.clone() };
    let (a, b) = (build_nets(&paper).unwrap(), build_nets(&td3).unwrap());
    let (obs, pair) = ([0.2; OBS_DIM], [0.2; OBS_DIM + ACTION_DIM]);
    assert_eq!(a.actor.forward_one(&obs).unwrap(), b.actor.forward_one(&obs).unwrap());
    assert_eq!(a.critic.forward_one(&pair).unwrap(), b.critic.forward_one(&pair).unwrap());
    assert_eq!(a.critic_target.forward_one(&pair).unwrap(), b.critic_target.forward_one(&pair).unwrap());
    assert!(a.twin.is_none() && b.twin.is_some());
}

/// Two ten-second halves with a tiny network: enough for a few gradient steps.
fn short_config() -> DdpgConfig {
    DdpgConfig {
        episodes: 2,
        hidden: vec![16],
        env: EnvConfig { half_secs: 10.0, ..EnvConfig::default() },
        batch_size: 8,
        learning_starts: 16,
        checkpoint_every: 0,
        ..DdpgConfig::default()
    }
}

/// Trains `config` under `dir/name`; the summary and the log's last line.
fn short_run(dir: &Path, name: &str, config: &DdpgConfig) -> (TrainSummary, serde_json::Value) {
    let paths = RunPaths::for_model(&dir.join(name).join("ddpg.onnx"));
    std::fs::create_dir_all(dir.join(name)).unwrap();
    let summary = train(config, &paths, None, &AtomicBool::new(false), &ProgressBar::hidden()).unwrap();
    let log = std::fs::read_to_string(&paths.log).unwrap();
    (summary, serde_json::from_str(log.lines().last().unwrap()).unwrap())
}

#[test]
fn a_td3_run_learns_and_is_reproducible() {
    let dir = std::env::temp_dir().join(format!("coach-td3-{}", std::process::id()));
    let config = DdpgConfig { twin_critics: true, policy_delay: 2, target_noise: 0.2, ..short_config() };
    let (first, last) = short_run(&dir, "a", &config);
    assert!(first.gradient_steps > 0, "{first:?}");
    assert!(last["actor_loss"].as_f64().unwrap() != 0.0, "the delayed actor still learns: {last}");
    let (critic, second) = (last["loss"].as_f64().unwrap(), last["second_critic_loss"].as_f64().unwrap());
    assert!(critic > 0.0 && second > 0.0 && critic != second, "both critics' losses are logged: {last}");
    assert_eq!(first.spec, short_run(&dir, "b", &config).0.spec, "target noise comes from the run's seed");
    let bad = DdpgConfig { policy_delay: 0, ..config.clone() };
    let paths = RunPaths::for_model(&dir.join("c.onnx"));
    let err = train(&bad, &paths, None, &AtomicBool::new(false), &ProgressBar::hidden()).unwrap_err();
    assert!(err.to_string().contains("policy_delay"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn snapping_moves_each_output_to_the_middle_of_its_role() {
    let row = [-0.95f32, -0.2, 0.34];
    assert_eq!(snapped_action(row), [-0.67, 0.0, 0.67]);
    assert_eq!(snapped_action([-0.34, 0.3399, f32::NAN]), [0.0, 0.0, 0.67]);
    for r in [Role::Attacker, Role::Defender, Role::Goalkeeper] {
        assert_eq!(snapped_action([r.ddpg_center(); ACTION_DIM]), [r.ddpg_center(); ACTION_DIM]);
    }
    let rows = [row, [0.9, -0.5, 0.0], [-0.33, 0.35, -1.0]];
    let batch = snapped(Tensor::new(&rows, &candle_core::Device::Cpu).unwrap()).unwrap();
    assert_eq!(batch.to_vec2::<f32>().unwrap(), rows.map(|r| snapped_action(r).to_vec()).to_vec());
    for r in rows {
        assert_eq!(Formation::from_ddpg(snapped_action(r)), Formation::from_ddpg(r), "{r:?} keeps its roles");
    }
}

#[test]
fn a_snapped_run_learns_from_the_roles_it_played() {
    let dir = std::env::temp_dir().join(format!("coach-ddpg-snap-{}", std::process::id()));
    let snap = DdpgConfig { snap_actions: true, ..short_config() };
    let (snapped_run, last) = short_run(&dir, "snap", &snap);
    assert!(snapped_run.gradient_steps > 0 && last["loss"].as_f64().unwrap() > 0.0, "{last}");
    let (plain_run, plain_last) = short_run(&dir, "plain", &short_config());
    assert_eq!(snapped_run.total_steps, plain_run.total_steps, "matches of the same length");
    assert_ne!(snapped_run.spec, plain_run.spec, "the critic learned from other actions");
    assert_ne!(last["loss"], plain_last["loss"]);
    assert_eq!(snapped_run.spec, short_run(&dir, "again", &snap).0.spec, "a snapped run is reproducible");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_per_robot_critic_run_learns_resumes_its_critic_and_is_reproducible() {
    let dir = std::env::temp_dir().join(format!("coach-ddpg-per-robot-{}", std::process::id()));
    let per_robot = DdpgConfig { critic: CriticKind::PerRobot, snap_actions: true, ..short_config() };
    let (run, last) = short_run(&dir, "per-robot", &per_robot);
    assert!(run.gradient_steps > 0 && last["loss"].as_f64().unwrap() > 0.0, "{last}");
    assert!(last["actor_loss"].as_f64().unwrap() != 0.0, "the actor learns through the role values: {last}");
    assert_ne!(run.spec, short_run(&dir, "snapped", &DdpgConfig { snap_actions: true, ..short_config() }).0.spec);
    assert_eq!(run.spec, short_run(&dir, "again", &per_robot).0.spec, "a per-robot run is reproducible");
    let paths = RunPaths::for_model(&dir.join("per-robot").join("ddpg.onnx"));
    let joint = DdpgConfig { snap_actions: true, ..short_config() };
    let err = load_checkpoint(&paths.checkpoint, &joint, &build_nets(&joint).unwrap()).unwrap_err().to_string();
    assert!(err.contains("critic differs"), "{err}");
    let resumed = build_nets(&per_robot).unwrap();
    assert_eq!(load_checkpoint(&paths.checkpoint, &per_robot, &resumed).unwrap().episode, 2);
    std::fs::remove_dir_all(&dir).ok();
}
