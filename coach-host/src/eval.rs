//! `coach eval`: full matches of a frozen policy against a list of opponents, summarised the way
//! the Coach-RL paper's tables are: team score mean (std) × opponent score mean (std), with wins,
//! draws, losses, the win/loss ratio and penalties committed per match.
//!
//! Match `i` against an opponent uses seed `seed + i` (the default base is far from anything a
//! training run draws) and the policy plays yellow in even matches and blue in odd ones, so
//! neither colour nor the first kick-off favours it. Matches run in parallel over the cores.
//!
//! With `--out DIR` it also writes every match (`eval.json`) and the evaluation's figures
//! (action distribution, penalties–goals; [`crate::figures`]) into DIR, learning curves from
//! each `--log`, and with `--report` the markdown report `results.md` ([`report`]). Everything a
//! run writes for an `onnx:PATH` policy carries PATH's file stem (`eval-NAME.json`,
//! `results-NAME.md`, ...) so that two models can share one folder.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use coach_core::formation::{FORMATION_COUNT, Formation};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde::Serialize;

use self::report::ReportInput;
use crate::figures::{self, EpisodeEntry};
use crate::sim::game::{self, MatchConfig, MatchResult};
use crate::sim::referee::RefereeConfig;
use crate::team::TeamSpec;

pub mod report;

/// Seed of the first evaluation match unless `--seed` says otherwise.
pub const DEFAULT_EVAL_SEED: u64 = 1_000_000;

/// Arguments of `coach eval`.
#[derive(Debug, clap::Args)]
pub struct EvalArgs {
    /// The policy evaluated: onnx:PATH or any team name.
    #[arg(long)]
    pub policy: TeamSpec,
    /// Opponents, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "balanced,offensive,heavily-offensive,ball-coach")]
    pub opponents: Vec<TeamSpec>,
    /// Matches against each opponent.
    #[arg(long, default_value_t = 30, value_parser = clap::value_parser!(u32).range(1..))]
    pub matches: u32,
    /// Seed of the first match; match i uses seed + i.
    #[arg(long, default_value_t = DEFAULT_EVAL_SEED)]
    pub seed: u64,
    /// Length of each half in seconds.
    #[arg(long, default_value_t = 300.0, value_parser = crate::cli::positive_seconds, allow_negative_numbers = true)]
    pub half_secs: f32,
    /// One JSON object per opponent on standard output instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Also write `eval.json` (every match) and the figures into this directory.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// A training log (`NAME.train.jsonl`) to draw learning curves from, into --out; repeat it to
    /// draw several runs in one figure.
    #[arg(long = "log", requires = "out")]
    pub logs: Vec<PathBuf>,
    /// Also write the results report `results.md` into --out.
    #[arg(long, requires = "out")]
    pub report: bool,
    /// Write the summaries into the `"evaluation"` field of the model card `PATH.json` beside an
    /// onnx:PATH policy.
    #[arg(long)]
    pub update_card: bool,
}

/// One match from the policy's side.
#[derive(Clone, Debug, Serialize)]
pub struct MatchOutcome {
    /// Seed of the match.
    pub seed: u64,
    /// Whether the policy played yellow.
    pub policy_yellow: bool,
    /// Goals the policy's team scored.
    pub team_goals: u16,
    /// Goals the opponent scored.
    pub opponent_goals: u16,
    /// Penalties called against the policy's team.
    pub penalties: u16,
    /// Frames each formation was in force for the policy's team, by action index.
    pub formation_frames: Vec<u32>,
}

/// The summary against one opponent, in the paper's form.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct OpponentSummary {
    /// The opponent.
    pub opponent: String,
    /// Matches played.
    pub matches: u32,
    /// Mean goals of the policy's team.
    pub team_mean: f64,
    /// Standard deviation of the team's goals (sample, n − 1).
    pub team_std: f64,
    /// Mean goals of the opponent.
    pub opp_mean: f64,
    /// Standard deviation of the opponent's goals.
    pub opp_std: f64,
    /// Matches won.
    pub wins: u32,
    /// Matches drawn.
    pub draws: u32,
    /// Matches lost.
    pub losses: u32,
    /// Wins per loss (`null` in JSON when nothing was lost).
    pub win_loss_ratio: Option<f64>,
    /// Penalties committed per match by the policy's team.
    pub penalties_mean: f64,
}

/// Mean and sample standard deviation.
pub fn mean_std(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    if values.is_empty() {
        return (0.0, 0.0);
    }
    let mean = values.iter().sum::<f64>() / n;
    let var = if values.len() > 1 { values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0) } else { 0.0 };
    (mean, var.sqrt())
}

/// The paper-style summary of a set of matches against `opponent`.
pub fn summarize(opponent: &str, outcomes: &[MatchOutcome]) -> OpponentSummary {
    let team: Vec<f64> = outcomes.iter().map(|o| f64::from(o.team_goals)).collect();
    let opp: Vec<f64> = outcomes.iter().map(|o| f64::from(o.opponent_goals)).collect();
    let (team_mean, team_std) = mean_std(&team);
    let (opp_mean, opp_std) = mean_std(&opp);
    let wins = outcomes.iter().filter(|o| o.team_goals > o.opponent_goals).count() as u32;
    let losses = outcomes.iter().filter(|o| o.team_goals < o.opponent_goals).count() as u32;
    let penalties: Vec<f64> = outcomes.iter().map(|o| f64::from(o.penalties)).collect();
    OpponentSummary {
        opponent: opponent.to_string(),
        matches: outcomes.len() as u32,
        team_mean,
        team_std,
        opp_mean,
        opp_std,
        wins,
        draws: outcomes.len() as u32 - wins - losses,
        losses,
        win_loss_ratio: (losses > 0).then(|| f64::from(wins) / f64::from(losses)),
        penalties_mean: mean_std(&penalties).0,
    }
}

fn outcome(result: &MatchResult, policy_yellow: bool) -> MatchOutcome {
    let (team_goals, opponent_goals, penalties, side) = if policy_yellow {
        (result.goals_yellow, result.goals_blue, result.penalties_yellow, 0)
    } else {
        (result.goals_blue, result.goals_yellow, result.penalties_blue, 1)
    };
    MatchOutcome {
        seed: result.seed,
        policy_yellow,
        team_goals,
        opponent_goals,
        penalties,
        formation_frames: result.formation_frames[side].to_vec(),
    }
}

/// Plays `matches` matches of `policy` against `opponent`.
pub fn play_against(
    policy: &TeamSpec,
    opponent: &TeamSpec,
    matches: u32,
    seed: u64,
    half_secs: f32,
    bar: &ProgressBar,
) -> Vec<MatchOutcome> {
    (0..matches)
        .into_par_iter()
        .map(|i| {
            let config = MatchConfig {
                seed: seed + u64::from(i),
                referee: RefereeConfig { half_secs, ..RefereeConfig::default() },
                ..MatchConfig::default()
            };
            let policy_yellow = i % 2 == 0;
            let result = if policy_yellow {
                game::play(config, policy.build(), opponent.build())
            } else {
                game::play(config, opponent.build(), policy.build())
            };
            bar.inc(1);
            outcome(&result, policy_yellow)
        })
        .collect()
}

/// The formations most played, as (letters, share of frames), most played first.
pub fn top_formations(outcomes: &[MatchOutcome], count: usize) -> Vec<(String, f64)> {
    let mut frames = [0u64; FORMATION_COUNT];
    for o in outcomes {
        for (total, f) in frames.iter_mut().zip(&o.formation_frames) {
            *total += u64::from(*f);
        }
    }
    let all = frames.iter().sum::<u64>().max(1) as f64;
    let mut ranked: Vec<(String, f64)> = frames
        .iter()
        .enumerate()
        .filter(|(_, f)| **f > 0)
        .map(|(i, f)| (Formation::from_index(i as u8).map_or_else(|| "?".into(), |x| x.to_string()), *f as f64 / all))
        .collect();
    ranked.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    ranked.truncate(count);
    ranked
}

/// The tag a run's files carry: `-NAME` for an `onnx:…/NAME.onnx` policy, else nothing.
pub fn file_tag(policy: &TeamSpec) -> String {
    match policy {
        TeamSpec::Learned(l) => l.path.file_stem().map(|s| format!("-{}", s.to_string_lossy())).unwrap_or_default(),
        _ => String::new(),
    }
}

/// The model card beside an `onnx:PATH` policy (`PATH.json`), if that file exists.
pub fn card_path(policy: &TeamSpec) -> Option<PathBuf> {
    match policy {
        TeamSpec::Learned(l) => Some(l.path.with_extension("json")).filter(|p| p.is_file()),
        _ => None,
    }
}

/// The name of a training run in a legend: its log's file name less `.train.jsonl` (or `.jsonl`).
pub fn log_name(path: &Path) -> String {
    let name = path.file_name().map_or_else(|| path.display().to_string(), |n| n.to_string_lossy().to_string());
    let short = name.strip_suffix(".train.jsonl").or_else(|| name.strip_suffix(".jsonl")).unwrap_or(&name);
    short.to_string()
}

/// What `run` writes into `--out`: every match, the figures, the report; returns the files.
fn write_outputs(
    args: &EvalArgs,
    dir: &Path,
    input: &ReportInput<'_>,
    logs: &[(String, Vec<EpisodeEntry>)],
) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let tag = file_tag(&args.policy);
    let results = input.results;
    let json: Vec<_> = results
        .iter()
        .map(|(s, o)| serde_json::json!({ "summary": s, "top_formations": top_formations(o, 5), "matches": o }))
        .collect();
    let doc = serde_json::json!({ "policy": input.policy, "seed": args.seed, "half_secs": args.half_secs, "opponents": json });
    let eval_json = dir.join(format!("eval{tag}.json"));
    std::fs::write(&eval_json, serde_json::to_string_pretty(&doc)? + "\n")
        .with_context(|| format!("writing {}", eval_json.display()))?;
    let per_opponent: Vec<(&str, &[MatchOutcome])> =
        results.iter().map(|(s, o)| (s.opponent.as_str(), o.as_slice())).collect();
    let stem = |name: &str| dir.join(format!("{name}{tag}"));
    let mut drawn = vec![
        (
            "Action distribution".to_string(),
            figures::action_distribution(&per_opponent, 5, input.policy, &stem("action-distribution"))?,
        ),
        (
            "Penalties and goal difference".to_string(),
            figures::penalties_goals(&per_opponent, input.policy, &stem("penalties-goals"))?,
        ),
    ];
    if !logs.is_empty() {
        let runs: Vec<(&str, &[EpisodeEntry])> = logs.iter().map(|(n, e)| (n.as_str(), e.as_slice())).collect();
        drawn.push(("Learning curves".to_string(), figures::learning_curves(&runs, &stem("learning-curves"))?));
    }
    let mut written = vec![eval_json];
    written.extend(drawn.iter().flat_map(|(_, files)| files.iter().cloned()));
    if args.report {
        let path = dir.join(if tag.is_empty() { "results.md".to_string() } else { format!("results{tag}.md") });
        let text = report::render(&ReportInput { figures: &drawn, ..*input });
        std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))?;
        written.push(path);
    }
    Ok(written)
}

/// Runs `coach eval`. Everything that can be refused (the logs, the card) is read before the
/// first match.
pub fn run(args: &EvalArgs) -> Result<()> {
    if args.opponents.is_empty() {
        bail!("name at least one opponent");
    }
    let card_file = card_path(&args.policy);
    if args.update_card && card_file.is_none() {
        bail!("--update-card needs an onnx:PATH policy with its model card (PATH with the extension .json) beside it");
    }
    let card = match &card_file {
        Some(path) if args.report || args.update_card => Some(report::read_card(path)?),
        _ => None,
    };
    let logs = args.logs.iter().map(|p| Ok((log_name(p), figures::read_log(p)?))).collect::<Result<Vec<_>>>()?;
    let total = u64::from(args.matches) * args.opponents.len() as u64;
    let bar = if args.json { ProgressBar::hidden() } else { ProgressBar::new(total) };
    bar.set_style(ProgressStyle::with_template("{bar:40} {pos}/{len} matches, {elapsed} elapsed, eta {eta}")?);
    let mut results = Vec::new();
    for opponent in &args.opponents {
        let outcomes = play_against(&args.policy, opponent, args.matches, args.seed, args.half_secs, &bar);
        results.push((summarize(&opponent.to_string(), &outcomes), outcomes));
    }
    bar.finish_and_clear();
    let policy = args.policy.to_string();
    let command = report::command_line();
    let input = ReportInput {
        policy: &policy,
        command: &command,
        matches: args.matches,
        half_secs: args.half_secs,
        seed: args.seed,
        results: &results,
        figures: &[],
        card: card.as_ref(),
    };
    let mut written = match &args.out {
        Some(dir) => write_outputs(args, dir, &input, &logs)?,
        None => Vec::new(),
    };
    if let (true, Some(path)) = (args.update_card, &card_file) {
        report::update_card(path, report::evaluation_json(&input)?)?;
        written.push(path.clone());
    }
    if args.json {
        for (s, _) in &results {
            println!("{}", serde_json::to_string(s)?);
        }
        for path in &written {
            eprintln!("wrote {}", path.display());
        }
        return Ok(());
    }
    println!(
        "{} against each opponent, {} matches, 2 × {} s, seeds {}..",
        args.policy, args.matches, args.half_secs, args.seed
    );
    println!(
        "{:<22} {:>14}   {:>14}  {:>4} {:>4} {:>4} {:>6} {:>9}  top formations",
        "opponent", "team", "opponent", "won", "drew", "lost", "W/L", "penalties"
    );
    for (s, outcomes) in &results {
        let ratio = s.win_loss_ratio.map_or_else(|| "∞".to_string(), |r| format!("{r:.2}"));
        let top: Vec<String> =
            top_formations(outcomes, 3).iter().map(|(f, p)| format!("{f} {:.0}%", p * 100.0)).collect();
        println!(
            "{:<22} {:>5.2} ({:>5.2}) × {:>5.2} ({:>5.2})  {:>4} {:>4} {:>4} {:>6} {:>9.2}  {}",
            s.opponent,
            s.team_mean,
            s.team_std,
            s.opp_mean,
            s.opp_std,
            s.wins,
            s.draws,
            s.losses,
            ratio,
            s.penalties_mean,
            top.join(", ")
        );
    }
    for path in &written {
        println!("wrote {}", path.display());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn outcome(team: u16, opp: u16, penalties: u16) -> MatchOutcome {
        MatchOutcome {
            seed: 0,
            policy_yellow: true,
            team_goals: team,
            opponent_goals: opp,
            penalties,
            formation_frames: vec![0; 27],
        }
    }

    #[test]
    fn the_summary_is_the_papers_table_row() {
        let outcomes = [outcome(3, 1, 0), outcome(1, 1, 2), outcome(0, 2, 1), outcome(4, 0, 1)];
        let s = summarize("balanced", &outcomes);
        assert_eq!((s.wins, s.draws, s.losses), (2, 1, 1));
        assert_eq!(s.team_mean, 2.0);
        assert!((s.team_std - (10.0f64 / 3.0).sqrt()).abs() < 1e-12);
        assert_eq!(s.opp_mean, 1.0);
        assert!((s.opp_std - (2.0f64 / 3.0).sqrt()).abs() < 1e-12);
        assert_eq!(s.win_loss_ratio, Some(2.0));
        assert_eq!(s.penalties_mean, 1.0);
        assert_eq!(summarize("x", &[outcome(1, 0, 0)]).win_loss_ratio, None);
    }

    #[test]
    fn the_json_has_the_documented_fields() {
        let v = serde_json::to_value(summarize("offensive", &[outcome(2, 1, 0)])).unwrap();
        for field in [
            "opponent",
            "matches",
            "team_mean",
            "team_std",
            "opp_mean",
            "opp_std",
            "wins",
            "draws",
            "losses",
            "penalties_mean",
        ] {
            assert!(v.get(field).is_some(), "{field} missing in {v}");
        }
    }

    #[test]
    fn evaluation_is_reproducible_and_alternates_colours() {
        let bar = ProgressBar::hidden();
        let policy = TeamSpec::Fixed("DAA".parse().unwrap());
        let a = play_against(&policy, &TeamSpec::BallCoach, 4, 5, 5.0, &bar);
        let b = play_against(&policy, &TeamSpec::BallCoach, 4, 5, 5.0, &bar);
        assert_eq!(summarize("ball-coach", &a), summarize("ball-coach", &b));
        assert_eq!(a.iter().map(|o| o.policy_yellow).collect::<Vec<_>>(), vec![true, false, true, false]);
        let frames: u32 = a[0].formation_frames.iter().sum();
        assert_eq!(a[0].formation_frames[usize::from("DAA".parse::<Formation>().unwrap().index())], frames);
        let top = top_formations(&a, 3);
        assert_eq!(top, vec![("DAA".to_string(), 1.0)]);
    }
}
