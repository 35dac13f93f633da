//! `coach eval` end to end, with short matches: `--out` writes every match and the figures,
//! `--log` adds learning curves, `--report` writes `results.md` beside the paper's numbers,
//! `--update-card` fills a model card's `"evaluation"` and keeps the rest; bad requests are
//! refused before any match is played.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use coach_host::train::run::EpisodeLog;

fn coach(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_coach")).args(args).output().expect("run coach")
}

fn dir(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("eval_cli").join(test);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn stdout(out: &Output) -> String {
    assert!(out.status.success(), "coach failed: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn stderr(out: &Output, code: i32) -> String {
    assert_eq!(out.status.code(), Some(code), "stdout: {}", String::from_utf8_lossy(&out.stdout));
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!err.contains("panicked"), "{err}");
    err
}

fn write_log(path: &Path, episodes: u32) {
    let lines: String = (0..episodes)
        .map(|episode| {
            let entry = EpisodeLog {
                episode,
                opponent: "balanced".into(),
                seed: u64::from(episode),
                episode_return: episode as f32 * 2.0 - 100.0,
                goals_for: episode % 5,
                goals_against: 2,
                penalties: episode % 2,
                loss: 0.1,
                actor_loss: None,
                exploration: 0.5,
                formation_counts: [2; coach_core::formation::FORMATION_COUNT],
                total_steps: u64::from(episode) * 300,
                gradient_steps: u64::from(episode) * 10,
                wall_seconds: f64::from(episode),
            };
            serde_json::to_string(&entry).unwrap() + "\n"
        })
        .collect();
    std::fs::write(path, lines).unwrap();
}

fn assert_nonempty(path: &Path) {
    let len = std::fs::metadata(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).len();
    assert!(len > 0, "{} is empty", path.display());
}

#[test]
fn eval_out_with_report_and_logs_writes_the_figures_and_the_report() {
    let dir = dir("report");
    let log = dir.join("ddqn.train.jsonl");
    write_log(&log, 60);
    let out = dir.join("out");
    let (log_arg, out_arg) = (log.to_str().unwrap(), out.to_str().unwrap());
    let text = stdout(&coach(&[
        "eval",
        "--policy",
        "formation:DAA",
        "--opponents",
        "balanced,ball-coach",
        "--matches",
        "2",
        "--half-secs",
        "5",
        "--out",
        out_arg,
        "--report",
        "--log",
        log_arg,
    ]));
    assert!(text.contains("wrote") && text.contains("results.md"), "{text}");
    for name in ["action-distribution", "penalties-goals", "learning-curves"] {
        assert_nonempty(&out.join(format!("{name}.png")));
        assert_nonempty(&out.join(format!("{name}.svg")));
    }
    let eval: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("eval.json")).unwrap()).unwrap();
    assert_eq!(eval["opponents"].as_array().unwrap().len(), 2);
    let report = std::fs::read_to_string(out.join("results.md")).unwrap();
    for needle in [
        "# Evaluation of `formation:DAA`",
        "--half-secs 5",
        "- matches: 2 against each opponent, 2 halves of 5 s",
        "| balanced | **this policy**, 2 matches |",
        "| ball-coach | **this policy**, 2 matches |",
        "| | paper DDQN, FIRASim, v balanced (GDA) | 4.27 (1.52) × 1.82 (1.44) |",
        "| | paper DDPG, FIRASim, v LARC 2019 5th place | 3.38 (1.40) × 2.48 (1.27) | 14/9/7 |",
        "not ours",
        "![Action distribution](action-distribution.png)",
        "![Penalties and goal difference](penalties-goals.png)",
        "![Learning curves](learning-curves.png)",
        "No model card",
    ] {
        assert!(report.contains(needle), "missing {needle:?} in\n{report}");
    }
}

#[test]
fn eval_update_card_fills_the_evaluation_and_keeps_the_other_fields() {
    let dir = dir("card");
    let model = dir.join("m.onnx");
    let model_arg = model.to_str().unwrap();
    stdout(&coach(&["model", "random", "--mapping", "q", "--seed", "4", "-o", model_arg]));
    let card = serde_json::json!({
        "name": "m",
        "algorithm": "ddqn",
        "network": { "dims": [168, 128, 128, 27], "parameters": 41_115 },
        "training": { "episodes": 7, "seed": 4, "command": "coach train ddqn" },
        "evaluation": null,
    });
    std::fs::write(dir.join("m.json"), serde_json::to_string_pretty(&card).unwrap()).unwrap();
    let out = dir.join("out");
    let policy = format!("onnx:{model_arg}");
    let args = ["eval", "--policy", &policy, "--opponents", "balanced", "--matches", "2", "--half-secs", "5", "--out"];
    stdout(&coach(&[&args[..], &[out.to_str().unwrap(), "--report", "--update-card"]].concat()));
    let after: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("m.json")).unwrap()).unwrap();
    for field in ["name", "algorithm", "network", "training"] {
        assert_eq!(after[field], card[field], "{field} changed");
    }
    assert_eq!(after["evaluation"]["matches"], 2);
    assert_eq!(after["evaluation"]["opponents"][0]["opponent"], "balanced");
    assert_eq!(after["evaluation"]["opponents"][0]["matches"], 2);
    assert!(out.join("eval-m.json").is_file() && out.join("action-distribution-m.png").is_file());
    let report = std::fs::read_to_string(out.join("results-m.md")).unwrap();
    assert!(report.contains("paper DDQN (same algorithm)"), "{report}");
    assert!(report.contains("- episodes: 7") && report.contains("- command: `coach train ddqn`"), "{report}");
}

#[test]
fn eval_refuses_bad_requests_before_any_match() {
    let dir = dir("refused");
    let out = dir.join("out");
    let out_arg = out.to_str().unwrap();
    let base = ["eval", "--policy", "formation:DAA", "--matches", "2", "--half-secs", "5"];
    let err = stderr(&coach(&[&base[..], &["--report"]].concat()), 2);
    assert!(err.contains("--out"), "{err}");
    let err = stderr(&coach(&[&base[..], &["--update-card"]].concat()), 1);
    assert!(err.contains("--update-card needs an onnx:PATH policy"), "{err}");
    let log = dir.join("bad.train.jsonl");
    write_log(&log, 3);
    let mut text = std::fs::read_to_string(&log).unwrap();
    text.push_str("{\"episode\": 3}\n");
    std::fs::write(&log, text).unwrap();
    let err = stderr(&coach(&[&base[..], &["--out", out_arg, "--log", log.to_str().unwrap()]].concat()), 1);
    assert!(err.contains("bad.train.jsonl line 4"), "{err}");
    assert!(!out.exists(), "nothing is written for a refused request");
}
