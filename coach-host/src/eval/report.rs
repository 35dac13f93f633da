//! The results report of `coach eval --report`: one markdown file, `results.md`, for every policy
//! of the run. It opens with what was compared and the exact command that made it, then the
//! issue's targets met or not for each model, then per model the table in the paper's form
//! beside the Coach-RL paper's own FIRASim rows ([`super::paper`]), its figures and the training
//! facts from its model card. It holds no dates or timings, so the same run writes the same file.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde_json::Value;

use super::paper::{PAPER_GAME_SECS, PAPER_MATCHES, PaperRow, paper_rows};
use super::targets::{BALL_COACH_WIN_LOSS, STANDARD_ERRORS, Target, Verdict, standard_error};
use super::{MatchOutcome, OpponentSummary, top_formations_text, win_loss_text};
use crate::eval::card::{RunFacts, training_facts};

/// One figure as written: its title and its files (the first `.png` is shown, the `.svg` linked).
pub type FigureFiles = (String, Vec<PathBuf>);

/// What the report says about one policy.
#[derive(Clone, Copy, Debug)]
pub struct ModelReport<'a> {
    /// The policy, as named on the command line.
    pub policy: &'a str,
    /// Its short name, the one its files carry.
    pub name: &'a str,
    /// The summary and the matches against each opponent, in the order played.
    pub results: &'a [(OpponentSummary, Vec<MatchOutcome>)],
    /// Its figures.
    pub figures: &'a [FigureFiles],
    /// The model card beside the policy, if there is one.
    pub card: Option<&'a Value>,
}

impl ModelReport<'_> {
    /// The card's algorithm in capitals (`DDQN`, `DDPG`), if the card names one.
    fn algorithm(&self) -> Option<String> {
        self.card.and_then(|c| c["algorithm"].as_str()).map(str::to_uppercase)
    }
}

/// Everything a report says.
#[derive(Clone, Copy, Debug)]
pub struct ReportInput<'a> {
    /// How the run was made.
    pub run: RunFacts<'a>,
    /// The policies, in the order of the command line.
    pub models: &'a [ModelReport<'a>],
    /// Figures of the whole run (all learning curves in one), if any.
    pub figures: &'a [FigureFiles],
}

/// The command line of this process, each argument shell-quoted where it needs it.
pub fn command_line() -> String {
    std::env::args().map(|a| shell_quote(&a)).collect::<Vec<_>>().join(" ")
}

fn shell_quote(arg: &str) -> String {
    let plain = !arg.is_empty() && arg.chars().all(|c| c.is_ascii_alphanumeric() || "-_./:=,+@%".contains(c));
    if plain { arg.to_string() } else { format!("'{}'", arg.replace('\'', r"'\''")) }
}

/// The command with its program replaced by `cargo run --release -p coach-host --`.
fn cargo_form(command: &str) -> Option<String> {
    let (program, rest) = command.split_once(' ')?;
    (!program.starts_with('\'')).then(|| format!("cargo run --release -p coach-host -- {rest}"))
}

fn ratio(r: Option<f64>) -> String {
    r.map_or_else(|| "∞".to_string(), |r| format!("{r:.2}"))
}

/// A link to a file in the report's folder (its name, spaces escaped).
fn link(path: &Path) -> String {
    path.file_name().map_or_else(String::new, |n| n.to_string_lossy().replace(' ', "%20"))
}

fn verdict(s: &OpponentSummary) -> Option<Verdict> {
    let se = standard_error(s.team_std, s.opp_std, s.matches);
    Target::for_opponent(&s.opponent)?.check(s.team_mean - s.opp_mean, se, Some((s.wins, s.losses)))
}

fn paper_verdict(r: &PaperRow) -> Option<Verdict> {
    let se = standard_error(r.team.1, r.opp.1, PAPER_MATCHES);
    Target::for_opponent(r.opponent)?.check(r.team.0 - r.opp.0, se, r.won_lost)
}

fn top_text(outcomes: &[MatchOutcome], count: usize) -> String {
    let top = top_formations_text(outcomes, count);
    if top.is_empty() { "—".to_string() } else { top }
}

/// Goals of both teams per 300 s of a match `match_secs` long.
fn goals_per_300s(team: f64, opp: f64, match_secs: f64) -> String {
    format!("{:.2}", (team + opp) * 300.0 / match_secs.max(1e-9))
}

fn our_row(name: &str, s: &OpponentSummary, outcomes: &[MatchOutcome], half_secs: f32) -> String {
    format!(
        "| {} | **{name}**, {} matches | {:.2} ({:.2}) × {:.2} ({:.2}) | {}–{}–{} | {} | {:.2} | {} | {} | {} |",
        s.opponent,
        s.matches,
        s.team_mean,
        s.team_std,
        s.opp_mean,
        s.opp_std,
        s.wins,
        s.draws,
        s.losses,
        win_loss_text(s),
        s.penalties_mean,
        top_text(outcomes, 3),
        verdict(s).map_or_else(|| "—".to_string(), |v| v.to_string()),
        goals_per_300s(s.team_mean, s.opp_mean, 2.0 * f64::from(half_secs)),
    )
}

fn paper_row(r: &PaperRow) -> String {
    let (wdl, wl) = match r.won_lost {
        Some((w, l)) => (format!("{w}–{}–{l}", PAPER_MATCHES - w - l), ratio(r.win_loss_ratio())),
        None => ("—".to_string(), "—".to_string()),
    };
    format!(
        "| | paper {}, FIRASim, v {} | {:.2} ({:.2}) × {:.2} ({:.2}) | {wdl} | {wl} | — | — | {} | {} |",
        r.algorithm,
        r.paper_opponent,
        r.team.0,
        r.team.1,
        r.opp.0,
        r.opp.1,
        paper_verdict(r).map_or_else(|| "—".to_string(), |v| v.to_string()),
        goals_per_300s(r.team.0, r.opp.0, PAPER_GAME_SECS),
    )
}

fn intro(out: &mut String, input: &ReportInput<'_>) {
    let run = &input.run;
    let names: Vec<String> = input.models.iter().map(|m| format!("`{}`", m.policy)).collect();
    let last_seed = crate::sim::game::last_seed(run.seed, run.matches).unwrap_or(u64::MAX);
    let _ = writeln!(out, "# Results: {} against the paper's opponents\n", names.join(" and "));
    let _ = writeln!(
        out,
        "Each policy played {} full matches (2 halves of {} s) against each opponent with frozen weights,",
        run.matches, run.half_secs
    );
    let _ = writeln!(out, "in coach-rl's own simulator (rapier2d physics and its referee, not FIRASim). Beside each");
    let _ = writeln!(out, "of our rows are the Coach-RL paper's rows for the same opponent: those are the paper's");
    let _ = writeln!(out, "FIRASim numbers, **not ours**, and were not reproduced here.\n");
    let _ = writeln!(out, "## How to reproduce\n");
    let _ = writeln!(out, "```\n{}\n```\n", run.command);
    if let Some(cargo) = cargo_form(run.command) {
        let _ = writeln!(out, "From a checkout, `{cargo}` runs the same.\n");
    }
    let _ = writeln!(out, "The file holds no dates or timings: the same command writes the same file.\n");
    let opponents: Vec<&str> =
        input.models.first().map(|m| m.results.iter().map(|(s, _)| s.opponent.as_str()).collect()).unwrap_or_default();
    let _ = writeln!(out, "- opponents: {}", opponents.join(", "));
    let _ = writeln!(
        out,
        "- seeds: {}..={last_seed} against each opponent, the same for every policy (match i uses seed {} + i)",
        run.seed, run.seed
    );
    let _ = writeln!(out, "- colours: each policy plays yellow in even matches and blue in odd ones");
    if !run.vision.is_default() {
        let _ = writeln!(out, "- vision: {}", run.vision.describe());
    }
    let _ = writeln!(out);
}

fn targets_section(out: &mut String, input: &ReportInput<'_>) {
    let _ = writeln!(out, "## Targets\n");
    let _ = writeln!(
        out,
        "Issue #15 asks each model to beat every fixed formation on mean goals by at least {STANDARD_ERRORS} standard"
    );
    let _ = writeln!(
        out,
        "errors of the difference (SE = √((s_team² + s_opponent²) / n)), and the ball-position coach with a win/loss"
    );
    let _ = writeln!(out, "ratio of at least {BALL_COACH_WIN_LOSS:.1}.\n");
    let Some(first) = input.models.first() else { return };
    let opponents: Vec<&str> = first.results.iter().map(|(s, _)| s.opponent.as_str()).collect();
    let _ = writeln!(out, "| model | {} | targets met |", opponents.join(" | "));
    let _ = writeln!(out, "|---|{}---|", "---|".repeat(opponents.len()));
    for m in input.models {
        let verdicts: Vec<Option<Verdict>> = m.results.iter().map(|(s, _)| verdict(s)).collect();
        let cells: Vec<String> =
            verdicts.iter().map(|v| v.map_or_else(|| "no target".to_string(), |v| v.short())).collect();
        let set = verdicts.iter().flatten().count();
        let met = verdicts.iter().flatten().filter(|v| v.met).count();
        let _ = writeln!(out, "| {} | {} | {met} of {set} |", m.name, cells.join(" | "));
    }
    let _ = writeln!(out);
}

fn figures_list(out: &mut String, figures: &[FigureFiles]) {
    if figures.iter().all(|(_, files)| files.is_empty()) {
        let _ = writeln!(out, "None (no data).\n");
    }
    for (title, files) in figures {
        let png = files.iter().find(|f| f.extension().is_some_and(|e| e == "png"));
        let svg = files.iter().find(|f| f.extension().is_some_and(|e| e == "svg"));
        if let Some(png) = png {
            let _ = writeln!(out, "![{title}]({})\n", link(png));
        }
        if let Some(svg) = svg {
            let _ = writeln!(out, "{title}: [SVG]({})\n", link(svg));
        }
    }
}

fn model_section(out: &mut String, m: &ModelReport<'_>, half_secs: f32) {
    let algorithm = m.algorithm();
    let _ = writeln!(out, "## {}: `{}`\n", m.name, m.policy);
    let _ = writeln!(
        out,
        "Goals a match, mean (std), {} × opponent; W–D–L and W/L from {}'s side; penalties committed by",
        m.name, m.name
    );
    let _ = writeln!(
        out,
        "{} per match; its three most played formations (share of its frames); goals of both teams per 300 s of",
        m.name
    );
    let _ = writeln!(out, "match, to compare our 2 × {half_secs} s matches with the paper's 300 s games.\n");
    let _ = writeln!(
        out,
        "| opponent | who | team × opponent | W–D–L | W/L | penalties/match | top formations | target | goals per 300 s |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|---|---|---|");
    let known = algorithm.as_deref().filter(|a| paper_rows("balanced").iter().any(|r| r.algorithm == *a));
    for (s, outcomes) in m.results {
        let _ = writeln!(out, "{}", our_row(m.name, s, outcomes, half_secs));
        for r in paper_rows(&s.opponent).into_iter().filter(|r| known.is_none_or(|a| r.algorithm == a)) {
            let _ = writeln!(out, "{}", paper_row(r));
        }
    }
    let _ = writeln!(out);
    let _ = writeln!(out, "### Figures of {}\n", m.name);
    figures_list(out, m.figures);
    let _ = writeln!(out, "### Training of {}\n", m.name);
    match m.card {
        Some(card) => {
            let _ = writeln!(out, "From its model card:\n");
            for (what, value) in training_facts(card) {
                let _ = writeln!(out, "- {what}: {value}");
            }
            let _ = writeln!(out);
        }
        None => {
            let _ = writeln!(
                out,
                "No model card: the policy is not a trained `onnx:PATH` model with `PATH.json` beside it.\n"
            );
        }
    }
}

/// The report as markdown.
pub fn render(input: &ReportInput<'_>) -> String {
    let mut out = String::new();
    intro(&mut out, input);
    targets_section(&mut out, input);
    for m in input.models {
        model_section(&mut out, m, input.run.half_secs);
    }
    if input.figures.iter().any(|(_, files)| !files.is_empty()) {
        let _ = writeln!(out, "## Figures of the whole run\n");
        figures_list(&mut out, input.figures);
    }
    let _ = writeln!(out, "## About the paper's rows\n");
    let _ = writeln!(
        out,
        "Rows marked \"paper\" are the Coach-RL paper's results, {PAPER_MATCHES} matches each in FIRASim with its"
    );
    let _ = writeln!(out, "own robots and referee (a model with a card is shown beside the paper's rows for its own");
    let _ = writeln!(out, "algorithm). The paper gives won/lost only for DDPG against the LARC team and no penalty");
    let _ = writeln!(out, "counts. Its LARC 2019 team used the same role skills with a coach that picks the formation");
    let _ = writeln!(out, "from the ball's position, our `ball-coach`.");
    out
}

#[cfg(test)]
mod tests {
    use crate::vision_args::VisionArgs;
    use serde_json::json;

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

    const RUN: RunFacts<'static> = RunFacts {
        command: "./target/release/coach eval --policy onnx:models/ddqn.onnx,formation:DAA --report",
        matches: 3,
        half_secs: 5.0,
        seed: 40,
        vision: VisionArgs::DEFAULT,
    };

    #[test]
    fn the_report_has_each_models_rows_beside_the_papers_and_the_targets() {
        let (a, b) = (results(), results());
        let card = json!({ "algorithm": "ddqn", "training": { "episodes": 2000, "command": "coach train ddqn" } });
        let figures = [("Action distribution".to_string(), vec![PathBuf::from("/x/action distribution-ddqn.png")])];
        let models = [
            ModelReport {
                policy: "onnx:models/ddqn.onnx",
                name: "ddqn",
                results: &a,
                figures: &figures,
                card: Some(&card),
            },
            ModelReport { policy: "formation:DAA", name: "formation-DAA", results: &b, figures: &[], card: None },
        ];
        let text = render(&ReportInput { run: RUN, models: &models, figures: &[] });
        for needle in [
            "# Results: `onnx:models/ddqn.onnx` and `formation:DAA` against the paper's opponents",
            "```\n./target/release/coach eval --policy onnx:models/ddqn.onnx,formation:DAA --report\n```",
            "`cargo run --release -p coach-host -- eval --policy onnx:models/ddqn.onnx,formation:DAA --report`",
            "- seeds: 40..=42 against each opponent, the same for every policy",
            "| model | balanced | ball-coach | formation:DDA | targets met |",
            "| ddqn | +0.00 (SE 0.94), **not met** | W/L 1.00, **not met** | +0.00 (SE 0.94), **not met** | 0 of 3 |",
            "## ddqn: `onnx:models/ddqn.onnx`",
            "| balanced | **ddqn**, 3 matches | 1.33 (1.53) × 1.33 (0.58) | 1–1–1 | 1.00 | 1.00 | ADA 100% | goal difference +0.00 ≤ 2 SE (0.94): **not met** | 80.00 |",
            "| | paper DDQN, FIRASim, v balanced (GDA) | 4.27 (1.52) × 1.82 (1.44) | — | — | — | — | goal difference +2.45 > 2 SE (0.38): met | 6.09 |",
            "| ball-coach | **formation-DAA**, 3 matches |",
            "| | paper DDPG, FIRASim, v LARC 2019 5th place | 3.38 (1.40) × 2.48 (1.27) | 14–9–7 | 2.00 | — | — | W/L 2.00 < 3.00: **not met** | 5.86 |",
            "![Action distribution](action%20distribution-ddqn.png)",
            "- episodes: 2000",
            "- command: `coach train ddqn`",
            "No model card",
            "not ours",
        ] {
            assert!(text.contains(needle), "missing {needle:?} in\n{text}");
        }
        let (ddqn, daa) = text.split_once("## formation-DAA").unwrap();
        assert_eq!(ddqn.matches("| | paper DDPG").count(), 0, "a DDQN model is shown beside DDQN rows only");
        assert_eq!(ddqn.matches("| | paper DDQN").count(), 2);
        assert_eq!(daa.matches("| | paper").count(), 4, "no card: both algorithms, none for formation:DDA");
    }

    #[test]
    fn a_row_without_wins_or_losses_has_no_win_loss_ratio() {
        let drawn = [outcome(1, 1, 0), outcome(0, 0, 0)];
        let row = our_row("m", &summarize("ball-coach", &drawn), &drawn, 300.0);
        assert!(row.contains("| 0–2–0 | — |"), "{row}");
        assert!(row.contains("**not met**"), "no win is no ratio of two: {row}");
        let won = [outcome(2, 1, 0)];
        assert!(our_row("m", &summarize("ball-coach", &won), &won, 300.0).contains("| 1–0–0 | ∞ |"));
    }

    #[test]
    fn arguments_are_quoted_only_when_needed() {
        assert_eq!(shell_quote("onnx:models/a.onnx"), "onnx:models/a.onnx");
        assert_eq!(shell_quote("a b"), "'a b'");
        assert_eq!(shell_quote("it's"), r"'it'\''s'");
        assert_eq!(cargo_form("coach eval --x"), Some("cargo run --release -p coach-host -- eval --x".into()));
        assert_eq!(cargo_form("'my coach' eval"), None);
    }
}
