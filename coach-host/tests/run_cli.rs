//! `coach run` and `coach sim-server` as processes: command-line mistakes exit with code 2 and
//! one line, and two `coach run` processes play a short match against `coach sim-server` over
//! loopback multicast, with our referee's calls, placements and goals, and with objects the
//! server leaves out of its frames, which each `coach run` stands in for, and with frames it
//! publishes late.
//!
//! Each test uses its own ports (from the process id), so parallel runs do not share a stream.

use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

const COACH: &str = env!("CARGO_BIN_EXE_coach");

fn coach(args: &[&str]) -> Output {
    Command::new(COACH).args(args).output().expect("the coach binary runs")
}

#[test]
fn command_line_mistakes_exit_with_code_2_and_one_line() {
    let cases: [&[&str]; 7] = [
        &["run", "--team", "red", "--policy", "balanced", "--commands", "firasim"],
        &["run", "--team", "yellow", "--policy", "balanced"],
        &["run", "--team", "yellow", "--policy", "nobody", "--commands", "firasim"],
        &["run", "--team", "yellow", "--policy", "balanced", "--commands", "firasim://localhost"],
        &["run", "--config", "/nonexistent/coach-run.toml", "--commands", "firasim"],
        &["run", "--team", "blue", "--policy", "balanced", "--radio", "serial:"],
        &["sim-server", "--vision", "vssref"],
    ];
    for args in cases {
        let out = coach(args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert_eq!(stderr.trim().lines().count(), 1, "{args:?}: {stderr}");
    }
    for (args, says) in [
        (&["sim-server", "--vision-dropout", "0.95"][..], "outside 0..=0.9"),
        (&["sim-server", "--vision-dropout", "0.8", "--vision-gap-frames", "2"][..], "cannot be reached"),
        (&["sim-server", "--vision-seed", "3"][..], "--vision-dropout"),
        (&["sim-server", "--vision-latency-frames", "61"][..], "longest latency, 60 frames"),
    ] {
        let out = coach(args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(says), "{args:?}: {stderr}");
    }
}

fn wait(child: &mut Child, limit: Duration) -> std::process::ExitStatus {
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status;
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            panic!("a process ran for more than {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// A match of two `coach run` processes (offensive yellow, heavily-offensive blue) against
/// `coach sim-server` with halves of `half_secs` and `server_args`, over ports from `base`: the
/// server's JSON result and each team's log.
fn match_against_the_sim_server(
    base: u16,
    half_secs: &str,
    server_args: &[&str],
    yellow_args: &[&str],
) -> (serde_json::Value, [String; 2]) {
    let vision = format!("firasim://224.0.0.1:{base}");
    let commands = format!("firasim://127.0.0.1:{}", base + 1);
    let referee = format!("vssref://224.5.23.2:{}", base + 2);
    let placements = format!("vssref://224.5.23.2:{}", base + 3);
    let team = |color: &str, policy: &str, extra: &[&str]| {
        Command::new(COACH)
            .args(["run", "--vision", &vision, "--commands", &commands, "--referee", &referee])
            .args(["--placements", &placements, "--team", color, "--policy", policy, "--duration", "120", "--quiet"])
            .args(extra)
            .env("RUST_LOG", "warn")
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let mut yellow = team("yellow", "offensive", yellow_args);
    let mut blue = team("blue", "heavily-offensive", &[]);
    std::thread::sleep(Duration::from_millis(300));
    let server = Command::new(COACH)
        .args(["sim-server", "--vision", &vision, "--commands", &commands, "--referee", &referee])
        .args(["--placements", &placements, "--speed", "25", "--half-secs", half_secs, "--json"])
        .args(server_args)
        .stderr(Stdio::null())
        .output()
        .unwrap();
    assert!(server.status.success());
    let result: serde_json::Value = serde_json::from_slice(&server.stdout).unwrap();
    for child in [&yellow, &blue] {
        Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap();
    }
    let logs = [&mut yellow, &mut blue].map(|child| {
        let status = wait(child, Duration::from_secs(10));
        let mut log = String::new();
        std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut log).unwrap();
        assert!(status.success(), "{log}");
        assert!(log.contains("coach run: "), "SIGTERM ends the loop, which stops the robots: {log}");
        log
    });
    (result, logs)
}

#[test]
fn two_coach_runs_play_a_match_against_the_sim_server() {
    let base = 32_000 + (std::process::id() % 500) as u16 * 10;
    let (result, _) = match_against_the_sim_server(base, "60", &[], &[]);
    assert_eq!(result["finished"], true, "{result}");
    let calls = ["goals_yellow", "goals_blue", "penalties_yellow", "penalties_blue", "free_balls"]
        .map(|k| result[k].as_u64().unwrap())
        .iter()
        .sum::<u64>();
    assert!(calls > 0, "two minutes of play bring goals, penalties or free balls: {result}");
    assert!(result["placements"].as_u64().unwrap() >= 2, "both teams answered the kick-off: {result}");
    assert!(result["command_packets"].as_u64().unwrap() > 1000, "{result}");
    assert_eq!(result["bad_datagrams"], 0, "{result}");
    assert_eq!(result["frames_with_gaps"], 0, "the server sends every object unless told otherwise: {result}");
}

/// The number `log`'s summary line gives for frames stood in for by the vision hold.
fn held_frames(log: &str) -> u64 {
    let end = log.find(" frames with a missing ball or robot stood in for").expect("the summary line");
    let start = log[..end].rfind(' ').map_or(0, |i| i + 1);
    log[start..end].parse().expect("a count")
}

#[test]
fn coach_run_stands_in_for_what_a_lossy_sim_server_leaves_out() {
    let base = 37_000 + (std::process::id() % 500) as u16 * 10;
    let lossy = ["--vision-dropout", "0.05", "--vision-gap-frames", "3", "--vision-seed", "7"];
    let (result, logs) = match_against_the_sim_server(base, "20", &lossy, &[]);
    assert_eq!(result["finished"], true, "{result}");
    let gaps = result["frames_with_gaps"].as_u64().unwrap();
    let frames = result["frames"].as_u64().unwrap();
    assert!(gaps > frames / 10, "7 objects each missing from 5 % of frames: {gaps} of {frames}: {result}");
    assert!(result["command_packets"].as_u64().unwrap() > 300, "the teams kept playing: {result}");
    for log in &logs {
        let held = held_frames(log);
        assert!(held > 0 && held <= frames, "{held} held frames of {frames}: {log}");
    }
}

#[test]
fn two_coach_runs_play_a_late_sim_server_to_full_time_and_a_leading_ones_recording_checks() {
    let base = 43_000 + (std::process::id() % 500) as u16 * 10;
    let record = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("late-led-{base}.rec"));
    let record_arg = record.to_str().unwrap();
    let led = ["--vision-lead-ms", "50", "--record", record_arg];
    let (result, logs) = match_against_the_sim_server(base, "20", &["--vision-latency-frames", "3"], &led);
    assert_eq!(result["finished"], true, "{result}");
    assert!(result["placements"].as_u64().unwrap() >= 2, "both teams answered the kick-off: {result}");
    assert!(result["command_packets"].as_u64().unwrap() > 300, "the teams kept playing: {result}");
    assert_eq!(result["bad_datagrams"], 0, "{result}");
    for log in &logs {
        assert_eq!(held_frames(log), 0, "a late stream lacks nothing: {log}");
    }
    let check = coach(&["replay", record_arg, "--check"]);
    let said = String::from_utf8_lossy(&check.stdout);
    assert!(check.status.success(), "yellow led its frames by 50 ms, and its replay does too: {said}");
    let described = String::from_utf8_lossy(&coach(&["replay", record_arg]).stdout).into_owned();
    assert!(described.contains("Yellow offensive (leading vision by 50.0 ms)"), "{described}");
    let _ = std::fs::remove_file(&record);
}
