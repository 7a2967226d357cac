#!/usr/bin/env bash
# Real Slurm test of `nik search` on one machine, for CI (root, Debian 12).
#
# Installs munge + Slurm if missing (in the machine's namespace: apt-get
# needs the network), then runs everything else inside a network namespace
# of its own (`unshare --net`, only `lo`; a PID namespace too, so nothing it
# started can outlive it): a private munged (key, socket and logs under
# $WORK), slurmctld and slurmd bound to 127.0.0.1 with a private one-node
# configuration (nothing in /etc/slurm or /etc/munge), the same search once
# on this machine and once as a Slurm job array of $SHARDS shards, the
# merge of the shard tables and its comparison with the single run in every
# column but train_seconds. Prints PASS or FAIL; the daemons it started are
# always stopped.
#
# Environment:
#   NIK_SEARCH_CMD   the search command (default: target/release/nik search);
#                    it must offer `<cmd> ARGS`, `<cmd> slurm --shards N ...`,
#                    `<cmd> merge DIR` and `<cmd> compare A B`, e.g.
#                    target/release/examples/fake_search (crates/nik-search)
#   NIK_SEARCH_ARGS  search arguments (default: a 2x2x2 grid, 3 repeats)
#   SHARDS           array tasks (default 3)
#   DEADLINE         seconds for the whole test after installation (default 600)
#   WORK             working directory (default: a new /tmp/nik-slurm-ci.*)
#   NO_INSTALL=1     fail instead of installing missing packages
set -euo pipefail

NIK_SEARCH_CMD=${NIK_SEARCH_CMD:-target/release/nik search}
NIK_SEARCH_ARGS=${NIK_SEARCH_ARGS:---optimizers sgd,adam --activations relu,tanh --losses mse,mae --repeats 3}
SHARDS=${SHARDS:-3}
DEADLINE=${DEADLINE:-600}
WORK=${WORK:-$(mktemp -d /tmp/nik-slurm-ci.XXXXXX)}

say() { echo "slurm-ci: $*" >&2; }
fail() {
    say "FAIL: $*"
    echo "FAIL"
    exit 1
}

[ "$(id -u)" = 0 ] || fail "must run as root (it installs packages and starts daemons)"

# The command as words; a relative program path made absolute, since the
# array tasks run it from their own working directory.
read -r -a CMD <<<"$NIK_SEARCH_CMD"
read -r -a ARGS <<<"$NIK_SEARCH_ARGS"
[ "${#CMD[@]}" -gt 0 ] || fail "NIK_SEARCH_CMD is empty"
if [[ "${CMD[0]}" == */* ]]; then CMD[0]=$(realpath "${CMD[0]}"); fi
command -v "${CMD[0]}" >/dev/null || fail "${CMD[0]}: not found (build it first)"

# --- packages (the machine's namespace) ---------------------------------------
if [ -z "${NIK_SLURM_NETNS:-}" ]; then
    t0=$(date +%s)
    need=()
    for bin in munged slurmctld slurmd sbatch; do
        command -v "$bin" >/dev/null || need+=("$bin")
    done
    if [ "${#need[@]}" -gt 0 ]; then
        [ "${NO_INSTALL:-0}" = 1 ] && fail "missing ${need[*]} and NO_INSTALL=1"
        say "installing munge and Slurm (missing: ${need[*]})"
        apt-get update -qq
        DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
            munge slurmctld slurmd slurm-client >"$WORK/apt.log" 2>&1 ||
            { tail -20 "$WORK/apt.log" >&2; fail "apt-get install failed"; }
    fi
    say "packages ready in $(($(date +%s) - t0)) s; work directory $WORK"
    # THE NETWORK RULE: the cluster and its clients run in a private network
    # namespace with only loopback (and a PID namespace, whose end kills
    # whatever is left in it).
    command -v unshare >/dev/null || fail "unshare (util-linux) not found"
    export WORK NIK_SEARCH_CMD NIK_SEARCH_ARGS SHARDS DEADLINE
    # With UTS and mount namespaces too: the host name `nikci` and a private
    # /etc/hosts (nikci and localhost at 127.0.0.1), so the daemons can bind
    # to 127.0.0.1 by name.
    if unshare --net --uts --pid --fork --kill-child --mount-proc true 2>/dev/null; then
        exec unshare --net --uts --pid --fork --kill-child --mount-proc -- \
            env NIK_SLURM_NETNS=full NIK_SLURM_T0="$t0" bash "$0" "$@"
    fi
    unshare --net true 2>/dev/null || fail "cannot create a network namespace (unshare --net needs root)"
    exec unshare --net --fork --kill-child -- env NIK_SLURM_NETNS=1 NIK_SLURM_T0="$t0" bash "$0" "$@"
fi

# --- inside the namespace -------------------------------------------------------
ip link set lo up || fail "cannot bring lo up in the namespace"
ifaces=$(awk -F: 'NR > 2 { gsub(/ /, "", $1); print $1 }' /proc/self/net/dev | sort | tr '\n' ' ')
[ "$ifaces" = "lo " ] || fail "refusing to start daemons: this namespace has interfaces $ifaces, not only lo"
say "in a private network namespace (interfaces: $ifaces)"
# getaddrinfo's AI_ADDRCONFIG (Slurm uses it) resolves nothing where the
# only IPv4 address is 127.0.0.1: a second loopback address on lo makes
# names resolve, and keeps everything on loopback.
ip addr add 127.0.0.2/8 dev lo || fail "cannot add 127.0.0.2 to lo"
BIND_PARAMS=
if [ "$NIK_SLURM_NETNS" = full ]; then
    # This UTS and mount namespace's own host name and /etc/hosts: the node
    # `nikci` is 127.0.0.1, so the daemons bind to 127.0.0.1 by name
    # instead of INADDR_ANY.
    hostname nikci
    printf '127.0.0.1 nikci localhost\n' >"$WORK/hosts"
    mount --bind "$WORK/hosts" /etc/hosts || fail "cannot bind-mount a private /etc/hosts"
    BIND_PARAMS="CommunicationParameters=NoCtldInAddrAny,NoInAddrAny"
fi
HOST=$(hostname -s)
t0=${NIK_SLURM_T0:-$(date +%s)}
t1=$(date +%s)
end=$((t1 + DEADLINE))
left() { echo $((end - $(date +%s))); }
# --- daemons, stopped on every exit ------------------------------------------
PIDS=()
MUNGED_PID=
cleanup() {
    local rc=$?
    for pid in "${PIDS[@]}"; do kill "$pid" 2>/dev/null || true; done
    [ -n "$MUNGED_PID" ] && kill "$MUNGED_PID" 2>/dev/null || true
    for pid in "${PIDS[@]}" $MUNGED_PID; do
        for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
        kill -9 "$pid" 2>/dev/null || true
    done
    [ "${#PIDS[@]}" -gt 0 ] || [ -n "$MUNGED_PID" ] && say "daemons stopped"
    exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# munge: a private daemon (key, socket, pid, log and seed under $WORK), so
# neither /etc/munge nor a munged of the machine is touched or used.
MUNGE_DIR="$WORK/munge"
mkdir -p "$MUNGE_DIR"
chmod 700 "$WORK" "$MUNGE_DIR"
MUNGE_SOCKET="$MUNGE_DIR/munge.socket"
if [ -x /usr/sbin/mungekey ]; then
    /usr/sbin/mungekey --create --keyfile="$MUNGE_DIR/munge.key" >/dev/null
else
    dd if=/dev/urandom of="$MUNGE_DIR/munge.key" bs=1024 count=1 status=none
fi
chmod 400 "$MUNGE_DIR/munge.key"
/usr/sbin/munged --foreground --force --socket="$MUNGE_SOCKET" --key-file="$MUNGE_DIR/munge.key" \
    --pid-file="$MUNGE_DIR/munged.pid" --log-file="$MUNGE_DIR/munged.log" \
    --seed-file="$MUNGE_DIR/munged.seed" >>"$MUNGE_DIR/munged.stderr" 2>&1 &
MUNGED_PID=$!
for _ in $(seq 50); do [ -S "$MUNGE_SOCKET" ] && break; sleep 0.1; done
timeout 5 munge -S "$MUNGE_SOCKET" -n | timeout 5 unmunge -S "$MUNGE_SOCKET" >/dev/null ||
    { tail -5 "$MUNGE_DIR"/munged.* >&2; fail "munge credentials do not round-trip"; }
say "munged started (pid $MUNGED_PID, socket $MUNGE_SOCKET)"

# Slurm: a private one-node configuration, found through SLURM_CONF by the
# daemons, the clients and the job's own environment. The controller and
# the node are at 127.0.0.1 and bind there (without the UTS/mount
# namespaces, on INADDR_ANY of a namespace whose only interface is lo).
mkdir -p "$WORK/etc" "$WORK/spool/ctld" "$WORK/spool/d" "$WORK/log" "$WORK/run"
# The node as slurmd detects it, so it is not drained for a mismatch; a
# little less memory than detected (RealMemory may not exceed the real one).
detected=$(slurmd -C | head -1)
field() { sed -n "s/.* $1=\([0-9]*\).*/\1/p" <<<"$detected"; }
CPUS=$(field CPUs); CPUS=${CPUS:-$(nproc)}
MEM=$(field RealMemory); MEM=${MEM:-$(free -m | awk '/^Mem:/ {print $2}')}
MEM=$((MEM * 9 / 10))
export SLURM_CONF="$WORK/etc/slurm.conf"
cat >"$SLURM_CONF" <<EOF
ClusterName=nikci
SlurmctldHost=$HOST(127.0.0.1)
AuthInfo=socket=$MUNGE_SOCKET
$BIND_PARAMS
SlurmUser=root
SlurmdUser=root
SlurmctldPort=6817
SlurmdPort=6818
AuthType=auth/munge
StateSaveLocation=$WORK/spool/ctld
SlurmdSpoolDir=$WORK/spool/d
SlurmctldPidFile=$WORK/run/slurmctld.pid
SlurmdPidFile=$WORK/run/slurmd.pid
SlurmctldLogFile=$WORK/log/slurmctld.log
SlurmdLogFile=$WORK/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
MpiDefault=none
ReturnToService=2
SwitchType=switch/none
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
SchedulerType=sched/backfill
SlurmctldTimeout=30
SlurmdTimeout=30
InactiveLimit=0
MinJobAge=600
KillWait=5
MailProg=/bin/true
NodeName=$HOST NodeAddr=127.0.0.1 CPUs=$CPUS RealMemory=$MEM State=UNKNOWN
PartitionName=ci Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF

show_logs() {
    for f in "$WORK"/log/*.log "$WORK"/array-out/*.out; do
        [ -f "$f" ] || continue
        say "--- tail of $f"
        tail -25 "$f" >&2
    done
}

# -D: foreground (we own the pid and stop it); -c / default: fresh state.
slurmctld -D -c -f "$SLURM_CONF" >>"$WORK/log/slurmctld.stderr" 2>&1 &
PIDS+=($!)
slurmd -D -N "$HOST" -f "$SLURM_CONF" >>"$WORK/log/slurmd.stderr" 2>&1 &
PIDS+=($!)
say "slurmctld (pid ${PIDS[0]}) and slurmd (pid ${PIDS[1]}) started; waiting for node $HOST"

state=
while :; do
    [ "$(left)" -gt 0 ] || { show_logs; fail "node not idle before the deadline (state: ${state:-none})"; }
    for pid in "${PIDS[@]}"; do kill -0 "$pid" 2>/dev/null || { show_logs; fail "a Slurm daemon exited"; }; done
    state=$(timeout 5 sinfo -h -n "$HOST" -o %T 2>/dev/null | head -1 || true)
    case "$state" in
        idle) break ;;
        down* | drain* | unknown*) timeout 5 scontrol update nodename="$HOST" state=resume >/dev/null 2>&1 || true ;;
    esac
    sleep 1
done
say "node $HOST idle ($CPUS CPUs, ${MEM} MB), $(( $(date +%s) - t1 )) s after start"
# What listens: 127.0.0.1 only (or, without the UTS/mount namespaces, any
# address of this namespace, whose only interface is lo).
if command -v ss >/dev/null; then
    listening=$(ss -ltnH | awk '{print $4}' | sort -u | tr '\n' ' ')
    say "listening: $listening"
    if [ -n "$BIND_PARAMS" ]; then
        for a in $listening; do
            case "$a" in 127.0.0.1:*) ;; *) fail "a daemon listens on $a, not on 127.0.0.1" ;; esac
        done
    fi
fi
ifaces=$(awk -F: 'NR > 2 { gsub(/ /, "", $1); print $1 }' /proc/self/net/dev | sort | tr '\n' ' ')
[ "$ifaces" = "lo " ] || fail "interfaces $ifaces appeared in the namespace"

# --- the same search on this machine and as a job array -----------------------
"${CMD[@]}" "${ARGS[@]}" --out "$WORK/single" --jobs 2 >&2 || fail "single-machine search failed"

mkdir -p "$WORK/array-out"
(cd "$WORK" && "${CMD[@]}" slurm --shards "$SHARDS" --cpus 1 --output "$WORK/array-out/task-%A_%a.out" \
    "${ARGS[@]}" --out "$WORK/array") >"$WORK/job.sh" || fail "making the job script failed"
bash -n "$WORK/job.sh" || fail "the job script is not valid bash"
grep -q -- "--array=0-$((SHARDS - 1))" "$WORK/job.sh" || fail "no --array=0-$((SHARDS - 1)) in the job script"

job=$(timeout 10 sbatch --parsable "$WORK/job.sh") || { show_logs; fail "sbatch failed"; }
job=${job%%;*}
say "submitted array job $job ($SHARDS tasks)"
while :; do
    [ "$(left)" -gt 0 ] || { timeout 10 scancel "$job" || true; show_logs; fail "job $job not finished before the deadline"; }
    if queued=$(timeout 10 squeue -h -j "$job" -o %i 2>/dev/null); then
        [ -z "$queued" ] && break
    fi
    sleep 2
done

# Every task completed with exit code 0 (no accounting: from the controller,
# which keeps finished jobs for MinJobAge).
info=$(timeout 10 scontrol -o show job "$job" 2>/dev/null || true)
completed=$(grep -c "JobState=COMPLETED .*ExitCode=0:0" <<<"$info" || true)
if [ "$completed" != "$SHARDS" ]; then
    say "$info"
    show_logs
    fail "$completed of $SHARDS array tasks completed with exit code 0"
fi
for ((i = 0; i < SHARDS; i++)); do
    [ -s "$WORK/array/results-shard-$i-of-$SHARDS.csv" ] || fail "no results-shard-$i-of-$SHARDS.csv"
done

"${CMD[@]}" merge "$WORK/array" >&2 || fail "merge failed"
if "${CMD[@]}" compare "$WORK/array/merged.csv" "$WORK/single/results.csv"; then
    say "merged job-array shards equal the single run; total $(( $(date +%s) - t0 )) s"
    echo "PASS"
else
    fail "merged shards differ from the single run"
fi
