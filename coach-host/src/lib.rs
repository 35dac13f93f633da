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
//! | [`eval`] | `coach eval`: frozen policies against opponents, the paper's tables, `results.md` |
//! | [`figures`] | learning curves, action distribution and penalties–goals figures (PNG and SVG) |
//! | [`bench`](mod@bench) | `coach bench tick` and `coach bench infer`: the coach tick and inference on recorded play |
//! | [`cli`] | the `coach` command line |

pub mod bench;
pub mod cli;
pub mod eval;
pub mod figures;
pub mod learned;
pub mod model;
pub mod sim;
pub mod team;
pub mod train;
