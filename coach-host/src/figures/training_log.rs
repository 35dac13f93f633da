//! Training logs as the figures read them: the JSONL files `coach train` writes (one
//! `EpisodeLog` object a line), of which [`EpisodeEntry`] keeps the fields the figures use, and
//! the moving average drawn over the learning curves.

use std::path::Path;

use super::FigureError;
use serde::Deserialize;

/// Episodes in the trailing moving average drawn over each learning curve.
pub const MOVING_AVERAGE_WINDOW: usize = 50;

/// One episode of a training log: the fields the figures use.
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
pub struct EpisodeEntry {
    /// Episode number, from 0.
    pub episode: u32,
    /// The opponent of the episode.
    pub opponent: String,
    /// Sum of the rewards.
    pub episode_return: f64,
    /// Goals the learner scored.
    pub goals_for: u32,
    /// Goals the learner conceded.
    pub goals_against: u32,
    /// Penalties called against the learner.
    pub penalties: u32,
    /// Mean loss of the gradient steps logged with the episode (the critic's for DDPG).
    #[serde(default)]
    pub loss: Option<f64>,
    /// Mean actor loss (DDPG).
    #[serde(default)]
    pub actor_loss: Option<f64>,
    /// Mean loss of the second critic (DDPG with twin critics).
    #[serde(default)]
    pub second_critic_loss: Option<f64>,
    /// Mean value of the sampled actions (logs written since whole-match training).
    #[serde(default)]
    pub value_mean: Option<f64>,
    /// Mean TD target (idem).
    #[serde(default)]
    pub td_target_mean: Option<f64>,
    /// The episode's return term by term (idem).
    #[serde(default)]
    pub reward_terms: Option<TermsEntry>,
}

/// An episode's return term by term.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq)]
pub struct TermsEntry {
    /// The ball-potential term.
    pub potential: f64,
    /// Goals scored and conceded.
    pub goals: f64,
    /// Penalties committed.
    pub penalties: f64,
    /// Attack faults committed.
    pub faults: f64,
    /// Robots whose role a decision changed (logs since the term exists).
    #[serde(default)]
    pub role_changes: f64,
}

impl EpisodeEntry {
    /// Goals for less goals against.
    pub fn goal_difference(&self) -> i64 {
        i64::from(self.goals_for) - i64::from(self.goals_against)
    }
}

/// Parses a training log's text; `source` names it in errors. Blank lines are skipped. A last
/// line that has no newline yet and does not parse is taken as still being written by a running
/// trainer and skipped; any other bad line is an error naming `source` and the line number.
pub fn parse_log(text: &str, source: &str) -> Result<Vec<EpisodeEntry>, FigureError> {
    let lines: Vec<&str> = text.lines().collect();
    let mut entries = Vec::with_capacity(lines.len());
    for (i, line) in lines.iter().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        match serde_json::from_str::<EpisodeEntry>(line) {
            Ok(entry) => entries.push(entry),
            Err(_) if i + 1 == lines.len() && !text.ends_with('\n') => {
                eprintln!("{source} line {}: incomplete last line skipped (is the run still writing?)", i + 1);
            }
            Err(cause) => return Err(FigureError::LogLine { source_name: source.to_string(), line: i + 1, cause }),
        }
    }
    Ok(entries)
}

/// Reads a training log (`NAME.train.jsonl`).
pub fn read_log(path: &Path) -> Result<Vec<EpisodeEntry>, FigureError> {
    let text = std::fs::read_to_string(path).map_err(|cause| FigureError::ReadLog { path: path.into(), cause })?;
    parse_log(&text, &path.display().to_string())
}

/// The trailing moving average: element `i` is the mean of `values[i + 1 - w ..= i]` with
/// `w = min(window, i + 1)`, so the curve starts at the first value and has the input's length.
pub fn moving_average(values: &[f64], window: usize) -> Vec<f64> {
    let window = window.max(1);
    let mut sum = 0.0;
    let mut out = Vec::with_capacity(values.len());
    for (i, v) in values.iter().enumerate() {
        sum += v;
        if i >= window {
            sum -= values[i - window];
        }
        out.push(sum / (i + 1).min(window) as f64);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::train::run::EpisodeLog;

    /// One line as the trainer writes it.
    fn log_line(episode: u32, goals_for: u32, goals_against: u32) -> String {
        let entry = EpisodeLog {
            episode,
            opponent: "balanced".into(),
            seed: 7,
            episode_return: 100.0 * (goals_for as f32 - goals_against as f32) - 3.5,
            reward_terms: coach_core::reward::RewardTerms {
                potential: -3.5,
                goals: 100.0 * (goals_for as f32 - goals_against as f32),
                penalties: 0.0,
                faults: 0.0,
                role_changes: 0.0,
            },
            goals_for,
            goals_against,
            penalties: episode % 3,
            loss: 0.25,
            actor_loss: Some(0.5),
            second_critic_loss: Some(0.75),
            value_mean: 2.0,
            td_target_mean: 2.5,
            exploration: 0.9,
            formation_counts: [1; coach_core::formation::FORMATION_COUNT],
            total_steps: 600,
            gradient_steps: 10,
            wall_seconds: 1.5,
        };
        serde_json::to_string(&entry).unwrap()
    }

    #[test]
    fn the_log_parser_reads_what_the_trainer_writes() {
        let text = format!("{}\n\n{}\n", log_line(0, 1, 3), log_line(1, 4, 0));
        let entries = parse_log(&text, "run.train.jsonl").unwrap();
        assert_eq!(entries.len(), 2);
        assert_eq!(
            (entries[1].episode, entries[1].goals_for, entries[1].goals_against, entries[1].penalties),
            (1, 4, 0, 1)
        );
        assert_eq!(entries[0].goal_difference(), -2);
        assert_eq!(entries[0].episode_return, -203.5);
        assert_eq!(entries[0].opponent, "balanced");
        assert_eq!(
            (entries[0].loss, entries[0].actor_loss, entries[0].second_critic_loss),
            (Some(0.25), Some(0.5), Some(0.75))
        );
        assert_eq!((entries[0].value_mean, entries[0].td_target_mean), (Some(2.0), Some(2.5)));
        assert_eq!(entries[0].reward_terms.map(|t| t.goals), Some(-200.0));
        let old =
            r#"{"episode":3,"opponent":"balanced","episode_return":1.5,"goals_for":1,"goals_against":0,"penalties":0}"#;
        let entry = &parse_log(old, "old.train.jsonl").unwrap()[0];
        assert_eq!((entry.loss, entry.value_mean, entry.reward_terms), (None, None, None), "older logs still read");
    }

    #[test]
    fn the_log_parser_names_the_bad_line() {
        let text =
            format!("{}\n{}\n{{\"episode\": \"x\"}}\n{}\n", log_line(0, 1, 1), log_line(1, 1, 1), log_line(2, 1, 1));
        let err = format!("{:#}", parse_log(&text, "models/x.train.jsonl").unwrap_err());
        assert!(err.contains("models/x.train.jsonl line 3"), "{err}");
        let half_written = format!("{}\n{}", log_line(0, 1, 1), &log_line(1, 1, 1)[..20]);
        assert_eq!(parse_log(&half_written, "live").unwrap().len(), 1);
        let path = std::env::temp_dir().join(format!("coach-no-such-log-{}.jsonl", std::process::id()));
        assert!(format!("{:#}", read_log(&path).unwrap_err()).contains("coach-no-such-log"));
    }

    #[test]
    fn the_moving_average_trails_and_keeps_the_length() {
        assert_eq!(moving_average(&[2.0, 4.0, 6.0, 8.0], 2), vec![2.0, 3.0, 5.0, 7.0]);
        assert_eq!(moving_average(&[1.0, 2.0, 3.0], 50), vec![1.0, 1.5, 2.0]);
        assert!(moving_average(&[], 50).is_empty());
    }
}
