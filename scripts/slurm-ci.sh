#!/usr/bin/env bash
# Real Slurm test of `nik search` on one machine, for CI (root, Debian 12).
#
# Installs munge + Slurm if missing, starts munged, slurmctld and slurmd on
# 127.0.0.1 with a private one-node configuration (everything under $WORK,
# nothing in /etc/slurm), runs the same search once on this machine and
# once as a Slurm job array of $SHARDS shards, merges the shard tables and
# compares them with the single run in every column but train_seconds.
# Prints PASS or FAIL; the daemons it started are always stopped.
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

# --- packages --------------------------------------------------------------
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
t1=$(date +%s)
say "packages ready in $((t1 - t0)) s; work directory $WORK"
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

# munge: a key if there is none, then munged as user munge (no systemd).
if [ ! -s /etc/munge/munge.key ]; then
    say "creating /etc/munge/munge.key"
    mkdir -p /etc/munge
    if [ -x /usr/sbin/mungekey ]; then
        /usr/sbin/mungekey --create --keyfile=/etc/munge/munge.key
    elif command -v create-munge-key >/dev/null; then
        create-munge-key -f
    else
        dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
    fi
fi
chown -R munge:munge /etc/munge
chmod 700 /etc/munge
chmod 400 /etc/munge/munge.key
mkdir -p /run/munge /var/lib/munge /var/log/munge
chown munge:munge /run/munge /var/lib/munge /var/log/munge
chmod 755 /run/munge
if timeout 5 munge -n 2>/dev/null | timeout 5 unmunge >/dev/null 2>&1; then
    say "munged already running: using it"
else
    rm -f /run/munge/munged.pid
    runuser -u munge -- /usr/sbin/munged || fail "munged did not start (see /var/log/munge/munged.log)"
    for _ in $(seq 50); do [ -s /run/munge/munged.pid ] && break; sleep 0.1; done
    MUNGED_PID=$(cat /run/munge/munged.pid 2>/dev/null || true)
    timeout 5 munge -n | timeout 5 unmunge >/dev/null || fail "munge credentials do not round-trip"
    say "munged started (pid $MUNGED_PID)"
fi

# Slurm: a private one-node configuration, found through SLURM_CONF by the
# daemons, the clients and the job's own environment.
HOST=$(hostname -s)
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
slurmd -D -f "$SLURM_CONF" >>"$WORK/log/slurmd.stderr" 2>&1 &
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
