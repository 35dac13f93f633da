//! `coach play --record` and `coach replay --check` end to end: a recorded short match (the
//! shipped DDPG model against the ball-position coach) checks with exit 0 and a summary, one
//! changed wheel command gives exit 1 naming its frame, and a garbage file, another format
//! version or a missing model give exit 2 with a one-line message.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use coach_host::recording::{Recording, RecordingWriter};

fn coach(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_coach")).args(args).output().expect("run coach")
}

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("replay_cli");
    std::fs::create_dir_all(&dir).expect("scratch directory");
    dir.join(name)
}

fn text(out: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr))
}

/// Records a 2 × 5 s match of `yellow` against ball-coach into `name`.
fn record(name: &str, yellow: &str) -> PathBuf {
    let path = scratch(name);
    let file = path.to_str().expect("a UTF-8 scratch path");
    let out = coach(&["play", "--yellow", yellow, "--blue", "ball-coach", "--half-secs", "5", "--record", file]);
    assert!(out.status.success(), "{}", text(&out));
    assert!(text(&out).contains("recorded 600 frames"), "{}", text(&out));
    path
}

fn shipped_model() -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/ddpg.onnx");
    format!("onnx:{}", path.display())
}

fn check(path: &Path) -> Output {
    coach(&["replay", path.to_str().expect("UTF-8"), "--check"])
}

#[test]
fn a_recorded_match_checks_identical() {
    let path = record("identical.rec", &shipped_model());
    let out = check(&path);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    let t = text(&out);
    assert!(
        t.contains("identical: 600 frames") && t.contains("20 decisions") && t.contains("3600 wheel commands"),
        "{t}"
    );
    let out = coach(&["replay", path.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    assert!(text(&out).contains("600 frames"), "{}", text(&out));
}

#[test]
fn a_changed_wheel_command_exits_1_naming_its_frame() {
    let path = record("altered.rec", &shipped_model());
    let (header, mut frames, _) = Recording::open(&path).unwrap().read_all().unwrap();
    frames[250].teams[0].wheels[1].right = -frames[250].teams[0].wheels[1].right - 1.0;
    let mut w = RecordingWriter::create(&path, &header).unwrap();
    frames.iter().for_each(|f| w.write_frame(f).unwrap());
    let out = check(&path);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    let t = String::from_utf8_lossy(&out.stderr);
    assert!(t.contains("frame 250 ") && t.contains("Yellow team: wheel command of robot 1 differs"), "{t}");
    assert_eq!(t.lines().count(), 1, "{t}");
}

#[test]
fn bad_recordings_and_missing_models_exit_2() {
    let garbage = scratch("garbage.rec");
    std::fs::write(&garbage, [0xde, 0xad, 0xbe, 0xef, 1, 2, 3, 4, 5, 6, 7, 8]).unwrap();
    let out = check(&garbage);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    assert!(text(&out).contains("not a coach recording"), "{}", text(&out));

    let out = check(&scratch("no-such-file.rec"));
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));

    let model = scratch("model.onnx");
    std::fs::copy(Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/ddpg.onnx"), &model).unwrap();
    let path = record("model.rec", &format!("onnx:{}", model.display()));
    std::fs::remove_file(&model).unwrap();
    let out = check(&path);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    assert!(text(&out).contains("cannot rebuild the Yellow team"), "{}", text(&out));

    let mut bytes = std::fs::read(&path).unwrap();
    bytes[8] = 3;
    std::fs::write(&path, bytes).unwrap();
    let out = check(&path);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    assert!(text(&out).contains("format version 3, but this coach reads only versions 1 to 2"), "{}", text(&out));
}

#[test]
fn several_recorded_matches_go_to_numbered_files() {
    let path = scratch("many.rec");
    let out = coach(&[
        "play",
        "--yellow",
        "balanced",
        "--blue",
        "ball-coach",
        "--half-secs",
        "1",
        "--matches",
        "2",
        "--seed",
        "4",
        "--record",
        path.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out));
    for seed in [4, 5] {
        let numbered = scratch(&format!("many-{seed}.rec"));
        let out = check(&numbered);
        assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    }
}

/// Regression (hardening issue, defect 7): one flipped bit ended the frames at the damaged
/// record and `coach replay` and `coach replay --check` still exited 0 with "trailing bytes
/// ignored". Now the reader skips the damaged record, says what it lost, and `--check` fails.
#[test]
fn a_flipped_bit_costs_one_frame_and_fails_the_check() {
    let path = record("flipped.rec", "ball-coach");
    let mut bytes = std::fs::read(&path).unwrap();
    let at = bytes.len() / 2;
    bytes[at] ^= 0x08;
    std::fs::write(&path, &bytes).unwrap();
    let described = coach(&["replay", path.to_str().unwrap()]);
    assert_eq!(described.status.code(), Some(0), "{}", text(&described));
    let t = text(&described);
    assert!(
        t.contains("599 frames") && t.contains("1 damaged stretch(es) skipped") && t.contains("1 frames lost"),
        "{t}"
    );
    let checked = check(&path);
    assert_eq!(checked.status.code(), Some(1), "{}", text(&checked));
    let t = text(&checked);
    // The frames before the damaged one (about half of them: the flip is mid-file) replay
    // identically; how many depends on the lengths of the records, that is on the play.
    let identical: usize = t
        .split("is damaged after ")
        .nth(1)
        .and_then(|rest| rest.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no frame count in: {t}"));
    assert!((200..400).contains(&identical) && t.contains("1 damaged stretch(es) skipped"), "{t}");
}

#[test]
fn a_recording_exports_one_csv_line_a_frame_and_a_missing_one_exits_2() {
    let path = record("csv.rec", "balanced");
    let csv = scratch("csv.csv");
    let out = coach(&["replay", path.to_str().unwrap(), "--csv", csv.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    let written = std::fs::read_to_string(&csv).expect("the CSV was written");
    let lines: Vec<&str> = written.lines().collect();
    assert_eq!(lines.len(), 601, "a header and one line a frame");
    assert_eq!(lines[0], coach_host::recording::frames_csv::HEADER);
    let columns = lines[0].split(',').count();
    assert!(lines.iter().all(|l| l.split(',').count() == columns), "every line has every column");
    assert!(lines[1].contains(",Left,GDA,Right,"), "sides and formations of both teams: {}", lines[1]);
    assert!(written.contains("kick_off"), "the referee's calls are there");

    let missing = coach(&["replay", scratch("no-such.rec").to_str().unwrap(), "--csv", "-"]);
    assert_eq!(missing.status.code(), Some(2), "{}", text(&missing));
    assert_eq!(text(&missing).lines().count(), 1, "one line: {}", text(&missing));
}
