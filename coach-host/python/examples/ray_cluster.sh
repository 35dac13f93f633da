#!/bin/sh
# A local two-node Ray cluster (a head and one worker node) inside a private network namespace,
# then rllib_coach.py run on it once per env-runner count, one JSON line of figures each.
#
#   PYTHON=/path/to/venv/bin/python coach-host/python/examples/ray_cluster.sh [RUNNERS...] [-- rllib_coach.py args]
#
# The venv needs ray[rllib] 2.61, torch, onnx and coach_rl (a wheel from `maturin build`).
# Ray 2.61 will not start a head node without an auth token: `ray get-auth-token --generate`
# makes one in ~/.ray/auth_token, which both nodes and the driver read. Everything runs under
# `unshare -n` with only loopback up: the head binds 127.0.0.1, the worker node 127.0.0.2, so
# nothing can reach another address. Needs root (unshare), iproute2.
set -eu
HERE=$(cd "$(dirname "$0")" && pwd)
: "${PYTHON:?set PYTHON to the venv's python}"
RAY=$(dirname "$PYTHON")/ray
RUNNERS=
while [ $# -gt 0 ] && [ "$1" != "--" ]; do RUNNERS="$RUNNERS $1"; shift; done
[ "${1:-}" = "--" ] && shift
[ -n "$RUNNERS" ] || RUNNERS="1 2 4"
if [ "${RAY_IN_NS:-}" != 1 ]; then
    exec env RAY_IN_NS=1 unshare -n sh "$0" $RUNNERS -- "$@"
fi
ip link set lo up
if ip -o link show | grep -v ': lo:' | grep -q .; then echo "a link other than lo is visible: refusing" >&2; exit 3; fi
"$RAY" get-auth-token --generate >/dev/null
trap '"$RAY" stop --force >/dev/null 2>&1 || true' EXIT
"$RAY" start --head --node-ip-address=127.0.0.1 --port=6379 --num-cpus=2 --include-dashboard=false --disable-usage-stats >/dev/null
"$RAY" start --address=127.0.0.1:6379 --node-ip-address=127.0.0.2 --num-cpus=2 --disable-usage-stats >/dev/null
"$PYTHON" -c "import ray; ray.init(address='auto'); print('cluster:', len([n for n in ray.nodes() if n['Alive']]), 'nodes,', ray.cluster_resources().get('CPU'), 'CPUs')"
for k in $RUNNERS; do
    "$PYTHON" "$HERE/rllib_coach.py" --address auto --env-runners "$k" "$@" 2>/dev/null | tail -n 1
done
