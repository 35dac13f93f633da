//! VSSReferee's judgement of play in one goal area: the crowding fouls and the goal.
//!
//! A *play* in an area runs from the first frame the ball is inside the goal area (not yet in
//! the goal) to the first frame it is out again, into the goal or back onto the field. During a
//! play, two or more of the defending team's robots in the area on any frame mark a penalty, two
//! or more of the attacking team's mark a goal kick; either crowding held for
//! [`CROWDING_SECS`] is called at once. When the play ends the marks decide:
//!
//! | marks | ball went into the goal | ball came back out |
//! |---|---|---|
//! | none | goal | play on |
//! | goal kick | goal kick (the goal is annulled) | goal kick |
//! | penalty | goal (it stands) | penalty kick |
//! | both | the crowding that has lasted longer now; a tie is a penalty | same |
//!
//! A robot, or the ball, is in the area when its centre is (VSSReferee's test). A ball that
//! reaches the goal without being seen in the area (only a placement can do that at 60 Hz)
//! counts as a goal: VSSReferee would never see it.
//!
//! ```
//! use coach_host::sim::area_play::{AreaPlay, AreaSight, Verdict};
//! let mut play = AreaPlay::default();
//! let crowded = AreaSight { ball_in_area: true, ball_in_goal: false, defenders: 2, attackers: 0 };
//! assert_eq!(play.observe(crowded, 1.0 / 60.0), None);
//! let scored = AreaSight { ball_in_area: false, ball_in_goal: true, defenders: 2, attackers: 0 };
//! assert_eq!(play.observe(scored, 1.0 / 60.0), Some(Verdict::Goal), "a penalty mark lets the goal stand");
//! ```

/// Crowding held this long (s) is called while the ball is still in the area.
pub const CROWDING_SECS: f32 = 3.0;

/// More robots of one team than this in an area with the ball is crowding.
pub const MAX_IN_AREA: usize = 1;

/// What one frame shows of one goal area.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct AreaSight {
    /// The ball's centre is in the goal area, in front of the goal line.
    pub ball_in_area: bool,
    /// The ball is wholly in the goal.
    pub ball_in_goal: bool,
    /// Robots of the team defending this goal with their centres in the area.
    pub defenders: usize,
    /// Robots of the other team with their centres in the area.
    pub attackers: usize,
}

/// What the referee calls for an area.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// The attacking team scored.
    Goal,
    /// Penalty kick against the defending team.
    PenaltyKick(Called),
    /// Goal kick for the defending team.
    GoalKick(Called),
}

/// When a crowding foul was called.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Called {
    /// The crowding lasted [`CROWDING_SECS`] with the ball in the area.
    Held,
    /// The ball left the area after a play with crowding in it.
    PlayEnded,
}

/// The state of play in one goal area.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AreaPlay {
    running: bool,
    penalty_marked: bool,
    goal_kick_marked: bool,
    defenders_crowding_for: f32,
    attackers_crowding_for: f32,
}

impl AreaPlay {
    /// Judges one frame of `dt` seconds.
    pub fn observe(&mut self, sight: AreaSight, dt: f32) -> Option<Verdict> {
        let ball_near = sight.ball_in_area || sight.ball_in_goal;
        let defenders_crowd = ball_near && sight.defenders > MAX_IN_AREA;
        let attackers_crowd = ball_near && sight.attackers > MAX_IN_AREA;
        self.defenders_crowding_for = if defenders_crowd { self.defenders_crowding_for + dt } else { 0.0 };
        self.attackers_crowding_for = if attackers_crowd { self.attackers_crowding_for + dt } else { 0.0 };
        if self.defenders_crowding_for >= CROWDING_SECS {
            *self = AreaPlay::default();
            return Some(Verdict::PenaltyKick(Called::Held));
        }
        if self.attackers_crowding_for >= CROWDING_SECS {
            *self = AreaPlay::default();
            return Some(Verdict::GoalKick(Called::Held));
        }
        if sight.ball_in_area {
            self.running = true;
            self.penalty_marked |= defenders_crowd;
            self.goal_kick_marked |= attackers_crowd;
            return None;
        }
        if !self.running {
            return sight.ball_in_goal.then_some(Verdict::Goal);
        }
        let verdict = match (self.penalty_marked, self.goal_kick_marked) {
            (false, false) => sight.ball_in_goal.then_some(Verdict::Goal),
            (false, true) => Some(Verdict::GoalKick(Called::PlayEnded)),
            (true, false) if sight.ball_in_goal => Some(Verdict::Goal),
            (true, false) => Some(Verdict::PenaltyKick(Called::PlayEnded)),
            (true, true) if self.attackers_crowding_for > self.defenders_crowding_for => {
                Some(Verdict::GoalKick(Called::PlayEnded))
            }
            (true, true) => Some(Verdict::PenaltyKick(Called::PlayEnded)),
        };
        *self = AreaPlay::default();
        verdict
    }

    /// Forgets the play in progress (play was stopped and restarted).
    pub fn reset(&mut self) {
        *self = AreaPlay::default();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f32 = 1.0 / 60.0;

    fn sight(ball_in_area: bool, ball_in_goal: bool, defenders: usize, attackers: usize) -> AreaSight {
        AreaSight { ball_in_area, ball_in_goal, defenders, attackers }
    }

    fn play(frames: &[AreaSight]) -> Vec<Option<Verdict>> {
        let mut p = AreaPlay::default();
        frames.iter().map(|s| p.observe(*s, DT)).collect()
    }

    #[test]
    fn a_clean_play_into_the_goal_is_a_goal_and_back_out_is_nothing() {
        assert_eq!(play(&[sight(true, false, 1, 1), sight(false, true, 1, 1)]), [None, Some(Verdict::Goal)]);
        assert_eq!(play(&[sight(true, false, 1, 1), sight(false, false, 1, 1)]), [None, None]);
    }

    #[test]
    fn one_frame_of_crowding_is_called_when_the_ball_leaves() {
        let defenders = play(&[sight(true, false, 2, 0), sight(true, false, 1, 0), sight(false, false, 1, 0)]);
        assert_eq!(defenders, [None, None, Some(Verdict::PenaltyKick(Called::PlayEnded))]);
        let attackers = play(&[sight(true, false, 0, 2), sight(false, true, 0, 2)]);
        assert_eq!(
            attackers,
            [None, Some(Verdict::GoalKick(Called::PlayEnded))],
            "the attackers' crowding annuls their goal"
        );
    }

    #[test]
    fn crowding_held_three_seconds_is_called_at_once() {
        let mut p = AreaPlay::default();
        let crowded = sight(true, false, 2, 0);
        let frames = (0..400).position(|_| p.observe(crowded, DT).is_some()).expect("called");
        assert!((frames as f32 * DT - CROWDING_SECS).abs() < 2.0 * DT, "after {frames} frames");
        let mut p = AreaPlay::default();
        let calls: Vec<_> = (0..200).filter_map(|_| p.observe(sight(true, false, 1, 3), DT)).collect();
        assert_eq!(calls, [Verdict::GoalKick(Called::Held)]);
    }

    #[test]
    fn both_marks_go_to_the_crowding_that_lasts_longer_and_a_tie_to_the_penalty() {
        let mut frames = vec![sight(true, false, 2, 0)];
        frames.extend([sight(true, false, 2, 2); 5]);
        frames.push(sight(false, false, 2, 2));
        assert_eq!(play(&frames).last(), Some(&Some(Verdict::PenaltyKick(Called::PlayEnded))));
        let mut frames = vec![sight(true, false, 2, 2), sight(true, false, 1, 2)];
        frames.push(sight(false, true, 1, 2));
        assert_eq!(play(&frames).last(), Some(&Some(Verdict::GoalKick(Called::PlayEnded))));
        assert_eq!(
            play(&[sight(true, false, 2, 2), sight(false, false, 0, 0)]).last(),
            Some(&Some(Verdict::PenaltyKick(Called::PlayEnded)))
        );
    }

    #[test]
    fn a_ball_placed_in_the_goal_still_counts() {
        assert_eq!(play(&[sight(false, true, 0, 0)]), [Some(Verdict::Goal)]);
    }

    #[test]
    fn crowding_without_the_ball_is_no_foul() {
        let frames = [sight(false, false, 3, 3); 300];
        assert!(play(&frames).iter().all(Option::is_none));
    }
}
