//! coach-host: the std side of coach-rl: the simulator and its referee, the opponents, and the
//! `coach` command line. Every decision and every wheel command comes from coach-core; this
//! crate only moves data to and from it.
//!
//! | module | what it is |
//! |---|---|
//! | [`sim`] | rapier2d physics, the referee, one match frame by frame |
//! | [`team`] | team controllers: fixed formations, the ball-position coach, learned policies |
//! | [`model`] | policy networks: plain specs, ONNX files, tract inference |
//! | [`learned`] | learned policies as team controllers, through coach-core's coach loop |
//! | [`train`] | the training environment, DDQN and DDPG, `coach train` |
//! | [`cli`] | the `coach` command line |

pub mod cli;
pub mod learned;
pub mod model;
pub mod sim;
pub mod team;
pub mod train;
