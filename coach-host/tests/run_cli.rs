//! `coach run` and `coach sim-server` as processes: command-line mistakes exit with code 2 and
//! one line, and two `coach run` processes play a short match against `coach sim-server` over
//! loopback multicast, with our referee's calls, placements and goals.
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

#[test]
fn two_coach_runs_play_a_match_against_the_sim_server() {
    let base = 32_000 + (std::process::id() % 500) as u16 * 10;
    let vision = format!("firasim://224.0.0.1:{base}");
    let commands = format!("firasim://127.0.0.1:{}", base + 1);
    let referee = format!("vssref://224.5.23.2:{}", base + 2);
    let placements = format!("vssref://224.5.23.2:{}", base + 3);
    let team = |color: &str, policy: &str| {
        Command::new(COACH)
            .args(["run", "--vision", &vision, "--commands", &commands, "--referee", &referee])
            .args(["--placements", &placements, "--team", color, "--policy", policy, "--duration", "120", "--quiet"])
            .env("RUST_LOG", "warn")
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let mut yellow = team("yellow", "offensive");
    let mut blue = team("blue", "heavily-offensive");
    std::thread::sleep(Duration::from_millis(300));
    let server = Command::new(COACH)
        .args(["sim-server", "--vision", &vision, "--commands", &commands, "--referee", &referee])
        .args(["--placements", &placements, "--speed", "25", "--half-secs", "60", "--json"])
        .stderr(Stdio::null())
        .output()
        .unwrap();
    assert!(server.status.success());
    let result: serde_json::Value = serde_json::from_slice(&server.stdout).unwrap();
    for child in [&yellow, &blue] {
        Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap();
    }
    for child in [&mut yellow, &mut blue] {
        let status = wait(child, Duration::from_secs(10));
        let mut log = String::new();
        std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut log).unwrap();
        assert!(status.success(), "{log}");
        assert!(log.contains("coach run: "), "SIGTERM ends the loop, which stops the robots: {log}");
    }
    assert_eq!(result["finished"], true, "{result}");
    let calls = ["goals_yellow", "goals_blue", "penalties_yellow", "penalties_blue", "free_balls"]
        .map(|k| result[k].as_u64().unwrap())
        .iter()
        .sum::<u64>();
    assert!(calls > 0, "two minutes of play bring goals, penalties or free balls: {result}");
    assert!(result["placements"].as_u64().unwrap() >= 2, "both teams answered the kick-off: {result}");
    assert!(result["command_packets"].as_u64().unwrap() > 1000, "{result}");
    assert_eq!(result["bad_datagrams"], 0, "{result}");
}
