#!/usr/bin/env python3
"""Markdown tables from run_league_matches.sh's JSON lines: one row a match, the mean, and the
problems each line records (halts, wrong sides, robots moving during HALT/STOP, vision gaps).

    python3 tests/league/league_table.py docs/league-matches.jsonl
"""

import json
import statistics
import sys


def short(spec):
    """A team's name: DDPG or DDQN for a shipped model, with any more `coach run` flags it had."""
    policy, _, flags = spec.partition(" ")
    if policy.startswith("onnx:"):
        for name in ("ddpg", "ddqn"):
            if name in policy:
                policy = name.upper()
    return f"{policy} {flags}" if flags else policy


def main():
    lines = [json.loads(l) for path in sys.argv[1:] for l in open(path) if l.strip()]
    print("| match | yellow (side) | blue (side) | score Y × B | VSSReferee's score | penalties against Y–B | free balls | "
          "penalty goals | goals ≤ 5 s after a restart | ball / robot top speed m/s | play s | ended | wall s |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for d in lines:
        ys, bs = ("right", "left") if d["blue_is_left"] else ("left", "right")
        print("| %s | %s (%s) | %s (%s) | %d × %d | %d × %d | %d–%d | %d | %d of %d | %d | %.2f / %.2f | %.0f | %s | %.0f |" % (
            d.get("match", "?"), short(d["yellow"]), ys, short(d["blue"]), bs, d["goals_yellow"], d["goals_blue"],
            d["referee_goals_yellow"], d["referee_goals_blue"], d["penalties_yellow"], d["penalties_blue"],
            d["free_balls"], d["penalty_goals"], d["penalty_kicks"], d["restart_goals_5s"], d["ball_speed_max"],
            d["robot_speed_max"], d["play_seconds"], d["end_reason"], d["wall_seconds"]))
    if len(lines) > 1:
        # per policy, whatever colour it played
        pols = sorted({d["yellow"] for d in lines} | {d["blue"] for d in lines})
        for p in pols:
            f, a = [], []
            for d in lines:
                if d["yellow"] == p:
                    f.append(d["goals_yellow"]); a.append(d["goals_blue"])
                elif d["blue"] == p:
                    f.append(d["goals_blue"]); a.append(d["goals_yellow"])
            sd = lambda x: statistics.stdev(x) if len(x) > 1 else 0.0  # noqa: E731
            w = sum(1 for x, y in zip(f, a) if x > y)
            l_ = sum(1 for x, y in zip(f, a) if x < y)
            print("\n%s: %.2f (%.2f) × %.2f (%.2f) over %d matches; won %d, drew %d, lost %d" % (
                short(p), statistics.mean(f), sd(f), statistics.mean(a), sd(a), len(f), w, len(f) - w - l_, l_))
        n = len(lines)
        mean = lambda k: sum(d[k] for d in lines) / n  # noqa: E731
        goals = sum(d["goals_yellow"] + d["goals_blue"] for d in lines)
        play = sum(d["play_seconds"] for d in lines)
        pk = sum(d["penalty_kicks"] for d in lines)
        print("\nmean a match: penalty kicks %.2f (against yellow %.2f, blue %.2f), free balls %.2f; goals per 300 s of play %.2f; "
              "%d of %d penalties scored within 10 s; %d of %d goals within 5 s of a restart; top speeds ball %.2f, robots %.2f m/s" % (
                  mean("penalty_kicks"), mean("penalties_yellow"), mean("penalties_blue"), mean("free_balls"),
                  goals / max(play, 1e-9) * 300, sum(d["penalty_goals"] for d in lines), pk,
                  sum(d["restart_goals_5s"] for d in lines), goals, max(d["ball_speed_max"] for d in lines),
                  max(d["robot_speed_max"] for d in lines)))
    print("\n| match | halts (wall s: reason) | sides at each kick-off | frames with a robot > 0.05 m/s in HALT/STOP (> 0.5 s in) | "
          "vision gaps > 100 ms (max) | `no valid vision` warnings Y / B | goals checked against KICKOFF calls |")
    print("|---|---|---|---|---|---|---|")
    for d in lines:
        halts = "; ".join("%.0f: %s" % (h["wall"], h["reason"]) for h in d["halts"]) or "none"
        sides = "all right (%d)" % len(d["kickoff_sides"]) if d["sides_ok"] else "; ".join(
            "%s %s %s" % (k["half"], k["after"], "ok" if k["ok"] else "WRONG (blue x %.2f, yellow x %.2f)" % (
                k["mean_x_blue"], k["mean_x_yellow"])) for k in d["kickoff_sides"] if not k["ok"])
        mv = d["moving_during_halt_stop"]
        moving = "%d (max %.2f m/s)" % (mv["frames"], mv["max_speed"]) if mv["frames"] else "0"
        verdicts = {}
        for g in d["goals"]:
            verdicts[g["verdict"]] = verdicts.get(g["verdict"], 0) + 1
        print("| %s | %s | %s | %s | %d (%d ms) | %s / %s | %s |" % (
            d.get("match", "?"), halts, sides, moving, d["vision"]["gaps_over_100ms"], d["vision"]["max_gap_ms"],
            d.get("no_valid_vision_yellow"), d.get("no_valid_vision_blue"),
            ", ".join("%s %d" % kv for kv in sorted(verdicts.items())) or "no goals"))


if __name__ == "__main__":
    main()
