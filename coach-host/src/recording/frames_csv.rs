//! `coach replay FILE --csv OUT`: a recording's frames as one CSV line each, for analysis in a
//! spreadsheet or a script (`tests/league/play_stats.py` reads it), the same for a simulated
//! match and for a live run in FIRASim.
//!
//! Columns, in order ([`HEADER`]):
//!
//! | columns | what |
//! |---|---|
//! | `t` | the frame's time, s (simulated or wall clock, see the recording's header) |
//! | `ball_x … ball_vy` | the ball as vision saw it, absolute frame (m, m/s); empty if unseen |
//! | `yellow0_x … blue2_omega` | each robot's x, y, heading, vx, vy, ω, absolute frame; empty if unseen |
//! | `score_yellow`, `score_blue` | the score the coached teams were given |
//! | `yellow_side`, `yellow_formation`, `blue_side`, … | side and formation of each coached team (roles of robots 0, 1, 2, e.g. `GAA`); empty for a team not coached in this recording |
//! | `held` | 1 when the referee held play (a live run's robots were sent stops), else 0 |
//! | `events` | the frame's referee calls and run events by kind, `|`-separated (a live run's referee calls by command, e.g. `referee:FREE_BALL`) |
//!
//! A damaged record is skipped as the reader skips it; nothing here panics on a recording's
//! contents.

use std::io::Write;

use coach_core::world::{RawRobot, TeamColor};

use super::format::FrameRecord;

/// The first line of the CSV.
pub const HEADER: &str = concat!(
    "t,ball_x,ball_y,ball_vx,ball_vy,",
    "yellow0_x,yellow0_y,yellow0_heading,yellow0_vx,yellow0_vy,yellow0_omega,",
    "yellow1_x,yellow1_y,yellow1_heading,yellow1_vx,yellow1_vy,yellow1_omega,",
    "yellow2_x,yellow2_y,yellow2_heading,yellow2_vx,yellow2_vy,yellow2_omega,",
    "blue0_x,blue0_y,blue0_heading,blue0_vx,blue0_vy,blue0_omega,",
    "blue1_x,blue1_y,blue1_heading,blue1_vx,blue1_vy,blue1_omega,",
    "blue2_x,blue2_y,blue2_heading,blue2_vx,blue2_vy,blue2_omega,",
    "score_yellow,score_blue,yellow_side,yellow_formation,blue_side,blue_formation,held,events"
);

/// Writes `frame` as one CSV line (newline included).
pub fn write_frame(out: &mut impl Write, frame: &FrameRecord) -> std::io::Result<()> {
    write!(out, "{:.4}", frame.time_us as f64 * 1e-6)?;
    match frame.raw.ball {
        Some(b) => write!(out, ",{:.5},{:.5},{:.5},{:.5}", b.x, b.y, b.vx, b.vy)?,
        None => write!(out, ",,,,")?,
    }
    for color in [TeamColor::Yellow, TeamColor::Blue] {
        for id in 0..3 {
            match frame.raw.team(color).iter().find(|r| r.id == id) {
                Some(r) => write_robot(out, r)?,
                None => write!(out, ",,,,,,")?,
            }
        }
    }
    let (yellow, blue) = frame.score().unwrap_or((0, 0));
    write!(out, ",{yellow},{blue}")?;
    for color in [TeamColor::Yellow, TeamColor::Blue] {
        match frame.team(color) {
            Some(team) => write!(out, ",{:?},{}", team.side, team.formation)?,
            None => write!(out, ",,")?,
        }
    }
    let mut held = false;
    let mut kinds = Vec::with_capacity(frame.events.len());
    for event in &frame.events {
        let value: serde_json::Value = serde_json::from_str(&event.json).unwrap_or_default();
        let kind = value.get("kind").and_then(|k| k.as_str()).unwrap_or("unknown");
        held |= kind == "held";
        match value.get("command").and_then(|c| c.as_str()) {
            Some(command) => kinds.push(format!("{kind}:{command}")),
            None => kinds.push(kind.to_owned()),
        }
    }
    writeln!(out, ",{},{}", u8::from(held), kinds.join("|").replace(',', ";"))
}

fn write_robot(out: &mut impl Write, r: &RawRobot) -> std::io::Result<()> {
    write!(out, ",{:.5},{:.5},{:.5},{:.5},{:.5},{:.4}", r.x, r.y, r.orientation, r.vx, r.vy, r.vorientation)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recording::format::RefereeEventRecord;
    use coach_core::world::{RawBall, RawFrame};

    #[test]
    fn a_frame_has_as_many_fields_as_the_header_and_keeps_missing_ones_empty() {
        let mut raw = RawFrame { ball: Some(RawBall { x: 0.1, y: -0.2, vx: 0.5, vy: 0.0 }), ..RawFrame::default() };
        raw.blue.push(RawRobot { id: 2, x: 0.3, ..RawRobot::default() }).unwrap();
        let events = vec![
            RefereeEventRecord { time_s: 0.0, json: r#"{"kind":"goal","scorer":"Yellow"}"#.into() },
            RefereeEventRecord { time_s: 0.0, json: r#"{"kind":"referee","command":"FREE_BALL"}"#.into() },
            RefereeEventRecord { time_s: 0.0, json: r#"{"kind":"held","play":"Stopped"}"#.into() },
            RefereeEventRecord { time_s: 0.0, json: "not json".into() },
        ];
        let frame = FrameRecord { frame: 3, time_us: 1_500_000, raw, events, teams: vec![] };
        let mut out = Vec::new();
        write_frame(&mut out, &frame).unwrap();
        let line = String::from_utf8(out).unwrap();
        let fields: Vec<&str> = line.trim_end().split(',').collect();
        assert_eq!(fields.len(), HEADER.split(',').count());
        assert_eq!(fields[0], "1.5000");
        assert_eq!(fields[1], "0.10000");
        assert_eq!(fields[5], "", "yellow0 unseen");
        assert_eq!(fields[5 + 6 * 5], "0.30000", "blue2 seen");
        assert_eq!(fields[fields.len() - 2], "1", "held");
        assert_eq!(fields[fields.len() - 1], "goal|referee:FREE_BALL|held|unknown");
    }
}
