//! coach-core: everything on the path from a vision frame to wheel commands and radio bytes,
//! with neither `std` nor `alloc`, no `unsafe`, and no hidden state: time and randomness are
//! inputs, so the same inputs give the same outputs, bit for bit, on the simulator, in training
//! and at a competition.
//!
//! The modules are layers in data-flow order; each uses only those before it:
//!
//! | layer | module | what it is |
//! |---|---|---|
//! | geometry | [`field`] | the Division B field, the team-relative frame |
//! | robots | [`robot`] | the differential-drive model, wheel speeds |
//! | vision | [`world`] | raw frames validated into a world state |
//! | vision | [`vision_hold`] | short gaps in vision bridged by the last sightings |
//! | vision | [`vision_lead`] | a late frame's world carried forward to now |
//! | memory | [`stack`] | the fixed-size frame stack |
//! | input | [`observation`] | per-frame features and the stacked policy input |
//! | output | [`formation`] | roles, formations, the 27 actions |
//! | decision | [`policy`] | the policy trait, network outputs → formation |
//! | decision | [`ball_policy`] | the ball-position coach as a policy |
//! | decision | [`position_policy`] | the position coach: roles from where the robots are |
//! | inference | [`mlp`] | compiled model blobs, a no-alloc MLP policy |
//! | rules | [`rules`] | goals, penalties, attack faults |
//! | learning | [`reward`] | ball potential and event rewards |
//! | control | [`motion`] | target → wheel speeds, obstacle avoidance |
//! | prediction | [`predict`] | where a rolling ball crosses a line |
//! | skills | [`skills`] | attacker, defender, goalkeeper; a formation → three commands |
//! | restarts | [`placement`] | kick-off, penalty, goal kick and free-ball placements |
//! | restarts | [`side_witness`] | our side, as the referee's ball placement for a restart shows it |
//! | loop | [`coach`] | one frame in, wheel commands out: observe, decide, act |
//! | radio | [`wire`] | the command and reply frames to the robots |
//!
//! No public function panics on any input; the few `# Panics` sections say otherwise.
#![no_std]
#![forbid(unsafe_code)]
#![deny(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::indexing_slicing)]
#![warn(missing_docs)]

pub mod ball_policy;
pub mod coach;
pub mod field;
pub mod formation;
pub mod mlp;
pub mod motion;
pub mod observation;
pub mod placement;
pub mod policy;
pub mod position_policy;
pub mod predict;
pub mod reward;
pub mod robot;
pub mod rules;
pub mod side_witness;
pub mod skills;
pub mod stack;
pub mod vision_hold;
pub mod vision_lead;
pub mod wire;
pub mod world;

#[cfg(test)]
mod error_types {
    //! Every coach-core error is a `core::error::Error`, so a std program can box it, chain it as
    //! a source, or hand it to `anyhow` and `thiserror` types as is.

    use core::error::Error;

    fn described(e: &(dyn Error + Send + Sync + 'static)) -> bool {
        let mut text = heapless::String::<96>::new();
        core::fmt::write(&mut text, format_args!("{e}")).is_ok() && !text.is_empty() && e.source().is_none()
    }

    #[test]
    fn every_error_enum_implements_the_error_trait() {
        assert!(described(&crate::formation::ParseFormationError::BadLetter('X')));
        assert!(described(&crate::world::WorldError::BallMissing));
        assert!(described(&crate::wire::DecodeError::NonCanonical));
        assert!(described(&crate::wire::EncodeError::BufferTooSmall));
        assert!(described(&crate::mlp::BlobError::BufferTooSmall { needed: 3 }));
        assert!(described(&crate::mlp::MlpError::Inconsistent));
        assert!(described(&crate::policy::PolicyError::NotFinite));
    }
}
