//! The score and the time left that `coach run` shows its policy, from what the league's tools
//! actually say.
//!
//! FIRASim leaves its goal counters at 0 and its step counter runs through every stoppage, so
//! neither can be trusted under VSSReferee. With a referee, the clock is VSSReferee's: each call
//! carries the seconds played in its half, and between calls the clock runs with vision's step
//! counter only while play runs. A goal is the ball wholly past a goal line, seen in vision, then
//! confirmed by VSSReferee's kick-off for the team that conceded; a goal kick instead (an
//! annulled goal) or any other call drops it. Without a referee (our `coach sim-server` with no
//! referee address, or a test), FIRASim's counters and step are all there is.
//!
//! ```
//! use coach_core::field::{Side, Vec2};
//! use coach_core::world::TeamColor;
//! use coach_host::run::match_clock::MatchClock;
//! let mut clock = MatchClock::new(TeamColor::Yellow, 300.0);
//! clock.on_frame(1000, Some(Vec2::new(0.8, 0.0)), Side::Left, true);
//! clock.on_kickoff(Some(TeamColor::Blue), Some(1), 12.0);
//! assert_eq!(clock.score(), (1, 0));
//! ```

use coach_core::field::{Goal, Side, Vec2};
use coach_core::rules;
use coach_core::world::TeamColor;

/// Score and play time, kept from referee calls and vision.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MatchClock {
    team: TeamColor,
    half_secs: f32,
    /// Seconds of play before the current half (0 in the first, one half in the second).
    half_start: f64,
    /// Seconds played in the current half, as of the last call or frame.
    in_half: f64,
    last_step: Option<u32>,
    goals_for: u16,
    goals_against: u16,
    /// A goal seen in vision and not yet confirmed: `true` if we scored it.
    pending: Option<bool>,
    ball_was_in_goal: bool,
}

impl MatchClock {
    /// A clock at kick-off of the first half, for `team`, with halves of `half_secs` of play.
    pub fn new(team: TeamColor, half_secs: f32) -> MatchClock {
        MatchClock {
            team,
            half_secs: half_secs.max(1.0),
            half_start: 0.0,
            in_half: 0.0,
            last_step: None,
            goals_for: 0,
            goals_against: 0,
            pending: None,
            ball_was_in_goal: false,
        }
    }

    /// Takes one vision frame: its step counter (ms), the ball (absolute frame), the side we
    /// defend, and whether play runs now.
    pub fn on_frame(&mut self, step: u32, ball: Option<Vec2>, side: Side, running: bool) {
        if let (Some(last), true) = (self.last_step, running) {
            let gap = step.saturating_sub(last);
            // A restarted simulator's counter jumps; a frame's worth is all one frame can add.
            self.in_half += f64::from(gap.min(100)) / 1000.0;
        }
        self.last_step = Some(step);
        let Some(ball) = ball else { return };
        let entered = rules::goal_entered(side.to_team(ball));
        let in_goal = entered.is_some();
        if in_goal && !self.ball_was_in_goal {
            self.pending = entered.map(|g| g == Goal::Opponent);
        }
        self.ball_was_in_goal = in_goal;
    }

    /// Takes a kick-off call for `kicker` in `half` (VSSReferee's half number: 1 first, 2
    /// second, 3 and 4 overtime), with `timestamp` seconds played in it. A pending goal by the
    /// other team is confirmed.
    pub fn on_kickoff(&mut self, kicker: Option<TeamColor>, half: Option<u8>, timestamp: f64) {
        if let (Some(we_scored), Some(kicker)) = (self.pending, kicker) {
            let conceded_by_them = kicker != self.team;
            if we_scored == conceded_by_them {
                if we_scored {
                    self.goals_for = self.goals_for.saturating_add(1);
                } else {
                    self.goals_against = self.goals_against.saturating_add(1);
                }
            }
        }
        self.pending = None;
        self.on_call(half, timestamp);
    }

    /// Takes any other referee call, in `half` with `timestamp` seconds played in it: the clock
    /// is set to it, and a pending goal is dropped (VSSReferee annulled it).
    pub fn on_other_call(&mut self, half: Option<u8>, timestamp: f64) {
        self.pending = None;
        self.on_call(half, timestamp);
    }

    fn on_call(&mut self, half: Option<u8>, timestamp: f64) {
        if let Some(h) = half.filter(|h| (1..=4).contains(h)) {
            self.half_start = f64::from(h - 1) * f64::from(self.half_secs);
        }
        if timestamp.is_finite() && timestamp >= 0.0 {
            self.in_half = timestamp;
        }
    }

    /// Goals for and against us.
    pub fn score(&self) -> (u16, u16) {
        (self.goals_for, self.goals_against)
    }

    /// Fraction of the match (two halves) still to play.
    pub fn time_left(&self) -> f32 {
        let played = self.half_start + self.in_half;
        (1.0 - played / (2.0 * f64::from(self.half_secs))).clamp(0.0, 1.0) as f32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_clock_runs_only_in_play_and_follows_the_referee() {
        let mut c = MatchClock::new(TeamColor::Blue, 300.0);
        for k in 0..600u32 {
            c.on_frame(16 * k, None, Side::Right, k < 300);
        }
        assert!((c.time_left() - (1.0 - 4.784 / 600.0)).abs() < 1e-3, "{}", c.time_left());
        c.on_other_call(Some(2), 30.0);
        assert!((c.time_left() - (1.0 - 330.0 / 600.0)).abs() < 1e-6);
        c.on_other_call(Some(2), 400.0);
        assert_eq!(c.time_left(), 0.0);
    }

    #[test]
    fn a_goal_counts_once_vssreferee_kicks_off_for_the_team_that_conceded() {
        let mut c = MatchClock::new(TeamColor::Yellow, 300.0);
        c.on_frame(0, Some(Vec2::new(-0.80, 0.0)), Side::Left, true);
        c.on_frame(16, Some(Vec2::new(-0.81, 0.0)), Side::Left, true);
        c.on_kickoff(Some(TeamColor::Yellow), Some(1), 40.0);
        assert_eq!(c.score(), (0, 1), "they scored in our goal, we kick off");
        c.on_frame(32, Some(Vec2::new(0.80, 0.0)), Side::Left, true);
        c.on_other_call(Some(1), 41.0);
        c.on_kickoff(Some(TeamColor::Blue), Some(1), 41.0);
        assert_eq!(c.score(), (0, 1), "a goal kick instead annulled our goal");
        c.on_frame(48, Some(Vec2::zeros()), Side::Left, true);
        c.on_frame(64, Some(Vec2::new(0.80, 0.1)), Side::Left, true);
        c.on_kickoff(Some(TeamColor::Blue), Some(1), 50.0);
        assert_eq!(c.score(), (1, 1));
    }

    #[test]
    fn a_half_time_kick_off_is_no_goal() {
        let mut c = MatchClock::new(TeamColor::Yellow, 300.0);
        c.on_kickoff(Some(TeamColor::Blue), Some(2), 0.0);
        assert_eq!(c.score(), (0, 0));
        assert!((c.time_left() - 0.5).abs() < 1e-6);
    }
}
