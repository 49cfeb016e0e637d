#!/bin/sh
# The in-filter matcher comparison of docs/matching.md ("Inside the filter"): camera SLAM on the
# simulator loop (330 frames, 640x480, U-SURF) with eval/slam_camera.json and each matcher in
# turn, the baselines with and without the Hungarian matcher's gate (match_gate_baselines), at
# the seeds given. Per run: best-particle ATE (SE(2)-aligned), median landmark error,
# landmarks; then per configuration the medians and ranges over the seeds. slam_refine off (the
# filter's own figures). Usage: [SEEDS="42 1 2 3 4"] eval/eval_matchers_in_slam.sh [BUILD_DIR]
# (about 4 minutes on two cores for five seeds).
set -e
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-$here/../build}
cli=$build/app/cli/monoscope-cli
out=${TMPDIR:-/tmp}/monoscope_eval_matchers_in_slam
mkdir -p "$out"
seeds=${SEEDS:-42 1 2 3 4}
: > "$out/runs.txt"
for seed in $seeds; do
  log=$out/log_$seed
  [ -f "$log/manifest.txt" ] || "$cli" simulate --out "$log" --set sim_bearings=false \
    --set sim_frames=330 --set seed=$seed >/dev/null 2>&1
  for cfg in "hungarian false" "hungarian-desc true" "hungarian-desc false" "nn true" \
             "nn false" "ratio true" "ratio false" "mutual true" "mutual false"; do
    set -- $cfg
    run=$out/slam_${seed}_$1_$2
    line=$("$cli" slam --dataset "$log" --force --out "$run" --params "$here/slam_camera.json" \
      --set seed=$seed --set slam_refine=false --set match_matcher=$1 \
      --set match_gate_baselines=$2 2>/dev/null | tail -1)
    echo "$seed $1 $2 $line" >> "$out/runs.txt"
  done
done
/usr/bin/python3 - "$out/runs.txt" <<'PY'
import re, statistics as st, sys
runs = {}
for l in open(sys.argv[1]):
    seed, m, g, rest = l.split(' ', 3)
    ate = float(re.search(r'best ([0-9.]+) m', rest).group(1))
    lm = float(re.search(r'landmark error median ([0-9.]+) m', rest).group(1))
    n = int(re.search(r'landmarks (\d+)', rest).group(1))
    runs.setdefault((m, g), {})[seed] = (ate, lm, n)
h = runs[('hungarian', 'false')]
print('| matcher | gate | ATE median (m) | range | map median (m) | range | landmarks (median) | Hungarian ATE lower | Hungarian map lower |')
print('|---|---|---|---|---|---|---|---|---|')
for (m, g), v in runs.items():
    a = [x[0] for x in v.values()]; b = [x[1] for x in v.values()]; n = [x[2] for x in v.values()]
    gate = 'yes' if m == 'hungarian' or g == 'true' else 'no'
    wa = '-' if m == 'hungarian' else '%d of %d' % (sum(h[s][0] < v[s][0] for s in v), len(v))
    wb = '-' if m == 'hungarian' else '%d of %d' % (sum(h[s][1] < v[s][1] for s in v), len(v))
    print('| %s | %s | %.4f | %.4f-%.4f | %.4f | %.4f-%.4f | %d | %s | %s |' % (
        m, gate, st.median(a), min(a), max(a), st.median(b), min(b), max(b), st.median(n), wa, wb))
PY
