#!/usr/bin/env bash
# The pose networks with cold-start tables of the pose-IK benchmark
# (docs/BENCHMARKS.md, "Learned pose IK"): Panda, UR5 and SO-100 from the
# peers' example-robot-data, each a dataset of 200,000 random targets x 5
# perturbed rows and nik's recipe (`nik train --cold-start`, defaults).
#
#   scripts/train-pose-models.sh DIR      (then MODELS=DIR scripts/bench-pose-ik.sh)
#
# Needs the peers' venv (PEERS_PY, see scripts/peers/pose_ik_peers.py) for
# the URDF paths. Prints each training's wall time.
set -euo pipefail
cd "$(dirname "$0")/.."
DIR=${1:?usage: scripts/train-pose-models.sh DIR}
PY=${PEERS_PY:-/root/.cache/nik-peers/ik/bin/python}
mkdir -p "$DIR"
cargo build --release -q -p nik
for arm in panda ur5 so100; do
    read -r urdf tip < <("$PY" scripts/peers/pose_ik_peers.py urdf "$arm")
    target/release/nik dataset "$urdf" --tip "$tip" --random 200000 --pose --out "$DIR/$arm-data.parquet" -q
    start=$(date +%s)
    target/release/nik train "$urdf" --tip "$tip" --data "$DIR/$arm-data.parquet" --out "$DIR/$arm.nikm" --cold-start -q
    echo "$arm: trained in $(( $(date +%s) - start )) s, $(stat -c %s "$DIR/$arm.nikm") bytes"
done
