#!/bin/sh
# Run one ros2_peer.py scenario inside a fresh, private network namespace that has only
# loopback (THE NETWORK RULE: no DDS participant ever runs in the host namespace).
#
#   run_in_netns.sh SCENARIO --nik PATH/nik --model M.nikm --workdir DIR [more ros2_peer.py args]
#   NIK_PEER=rclpy_peer.py run_in_netns.sh SCENARIO ...   (the rclpy / Fast DDS peer)
#
# Where the kernel allows it, a new PID namespace (with its own /proc) is created too: when
# the driver's shell (PID 1 there) ends, for whatever reason, the kernel kills everything
# left in it, so no nik process can outlive a run. Without a PID namespace, the driver's
# children are killed by the PIDs it recorded (their own process groups); set
# NIK_PEER_NO_PIDNS=1 to force that path.
# Exit status: that of ros2_peer.py (0 = PASS, 1 = a check failed, 2 = setup error), or 3
# when this machine cannot run it (no network namespaces, no numpy/cyclonedds): skip then.
set -u
HERE=$(cd "$(dirname "$0")" && pwd)
PY=${PYTHON:-python3}
PEER_SCRIPT="$HERE/${NIK_PEER:-ros2_peer.py}"
[ -f "$PEER_SCRIPT" ] || { echo "SETUP-ERROR no peer script $PEER_SCRIPT"; exit 2; }
command -v unshare >/dev/null 2>&1 || { echo "SETUP-ERROR unshare (util-linux) not found"; exit 2; }
unshare --net true 2>/dev/null || { echo "SETUP-ERROR cannot create a network namespace (unshare --net needs root or CAP_SYS_ADMIN)"; exit 3; }
export CYCLONEDDS_URI="file://$HERE/cyclone_lo.xml"
PEER_PIDFILE=$(mktemp "${TMPDIR:-/tmp}/nik-peer-pids.XXXXXX") || exit 2
export PEER_PIDFILE
trap 'rm -f "$PEER_PIDFILE"' EXIT

# Inside the namespace: bring lo up (ros2_peer.py does it too, and refuses to run unless lo
# is the only interface), run the driver, then kill what it recorded and left running.
INNER='
if command -v ip >/dev/null 2>&1; then ip link set lo up || exit 2; ip link set lo multicast on || exit 2; fi
"$0" "$@" &
drv=$!
trap "kill -INT $drv 2>/dev/null" INT TERM
wait $drv; rc=$?
while read -r pid; do
  # Only a process that still leads its own group (nik is started with setsid) is ours.
  if [ -r "/proc/$pid/stat" ] && [ "$(cut -d" " -f5 "/proc/$pid/stat" 2>/dev/null)" = "$pid" ]; then
    kill -KILL -- "-$pid" 2>/dev/null
  fi
done < "$PEER_PIDFILE"
exit $rc
'

if [ -z "${NIK_PEER_NO_PIDNS:-}" ] && unshare --net --pid --fork --kill-child --mount-proc true 2>/dev/null; then
  unshare --net --pid --fork --kill-child --mount-proc -- sh -c "$INNER" "$PY" "$PEER_SCRIPT" "$@"
else
  unshare --net --fork --kill-child -- sh -c "$INNER" "$PY" "$PEER_SCRIPT" "$@"
fi
