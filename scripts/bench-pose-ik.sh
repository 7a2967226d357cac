#!/usr/bin/env bash
# Pose IK, nik against TRAC-IK, ikpy and Pinocchio CLIK: one sitting on
# fresh seeded random reachable poses, every answer of every solver judged
# by Pinocchio's FK (issues 13, 14, 21; docs/BENCHMARKS.md, "Pose IK
# against TRAC-IK, ikpy and Pinocchio CLIK").
#
#   scripts/bench-pose-ik.sh [--out FILE] [--n N] [--slow-n M] [--seeds A,B,C | --nseeds K]
#                            [--arms a,b,...] [--models DIR] [--budget-ms MS]
#
# Defaults: 500 poses per seed and arm, CLIK and ikpy on the first 100 of
# them, 3 fresh seeds (secrets.randbits(31); SEEDS=A,B,C or --seeds to
# rerun a sitting: its results file records the exact `rerun` command),
# the 8 arms of scripts/peers/pose_ik_peers.py, a 5 ms budget for every
# solve of every solver. Seed 1, the tuning seed, is refused.
#
# With MODELS=DIR (or --models DIR) holding ARM.nikm (pose networks with
# cold-start tables: scripts/train-pose-models.sh DIR), nik's learned
# solvers run too for the arms that have one (example pose_model_csv:
# nik-cold, nik-net+refine, nik-net); the results name the arms without.
#
# Writes ONE results file, by default docs/bench/pose-ik/<UTC start>.json
# (commit it, then `scripts/bench-tables.py` writes BENCHMARKS.md's tables
# from it); poses and answers go to target/bench-pose-ik/<stamp>/. Every
# solver runs single-threaded on core 0 (taskset -c 0).
#
# Needs the peers' venv (PEERS_PY, default target/bench-venv/bin/python;
# see scripts/peers/pose_ik_peers.py) and builds nik's examples (release;
# the build is not timed).
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PEERS_PY:-target/bench-venv/bin/python}
nice -n 10 cargo build --release -q -p nik-train --example pose_csv --example pose_model_csv
exec "$PY" scripts/peers/pose_ik_peers.py sitting --script "$0" --bin target/release/examples "$@"
