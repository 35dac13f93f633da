#!/bin/sh
# Record FIRASim reference probes into a JSON fixture.
#
#   FIRASIM=/path/to/built/FIRASim tests/league/run_firasim_probes.sh [--repeats N] [--out FILE] [...]
#
# It builds nothing: FIRASIM must point at an already built FIRASim binary (its
# config/ directory must sit at $(dirname "$FIRASIM")/../config, as in a build
# tree).  FIRASIM_COMMIT names the commit it was built from (default
# 8955749cb4c4f5e4f6fb3db89903742624ad3314); the fixture goes to
# tests/league/fixtures/firasim-<short commit>.json unless --out says otherwise.
# Other arguments are passed to firasim_probes.py.
#
# Everything (Xvfb, FIRASim, the probe client) runs inside one private network
# namespace (unshare -n) whose only link is loopback, so no packet can leave the
# machine; the script refuses to go on if any other link is visible there.
# Needs root (for unshare -n), Xvfb, iproute2 and python3.
set -eu

HERE=$(cd "$(dirname "$0")" && pwd)

if [ "${FIRASIM_PROBES_IN_NS:-}" != 1 ]; then
    : "${FIRASIM:?set FIRASIM to the built FIRASim binary}"
    [ -x "$FIRASIM" ] || { echo "FIRASIM=$FIRASIM is not an executable" >&2; exit 2; }
    command -v Xvfb >/dev/null || { echo "Xvfb not found (Debian package xvfb)" >&2; exit 2; }
    command -v ip >/dev/null || { echo "ip not found (Debian package iproute2)" >&2; exit 2; }
    MADE_BY="FIRASIM=$FIRASIM $0${*:+ $*}"
    export FIRASIM MADE_BY FIRASIM_PROBES_IN_NS=1
    exec unshare -n sh "$0" "$@"
fi

# Inside the namespace from here on: check before touching anything.
. "$HERE/loopback_only.sh"
loopback_only

COMMIT=${FIRASIM_COMMIT:-8955749cb4c4f5e4f6fb3db89903742624ad3314}
SHORT=$(printf %.7s "$COMMIT")
OUT=$HERE/fixtures/firasim-$SHORT.json
case " $* " in *" --out "*) OUT= ;; esac
mkdir -p "$HERE/fixtures"

WORK=$(mktemp -d /tmp/firasim-probes.XXXXXX)
XVFB_PID=
SIM_PID=
cleanup() {
    set +e
    [ -n "$SIM_PID" ] && kill "$SIM_PID" 2>/dev/null && wait "$SIM_PID" 2>/dev/null
    [ -n "$XVFB_PID" ] && kill "$XVFB_PID" 2>/dev/null && wait "$XVFB_PID" 2>/dev/null
    rm -rf "$WORK"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# Xvfb picks a free display itself and writes its number to fd 5.
Xvfb -displayfd 5 -nolisten tcp -screen 0 800x600x24 5>"$WORK/display" >"$WORK/xvfb.log" 2>&1 &
XVFB_PID=$!
i=0
while [ ! -s "$WORK/display" ]; do
    i=$((i + 1))
    [ $i -le 100 ] || { echo "Xvfb did not start" >&2; cat "$WORK/xvfb.log" >&2; exit 4; }
    sleep 0.1
done
DISPLAY=:$(cat "$WORK/display")
export DISPLAY

# FIRASim writes ~/.grsim.xml when it exits: keep that out of the real home.
HOME=$WORK nice -n -5 "$FIRASIM" -H >"$WORK/firasim.log" 2>&1 &
SIM_PID=$!

set +e
if [ -n "$OUT" ]; then
    nice -n -5 python3 "$HERE/firasim_probes.py" --out "$OUT" --commit "$COMMIT" --flags=-H --made-by "$MADE_BY" "$@"
else
    nice -n -5 python3 "$HERE/firasim_probes.py" --commit "$COMMIT" --flags=-H --made-by "$MADE_BY" "$@"
fi
rc=$?
set -e
if [ $rc -ne 0 ]; then
    echo "probe client failed ($rc); FIRASim said:" >&2
    tail -20 "$WORK/firasim.log" >&2
fi
exit $rc
