#!/usr/bin/env python3
"""How a set of matches plays: figures of the ball's motion and of where play happens, read off
frame CSVs (`coach replay FILE.rec --csv FILE.csv`), the same for our simulator's recordings and
for `coach run` recordings made in FIRASim. Standard library only.

    python3 tests/league/play_stats.py --team yellow --label FIRASim a.csv b.csv@blue ...

`--team` names the team whose view orients the field (its attack toward +x in the zone shares)
and whose formations are counted; `FILE@blue` or `FILE@yellow` names it for one file (the same
coach plays yellow in one recording and blue in another). Frames without it coached are left
out, and so are frames where the referee held play (`held` = 1). Prints one Markdown table row
per call (`--header` adds the head):

- ball speed: median, 90th and 99th percentile and top (vision's velocity, m/s);
- share of play with the ball at rest (below 0.05 m/s), and of that: nobody within 0.1 m, one
  robot touching it (centres within 0.075 m), two or more, or against a wall (within 0.05 m of
  a side wall or 0.05 m of an end wall) with a robot touching it;
- share of play with the ball in each fifth of the field along x, from the team's own end;
- the team's most played formations.
"""

import argparse
import csv
import math
import sys
from collections import Counter

ROBOTS = ["yellow0", "yellow1", "yellow2", "blue0", "blue1", "blue2"]
HALF_LENGTH, HALF_WIDTH = 0.75, 0.65
ZONES = [-0.45, -0.15, 0.15, 0.45]


def percentile(ordered, q):
    """The q-th quantile of an already sorted, non-empty list (nearest rank)."""
    return ordered[min(len(ordered) - 1, int(q * (len(ordered) - 1) + 0.5))]


def read(path, team):
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            if row["held"] == "1" or row["ball_x"] == "":
                continue
            side = row[team + "_side"]
            if side:
                yield row, side


def stats(paths, default_team):
    speeds, zones, forms = [], [0] * 5, Counter()
    rest = Counter()
    frames = 0
    for arg in paths:
        path, _, team = arg.rpartition("@") if arg.endswith(("@yellow", "@blue")) else (arg, "", default_team)
        for row, side in read(path, team):
            frames += 1
            bx, by = float(row["ball_x"]), float(row["ball_y"])
            v = math.hypot(float(row["ball_vx"]), float(row["ball_vy"]))
            speeds.append(v)
            dists = []
            for r in ROBOTS:
                if row[r + "_x"]:
                    dists.append(math.hypot(float(row[r + "_x"]) - bx, float(row[r + "_y"]) - by))
            touching = sum(1 for d in dists if d < 0.075)
            if v < 0.05:
                rest["all"] += 1
                if not dists or min(dists) > 0.1:
                    rest["free"] += 1
                if touching == 1:
                    rest["one"] += 1
                if touching >= 2:
                    rest["two"] += 1
                wall = abs(by) > HALF_WIDTH - 0.05 or abs(bx) > HALF_LENGTH - 0.05
                if wall and touching >= 1:
                    rest["wall"] += 1
            x = bx if side == "Left" else -bx
            zones[sum(1 for z in ZONES if x > z)] += 1
            forms[row[team + "_formation"]] += 1
    return frames, speeds, rest, zones, forms


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("files", nargs="+", help="frame CSVs from `coach replay FILE --csv OUT`, each FILE or FILE@TEAM")
    ap.add_argument("--team", choices=["yellow", "blue"], required=True)
    ap.add_argument("--label", default="")
    ap.add_argument("--header", action="store_true")
    args = ap.parse_args()
    frames, speeds, rest, zones, forms = stats(args.files, args.team)
    if frames == 0:
        sys.exit("no frame in play")
    speeds.sort()
    if args.header:
        print("| matches | frames in play | ball speed p50 / p90 / p99 / top, m/s | ball at rest | at rest: free / one robot / two+ / wall and robot | ball in fifths of the field, own end first | formations |")
        print("|---|---|---|---|---|---|---|")
    share = lambda n: "%.0f %%" % (100.0 * n / frames)
    top = ", ".join("%s %.0f %%" % (f, 100.0 * n / frames) for f, n in forms.most_common(3))
    print("| %s (%d) | %d | %.2f / %.2f / %.2f / %.2f | %s | %s / %s / %s / %s | %s | %s |" % (
        args.label, len(args.files), frames,
        percentile(speeds, 0.5), percentile(speeds, 0.9), percentile(speeds, 0.99), speeds[-1],
        share(rest["all"]), share(rest["free"]), share(rest["one"]), share(rest["two"]), share(rest["wall"]),
        " · ".join("%.0f" % (100.0 * z / frames) for z in zones), top))


if __name__ == "__main__":
    main()
