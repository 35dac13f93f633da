//! What coach-core's vision lead is worth to a team whose vision is late: a simulated match in
//! which both teams are given every frame the same number of frames after it was taken, one of
//! them (SPEC) leading each frame ([`coach_core::vision_lead`]) and the other (OPPONENT, by
//! default the same coach) acting on it as seen. The leading team plays yellow in even matches
//! and blue in odd ones, so the sides and kick-offs even out; the matches play seeds
//! 5 000 000 + i, which no training used.
//!
//! ```text
//! cargo run --release -p coach-host --example lead_against_latency -- \
//!     [LATENCY_FRAMES [MATCHES [SPEC [LEAD_MS [OPPONENT]]]]]
//! ```
//!
//! Defaults: 4 frames late, 100 matches of 2 × 300 s, `ball-coach` on both sides, and a lead of
//! the latency itself (4 frames: 67 ms); a LEAD_MS of 0 plays SPEC unled, for the baseline. SPEC
//! and OPPONENT are teams as `coach play` names them (`onnx:models/ddpg.onnx`). Prints SPEC's
//! goals for and against a match, its matches won, drawn and lost, and the mean goal difference
//! with its standard error.

use anyhow::{Context, Result, bail};
use coach_core::vision_lead::MAX_LEAD_US;
use coach_host::sim::game::{self, MatchConfig};
use coach_host::sim::latency::MAX_LATENCY_FRAMES;
use coach_host::sim::referee::RefereeConfig;
use coach_host::team::TeamSpec;
use rayon::prelude::*;

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() > 5 {
        bail!("usage: lead_against_latency [LATENCY_FRAMES [MATCHES [SPEC [LEAD_MS [OPPONENT]]]]]");
    }
    let arg = |i: usize| args.get(i).map(String::as_str);
    let latency: u32 = arg(0).unwrap_or("4").parse().context("LATENCY_FRAMES is a whole number of frames")?;
    let matches: u64 = arg(1).unwrap_or("100").parse().context("MATCHES is a whole number")?;
    let spec: TeamSpec = arg(2).unwrap_or("ball-coach").parse().map_err(|e| anyhow::anyhow!("SPEC: {e}"))?;
    let frame_us = f64::from(RefereeConfig::default().frame_dt) * 1e6;
    let lead_us: u64 = match arg(3) {
        Some(ms) => ms.parse::<u64>().ok().and_then(|ms| ms.checked_mul(1000)).context("LEAD_MS is a number of ms")?,
        None => (f64::from(latency) * frame_us).round() as u64,
    };
    let opponent: TeamSpec = match arg(4) {
        Some(text) => text.parse().map_err(|e| anyhow::anyhow!("OPPONENT: {e}"))?,
        None => spec.clone(),
    };
    if latency > MAX_LATENCY_FRAMES || lead_us > MAX_LEAD_US {
        bail!("at most {MAX_LATENCY_FRAMES} frames late and a lead of {} ms", MAX_LEAD_US / 1000);
    }
    let differences: Vec<(i32, i32)> = (0..matches)
        .into_par_iter()
        .map(|i| {
            let leading_yellow = i % 2 == 0;
            let config = MatchConfig {
                vision_latency_frames: latency,
                vision_lead_us: if leading_yellow { [lead_us, 0] } else { [0, lead_us] },
                ..MatchConfig::timed(5_000_000 + i, 300.0)
            };
            let (yellow, blue) = if leading_yellow { (&spec, &opponent) } else { (&opponent, &spec) };
            let r = game::play(config, yellow.build(), blue.build());
            let (yellow, blue) = (i32::from(r.goals_yellow), i32::from(r.goals_blue));
            if leading_yellow { (yellow, blue) } else { (blue, yellow) }
        })
        .collect();
    let n = differences.len().max(1) as f64;
    let mean = |f: &dyn Fn(&(i32, i32)) -> f64| differences.iter().map(f).sum::<f64>() / n;
    let (goals_for, goals_against) = (mean(&|d| f64::from(d.0)), mean(&|d| f64::from(d.1)));
    let difference = goals_for - goals_against;
    let variance = mean(&|d| (f64::from(d.0 - d.1) - difference).powi(2)) * n / (n - 1.0).max(1.0);
    let count = |f: &dyn Fn(&(i32, i32)) -> bool| differences.iter().filter(|d| f(d)).count();
    println!(
        "{spec} leading by {:.1} ms v {opponent} as seen, {latency} frames late, {matches} matches: {goals_for:.2} × {goals_against:.2} goals a match, won {} drawn {} lost {}, goal difference {difference:+.2} (SE {:.2})",
        lead_us as f64 / 1000.0,
        count(&|d| d.0 > d.1),
        count(&|d| d.0 == d.1),
        count(&|d| d.0 < d.1),
        (variance / n).sqrt(),
    );
    Ok(())
}
