#!/usr/bin/env bash
# Re-runs a sample of a grid's runs at HEAD and compares them with the
# recorded rows (issue 21: "a sample of grid runs re-run at HEAD").
#
#   scripts/study-reproduce.sh GRID_DIR N SAMPLE_SEED OUT.csv
#
# GRID_DIR   a search folder (docs/study/sim-seed, …: search.json, results.csv)
# N          how many of its rows to rerun
# SAMPLE_SEED picks them: the N keys with the lowest sha256("SAMPLE_SEED:key"),
#            the same rows on every machine and Python
# OUT.csv    the comparison, one line per rerun row; appended to when it
#            exists with the same header (so several grids can share one file)
#
# Each row is retrained by `nik search` itself, as the grid trained it: a
# one-configuration search into a scratch folder that holds a copy of the
# grid's search.json (so nik refuses the run if HEAD's settings differ from
# the grid's in any run-relevant field: robot, base seed, epochs, protocol,
# training settings, dataset) and, as an already finished shard, the grid's
# recorded rows of the same configuration's earlier repeats (so that only
# the sampled repeat trains, with its recorded seed, which nik checks too).
# The dataset is regenerated from the grid's base seed, as every grid run
# regenerated it. Every training setting search.json records is passed as a
# flag, so a later change of a protocol's defaults cannot slip in unnoticed.
#
# NIK (default target/release/nik, build it with `cargo build --release -p
# nik`) is the binary; NIK_KERNEL is passed through and recorded. The rows
# come out bit-identical only on the same kernel and code as the grid ran
# with (docs/STUDY.md, "Reproducing the grids"); the CSV gives the relative
# differences either way. One run at a time (`--jobs 1`, the grid's train
# threads), so other load changes the timings, never the results.
set -euo pipefail

if [ $# -ne 4 ]; then
    sed -n '2,13p' "$0" | sed 's/^# \{0,1\}//' >&2
    exit 2
fi
root=$(cd "$(dirname "$0")/.." && pwd)
NIK=${NIK:-$root/target/release/nik}
if [ ! -x "$NIK" ]; then
    echo "study-reproduce: no nik binary at $NIK (cargo build --release -p nik, or set NIK)" >&2
    exit 2
fi
head=$(git -C "$root" rev-parse --short=12 HEAD)
if [ -n "$(git -C "$root" status --porcelain --untracked-files=no -- crates Cargo.toml Cargo.lock)" ]; then
    head="$head+changes"
fi
cpu=$(grep -m1 '^model name' /proc/cpuinfo 2>/dev/null | sed 's/^[^:]*: *//' || true)
export NIK HEAD_ID="$head" CPU_NAME="${cpu:-unknown}" NIK_KERNEL_USED="${NIK_KERNEL:-auto}"

exec python3 - "$@" <<'PY'
import csv, hashlib, json, os, shutil, subprocess, sys, tempfile, time, datetime

grid_dir, n, sample_seed, out = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4]
nik = os.environ["NIK"]
grid = os.path.basename(os.path.normpath(grid_dir))
spec = json.load(open(os.path.join(grid_dir, "search.json"), encoding="utf-8"))
with open(os.path.join(grid_dir, "results.csv"), newline="", encoding="utf-8") as f:
    reader = csv.DictReader(f)
    header = reader.fieldnames
    rows = list(reader)
    f.seek(0)
    lines = f.read().split("\n")
line_of = {}
for line in lines[1:]:
    if line.strip():
        line_of.setdefault(line.split(",", 1)[0], line)
paths = [h[:-4] for h in header if h.endswith("_ise")]
if n < 1 or n > len(rows):
    sys.exit(f"study-reproduce: N must be 1 to {len(rows)} for {grid_dir}")

def rank(key):
    return hashlib.sha256(f"{sample_seed}:{key}".encode()).hexdigest()

sample = sorted(rows, key=lambda r: rank(r["key"]))[:n]

extra = spec.get("extra", {})
t = extra.get("training", {})
flags = [spec["robot"], "--protocol", extra["protocol"], "--seed", str(spec["base_seed"])]
def flag(name, value):
    if value is None:
        return
    if isinstance(value, bool):
        value = "true" if value else "false"
    elif isinstance(value, list):
        value = ",".join(str(v) for v in value)
    flags.extend([name, str(value)])
for key, name in [("lr", "--lr"), ("schedule", "--schedule"), ("epochs", "--epochs"),
                  ("batch", "--batch"), ("patience", "--patience"), ("min_delta", "--min-delta"),
                  ("hidden", "--hidden"), ("output_mode", "--output-mode"),
                  ("early_stopping", "--early-stopping"), ("rows", "--rows"),
                  ("fresh_rows", "--fresh-rows"), ("fresh_eps", "--fresh-eps"), ("ema", "--ema"),
                  ("position_loss", "--position-loss")]:
    flag(name, t.get(key))
for key in ["grid", "samples", "eps", "train_threads"]:
    flag("--" + key.replace("_", "-"), extra.get(key))

timing = {"train_seconds", "started_at", "finished_at"}
cols = ["grid", "key", "head", "cpu", "kernel", "recorded_epochs", "rerun_epochs",
        "recorded_val_mae_rad", "rerun_val_mae_rad", "val_mae_rel_diff"]
for p in paths:
    cols += [f"recorded_{p}_mean_mm", f"rerun_{p}_mean_mm", f"{p}_mean_mm_rel_diff"]
cols += ["max_mean_mm_rel_diff", "recorded_train_seconds", "rerun_train_seconds",
         "identical", "first_difference", "rerun_started_at", "rerun_finished_at"]

def rel(a, b):
    a, b = float(a), float(b)
    return abs(b - a) / abs(a) if a != 0 else (0.0 if b == 0 else float("inf"))

def stamp():
    return datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")

results = []
for i, r in enumerate(sample):
    o, a, l, rep = r["optimizer"], r["activation"], r["loss"], int(r["repeat"])
    work = tempfile.mkdtemp(prefix="nik-reproduce-")
    try:
        shutil.copy(os.path.join(grid_dir, "search.json"), work)
        earlier = [x["key"] for x in rows if (x["optimizer"], x["activation"], x["loss"]) == (o, a, l)
                   and int(x["repeat"]) < rep]
        if earlier:
            with open(os.path.join(work, "results-shard-0-of-1.csv"), "w", encoding="utf-8") as f:
                f.write(lines[0] + "\n" + "".join(line_of[k] + "\n" for k in earlier))
        cmd = [nik, "-q", "search", *flags, "--optimizers", o, "--activations", a,
               "--losses", l, "--repeats", str(rep + 1), "--jobs", "1", "--out", work]
        print(f"study-reproduce: [{i + 1}/{n}] {grid}: {r['key']}", file=sys.stderr)
        started = stamp()
        subprocess.run(cmd, check=True)
        finished = stamp()
        with open(os.path.join(work, "results.csv"), newline="", encoding="utf-8") as f:
            new = [x for x in csv.DictReader(f) if x["key"] == r["key"]]
        if len(new) != 1:
            sys.exit(f"study-reproduce: {work}/results.csv has {len(new)} rows for {r['key']}")
        new = new[0]
    except subprocess.CalledProcessError as e:
        sys.exit(f"study-reproduce: `{' '.join(cmd)}` failed ({e.returncode}); "
                 f"the scratch folder {work} is kept")
    else:
        shutil.rmtree(work)
    diff = next((c for c in header if c not in timing and c in new and new[c] != r[c]), "")
    missing = [c for c in header if c not in timing and c not in new]
    if missing:
        diff = diff or f"no column {missing[0]}"
    out_row = {
        "grid": grid, "key": r["key"], "head": os.environ["HEAD_ID"],
        "cpu": os.environ["CPU_NAME"], "kernel": os.environ["NIK_KERNEL_USED"],
        "recorded_epochs": r["epochs"], "rerun_epochs": new["epochs"],
        "recorded_val_mae_rad": r["val_mae_rad"], "rerun_val_mae_rad": new["val_mae_rad"],
        "val_mae_rel_diff": f"{rel(r['val_mae_rad'], new['val_mae_rad']):.3e}",
    }
    worst = 0.0
    for p in paths:
        d = rel(r[f"{p}_mean_mm"], new[f"{p}_mean_mm"])
        worst = max(worst, d)
        out_row.update({f"recorded_{p}_mean_mm": r[f"{p}_mean_mm"],
                        f"rerun_{p}_mean_mm": new[f"{p}_mean_mm"],
                        f"{p}_mean_mm_rel_diff": f"{d:.3e}"})
    out_row.update({"max_mean_mm_rel_diff": f"{worst:.3e}",
                    "recorded_train_seconds": r["train_seconds"],
                    "rerun_train_seconds": new["train_seconds"],
                    "identical": "false" if diff else "true", "first_difference": diff,
                    "rerun_started_at": started, "rerun_finished_at": finished})
    results.append(out_row)
    print(f"study-reproduce: {r['key']}: epochs {r['epochs']} -> {new['epochs']}, "
          f"val MAE {r['val_mae_rad']} -> {new['val_mae_rad']}, "
          + ("bit-identical" if not diff else f"first difference in {diff}"), file=sys.stderr)

exists = os.path.exists(out) and os.path.getsize(out) > 0
if exists:
    with open(out, newline="", encoding="utf-8") as f:
        if next(csv.reader(f), None) != cols:
            sys.exit(f"study-reproduce: {out} exists with another header; give a new file")
with open(out, "a", newline="", encoding="utf-8") as f:
    w = csv.DictWriter(f, fieldnames=cols, lineterminator="\n")
    if not exists:
        w.writeheader()
    w.writerows(results)
print(f"study-reproduce: {len(results)} rows -> {out}", file=sys.stderr)
PY
