//! Match recordings: a versioned, append-only log of every vision frame, referee call, decision,
//! wheel command and radio byte, written by `coach play --record FILE` and by
//! `coach run --record FILE` ([`crate::run::record`]), read back by `coach replay FILE`.
//!
//! | file | what it is |
//! |---|---|
//! | [`format`](mod@format) | the records ([`Header`], [`FrameRecord`], [`TeamRecord`]) and the byte layout |
//! | [`writer`] | [`RecordingWriter`]: appends records, flushing each frame |
//! | [`reader`] | [`Recording`]: the header, then the frames as an iterator; damaged records skipped and counted |
//! | [`run_event`] | [`RunEvent`]: what a live run records beside its frames |
//! | [`recorder`] | [`MatchRecorder`]: a simulated match, frame by frame, into records |
//! | [`check`](mod@check) | `coach replay FILE --check`: fresh controllers must answer identically |
//! | [`paired`] | [`PairedMatch`](paired::PairedMatch): a match's frames with all six robots' commands, for replays on our physics |
//! | [`frames_csv`] | `coach replay FILE --csv OUT`: the frames as CSV lines, for analysis |
//! | [`command`] | the `coach replay` command |
//!
//! # Reading a recording
//!
//! [`Recording::open`] reads and checks the header (a file that is not a recording, or of a
//! format version this build does not read, is an error; format 1, from before the teams' lead,
//! is read as without one); the recording is then an iterator of
//! [`FrameRecord`]s. The iterator stops cleanly before a torn or corrupt last record (a writer
//! killed mid-frame) and [`Recording::tail`] says how many bytes it ignored. Each item is a
//! `Result` only for I/O errors.
//!
//! What a frame holds, for the tools built on it:
//!
//! - **Radio** (`coach replay FILE --radio serial:PATH`): [`FrameRecord::time_us`] (simulated
//!   or wall-clock microseconds, see [`Header::clock`]) and, per coached team in
//!   [`FrameRecord::teams`], [`TeamRecord::radio`]: the exact bytes of one
//!   [`coach_core::wire`] command frame, 0x00 delimiter included, with sequence number
//!   [`TeamRecord::seq`] (per team, from 0, wrapping).
//! - **Viewer**: [`FrameRecord::raw`] is the vision frame as received, absolute coordinates
//!   (metres, radians; ball and robots by colour and id, positions and `orientation`);
//!   [`FrameRecord::score`] gives (yellow, blue) and [`FrameRecord::time_left`] the fraction of
//!   the match left; per team, [`TeamRecord::formation`] holds the role of each robot id
//!   (`formation.0[id]`, a [`coach_core::formation::Role`]), [`TeamRecord::decision`] is set on
//!   frames where the policy decided, and [`FrameRecord::events`] holds the referee's calls as
//!   JSON text (`{"kind":"goal","scorer":"Yellow"}`).
//!
//! ```
//! use coach_host::recording::{Clock, FrameRecord, Header, Recording, RecordingWriter};
//! let header = Header::new("example", Clock::Wall, None, Vec::new());
//! let mut writer = RecordingWriter::new(Vec::new(), &header)?;
//! let frame = FrameRecord { frame: 0, time_us: 0, raw: Default::default(), events: vec![], teams: vec![] };
//! writer.write_frame(&frame)?;
//! let mut bytes = writer.into_inner();
//! bytes.extend_from_slice(&[7, 0, 0]); // a torn record, as a killed writer leaves
//! let mut recording = Recording::from_reader(&bytes[..])?;
//! assert_eq!(recording.header().source, "example");
//! for frame in &mut recording {
//!     let frame = frame?;
//!     for team in &frame.teams {
//!         let _to_send: &[u8] = &team.radio;
//!     }
//! }
//! assert_eq!((recording.frames_read(), recording.tail().map(|t| t.ignored_bytes)), (1, Some(3)));
//! # Ok::<(), coach_host::recording::RecordingError>(())
//! ```
//!
//! A file from a killed writer holds every frame but at most the last; a recording's teams are
//! named by their `coach` team specs, so a replay rebuilds them from the header (relative model
//! paths resolve from the working directory), and a learned team's model file must have the
//! same bytes as when recorded ([`ModelFingerprint`]).

pub mod check;
pub mod command;
mod error;
pub mod format;
pub mod frames_csv;
pub mod paired;
pub mod reader;
pub mod recorder;
pub mod run_event;
pub mod writer;

pub use check::{CheckError, CheckOutcome, CheckSummary, Difference, check, check_file};
pub use error::RecordingError;
pub use format::{
    Clock, DecisionRecord, FORMAT_VERSION, FrameRecord, Header, InfoRecord, MAGIC, ModelFingerprint,
    RefereeEventRecord, SimSetup, TeamHeader, TeamRecord,
};
pub use reader::{Damage, MAX_RESYNC_BYTES, Recording, Tail, TailReason};
pub use recorder::{MatchRecorder, RecordedMatch, match_header, match_path, play_recorded, radio_bytes, team_record};
pub use run_event::RunEvent;
pub use writer::RecordingWriter;
