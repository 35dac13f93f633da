//! The coach loop: its decision interval, invalid frames, lost vision, policy errors, reset and
//! determinism.

use super::*;
use crate::field::Vec2;
use crate::policy::FixedPolicy;
use crate::world::{Ball, Robot};
use proptest::prelude::*;

const FRAME_US: u64 = FRAME_PERIOD_US;
const STOP: [WheelSpeeds; ROBOTS_PER_TEAM] = [WheelSpeeds::STOP; ROBOTS_PER_TEAM];

fn world_at(t: usize) -> World {
    let s = t as f32 * 0.02;
    let (sin, cos) = (libm::sinf(s), libm::cosf(s));
    World {
        ball: Ball { pos: Vec2::new(0.5 * sin, 0.4 * cos), vel: Vec2::new(0.5 * cos, -0.4 * sin) },
        ours: [
            Some(Robot::at(Vec2::new(-0.6, 0.1 * sin), 0.0)),
            Some(Robot::at(Vec2::new(-0.3 + 0.2 * cos, 0.2), s)),
            if t % 50 < 45 { Some(Robot::at(Vec2::new(0.1, -0.2 + 0.1 * sin), -s)) } else { None },
        ],
        theirs: [Some(Robot::at(Vec2::new(0.6, 0.0), 3.0)), None, Some(Robot::at(Vec2::new(0.3 * sin, 0.3), 1.0))],
    }
}

fn info_at(t: usize) -> MatchInfo {
    MatchInfo { goals_for: (t / 200) as u16, goals_against: 1, time_left: 1.0 - t as f32 / 1000.0 }
}

/// Picks a formation from the observation's bits, so that any change to it shows; fails on
/// call number `fail_on`.
#[derive(Default)]
struct Hashing {
    calls: u32,
    fail_on: Option<u32>,
    last: Option<Observation>,
}

impl Policy for Hashing {
    fn decide(&mut self, obs: &Observation) -> Result<Decision, PolicyError> {
        self.calls += 1;
        self.last = Some(*obs);
        if self.fail_on == Some(self.calls) {
            return Err(PolicyError::Failed);
        }
        let h = obs.iter().fold(17u32, |h, v| h.wrapping_mul(31) ^ v.to_bits());
        Ok(Decision::without_outputs(Formation::from_index((h % 27) as u8).ok_or(PolicyError::Failed)?))
    }
}

fn coach<P: Policy>(policy: P) -> Coach<P> {
    Coach::new(policy, TeamSkills::default(), CoachConfig::default())
}

fn run<P: Policy>(c: &mut Coach<P>, frames: core::ops::Range<usize>) -> heapless::Vec<usize, 64> {
    let mut decided = heapless::Vec::new();
    for t in frames {
        let before = c.formation();
        let out = c.tick(t as u64 * FRAME_US, Ok(&world_at(t)), &info_at(t));
        assert_eq!(out.stopped, None);
        if out.decided {
            decided.push(t).unwrap();
        } else {
            assert_eq!(out.formation, before, "the formation holds between decisions");
        }
    }
    decided
}

#[test]
fn decides_on_the_first_frame_then_every_sixtieth() {
    let mut c = coach(Hashing::default());
    assert_eq!(c.formation(), Formation::BALANCED);
    assert_eq!(&run(&mut c, 0..200)[..], &[0, 60, 120, 180]);
    assert_eq!(c.policy().calls, 4);
    assert_eq!(c.stats(), CoachStats { decisions: 4, ..CoachStats::default() });
    let config = CoachConfig { decision_interval: 0, ..CoachConfig::default() };
    let mut every = Coach::new(Hashing::default(), TeamSkills::default(), config);
    assert_eq!(run(&mut every, 0..5).len(), 5);
}

#[test]
fn frames_until_decision_counts_down_to_each_decision() {
    let mut c = coach(Hashing::default());
    for t in 0..200 {
        let until = c.frames_until_decision();
        assert_eq!(until, if t == 0 { 1 } else { 60 - (t as u32 - 1) % 60 }, "frame {t}");
        assert_eq!(c.decision_due(), until == 1);
        let out = c.tick(t as u64 * FRAME_US, Ok(&world_at(t)), &info_at(t));
        assert_eq!(out.decided, until == 1, "frame {t}");
    }
    c.tick(200 * FRAME_US, Err(WorldError::BallMissing), &info_at(200));
    assert_eq!(c.frames_until_decision(), 41, "a refused frame does not count");
    c.reset();
    assert_eq!(c.frames_until_decision(), 1);
    let config = CoachConfig { decision_interval: 0, ..CoachConfig::default() };
    let mut every = Coach::new(Hashing::default(), TeamSkills::default(), config);
    every.tick(0, Ok(&world_at(0)), &info_at(0));
    assert_eq!(every.frames_until_decision(), 1);
}

#[test]
fn an_invalid_frame_stops_the_robots_and_changes_nothing() {
    let mut c = coach(FixedPolicy(Formation::OFFENSIVE));
    run(&mut c, 0..10);
    let (len, latest) = (c.stack().len(), c.stack().latest());
    let out = c.tick(10 * FRAME_US, Err(WorldError::BallMissing), &info_at(10));
    assert_eq!(out.stopped, Some(StopReason::InvalidFrame(WorldError::BallMissing)));
    assert_eq!((out.wheels, out.formation, out.decided), (STOP, Formation::OFFENSIVE, false));
    assert_eq!((c.stack().len(), c.stack().latest()), (len, latest));
    assert_eq!(c.idle(10 * FRAME_US + 1).wheels, STOP, "idle repeats the stop");
    assert_eq!(&run(&mut c, 11..61)[..], &[], "a refused frame does not count toward the next decision");
    assert_eq!(&run(&mut c, 61..62)[..], &[61]);
    assert_eq!(c.stats().invalid_frames, 1);
}

#[test]
fn lost_vision_stops_the_robots_until_frames_return() {
    let mut c = coach(FixedPolicy(Formation::BALANCED));
    assert_eq!(c.idle(0).stopped, Some(StopReason::VisionLost), "no frame yet");
    run(&mut c, 0..10);
    let last_valid = 9 * FRAME_US;
    let moving = c.idle(last_valid + 50_000);
    assert_eq!((moving.stopped, moving.wheels), (None, c.act(&world_at(9))));
    let soon = c.tick(last_valid + VISION_TIMEOUT_US, Err(WorldError::BallMissing), &info_at(10));
    assert_eq!(soon.stopped, Some(StopReason::InvalidFrame(WorldError::BallMissing)));
    for k in 1..5 {
        let late = c.tick(last_valid + VISION_TIMEOUT_US + k, Err(WorldError::BallMissing), &info_at(10));
        assert_eq!((late.stopped, late.wheels), (Some(StopReason::VisionLost), STOP));
    }
    assert_eq!(c.idle(last_valid + 1_000_000).stopped, Some(StopReason::VisionLost));
    assert_eq!(c.stats().vision_losses, 1);
    let back = c.tick(last_valid + 1_000_001, Ok(&world_at(10)), &info_at(10));
    assert_eq!((back.stopped, back.wheels), (None, c.act(&world_at(10))));
    let backwards = c.tick(0, Err(WorldError::BallMissing), &info_at(11));
    assert_eq!(backwards.stopped, Some(StopReason::InvalidFrame(WorldError::BallMissing)), "no time passed");
    assert_eq!(c.stats().vision_losses, 1);
}

#[test]
fn a_policy_error_keeps_the_formation() {
    let mut c = coach(Hashing { fail_on: Some(2), ..Hashing::default() });
    run(&mut c, 0..60);
    let before = c.formation();
    let out = c.tick(60 * FRAME_US, Ok(&world_at(60)), &info_at(60));
    assert!(out.decided);
    assert_eq!((out.decision, out.policy_error, out.formation), (None, Some(PolicyError::Failed), before));
    assert_eq!(out.wheels, c.act(&world_at(60)));
    assert_eq!((c.stats().decisions, c.stats().policy_errors), (1, 1));
}

#[test]
fn reset_starts_over() {
    let mut c = coach(FixedPolicy(Formation::HEAVILY_OFFENSIVE));
    run(&mut c, 0..30);
    c.reset();
    assert_eq!((c.formation(), c.stack().len()), (Formation::BALANCED, 0));
    assert_eq!(&run(&mut c, 30..31)[..], &[30]);
}

#[test]
fn the_same_frames_give_bit_identical_outputs() {
    let (mut a, mut b) = (coach(Hashing::default()), coach(Hashing::default()));
    for t in 0..500 {
        let w = world_at(t);
        let frame = if t % 37 == 5 { Err(WorldError::BallMissing) } else { Ok(&w) };
        let now = t as u64 * FRAME_US + if (200..210).contains(&t) { 10 * VISION_TIMEOUT_US } else { 0 };
        let (x, y) = (a.tick(now, frame, &info_at(t)), b.tick(now, frame, &info_at(t)));
        assert_eq!(x, y);
        let bits = |o: &TickOutput| o.wheels.map(|w| (w.left.to_bits(), w.right.to_bits()));
        assert_eq!(bits(&x), bits(&y));
    }
    assert_eq!(a.stats(), b.stats());
    assert!(a.stats().decisions >= 8 && a.stats().invalid_frames > 10);
}

#[test]
fn a_fixed_policy_drives_with_that_formations_skills() {
    let skills = TeamSkills::default();
    for f in [Formation::BALANCED, Formation::OFFENSIVE, Formation::HEAVILY_OFFENSIVE, "DDG".parse().unwrap()] {
        let mut c = coach(FixedPolicy(f));
        for t in 0..120 {
            let out = c.tick(t as u64 * FRAME_US, Ok(&world_at(t)), &info_at(t));
            assert_eq!((out.formation, out.wheels), (f, skills.commands(&world_at(t), f)));
        }
    }
}

#[test]
fn a_lead_observes_and_acts_on_the_world_carried_forward() {
    let lead_us = 50_000;
    let config = CoachConfig { vision_lead_us: lead_us, ..CoachConfig::default() };
    let mut led = Coach::new(Hashing::default(), TeamSkills::default(), config);
    let (mut ahead, mut as_seen) = (coach(Hashing::default()), coach(Hashing::default()));
    let mut changed = 0;
    for t in 0..200 {
        let mut w = world_at(t);
        for r in w.ours.iter_mut().chain(w.theirs.iter_mut()).flatten() {
            (r.vel, r.omega) = (Vec2::new(0.4, -0.3), 2.0);
        }
        let (now, info) = (t as u64 * FRAME_US, info_at(t));
        assert_eq!(led.led_ahead(&w, FRAME_PERIOD_US), crate::vision_lead::lead(&w, lead_us + FRAME_PERIOD_US));
        let out = led.tick(now, Ok(&w), &info);
        assert_eq!(out, ahead.tick(now, Ok(&crate::vision_lead::lead(&w, lead_us)), &info));
        assert_eq!(led.policy().last, ahead.policy().last, "the policy saw the world carried forward");
        changed += usize::from(out.wheels != as_seen.tick(now, Ok(&w), &info).wheels);
    }
    assert!(changed > 100, "a 50 ms lead changes the commands: {changed} of 200 frames");
}

#[test]
fn observe_and_act_see_what_tick_sees() {
    for vision_lead_us in [0, 50_000] {
        observe_and_act_see_what_tick_sees_leading_by(vision_lead_us);
    }
}

fn observe_and_act_see_what_tick_sees_leading_by(vision_lead_us: u64) {
    let config = CoachConfig { vision_lead_us, ..CoachConfig::default() };
    let led = || Coach::new(Hashing::default(), TeamSkills::default(), config);
    let (mut deployed, mut trained) = (led(), led());
    for t in 0..300 {
        let (mut w, info) = (world_at(t), info_at(t));
        for r in w.ours.iter_mut().flatten() {
            (r.vel, r.omega) = (Vec2::new(0.3, 0.2), -1.5);
        }
        let preview = trained.preview(&w, &info);
        let out = deployed.tick(t as u64 * FRAME_US, Ok(&w), &info);
        let obs = trained.observe(&w, &info);
        assert_eq!(preview, obs, "a preview is the observation the frame brings");
        assert_eq!(obs.is_some(), out.decided);
        if let Some(obs) = obs {
            assert_eq!(Some(obs), deployed.policy().last);
            let d = trained.policy_mut().decide(&obs).unwrap();
            trained.set_formation(d.formation);
        }
        assert_eq!((trained.formation(), trained.act(&w)), (out.formation, out.wheels));
    }
}

proptest! {
    #[test]
    fn any_sequence_is_safe(steps in proptest::collection::vec((0u8..3, any::<u64>(), 0usize..400), 1..80)) {
        let mut c = coach(Hashing::default());
        for (kind, now, t) in steps {
            let w = world_at(t);
            let out = match kind {
                0 => c.tick(now, Ok(&w), &info_at(t)),
                1 => c.tick(now, Err(WorldError::BallMissing), &info_at(t)),
                _ => c.idle(now),
            };
            prop_assert!(out.wheels.iter().all(|w| w.left.is_finite() && w.right.is_finite()));
            prop_assert!(out.stopped.is_none() || out.wheels == STOP);
            let expected = match kind {
                0 => out.stopped.is_none(),
                1 => out.stopped.is_some(),
                _ => true,
            };
            prop_assert!(expected, "tick kind {} gave {:?}", kind, out.stopped);
        }
    }
}
