//! Bad input is refused where it enters, with a reason, and never reaches the policy.
//!
//! - Models: a truncated file, one flipped byte, and a model of the wrong shape (an ONNX network
//!   with 120 inputs; a compiled blob made for another observation version) are refused at load
//!   by `TractPolicy::load` and `OwnedMlp::load` with a message naming the problem, and by the
//!   `coach` binary: `coach model run|compile` exit 1 and `coach play --yellow onnx:BAD` exits 2,
//!   each printing the reason.
//! - Frames: a vision frame with a NaN goes through `World::from_raw` → `Err` →
//!   `Coach::tick(.., Err(e), ..)`: the robots stop, the formation stays, and the policy never
//!   sees a NaN.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use coach_core::coach::{Coach, CoachConfig, StopReason};
use coach_core::formation::Formation;
use coach_core::mlp::{self, Mlp};
use coach_core::observation::{OBS_DIM, Observation};
use coach_core::policy::{Decision, Policy, PolicyError};
use coach_core::robot::WheelSpeeds;
use coach_core::skills::TeamSkills;
use coach_core::world::{Object, TeamColor, World, WorldError};
use coach_host::learned::OwnedMlp;
use coach_host::model::spec::{Mapping, MlpSpec, standard_activations};
use coach_host::model::{TractPolicy, onnx};
use coach_host::sim::game::{Match, MatchConfig};
use coach_host::team::TeamSpec;

fn dir(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("bad_input").join(test);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn coach(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_coach")).args(args).output().expect("run coach")
}

/// Standard error of a run that must exit with `code` and not panic.
fn refused_with(out: &Output, code: i32) -> String {
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(code), "stdout {} stderr {err}", String::from_utf8_lossy(&out.stdout));
    assert!(!err.contains("panicked"), "{err}");
    err
}

fn spec(inputs: usize, mapping: Mapping) -> MlpSpec {
    let dims = [inputs, 32, mapping.output_count()];
    MlpSpec::random(&dims, &standard_activations(2, mapping), mapping, 9).unwrap()
}

fn flip(bytes: &[u8], at: usize) -> Vec<u8> {
    let mut bytes = bytes.to_vec();
    bytes[at] ^= 0x01;
    bytes
}

fn find(bytes: &[u8], needle: &[u8]) -> usize {
    bytes.windows(needle.len()).position(|w| w == needle).unwrap()
}

/// The bad ONNX files, each with a phrase its error must contain.
fn bad_onnx(dir: &Path) -> Vec<(PathBuf, &'static str)> {
    let good = dir.join("good.onnx");
    onnx::export(&spec(OBS_DIM, Mapping::QValues), &good, &[]).unwrap();
    let bytes = std::fs::read(&good).unwrap();
    let narrow = dir.join("narrow.onnx");
    onnx::export(&spec(120, Mapping::QValues), &narrow, &[]).unwrap();
    let files = [
        ("truncated.onnx", bytes[..bytes.len() / 2].to_vec(), "is the file truncated?"),
        ("flipped-tag.onnx", flip(&bytes, 0), "protobuf decoding failed"),
        ("flipped-op.onnx", flip(&bytes, find(&bytes, b"Gemm")), "Femm"),
    ];
    let mut out: Vec<(PathBuf, &'static str)> = files
        .into_iter()
        .map(|(name, content, reason)| {
            let path = dir.join(name);
            std::fs::write(&path, content).unwrap();
            (path, reason)
        })
        .collect();
    out.push((narrow, "120 inputs"));
    out
}

/// The bad compiled blobs (`.mlp`), each with a phrase its error must contain.
fn bad_blobs(dir: &Path) -> Vec<(PathBuf, &'static str)> {
    let good = spec(OBS_DIM, Mapping::Ddpg).to_blob().unwrap();
    let mut old = spec(OBS_DIM, Mapping::Ddpg);
    old.obs_version = 0;
    let files = [
        ("truncated.mlp", good[..good.len() - 10].to_vec(), "where its header says"),
        ("flipped.mlp", flip(&good, good.len() / 2), "CRC does not match: it is corrupted"),
        ("old.mlp", old.to_blob().unwrap(), "trained on observation layout 0, this build makes layout 2"),
    ];
    files
        .into_iter()
        .map(|(name, content, reason)| {
            let path = dir.join(name);
            std::fs::write(&path, content).unwrap();
            (path, reason)
        })
        .collect()
}

#[test]
fn bad_onnx_files_are_refused_at_load_naming_the_problem() {
    let dir = dir("onnx_load");
    for (path, reason) in bad_onnx(&dir) {
        let tract = TractPolicy::load(&path).unwrap_err().to_string();
        assert!(tract.contains(reason) && tract.contains(path.to_str().unwrap()), "tract: {tract}");
        let owned = format!("{:#}", OwnedMlp::load(&path).unwrap_err());
        assert!(owned.contains(reason) && owned.contains(path.to_str().unwrap()), "no_std: {owned}");
        println!("{}:\n  tract: {tract}\n  no_std: {owned}", path.display());
    }
    let mut old = spec(OBS_DIM, Mapping::Ddpg);
    old.obs_version = 0;
    let path = dir.join("old.onnx");
    onnx::export(&old, &path, &[]).unwrap();
    let err = TractPolicy::load(&path).unwrap_err().to_string();
    assert!(err.contains("was made for observation v0, but this coach-core builds observation v2"), "{err}");
    let err = format!("{:#}", OwnedMlp::load(&path).unwrap_err());
    assert!(err.contains("trained on observation layout 0"), "{err}");
}

#[test]
fn bad_blobs_are_refused_at_load_naming_the_problem() {
    let dir = dir("blob_load");
    for (path, reason) in bad_blobs(&dir) {
        let blob = std::fs::read(&path).unwrap();
        let mut buffer = vec![0.0; 16_384];
        let err = Mlp::open(&blob, &mut buffer).unwrap_err().to_string();
        assert!(err.contains(reason), "Mlp::open: {err}");
        let err = format!("{:#}", OwnedMlp::load(&path).unwrap_err());
        assert!(err.contains(reason) && err.contains(path.to_str().unwrap()), "OwnedMlp::load: {err}");
    }
    let narrow = spec(120, Mapping::QValues).to_blob().unwrap();
    assert_eq!(mlp::parse_coach_header(&narrow), Err(mlp::BlobError::WrongInputDim { expected: OBS_DIM, got: 120 }));
}

#[test]
fn the_coach_binary_refuses_bad_models_with_the_reason() {
    let dir = dir("cli");
    let obs = dir.join("obs.json");
    std::fs::write(&obs, "[]").unwrap();
    let out_blob = dir.join("out.mlp");
    for (path, reason) in bad_onnx(&dir) {
        let p = path.to_str().unwrap();
        for args in [
            vec!["model", "run", p, "--obs", obs.to_str().unwrap()],
            vec!["model", "compile", p, "-o", out_blob.to_str().unwrap()],
        ] {
            let err = refused_with(&coach(&args), 1);
            assert!(err.contains(reason) && err.contains(p), "{args:?}: {err}");
        }
        assert!(!out_blob.exists(), "compile wrote a blob for {p}");
    }
    for (path, reason) in bad_onnx(&dir).into_iter().chain(bad_blobs(&dir)) {
        let team = format!("onnx:{}", path.display());
        let err = refused_with(&coach(&["play", "--half-secs", "1", "--yellow", &team]), 2);
        assert!(err.contains(&format!("cannot use the model in '{team}'")) && err.contains(reason), "{err}");
        let parsed = team.parse::<TeamSpec>().unwrap_err().to_string();
        assert!(parsed.contains(reason), "{parsed}");
    }
}

/// A policy that remembers what it was shown, answering from the observation's first value.
struct Spy {
    seen: Vec<Observation>,
}

impl Policy for Spy {
    fn decide(&mut self, obs: &Observation) -> Result<Decision, PolicyError> {
        self.seen.push(*obs);
        let index = (obs[0].abs() * 1000.0) as u8 % 27;
        Ok(Decision::without_outputs(Formation::from_index(index).unwrap_or(Formation::BALANCED)))
    }
}

#[test]
fn a_frame_with_a_nan_stops_the_robots_and_never_reaches_the_policy() {
    let teams = [Formation::BALANCED, Formation::OFFENSIVE].map(|f| TeamSpec::Fixed(f).build());
    let [yellow, blue] = teams;
    let mut game = Match::new(MatchConfig { seed: 2, ..MatchConfig::default() }, yellow, blue);
    let mut coach = Coach::new(Spy { seen: Vec::new() }, TeamSkills::default(), CoachConfig::default());
    let (mut refused, mut valid) = (0u64, 0usize);
    for frame in 0..6_000u64 {
        let mut raw = game.raw_frame().clone();
        let poisoned = frame % 7 == 3;
        if poisoned {
            match frame % 3 {
                0 => raw.yellow[1].x = f32::NAN,
                1 => raw.yellow[0].y = f32::NAN,
                _ => raw.blue[2].x = f32::NAN,
            }
        }
        let world = World::from_raw(&raw, TeamColor::Yellow, game.referee().side(TeamColor::Yellow));
        let before = coach.formation();
        let out = coach.tick(frame * 16_667, world.as_ref().map_err(|e| *e), &game.info(TeamColor::Yellow));
        if poisoned {
            let Err(WorldError::NotFinite(Object::Robot(_, _))) = world else { panic!("frame {frame}: {world:?}") };
            assert_eq!(out.stopped, Some(StopReason::InvalidFrame(world.unwrap_err())), "frame {frame}");
            assert_eq!(out.wheels, [WheelSpeeds::STOP; 3], "frame {frame}: the robots stop");
            assert!(!out.decided && out.formation == before && coach.formation() == before, "frame {frame}");
            refused += 1;
        } else {
            assert!(world.is_ok() && out.stopped.is_none(), "frame {frame}");
            valid += 1;
        }
        game.step();
    }
    let seen = &coach.policy().seen;
    assert!(seen.iter().all(|obs| obs.iter().all(|v| v.is_finite())), "a NaN reached the policy");
    assert_eq!(seen.len(), valid.div_ceil(60), "only valid frames count towards a decision");
    assert_eq!(coach.stats().invalid_frames, refused);
    println!("{valid} valid frames, {refused} refused, {} decisions, none saw a NaN", seen.len());
}

/// Regression (hardening issue, defect 6): match `i` played seed `seed + i` unchecked, so
/// `--seed 18446744073709551615 --matches 2` played that seed and then seed 0 in a release build,
/// and would have panicked in a debug one. The run is now refused before any match.
#[test]
fn seeds_that_run_past_the_largest_are_refused() {
    for command in [&["play"][..], &["eval", "--policy", "balanced", "--opponents", "balanced"][..]] {
        let mut args = command.to_vec();
        args.extend(["--seed", "18446744073709551615", "--matches", "2", "--half-secs", "1"]);
        let out = coach(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {stderr}");
        assert!(stderr.contains("runs past the largest seed") && !stderr.contains("panicked"), "{stderr}");
    }
    let last = coach(&["play", "--seed", "18446744073709551615", "--matches", "1", "--half-secs", "1"]);
    assert!(last.status.success(), "the largest seed alone is fine");
}

/// Regression (hardening issue, defect 3): model files were read whole with no limit, so
/// `coach model inspect /dev/zero` grew without end (3.8 GB in 5 s) and `coach play --yellow
/// onnx:/dev/zero` never finished. Reads now stop past `MAX_MODEL_BYTES` with a clear error.
#[test]
fn an_endless_model_file_is_refused_at_the_size_limit() {
    for args in
        [&["model", "inspect", "/dev/zero"][..], &["play", "--yellow", "onnx:/dev/zero", "--half-secs", "1"][..]]
    {
        let out = coach(args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && stderr.contains("larger than"), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
}

/// Regression (hardening issue, defect 4): `coach model random` allocated whatever shape it was
/// given, so `--dims 180,100000000,27` aborted the process (SIGABRT, allocation failed). A shape
/// with more parameters than a model file may hold is now refused before anything is allocated.
#[test]
fn a_random_model_too_large_to_hold_is_refused() {
    let d = dir("huge_random");
    let out_path = d.join("huge.onnx");
    let out = coach(&["model", "random", "--dims", "180,100000000,27", "-o", out_path.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("more than the") && !out_path.exists(), "{stderr}");
}

/// Regression (hardening issue, defect 9): `coach model inspect models/ddpg.mlp`, a valid shipped
/// blob, was read as ONNX and reported as "not an ONNX model ... truncated?". Compiled blobs
/// (`.mlp`) are now described as such.
#[test]
fn inspect_describes_a_compiled_blob() {
    let blob = Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/ddpg.mlp");
    let out = coach(&["model", "inspect", blob.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("compiled MLP blob") && stdout.contains("180-128-128-3"), "{stdout}");
}
