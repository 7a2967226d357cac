#!/usr/bin/env bash
# The pose networks with cold-start tables of the pose-IK benchmark
# (docs/BENCHMARKS.md, "Learned pose IK"): the arms of
# scripts/peers/pose_ik_peers.py (example-robot-data), each a dataset of
# 200,000 random targets x 5 perturbed rows and nik's recipe
# (`nik train --cold-start`, defaults), written to DIR/ARM.nikm.
#
#   scripts/train-pose-models.sh DIR [ARM...]   (default: every arm; or ARMS=a,b)
#   MODELS=DIR scripts/bench-pose-ik.sh         (then: learned rows for the arms with a model)
#
# Needs the peers' venv (PEERS_PY, default target/bench-venv/bin/python; see
# scripts/peers/pose_ik_peers.py) for the URDF paths. Prints each
# training's wall time.
set -euo pipefail
cd "$(dirname "$0")/.."
DIR=${1:?usage: scripts/train-pose-models.sh DIR [ARM...]}
shift
PY=${PEERS_PY:-target/bench-venv/bin/python}
if [ $# -gt 0 ]; then
    arms=("$@")
elif [ -n "${ARMS:-}" ]; then
    IFS=, read -r -a arms <<<"$ARMS"
else
    mapfile -t arms < <("$PY" scripts/peers/pose_ik_peers.py arms)
fi
mkdir -p "$DIR"
cargo build --release -q -p nik
for arm in "${arms[@]}"; do
    read -r urdf tip < <("$PY" scripts/peers/pose_ik_peers.py urdf "$arm")
    target/release/nik dataset "$urdf" --tip "$tip" --random 200000 --pose --out "$DIR/$arm-data.parquet" -q
    start=$(date +%s)
    target/release/nik train "$urdf" --tip "$tip" --data "$DIR/$arm-data.parquet" --out "$DIR/$arm.nikm" --cold-start -q
    echo "$arm: trained in $(( $(date +%s) - start )) s, $(stat -c %s "$DIR/$arm.nikm") bytes"
done
