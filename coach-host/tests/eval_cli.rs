//! `coach eval` end to end, with short matches: `--out` writes every match and each policy's
//! figures under its name, `--log` adds learning curves, `--report` writes the one `results.md`
//! beside the paper's numbers, for one policy or several in one run, `--update-card` fills each
//! model card's `"evaluation"` and keeps the rest, `--json` prints one object per (policy,
//! opponent), the same seed gives the same report, simulated vision dropout is recorded where
//! the evaluation is written; bad requests are refused before any match.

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
                reward_terms: coach_core::reward::RewardTerms {
                    potential: episode as f32 * 2.0,
                    goals: -100.0,
                    penalties: 0.0,
                    faults: 0.0,
                    role_changes: -0.1,
                },
                goals_for: episode % 5,
                goals_against: 2,
                penalties: episode % 2,
                loss: 0.1,
                actor_loss: None,
                second_critic_loss: None,
                value_mean: 1.0 + episode as f32 * 0.01,
                td_target_mean: 1.1 + episode as f32 * 0.01,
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
        assert_nonempty(&out.join(format!("{name}-formation-DAA.png")));
        assert_nonempty(&out.join(format!("{name}-formation-DAA.svg")));
    }
    assert_nonempty(&out.join("training-diagnostics-ddqn.png"));
    assert_nonempty(&out.join("training-diagnostics-ddqn.svg"));
    let eval: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("eval.json")).unwrap()).unwrap();
    assert_eq!(eval["policies"][0]["policy"], "formation:DAA");
    assert_eq!(eval["policies"][0]["opponents"].as_array().unwrap().len(), 2);
    let report = std::fs::read_to_string(out.join("results.md")).unwrap();
    for needle in [
        "# Results: `formation:DAA` against the paper's opponents",
        "--half-secs 5",
        "Each policy played 2 full matches (2 halves of 5 s)",
        "| balanced | **formation-DAA**, 2 matches |",
        "| ball-coach | **formation-DAA**, 2 matches |",
        "| | paper DDQN, FIRASim, v balanced (GDA) | 4.27 (1.52) × 1.82 (1.44) |",
        "| | paper DDPG, FIRASim, v LARC 2019 5th place | 3.38 (1.40) × 2.48 (1.27) | 14–9–7 |",
        "not ours",
        "![Action distribution](action-distribution-formation-DAA.png)",
        "![Penalties and goal difference](penalties-goals-formation-DAA.png)",
        "![Learning curves](learning-curves-formation-DAA.png)",
        "(training-diagnostics-ddqn.png)",
        "No model card",
    ] {
        assert!(report.contains(needle), "missing {needle:?} in\n{report}");
    }
}

/// A seeded random model `dir/m.onnx` with `card` as its card; returns its spec.
fn model_with_card(dir: &Path, card: &serde_json::Value) -> String {
    let model = dir.join("m.onnx");
    let model_arg = model.to_str().unwrap();
    stdout(&coach(&["model", "random", "--mapping", "q", "--seed", "4", "-o", model_arg]));
    std::fs::write(dir.join("m.json"), serde_json::to_string_pretty(card).unwrap()).unwrap();
    format!("onnx:{model_arg}")
}

#[test]
fn eval_update_card_fills_the_evaluation_and_keeps_the_other_fields() {
    let dir = dir("card");
    let card = serde_json::json!({
        "name": "m",
        "algorithm": "ddqn",
        "network": { "dims": [168, 128, 128, 27], "parameters": 41_115 },
        "training": { "episodes": 7, "seed": 4, "command": "coach train ddqn" },
        "evaluation": null,
    });
    let policy = model_with_card(&dir, &card);
    let out = dir.join("out");
    let args = ["eval", "--policy", &policy, "--opponents", "balanced", "--matches", "2", "--half-secs", "5", "--out"];
    stdout(&coach(&[&args[..], &[out.to_str().unwrap(), "--report", "--update-card"]].concat()));
    let after: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("m.json")).unwrap()).unwrap();
    for field in ["name", "algorithm", "network", "training"] {
        assert_eq!(after[field], card[field], "{field} changed");
    }
    assert_eq!(after["evaluation"]["matches"], 2);
    assert_eq!(after["evaluation"]["opponents"][0]["opponent"], "balanced");
    assert_eq!(after["evaluation"]["opponents"][0]["matches"], 2);
    assert!(out.join("eval.json").is_file() && out.join("action-distribution-m.png").is_file());
    let report = std::fs::read_to_string(out.join("results.md")).unwrap();
    assert!(report.contains("| | paper DDQN, FIRASim, v balanced (GDA)"), "{report}");
    assert!(!report.contains("| | paper DDPG"), "a DDQN card is shown beside the paper's DDQN only: {report}");
    assert!(report.contains("- episodes: 7") && report.contains("- command: `coach train ddqn`"), "{report}");
}

#[test]
fn vision_dropout_latency_and_lead_are_played_and_written_where_the_evaluation_goes() {
    let dir = dir("vision");
    let policy = model_with_card(&dir, &serde_json::json!({ "name": "m", "algorithm": "ddqn", "evaluation": null }));
    let out = dir.join("out");
    let base = ["eval", "--policy", &policy, "--opponents", "balanced", "--matches", "2", "--half-secs", "5"];
    let vision = [
        "--vision-dropout",
        "0.1",
        "--vision-gap-frames",
        "4",
        "--vision-latency-frames",
        "2",
        "--vision-lead-ms",
        "33",
    ];
    let table = stdout(&coach(&[&base[..], &vision[..]].concat()));
    assert!(table.contains("missing from vision in 10.0 % of frames (gaps of 4 frames"), "{table}");
    assert!(
        table.contains("reaching the teams 2 frames (33 ms) late, the teams leading each frame by 33 ms"),
        "{table}"
    );
    let written = [&base[..], &vision[..], &["--out", out.to_str().unwrap(), "--report", "--update-card"]].concat();
    stdout(&coach(&written));
    let after: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("m.json")).unwrap()).unwrap();
    let expected = serde_json::json!({
        "dropout_fraction": 0.1, "mean_gap_frames": 4.0, "latency_frames": 2, "lead_ms": 33, "hold_ms": 100
    });
    assert_eq!(after["evaluation"]["vision"], expected);
    let matches: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("eval.json")).unwrap()).unwrap();
    assert_eq!(matches["vision"], expected);
    let report = std::fs::read_to_string(out.join("results.md")).unwrap();
    assert!(report.contains("- vision: each object missing from vision in 10.0 %"), "{report}");
    stdout(&coach(&[&base[..], &["--update-card"]].concat()));
    let plain: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("m.json")).unwrap()).unwrap();
    assert!(plain["evaluation"].get("vision").is_none(), "the default vision is not written: {plain}");
    let refused = dir.join("refused");
    let err =
        stderr(&coach(&[&base[..], &["--vision-dropout", "0.95", "--out", refused.to_str().unwrap()]].concat()), 2);
    assert!(err.contains("outside 0..=0.9"), "{err}");
    let unreachable = ["--vision-dropout", "0.8", "--vision-gap-frames", "2", "--out", refused.to_str().unwrap()];
    let err = stderr(&coach(&[&base[..], &unreachable[..]].concat()), 2);
    assert!(err.contains("cannot be reached"), "{err}");
    let err = stderr(
        &coach(&[&base[..], &["--vision-latency-frames", "61", "--out", refused.to_str().unwrap()]].concat()),
        2,
    );
    assert!(err.contains("more than the longest latency, 60 frames"), "{err}");
    assert!(!refused.exists(), "nothing is written for a refused request");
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
    let two = ["eval", "--policy", "formation:DAA,balanced", "--matches", "2", "--half-secs", "5", "--out", out_arg];
    let err = stderr(&coach(&[&two[..], &["--log", "a.train.jsonl"]].concat()), 2);
    assert!(err.contains("1 --log entries for 2 policies"), "{err}");
    let log = dir.join("bad.train.jsonl");
    write_log(&log, 3);
    let mut text = std::fs::read_to_string(&log).unwrap();
    text.push_str("{\"episode\": 3}\n");
    std::fs::write(&log, text).unwrap();
    let err = stderr(&coach(&[&base[..], &["--out", out_arg, "--log", log.to_str().unwrap()]].concat()), 1);
    assert!(err.contains("bad.train.jsonl line 4"), "{err}");
    assert!(!out.exists(), "nothing is written for a refused request");
}

/// Two seeded random models, each with its card and its log, in `dir`; returns their specs.
fn two_models(dir: &Path) -> [String; 2] {
    ["ddqn", "ddpg"].map(|name| {
        let model = dir.join(format!("{name}.onnx"));
        let mapping = if name == "ddqn" { "q" } else { "ddpg" };
        stdout(&coach(&["model", "random", "--mapping", mapping, "--seed", "3", "-o", model.to_str().unwrap()]));
        let card = serde_json::json!({
            "name": name,
            "algorithm": name,
            "training": { "episodes": 40, "wall_seconds": 90.0, "decisions_per_sec": 123.4, "command": format!("coach train {name}") },
            "evaluation": null,
        });
        std::fs::write(dir.join(format!("{name}.json")), serde_json::to_string_pretty(&card).unwrap()).unwrap();
        write_log(&dir.join(format!("{name}.train.jsonl")), 30);
        format!("onnx:{}", model.display())
    })
}

fn eval_two(dir: &Path, models: &[String; 2], out: &Path, extra: &[&str]) -> Output {
    let logs = format!("{0}/ddqn.train.jsonl,{0}/ddpg.train.jsonl", dir.display());
    let base = [
        "eval",
        "--policy",
        &models[0],
        "--policy",
        &models[1],
        "--opponents",
        "balanced,ball-coach",
        "--matches",
        "2",
        "--half-secs",
        "10",
        "--seed",
        "77",
        "--out",
        out.to_str().unwrap(),
        "--report",
        "--log",
        &logs,
    ];
    coach(&[&base[..], extra].concat())
}

#[test]
fn two_policies_share_one_report_with_both_tables_and_their_figures() {
    let dir = dir("two");
    let models = two_models(&dir);
    let out = dir.join("out");
    let json = stdout(&eval_two(&dir, &models, &out, &["--json", "--update-card"]));
    let lines: Vec<serde_json::Value> = json.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    let pairs: Vec<(&str, &str)> =
        lines.iter().map(|v| (v["policy"].as_str().unwrap(), v["opponent"].as_str().unwrap())).collect();
    let expected: Vec<(&str, &str)> =
        models.iter().flat_map(|m| [(m.as_str(), "balanced"), (m.as_str(), "ball-coach")]).collect();
    assert_eq!(pairs, expected, "one object per (policy, opponent), in order");
    assert!(lines.iter().all(|v| v["matches"] == 2 && v.get("team_mean").is_some()), "{json}");
    let report = std::fs::read_to_string(out.join("results.md")).unwrap();
    for name in ["ddqn", "ddpg"] {
        for needle in [
            format!("## {name}: `onnx:"),
            format!("| balanced | **{name}**, 2 matches |"),
            format!("| ball-coach | **{name}**, 2 matches |"),
            format!("| {name} | "),
            format!("- command: `coach train {name}`"),
        ] {
            assert!(report.contains(&needle), "missing {needle:?} in\n{report}");
        }
    }
    for needle in [
        "| | paper DDQN, FIRASim, v balanced (GDA) | 4.27 (1.52) × 1.82 (1.44) |",
        "| | paper DDPG, FIRASim, v balanced (GDA) | 6.10 (1.86) × 1.62 (1.12) |",
        "- wall time: 90 s (1.5 min)",
        "- decisions/s: 123.4",
        "![Learning curves of every model](learning-curves.png)",
    ] {
        assert!(report.contains(needle), "missing {needle:?} in\n{report}");
    }
    let links: Vec<&str> = report.split("](").skip(1).filter_map(|rest| rest.split(')').next()).collect();
    assert_eq!(links.len(), 2 * 4 * 2 + 2, "four figures a model and the shared curves, PNG and SVG: {links:?}");
    for link in links {
        assert_nonempty(&out.join(link));
    }
    let eval: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("eval.json")).unwrap()).unwrap();
    assert_eq!(eval["policies"].as_array().unwrap().len(), 2);
    assert_eq!(eval["policies"][1]["name"], "ddpg");
    for (name, model) in ["ddqn", "ddpg"].iter().zip(&models) {
        let card: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join(format!("{name}.json"))).unwrap()).unwrap();
        assert_eq!(card["evaluation"]["policy"], model.as_str());
        assert_eq!(card["evaluation"]["seed"], 77);
        assert_eq!(card["training"]["episodes"], 40, "the rest of the card is kept");
        let ours = &lines[if *name == "ddqn" { 0 } else { 2 }];
        assert_eq!(card["evaluation"]["opponents"][0]["team_mean"], ours["team_mean"], "the card is from the same run");
    }
}

#[test]
fn the_same_seed_gives_the_same_report() {
    let dir = dir("same-seed");
    let models = two_models(&dir);
    let (first, second) = (dir.join("first"), dir.join("second"));
    stdout(&eval_two(&dir, &models, &first, &[]));
    stdout(&eval_two(&dir, &models, &second, &[]));
    let read = |out: &Path| {
        let text = std::fs::read_to_string(out.join("results.md")).unwrap();
        text.replace(out.to_str().unwrap(), "OUT")
    };
    let (a, b) = (read(&first), read(&second));
    assert!(a.contains("**ddqn**, 2 matches"), "{a}");
    assert_eq!(a, b);
}
