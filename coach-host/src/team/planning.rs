//! A planning team's plans, made a few frames ahead of the decision they are for.
//!
//! A [`FormationPlanner`] chooses a planning team's formations. Its planning takes milliseconds
//! (the rollout planner: about 10 ms on two free cores; p50 38 ms, p99 85 ms on the two cores
//! beside two league matches of FIRASim and VSSReferee), too long for the frame whose commands
//! wait on it, so the team asks for the plan
//! [`PLAN_AHEAD_FRAMES`] valid frames *before* a decision, with that frame's world carried as
//! many [`FRAME_PERIOD_US`] further forward: the world the decision will act on, as far as the
//! velocities tell. The decision's frame then only picks the plan up.
//!
//! The planner splits its work in two ([`FormationPlanner::prepare`]): what changes its state
//! (cheap, on the team's thread) and a [`PlanJob`], the planning itself, which owns what it needs.
//! A team runs the job at once ([`Planning::inline`], the simulator: deterministic), or on a
//! thread of its own ([`Planning::in_background`], `coach run`: the job runs while the loop
//! handles the frames before the decision). Both answer the same formation for the same frames, since the job
//! is the same; only when it is run differs.
//!
//! Promises:
//! - the decision's frame waits for a plan still running, in the background for at most the wait
//!   it was given ([`PLAN_WAIT`] under `coach run`), so its commands are late by no more than that;
//!   a plan that is not done by then, or whose job panicked, answers the formation in force, and
//!   the team plays on (a thread that cannot be started runs the job on the team's);
//! - a plan is used only for the decision it was made for: a reset drops it, and so does a gap of
//!   more than [`STALE_PLAN_US`] between the frame it was made on and the decision's frame
//!   (vision lost in between), which plans again on the decision's own frame;
//! - with no frame to plan ahead on (the first decision of a match or half, after a reset, or
//!   with a decision interval of [`PLAN_AHEAD_FRAMES`] or less) the plan is made on the
//!   decision's frame itself; in the background it too is waited for only as long as the wait,
//!   so under `coach run` such a decision mostly keeps the formation in force;
//! - a plan dropped or not waited for has still moved the planner's own state on (its count of
//!   decisions, its base policy's memory), as it does inline: the same frames give the same plans.

use std::fmt;
use std::sync::{Arc, Condvar, Mutex, PoisonError};
use std::time::{Duration, Instant};

use coach_core::coach::{Coach, FRAME_PERIOD_US};
use coach_core::formation::Formation;
use coach_core::observation::MatchInfo;
use coach_core::world::World;
use tracing::{debug, warn};

use super::TeamPolicy;

/// The planning for one decision, to be run once, on any thread.
pub type PlanJob = Box<dyn FnOnce() -> Formation + Send>;

/// Valid frames from the one a plan is made on to the decision it is for: 67 ms, which with
/// [`PLAN_WAIT`] covers 97 % of the plans on this two-core machine beside two league matches.
pub const PLAN_AHEAD_FRAMES: u32 = 4;

/// The longest time from the frame a plan was made on to the decision's frame, microseconds:
/// two frame periods more than planned for.
pub const STALE_PLAN_US: u64 = (PLAN_AHEAD_FRAMES as u64 + 2) * FRAME_PERIOD_US;

/// The longest a decision's frame waits under `coach run` for a plan still running: half a frame
/// period, on top of the [`PLAN_AHEAD_FRAMES`] frame periods the plan has had since it started.
pub const PLAN_WAIT: Duration = Duration::from_millis(8);

/// What chooses a planning team's formations outside its policy.
pub trait FormationPlanner: fmt::Debug + Send + Sync {
    /// The work of planning the next decision, given the world that decision will act on (team
    /// frame, carried forward by the team's vision lead and to the decision's frame), the match
    /// situation and the formation in force: whatever moves the planner's own state on happens
    /// here, and the job does the rest.
    fn prepare(&mut self, world: &World, info: &MatchInfo, in_force: Formation) -> PlanJob;

    /// A new match or half.
    fn reset(&mut self);

    /// A copy, to clone the team that holds it.
    fn boxed_clone(&self) -> Box<dyn FormationPlanner>;
}

impl Clone for Box<dyn FormationPlanner> {
    fn clone(&self) -> Self {
        self.boxed_clone()
    }
}

/// Where a plan's answer lands: `None` while it is being worked out, `Some(None)` if its job
/// never finished.
#[derive(Debug, Default)]
struct PlanSlot {
    answer: Mutex<Option<Option<Formation>>>,
    filled: Condvar,
}

impl PlanSlot {
    fn fill(&self, answer: Option<Formation>) {
        let mut slot = self.answer.lock().unwrap_or_else(PoisonError::into_inner);
        if slot.is_none() {
            *slot = Some(answer);
            self.filled.notify_all();
        }
    }

    /// The answer, waiting for it until `deadline` at most (`None` after that).
    fn wait_until(&self, deadline: Instant) -> Option<Formation> {
        let mut slot = self.answer.lock().unwrap_or_else(PoisonError::into_inner);
        loop {
            if let Some(answer) = *slot {
                return answer;
            }
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return None;
            }
            slot = self.filled.wait_timeout(slot, left).unwrap_or_else(PoisonError::into_inner).0;
        }
    }
}

/// Fills its slot with "no answer" when dropped unfilled: a job that panics still answers.
struct FillOnDrop(Arc<PlanSlot>);

impl Drop for FillOnDrop {
    fn drop(&mut self) {
        self.0.fill(None);
    }
}

/// A plan made for the coming decision.
#[derive(Clone, Debug)]
enum PendingPlan {
    /// Worked out already.
    Ready(Formation),
    /// Being worked out on another thread (copies of a team share it), since then.
    Working(Arc<PlanSlot>, Instant),
}

impl PendingPlan {
    /// The plan's formation, waiting at most `wait` for one still being worked out.
    fn answer(self, wait: Duration) -> Option<Formation> {
        match self {
            PendingPlan::Ready(formation) => Some(formation),
            PendingPlan::Working(slot, started) => {
                let answer = slot.wait_until(Instant::now() + wait.min(Duration::from_secs(3600)));
                if answer.is_none() {
                    warn!(
                        "a plan was not done {:.1} ms after it started, or failed",
                        started.elapsed().as_secs_f64() * 1e3
                    );
                }
                answer
            }
        }
    }
}

/// A planning team's planner, when it plans and the plan it made.
#[derive(Clone, Debug)]
pub struct Planning {
    planner: Box<dyn FormationPlanner>,
    /// How long a decision waits for a plan running on a thread of its own; `None`: plans run
    /// on the team's thread.
    background: Option<Duration>,
    /// The plan for the coming decision and the time of the frame it was made on.
    pending: Option<(PendingPlan, u64)>,
}

impl Planning {
    /// Plans run on the team's thread, on the frame [`PLAN_AHEAD_FRAMES`] before the decision.
    pub fn inline(planner: Box<dyn FormationPlanner>) -> Planning {
        Planning { planner, background: None, pending: None }
    }

    /// Plans run on a thread of their own, started on the frame they are made on; the
    /// decision's frame waits at most `wait` for one not done yet.
    pub fn in_background(self, wait: Duration) -> Planning {
        Planning { background: Some(wait), ..self }
    }

    /// Before `coach` ticks `seen` at `now_us`: the formation its decision on this frame is to
    /// answer, if this frame brings one; [`PLAN_AHEAD_FRAMES`] frames before a decision, starts
    /// that decision's plan.
    pub fn before_tick(
        &mut self,
        coach: &Coach<TeamPolicy>,
        now_us: u64,
        seen: &World,
        info: &MatchInfo,
    ) -> Option<Formation> {
        let in_force = coach.formation();
        match coach.frames_until_decision() {
            1 => {
                let planned = self.pending.take().filter(|(_, at)| now_us.saturating_sub(*at) <= STALE_PLAN_US);
                let plan = match planned {
                    Some((plan, _)) => plan,
                    None => {
                        let job = self.planner.prepare(&coach.led(seen), info, in_force);
                        self.start(job)
                    }
                };
                Some(plan.answer(self.background.unwrap_or_default()).unwrap_or(in_force))
            }
            until if until == PLAN_AHEAD_FRAMES + 1 => {
                let ahead_us = u64::from(PLAN_AHEAD_FRAMES) * FRAME_PERIOD_US;
                let job = self.planner.prepare(&coach.led_ahead(seen, ahead_us), info, in_force);
                self.pending = Some((self.start(job), now_us));
                None
            }
            _ => None,
        }
    }

    /// Runs `job` here, or starts it on a thread of its own.
    fn start(&self, job: PlanJob) -> PendingPlan {
        if self.background.is_some() { spawn(job) } else { PendingPlan::Ready(job()) }
    }

    /// A new match or half: the planner starts over and a plan made drops.
    pub fn reset(&mut self) {
        self.planner.reset();
        self.pending = None;
    }
}

/// Runs `job` on a thread of its own, or here if none can be started (a panic then answering
/// nothing, as on its own thread).
fn spawn(job: PlanJob) -> PendingPlan {
    let slot = Arc::new(PlanSlot::default());
    let filler = FillOnDrop(Arc::clone(&slot));
    let job_cell = Arc::new(Mutex::new(Some(job)));
    let for_thread = Arc::clone(&job_cell);
    let started = Instant::now();
    let thread = std::thread::Builder::new().name("planner".to_string()).spawn(move || {
        let job = for_thread.lock().unwrap_or_else(PoisonError::into_inner).take();
        if let Some(job) = job {
            let running = Instant::now();
            let formation = job();
            let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
            debug!(thread_start_ms = ms(running - started), plan_ms = ms(running.elapsed()), "plan done");
            filler.0.fill(Some(formation));
        }
    });
    if let Err(e) = thread {
        warn!("cannot start a planning thread ({e}); planning on this one");
        let job = job_cell.lock().unwrap_or_else(PoisonError::into_inner).take();
        slot.fill(job.and_then(|job| std::panic::catch_unwind(std::panic::AssertUnwindSafe(job)).ok()));
    }
    PendingPlan::Working(slot, started)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::team::Team;
    use coach_core::field::Vec2;
    use coach_core::vision_lead::lead;
    use coach_core::world::{Ball, Robot};
    use std::time::Duration;

    const LEAD_US: u64 = 20_000;
    const AHEAD_US: u64 = PLAN_AHEAD_FRAMES as u64 * FRAME_PERIOD_US;
    /// The frame, [`PLAN_AHEAD_FRAMES`] before the decision of frame 60, that its plan is made on.
    const PLANNED_ON: u64 = 60 - PLAN_AHEAD_FRAMES as u64;

    /// Answers a formation read off the world it is given, logs that world, and can be told to
    /// take its time or to panic on a given plan.
    #[derive(Clone, Debug, Default)]
    struct Logging {
        log: Arc<Mutex<Vec<World>>>,
        sleep: Duration,
        panic_on: Option<usize>,
    }

    fn formation_of(world: &World) -> Formation {
        let bits = world.ball.pos.x.to_bits() ^ world.ball.pos.y.to_bits().rotate_left(7);
        Formation::from_index((bits % 27) as u8).unwrap_or(Formation::BALANCED)
    }

    impl FormationPlanner for Logging {
        fn prepare(&mut self, world: &World, _: &MatchInfo, _: Formation) -> PlanJob {
            let mut log = self.log.lock().unwrap();
            log.push(*world);
            let (answer, sleep, panics) = (formation_of(world), self.sleep, self.panic_on == Some(log.len()));
            Box::new(move || {
                std::thread::sleep(sleep);
                assert!(!panics, "the test's planner fails this plan");
                answer
            })
        }

        fn reset(&mut self) {}

        fn boxed_clone(&self) -> Box<dyn FormationPlanner> {
            Box::new(self.clone())
        }
    }

    fn world_at(t: u64) -> World {
        let s = t as f32 * 0.013;
        let moving =
            |x: f32| Some(Robot { vel: Vec2::new(0.3, -0.2), omega: 1.5, ..Robot::at(Vec2::new(x, s - 0.5), s) });
        World {
            ball: Ball { pos: Vec2::new(0.6 * s.sin(), 0.4 * s.cos()), vel: Vec2::new(0.8, 0.5) },
            ours: [moving(-0.6), moving(-0.2), moving(0.2)],
            theirs: [moving(0.6), None, moving(0.3)],
        }
    }

    fn team(planner: &Logging) -> Team {
        let mut team = Team::planning("logging".to_string(), Box::new(planner.clone()));
        team.set_vision_lead_us(LEAD_US);
        team
    }

    fn decisions(team: &mut Team, frames: std::ops::Range<u64>) -> Vec<(u64, Formation)> {
        let info = MatchInfo::KICK_OFF;
        let tick = |t: u64, team: &mut Team| team.tick(t * FRAME_PERIOD_US, Ok(&world_at(t)), &info);
        frames.filter_map(|t| tick(t, team).decision.map(|d| (t, d.formation))).collect()
    }

    #[test]
    fn a_plan_is_made_ahead_of_its_decision_on_the_world_carried_to_it() {
        let planner = Logging::default();
        let mut team = team(&planner);
        let decided = decisions(&mut team, 0..130);
        let led = |t: u64, ahead: u64| lead(&world_at(t), LEAD_US + ahead);
        let expected = vec![led(0, 0), led(PLANNED_ON, AHEAD_US), led(PLANNED_ON + 60, AHEAD_US)];
        assert_eq!(*planner.log.lock().unwrap(), expected, "the first on its own frame, then ahead");
        let answers: Vec<(u64, Formation)> =
            [0, 60, 120].into_iter().zip(&expected).map(|(t, w)| (t, formation_of(w))).collect();
        assert_eq!(decided, answers);
        assert!(answers.windows(2).any(|w| w[0].1 != w[1].1), "the answers differ, so the test shows which was used");
    }

    #[test]
    fn in_background_a_team_decides_as_it_does_inline() {
        let mut inline = team(&Logging { sleep: Duration::from_millis(5), ..Logging::default() });
        let mut background = team(&Logging { sleep: Duration::from_millis(30), ..Logging::default() });
        assert!(background.plan_in_background(Duration::from_secs(60)));
        let planned_on = [lead(&world_at(0), LEAD_US), lead(&world_at(PLANNED_ON), LEAD_US + AHEAD_US)];
        let answers = planned_on.map(|w| formation_of(&w));
        assert!(answers.windows(2).any(|w| w[0] != w[1]), "the plans differ, so keeping the formation would show");
        let info = MatchInfo::KICK_OFF;
        for t in 0..190 {
            let (now, world) = (t * FRAME_PERIOD_US, world_at(t));
            assert_eq!(background.tick(now, Ok(&world), &info), inline.tick(now, Ok(&world), &info), "frame {t}");
        }
        assert_eq!(background.stats().decisions, 4);
        let mut fixed = crate::team::TeamSpec::Fixed(Formation::BALANCED).build();
        assert!(!fixed.plan_in_background(PLAN_WAIT), "a team that does not plan says so");
    }

    #[test]
    fn in_background_a_plan_not_done_in_time_keeps_the_formation_in_force() {
        let planner = Logging { sleep: Duration::from_millis(300), ..Logging::default() };
        let mut team = team(&planner);
        team.plan_in_background(Duration::from_millis(1));
        let decided = decisions(&mut team, 0..61);
        let first_answer = formation_of(&lead(&world_at(0), LEAD_US));
        let late_answer = formation_of(&lead(&world_at(PLANNED_ON), LEAD_US + AHEAD_US));
        assert!(first_answer != Formation::BALANCED && late_answer != Formation::BALANCED, "the plans would show");
        assert_eq!(decided, [(0, Formation::BALANCED), (60, Formation::BALANCED)], "neither plan was waited for");
        assert_eq!(planner.log.lock().unwrap().len(), 2, "the first, on its own frame, and one ahead");
    }

    #[test]
    fn a_plan_that_panics_in_the_background_keeps_the_formation_in_force() {
        let planner = Logging { panic_on: Some(2), ..Logging::default() };
        let mut team = team(&planner);
        team.plan_in_background(Duration::from_secs(60));
        let decided = decisions(&mut team, 0..130);
        assert_eq!(decided[0], (0, formation_of(&lead(&world_at(0), LEAD_US))));
        let failed_answer = formation_of(&lead(&world_at(PLANNED_ON), LEAD_US + AHEAD_US));
        assert_ne!(failed_answer, decided[0].1, "the failed plan would have changed the formation");
        assert_eq!(decided[1], (60, decided[0].1), "the failed plan kept the formation");
        assert_eq!(decided[2], (120, formation_of(&lead(&world_at(PLANNED_ON + 60), LEAD_US + AHEAD_US))));
        assert_eq!(planner.log.lock().unwrap().len(), 3, "the failed plan was not made again");
    }

    #[test]
    fn a_plan_made_before_lost_vision_or_a_reset_is_dropped() {
        let planner = Logging::default();
        let mut team = team(&planner);
        decisions(&mut team, 0..60);
        let late = PLANNED_ON * FRAME_PERIOD_US + STALE_PLAN_US + 1;
        let out = team.tick(late, Ok(&world_at(200)), &MatchInfo::KICK_OFF);
        let replanned = lead(&world_at(200), LEAD_US);
        assert_eq!(out.decision.map(|d| d.formation), Some(formation_of(&replanned)));
        assert_eq!(planner.log.lock().unwrap().last(), Some(&replanned), "planned again on the decision's frame");
        decisions(&mut team, 201..260);
        assert_eq!(planner.log.lock().unwrap().len(), 4, "the next plan is made before frame 260");
        team.reset();
        let out = team.tick(260 * FRAME_PERIOD_US, Ok(&world_at(260)), &MatchInfo::KICK_OFF);
        assert_eq!(out.decision.map(|d| d.formation), Some(formation_of(&lead(&world_at(260), LEAD_US))));
        assert_eq!(planner.log.lock().unwrap().len(), 5, "the plan made for frame 260 was dropped");
    }
}
