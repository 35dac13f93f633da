//! Match recordings through the library: a short recorded match (the shipped DDPG model
//! against the ball-position coach, so decisions are exercised) replays identically, a changed
//! wheel command is named with its frame, a real recording cut at any byte reads back its whole
//! records, every field reads back as recorded, and bad files and changed models are refused.

use std::path::{Path, PathBuf};

use coach_core::world::TeamColor;
use coach_host::recording::{
    self, CheckError, CheckOutcome, FrameRecord, MatchRecorder, Recording, RecordingError, RecordingWriter, TailReason,
};
use coach_host::sim::game::{Match, MatchConfig};
use coach_host::sim::referee::RefereeConfig;
use coach_host::team::TeamSpec;

fn model(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../models").join(name)
}

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("record_replay");
    std::fs::create_dir_all(&dir).expect("scratch directory");
    dir.join(name)
}

fn config(half_secs: f32) -> MatchConfig {
    MatchConfig { seed: 5, referee: RefereeConfig { half_secs, ..RefereeConfig::default() }, ..MatchConfig::default() }
}

fn teams(model_path: &Path) -> (TeamSpec, TeamSpec) {
    (format!("onnx:{}", model_path.display()).parse().expect("the shipped model loads"), TeamSpec::BallCoach)
}

fn record(name: &str, model_path: &Path, half_secs: f32) -> PathBuf {
    let path = scratch(name);
    let (yellow, blue) = teams(model_path);
    let recorded = recording::play_recorded(&path, config(half_secs), &yellow, &blue).expect("recorded");
    assert_eq!(recorded.frames, recorded.result.frames);
    path
}

fn rewrite(path: &Path, change: impl FnOnce(&mut [FrameRecord])) {
    let (header, mut frames, _) = Recording::open(path).unwrap().read_all().unwrap();
    change(&mut frames);
    let mut w = RecordingWriter::create(path, &header).unwrap();
    for f in &frames {
        w.write_frame(f).unwrap();
    }
}

#[test]
fn a_recorded_match_replays_identically() {
    let path = record("identical.rec", &model("ddpg.onnx"), 5.0);
    let CheckOutcome::Identical(summary) = recording::check_file(&path).unwrap() else {
        panic!("the replay differs");
    };
    assert_eq!(summary.frames, 600);
    assert_eq!(summary.answers, 1200);
    assert_eq!(summary.decisions, 20, "each team decides every 60 frames from the start of each 300-frame half");
    assert_eq!(summary.wheel_commands, 3600);
    assert!(summary.radio_bytes >= 1200 * 10, "{summary:?}");
    assert_eq!(summary.tail, None);
}

#[test]
fn one_changed_wheel_command_is_named_with_its_frame() {
    let path = record("altered.rec", &model("ddpg.onnx"), 5.0);
    rewrite(&path, |frames| frames[123].teams[1].wheels[2].left += 0.01);
    let CheckOutcome::Differs(d, summary) = recording::check_file(&path).unwrap() else {
        panic!("the change went unnoticed");
    };
    assert_eq!((d.frame, d.color, d.what.as_str()), (123, TeamColor::Blue, "wheel command of robot 2"));
    assert_eq!(summary.frames, 123);
    assert!(d.to_string().starts_with("frame 123 "), "{d}");
}

#[test]
fn a_changed_decision_is_named() {
    let path = record("decision.rec", &model("ddpg.onnx"), 5.0);
    rewrite(&path, |frames| {
        let decision = frames[60].teams[0].decision.as_mut().expect("a decision on frame 60");
        decision.outputs[0] = -decision.outputs[0];
    });
    let CheckOutcome::Differs(d, _) = recording::check_file(&path).unwrap() else { panic!("unnoticed") };
    assert_eq!((d.frame, d.color, d.what.as_str()), (60, TeamColor::Yellow, "decision"));
}

#[test]
fn a_real_recording_cut_anywhere_reads_back_its_whole_records() {
    let path = record("cut.rec", &model("ddpg.onnx"), 0.1);
    let bytes = std::fs::read(&path).unwrap();
    let (header, frames, _) = Recording::open(&path).unwrap().read_all().unwrap();
    assert!(frames.len() >= 10, "{} frames", frames.len());
    let mut ends = Vec::new();
    let mut w = RecordingWriter::new(Vec::new(), &header).unwrap();
    ends.push(w.bytes() as usize);
    for f in &frames {
        w.write_frame(f).unwrap();
        ends.push(w.bytes() as usize);
    }
    assert_eq!(w.into_inner(), bytes, "rewriting what was read gives the same bytes");
    for cut in 0..=bytes.len() {
        match Recording::from_reader(&bytes[..cut]) {
            Err(RecordingError::TruncatedHeader { .. }) => assert!(cut < ends[0], "cut {cut}"),
            Err(e) => panic!("cut {cut}: {e}"),
            Ok(rec) => {
                let (_, got, tail) = rec.read_all().unwrap();
                let whole = ends.iter().filter(|&&e| e <= cut).count() - 1;
                assert_eq!(got[..], frames[..whole], "cut {cut}");
                assert_eq!(tail.map(|t| (t.ignored_bytes, t.reason)), {
                    let ignored = (cut - ends[whole]) as u64;
                    (ignored > 0).then_some((ignored, TailReason::Torn))
                });
            }
        }
    }
}

#[test]
fn every_field_reads_back_as_the_recorder_made_it() {
    let (yellow, blue) = teams(&model("ddpg.onnx"));
    let config = config(3.0);
    let header = recording::match_header(&config, &yellow, &blue).unwrap();
    let mut recorder = MatchRecorder::new(RecordingWriter::new(Vec::new(), &header).unwrap(), config.referee.frame_dt);
    let mut game = Match::new(config, yellow.build(), blue.build());
    let mut made = Vec::new();
    while !game.finished() {
        game.step_observed(|view| made.push(recorder.frame_record(view)));
    }
    let mut w = recorder.finish().unwrap();
    for f in &made {
        w.write_frame(f).unwrap();
    }
    let (h, frames, tail) = Recording::from_reader(&w.into_inner()[..]).unwrap().read_all().unwrap();
    assert_eq!((h, tail), (header, None));
    assert_eq!(frames, made);
    assert!(frames.iter().any(|f| !f.events.is_empty()), "the referee calls at least full time");
    assert!(frames.iter().all(|f| f.teams.len() == 2 && f.teams.iter().all(|t| t.radio.last() == Some(&0))));
    let decided: Vec<u64> = frames.iter().filter(|f| f.teams[0].decision.is_some()).map(|f| f.frame).collect();
    assert_eq!(decided, [0, 60, 120, 180, 240, 300]);
    assert_eq!(frames[90].time_us, 1_500_000);
    assert_eq!(frames.iter().map(|f| f.teams[1].seq).collect::<Vec<_>>(), (0..360).collect::<Vec<u16>>());
}

#[test]
fn garbage_and_another_format_version_are_refused_clearly() {
    let garbage = scratch("garbage.rec");
    std::fs::write(&garbage, b"PK\x03\x04 certainly not a recording").unwrap();
    let e = recording::check_file(&garbage).unwrap_err();
    assert!(matches!(e, CheckError::Recording(RecordingError::NotARecording)), "{e}");
    assert!(e.to_string().contains("not a coach recording"), "{e}");
    let path = record("version.rec", &model("ddpg.onnx"), 0.1);
    let mut bytes = std::fs::read(&path).unwrap();
    bytes[8..10].copy_from_slice(&7u16.to_le_bytes());
    std::fs::write(&path, bytes).unwrap();
    let e = recording::check_file(&path).unwrap_err();
    assert!(e.to_string().contains("format version 7"), "{e}");
}

#[test]
fn a_changed_or_missing_model_is_refused() {
    let copy = scratch("model-copy.onnx");
    std::fs::copy(model("ddpg.onnx"), &copy).unwrap();
    let path = record("model.rec", &copy, 0.1);
    std::fs::copy(model("ddqn.onnx"), &copy).unwrap();
    let e = recording::check_file(&path).unwrap_err();
    assert!(matches!(e, CheckError::ModelChanged { color: TeamColor::Yellow, .. }), "{e}");
    assert!(e.to_string().contains("has changed since it was recorded"), "{e}");
    std::fs::remove_file(&copy).unwrap();
    let e = recording::check_file(&path).unwrap_err();
    assert!(matches!(e, CheckError::Team { color: TeamColor::Yellow, .. }), "{e}");
}
