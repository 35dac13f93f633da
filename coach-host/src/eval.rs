//! `coach eval`: full matches of one or more frozen policies against a list of opponents,
//! summarised the way the Coach-RL paper's tables are: team score mean (std) × opponent score
//! mean (std), with wins, draws, losses, the win/loss ratio and penalties committed per match.
//!
//! Match `i` against an opponent uses seed `seed + i` (the default base is far from anything a
//! training run draws), for every policy alike, and the policy plays yellow in even matches and
//! blue in odd ones, so neither colour nor the first kick-off favours it. Matches run in
//! parallel over the cores.
//!
//! With `--out DIR` it also writes every match of every policy (`eval.json`) and each policy's
//! figures (action distribution, penalties–goals, and learning curves from its `--log`;
//! [`crate::figures`]) into DIR, each file carrying the policy's name (an `onnx:…/NAME.onnx`
//! model's file stem, else the team name) so that several models share one folder; with
//! `--report` the one markdown report `DIR/results.md` for all of them ([`report`]); with
//! `--update-card` each model's card gets its `"evaluation"` from the same run ([`card`]).

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde::Serialize;

use serde_json::Value;

use self::card::RunFacts;
use crate::figures::{self, EpisodeEntry};
pub use crate::outcome::{MatchOutcome, top_formations};
use crate::sim::game::{self, MatchConfig, MatchResult};
use crate::team::TeamSpec;
use crate::vision_args::VisionArgs;

pub mod card;
mod outputs;
pub mod paper;
pub mod report;
pub mod targets;

/// Seed of the first evaluation match unless `--seed` says otherwise.
pub const DEFAULT_EVAL_SEED: u64 = 1_000_000;

/// Arguments of `coach eval`.
#[derive(Debug, clap::Args)]
pub struct EvalArgs {
    /// A policy to evaluate: onnx:PATH or any team name. Repeat the flag, or separate policies
    /// with commas, to evaluate several in one run; each meets the same seeds.
    #[arg(long = "policy", value_name = "SPEC", required = true, value_delimiter = ',')]
    pub policies: Vec<TeamSpec>,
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
    #[arg(long, default_value_t = 300.0, value_parser = crate::arg_values::positive_seconds, allow_negative_numbers = true)]
    pub half_secs: f32,
    #[command(flatten)]
    pub vision: VisionArgs,
    /// One JSON object per (policy, opponent) on standard output instead of the tables, each
    /// with the summary's fields and `policy` (and `vision`, when not the default).
    #[arg(long)]
    pub json: bool,
    /// Also write `eval.json` (every match) and each policy's figures into this directory.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Training logs (`NAME.train.jsonl`) to draw learning curves from, into --out; repeat the
    /// flag or separate logs with commas. With one policy, every log is drawn in its figure; with
    /// several, give one log per policy in the --policy order (an empty entry for a policy
    /// without one), e.g. `--log models/ddqn.train.jsonl,models/ddpg.train.jsonl`.
    #[arg(long = "log", value_name = "LOG", requires = "out", value_delimiter = ',')]
    pub logs: Vec<PathBuf>,
    /// Also write the one results report `results.md` for every policy into --out.
    #[arg(long, requires = "out")]
    pub report: bool,
    /// Write each policy's summaries into the `"evaluation"` field of its model card `PATH.json`
    /// beside its onnx:PATH model; every policy must have one.
    #[arg(long)]
    pub update_card: bool,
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

/// Plays `matches` matches of `policy` against `opponent`: match `i` is `first` with seed
/// `first.seed + i`.
pub fn play_against(
    policy: &TeamSpec,
    opponent: &TeamSpec,
    matches: u32,
    first: MatchConfig,
    bar: &ProgressBar,
) -> Vec<MatchOutcome> {
    (0..matches)
        .into_par_iter()
        .map(|i| {
            let config = MatchConfig { seed: first.seed + u64::from(i), ..first };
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

/// The win/loss ratio as the tables print it: "—" with neither wins nor losses, "∞" with wins
/// and no losses.
pub(crate) fn win_loss_text(s: &OpponentSummary) -> String {
    match s.win_loss_ratio {
        _ if s.wins + s.losses == 0 => "—".to_string(),
        Some(r) => format!("{r:.2}"),
        None => "∞".to_string(),
    }
}

/// The `count` most played formations as "XYZ 55%, ..." (empty when none was played).
pub(crate) fn top_formations_text(outcomes: &[MatchOutcome], count: usize) -> String {
    let top: Vec<String> =
        top_formations(outcomes, count).iter().map(|(f, p)| format!("{f} {:.0}%", p * 100.0)).collect();
    top.join(", ")
}

/// The name a policy's files and report section carry before de-duplication: an
/// `onnx:…/NAME.onnx` model's file stem, else the team name with `:`, `/` and `\` as `-`.
fn base_name(policy: &TeamSpec) -> String {
    match policy {
        TeamSpec::Learned(l) => l.path.file_stem().map_or_else(|| "model".to_string(), |s| s.to_string_lossy().into()),
        other => other.to_string().replace([':', '/', '\\'], "-"),
    }
}

/// The names of the policies of one run, in order: each one's base name (an ONNX model's file stem, else the team's name), with `-2`, `-3`, … added
/// to a name already taken, so that no two policies' files collide.
pub fn policy_names(policies: &[TeamSpec]) -> Vec<String> {
    let mut names: Vec<String> = Vec::with_capacity(policies.len());
    for policy in policies {
        let base = base_name(policy);
        let mut name = base.clone();
        let mut n = 1;
        while names.contains(&name) {
            n += 1;
            name = format!("{base}-{n}");
        }
        names.push(name);
    }
    names
}

/// The training logs of each of `policies` policies, from `--log`: all of them for a single
/// policy; with several, none or exactly one each (an empty path: none for that policy).
pub fn pair_logs(policies: usize, logs: &[PathBuf]) -> Result<Vec<Vec<PathBuf>>, crate::run::UsageError> {
    let given = |p: &PathBuf| !p.as_os_str().is_empty();
    if policies == 1 {
        return Ok(vec![logs.iter().filter(|p| given(p)).cloned().collect()]);
    }
    if logs.is_empty() {
        return Ok(vec![Vec::new(); policies]);
    }
    if logs.len() != policies {
        return Err(crate::run::UsageError(format!(
            "{} --log entries for {policies} policies: give one per policy, in the --policy order (an empty entry for none)",
            logs.len()
        )));
    }
    Ok(logs.iter().map(|p| if given(p) { vec![p.clone()] } else { Vec::new() }).collect())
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

/// One policy of a run: what it is, what it brings (card, logs) and what it played.
#[derive(Debug)]
pub struct PolicyRun {
    /// The policy.
    pub spec: TeamSpec,
    /// Its name in file names and the report ([`policy_names`]).
    pub name: String,
    /// Its model card's path, if it has one.
    pub card_path: Option<PathBuf>,
    /// Its model card, when the run reports or updates it.
    pub card: Option<Value>,
    /// Its training logs, as (legend name, episodes).
    pub logs: Vec<(String, Vec<EpisodeEntry>)>,
    /// The summary and the matches against each opponent, in the order played.
    pub results: Vec<(OpponentSummary, Vec<MatchOutcome>)>,
}

/// Everything of the run that can be refused (a log, a card) is read here, before any match.
fn prepare(args: &EvalArgs) -> Result<Vec<PolicyRun>> {
    let logs = pair_logs(args.policies.len(), &args.logs)?;
    let names = policy_names(&args.policies);
    let mut runs = Vec::with_capacity(args.policies.len());
    for ((spec, name), log_paths) in args.policies.iter().zip(names).zip(logs) {
        let card_path = card_path(spec);
        if args.update_card && card_path.is_none() {
            bail!(
                "--update-card needs an onnx:PATH policy with its model card (PATH with the extension .json) beside it; {spec} has none"
            );
        }
        let card = match &card_path {
            Some(path) if args.report || args.update_card => Some(card::read_card(path)?),
            _ => None,
        };
        let logs = log_paths.iter().map(|p| Ok((log_name(p), figures::read_log(p)?))).collect::<Result<Vec<_>>>()?;
        runs.push(PolicyRun { spec: spec.clone(), name, card_path, card, logs, results: Vec::new() });
    }
    Ok(runs)
}

fn print_table(args: &EvalArgs, run: &PolicyRun) {
    println!(
        "{} against each opponent, {} matches, 2 × {} s, seeds {}..",
        run.spec, args.matches, args.half_secs, args.seed
    );
    if !args.vision.is_default() {
        println!("{}", args.vision.describe());
    }
    println!(
        "{:<22} {:>14}   {:>14}  {:>4} {:>4} {:>4} {:>6} {:>9}  top formations",
        "opponent", "team", "opponent", "won", "drew", "lost", "W/L", "penalties"
    );
    for (s, outcomes) in &run.results {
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
            win_loss_text(s),
            s.penalties_mean,
            top_formations_text(outcomes, 3)
        );
    }
}

/// Runs `coach eval`. Everything that can be refused (the vision flags, the logs, the cards) is
/// checked before the first match.
pub fn run(args: &EvalArgs) -> Result<()> {
    if args.opponents.is_empty() {
        bail!("name at least one opponent");
    }
    if game::last_seed(args.seed, args.matches).is_none() {
        bail!("--seed {} with --matches {} runs past the largest seed, {}", args.seed, args.matches, u64::MAX);
    }
    let first = args.vision.apply(MatchConfig::timed(args.seed, args.half_secs)).map_err(crate::run::UsageError)?;
    let mut runs = prepare(args)?;
    let total = u64::from(args.matches) * args.opponents.len() as u64 * runs.len() as u64;
    let bar = if args.json { ProgressBar::hidden() } else { ProgressBar::new(total) };
    bar.set_style(ProgressStyle::with_template("{bar:40} {pos}/{len} matches, {elapsed} elapsed, eta {eta}")?);
    for run in &mut runs {
        for opponent in &args.opponents {
            let outcomes = play_against(&run.spec, opponent, args.matches, first, &bar);
            run.results.push((summarize(&opponent.to_string(), &outcomes), outcomes));
        }
    }
    bar.finish_and_clear();
    let command = report::command_line();
    let facts = RunFacts {
        command: &command,
        matches: args.matches,
        half_secs: args.half_secs,
        seed: args.seed,
        vision: args.vision,
    };
    let mut written = match &args.out {
        Some(dir) => outputs::write_outputs(dir, &facts, &runs, args.report)?,
        None => Vec::new(),
    };
    if args.update_card {
        for run in &runs {
            if let Some(path) = &run.card_path {
                card::update_card(path, card::evaluation_json(&facts, &run.spec.to_string(), &run.results)?)?;
                written.push(path.clone());
            }
        }
    }
    if args.json {
        for run in &runs {
            for (s, _) in &run.results {
                let mut v = serde_json::to_value(s)?;
                v["policy"] = Value::String(run.spec.to_string());
                args.vision.record_in(&mut v);
                println!("{}", serde_json::to_string(&v)?);
            }
        }
        for path in &written {
            eprintln!("wrote {}", path.display());
        }
        return Ok(());
    }
    for (i, run) in runs.iter().enumerate() {
        if i > 0 {
            println!();
        }
        print_table(args, run);
    }
    for path in &written {
        println!("wrote {}", path.display());
    }
    Ok(())
}

#[cfg(test)]
mod tests;
