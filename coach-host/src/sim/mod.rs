//! The match simulator: rigid-body physics of the field, the ball and the six robots, the
//! referee, and the match loop that runs two team controllers through coach-core's pipeline.

pub mod game;
pub mod judging;
pub mod physics;
pub mod referee;
