//! The model card's side of `coach eval`: reading a card (`PATH.json` beside an `onnx:PATH`
//! model), the training facts the report quotes from it, and the `"evaluation"` field
//! `--update-card` writes into it, every other field kept.

use std::path::{Path, PathBuf};

use serde_json::{Value, json};

use super::{MatchOutcome, OpponentSummary, top_formations};
use crate::train::error::TrainError;
use crate::train::run::write_json_atomically;
use crate::vision_args::VisionArgs;

/// Why a model card could not be read or updated.
#[non_exhaustive]
#[derive(Debug, thiserror::Error)]
pub enum CardError {
    /// The card could not be read.
    #[error("reading the model card {}: {cause}", path.display())]
    Read {
        /// The card.
        path: PathBuf,
        /// The operating system's reason.
        cause: std::io::Error,
    },
    /// The card is not JSON.
    #[error("the model card {} is not valid JSON: {cause}", path.display())]
    Json {
        /// The card.
        path: PathBuf,
        /// serde_json's reason.
        cause: serde_json::Error,
    },
    /// The card is JSON, but not an object.
    #[error("the model card {} is not a JSON object", .0.display())]
    NotObject(PathBuf),
    /// A summary that does not serialise (never the case for the types here).
    #[error("the evaluation does not serialise: {0}")]
    Serialise(serde_json::Error),
    /// The updated card could not be written.
    #[error("updating the model card: {0}")]
    Write(TrainError),
}

/// Reads a model card as JSON.
pub fn read_card(path: &Path) -> Result<Value, CardError> {
    let text = std::fs::read_to_string(path).map_err(|cause| CardError::Read { path: path.into(), cause })?;
    let card: Value = serde_json::from_str(&text).map_err(|cause| CardError::Json { path: path.into(), cause })?;
    if !card.is_object() {
        return Err(CardError::NotObject(path.into()));
    }
    Ok(card)
}

/// Replaces the card's `"evaluation"` field with `evaluation`, keeping every other field: reads
/// the card again, changes that one field and writes it through a temporary file and a rename.
pub fn update_card(path: &Path, evaluation: Value) -> Result<(), CardError> {
    let mut card = read_card(path)?;
    card["evaluation"] = evaluation;
    write_json_atomically(path, &card).map_err(CardError::Write)
}

/// How one evaluation run was made, as its card's `"evaluation"` field records it.
#[derive(Clone, Copy, Debug)]
pub struct RunFacts<'a> {
    /// The command line of the run.
    pub command: &'a str,
    /// Matches against each opponent.
    pub matches: u32,
    /// Length of each half in seconds.
    pub half_secs: f32,
    /// Seed of the first match against each opponent.
    pub seed: u64,
    /// Simulated vision: dropout, latency, the teams' lead and hold (recorded only when not the
    /// default).
    pub vision: VisionArgs,
}

/// The `"evaluation"` field of a model card: the run, the policy, and each opponent's summary
/// with its most played formations.
pub fn evaluation_json(
    run: &RunFacts<'_>,
    policy: &str,
    results: &[(OpponentSummary, Vec<MatchOutcome>)],
) -> Result<Value, CardError> {
    let opponents = results
        .iter()
        .map(|(s, outcomes)| {
            let mut v = serde_json::to_value(s).map_err(CardError::Serialise)?;
            let top: Vec<Value> =
                top_formations(outcomes, 5).into_iter().map(|(f, p)| json!({ "formation": f, "share": p })).collect();
            v["top_formations"] = Value::Array(top);
            Ok(v)
        })
        .collect::<Result<Vec<_>, CardError>>()?;
    let mut evaluation = json!({
        "policy": policy,
        "command": run.command,
        "simulator": "coach-rl",
        "matches": run.matches,
        "half_secs": run.half_secs,
        "seed": run.seed,
        "colours": "policy yellow in even matches, blue in odd ones",
        "opponents": opponents,
    });
    run.vision.record_in(&mut evaluation);
    Ok(evaluation)
}

fn text(v: &Value) -> String {
    match v {
        Value::Null => "—".to_string(),
        Value::String(s) => s.clone(),
        Value::Number(n) if n.is_f64() => n.as_f64().map_or_else(|| n.to_string(), |x| format!("{x:.1}")),
        other => other.to_string(),
    }
}

/// The training facts of a card, as (what, value) in the order the report lists them; a field
/// the card lacks reads "—".
pub fn training_facts(card: &Value) -> Vec<(&'static str, String)> {
    let t = &card["training"];
    let wall = match t["wall_seconds"].as_f64() {
        Some(s) => format!("{s:.0} s ({:.1} min)", s / 60.0),
        None => "—".to_string(),
    };
    let trials = t["trials"].as_array().map_or(0, Vec::len);
    let shipped = match t["selected_episode"].as_u64() {
        Some(e) => format!("the best of {trials} greedy trials, at episode {e}"),
        None => "the last".to_string(),
    };
    let mut facts = vec![
        ("algorithm", text(&card["algorithm"])),
        ("network (layer widths)", text(&card["network"]["dims"])),
        ("parameters", text(&card["network"]["parameters"])),
        ("episodes", text(&t["episodes"])),
        ("network shipped", shipped),
        ("wall time", wall),
        ("decisions", text(&t["decisions"])),
        ("decisions/s", text(&t["decisions_per_sec"])),
        ("gradient steps", text(&t["gradient_steps"])),
        ("gradient steps/s", text(&t["gradient_steps_per_sec"])),
        ("seed", text(&t["seed"])),
        ("training opponents", text(&t["config"]["opponents"])),
        ("half length in training, s", text(&t["config"]["env"]["half_secs"])),
        ("git commit (of the checkout the run started in)", text(&t["git_commit"])),
        ("uncommitted changes in that checkout", text(&t["git_dirty"])),
        ("log", text(&t["log"])),
        ("command", format!("`{}`", text(&t["command"]))),
    ];
    if card["algorithm"] == "ddqn" {
        // Cards from before `action_values` existed are joint networks.
        let values = match t["config"]["action_values"].as_str() {
            Some("per_robot") => "a value per robot and role, summed into each formation's (shipped as 27)",
            _ => "one per formation (the paper's)",
        };
        facts.insert(2, ("Q-values", values.to_string()));
    }
    let env = &t["config"]["env"];
    if let Some(frames) = env["vision_latency_frames"].as_u64() {
        facts.push(("vision latency in training, frames", frames.to_string()));
    }
    if let Some(lead_us) = env["vision_lead_us"].as_u64() {
        facts.push(("vision lead in training (run it with the same), µs", lead_us.to_string()));
    }
    facts
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::summarize;

    fn outcome(team: u16, opp: u16) -> MatchOutcome {
        let mut formation_frames = vec![0; coach_core::formation::FORMATION_COUNT];
        formation_frames[3] = 100;
        MatchOutcome {
            seed: 0,
            policy_yellow: true,
            team_goals: team,
            opponent_goals: opp,
            penalties: 1,
            formation_frames,
        }
    }

    #[test]
    fn updating_the_card_keeps_every_other_field() {
        let dir = std::env::temp_dir().join(format!("coach-card-{}-update", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("m.json");
        let card =
            json!({ "name": "m", "network": { "dims": [168, 27] }, "training": { "seed": 3 }, "evaluation": null });
        std::fs::write(&path, serde_json::to_string_pretty(&card).unwrap()).unwrap();
        let results: Vec<_> = ["balanced", "ball-coach"]
            .iter()
            .map(|name| {
                let o = vec![outcome(3, 1), outcome(0, 2), outcome(1, 1)];
                (summarize(name, &o), o)
            })
            .collect();
        let run = RunFacts {
            command: "coach eval --policy onnx:m.onnx",
            matches: 3,
            half_secs: 5.0,
            seed: 40,
            vision: VisionArgs::DEFAULT,
        };
        update_card(&path, evaluation_json(&run, "onnx:m.onnx", &results).unwrap()).unwrap();
        let after = read_card(&path).unwrap();
        for field in ["name", "network", "training"] {
            assert_eq!(after[field], card[field], "{field}");
        }
        assert_eq!(after["evaluation"]["matches"], 3);
        assert_eq!(after["evaluation"]["policy"], "onnx:m.onnx");
        assert_eq!(after["evaluation"]["opponents"][1]["opponent"], "ball-coach");
        assert_eq!(after["evaluation"]["opponents"][0]["top_formations"][0]["share"], 1.0);
        assert!(!dir.join("m.json.tmp").exists());
        std::fs::write(&path, "[1, 2]").unwrap();
        assert!(update_card(&path, Value::Null).is_err());
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn the_training_facts_read_the_card_and_mark_what_is_missing() {
        let card = json!({
            "algorithm": "ddpg",
            "training": { "episodes": 800, "wall_seconds": 1459.7, "decisions_per_sec": 164.4, "command": "coach train ddpg" },
        });
        let facts = training_facts(&card);
        let get = |name: &str| facts.iter().find(|(n, _)| *n == name).unwrap().1.clone();
        assert_eq!(get("episodes"), "800");
        assert_eq!(get("wall time"), "1460 s (24.3 min)");
        assert_eq!(get("decisions/s"), "164.4");
        assert_eq!(get("command"), "`coach train ddpg`");
        assert_eq!(get("git commit (of the checkout the run started in)"), "—");
        assert_eq!(get("uncommitted changes in that checkout"), "—");
        assert_eq!(get("network shipped"), "the last", "a card without trials");
        let selected = json!({ "training": { "selected_episode": 200, "trials": [{}, {}, {}] } });
        let facts = training_facts(&selected);
        let shipped = &facts.iter().find(|(n, _)| *n == "network shipped").unwrap().1;
        assert_eq!(shipped, "the best of 3 greedy trials, at episode 200");
        assert!(!facts.iter().any(|(n, _)| *n == "Q-values"), "only a DDQN card says how its Q-values are made");
        let per_robot = json!({ "algorithm": "ddqn", "training": { "config": { "action_values": "per_robot" } } });
        let q = |card: &Value| training_facts(card).iter().find(|(n, _)| *n == "Q-values").unwrap().1.clone();
        assert!(q(&per_robot).starts_with("a value per robot and role"));
        assert_eq!(q(&json!({ "algorithm": "ddqn" })), "one per formation (the paper's)");
    }
}
