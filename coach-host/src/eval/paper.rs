//! The Coach-RL paper's own results (C. H. C. Pena et al., "An analysis of Reinforcement
//! Learning applied to Coach task in IEEE Very Small Size Soccer", Tables I and II), as
//! the report places them beside ours: Table I against the fixed formations, Table II against the
//! LARC 2019 team, which picked formations from the ball's position with the same skills (our
//! `ball-coach`). These numbers come from FIRASim with the paper's robots and referee, not from
//! our simulator.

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

impl PaperRow {
    /// Wins per loss, where the paper gives won and lost and something was lost.
    pub fn win_loss_ratio(&self) -> Option<f64> {
        self.won_lost.filter(|(_, l)| *l > 0).map(|(w, l)| f64::from(w) / f64::from(l))
    }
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
/// Length of one of the paper's evaluation games, seconds: most likely 300 (its environment ends an
/// episode at 5 × 60 × 1000 ms, and the FIRASim of its time ended a game at 300 s).
pub const PAPER_GAME_SECS: f64 = 300.0;

/// The paper's results, Table I then Table II.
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_of_our_four_opponents_has_both_algorithms_rows() {
        for opponent in ["balanced", "offensive", "heavily-offensive", "ball-coach"] {
            let algorithms: Vec<&str> = paper_rows(opponent).iter().map(|r| r.algorithm).collect();
            assert_eq!(algorithms, ["DDQN", "DDPG"], "{opponent}");
        }
        assert!(paper_rows("formation:DDA").is_empty());
        assert_eq!(paper_rows("ball-coach")[1].win_loss_ratio(), Some(2.0));
        assert_eq!(paper_rows("ball-coach")[0].win_loss_ratio(), None);
    }
}
