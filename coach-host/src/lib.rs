//! coach-host: the std side of coach-rl: the simulator and its referee, the opponents, and the
//! `coach` command line. Every decision and every wheel command comes from coach-core; this
//! crate only moves data to and from it.
//!
//! | module | what it is |
//! |---|---|
//! | [`sim`] | rapier2d physics, the referee, one match frame by frame |
//! | [`team`] | team controllers: fixed formations and the ball-position coach |
//! | [`cli`] | the `coach` command line |

pub mod cli;
pub mod sim;
pub mod team;
