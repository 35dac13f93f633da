//! The DDQN learner: online and target networks, the Huber loss, checkpoints, and ε's schedule.

use super::*;
use crate::model::spec::Mapping;
use crate::train::selection::Best;

#[test]
fn the_online_network_picks_and_the_target_network_values() {
    let dev = &candle_core::Device::Cpu;
    let online_next = Tensor::new(&[[1.0f32, 5.0, 2.0], [9.0, 0.0, 1.0]], dev).unwrap();
    let target_next = Tensor::new(&[[10.0f32, 3.0, 20.0], [4.0, 8.0, 6.0]], dev).unwrap();
    let rewards = Tensor::new(&[1.0f32, -1.0], dev).unwrap();
    let dones = Tensor::new(&[0.0f32, 1.0], dev).unwrap();
    let y = double_dqn_targets(&online_next, &target_next, &rewards, &dones, 0.5).unwrap().to_vec1::<f32>().unwrap();
    // Row 0: the online net picks action 1, the target net values it 3: 1 + 0.5·3 (not 0.5·20).
    assert_eq!(y, vec![2.5, -1.0]);
}

#[test]
fn huber_is_quadratic_near_zero_and_linear_far_away() {
    let dev = &candle_core::Device::Cpu;
    let p = Tensor::new(&[0.5f32, 3.0], dev).unwrap();
    let t = Tensor::new(&[0.0f32, 0.0], dev).unwrap();
    let l = huber(&p, &t, 1.0).unwrap().to_scalar::<f32>().unwrap();
    assert!((l - (0.125 + 2.5) / 2.0).abs() < 1e-6, "{l}");
}

#[test]
fn a_corrupt_or_foreign_checkpoint_is_refused() {
    let dir = std::env::temp_dir().join(format!("coach-ckpt-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let config = DdqnConfig { hidden: vec![8], ..DdqnConfig::default() };
    let mut rng = Pcg64Mcg::seed_from_u64(1);
    let (online, target) = (q_network(&config, &mut rng).unwrap(), q_network(&config, &mut rng).unwrap());
    let path = dir.join("run.ckpt");
    let state = Checkpoint {
        algorithm: "ddqn".into(),
        config: config.clone(),
        episode: 4,
        total_steps: 9,
        gradient_steps: 2,
        selection: Selection {
            trials: vec![Trial { episode: 4, goal_difference: vec![("balanced".into(), 0.5)], score: 0.5 }],
            best: Some(Best { episode: 4, score: 0.5, network: online.to_spec(Mapping::QValues).unwrap() }),
        },
    };
    save_checkpoint(&path, &online, &target, &state).unwrap();
    let loaded = load_checkpoint(&path, &config, &online, &target).unwrap();
    assert_eq!((loaded.episode, &loaded.selection), (4, &state.selection), "trials and best network resume");
    let bigger = DdqnConfig { hidden: vec![16], ..config.clone() };
    let err = load_checkpoint(&path, &bigger, &online, &target).unwrap_err().to_string();
    assert!(err.contains("hidden layers"), "{err}");
    std::fs::write(path.with_extension("ckpt.safetensors"), b"not a safetensors file").unwrap();
    let err = format!("{:#}", load_checkpoint(&path, &config, &online, &target).unwrap_err());
    assert!(err.contains("checkpoint weights"), "{err}");
    std::fs::write(path.with_extension("ckpt.json"), b"{").unwrap();
    let err = format!("{:#}", load_checkpoint(&path, &config, &online, &target).unwrap_err());
    assert!(err.contains("not a coach-rl checkpoint"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn epsilon_follows_the_papers_schedule() {
    let c = DdqnConfig::default();
    assert!((epsilon(&c, 0) - 0.99).abs() < 1e-6);
    assert!((epsilon(&c, 30_000) - (0.01 + 0.98 / std::f32::consts::E)).abs() < 1e-5);
    assert!(epsilon(&c, 1_000_000) < 0.0101);
}
