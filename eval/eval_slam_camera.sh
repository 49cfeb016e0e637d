#!/bin/sh
# The camera-SLAM table of docs/slam.md: the simulator loop (640x480, 330 frames = once round
# the 17.5 m ellipse and 2.3 m more), U-SURF, FastSLAM with eval/slam_camera.json, seeds 42, 1,
# 2, 3, and a log with poor odometry (alphas 0.2, turn scale 0.9638; the filter told the
# alphas). Per log: path length, dead-reckoning ATE, SLAM ATE (best particle, SE(2)-aligned),
# landmarks, median landmark error (reference: each feature ray from the true pose cast into
# the simulated scene), then the same two figures after the bundle adjustment of the run
# (slam_refine, on by default).
# Usage: [SEEDS="42 1 2 3 poor"] eval/eval_slam_camera.sh [BUILD_DIR] [extra --set ...]
# (about 2 minutes; SEEDS="42 $(seq 1 15)" is the 16-seed table of docs/slam.md, 4 minutes)
set -e
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-$here/../build}
shift 1 2>/dev/null || true
cli=$build/app/cli/monoscope-cli
out=${TMPDIR:-/tmp}/monoscope_eval_slam_camera
mkdir -p "$out"
poor="--set alpha_for=0.2 --set alpha_side=0.2 --set alpha_rot=0.2 --set alpha_rot_for=0.05"
printf '| log | path (m) | dead reckoning ATE (m) | SLAM ATE (m) | ATE / path | landmarks | landmark median (m) | refined ATE (m) | refined landmark median (m) |\n|---|---|---|---|---|---|---|---|---|\n'
for case in ${SEEDS:-42 1 2 3 poor}; do
  seed=$case; extra=""; sim=""
  if [ "$case" = poor ]; then seed=42; extra=$poor; sim="$poor --set sim_turn_scale=0.9638"; fi
  log=$out/log_$case
  [ -f "$log/manifest.txt" ] || "$cli" simulate --out "$log" --set sim_bearings=false \
    --set sim_frames=330 --set seed=$seed $sim >/dev/null 2>&1
  dr=$("$cli" eval --gt "$log/groundtruth.txt" --est "$log/odometry.txt" | sed -n 's/^ATE aligned (SE(2)) *rmse *\([0-9.]*\).*/\1/p')
  line=$("$cli" slam --dataset "$log" --force --out "$out/slam_$case" --params "$here/slam_camera.json" \
    --set seed=$seed $extra "$@" 2>/dev/null | tail -1)
  echo "$line" | /usr/bin/python3 -c "
import re, sys
s = sys.stdin.read()
g = lambda p: re.search(p, s).group(1)
r = re.search(r'refined \(slam_refine\): ATE ([0-9.]+) m .*?map median ([0-9.]+) m', s)
print('| %s | %s | %s | %s | %s%% | %s | %s | %s | %s |' % ('$case' if '$case' != 'poor' else 'poor odometry (seed 42)',
      g(r'path ([0-9.]+) m'), '$dr', g(r'best ([0-9.]+) m'), g(r'ATE ([0-9.]+)% of it'),
      g(r'frames \d+  landmarks (\d+)'), g(r'landmark error median ([0-9.]+) m'),
      r.group(1) if r else '-', r.group(2) if r else '-'))"
done
