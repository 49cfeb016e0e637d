#!/bin/sh
# The odometry-correction table of docs/odometry.md, from the CLI: MRCLAM Dataset 6, five robots.
# Per robot:
#  - the turn scale fitted to ground truth (monoscope-cli odometry: 2 s windows, odometry read
#    mcl_odom_delay_s = 0.2 s late);
#  - the online estimate, map-free, of the corrector alone over the log (monoscope-cli odometry
#    with odometry_mode=map-free and the drift estimated, the defaults: what slam runs);
#  - the online estimate in map mode inside MCL (eval/mcl_mrclam.json: odometry_mode map, drift
#    held at 0, the filter's pose as a prior), final value, seed 42, and its range over SEEDS;
#  - MCL tracking RMSE over SEEDS (mean): raw = mcl_odom_scale_rot 1 (the odometry as logged),
#    tuned = 0.85 (eval/mcl_mrclam.json, tuned against ground truth), corrected = the estimate
#    replaces it (--set odometry_correction=on);
#  - SLAM ATE without / with (eval/slam_mrclam_shared.json, slam_odom_scale_rot = 0.8 without; the
#    correction map-free, slam has no map), seed 42.
# Usage: eval/eval_odometry.sh [BUILD_DIR] [DATA_DIR] [extra --set ...]   (runs one at a time;
# SEEDS="42 1 2 3 4" by default, the first one is the one of the single-seed columns)
set -e
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-$here/../build}; data=${2:-$here/../../shared/data/mrclam/MRCLAM_Dataset6}
shift 2 2>/dev/null || true
seeds=${SEEDS:-42 1 2 3 4}
cli=$build/app/cli/monoscope-cli
out=${TMPDIR:-/tmp}/monoscope_eval_odometry
mkdir -p "$out"
for r in 1 2 3 4 5; do
  "$cli" odometry --dataset "$data" --robot $r --params "$here/mcl_mrclam.json" \
    --set odometry_mode=map-free --set odometry_estimate_drift=on "$@" \
    --force --out "$out/odo$r" 2>/dev/null >"$out/odo$r.txt"
  for seed in $seeds; do
    for c in raw tuned on; do
      case $c in
        raw) set_c="mcl_odom_scale_rot=1";;
        tuned) set_c="odometry_correction=off";;
        on) set_c="odometry_correction=on";;
      esac
      "$cli" localize --dataset "$data" --robot $r --params "$here/mcl_mrclam.json" \
        --set seed=$seed --set "$set_c" "$@" --force --out "$out/mcl_${c}${r}_$seed" 2>/dev/null \
        >"$out/mcl_${c}${r}_$seed.txt"
    done
  done
  for on in off on; do
    "$cli" slam --dataset "$data" --robot $r --params "$here/slam_mrclam_shared.json" "$@" \
      --set odometry_correction=$on --force --out "$out/slam_${on}$r" 2>/dev/null >"$out/slam_${on}$r.txt"
  done
done
/usr/bin/python3 - "$out" $seeds <<'PY'
import sys, re
out, seeds = sys.argv[1], sys.argv[2:]
def num(name, pat):
    m = re.search(pat, open(f"{out}/{name}.txt").read())
    return float(m.group(1)) if m else float("nan")
def last_s(name):
    lines = open(f"{out}/{name}/odometry_correction.csv").read().split()
    return float(lines[-1].split(",")[1])
mean = lambda v: sum(v) / len(v)
print(f"| robot | fit s | map-free online s | / fit | map online s (MCL) | / fit | / fit over seeds "
      f"| MCL RMSE raw (m) | MCL RMSE tuned (m) | MCL RMSE corrected (m) | SLAM ATE off (m) | SLAM ATE on (m) |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|")
acc = {k: [] for k in ("raw", "tuned", "on", "soff", "son")}
for r in range(1, 6):
    fit = num(f"odo{r}", r"fit turn_scale ([0-9.]+)")
    mf = num(f"odo{r}", r"online turn_scale ([0-9.]+)")
    ms = [last_s(f"mcl_on{r}_{s}") for s in seeds]
    rm = {c: [num(f"mcl_{c}{r}_{s}", r"RMSE ([0-9.]+)") for s in seeds] for c in ("raw", "tuned", "on")}
    soff = num(f"slam_off{r}", r"best ([0-9.]+)"); son = num(f"slam_on{r}", r"best ([0-9.]+)")
    for c in ("raw", "tuned", "on"):
        acc[c].append(mean(rm[c]))
    acc["soff"].append(soff); acc["son"].append(son)
    print(f"| {r} | {fit:.4f} | {mf:.4f} | {mf/fit:.4f} | {ms[0]:.4f} | {ms[0]/fit:.4f} "
          f"| {min(ms)/fit:.4f}-{max(ms)/fit:.4f} | {mean(rm['raw']):.4f} | {mean(rm['tuned']):.4f} "
          f"| {mean(rm['on']):.4f} | {soff:.4f} | {son:.4f} |")
print(f"| mean | | | | | | | {mean(acc['raw']):.4f} | {mean(acc['tuned']):.4f} | {mean(acc['on']):.4f} "
      f"| {mean(acc['soff']):.4f} | {mean(acc['son']):.4f} |")
print(f"\nMCL RMSE mean over the robots, per seed (raw / tuned / corrected, m):")
for s in seeds:
    v = [mean([num(f"mcl_{c}{r}_{s}", r"RMSE ([0-9.]+)") for r in range(1, 6)])
         for c in ("raw", "tuned", "on")]
    print(f"- seed {s}: {v[0]:.4f} / {v[1]:.4f} / {v[2]:.4f}")
PY
