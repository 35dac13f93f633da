//! What `coach eval --out DIR` writes: `eval.json` with every match of every policy, each
//! policy's figures under its own name (`action-distribution-NAME`, `penalties-goals-NAME`,
//! `learning-curves-NAME`, and `training-diagnostics-LOG` for each log with update figures, PNG
//! and SVG), all learning curves in one `learning-curves` figure when
//! two or more policies brought a log, and with `--report` the one report `results.md`.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

use super::card::RunFacts;
use super::report::{self, FigureFiles, ModelReport, ReportInput};
use super::{MatchOutcome, PolicyRun, top_formations};
use crate::figures::{self, EpisodeEntry};

/// Name of the report in DIR.
pub const REPORT_FILE: &str = "results.md";

/// Name of the file with every match in DIR.
pub const MATCHES_FILE: &str = "eval.json";

fn write_matches(dir: &Path, facts: &RunFacts<'_>, runs: &[PolicyRun]) -> Result<PathBuf> {
    let policies: Vec<_> = runs
        .iter()
        .map(|run| {
            let opponents: Vec<_> = run
                .results
                .iter()
                .map(|(s, o)| serde_json::json!({ "summary": s, "top_formations": top_formations(o, 5), "matches": o }))
                .collect();
            serde_json::json!({ "policy": run.spec.to_string(), "name": run.name, "opponents": opponents })
        })
        .collect();
    let mut doc = serde_json::json!({
        "command": facts.command,
        "seed": facts.seed,
        "matches": facts.matches,
        "half_secs": facts.half_secs,
        "policies": policies,
    });
    facts.vision.record_in(&mut doc);
    let path = dir.join(MATCHES_FILE);
    std::fs::write(&path, serde_json::to_string_pretty(&doc)? + "\n")
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(path)
}

fn policy_figures(dir: &Path, run: &PolicyRun) -> Result<Vec<FigureFiles>> {
    let per_opponent: Vec<(&str, &[MatchOutcome])> =
        run.results.iter().map(|(s, o)| (s.opponent.as_str(), o.as_slice())).collect();
    let stem = |figure: &str| dir.join(format!("{figure}-{}", run.name));
    let policy = run.spec.to_string();
    let mut drawn = vec![
        (
            "Action distribution".to_string(),
            figures::action_distribution(&per_opponent, 5, &policy, &stem("action-distribution"))?,
        ),
        (
            "Penalties and goal difference".to_string(),
            figures::penalties_goals(&per_opponent, &policy, &stem("penalties-goals"))?,
        ),
    ];
    if !run.logs.is_empty() {
        let logs: Vec<(&str, &[EpisodeEntry])> = run.logs.iter().map(|(n, e)| (n.as_str(), e.as_slice())).collect();
        drawn.push(("Learning curves".to_string(), figures::learning_curves(&logs, &stem("learning-curves"))?));
        for (log_name, entries) in run.logs.iter().filter(|(_, e)| figures::has_diagnostics(e)) {
            let stem = dir.join(format!("training-diagnostics-{log_name}"));
            let files = figures::training_diagnostics(log_name, entries, &stem)?;
            drawn.push((
                format!("Training diagnostics of {log_name}: losses, values and TD targets, reward terms"),
                files,
            ));
        }
    }
    Ok(drawn)
}

/// Writes everything into `dir` and returns the files written.
pub fn write_outputs(dir: &Path, facts: &RunFacts<'_>, runs: &[PolicyRun], report: bool) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let mut written = vec![write_matches(dir, facts, runs)?];
    let per_policy = runs.iter().map(|run| policy_figures(dir, run)).collect::<Result<Vec<_>>>()?;
    let mut shared = Vec::new();
    if runs.iter().filter(|run| !run.logs.is_empty()).count() > 1 {
        let logs: Vec<(&str, &[EpisodeEntry])> =
            runs.iter().flat_map(|run| run.logs.iter().map(|(n, e)| (n.as_str(), e.as_slice()))).collect();
        shared.push((
            "Learning curves of every model".to_string(),
            figures::learning_curves(&logs, &dir.join("learning-curves"))?,
        ));
    }
    for (_, files) in per_policy.iter().flatten().chain(&shared) {
        written.extend(files.iter().cloned());
    }
    if report {
        let policies: Vec<String> = runs.iter().map(|run| run.spec.to_string()).collect();
        let models: Vec<ModelReport<'_>> = runs
            .iter()
            .zip(&policies)
            .zip(&per_policy)
            .map(|((run, policy), figures)| ModelReport {
                policy,
                name: &run.name,
                results: &run.results,
                figures,
                card: run.card.as_ref(),
            })
            .collect();
        let text = report::render(&ReportInput { run: *facts, models: &models, figures: &shared });
        let path = dir.join(REPORT_FILE);
        std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))?;
        written.push(path);
    }
    Ok(written)
}
