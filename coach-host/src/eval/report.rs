//! The results report of `coach eval --report`: a markdown file with the command line, the
//! environment (no dates, so the same run writes the same file), the paper-style table beside the
//! Coach-RL paper's own FIRASim numbers, the figures and the training summary from the model card;
//! and the `"evaluation"` field `--update-card` writes into that card.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use serde_json::{Value, json};

use super::{MatchOutcome, OpponentSummary, top_formations};
use crate::train::run::write_json_atomically;

/// One row of the paper's results tables (FIRASim, 30 matches each, mean (std) goals a match).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PaperRow {
    /// `"DDQN"` or `"DDPG"`.
    pub algorithm: &'static str,
    /// Our name of the comparable opponent (`coach eval --opponents`).
    pub opponent: &'static str,
    /// The paper's name of it.
    pub paper_opponent: &'static str,
    /// Mean and standard deviation of the policy's goals.
    pub team: (f64, f64),
    /// Mean and standard deviation of the opponent's goals.
    pub opp: (f64, f64),
    /// Matches won and lost, where the paper gives them.
    pub won_lost: Option<(u32, u32)>,
}

const fn row(
    algorithm: &'static str,
    opponent: &'static str,
    paper: &'static str,
    t: (f64, f64),
    o: (f64, f64),
) -> PaperRow {
    PaperRow { algorithm, opponent, paper_opponent: paper, team: t, opp: o, won_lost: None }
}

/// Matches behind each of the paper's rows.
pub const PAPER_MATCHES: u32 = 30;

/// The paper's results (shared/reference/vsss.md, "Results, 30 matches each"): Table I against
/// the fixed formations, Table II against the LARC 2019 team, which picked formations from the
/// ball's position with the same skills (our `ball-coach`).
pub const PAPER_RESULTS: [PaperRow; 8] = [
    row("DDQN", "heavily-offensive", "heavily aggressive (AAA)", (2.55, 2.07), (4.17, 2.16)),
    row("DDQN", "offensive", "aggressive (GAA)", (2.03, 1.29), (2.75, 1.77)),
    row("DDQN", "balanced", "balanced (GDA)", (4.27, 1.52), (1.82, 1.44)),
    row("DDPG", "heavily-offensive", "heavily aggressive (AAA)", (3.41, 1.84), (3.41, 1.88)),
    row("DDPG", "offensive", "aggressive (GAA)", (2.62, 1.34), (3.06, 1.52)),
    row("DDPG", "balanced", "balanced (GDA)", (6.10, 1.86), (1.62, 1.12)),
    row("DDQN", "ball-coach", "LARC 2019 5th place", (2.51, 1.69), (2.89, 1.39)),
    PaperRow {
        won_lost: Some((14, 7)),
        ..row("DDPG", "ball-coach", "LARC 2019 5th place", (3.38, 1.40), (2.48, 1.27))
    },
];

/// The paper's rows comparable with matches against `opponent` (our name): DDQN, then DDPG.
pub fn paper_rows(opponent: &str) -> Vec<&'static PaperRow> {
    PAPER_RESULTS.iter().filter(|r| r.opponent == opponent).collect()
}

/// Everything a report says.
#[derive(Clone, Copy, Debug)]
pub struct ReportInput<'a> {
    /// The policy evaluated, as named on the command line.
    pub policy: &'a str,
    /// The command line that ran the evaluation.
    pub command: &'a str,
    /// Matches against each opponent.
    pub matches: u32,
    /// Length of each half in seconds.
    pub half_secs: f32,
    /// Seed of the first match against each opponent.
    pub seed: u64,
    /// The summary and the matches against each opponent, in the order played.
    pub results: &'a [(OpponentSummary, Vec<MatchOutcome>)],
    /// The figures written, each as (title, files): the first `.png` is shown, the `.svg` linked.
    pub figures: &'a [(String, Vec<PathBuf>)],
    /// The model card beside the policy, if there is one.
    pub card: Option<&'a Value>,
}

/// The command line of this process, each argument shell-quoted where it needs it.
pub fn command_line() -> String {
    std::env::args().map(|a| shell_quote(&a)).collect::<Vec<_>>().join(" ")
}

fn shell_quote(arg: &str) -> String {
    let plain = !arg.is_empty() && arg.chars().all(|c| c.is_ascii_alphanumeric() || "-_./:=,+@%".contains(c));
    if plain { arg.to_string() } else { format!("'{}'", arg.replace('\'', r"'\''")) }
}

fn ratio(r: Option<f64>) -> String {
    r.map_or_else(|| "∞".to_string(), |r| format!("{r:.2}"))
}

/// A link to a file in the report's folder (its name, spaces escaped).
fn link(path: &Path) -> String {
    path.file_name().map_or_else(String::new, |n| n.to_string_lossy().replace(' ', "%20"))
}

fn our_row(s: &OpponentSummary) -> String {
    format!(
        "| {} | **this policy**, {} matches | {:.2} ({:.2}) × {:.2} ({:.2}) | {}/{}/{} | {} | {:.2} |",
        s.opponent,
        s.matches,
        s.team_mean,
        s.team_std,
        s.opp_mean,
        s.opp_std,
        s.wins,
        s.draws,
        s.losses,
        ratio(s.win_loss_ratio),
        s.penalties_mean
    )
}

fn paper_row(r: &PaperRow, same_algorithm: bool) -> String {
    let (wdl, wl) = match r.won_lost {
        Some((w, l)) => {
            (format!("{w}/{}/{l}", PAPER_MATCHES - w - l), ratio((l > 0).then(|| f64::from(w) / f64::from(l))))
        }
        None => ("—".to_string(), "—".to_string()),
    };
    format!(
        "| | paper {}{}, FIRASim, v {} | {:.2} ({:.2}) × {:.2} ({:.2}) | {wdl} | {wl} | — |",
        r.algorithm,
        if same_algorithm { " (same algorithm)" } else { "" },
        r.paper_opponent,
        r.team.0,
        r.team.1,
        r.opp.0,
        r.opp.1
    )
}

fn training_section(out: &mut String, card: Option<&Value>) {
    let _ = writeln!(out, "## Training\n");
    let Some(card) = card else {
        let _ =
            writeln!(out, "No model card: the policy is not a trained `onnx:PATH` model with `PATH.json` beside it.");
        return;
    };
    let t = &card["training"];
    let text = |v: &Value| match v {
        Value::Null => "—".to_string(),
        Value::String(s) => s.clone(),
        Value::Number(n) if n.is_f64() => n.as_f64().map_or_else(|| n.to_string(), |x| format!("{x:.1}")),
        other => other.to_string(),
    };
    let fields = [
        ("algorithm", &card["algorithm"]),
        ("network (layer widths)", &card["network"]["dims"]),
        ("parameters", &card["network"]["parameters"]),
        ("episodes", &t["episodes"]),
        ("decisions", &t["decisions"]),
        ("gradient steps", &t["gradient_steps"]),
        ("wall seconds", &t["wall_seconds"]),
        ("seed", &t["seed"]),
        ("training opponents", &t["config"]["opponents"]),
        ("half length in training, s", &t["config"]["env"]["half_secs"]),
        ("git commit", &t["git_commit"]),
        ("log", &t["log"]),
    ];
    let _ = writeln!(out, "From the model card:\n");
    for (name, value) in fields {
        let _ = writeln!(out, "- {name}: {}", text(value));
    }
    let _ = writeln!(out, "- command: `{}`", text(&t["command"]));
}

/// The report as markdown.
pub fn render(input: &ReportInput<'_>) -> String {
    let mut out = String::new();
    let algorithm = input.card.and_then(|c| c["algorithm"].as_str()).map(str::to_uppercase);
    let last_seed = input.seed + u64::from(input.matches) - 1;
    let _ = writeln!(out, "# Evaluation of `{}`\n", input.policy);
    let _ = writeln!(out, "Made by `{}`\n", input.command);
    let _ = writeln!(out, "## Environment\n");
    let _ = writeln!(out, "- simulator: coach-rl's own (rapier2d physics, its referee), not FIRASim");
    let _ = writeln!(out, "- matches: {} against each opponent, 2 halves of {} s", input.matches, input.half_secs);
    let _ = writeln!(
        out,
        "- seeds: {}..={last_seed} against each opponent (match i uses seed {} + i)",
        input.seed, input.seed
    );
    let _ = writeln!(out, "- colours: the policy plays yellow in even matches and blue in odd ones");
    let names: Vec<&str> = input.results.iter().map(|(s, _)| s.opponent.as_str()).collect();
    let _ = writeln!(out, "- opponents: {}\n", names.join(", "));
    let _ = writeln!(out, "## Results\n");
    let _ = writeln!(
        out,
        "Goals a match, mean (std), policy × opponent; W/D/L from the policy's side; penalties committed by"
    );
    let _ = writeln!(out, "the policy per match.\n");
    let _ = writeln!(out, "| opponent | who | team × opponent | W/D/L | W/L | penalties/match |");
    let _ = writeln!(out, "|---|---|---|---|---|---|");
    for (s, _) in input.results {
        let _ = writeln!(out, "{}", our_row(s));
        for r in paper_rows(&s.opponent) {
            let _ = writeln!(out, "{}", paper_row(r, algorithm.as_deref() == Some(r.algorithm)));
        }
    }
    let _ = writeln!(out);
    let _ = writeln!(
        out,
        "Rows marked \"paper\" are the Coach-RL paper's results, {PAPER_MATCHES} matches each in FIRASim with its"
    );
    let _ =
        writeln!(out, "own robots and referee: **they are not ours** and were not reproduced here. The paper gives");
    let _ = writeln!(
        out,
        "won/lost only for DDPG against the LARC team and no penalty counts. Its LARC 2019 team used the"
    );
    let _ = writeln!(
        out,
        "same role skills with a coach that picks the formation from the ball's position, our `ball-coach`.\n"
    );
    let _ = writeln!(out, "Formations the policy played most (share of its frames):\n");
    for (s, outcomes) in input.results {
        let top: Vec<String> =
            top_formations(outcomes, 5).iter().map(|(f, p)| format!("{f} {:.0}%", p * 100.0)).collect();
        let _ = writeln!(out, "- v {}: {}", s.opponent, if top.is_empty() { "—".to_string() } else { top.join(", ") });
    }
    let _ = writeln!(out, "\n## Figures\n");
    if input.figures.iter().all(|(_, files)| files.is_empty()) {
        let _ = writeln!(out, "None (no data).\n");
    }
    for (title, files) in input.figures {
        let png = files.iter().find(|f| f.extension().is_some_and(|e| e == "png"));
        let svg = files.iter().find(|f| f.extension().is_some_and(|e| e == "svg"));
        if let Some(png) = png {
            let _ = writeln!(out, "![{title}]({})\n", link(png));
        }
        if let Some(svg) = svg {
            let _ = writeln!(out, "{title}: [SVG]({})\n", link(svg));
        }
    }
    training_section(&mut out, input.card);
    out
}

/// The `"evaluation"` field of a model card: the environment and each opponent's summary with its
/// most played formations.
pub fn evaluation_json(input: &ReportInput<'_>) -> Result<Value> {
    let opponents = input
        .results
        .iter()
        .map(|(s, outcomes)| {
            let mut v = serde_json::to_value(s)?;
            let top: Vec<Value> =
                top_formations(outcomes, 5).into_iter().map(|(f, p)| json!({ "formation": f, "share": p })).collect();
            v["top_formations"] = Value::Array(top);
            Ok(v)
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(json!({
        "policy": input.policy,
        "command": input.command,
        "simulator": "coach-rl",
        "matches": input.matches,
        "half_secs": input.half_secs,
        "seed": input.seed,
        "colours": "policy yellow in even matches, blue in odd ones",
        "opponents": opponents,
    }))
}

/// Reads a model card as JSON.
pub fn read_card(path: &Path) -> Result<Value> {
    let text = std::fs::read_to_string(path).with_context(|| format!("reading the model card {}", path.display()))?;
    let card: Value = serde_json::from_str(&text).with_context(|| format!("{} is not valid JSON", path.display()))?;
    anyhow::ensure!(card.is_object(), "the model card {} is not a JSON object", path.display());
    Ok(card)
}

/// Replaces the card's `"evaluation"` field with `evaluation`, keeping every other field: reads
/// the card again, changes that one field and writes it through a temporary file and a rename.
pub fn update_card(path: &Path, evaluation: Value) -> Result<()> {
    let mut card = read_card(path)?;
    card["evaluation"] = evaluation;
    write_json_atomically(path, &card)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::summarize;

    fn outcome(team: u16, opp: u16, penalties: u16) -> MatchOutcome {
        let mut formation_frames = vec![0; coach_core::formation::FORMATION_COUNT];
        formation_frames[3] = 100;
        MatchOutcome {
            seed: 0,
            policy_yellow: true,
            team_goals: team,
            opponent_goals: opp,
            penalties,
            formation_frames,
        }
    }

    fn results() -> Vec<(OpponentSummary, Vec<MatchOutcome>)> {
        ["balanced", "ball-coach", "formation:DDA"]
            .iter()
            .map(|name| {
                let o = vec![outcome(3, 1, 0), outcome(1, 1, 2), outcome(0, 2, 1)];
                (summarize(name, &o), o)
            })
            .collect()
    }

    fn input<'a>(results: &'a [(OpponentSummary, Vec<MatchOutcome>)], card: Option<&'a Value>) -> ReportInput<'a> {
        ReportInput {
            policy: "onnx:models/ddqn.onnx",
            command: "coach eval --policy onnx:models/ddqn.onnx --report",
            matches: 3,
            half_secs: 5.0,
            seed: 40,
            results,
            figures: &[],
            card,
        }
    }

    #[test]
    fn the_report_has_our_rows_beside_the_papers() {
        let results = results();
        let card = json!({ "algorithm": "ddqn", "training": { "episodes": 2000, "command": "coach train ddqn" } });
        let figures = [("Action distribution".to_string(), vec![PathBuf::from("/x/action distribution.png")])];
        let text = render(&ReportInput { figures: &figures, ..input(&results, Some(&card)) });
        assert!(
            text.contains(
                "| balanced | **this policy**, 3 matches | 1.33 (1.53) × 1.33 (0.58) | 1/1/1 | 1.00 | 1.00 |"
            ),
            "{text}"
        );
        assert!(
            text.contains(
                "| | paper DDQN (same algorithm), FIRASim, v balanced (GDA) | 4.27 (1.52) × 1.82 (1.44) | — | — | — |"
            ),
            "{text}"
        );
        assert!(text.contains("| | paper DDPG, FIRASim, v balanced (GDA) | 6.10 (1.86) × 1.62 (1.12) |"), "{text}");
        assert!(
            text.contains(
                "| | paper DDPG, FIRASim, v LARC 2019 5th place | 3.38 (1.40) × 2.48 (1.27) | 14/9/7 | 2.00 | — |"
            ),
            "{text}"
        );
        assert!(text.contains("| formation:DDA | **this policy**"), "{text}");
        assert_eq!(text.matches("| | paper").count(), 4, "no paper rows for formation:DDA: {text}");
        assert!(text.contains("they are not ours"));
        assert!(text.contains("seeds: 40..=42"), "{text}");
        assert!(text.contains("![Action distribution](action%20distribution.png)"), "{text}");
        assert!(text.contains("- episodes: 2000") && text.contains("- command: `coach train ddqn`"), "{text}");
        assert!(render(&input(&results, None)).contains("No model card"));
    }

    #[test]
    fn updating_the_card_keeps_every_other_field() {
        let dir = std::env::temp_dir().join(format!("coach-report-{}-card", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("m.json");
        let card =
            json!({ "name": "m", "network": { "dims": [168, 27] }, "training": { "seed": 3 }, "evaluation": null });
        std::fs::write(&path, serde_json::to_string_pretty(&card).unwrap()).unwrap();
        let results = results();
        update_card(&path, evaluation_json(&input(&results, None)).unwrap()).unwrap();
        let after = read_card(&path).unwrap();
        for field in ["name", "network", "training"] {
            assert_eq!(after[field], card[field], "{field}");
        }
        assert_eq!(after["evaluation"]["matches"], 3);
        assert_eq!(after["evaluation"]["opponents"][1]["opponent"], "ball-coach");
        assert_eq!(after["evaluation"]["opponents"][0]["top_formations"][0]["share"], 1.0);
        assert!(!dir.join("m.json.tmp").exists());
        std::fs::write(&path, "[1, 2]").unwrap();
        assert!(update_card(&path, Value::Null).is_err());
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn arguments_are_quoted_only_when_needed() {
        assert_eq!(shell_quote("onnx:models/a.onnx"), "onnx:models/a.onnx");
        assert_eq!(shell_quote("a b"), "'a b'");
        assert_eq!(shell_quote("it's"), r"'it'\''s'");
    }
}
