//! Our side as the referee's ball placements show it, so that a deployed coach (`coach run`)
//! follows the referee instead of its own assumption.
//!
//! VSSReferee puts the ball on its spot itself before each restart's STOP: a goal kick's ball in
//! the kicking team's goal area (x = ∓0.60, |y| = 0.3535), a penalty's on the mark in front of
//! the defending team's goal (x = ±0.375, y = 0). Both spots lie in one team's half, so once a
//! goal kick or a penalty has been called, a ball resting on one of them says which side every
//! team defends. [`SideWitness`] watches for that: after such a call it takes each vision frame's
//! ball (absolute), and when [`FRAMES_ON_SPOT`] frames in a row put it within [`SPOT_TOLERANCE`]
//! of the spot one side implies (and not of the other's), it names that side, once per call.
//!
//! What it does not use, and why:
//! - a kick-off (the ball at the centre) and a free ball (its four marks are the same for both
//!   sides) show nothing;
//! - the robots' positions: ours stand where we put them, and the other team's where *it*
//!   believes its side is, so they would only echo an assumption;
//! - the ball where the foul happened: a goal kick is called with the ball in the kicking team's
//!   own area and a penalty with it in the defending team's, the same halves their spots are in,
//!   so a ball that has not been moved yet cannot name the wrong side either.
//!
//! The call stays open through STOP and for [`FRAMES_AFTER_GAME_ON`] frames of play (a server
//! such as `coach sim-server` places the ball only as it calls GAME_ON), and closes at HALT, at
//! the next restart, or once it has named a side. Fixed size, no allocation, no time read: the
//! caller feeds it calls and frames in order.

use crate::field::{Side, Vec2};
use crate::placement::{self, Situation};

/// How close to a spot the ball must be to stand on it, metres (VSSReferee puts it exactly there;
/// vision noise is millimetres).
pub const SPOT_TOLERANCE: f32 = 0.02;
/// Frames in a row the ball must be seen on the spot.
pub const FRAMES_ON_SPOT: u8 = 3;
/// Frames of play after GAME_ON during which the ball may still be seen on its spot.
pub const FRAMES_AFTER_GAME_ON: u8 = 30;

/// The side whose team defends it when the ball rests at `ball` (absolute) after a restart of
/// `situation` in which our team kicks (`we_kick`) or not; `None` when the spot says nothing (a
/// kick-off, a free ball) or the ball is on neither side's spot.
pub fn side_shown(situation: Situation, we_kick: bool, ball: Vec2) -> Option<Side> {
    if !matches!(situation, Situation::GoalKick | Situation::PenaltyKick) {
        return None;
    }
    let spot = placement::ball_spot(situation);
    // A goal kick's ball goes to the side of the area the keeper is placed on: either sign of y.
    let on_spot = |kicker: Side| {
        let abs = kicker.to_absolute(spot);
        let mirrored = Vec2::new(abs.x, -abs.y);
        (ball - abs).norm() <= SPOT_TOLERANCE || (ball - mirrored).norm() <= SPOT_TOLERANCE
    };
    let kicker = match (on_spot(Side::Left), on_spot(Side::Right)) {
        (true, false) => Side::Left,
        (false, true) => Side::Right,
        _ => return None,
    };
    Some(if we_kick { kicker } else { kicker.other() })
}

/// What the ball on a restart's spot showed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SideShown {
    /// The side we defend, as shown.
    pub side: Side,
    /// The restart whose spot showed it.
    pub situation: Situation,
    /// Whether we kick in it.
    pub we_kick: bool,
}

/// An open restart call and what the frames since it showed.
#[derive(Clone, Copy, Debug, PartialEq)]
struct OpenCall {
    situation: Situation,
    we_kick: bool,
    /// The side the latest frames show, and in how many frames in a row.
    streak: Option<(Side, u8)>,
    /// Frames of play left before the call closes, once GAME_ON has come.
    play_frames_left: Option<u8>,
}

/// Watches the ball after each goal kick and penalty for the side it shows; see the module doc.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SideWitness {
    open: Option<OpenCall>,
}

impl SideWitness {
    /// A witness with no call open.
    pub fn new() -> SideWitness {
        SideWitness::default()
    }

    /// A restart was called: watch for its spot (a kick-off or free ball closes the open call).
    pub fn restart(&mut self, situation: Situation, we_kick: bool) {
        self.open = matches!(situation, Situation::GoalKick | Situation::PenaltyKick).then_some(OpenCall {
            situation,
            we_kick,
            streak: None,
            play_frames_left: None,
        });
    }

    /// GAME_ON: the call stays open for [`FRAMES_AFTER_GAME_ON`] more frames.
    pub fn game_on(&mut self) {
        if let Some(open) = self.open.as_mut() {
            open.play_frames_left.get_or_insert(FRAMES_AFTER_GAME_ON);
        }
    }

    /// HALT, or anything else that ends the restart: stop watching.
    pub fn close(&mut self) {
        self.open = None;
    }

    /// The restart being watched, if any: its situation and whether we kick.
    pub fn open_call(&self) -> Option<(Situation, bool)> {
        self.open.map(|o| (o.situation, o.we_kick))
    }

    /// Takes one valid vision frame's ball (absolute); returns the side we defend once the ball has
    /// rested on a spot for [`FRAMES_ON_SPOT`] frames, and then closes the call.
    pub fn frame(&mut self, ball: Option<Vec2>) -> Option<SideShown> {
        let open = self.open.as_mut()?;
        let shown = ball.and_then(|b| side_shown(open.situation, open.we_kick, b));
        open.streak = match (shown, open.streak) {
            (Some(side), Some((seen, n))) if side == seen => Some((side, n.saturating_add(1))),
            (Some(side), _) => Some((side, 1)),
            (None, _) => None,
        };
        if let Some((side, n)) = open.streak
            && n >= FRAMES_ON_SPOT
        {
            let (situation, we_kick) = (open.situation, open.we_kick);
            self.open = None;
            return Some(SideShown { side, situation, we_kick });
        }
        if let Some(left) = open.play_frames_left.as_mut() {
            *left = left.saturating_sub(1);
            if *left == 0 {
                self.open = None;
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOAL_KICK_LEFT: Vec2 = Vec2::new(-0.60, 0.3535);
    const PENALTY_BY_LEFT: Vec2 = Vec2::new(0.375, 0.0);

    fn watch(situation: Situation, we_kick: bool, balls: &[Option<Vec2>]) -> heapless::Vec<Option<Side>, 16> {
        let mut w = SideWitness::new();
        w.restart(situation, we_kick);
        balls.iter().map(|&b| w.frame(b).map(|shown| shown.side)).collect()
    }

    #[test]
    fn the_spots_name_the_kicker_side_as_vssreferee_places_the_ball() {
        assert_eq!(side_shown(Situation::GoalKick, true, GOAL_KICK_LEFT), Some(Side::Left));
        assert_eq!(side_shown(Situation::GoalKick, true, Vec2::new(-0.60, -0.3535)), Some(Side::Left));
        assert_eq!(side_shown(Situation::GoalKick, true, Vec2::new(0.60, -0.3535)), Some(Side::Right));
        assert_eq!(side_shown(Situation::GoalKick, false, GOAL_KICK_LEFT), Some(Side::Right));
        assert_eq!(side_shown(Situation::PenaltyKick, true, PENALTY_BY_LEFT), Some(Side::Left));
        assert_eq!(side_shown(Situation::PenaltyKick, false, PENALTY_BY_LEFT), Some(Side::Right));
        assert_eq!(side_shown(Situation::PenaltyKick, true, Vec2::new(-0.375, 0.005)), Some(Side::Right));
    }

    #[test]
    fn a_ball_off_the_spots_or_a_restart_without_a_side_shows_nothing() {
        assert_eq!(side_shown(Situation::GoalKick, true, Vec2::new(-0.60, 0.30)), None);
        assert_eq!(side_shown(Situation::PenaltyKick, true, Vec2::new(0.0, 0.0)), None);
        assert_eq!(side_shown(Situation::KickOff, true, Vec2::zeros()), None);
        let mark = crate::field::Quadrant::One.free_ball_mark();
        assert_eq!(side_shown(Situation::FreeBall(crate::field::Quadrant::One), true, mark), None);
    }

    #[test]
    fn the_side_is_named_once_after_frames_on_the_spot_in_a_row() {
        let on = Some(GOAL_KICK_LEFT);
        let off = Some(Vec2::new(0.1, 0.1));
        let seen = watch(Situation::GoalKick, false, &[on, on, off, on, on, None, on, on, on, on]);
        assert_eq!(seen.iter().filter(|s| s.is_some()).count(), 1);
        assert_eq!(seen[8], Some(Side::Right), "{seen:?}");
    }

    #[test]
    fn the_call_closes_at_halt_at_a_kick_off_and_after_the_frames_of_play() {
        let on = Some(PENALTY_BY_LEFT);
        let mut w = SideWitness::new();
        w.restart(Situation::PenaltyKick, true);
        w.close();
        assert_eq!((0..5).find_map(|_| w.frame(on)), None);

        w.restart(Situation::PenaltyKick, true);
        w.restart(Situation::KickOff, true);
        assert_eq!(w.open_call(), None);

        w.restart(Situation::PenaltyKick, true);
        w.game_on();
        let away = Some(Vec2::new(0.5, 0.2));
        for _ in 0..FRAMES_AFTER_GAME_ON {
            assert_eq!(w.frame(away), None);
        }
        assert_eq!(w.open_call(), None);
        assert_eq!((0..5).find_map(|_| w.frame(on)), None);
    }

    #[test]
    fn a_ball_placed_as_play_resumes_still_counts() {
        let mut w = SideWitness::new();
        w.restart(Situation::PenaltyKick, false);
        assert_eq!(w.frame(Some(Vec2::new(0.7, 0.1))), None);
        w.game_on();
        let seen: heapless::Vec<_, 8> = (0..FRAMES_ON_SPOT).map(|_| w.frame(Some(PENALTY_BY_LEFT))).collect();
        let expected = SideShown { side: Side::Right, situation: Situation::PenaltyKick, we_kick: false };
        assert_eq!(seen.last(), Some(&Some(expected)));
    }
}
