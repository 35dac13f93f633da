#!/usr/bin/env python3
"""The ceiling of a fixed formation: a Markdown table from `coach eval --json` of all 27 fixed
formations, one row a formation, one column an opponent, best first (by mean goal difference over
the four opponents). Each cell: mean goal difference, its standard error as the issue's target
counts it (SE = sqrt((s_team^2 + s_opponent^2) / n)), and, against ball-coach, the win/loss ratio.

    coach eval --policy "$(python3 tests/eval/formation_table.py --policies)" --matches 30 --json \
        > docs/formation-sweep.jsonl
    python3 tests/eval/formation_table.py docs/formation-sweep.jsonl
"""

import itertools
import json
import math
import sys

OPPONENTS = ["balanced", "offensive", "heavily-offensive", "ball-coach"]


def policies():
    return ",".join("formation:" + "".join(f) for f in itertools.product("ADG", repeat=3))


def cell(s):
    diff = s["team_mean"] - s["opp_mean"]
    se = math.sqrt((s["team_std"] ** 2 + s["opp_std"] ** 2) / s["matches"])
    text = "%+.2f (%.2f)" % (diff, se)
    if diff > 2 * se:
        text = "**%s**" % text
    if s["opponent"] == "ball-coach":
        ratio = s["win_loss_ratio"]
        if ratio is None:
            text += ", W/L %s" % ("∞" if s["wins"] else "—")
        else:
            text += ", W/L %.2f" % ratio
    return diff, text


def main():
    if sys.argv[1:] == ["--policies"]:
        print(policies())
        return
    rows = {}
    for path in sys.argv[1:]:
        for line in open(path):
            if line.strip():
                s = json.loads(line)
                rows.setdefault(s["policy"], {})[s["opponent"]] = cell(s)
    print("| formation | " + " | ".join(OPPONENTS) + " |")
    print("|---|" + "---|" * len(OPPONENTS))
    ranked = sorted(rows.items(), key=lambda kv: -sum(d for d, _ in kv[1].values()))
    for policy, cells in ranked:
        texts = [cells[o][1] if o in cells else "—" for o in OPPONENTS]
        print("| %s | %s |" % (policy.removeprefix("formation:"), " | ".join(texts)))


if __name__ == "__main__":
    main()
