//! Tests of the blob format and the evaluator.

extern crate std;

use super::blob::layout;
use super::*;
use crate::formation::Formation;
use crate::observation::OBS_VERSION;
use crate::policy::OutputMapping;
use proptest::prelude::*;
use std::vec;
use std::vec::Vec;

/// Deterministic weights in [−1, 1).
fn weights_for(dims: &[u32], seed: u32) -> Vec<f32> {
    let mut state = seed.wrapping_mul(2_654_435_761).wrapping_add(1);
    let count = layout(dims).unwrap().weight_count;
    (0..count)
        .map(|_| {
            state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (state >> 8) as f32 / (1u32 << 23) as f32 - 1.0
        })
        .collect()
}

fn blob_for(obs_version: u32, mapping: OutputMapping, dims: &[u32], acts: &[Activation], w: &[f32]) -> Vec<u8> {
    let mut blob = vec![0; blob_len(dims).unwrap()];
    let n = write_blob(&mut blob, obs_version, mapping, dims, acts, w).unwrap();
    assert_eq!(n, blob.len());
    blob
}

fn small_blob() -> Vec<u8> {
    let dims = [5, 4, 3];
    blob_for(7, OutputMapping::Ddpg, &dims, &[Activation::Relu, Activation::Tanh], &weights_for(&dims, 1))
}

fn reference_forward(dims: &[u32], acts: &[Activation], w: &[f32], input: &[f32]) -> Vec<f32> {
    let mut x = input.to_vec();
    let mut at = 0;
    for (k, act) in acts.iter().enumerate() {
        let (n_in, n_out) = (dims[k] as usize, dims[k + 1] as usize);
        let mut y = vec![0.0f32; n_out];
        for o in 0..n_out {
            let mut sum = 0.0;
            for i in 0..n_in {
                sum += w[at + o * n_in + i] * x[i];
            }
            y[o] = sum + w[at + n_in * n_out + o];
        }
        at += n_in * n_out + n_out;
        for v in y.iter_mut() {
            *v = match act {
                Activation::Identity => *v,
                Activation::Relu => v.max(0.0),
                Activation::Tanh => libm::tanhf(*v),
            };
        }
        x = y;
    }
    x
}

fn recrc(blob: &mut [u8]) {
    let n = blob.len() - 4;
    let crc = CRC32.checksum(&blob[..n]);
    blob[n..].copy_from_slice(&crc.to_le_bytes());
}

#[test]
fn the_layout_is_as_documented() {
    let blob = small_blob();
    assert_eq!(&blob[..8], b"CRMLP\0\0\x01");
    assert_eq!(&blob[8..20], &[1, 0, 0, 0, 7, 0, 0, 0, 1, 2, 0, 0]);
    assert_eq!(&blob[20..32], &[5, 0, 0, 0, 4, 0, 0, 0, 3, 0, 0, 0]);
    assert_eq!(&blob[32..36], &[1, 2, 0, 0]);
    let w = weights_for(&[5, 4, 3], 1);
    assert_eq!(w.len(), 4 * 6 + 3 * 5);
    assert_eq!(&blob[36..40], &w[0].to_le_bytes());
    assert_eq!(blob.len(), 36 + 4 * w.len() + 4);
    let h = parse_header(&blob).unwrap();
    assert_eq!(
        (h.obs_version(), h.mapping(), h.dims(), h.activations()),
        (7, OutputMapping::Ddpg, &[5, 4, 3][..], &[Activation::Relu, Activation::Tanh][..])
    );
    assert_eq!((h.input_dim(), h.output_dim(), h.weight_count(), h.header_len()), (5, 3, w.len(), 36));
}

#[test]
fn every_truncation_is_refused() {
    let blob = small_blob();
    for n in 0..blob.len() {
        assert!(parse_header(&blob[..n]).is_err(), "accepted {n} of {} bytes", blob.len());
    }
    let mut longer = blob.clone();
    longer.push(0);
    assert_eq!(parse_header(&longer), Err(BlobError::WrongLength { expected: blob.len(), got: blob.len() + 1 }));
}

#[test]
fn every_flipped_bit_is_refused() {
    let blob = small_blob();
    for i in 0..blob.len() {
        for bit in 0..8 {
            let mut bad = blob.clone();
            bad[i] ^= 1 << bit;
            assert!(parse_header(&bad).is_err(), "accepted a flip of bit {bit} of byte {i}");
        }
    }
}

#[test]
fn header_fields_are_checked_even_under_a_good_crc() {
    let mut bad = small_blob();
    bad[16] = 9;
    recrc(&mut bad);
    assert_eq!(parse_header(&bad), Err(BlobError::UnknownMapping(9)));
    let mut bad = small_blob();
    bad[33] = 3;
    recrc(&mut bad);
    assert_eq!(parse_header(&bad), Err(BlobError::UnknownActivation { layer: 1, code: 3 }));
    let mut bad = small_blob();
    bad[35] = 1;
    recrc(&mut bad);
    assert_eq!(parse_header(&bad), Err(BlobError::ReservedNotZero));
    let mut bad = small_blob();
    bad[16] = OutputMapping::QValues.code();
    recrc(&mut bad);
    assert_eq!(parse_header(&bad), Err(BlobError::WrongOutputDim { expected: 27, got: 3 }));
    let mut bad = small_blob();
    bad[8] = 2;
    assert_eq!(parse_header(&bad), Err(BlobError::UnsupportedVersion(2)));
    let mut bad = small_blob();
    bad[17] = 9;
    assert_eq!(parse_header(&bad), Err(BlobError::BadLayerCount(9)));
    let mut bad = small_blob();
    bad[24..28].copy_from_slice(&u32::MAX.to_le_bytes());
    assert_eq!(parse_header(&bad), Err(BlobError::BadDim { index: 1, dim: u32::MAX }));
}

#[test]
fn the_coach_refuses_models_of_another_observation() {
    let dims = [OBS_DIM as u32, 8, 27];
    let acts = [Activation::Relu, Activation::Identity];
    let w = weights_for(&dims, 2);
    let old = blob_for(OBS_VERSION + 1, OutputMapping::QValues, &dims, &acts, &w);
    assert!(parse_header(&old).is_ok());
    let got = OBS_VERSION + 1;
    assert_eq!(parse_coach_header(&old), Err(BlobError::WrongObsVersion { expected: OBS_VERSION, got }));
    let narrow = [100, 8, 27];
    let blob = blob_for(OBS_VERSION, OutputMapping::QValues, &narrow, &acts, &weights_for(&narrow, 3));
    assert_eq!(parse_coach_header(&blob), Err(BlobError::WrongInputDim { expected: OBS_DIM, got: 100 }));
    let mut buf = vec![0.0; 10_000];
    assert!(matches!(Mlp::open(&blob, &mut buf), Err(BlobError::WrongInputDim { .. })));
    let mut out = vec![0; 100_000];
    let short = [OBS_DIM as u32, 8, 26];
    let r = write_blob(&mut out, OBS_VERSION, OutputMapping::QValues, &short, &acts, &weights_for(&short, 4));
    assert_eq!(r, Err(BlobError::WrongOutputDim { expected: 27, got: 26 }));
    let good = blob_for(OBS_VERSION, OutputMapping::QValues, &dims, &acts, &w);
    let mut buf = vec![0.0; w.len()];
    let mut mlp = Mlp::open(&good, &mut buf).unwrap();
    let d = mlp.decide(&[0.1; OBS_DIM]).unwrap();
    assert_eq!(d.outputs().len(), 27);
    assert_eq!(Formation::from_index(d.formation.index()), Some(d.formation));
}

#[test]
fn bad_weights_and_buffers_are_refused() {
    let dims = [2, 3];
    let mut out = [0u8; 64];
    let r = write_blob(&mut out, 1, OutputMapping::Ddpg, &dims, &[Activation::Tanh], &[0.0; 8]);
    assert_eq!(r, Err(BlobError::WrongWeightCount { expected: 9, got: 8 }));
    let mut w = [0.5; 9];
    w[4] = f32::NAN;
    let r = write_blob(&mut out, 1, OutputMapping::Ddpg, &dims, &[Activation::Tanh], &w);
    assert_eq!(r, Err(BlobError::NotFinite { index: 4 }));
    let r = write_blob(&mut out[..40], 1, OutputMapping::Ddpg, &dims, &[Activation::Tanh], &[0.5; 9]);
    assert_eq!(r, Err(BlobError::BufferTooSmall { needed: 72 }));
    let r = write_blob(&mut out, 1, OutputMapping::Ddpg, &dims, &[], &[0.5; 9]);
    assert_eq!(r, Err(BlobError::WrongActivationCount { expected: 1, got: 0 }));
    assert_eq!(blob_len(&[2]), None);
    assert_eq!(blob_len(&[2, 0]), None);
    assert_eq!(blob_len(&[2; 10]), None);
    assert_eq!(blob_len(&[513, 3]), None);
    let blob = small_blob();
    let h = parse_header(&blob).unwrap();
    assert_eq!(copy_weights(&blob, &h, &mut [0.0; 10]), Err(BlobError::BufferTooSmall { needed: 39 }));
    assert!(matches!(copy_weights(&blob[1..], &h, &mut [0.0; 39]), Err(BlobError::WrongLength { .. })));
    let mut w = [0.0; 39];
    assert_eq!(Mlp::new(h, &w[..38]).err(), Some(BlobError::WrongWeightCount { expected: 39, got: 38 }));
    w[0] = f32::INFINITY;
    assert_eq!(Mlp::new(h, &w).err(), Some(BlobError::NotFinite { index: 0 }));
}

#[test]
fn forward_checks_its_slices_and_policy_errors_are_typed() {
    let blob = small_blob();
    let h = parse_header(&blob).unwrap();
    let mut w = [0.0; 39];
    copy_weights(&blob, &h, &mut w).unwrap();
    let mut mlp = Mlp::new(h, &w).unwrap();
    assert_eq!(mlp.forward(&[0.0; 4], &mut [0.0; 3]), Err(MlpError::WrongInputLength { expected: 5, got: 4 }));
    assert_eq!(mlp.forward(&[0.0; 5], &mut [0.0; 4]), Err(MlpError::WrongOutputLength { expected: 3, got: 4 }));
    assert_eq!(mlp.decide(&[0.0; OBS_DIM]), Err(PolicyError::WrongInputCount { expected: 5, got: OBS_DIM }));
    let mut y = [0.0; 3];
    mlp.forward(&[f32::NAN; 5], &mut y).unwrap();
    assert!(y.iter().all(|v| v.is_nan()), "relu must not hide NaN: {y:?}");
    let dims = [OBS_DIM as u32, 3];
    let blob = blob_for(OBS_VERSION, OutputMapping::Ddpg, &dims, &[Activation::Tanh], &weights_for(&dims, 5));
    let mut buf = vec![0.0; 1000];
    let mut mlp = Mlp::open(&blob, &mut buf).unwrap();
    let mut obs = [0.0; OBS_DIM];
    obs[3] = f32::NAN;
    assert_eq!(mlp.decide(&obs), Err(PolicyError::NotFinite));
}

fn network() -> impl Strategy<Value = (Vec<u32>, Vec<Activation>, OutputMapping)> {
    let act = prop_oneof![Just(Activation::Identity), Just(Activation::Relu), Just(Activation::Tanh)];
    let mapping = prop_oneof![Just(OutputMapping::QValues), Just(OutputMapping::Ddpg)];
    (proptest::collection::vec(1u32..20, 1..4), mapping).prop_flat_map(move |(mut dims, mapping)| {
        dims.push(mapping.outputs() as u32);
        let layers = dims.len() - 1;
        (Just(dims), proptest::collection::vec(act.clone(), layers), Just(mapping))
    })
}

proptest! {
    #[test]
    fn round_trip_matches_a_plain_forward_pass(
        (dims, acts, mapping) in network(),
        seed in any::<u32>(),
        input in proptest::collection::vec(-1.0f32..1.0, 20),
        obs_version in any::<u32>(),
    ) {
        let w = weights_for(&dims, seed);
        let blob = blob_for(obs_version, mapping, &dims, &acts, &w);
        let h = parse_header(&blob).unwrap();
        prop_assert_eq!((h.dims(), h.activations(), h.mapping(), h.obs_version()), (&dims[..], &acts[..], mapping, obs_version));
        let mut copied = vec![0.0; h.weight_count() + 3];
        prop_assert_eq!(copy_weights(&blob, &h, &mut copied), Ok(w.len()));
        prop_assert_eq!(&copied[..w.len()], &w[..]);
        let mlp = Mlp::new(h, &copied[..w.len()]).unwrap();
        let input = &input[..dims[0] as usize];
        let mut y = vec![0.0; h.output_dim()];
        mlp.forward(input, &mut y).unwrap();
        let expected = reference_forward(&dims, &acts, &w, input);
        for (a, b) in y.iter().zip(&expected) {
            prop_assert!((a - b).abs() <= 1e-5 * (1.0 + b.abs()), "{:?} vs {:?}", y, expected);
        }
    }

    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..200)) {
        let _ = parse_header(&bytes);
    }

    #[test]
    fn arbitrary_bytes_after_a_good_prefix_never_panic(tail in proptest::collection::vec(any::<u8>(), 0..200), cut in 0usize..36) {
        let mut bytes = small_blob()[..cut].to_vec();
        bytes.extend_from_slice(&tail);
        let _ = parse_header(&bytes);
    }
}

#[test]
#[ignore = "timing; run with --release -- --ignored --nocapture"]
fn forward_timing() {
    let dims = [OBS_DIM as u32, 128, 128, 27];
    let acts = [Activation::Relu, Activation::Relu, Activation::Identity];
    let w = weights_for(&dims, 9);
    let mlp =
        Mlp::new(parse_header(&blob_for(OBS_VERSION, OutputMapping::QValues, &dims, &acts, &w)).unwrap(), &w).unwrap();
    let input: Vec<f32> = (0..OBS_DIM).map(|i| (i as f32 * 0.37).sin()).collect();
    let mut y = [0.0; 27];
    let mut best = std::time::Duration::MAX;
    for _ in 0..500 {
        let start = std::time::Instant::now();
        for _ in 0..200 {
            mlp.forward(core::hint::black_box(&input), &mut y).unwrap();
            core::hint::black_box(&y);
        }
        best = best.min(start.elapsed() / 200);
    }
    std::println!("forward {dims:?}: {best:?} per call (best of 500 batches of 200)");
}
