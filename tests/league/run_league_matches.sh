#!/bin/sh
# Play whole matches between two `coach run` processes in the league's own tools, FIRASim and
# VSSReferee, and write one JSON line a match.
#
#   FIRASIM=/path/to/FIRASim VSSREFEREE=/path/to/VSSReferee COACH=target/release/coach \
#     tests/league/run_league_matches.sh --matches K --yellow SPEC --blue SPEC \
#       [--yellow-args ARGS] [--blue-args ARGS] [--swap-colours] [--half-secs S] [--transition T] \
#       [--out FILE.jsonl] [--work DIR]
#
# --yellow-args and --blue-args are more `coach run` flags for that SPEC's team, which follow it
# when the colours swap (e.g. --yellow-args "--vision-lead-ms 17"); the team is named with them.
#
# It builds nothing: FIRASIM and VSSREFEREE must be built already.  VSSReferee reads its settings
# from src/constants/constants.json in its source tree (a path compiled into the binary, taken
# here as $(dirname "$VSSREFEREE")/../src/constants/constants.json, or VSSREF_CONSTANTS).  For
# each match this script writes that file for an unattended 3 v 3 match -- Team.qtPlayers 3,
# Referee.game.halfTime S (default 300), Referee.game.gameType "Group_Phase" (no overtime),
# Team.blueIsLeftSide, Referee.transitionTime T (default 1.0) -- starts VSSReferee, waits until it
# has read the file and puts the original back (under flock, so runs in parallel do not mix).
#
# transitionTime T sets all of VSSReferee's waits: the "long stop" before each half's kick-off is
# 60 x T (60 s with T = 1 instead of 240 s), a foul is followed by T (2 T after a goal) before the
# referee places the robots and calls STOP, and GAME_ON follows STOP after T.
#
# Match i (from 1) puts the --yellow SPEC on the left (blueIsLeftSide false) in odd matches and on
# the right in even ones, so across matches both teams play both sides; --swap-colours also swaps
# the colours every second pair of matches (matches 3-4, 7-8, ...).  VSSReferee never swaps sides
# at half time, and `coach run` keeps its side too (no --swap-at-half).
#
# Everything of one match (Xvfb, FIRASim -H, VSSReferee --3v3, both `coach run`, the recorder
# league_match.py) runs inside ONE private network namespace (unshare -n) whose only link is
# loopback; the script refuses to go on if any other link is visible there.  A match ends at
# VSSReferee's final HALT after the second half; a HALT nothing follows for 30 s (VSSReferee waits
# for a person after a placement collision) or a watchdog of 2 S + 400 s ends it sooner; then
# every process this script started is stopped by its pid.
# Needs root (unshare -n), Xvfb, iproute2, util-linux (flock), python3.
set -eu

HERE=$(cd "$(dirname "$0")" && pwd)

usage() { sed -n '2,35p' "$0" | sed 's/^# \{0,1\}//' >&2; exit 2; }

if [ "${LEAGUE_IN_NS:-}" != 1 ]; then
    : "${FIRASIM:?set FIRASIM to the built FIRASim binary}"
    : "${VSSREFEREE:?set VSSREFEREE to the built VSSReferee binary}"
    : "${COACH:=$HERE/../../target/release/coach}"
    MATCHES=1 YSPEC= BSPEC= YARGS= BARGS= SWAP_COLOURS=0 HALF=300 TRANSITION=1.0 OUT= WORK=
    while [ $# -gt 0 ]; do
        case "$1" in
            --matches) MATCHES=$2; shift 2 ;;
            --yellow) YSPEC=$2; shift 2 ;;
            --blue) BSPEC=$2; shift 2 ;;
            --yellow-args) YARGS=$2; shift 2 ;;
            --blue-args) BARGS=$2; shift 2 ;;
            --swap-colours) SWAP_COLOURS=1; shift ;;
            --half-secs) HALF=$2; shift 2 ;;
            --transition) TRANSITION=$2; shift 2 ;;
            --out) OUT=$2; shift 2 ;;
            --work) WORK=$2; shift 2 ;;
            -h|--help) usage ;;
            *) echo "unknown argument $1" >&2; usage ;;
        esac
    done
    [ -n "$YSPEC" ] && [ -n "$BSPEC" ] || usage
    for b in "$FIRASIM" "$VSSREFEREE" "$COACH"; do
        [ -x "$b" ] || { echo "$b is not an executable" >&2; exit 2; }
    done
    CONSTANTS=${VSSREF_CONSTANTS:-$(dirname "$VSSREFEREE")/../src/constants/constants.json}
    [ -f "$CONSTANTS" ] || { echo "VSSReferee's constants.json not found at $CONSTANTS" >&2; exit 2; }
    for c in Xvfb ip flock python3 unshare; do
        command -v $c >/dev/null || { echo "$c not found" >&2; exit 2; }
    done
    [ -n "$WORK" ] || WORK=/tmp/league/matches/$(date +%Y%m%d-%H%M%S)-$$
    mkdir -p "$WORK"
    [ -n "$OUT" ] || OUT=$WORK/matches.jsonl
    HALF_INT=${HALF%.*}
    WATCHDOG=$((2 * HALF_INT + 400))
    MADE_BY="FIRASIM=$FIRASIM VSSREFEREE=$VSSREFEREE COACH=$COACH $0 $*"
    echo "league matches: $MATCHES x ($YSPEC${YARGS:+ $YARGS} v $BSPEC${BARGS:+ $BARGS}), halves of $HALF s; VSSReferee transitionTime $TRANSITION s:" \
         "long stop before each half $(python3 -c "print(60*$TRANSITION)") s, foul -> placement + STOP $TRANSITION s" \
         "(2x after a goal), STOP -> GAME_ON $TRANSITION s; watchdog $WATCHDOG s a match; logs in $WORK; lines to $OUT"
    i=1
    while [ $i -le "$MATCHES" ]; do
        A=$YSPEC B=$BSPEC A_ARGS=$YARGS B_ARGS=$BARGS SWAPPED=0
        if [ "$SWAP_COLOURS" = 1 ] && [ $(( (i - 1) / 2 % 2 )) = 1 ]; then
            A=$BSPEC B=$YSPEC A_ARGS=$BARGS B_ARGS=$YARGS SWAPPED=1
        fi
        # A plays yellow, B blue. The first --yellow SPEC is on the left in odd matches.
        if [ $((i % 2)) = 1 ]; then FIRST_LEFT=1; else FIRST_LEFT=0; fi
        if [ $SWAPPED = 0 ]; then YLEFT=$FIRST_LEFT; else YLEFT=$((1 - FIRST_LEFT)); fi
        if [ $YLEFT = 1 ]; then BLUE_LEFT=0; else BLUE_LEFT=1; fi
        M=$WORK/m$i
        mkdir -p "$M"
        echo "match $i: yellow $A $A_ARGS ($( [ $YLEFT = 1 ] && echo left || echo right )), blue $B $B_ARGS; started $(date -u +%H:%M:%SZ)"
        set +e
        LEAGUE_IN_NS=1 FIRASIM=$FIRASIM VSSREFEREE=$VSSREFEREE COACH=$COACH CONSTANTS=$CONSTANTS \
            YSPEC=$A BSPEC=$B YARGS=$A_ARGS BARGS=$B_ARGS BLUE_LEFT=$BLUE_LEFT HALF=$HALF TRANSITION=$TRANSITION M=$M \
            WATCHDOG=$WATCHDOG MATCH_NO=$i OUT=$OUT MADE_BY=$MADE_BY \
            timeout -k 20 $((WATCHDOG + 120)) unshare -n sh "$0"
        rc=$?
        set -e
        echo "match $i ended (rc $rc) $(date -u +%H:%M:%SZ)"
        i=$((i + 1))
    done
    exit 0
fi

# Inside the namespace from here on: check before touching anything.
. "$HERE/loopback_only.sh"
loopback_only

PIDS=
LOCKED_BACKUP=
cleanup() {
    set +e
    # coach run first (SIGINT: it stops its robots and closes its recording), then the rest
    for p in $COACH_Y_PID $COACH_B_PID; do [ -n "$p" ] && kill -INT "$p" 2>/dev/null; done
    sleep 1
    for p in $REC_PID $COACH_Y_PID $COACH_B_PID $REF_PID $SIM_PID $XVFB_PID; do
        [ -n "$p" ] && kill "$p" 2>/dev/null
    done
    sleep 1
    for p in $REC_PID $COACH_Y_PID $COACH_B_PID $REF_PID $SIM_PID $XVFB_PID; do
        [ -n "$p" ] && kill -9 "$p" 2>/dev/null
    done
    wait 2>/dev/null
    if [ -n "$LOCKED_BACKUP" ] && [ -f "$LOCKED_BACKUP" ]; then cp "$LOCKED_BACKUP" "$CONSTANTS"; fi
}
REC_PID= COACH_Y_PID= COACH_B_PID= REF_PID= SIM_PID= XVFB_PID=
trap cleanup EXIT
trap 'exit 130' INT TERM

Xvfb -displayfd 5 -nolisten tcp -screen 0 1280x1024x24 5>"$M/display" >"$M/xvfb.log" 2>&1 &
XVFB_PID=$!
n=0
while [ ! -s "$M/display" ]; do
    n=$((n + 1)); [ $n -le 100 ] || { echo "Xvfb did not start" >&2; exit 4; }
    sleep 0.1
done
DISPLAY=:$(cat "$M/display")
export DISPLAY

mkdir -p "$M/home"
HOME=$M/home "$FIRASIM" -H >"$M/firasim.log" 2>&1 &
SIM_PID=$!
sleep 3

if [ "$BLUE_LEFT" = 1 ]; then YSIDE=right BSIDE=left; else YSIDE=left BSIDE=right; fi
COACH_STAMP=$(stat -c '%y' "$COACH" | cut -c1-19)
# A `coach run` built before it kept its side all match (no --swap-at-half flag) changes sides when
# the referee reports the second half, which VSSReferee never does.  Such a binary gets VSSReferee's
# calls through the recorder, which forwards each one unchanged but for gameHalf = FIRST_HALF.
REFEREE_ARG=vssref RELAY_ARG=
if ! "$COACH" run --help 2>/dev/null | grep -q -- --swap-at-half; then
    REFEREE_ARG=vssref://224.5.23.3:10003 RELAY_ARG="--relay 224.5.23.3:10003"
    echo "this coach has no --swap-at-half: its referee calls come through the recorder's relay with gameHalf FIRST_HALF" >&2
fi
python3 "$HERE/league_match.py" record --partial "$M/partial.json" --blue-left "$BLUE_LEFT" \
    --half-secs "$HALF" --yellow "$YSPEC${YARGS:+ $YARGS}" --blue "$BSPEC${BARGS:+ $BARGS}" --deadline "$WATCHDOG" $RELAY_ARG >"$M/recorder.log" 2>&1 &
REC_PID=$!
"$COACH" run --vision firasim --commands firasim --referee $REFEREE_ARG --placements vssref --team yellow \
    --policy "$YSPEC" --side $YSIDE --half-secs "$HALF" --record "$M/yellow.rec" $YARGS >"$M/coach-yellow.log" 2>&1 &
COACH_Y_PID=$!
"$COACH" run --vision firasim --commands firasim --referee $REFEREE_ARG --placements vssref --team blue \
    --policy "$BSPEC" --side $BSIDE --half-secs "$HALF" --record "$M/blue.rec" $BARGS >"$M/coach-blue.log" 2>&1 &
COACH_B_PID=$!
sleep 1

# VSSReferee: write its settings, start it, put the original file back once it has read them.
exec 9>"$CONSTANTS.league-lock"
flock 9
BACKUP=$CONSTANTS.league-orig
[ -f "$BACKUP" ] || cp "$CONSTANTS" "$BACKUP"
LOCKED_BACKUP=$BACKUP
python3 - "$BACKUP" "$CONSTANTS" "$HALF" "$TRANSITION" "$BLUE_LEFT" <<'EOF'
import json, sys
src, dst, half, trans, blue_left = sys.argv[1:]
c = json.load(open(src))
c["Team"]["qtPlayers"] = 3
c["Team"]["blueIsLeftSide"] = blue_left == "1"
c["Referee"]["transitionTime"] = float(trans)
c["Referee"]["game"]["halfTime"] = float(half)
c["Referee"]["game"]["gameType"] = "Group_Phase"
c["Referee"]["fouls"]["useRefereeSuggestions"] = False
json.dump(c, open(dst, "w"), indent=4)
EOF
cp "$CONSTANTS" "$M/vssref-constants.json"
stdbuf -oL -eL "$VSSREFEREE" --3v3 >"$M/vssreferee.log" 2>&1 &
REF_PID=$!
n=0
until grep -q "REFEREE.*Module started" "$M/vssreferee.log" 2>/dev/null; do
    n=$((n + 1)); [ $n -le 150 ] || { echo "VSSReferee did not start" >&2; tail "$M/vssreferee.log" >&2; break; }
    sleep 0.1
done
sleep 1
cp "$BACKUP" "$CONSTANTS"
LOCKED_BACKUP=
flock -u 9
exec 9>&-

wait $REC_PID || true
REC_PID=
cleanup
trap - EXIT
python3 "$HERE/league_match.py" finish --partial "$M/partial.json" --yellow-log "$M/coach-yellow.log" \
    --blue-log "$M/coach-blue.log" --referee-log "$M/vssreferee.log" --out "$OUT" \
    --extra match "$MATCH_NO" --extra coach_binary_mtime "$COACH_STAMP" --extra work_dir "$M" \
    --extra transition_time "$TRANSITION" --extra made_by "$MADE_BY" \
    --extra referee_relay "$( [ -n "$RELAY_ARG" ] && echo true || echo false )"
