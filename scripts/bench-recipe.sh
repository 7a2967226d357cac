#!/usr/bin/env bash
# The accuracy issue's sitting: nik's recipe, the PyTorch reference and the
# Keras peer on the same datasets and paths (docs/BENCHMARKS.md, "nik's
# recipe against the PyTorch and Keras references"), plus whole-training
# wall time and peak memory. Run it with both cores free.
#
#   KERAS_PY=.../python TORCH_PY=.../python scripts/bench-recipe.sh OUT_DIR
#
# KERAS_PY: a python with tensorflow-cpu, pandas, pyarrow (the Keras
# peer's README); TORCH_PY: one with torch, pandas, pyarrow. Either may be
# left unset to skip that peer.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
OUT=${1:?usage: scripts/bench-recipe.sh OUT_DIR}
N=${NIK:-$ROOT/target/release/nik}
KP=$ROOT/../shared/peers/keras/nik_keras.py
TP=$ROOT/scripts/peers/torch_reference.py
D=$ROOT/docs/paths
export TF_CPP_MIN_LOG_LEVEL=3
mkdir -p "$OUT" && cd "$OUT"
for R in sim real desk; do
  RB=$R; [ $R = desk ] && RB=$ROOT/robots/desk-arm.toml
  "$N" dataset "$RB" --out $R.parquet -q
  /usr/bin/time -v "$N" train "$RB" --data $R.parquet --out $R.nikm -q 2> $R.time
  grep -E "Elapsed|Maximum resident" $R.time
  PS="all"; [ $R != desk ] && PS="all $D/$R-helix.csv $D/$R-lemniscate.csv $D/$R-square.csv"
  for p in $PS; do "$N" eval "$RB" --model $R.nikm --solver net --path "$p" --json; done > $R.eval.jsonl
  cat $R.eval.jsonl
done
for R in sim real; do
  if [ -n "${TORCH_PY:-}" ]; then
    "$TORCH_PY" "$TP" --robot $R --data $R.parquet --path circle --path ellipse --path star \
      --path $D/$R-helix.csv --path $D/$R-lemniscate.csv --path $D/$R-square.csv > torch-$R.jsonl 2> torch-$R.log
    cat torch-$R.jsonl
  fi
  if [ -n "${KERAS_PY:-}" ]; then
    "$KERAS_PY" "$KP" train --robot $R --data $R.parquet --optimizer adam --activation swish --loss mse \
      --out k-$R.keras > keras-$R-train.json 2> keras-$R-train.log
    for p in circle ellipse star $D/$R-helix.csv $D/$R-lemniscate.csv $D/$R-square.csv; do
      "$KERAS_PY" "$KP" eval --robot $R --model k-$R.keras --path "$p"
    done > keras-$R.jsonl 2> keras-$R-eval.log
    cat keras-$R.jsonl
  fi
done
