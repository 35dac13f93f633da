//! How much choosing formations alone can win: the rollout planner
//! ([`coach_host::train::planner`]) plays whole matches against an opponent. At each of its
//! decisions (one a second) it tries all 27 formations on copies of the match, each for one
//! decision interval and then BASE's choices for the rest of the horizon, and plays the one whose
//! rollout earned the most training reward. It is privileged: its copies know the physics and,
//! unless told otherwise (NOISE, MODEL below), the opponent's policy and the vision noise to
//! come. No deployed coach can plan so, but what it scores says what the formation choice is
//! worth against an opponent, and how much room a learner has above what it learned.
//!
//! ```text
//! cargo run --release -p coach-host --example rollout_planner -- \
//!     [MATCHES [OPPONENT [HORIZON_DECISIONS [BASE [NOISE [MODEL [LATENCY_FRAMES [LEAD_MS]]]]]]]]
//! ```
//!
//! Defaults: 20 matches of 2 × 300 s against `ball-coach`, a horizon of 3 decisions (3 s), and
//! `ball-coach` as the base. OPPONENT and BASE are teams as `coach play` names them (a BASE of
//! `hold` keeps the formation tried for the whole horizon). A NOISE of `unknown` gives the copies
//! vision noise of their own (`Planner::without_foresight`); by default (`known`) they share the
//! match's. A NOISE of `vision` does the same and also starts the copies from the field as the
//! planner's last vision frame shows it (`Planner::seeing_only_vision`); one of `rebuilt` rebuilds
//! them at each decision from what the planner's coach knows, its vision frame, the clock, sides
//! and score (`Planner::rebuilding`), and nothing else of the match. A MODEL (a team; `self` for
//! OPPONENT itself) is what the copies' opponent plays instead of OPPONENT's own policy
//! (`Planner::assuming_opponent`: a planner that models its opponent wrongly; with `rebuilt`, the
//! opponent the copies are rebuilt around, OPPONENT itself by default). LATENCY_FRAMES
//! (default 0) delays both teams' vision, as `--vision-latency-frames` does in `coach play`; a
//! `rebuilt` planner carries its frame LEAD_MS forward (default 0; `Planner::leading_vision`). The
//! matches play seeds 5 000 000 + i, which no training used, the planner yellow in even ones and
//! blue in odd ones. The reward is the training environment's default
//! (`EnvConfig`): ±100 a goal, −35 a penalty, −10 an attack fault and the ball's progress. Prints
//! each match and then the planner's goals for and against a match, its wins, draws and losses,
//! the win/loss ratio and the mean goal difference with its standard error.

use anyhow::{Result, bail};
use coach_host::team::TeamSpec;
use coach_host::train::env::{CoachEnv, EnvConfig};
use coach_host::train::planner::{Planner, RolloutBase};

/// One match: the planner's goals for and against.
fn play(config: &EnvConfig, seed: u64, opponent: &TeamSpec, planner: &mut Planner) -> (u16, u16) {
    let (mut env, _) = CoachEnv::new(config.clone(), seed, opponent);
    planner.reset();
    let (mut goals_for, mut goals_against) = (0, 0);
    loop {
        let step = env.step(planner.plan(&env).formation);
        goals_for += step.info.goals_for;
        goals_against += step.info.goals_against;
        if step.truncated {
            return (goals_for, goals_against);
        }
    }
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() > 8 {
        bail!(
            "usage: rollout_planner [MATCHES [OPPONENT [HORIZON_DECISIONS [BASE [NOISE [MODEL [LATENCY_FRAMES [LEAD_MS]]]]]]]]"
        );
    }
    let arg = |i: usize| args.get(i).map(String::as_str);
    let matches: u64 = arg(0).unwrap_or("20").parse().map_err(|_| anyhow::anyhow!("MATCHES is a whole number"))?;
    let opponent: TeamSpec = arg(1).unwrap_or("ball-coach").parse().map_err(|e| anyhow::anyhow!("OPPONENT: {e}"))?;
    let horizon: u32 =
        arg(2).unwrap_or("3").parse().map_err(|_| anyhow::anyhow!("HORIZON_DECISIONS is a whole number"))?;
    if horizon == 0 {
        bail!("a horizon of at least one decision");
    }
    let base_name = arg(3).unwrap_or("ball-coach");
    let base = match base_name {
        "hold" => RolloutBase::Hold,
        spec => {
            let spec: TeamSpec = spec.parse().map_err(|e| anyhow::anyhow!("BASE: {e}"))?;
            RolloutBase::Policy(Box::new(spec.build().coach().policy().clone()))
        }
    };
    let noise = arg(4).unwrap_or("known");
    let planner = Planner::new(base, horizon);
    let mut planner = match noise {
        "known" => planner,
        "unknown" => planner.without_foresight(0x5eed),
        "vision" => planner.without_foresight(0x5eed).seeing_only_vision(),
        "rebuilt" => planner,
        other => bail!("NOISE is known, unknown, vision or rebuilt, not {other}"),
    };
    let latency: u32 =
        arg(6).unwrap_or("0").parse().map_err(|_| anyhow::anyhow!("LATENCY_FRAMES is a whole number"))?;
    let config = EnvConfig { vision_latency_frames: latency, ..EnvConfig::default() };
    config.check_playable().map_err(|e| anyhow::anyhow!("LATENCY_FRAMES: {e}"))?;
    let model = arg(5).filter(|m| *m != "self").unwrap_or("the opponent itself");
    let model_spec: Option<TeamSpec> =
        arg(5).filter(|m| *m != "self").map(str::parse).transpose().map_err(|e| anyhow::anyhow!("MODEL: {e}"))?;
    let mut lead_us = 0;
    if arg(7).is_some() && noise != "rebuilt" {
        bail!("LEAD_MS is for a rebuilt planner (NOISE rebuilt)");
    }
    if noise == "rebuilt" {
        let lead_ms: f64 = arg(7).unwrap_or("0").parse().map_err(|_| anyhow::anyhow!("LEAD_MS is a number"))?;
        if !(0.0..=200.0).contains(&lead_ms) {
            bail!("LEAD_MS is between 0 and 200");
        }
        lead_us = (lead_ms * 1000.0).round() as u64;
        planner = planner.rebuilding(model_spec.as_ref().unwrap_or(&opponent).build(), 0x5eed).leading_vision(lead_us);
    } else if let Some(spec) = &model_spec {
        planner = planner.assuming_opponent(spec.build().coach().policy().clone());
    }
    let mut results = Vec::new();
    for i in 0..matches {
        let started = std::time::Instant::now();
        let (goals_for, goals_against) = play(&config, 5_000_000 + i, &opponent, &mut planner);
        eprintln!("match {i}: {goals_for} × {goals_against} ({:.0} s)", started.elapsed().as_secs_f64());
        results.push((i32::from(goals_for), i32::from(goals_against)));
    }
    let n = results.len().max(1) as f64;
    let mean = |f: &dyn Fn(&(i32, i32)) -> f64| results.iter().map(f).sum::<f64>() / n;
    let (goals_for, goals_against) = (mean(&|r| f64::from(r.0)), mean(&|r| f64::from(r.1)));
    let difference = goals_for - goals_against;
    let variance = mean(&|r| (f64::from(r.0 - r.1) - difference).powi(2)) * n / (n - 1.0).max(1.0);
    let count = |f: &dyn Fn(&(i32, i32)) -> bool| results.iter().filter(|r| f(r)).count();
    let (won, lost) = (count(&|r| r.0 > r.1), count(&|r| r.0 < r.1));
    println!(
        "planner (base {base_name}, horizon {horizon} s, noise {noise}, modelling {model}, latency {latency} frames, lead {lead_us} µs) v {opponent}, {matches} matches: {goals_for:.2} × {goals_against:.2} goals a match, won {won} drawn {} lost {lost}, W/L {}, goal difference {difference:+.2} (SE {:.2})",
        count(&|r| r.0 == r.1),
        if lost == 0 { "-".to_string() } else { format!("{:.2}", won as f64 / lost as f64) },
        (variance / n).sqrt(),
    );
    Ok(())
}
