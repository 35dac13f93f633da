//! `firmware-sim --pty PATH [--json] [--watchdog-ms MS]`: the radio base station behind a
//! pseudo-terminal, published at PATH (a symlink to the slave device), with a real clock.
//!
//! `coach` opens `serial:PATH` exactly as it opens a real radio. The harness prints the device and
//! PATH when it is ready, then each watchdog trip at once and the station's counters every second;
//! with `--json` it prints one JSON object a line instead, every applied command included. Ctrl-C
//! stops it and removes the symlink. Bad arguments exit with code 2.

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use firmware_sim::harness::{self, Harness, HarnessEvent, MonotonicClock, PtyEndpoint};
use firmware_sim::{StationConfig, StationStats};
use serde_json::json;

const USAGE: &str = "usage: firmware-sim --pty PATH [--json] [--watchdog-ms MS]";

struct Args {
    pty: PathBuf,
    json: bool,
    watchdog_ms: u64,
}

fn parse_args(mut args: impl Iterator<Item = String>) -> Result<Option<Args>, String> {
    let (mut pty, mut json, mut watchdog_ms) = (None, false, firmware_sim::WATCHDOG_TIMEOUT_US / 1000);
    while let Some(arg) = args.next() {
        match arg.as_str() {
            "--pty" => pty = Some(PathBuf::from(args.next().ok_or("--pty needs a PATH")?)),
            "--json" => json = true,
            "--watchdog-ms" => {
                let v = args.next().ok_or("--watchdog-ms needs a number of milliseconds")?;
                watchdog_ms = v
                    .parse()
                    .ok()
                    .filter(|&ms| ms > 0)
                    .ok_or(format!("--watchdog-ms: '{v}' is not a positive number"))?;
            }
            "-h" | "--help" => return Ok(None),
            other => return Err(format!("unexpected argument '{other}'")),
        }
    }
    let pty = pty.ok_or("--pty PATH is required")?;
    Ok(Some(Args { pty, json, watchdog_ms }))
}

fn stats_json(s: &StationStats) -> serde_json::Value {
    json!({
        "event": "stats",
        "frames_applied": s.frames_applied,
        "rejected": s.rejected(),
        "rejected_crc": s.decoder.rejected_crc,
        "bytes": s.decoder.bytes,
        "stops": s.stops,
        "seq_gaps": s.seq_gaps,
        "duplicates": s.duplicates,
        "watchdog_trips": s.watchdog_trips,
        "last_seq": s.last_seq,
    })
}

fn print_line(line: &str) {
    let mut out = std::io::stdout().lock();
    let _ = writeln!(out, "{line}");
    let _ = out.flush();
}

fn event_line(event: &HarnessEvent, json: bool) -> Option<String> {
    match (event, json) {
        (HarnessEvent::Applied(a), true) => Some(
            json!({
                "event": "applied",
                "seq": a.seq,
                "wheels": a.wheels.map(|w| [w.left, w.right]),
                "stop": a.stop,
                "at_us": a.at_us,
            })
            .to_string(),
        ),
        (HarnessEvent::Applied(a), false) if a.stop => Some(format!("stop frame applied (seq {})", a.seq)),
        (HarnessEvent::Applied(_), false) => None,
        (HarnessEvent::WatchdogTripped { at_us }, true) => {
            Some(json!({ "event": "watchdog_tripped", "at_us": at_us }).to_string())
        }
        (HarnessEvent::WatchdogTripped { at_us }, false) => {
            Some(format!("watchdog tripped at {:.3} s: motors stopped", *at_us as f64 / 1e6))
        }
    }
}

fn run(args: Args) -> Result<(), String> {
    let mut endpoint = PtyEndpoint::open().map_err(|e| e.to_string())?;
    endpoint.publish(&args.pty).map_err(|e| e.to_string())?;
    let config =
        StationConfig { watchdog_timeout_us: args.watchdog_ms.saturating_mul(1000), ..StationConfig::default() };
    let mut harness = Harness::new(config, MonotonicClock::new());
    let json = args.json;
    harness.on_event(move |event| {
        if let Some(line) = event_line(event, json) {
            print_line(&line);
        }
    });
    let device = endpoint.device().display().to_string();
    let path = args.pty.display().to_string();
    if json {
        print_line(&json!({ "event": "ready", "device": device, "path": path }).to_string());
    } else {
        print_line(&format!("firmware-sim: base station on {device}, published at {path}; Ctrl-C stops"));
    }
    let stop = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&stop);
    ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed)).map_err(|e| e.to_string())?;
    while !stop.load(Ordering::Relaxed) {
        let until = Instant::now() + Duration::from_secs(1);
        harness::serve(&mut endpoint, &mut harness, &stop, Some(until)).map_err(|e| e.to_string())?;
        let s = harness.stats();
        if json {
            print_line(&stats_json(&s).to_string());
        } else {
            print_line(&format!(
                "applied {} (last seq {:?}), rejected {}, seq gaps {}, duplicates {}, stops {}, watchdog trips {}",
                s.frames_applied,
                s.last_seq,
                s.rejected(),
                s.seq_gaps,
                s.duplicates,
                s.stops,
                s.watchdog_trips
            ));
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    let args = match parse_args(std::env::args().skip(1)) {
        Ok(Some(args)) => args,
        Ok(None) => {
            println!("{USAGE}");
            return ExitCode::SUCCESS;
        }
        Err(e) => {
            eprintln!("firmware-sim: {e}\n{USAGE}");
            return ExitCode::from(2);
        }
    };
    match run(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("firmware-sim: {e}");
            ExitCode::FAILURE
        }
    }
}
