//! `coach play` end to end: a short match prints its result, `--json` prints the documented
//! fields, and bad arguments exit with code 2 and a clear message.

use std::process::Command;

fn coach(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_coach")).args(args).output().expect("run coach")
}

#[test]
fn a_short_match_prints_its_score() {
    let out = coach(&["play", "--half-secs", "5", "--seed", "1"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    let shipped = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/ddpg.onnx").exists();
    let expected = if shipped { "models/ddpg.onnx (yellow)" } else { "ball-coach (yellow)" };
    assert!(text.contains(expected) && text.contains("digest"), "{text}");
}

#[test]
fn json_has_one_object_per_match_with_the_documented_fields() {
    let out = coach(&[
        "play",
        "--half-secs",
        "3",
        "--matches",
        "2",
        "--json",
        "--yellow",
        "offensive",
        "--blue",
        "formation:DDA",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 2, "{text}");
    for (i, line) in lines.iter().enumerate() {
        let v: serde_json::Value = serde_json::from_str(line).expect("valid JSON");
        for field in [
            "seed",
            "yellow",
            "blue",
            "goals_yellow",
            "goals_blue",
            "penalties_yellow",
            "penalties_blue",
            "frames",
            "sim_seconds",
            "wall_seconds",
            "digest",
        ] {
            assert!(v.get(field).is_some(), "missing {field} in {line}");
        }
        assert_eq!(v["seed"], i as u64);
        assert_eq!(v["yellow"], "offensive");
        assert_eq!(v["blue"], "formation:DDA");
        assert!(v["frames"].as_u64().unwrap() >= 360);
    }
}

#[test]
fn bad_arguments_exit_2_with_a_clear_message() {
    for (args, says) in [
        (&["play", "--yellow", "attack"][..], "unknown team 'attack'"),
        (&["play", "--blue", "formation:GXA"][..], "'X' is not a role"),
        (&["play", "--half-secs", "0"][..], "more than 0 seconds"),
        (&["play", "--half-secs", "-3"][..], "more than 0 seconds"),
        (&["play", "--matches", "0"][..], "0"),
    ] {
        let out = coach(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(says), "{args:?}: {err}");
    }
}

#[test]
fn a_physics_file_sets_the_match_physics_and_a_bad_one_is_refused() {
    let dir = std::env::temp_dir().join(format!("coach-play-physics-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = |name: &str, text: &str| {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        path.to_string_lossy().into_owned()
    };
    let digest = |physics: Option<&str>| {
        let mut args = vec!["play", "--half-secs", "10", "--seed", "3", "--json", "--yellow", "balanced"];
        args.extend(physics.map(|p| ["--physics", p]).into_iter().flatten());
        let out = coach(&args);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
        v["digest"].as_str().expect("a digest").to_owned()
    };
    let default = digest(None);
    assert_eq!(digest(Some(&file("empty.json", "{}"))), default, "an empty file is FIRASim's physics");
    let json = digest(Some(&file("slippery.json", r#"{"ball_friction": 0.2}"#)));
    assert_ne!(json, default, "the file's ball friction is used");
    assert_eq!(digest(Some(&file("slippery.toml", "ball_friction = 0.2\n"))), json, "TOML says the same");
    for (path, says) in [
        (file("typo.json", r#"{"ball_fricton": 0.2}"#), "is not a PhysicsConfig"),
        (dir.join("missing.json").to_string_lossy().into_owned(), "reading physics file"),
    ] {
        let out = coach(&["play", "--half-secs", "1", "--physics", &path]);
        assert!(!out.status.success(), "{path}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(says), "{path}: {err}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn vision_dropout_latency_and_lead_change_the_match_and_what_cannot_be_played_is_refused() {
    let digest = |extra: &[&str]| {
        let mut args = vec!["play", "--half-secs", "10", "--seed", "3", "--json", "--yellow", "balanced"];
        args.extend(extra);
        let out = coach(&args);
        assert!(out.status.success(), "{extra:?}: {}", String::from_utf8_lossy(&out.stderr));
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
        v["digest"].as_str().expect("a digest").to_owned()
    };
    let whole = digest(&[]);
    assert_eq!(digest(&["--vision-hold-ms", "0"]), whole, "with nothing missing the hold changes nothing");
    let gaps = digest(&["--vision-dropout", "0.1"]);
    assert_ne!(gaps, whole);
    assert_eq!(digest(&["--vision-dropout", "0.1", "--vision-gap-frames", "3"]), gaps, "gaps of 3 frames by default");
    assert_ne!(digest(&["--vision-dropout", "0.1", "--vision-hold-ms", "0"]), gaps, "unbridged gaps stop the teams");
    let late = digest(&["--vision-latency-frames", "2"]);
    assert_ne!(late, whole, "the teams play on frames two frames old");
    assert_eq!(digest(&["--vision-latency-frames", "2"]), late);
    assert_eq!(digest(&["--vision-latency-frames", "0"]), whole);
    assert_ne!(digest(&["--vision-latency-frames", "2", "--vision-lead-ms", "33"]), late, "the teams lead the frames");
    assert_eq!(digest(&["--vision-lead-ms", "0"]), whole);
    for (args, says) in [
        (&["--vision-dropout", "0.95"][..], "outside 0..=0.9"),
        (&["--vision-dropout", "0.1", "--vision-gap-frames", "0.5"][..], "at least 1 frame"),
        (&["--vision-hold-ms", "0", "--record", "never.rec"][..], "cannot be recorded"),
        (&["--vision-latency-frames", "61"][..], "longest latency, 60 frames"),
        (&["--vision-lead-ms", "201"][..], "longest lead, 200 ms"),
    ] {
        let out = coach(&[&["play", "--half-secs", "1"][..], args].concat());
        assert!(!out.status.success(), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(says), "{args:?}: {err}");
    }
}
