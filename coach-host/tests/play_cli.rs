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
