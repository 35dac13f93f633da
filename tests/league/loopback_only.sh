# Sourced by the league scripts once they run inside their private network namespace
# (`unshare -n`): refuses to go on if any link but loopback is visible, then brings loopback up
# with multicast routed to it, so nothing the league's tools send can leave the machine.
loopback_only() {
    links=$(ip -o link show | awk -F': ' '{print $2}' | sed 's/@.*//')
    if [ "$links" != lo ]; then
        echo "refusing to start: links other than lo are visible: $(echo $links)" >&2
        exit 3
    fi
    ip link set lo up
    ip link set lo multicast on
    ip route add 224.0.0.0/4 dev lo
}
