//! Regression (hardening issue, defect 10, and the error-type work after it): an error whose
//! message printed its cause and also named it as its `source` said the cause twice when the
//! command line printed the chain of causes (`{:#}`): "Is a directory (os error 21): Is a
//! directory (os error 21)". Every library error type now carries its cause in its message and
//! not as a source, so `{}` and `{:#}` print the same text, with the cause once. Each case below
//! is a real failure of the library call, not a hand-built value where one can be had.

use std::path::Path;

use coach_host::eval::card::{self, CardError};
use coach_host::figures::{self, FigureError};
use coach_host::learned::OwnedMlp;
use coach_host::model::ModelError;
use coach_host::net::command::OutputError;
use coach_host::radio::RadioAddress;
use coach_host::radio::link::{LinkConfig, LinkError, RadioLink};
use coach_host::recording::{CheckError, Recording, RecordingError};
use coach_host::train::error::TrainError;
use coach_host::train::run::EpisodeLogger;

/// A directory: reading it as a file fails with the same OS error every time.
fn a_directory() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn io_cause() -> String {
    std::fs::read(a_directory()).unwrap_err().to_string()
}

/// The chain printed as the command line prints it, checked to be the message itself, with the
/// cause in it once.
fn printed_once<E: std::error::Error + Send + Sync + 'static>(err: E, cause: &str) -> String {
    let plain = err.to_string();
    let chain = format!("{:#}", anyhow::Error::from(err));
    assert_eq!(chain, plain, "the error has a source the message already prints");
    assert_eq!(chain.matches(cause).count(), 1, "{chain}");
    chain
}

#[test]
fn recording_errors_name_their_cause_once() {
    let Err(err) = Recording::open(a_directory()) else { panic!("a directory is not a recording") };
    let text = printed_once(err, &io_cause());
    assert!(text.starts_with("reading or writing the recording failed: "), "{text}");
    let check = CheckError::from(RecordingError::from(std::fs::read(a_directory()).unwrap_err()));
    printed_once(check, &io_cause());
}

#[test]
fn model_errors_name_their_cause_once() {
    let Err(read) = OwnedMlp::load(a_directory()) else { panic!("a directory is not a model") };
    assert!(matches!(read, ModelError::Read { .. } | ModelError::NotOnnx { .. }), "{read:?}");
    printed_once(read, &io_cause());
    let Err(blob) = OwnedMlp::from_blob(b"not a blob", Path::new("x.mlp")) else { panic!("refused") };
    let text = printed_once(blob, "x.mlp");
    assert!(text.contains("not a usable compiled model"), "{text}");
}

#[test]
fn training_and_figure_errors_name_their_cause_once() {
    let Err(log) = EpisodeLogger::open(a_directory(), false) else { panic!("a directory is not a log file") };
    assert!(matches!(log, TrainError::Io { .. }), "{log:?}");
    printed_once(log, &io_cause());
    let Err(figure) = figures::read_log(a_directory()) else { panic!("a directory is not a log") };
    assert!(matches!(figure, FigureError::ReadLog { .. }), "{figure:?}");
    printed_once(figure, &io_cause());
    let Err(card) = card::read_card(a_directory()) else { panic!("a directory is not a card") };
    assert!(matches!(card, CardError::Read { .. }), "{card:?}");
    printed_once(card, &io_cause());
}

#[test]
fn link_and_output_errors_name_their_cause_once() {
    let address: RadioAddress = "serial:/nonexistent/coach-radio@115200".parse().unwrap();
    let Err(err) = RadioLink::open(&address, LinkConfig::default()) else { panic!("no such port") };
    let LinkError::Open { cause, .. } = &err else { panic!("{err:?}") };
    let cause = cause.to_string();
    printed_once(err, &cause);
    printed_once(OutputError::from(std::fs::read(a_directory()).unwrap_err()), &io_cause());
}
