#!/usr/bin/env python3
"""Watch one FIRASim + VSSReferee match and write one JSON line about it.

Two steps, both run by run_league_matches.sh:

    league_match.py record --partial FILE --blue-left 0|1 --half-secs S --yellow NAME --blue NAME
        Listens (loopback only) to FIRASim's vision (224.0.0.1:10002), VSSReferee's calls
        (224.5.23.2:10003) and the teams' placements (224.5.23.2:10004) until VSSReferee's final
        HALT after the second half, a HALT that nothing follows for --halt-grace seconds (VSSReferee
        waits for a person after a placement collision), or --deadline seconds; writes what it saw
        to FILE (JSON).

    league_match.py finish --partial FILE [--yellow-log F] [--blue-log F] [--referee-log F] --out OUT
        Adds what the `coach run` logs (stderr) and VSSReferee's log (stdout) say and appends ONE
        JSON line to OUT.

The line has the keys of `coach play --json` where they apply (goals_yellow, goals_blue,
penalties_yellow/blue = penalty kicks called AGAINST that team, free_balls, penalty_kicks,
penalty_goals, restart_goals_5s, ball_speed_max, robot_speed_max, play_seconds) and more: fouls
by type, halts, robots moving during HALT/STOP, vision gaps, the final whistle, the side each team
stood on at each kick-off, the goals one by one checked against VSSReferee's KICKOFF calls, and
the coaches' "no valid vision" warnings.

Times: `wall` is seconds since the recorder started; `play` is seconds of GAME_ON (wall clock,
as VSSReferee's own clock counts play).

Standard library only; protobuf is hand-decoded with firasim_probes.py's helpers.
"""

import argparse
import ipaddress
import json
import math
import os
import re
import select
import socket
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from firasim_probes import _fields, decode_environment  # noqa: E402

FOULS = ["FREE_KICK", "PENALTY_KICK", "GOAL_KICK", "FREE_BALL", "KICKOFF", "STOP", "GAME_ON", "HALT"]
COLORS = ["BLUE", "YELLOW", "NONE"]
HALVES = ["NO_HALF", "FIRST_HALF", "SECOND_HALF", "OVERTIME_FIRST_HALF", "OVERTIME_SECOND_HALF",
          "PENALTY_SHOOTOUTS"]
RESTARTS = {"FREE_KICK", "PENALTY_KICK", "GOAL_KICK", "FREE_BALL", "KICKOFF"}

GOAL_X = 0.75 + 0.0215      # the whole ball past the goal line
GOAL_HALF_WIDTH = 0.20
MOVING = 0.05               # m/s
STOP_GRACE = 0.5            # s after HALT/STOP before a moving robot counts
VISION_GAP = 0.100          # s
PENALTY_GOAL_WINDOW = 10.0  # s of play (as coach-host/src/sim/realism.rs)
RESTART_GOAL_WINDOW = 5.0
CALL_AFTER_GOAL = 3.0       # s (wall): VSSReferee's KICKOFF follows a goal at once


def decode_command(buf):
    c = {1: 0, 2: 0, 3: 0, 4: 0.0, 5: 0}
    for f, v in _fields(buf):
        c[f] = v
    name = lambda table, i: table[i] if 0 <= i < len(table) else str(i)  # noqa: E731
    return {"foul": name(FOULS, c[1]), "team": name(COLORS, c[2]), "quadrant": c[3],
            "timestamp": round(c[4], 3), "half": name(HALVES, c[5])}


def decode_placement(buf):
    out = {"team": "BLUE", "robots": []}
    for f, v in _fields(buf):
        if f != 1:
            continue
        for ff, vv in _fields(v):
            if ff == 1:
                out["team"] = COLORS[vv] if vv < len(COLORS) else str(vv)
            elif ff == 2:
                r = {1: 0, 2: 0.0, 3: 0.0, 4: 0.0}
                for fr, vr in _fields(vv):
                    r[fr] = vr
                out["robots"].append({"id": r[1], "x": round(r[2], 4), "y": round(r[3], 4),
                                      "orientation": round(r[4], 2)})
    return out


def encode_command(raw, half_override):
    """The same VSSRef_Command with gameHalf replaced (for the side-keeping relay)."""
    from firasim_probes import _key, _varint
    out = b""
    for f, v in _fields(raw):
        if f == 5:
            continue
        if f == 4:
            out += _key(4, 1) + struct.pack("<d", v)
        else:
            out += _key(f, 0) + _varint(v)
    return out + _key(5, 0) + _varint(half_override)


def mcast_socket(group, port, iface):
    if not ipaddress.ip_address(group).is_multicast:
        sys.exit("refusing group %s: not multicast" % group)
    if not ipaddress.ip_address(iface).is_loopback:
        sys.exit("refusing interface %s: not loopback" % iface)
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM, socket.IPPROTO_UDP)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 21)
    s.bind((group, port))
    s.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP, socket.inet_aton(group) + socket.inet_aton(iface))
    s.setblocking(False)
    return s


class Match:
    def __init__(self, args):
        self.a = args
        self.blue_left = bool(args.blue_left)
        self.t0 = time.monotonic()
        self.last_now = self.t0
        self.state = None            # last referee foul name
        self.state_since = self.t0
        self.half = "NO_HALF"
        self.play = 0.0
        self.play_by_half = {}
        self.calls = []
        self.placements = []
        self.frames = 0
        self.last_frame_wall = None
        self.last_step = None
        self.gaps = []               # (wall, ms)
        self.step_jumps = 0
        self.ball_max = 0.0
        self.robot_max = 0.0
        self.ball_max_all = 0.0
        self.robot_max_all = 0.0
        self.in_goal = False
        self.vision_goals = []
        self.moving = {"frames": 0, "by_robot": {}, "max_speed": 0.0, "examples": []}
        self.moving_placing = {"frames": 0, "max_speed": 0.0}
        self.kickoff_check = None    # pending side check after a KICKOFF
        self.kickoffs = []
        self.halts = []
        self.final = None
        self.end_reason = None
        self.half_play_at_start = 0.0
        self.robots_seen = set()

    def wall(self, now=None):
        return round((now if now is not None else time.monotonic()) - self.t0, 3)

    def right_team(self):
        return "YELLOW" if self.blue_left else "BLUE"

    def left_team(self):
        return "BLUE" if self.blue_left else "YELLOW"

    def tick(self, now):
        if self.state == "GAME_ON":
            dt = now - self.last_now
            self.play += dt
            self.play_by_half[self.half] = self.play_by_half.get(self.half, 0.0) + dt
        self.last_now = now

    # ---- referee calls
    def on_call(self, cmd, now):
        prev = self.calls[-1]["foul"] if self.calls else None
        if cmd["half"] != self.half:
            self.half = cmd["half"]
        ev = dict(cmd, wall=self.wall(now), play=round(self.play, 3), prev=prev)
        self.calls.append(ev)
        self.state = cmd["foul"]
        self.state_since = now
        if cmd["foul"] == "KICKOFF":
            self.kickoff_check = {"call": len(self.calls) - 1, "half": self.half,
                                  "after": {"GAME_ON": "goal", "STOP": "half start", None: "half start"}.get(prev, "after " + str(prev)),
                                  "stop_at": None}
        elif cmd["foul"] == "STOP" and self.kickoff_check and self.kickoff_check["stop_at"] is None:
            self.kickoff_check["stop_at"] = now
        if cmd["foul"] == "HALT":
            half_play = self.play_by_half.get(self.half, 0.0)
            final = (self.half == "SECOND_HALF" and cmd["timestamp"] < 0.5
                     and half_play >= 0.9 * self.a.half_secs)
            self.halts.append({"wall": ev["wall"], "play": ev["play"], "half": self.half,
                               "timestamp": cmd["timestamp"], "half_play": round(half_play, 2),
                               "final_whistle": final, "reason": "end of the match" if final else None})
            if final:
                self.final = {"wall": ev["wall"], "play": ev["play"]}

    # ---- placements from the teams
    def on_placement(self, p, now):
        p["wall"] = self.wall(now)
        p["after_call"] = self.calls[-1]["foul"] if self.calls else None
        self.placements.append(p)

    # ---- vision
    def on_frame(self, env, now):
        self.frames += 1
        if self.last_frame_wall is not None:
            gap = now - self.last_frame_wall
            if gap > VISION_GAP:
                self.gaps.append((self.wall(now), round(gap * 1000)))
        self.last_frame_wall = now
        if self.last_step is not None and env["step"] - self.last_step > 24:
            self.step_jumps += 1
        self.last_step = env["step"]
        bx, by, _, bvx, bvy, _ = env["ball"]
        bs = math.hypot(bvx, bvy)
        speeds = {}
        for (color, rid), st in env["robots"].items():
            speeds["%s%d" % (color, rid)] = math.hypot(st[3], st[4])
            self.robots_seen.add("%s%d" % (color, rid))
        rs = max(speeds.values()) if speeds else 0.0
        self.ball_max_all = max(self.ball_max_all, bs)
        self.robot_max_all = max(self.robot_max_all, rs)
        if self.state == "GAME_ON":
            self.ball_max = max(self.ball_max, bs)
            self.robot_max = max(self.robot_max, rs)
        # robots moving while they must stand
        if self.state in ("HALT", "STOP") and now - self.state_since > STOP_GRACE:
            fast = {k: v for k, v in speeds.items() if v > MOVING}
            if fast:
                m = self.moving
                m["frames"] += 1
                for k, v in fast.items():
                    m["by_robot"][k] = m["by_robot"].get(k, 0) + 1
                    m["max_speed"] = round(max(m["max_speed"], v), 3)
                if len(m["examples"]) < 20:
                    m["examples"].append({"wall": self.wall(now), "state": self.state,
                                          "since": round(now - self.state_since, 2),
                                          "robots": {k: round(v, 3) for k, v in fast.items()}})
        elif self.state in RESTARTS and now - self.state_since > STOP_GRACE:
            fast = [v for v in speeds.values() if v > MOVING]
            if fast:
                self.moving_placing["frames"] += 1
                self.moving_placing["max_speed"] = round(max(self.moving_placing["max_speed"], max(fast)), 3)
        # goals
        inside = abs(bx) > GOAL_X and abs(by) < GOAL_HALF_WIDTH
        if inside and not self.in_goal:
            self.in_goal = True
            conceding = self.right_team() if bx > 0 else self.left_team()
            scorer = "BLUE" if conceding == "YELLOW" else "YELLOW"
            self.vision_goals.append({"wall": self.wall(now), "play": round(self.play, 3), "half": self.half,
                                      "state": self.state, "goal": "right" if bx > 0 else "left",
                                      "scorer": scorer, "conceding": conceding,
                                      "ball": [round(bx, 3), round(by, 3)]})
        elif self.in_goal and abs(bx) < 0.74:
            self.in_goal = False
        # side check: where the teams stand once a kick-off's placement is done
        kc = self.kickoff_check
        if kc and kc["stop_at"] is not None and now - kc["stop_at"] > 0.6:
            xs = {"BLUE": [], "YELLOW": []}
            for (color, rid), st in env["robots"].items():
                xs[color.upper()].append(st[0])
            mean = {c: (sum(v) / len(v) if v else None) for c, v in xs.items()}
            left = self.left_team()
            right = self.right_team()
            ok = (mean[left] is not None and mean[right] is not None and mean[left] < 0 < mean[right])
            self.kickoffs.append({"wall": self.wall(now), "half": kc["half"], "after": kc["after"],
                                  "kicking": self.calls[kc["call"]]["team"],
                                  "mean_x_blue": round(mean["BLUE"], 3) if mean["BLUE"] is not None else None,
                                  "mean_x_yellow": round(mean["YELLOW"], 3) if mean["YELLOW"] is not None else None,
                                  "ok": ok})
            self.kickoff_check = None

    # ---- the line
    def summary(self):
        calls = self.calls
        fouls = {}
        fouls_by_team = {}
        for c in calls:
            fouls[c["foul"]] = fouls.get(c["foul"], 0) + 1
            if c["foul"] in RESTARTS:
                k = "%s %s" % (c["foul"], c["team"])
                fouls_by_team[k] = fouls_by_team.get(k, 0) + 1
        # check each vision goal against the next referee call
        goals = []
        for g in self.vision_goals:
            nxt = next((c for c in calls if c["wall"] >= g["wall"] - 0.05), None)
            if g["state"] != "GAME_ON":
                verdict = "out of play"
            elif nxt is None or nxt["wall"] - g["wall"] > CALL_AFTER_GOAL:
                verdict = "no call"
            elif nxt["foul"] == "KICKOFF" and nxt["team"] == g["conceding"]:
                verdict = "confirmed"
            elif nxt["foul"] == "KICKOFF":
                verdict = "kick-off for the scorer (sides?)"
            elif nxt["foul"] == "GOAL_KICK":
                verdict = "annulled (goal kick)"
            else:
                verdict = "next call %s %s" % (nxt["foul"], nxt["team"])
            goals.append(dict(g, verdict=verdict, next_call=(nxt["foul"], nxt["team"]) if nxt else None))
        counted = [g for g in goals if g["verdict"] in ("confirmed", "no call", "kick-off for the scorer (sides?)")
                   or g["verdict"].startswith("next call")]
        # VSSReferee's own goals: KICKOFF straight after GAME_ON, teamcolor = the conceding team
        ref_goals = {"YELLOW": 0, "BLUE": 0}
        for c in calls:
            if c["foul"] == "KICKOFF" and c["prev"] == "GAME_ON":
                ref_goals["BLUE" if c["team"] == "YELLOW" else "YELLOW"] += 1
        gy = sum(1 for g in counted if g["scorer"] == "YELLOW")
        gb = sum(1 for g in counted if g["scorer"] == "BLUE")
        # penalties, windows
        pk = [c for c in calls if c["foul"] == "PENALTY_KICK"]
        events = sorted([("call", c["play"], c) for c in calls] + [("goal", g["play"], g) for g in counted],
                        key=lambda e: (e[1], 0 if e[0] == "call" else 1))
        last_restart = None
        last_penalty = None
        pgoals = rgoals = 0
        half = None
        for kind, t, e in events:
            if kind == "call":
                if e["half"] != half:
                    half, last_penalty = e["half"], None
                if e["foul"] == "PENALTY_KICK":
                    last_penalty = (t, e["team"])
                if e["foul"] in RESTARTS:
                    last_restart = t
            else:
                if last_restart is not None and t - last_restart <= RESTART_GOAL_WINDOW:
                    rgoals += 1
                if last_penalty and last_penalty[1] == e["scorer"] and t - last_penalty[0] <= PENALTY_GOAL_WINDOW:
                    pgoals += 1
                last_penalty = None
        wall_total = self.wall()
        pl_by_team = {}
        for p in self.placements:
            pl_by_team[p["team"]] = pl_by_team.get(p["team"], 0) + 1
        return {
            "yellow": self.a.yellow,
            "blue": self.a.blue,
            "blue_is_left": self.blue_left,
            "half_secs": self.a.half_secs,
            "goals_yellow": gy,
            "goals_blue": gb,
            "penalties_yellow": sum(1 for c in pk if c["team"] == "BLUE"),
            "penalties_blue": sum(1 for c in pk if c["team"] == "YELLOW"),
            "free_balls": fouls.get("FREE_BALL", 0),
            "penalty_kicks": len(pk),
            "penalty_goals": pgoals,
            "restart_goals_5s": rgoals,
            "ball_speed_max": round(self.ball_max, 3),
            "robot_speed_max": round(self.robot_max, 3),
            "play_seconds": round(self.play, 2),
            "play_seconds_by_half": {k: round(v, 2) for k, v in self.play_by_half.items()},
            "referee_goals_yellow": ref_goals["YELLOW"],
            "referee_goals_blue": ref_goals["BLUE"],
            "goals_agree_with_referee": (gy, gb) == (ref_goals["YELLOW"], ref_goals["BLUE"]),
            "goals": goals,
            "fouls": fouls,
            "fouls_by_team": fouls_by_team,
            "halts": self.halts,
            "final_whistle": self.final,
            "end_reason": self.end_reason,
            "wall_seconds": wall_total,
            "moving_during_halt_stop": self.moving,
            "moving_during_restart_calls": self.moving_placing,
            "speeds_all_frames": {"ball": round(self.ball_max_all, 3), "robot": round(self.robot_max_all, 3)},
            "vision": {"frames": self.frames, "fps": round(self.frames / max(wall_total, 1e-9), 1),
                       "gaps_over_100ms": len(self.gaps), "max_gap_ms": max((g[1] for g in self.gaps), default=0),
                       "gaps": self.gaps[:30], "step_jumps_over_24ms": self.step_jumps,
                       "robots_seen": sorted(self.robots_seen)},
            "kickoff_sides": self.kickoffs,
            "sides_ok": bool(self.kickoffs) and all(k["ok"] for k in self.kickoffs),
            "half_starts_seen": sorted({k["half"] for k in self.kickoffs if k["after"] == "half start"}),
            "placements_received": pl_by_team,
            "placements": self.placements,
            "calls": calls,
        }


def record(args):
    vis = mcast_socket("224.0.0.1", 10002, "127.0.0.1")
    ref = mcast_socket("224.5.23.2", 10003, "127.0.0.1")
    plc = mcast_socket("224.5.23.2", 10004, "127.0.0.1")
    m = Match(args)
    relay = None
    if args.relay:
        host, port = args.relay.rsplit(":", 1)
        if not ipaddress.ip_address(host).is_multicast:
            sys.exit("refusing relay group %s: not multicast" % host)
        relay = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        relay.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_IF, socket.inet_aton("127.0.0.1"))
        relay.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, 0)
        relay_to = (host, int(port))
    deadline = m.t0 + args.deadline
    end_at = None

    def log(msg):
        print("[recorder %7.1f] %s" % (time.monotonic() - m.t0, msg), file=sys.stderr, flush=True)

    log("listening; blue is %s; deadline %.0f s" % ("left" if m.blue_left else "right", args.deadline))
    while True:
        now = time.monotonic()
        m.tick(now)
        if end_at is not None and now >= end_at:
            break
        if end_at is None and now >= deadline:
            m.end_reason = "watchdog (%.0f s)" % args.deadline
            log(m.end_reason)
            break
        if (end_at is None and m.state == "HALT" and m.final is None
                and now - m.state_since > args.halt_grace):
            m.end_reason = "HALT not followed by anything for %.0f s" % args.halt_grace
            log(m.end_reason)
            break
        ready, _, _ = select.select([vis, ref, plc], [], [], 0.02)
        for s in ready:
            while True:
                try:
                    data = s.recv(65536)
                except BlockingIOError:
                    break
                now = time.monotonic()
                m.tick(now)
                try:
                    if s is vis:
                        m.on_frame(decode_environment(data), now)
                    elif s is ref:
                        if relay is not None:
                            relay.sendto(encode_command(data, 1), relay_to)
                        cmd = decode_command(data)
                        m.on_call(cmd, now)
                        log("%s %s q%d half %s ts %.1f (play %.1f)" % (cmd["foul"], cmd["team"], cmd["quadrant"],
                                                                         cmd["half"], cmd["timestamp"], m.play))
                        if m.final is not None and end_at is None:
                            m.end_reason = "final whistle"
                            end_at = now + 1.0
                    else:
                        p = decode_placement(data)
                        m.on_placement(p, now)
                except (ValueError, IndexError, struct_error) as e:
                    log("undecodable datagram: %s" % e)
    with open(args.partial, "w") as f:
        json.dump(m.summary(), f)
    log("wrote %s" % args.partial)


try:
    import struct
    struct_error = struct.error
except ImportError:  # pragma: no cover
    struct_error = ValueError

ANSI = re.compile(r"\x1b\[[0-9;]*[A-Za-z]")


def coach_log_summary(path):
    if not path or not os.path.exists(path):
        return None
    out = {"no_valid_vision": 0, "vision_back": 0, "placements_logged": 0, "placement_not_sent": 0,
           "commands_not_delivered": 0, "warnings": 0, "errors": 0, "first_no_valid_vision": None,
           "summary": None, "start": None, "side_changes": 0, "warning_lines": []}
    with open(path, errors="replace") as f:
        for line in f:
            line = ANSI.sub("", line.rstrip("\n"))
            if "coach run starting" in line:
                out["start"] = line
            if "no valid vision" in line:
                out["no_valid_vision"] += 1
                if out["first_no_valid_vision"] is None:
                    out["first_no_valid_vision"] = line[:120]
            if "vision is back" in line:
                out["vision_back"] += 1
            if "restart: placement sent" in line:
                out["placements_logged"] += 1
            if "placement not sent" in line:
                out["placement_not_sent"] += 1
            if "commands not delivered" in line:
                out["commands_not_delivered"] += 1
            if "the teams changed sides" in line:
                out["side_changes"] += 1
            if " WARN " in line:
                out["warnings"] += 1
                if "no valid vision" not in line and len(out["warning_lines"]) < 10:
                    out["warning_lines"].append(line[:200])
            if " ERROR " in line or line.startswith("Error"):
                out["errors"] += 1
                if len(out["warning_lines"]) < 10:
                    out["warning_lines"].append(line[:200])
            if line.startswith("coach run: ") and "frames" in line:
                out["summary"] = line
    return out


def referee_log_reasons(path):
    """For each HALT VSSReferee sent, whether a placement collision came just before it."""
    if not path or not os.path.exists(path):
        return None
    halts = []
    collision_pending = []
    with open(path, errors="replace") as f:
        for line in f:
            line = ANSI.sub("", line.rstrip("\n"))
            if "Detected collision" in line or line.startswith("Collision with"):
                collision_pending.append(line.strip())
            if "Sent command" in line:
                if "'HALT'" in line:
                    halts.append({"line": line.strip()[:160], "collision": collision_pending[:6]})
                collision_pending = []
    return halts


def finish(args):
    with open(args.partial) as f:
        d = json.load(f)
    d["coach_logs"] = {"yellow": coach_log_summary(args.yellow_log), "blue": coach_log_summary(args.blue_log)}
    for team in ("yellow", "blue"):
        s = d["coach_logs"][team]
        d["no_valid_vision_" + team] = s["no_valid_vision"] if s else None
    reasons = referee_log_reasons(args.referee_log)
    if reasons is not None:
        d["referee_log_halts"] = reasons
        for i, h in enumerate(d["halts"]):
            if i < len(reasons) and reasons[i]["collision"]:
                h["reason"] = "placement collision: " + " | ".join(reasons[i]["collision"])
            elif h["reason"] is None:
                h["reason"] = "unknown (not a collision in VSSReferee's log)"
    for k, v in (args.extra or []):
        try:
            d[k] = json.loads(v)
        except ValueError:
            d[k] = v
    line = json.dumps(d, separators=(",", ":"))
    with open(args.out, "a") as f:
        f.write(line + "\n")
    brief = {k: d[k] for k in ("yellow", "blue", "blue_is_left", "goals_yellow", "goals_blue", "referee_goals_yellow",
                               "referee_goals_blue", "penalties_yellow", "penalties_blue", "free_balls",
                               "penalty_goals", "restart_goals_5s", "play_seconds", "end_reason", "sides_ok",
                               "no_valid_vision_yellow", "no_valid_vision_blue")}
    brief["moving_frames"] = d["moving_during_halt_stop"]["frames"]
    brief["halts"] = [(h["wall"], h["reason"]) for h in d["halts"]]
    brief["vision_gaps"] = d["vision"]["gaps_over_100ms"]
    print(json.dumps(brief))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("record")
    r.add_argument("--partial", required=True)
    r.add_argument("--blue-left", type=int, required=True)
    r.add_argument("--half-secs", type=float, default=300.0)
    r.add_argument("--yellow", default="yellow")
    r.add_argument("--blue", default="blue")
    r.add_argument("--deadline", type=float, default=1000.0, help="wall seconds before giving up")
    r.add_argument("--halt-grace", type=float, default=30.0,
                   help="end the match if a HALT (not the final one) is followed by nothing for this long")
    r.add_argument("--relay", default=None, metavar="GROUP:PORT",
                   help="forward every VSSReferee call to this loopback multicast group with gameHalf set to "
                        "FIRST_HALF, for a `coach run` built before it kept its side all match")
    f = sub.add_parser("finish")
    f.add_argument("--partial", required=True)
    f.add_argument("--yellow-log")
    f.add_argument("--blue-log")
    f.add_argument("--referee-log")
    f.add_argument("--out", required=True)
    f.add_argument("--extra", nargs=2, action="append", metavar=("KEY", "VALUE"))
    args = ap.parse_args()
    if args.cmd == "record":
        record(args)
    else:
        finish(args)


if __name__ == "__main__":
    main()
