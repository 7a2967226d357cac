#!/usr/bin/env bash
# The draw-through-the-action tests, N times over, under CPU load: a check
# that `nik ros2 draw --via action` (and `ik --via action`) finds its
# FollowJointTrajectory server and gets its answers however busy the machine.
#
#   scripts/action-loop.sh        # 50 iterations
#   scripts/action-loop.sh 10     # 10
#
# Each iteration runs both tests (nik's own mock arm, and the Cyclone DDS
# peer's `action` scenario) in one run of the ros2 test binary, while one
# busy loop per core competes with them. The busy loops are bounded
# (`timeout`) and killed at the end. Every DDS process still runs inside the
# network namespaces the tests create. The log of a failed iteration is kept
# in target/action-loop/. Needs what scripts/test needs (it installs the
# Python peers on its first run).
set -uo pipefail
cd "$(dirname "$0")/.."

n=${1:-50}
case "$n" in '' | *[!0-9]*) echo "usage: $0 [ITERATIONS]" >&2; exit 2 ;; esac
tests=(nik_to_nik::nik_drives_its_mock_arm_to_targets_and_draws_through_the_action peers::cyclone_peer_action_succeeds)

# The venv and the test binary, once (scripts/test with a filter that runs nothing).
mkdir -p target/action-loop
scripts/test -p nik --test ros2 -- --exact no-such-test >target/action-loop/build.log 2>&1 ||
    { cat target/action-loop/build.log >&2; echo "action-loop: building the ros2 tests failed" >&2; exit 1; }
bin=$(cargo test --release -p nik --test ros2 --no-run --message-format=json 2>/dev/null |
    python3 -c 'import json, sys
for line in sys.stdin:
    m = json.loads(line)
    if m.get("reason") == "compiler-artifact" and m["target"]["name"] == "ros2" and m.get("executable"):
        print(m["executable"])')
[ -x "$bin" ] || { echo "action-loop: no ros2 test binary" >&2; exit 1; }
export PATH="$PWD/target/test-venv/bin:$PATH" PYTHON="$PWD/target/test-venv/bin/python" NIK_REQUIRE_ROS2_TESTS=1

logs=target/action-loop
cores=$(nproc)
burners=()
stop_burners() {
    for p in "${burners[@]}"; do kill "$p" 2>/dev/null; done
    wait "${burners[@]}" 2>/dev/null
    burners=()
}
trap stop_burners EXIT
trap 'stop_burners; exit 130' INT TERM
# Bounded even if this script is killed: 10 minutes an iteration at most.
for _ in $(seq "$cores"); do
    timeout $((n * 600)) sh -c 'while :; do :; done' &
    burners+=($!)
done

passed=0 failed=0
declare -A failures=()
started=$(date +%s)
for i in $(seq "$n"); do
    t0=$(date +%s)
    log="$logs/iter-$i.log"
    if "$bin" --include-ignored --exact --test-threads 1 "${tests[@]}" >"$log" 2>&1; then
        passed=$((passed + 1)) result=ok
        rm -f "$log"
    else
        failed=$((failed + 1)) result="FAILED (log $log)"
        for t in "${tests[@]}"; do
            grep -q "^test $t \.\.\. ok$" "$log" || failures[$t]=$((${failures[$t]:-0} + 1))
        done
    fi
    echo "iteration $i/$n: $result in $(($(date +%s) - t0)) s"
done
stop_burners
echo "under $cores busy loops, $(($(date +%s) - started)) s in all"
for t in "${tests[@]}"; do echo "  $t: ${failures[$t]:-0} failed"; done
echo "$passed passed, $failed failed"
[ "$failed" = 0 ]
