//! coach-host: the std side of coach-rl: the simulator and its referee, the opponents, and the
//! `coach` command line. Every decision and every wheel command comes from coach-core; this
//! crate only moves data to and from it.
//!
//! | module | what it is |
//! |---|---|
//! | [`sim`] | rapier2d physics, the referee, one match frame by frame |
//! | [`team`] | the one coach loop every team plays (fixed formations, the ball coach, learned models, the trainer's learner) |
//! | [`model`] | policy networks: plain specs, ONNX files, tract inference |
//! | [`learned`] | learned policies: a model file compiled once into coach-core's MLP, checked once |
//! | [`train`] | the training environment, DDQN and DDPG, `coach train` |
//! | [`eval`] | `coach eval`: frozen policies against opponents, the paper's tables, `results.md` |
//! | [`outcome`] | one evaluation match from the policy's side; the formations it played most |
//! | [`figures`] | learning curves, action distribution and penalties–goals figures (PNG and SVG) |
//! | [`bench`](mod@bench) | `coach bench tick` and `coach bench infer`: the coach tick and inference on recorded play |
//! | [`net`] | FIRASim and VSSReferee over UDP: messages, vision, referee calls, commands, `coach sim-server` |
//! | [`run`] | `coach run`: the deployment loop, vision and referee in, wheel commands out |
//! | [`recording`] | match recordings: `coach play --record`, `coach replay FILE --check` |
//! | [`view`] | the browser viewer: `coach view`, `coach view --export`, `coach play --view` |
//! | [`radio`] | the serial radio link: `serial:PATH@BAUD`, reconnection, link stats, fault injection, `coach bench radio` |
//! | [`arg_values`] | command-line value parsers the commands share |
//! | [`vision_args`] | the simulated-vision flags (dropout, latency, the lead, the hold) `coach play` and `coach eval` share |
//! | [`cli`] | the `coach` command line |
//!
//! The modules that take bytes from outside the process (`net`, `radio`, `recording`, `view`)
//! deny `unwrap`, `expect`, `panic!` and unchecked indexing (tests excepted, `clippy.toml`), so
//! that no datagram, serial byte, recording or HTTP request can panic them; the workspace denies
//! `unsafe` but for the counting allocator.
//!
//! Errors: each library module returns its own `thiserror` enum ([`model::ModelError`],
//! [`train::error::TrainError`], [`figures::FigureError`], [`eval::card::CardError`],
//! [`recording::RecordingError`], [`view::ViewError`], [`run::runner::RunError`],
//! [`radio::RadioRunError`], [`net::sim_server::ServeError`], [`bench::BenchError`], ...), whose
//! message carries its cause once and names no `source`, so `{}` and a chain of causes print the
//! same text. `anyhow` is the command layer's: [`cli`] and each subcommand's entry (the `run` and
//! `command` functions, `*/command.rs`) with their private helpers; inside the library it
//! appears only as tract's own error type, in [`model::ModelError::Tract`].

#[cfg(feature = "cli")]
pub mod arg_values;
#[cfg(feature = "cli")]
pub mod bench;
#[cfg(feature = "cli")]
pub mod cli;
#[cfg(feature = "cli")]
pub mod eval;
#[cfg(feature = "cli")]
pub mod figures;
pub mod learned;
pub mod model;
#[deny(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::indexing_slicing)]
#[cfg(feature = "cli")]
pub mod net;
pub mod outcome;
#[deny(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::indexing_slicing)]
#[cfg(feature = "cli")]
pub mod radio;
#[deny(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::indexing_slicing)]
#[cfg(feature = "cli")]
pub mod recording;
#[cfg(feature = "cli")]
pub mod run;
pub mod sim;
pub mod team;
pub mod train;
#[deny(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::indexing_slicing)]
#[cfg(feature = "cli")]
pub mod view;
#[cfg(feature = "cli")]
pub mod vision_args;
