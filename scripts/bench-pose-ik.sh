#!/usr/bin/env bash
# Pose IK, nik against TRAC-IK, ikpy and Pinocchio CLIK, one sitting, on the
# same seeded random reachable poses (issue 13; docs/BENCHMARKS.md, "Pose IK
# against TRAC-IK, ikpy and Pinocchio CLIK").
#
#   scripts/bench-pose-ik.sh [N] [SEED] [IKPY_N]     (defaults 1000, 1, 200)
#
# With MODELS=DIR holding panda.nikm, ur5.nikm and so100.nikm (pose networks
# with cold-start tables: scripts/train-pose-models.sh DIR), nik's learned
# solvers run too (nik-infer's example pose_model_csv: nik-cold, and
# nik-net+refine / nik-net from the warm starts).
#
# Needs the peers' venv (see scripts/peers/pose_ik_peers.py; PEERS_PY to
# use another python) and builds nik's example pose_csv (release). Every
# solver runs single-threaded on core 0 (taskset -c 0). Results: one JSON
# line per (arm, solver, mode) in target/bench-pose-ik/results.jsonl, and
# a table on stdout.
set -euo pipefail
cd "$(dirname "$0")/.."
N=${1:-1000}
SEED=${2:-1}
IKPY_N=${3:-200}
PY=${PEERS_PY:-/root/.cache/nik-peers/ik/bin/python}
OUT=target/bench-pose-ik
mkdir -p "$OUT"
nice -n 10 cargo build --release -q -p nik-kinematics --example pose_csv   # the build is not timed
NIK=target/release/examples/pose_csv
MODELS=${MODELS:-}
if [ -n "$MODELS" ]; then
    nice -n 10 cargo build --release -q -p nik-infer --example pose_model_csv
fi
: > "$OUT/results.jsonl"
for arm in panda ur5 so100; do
    "$PY" scripts/peers/pose_ik_peers.py poses "$arm" "$OUT/$arm.csv" "$N" "$SEED"
    read -r urdf tip < <("$PY" scripts/peers/pose_ik_peers.py urdf "$arm")
    taskset -c 0 "$NIK" "$urdf" "$tip" "$OUT/$arm.csv" "$arm" | tee -a "$OUT/results.jsonl" >&2
    if [ -n "$MODELS" ]; then
        taskset -c 0 target/release/examples/pose_model_csv "$urdf" "$tip" "$OUT/$arm.csv" "$arm" \
            "$MODELS/$arm.nikm" | tee -a "$OUT/results.jsonl" >&2
    fi
    taskset -c 0 "$PY" scripts/peers/pose_ik_peers.py solve "$arm" "$OUT/$arm.csv" --ikpy-n "$IKPY_N" \
        | grep --line-buffered '^{' | tee -a "$OUT/results.jsonl" >&2
done
"$PY" - "$OUT/results.jsonl" <<'PYEOF'
import json, sys
# (KDL prints a warning about the root link's inertia on stdout: skipped.)
rows = [json.loads(l) for l in open(sys.argv[1]) if l.startswith("{")]
order = ["nik-cold", "nik-global", "nik-net+refine", "nik-net", "nik-pose-dls", "trac-ik",
         "trac-ik@1e-5", "pinocchio-clik", "ikpy"]
print("| arm | mode | solver | tolerance (m / rad) | n | success | median µs | p99 µs | success at 1e-6 |")
print("|---|---|---|---|---|---|---|---|---|")
for arm in ["panda", "ur5", "so100"]:
    for mode in ["cold", "warm"]:
        rs = [r for r in rows if r["arm"] == arm and r["mode"] == mode]
        rs.sort(key=lambda r: order.index(r["solver"]))
        for r in rs:
            extra = r.get("success_1e-06")
            print(f"| {arm} | {mode} | {r['solver']} | {r['tol_m']:g} / {r['tol_rad']:g} | {r['n']} | "
                  f"{100 * r['success_rate']:.2f} % | {r['median_us']:.1f} | {r['p99_us']:.1f} | "
                  f"{'' if extra is None else f'{100 * extra:.1f} %'} |")
PYEOF
