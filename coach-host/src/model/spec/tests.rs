//! Network specs: seeded random weights, a forward pass by hand, validation messages, and the
//! action mappings coach-core uses.

use super::*;

fn q_net(seed: u64) -> MlpSpec {
    MlpSpec::random(&[168, 16, 27], &standard_activations(2, Mapping::QValues), Mapping::QValues, seed).unwrap()
}

#[test]
fn random_is_seeded_and_valid() {
    let a = q_net(3);
    assert_eq!(a, q_net(3));
    assert_ne!(a, q_net(4));
    assert_eq!(a.dims(), vec![168, 16, 27]);
    assert_eq!(a.parameter_count(), 168 * 16 + 16 + 16 * 27 + 27);
    let limit = (6.0f32 / 168.0).sqrt();
    assert!(a.layers[0].weights.iter().all(|w| w.abs() <= limit));
    assert!(a.layers[0].weights.iter().any(|w| w.abs() > limit * 0.9), "uses the whole range");
}

#[test]
fn forward_matches_a_hand_computation() {
    let spec = MlpSpec {
        layers: vec![
            DenseLayer {
                in_dim: 2,
                out_dim: 2,
                weights: vec![1.0, -1.0, 0.5, 0.5],
                bias: vec![0.0, 1.0],
                activation: Activation::Relu,
            },
            DenseLayer {
                in_dim: 2,
                out_dim: 3,
                weights: vec![1.0, 0.0, 0.0, 1.0, 1.0, 1.0],
                bias: vec![0.0, 0.0, -10.0],
                activation: Activation::Tanh,
            },
        ],
        mapping: Mapping::Ddpg,
        obs_version: 1,
    };
    spec.validate().unwrap();
    let y = spec.forward(&[1.0, 3.0]);
    // Hidden: relu(1 − 3) = 0, relu(0.5 + 1.5 + 1) = 3.
    let expected = [0.0f32.tanh(), 3.0f32.tanh(), (3.0f32 - 10.0).tanh()];
    assert_eq!(y, expected);
    assert_eq!(spec.mapping.formation(&y), Ok(Formation::from_ddpg(expected)));
}

#[test]
fn validate_names_the_problem() {
    let mut s = q_net(0);
    s.layers[1].in_dim = 17;
    s.layers[1].weights.extend([0.0; 27]);
    assert_eq!(s.validate(), Err(SpecError::Chain { layer: 1, expected: 16, found: 17 }));
    assert_eq!(s.validate().unwrap_err().to_string(), "layer 1 takes 17 inputs but layer 0 gives 16");
    let mut s = q_net(0);
    s.layers[0].weights.pop();
    assert!(matches!(s.validate(), Err(SpecError::WeightCount { layer: 0, found: 2687, .. })));
    let mut s = q_net(0);
    s.layers[1].bias[3] = f32::NAN;
    assert_eq!(s.validate(), Err(SpecError::NotFinite { layer: 1 }));
    let mut s = q_net(0);
    s.mapping = Mapping::Ddpg;
    assert_eq!(s.validate().unwrap_err().to_string(), "a `ddpg` network needs 3 outputs, this one has 27");
    assert_eq!(MlpSpec { layers: vec![], ..q_net(0) }.validate(), Err(SpecError::NoLayers));
    assert!(MlpSpec::random(&[4, 27], &[], Mapping::QValues, 0).is_err());
}

#[test]
fn mappings_follow_coach_core() {
    let mut q = [0.0f32; 27];
    q[21] = 2.0;
    q[5] = f32::NAN;
    assert_eq!(Mapping::QValues.formation(&q), Ok(Formation::BALANCED));
    assert_eq!(Mapping::QValues.formation(&[f32::NAN; 27]), Err(PolicyError::NotFinite));
    assert!(Mapping::QValues.formation(&[0.0; 3]).is_err());
    for m in [Mapping::QValues, Mapping::Ddpg] {
        assert_eq!(Mapping::from(OutputMapping::from(m)), m);
        assert_eq!(m.output_count(), OutputMapping::from(m).outputs());
    }
    assert_eq!("ddpg".parse::<Mapping>(), Ok(Mapping::Ddpg));
    assert!("dqn".parse::<Mapping>().unwrap_err().to_string().contains("`dqn`"));
}
