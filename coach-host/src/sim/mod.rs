//! The match simulator: rigid-body physics of the field, the ball and the six robots, the
//! referee, and the match loop that runs two team controllers through coach-core's pipeline.

pub mod area_play;
pub mod dropout;
pub mod game;
pub mod judging;
pub mod latency;
pub mod physics;
pub mod probe;
pub mod probe_figures;
pub mod realism;
pub mod referee;
pub mod referee_placement;
