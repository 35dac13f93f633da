//! One evaluation match from the policy's side, and the formations a policy played most: what
//! the evaluation tables and its figures are both drawn from.

use coach_core::formation::{FORMATION_COUNT, Formation};
use serde::Serialize;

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
