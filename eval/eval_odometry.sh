#!/bin/sh
# The odometry-correction table of docs/odometry.md, from the CLI: MRCLAM Dataset 6, five robots.
# Per robot: the turn scale fitted to ground truth vs the online estimate from bearings alone
# (monoscope-cli odometry), MCL tracking RMSE without / with the correction (eval/mcl_mrclam.json;
# without: mcl_odom_scale_rot = 0.85 as tuned there; with: the estimate replaces it, starting at
# odometry_init_turn_scale = 1), SLAM ATE without / with (eval/slam_mrclam.json, likewise
# slam_odom_scale_rot = 0.8 without). The MCL/SLAM runs with the correction read the same delayed
# odometry (mcl_/slam_odom_delay_s = 0.2 s).
# Usage: eval/eval_odometry.sh [BUILD_DIR] [DATA_DIR] [extra --set ...]   (runs one at a time)
set -e
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-$here/../build}; data=${2:-$here/../../shared/data/mrclam/MRCLAM_Dataset6}
shift 2 2>/dev/null || true
cli=$build/app/cli/monoscope-cli
out=${TMPDIR:-/tmp}/monoscope_eval_odometry
mkdir -p "$out"
for r in 1 2 3 4 5; do
  "$cli" odometry --dataset "$data" --robot $r --params "$here/mcl_mrclam.json" "$@" \
    --out "$out/odo$r" 2>/dev/null >"$out/odo$r.txt"
  for on in off on; do
    "$cli" localize --dataset "$data" --robot $r --params "$here/mcl_mrclam.json" "$@" \
      --set odometry_correction=$on --out "$out/mcl_${on}$r" 2>/dev/null >"$out/mcl_${on}$r.txt"
    "$cli" slam --dataset "$data" --robot $r --params "$here/slam_mrclam.json" "$@" \
      --set odometry_correction=$on --out "$out/slam_${on}$r" 2>/dev/null >"$out/slam_${on}$r.txt"
  done
done
/usr/bin/python3 - "$out" <<'PY'
import sys, re
out = sys.argv[1]
def num(name, pat):
    m = re.search(pat, open(f"{out}/{name}.txt").read())
    return float(m.group(1)) if m else float("nan")
print("| robot | fit s | online s | online / fit | online d (rad/m) | MCL RMSE off (m) | MCL RMSE on (m) | SLAM ATE off (m) | SLAM ATE on (m) |")
print("|---|---|---|---|---|---|---|---|---|")
acc = {k: [] for k in ("moff", "mon", "soff", "son")}
for r in range(1, 6):
    fit = num(f"odo{r}", r"fit turn_scale ([0-9.]+)")
    on = num(f"odo{r}", r"online turn_scale ([0-9.]+)")
    d = num(f"odo{r}", r"drift_rad_per_m (-?[0-9.]+)")
    moff = num(f"mcl_off{r}", r"RMSE ([0-9.]+)"); mon = num(f"mcl_on{r}", r"RMSE ([0-9.]+)")
    soff = num(f"slam_off{r}", r"best ([0-9.]+)"); son = num(f"slam_on{r}", r"best ([0-9.]+)")
    for k, v in zip(("moff", "mon", "soff", "son"), (moff, mon, soff, son)): acc[k].append(v)
    print(f"| {r} | {fit:.4f} | {on:.4f} | {on/fit:.4f} | {d:.5f} | {moff:.4f} | {mon:.4f} | {soff:.4f} | {son:.4f} |")
m = {k: sum(v) / len(v) for k, v in acc.items()}
print(f"| mean | | | | | {m['moff']:.4f} | {m['mon']:.4f} | {m['soff']:.4f} | {m['son']:.4f} |")
PY
