//! `coach run`'s settings: command-line flags over a TOML file over defaults.
//!
//! Every flag has a key of the same name in the file (`vision`, `iface`, `commands`, `radio`,
//! `policy`, `team`, `side`, `swap-at-half`, `keep-side`, `referee`, `placements`, `duration`,
//! `half-secs`, `record`, `view`, `port`); a flag
//! given on the command line wins over the file (a relative `record` path is taken from the
//! working directory). Unknown keys, bad addresses, a bad team or policy are
//! [`UsageError`]s, which the command reports with exit code 2.
//!
//! ```
//! use coach_host::run::config::FileConfig;
//! let file: FileConfig = toml::from_str("team = \"blue\"\npolicy = \"balanced\"\n").unwrap();
//! assert_eq!(file.team.as_deref(), Some("blue"));
//! assert!(toml::from_str::<FileConfig>("colour = \"blue\"").is_err());
//! ```

use std::net::{Ipv4Addr, SocketAddrV4};
use std::path::{Path, PathBuf};
use std::time::Duration;

use coach_core::field::Side;
use coach_core::world::TeamColor;
use serde::Deserialize;

use super::runner::RunSettings;
use crate::net::socket::{self, parse_endpoint};
use crate::team::TeamSpec;

/// A mistake in what `coach run` was told: exit code 2.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
#[error("{0}")]
pub struct UsageError(pub String);

/// The `coach run` flags.
#[derive(Debug, Default, clap::Args)]
pub struct RunArgs {
    /// Vision: firasim (224.0.0.1:10002) or firasim://ADDR:PORT (multicast group or unicast).
    #[arg(long)]
    pub vision: Option<String>,
    /// Interface multicast is joined on and sent from [default: 127.0.0.1].
    #[arg(long)]
    pub iface: Option<String>,
    /// Commands to FIRASim: firasim (127.0.0.1:20011) or firasim://ADDR:PORT.
    #[arg(long)]
    pub commands: Option<String>,
    /// Commands over the serial radio: `serial:PATH[@BAUD]`.
    #[arg(long)]
    pub radio: Option<String>,
    /// The team: balanced, offensive, heavily-offensive, ball-coach, formation:XYZ or onnx:PATH.
    #[arg(long)]
    pub policy: Option<String>,
    /// Our colour: yellow or blue.
    #[arg(long)]
    pub team: Option<String>,
    /// The side we defend in the first half: left (−x) or right [default: yellow left, blue right].
    #[arg(long)]
    pub side: Option<String>,
    /// Change sides when the referee reports the second half. VSSReferee never swaps sides, so
    /// without this the side stays the same all match.
    #[arg(long)]
    pub swap_at_half: bool,
    /// Keep our side whatever the referee's ball placements show. Without this, a goal kick's or
    /// a penalty's ball on its spot in the other half than we expect changes our side.
    #[arg(long)]
    pub keep_side: bool,
    /// Referee calls: vssref (224.5.23.2:10003) or vssref://ADDR:PORT.
    #[arg(long)]
    pub referee: Option<String>,
    /// Where placements go: vssref (224.5.23.2:10004) or vssref://ADDR:PORT.
    #[arg(long)]
    pub placements: Option<String>,
    /// A TOML file with any of these settings (flags win).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Stop after this many seconds.
    #[arg(long, allow_negative_numbers = true)]
    pub duration: Option<String>,
    /// Length of a half in seconds, for the time left the policy sees [default: 300].
    #[arg(long, allow_negative_numbers = true)]
    pub half_secs: Option<String>,
    /// Record every frame, referee call, decision, wheel command and radio byte to this file
    /// (read it back with `coach replay FILE --check`).
    #[arg(long)]
    pub record: Option<PathBuf>,
    /// Watch the running match in the browser (the `coach play --view` page, on 127.0.0.1).
    #[arg(long)]
    pub view: bool,
    /// Port of the viewer on 127.0.0.1, with --view (0: any free port) [default: 8091].
    #[arg(long)]
    pub port: Option<u16>,
    /// Carry each frame's world this many ms forward before acting on it, to make up for the
    /// vision's latency (at most 200) [default: 0].
    #[arg(long)]
    pub vision_lead_ms: Option<u64>,
    /// No status line.
    #[arg(long)]
    pub quiet: bool,
}

/// The same settings, from a TOML file.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct FileConfig {
    /// See [`RunArgs::vision`].
    pub vision: Option<String>,
    /// See [`RunArgs::iface`].
    pub iface: Option<String>,
    /// See [`RunArgs::commands`].
    pub commands: Option<String>,
    /// See [`RunArgs::radio`].
    pub radio: Option<String>,
    /// See [`RunArgs::policy`].
    pub policy: Option<String>,
    /// See [`RunArgs::team`].
    pub team: Option<String>,
    /// See [`RunArgs::side`].
    pub side: Option<String>,
    /// See [`RunArgs::swap_at_half`].
    pub swap_at_half: Option<bool>,
    /// See [`RunArgs::keep_side`].
    pub keep_side: Option<bool>,
    /// See [`RunArgs::referee`].
    pub referee: Option<String>,
    /// See [`RunArgs::placements`].
    pub placements: Option<String>,
    /// See [`RunArgs::duration`].
    pub duration: Option<f64>,
    /// See [`RunArgs::half_secs`].
    pub half_secs: Option<f64>,
    /// See [`RunArgs::record`].
    pub record: Option<PathBuf>,
    /// See [`RunArgs::view`].
    pub view: Option<bool>,
    /// See [`RunArgs::port`].
    pub port: Option<u16>,
    /// See [`RunArgs::vision_lead_ms`].
    pub vision_lead_ms: Option<u64>,
}

impl FileConfig {
    /// Reads and parses a config file.
    pub fn load(path: &Path) -> Result<FileConfig, UsageError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| UsageError(format!("cannot read the config file {}: {e}", path.display())))?;
        toml::from_str(&text).map_err(|e| UsageError(format!("bad config file {}: {}", path.display(), e.message())))
    }
}

/// Where the commands go.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum OutputSpec {
    /// FIRASim `Packet`s to this address.
    FiraSim(SocketAddrV4),
    /// The serial radio.
    Serial(crate::radio::RadioAddress),
}

/// Everything `coach run` needs, resolved.
#[derive(Clone, Debug)]
pub struct RunPlan {
    /// The loop's settings.
    pub settings: RunSettings,
    /// The team.
    pub policy: TeamSpec,
    /// Where commands go.
    pub output: OutputSpec,
    /// Where the recording goes, if one is kept.
    pub record: Option<PathBuf>,
    /// The viewer's port on 127.0.0.1 (0: any free port), if the match is watched.
    pub view: Option<u16>,
    /// How far the coach carries each world forward, microseconds
    /// ([`coach_core::vision_lead`]).
    pub vision_lead_us: u64,
}

fn parse_team(text: &str) -> Result<TeamColor, UsageError> {
    match text {
        "yellow" => Ok(TeamColor::Yellow),
        "blue" => Ok(TeamColor::Blue),
        _ => Err(UsageError(format!("unknown team colour '{text}': use yellow or blue"))),
    }
}

fn parse_side(text: &str) -> Result<Side, UsageError> {
    match text {
        "left" => Ok(Side::Left),
        "right" => Ok(Side::Right),
        _ => Err(UsageError(format!("unknown side '{text}': use left or right"))),
    }
}

fn parse_seconds(text: &str, what: &str) -> Result<f64, UsageError> {
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 && v < 1e9 => Ok(v),
        _ => Err(UsageError(format!("{what} must be a number of seconds above 0, not '{text}'"))),
    }
}

/// Parses `serial:PATH[@BAUD]`.
pub fn parse_serial(text: &str) -> Result<OutputSpec, UsageError> {
    text.parse().map(OutputSpec::Serial).map_err(|e: crate::radio::AddressError| UsageError(e.to_string()))
}

fn endpoint(text: &str, scheme: &str, default: SocketAddrV4) -> Result<SocketAddrV4, UsageError> {
    parse_endpoint(text, scheme, default).map_err(|e| UsageError(e.to_string()))
}

/// Resolves flags over the file named by `--config` (if any) over defaults.
pub fn resolve(args: &RunArgs) -> Result<RunPlan, UsageError> {
    let file = match &args.config {
        Some(path) => FileConfig::load(path)?,
        None => FileConfig::default(),
    };
    let pick = |flag: &Option<String>, key: &Option<String>| flag.clone().or_else(|| key.clone());
    let team = pick(&args.team, &file.team).ok_or_else(|| UsageError("give --team yellow|blue".into()))?;
    let team = parse_team(&team)?;
    let side = match pick(&args.side, &file.side) {
        Some(s) => parse_side(&s)?,
        None if team == TeamColor::Yellow => Side::Left,
        None => Side::Right,
    };
    let policy = pick(&args.policy, &file.policy).ok_or_else(|| UsageError("give --policy SPEC".into()))?;
    let policy: TeamSpec = policy.parse().map_err(|e: crate::team::TeamSpecError| UsageError(e.to_string()))?;
    let iface = match pick(&args.iface, &file.iface) {
        Some(s) => s.parse::<Ipv4Addr>().map_err(|_| UsageError(format!("'{s}' is not an IPv4 interface address")))?,
        None => Ipv4Addr::LOCALHOST,
    };
    let vision = endpoint(
        &pick(&args.vision, &file.vision).unwrap_or_else(|| "firasim".into()),
        "firasim",
        socket::FIRASIM_VISION,
    )?;
    let referee =
        pick(&args.referee, &file.referee).map(|r| endpoint(&r, "vssref", socket::VSSREF_COMMANDS)).transpose()?;
    let placements = endpoint(
        &pick(&args.placements, &file.placements).unwrap_or_else(|| "vssref".into()),
        "vssref",
        socket::VSSREF_PLACEMENTS,
    )?;
    let output = match (pick(&args.commands, &file.commands), pick(&args.radio, &file.radio)) {
        (Some(_), Some(_)) => return Err(UsageError("give --commands or --radio, not both".into())),
        (Some(c), None) => OutputSpec::FiraSim(endpoint(&c, "firasim", socket::FIRASIM_COMMANDS)?),
        (None, Some(r)) => parse_serial(&r)?,
        (None, None) => {
            return Err(UsageError("give --commands firasim[://ADDR:PORT] or --radio serial:PATH[@BAUD]".into()));
        }
    };
    let seconds = |flag: &Option<String>, key: Option<f64>, what: &str| -> Result<Option<f64>, UsageError> {
        match (flag, key) {
            (Some(s), _) => parse_seconds(s, what).map(Some),
            (None, Some(v)) => parse_seconds(&v.to_string(), what).map(Some),
            (None, None) => Ok(None),
        }
    };
    let duration = seconds(&args.duration, file.duration, "--duration")?.map(Duration::from_secs_f64);
    let half_secs = seconds(&args.half_secs, file.half_secs, "--half-secs")?.unwrap_or(300.0) as f32;
    let settings = RunSettings {
        team,
        first_half_side: side,
        vision,
        iface,
        referee,
        placements,
        half_secs,
        swap_at_half: args.swap_at_half || file.swap_at_half == Some(true),
        side_from_referee: !(args.keep_side || file.keep_side == Some(true)),
        duration,
        status_every: (!args.quiet).then_some(Duration::from_secs(1)),
    };
    let record = args.record.clone().or(file.record);
    let view = match (args.view || file.view == Some(true), args.port.or(file.port)) {
        (true, port) => Some(port.unwrap_or(crate::view::DEFAULT_PORT)),
        (false, None) => None,
        (false, Some(_)) => return Err(UsageError("--port is the viewer's: give --view too".into())),
    };
    let vision_lead_ms = args.vision_lead_ms.or(file.vision_lead_ms).unwrap_or(0);
    let most = coach_core::vision_lead::MAX_LEAD_US / 1000;
    if vision_lead_ms > most {
        return Err(UsageError(format!("--vision-lead-ms {vision_lead_ms} is more than the longest lead, {most} ms")));
    }
    Ok(RunPlan { settings, policy, output, record, view, vision_lead_us: vision_lead_ms * 1000 })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args() -> RunArgs {
        RunArgs {
            team: Some("blue".into()),
            policy: Some("balanced".into()),
            commands: Some("firasim".into()),
            ..RunArgs::default()
        }
    }

    #[test]
    fn defaults_fill_what_is_not_given() {
        let plan = resolve(&args()).unwrap();
        let s = plan.settings;
        assert_eq!(
            (s.team, s.first_half_side, s.vision, s.iface),
            (TeamColor::Blue, Side::Right, socket::FIRASIM_VISION, Ipv4Addr::LOCALHOST)
        );
        assert_eq!((s.referee, s.half_secs, s.duration), (None, 300.0, None));
        assert_eq!(plan.output, OutputSpec::FiraSim(socket::FIRASIM_COMMANDS));
    }

    #[test]
    fn flags_win_over_the_file() {
        let dir = std::env::temp_dir().join(format!("coach-run-config-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("run.toml");
        std::fs::write(
            &path,
            "team = \"yellow\"\nside = \"right\"\nreferee = \"vssref\"\nduration = 5\nhalf-secs = 30\nrecord = \"run.rec\"\n",
        )
        .unwrap();
        let plan = resolve(&RunArgs { config: Some(path.clone()), ..args() }).unwrap();
        assert_eq!(plan.record, Some(PathBuf::from("run.rec")));
        let flagged = RunArgs { config: Some(path.clone()), record: Some("flag.rec".into()), ..args() };
        assert_eq!(resolve(&flagged).unwrap().record, Some(PathBuf::from("flag.rec")));
        let s = plan.settings;
        assert_eq!(
            (s.team, s.first_half_side, s.referee),
            (TeamColor::Blue, Side::Right, Some(socket::VSSREF_COMMANDS))
        );
        assert_eq!((s.duration, s.half_secs), (Some(Duration::from_secs(5)), 30.0));
        std::fs::write(&path, "colour = \"blue\"\n").unwrap();
        let e = resolve(&RunArgs { config: Some(path), ..args() }).unwrap_err();
        assert!(e.0.contains("unknown field"), "{e}");
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn mistakes_are_usage_errors() {
        let bad = [
            RunArgs { team: Some("red".into()), ..args() },
            RunArgs { policy: Some("nobody".into()), ..args() },
            RunArgs { vision: Some("firasim://999.0.0.1:1".into()), ..args() },
            RunArgs { radio: Some("serial:/dev/ttyUSB0".into()), ..args() },
            RunArgs { commands: None, ..args() },
            RunArgs { duration: Some("-1".into()), ..args() },
            RunArgs { iface: Some("lo".into()), ..args() },
            RunArgs { config: Some("/nonexistent/run.toml".into()), ..args() },
        ];
        for a in bad {
            assert!(resolve(&a).is_err(), "{a:?}");
        }
    }

    #[test]
    fn a_lead_comes_from_the_flag_or_the_file_and_is_refused_past_200_ms() {
        assert_eq!(resolve(&args()).unwrap().vision_lead_us, 0);
        assert_eq!(resolve(&RunArgs { vision_lead_ms: Some(50), ..args() }).unwrap().vision_lead_us, 50_000);
        let dir = std::env::temp_dir().join(format!("coach-run-lead-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("run.toml");
        std::fs::write(&path, "vision-lead-ms = 33\n").unwrap();
        assert_eq!(resolve(&RunArgs { config: Some(path.clone()), ..args() }).unwrap().vision_lead_us, 33_000);
        let flagged = RunArgs { config: Some(path), vision_lead_ms: Some(0), ..args() };
        assert_eq!(resolve(&flagged).unwrap().vision_lead_us, 0, "the flag wins");
        let e = resolve(&RunArgs { vision_lead_ms: Some(201), ..args() }).unwrap_err();
        assert!(e.0.contains("longest lead, 200 ms"), "{e}");
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn serial_specs_parse() {
        let spec = parse_serial("serial:/dev/ttyACM0@230400").unwrap();
        assert_eq!(spec, OutputSpec::Serial(crate::radio::RadioAddress::new("/dev/ttyACM0", 230_400)));
        assert!(parse_serial("serial:").is_err());
        assert!(parse_serial("serial:/dev/x@fast").is_err());
    }
}
