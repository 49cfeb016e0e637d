#!/bin/sh
# The MCL acceptance table of docs/localization.md, from the CLI: MRCLAM Dataset 6, five robots,
# tracking with known ids, ids dropped (Hungarian), global localization (lock-on: error < 0.3 m
# for 10 s), numbers as in docs/localization.md. Usage: eval/eval_localization.sh [BUILD_DIR] [DATA_DIR] [extra --set ...]
set -e
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-$here/../build}; data=${2:-$here/../../shared/data/mrclam/MRCLAM_Dataset6}
shift 2 2>/dev/null || true
cli=$build/app/cli/monoscope-cli
out=${TMPDIR:-/tmp}/monoscope_eval_localization
mkdir -p "$out"
for r in 1 2 3 4 5; do
  "$cli" localize --dataset "$data" --robot $r --params "$here/mcl_mrclam.json" "$@" \
    --force --out "$out/track$r" 2>/dev/null >/dev/null
  "$cli" localize --dataset "$data" --robot $r --params "$here/mcl_mrclam.json" "$@" \
    --set mcl_association=hungarian --set mcl_assoc_gate_chi2=25 --set mcl_outlier_weight=0.5 \
    --force --out "$out/ids$r" 2>/dev/null >"$out/ids$r.txt"
  "$cli" localize --dataset "$data" --robot $r --params "$here/mcl_mrclam.json" "$@" --global \
    --set mcl_particles=100000 --set mcl_kld=true --set mcl_kld_min_particles=3000 \
    --force --out "$out/global$r" 2>/dev/null >/dev/null
done
/usr/bin/python3 - "$out" <<'PY'
import sys, numpy as np
out = sys.argv[1]
def load(name):
    return np.genfromtxt(f"{out}/{name}/frames.csv", delimiter=",", names=True)
def rmse(e): e = e[~np.isnan(e)]; return float(np.sqrt(np.mean(e**2)))
def lock(d, thr=0.3, hold=10.0):
    t, e = d["t"], d["error_m"]; ok = e < thr; k = 0
    while k < len(t):
        if not ok[k]: k += 1; continue
        j = k
        while j < len(t) and ok[j]:
            if t[j] - t[k] >= hold: return k
            j += 1
        k = j
    return -1
import re
def frac(r):
    m = re.search(r"matching the log's ids ([0-9.]+)", open(f"{out}/ids{r}.txt").read())
    return float(m.group(1)) if m else float("nan")
print("| robot | tracking RMSE (m) | ids dropped RMSE (m) | ids dropped: pairs matching barcodes | global lock-on (s) | global RMSE after lock (m) | tracking RMSE, same frames (m) | ratio |")
print("|---|---|---|---|---|---|---|---|")
tr, idr = [], []
for r in range(1, 6):
    a, b, g = load(f"track{r}"), load(f"ids{r}"), load(f"global{r}")
    k = lock(g)
    ta, tb = rmse(a["error_m"]), rmse(b["error_m"]); tr.append(ta); idr.append(tb)
    ga = rmse(g["error_m"][k:]) if k >= 0 else float("nan"); tk = rmse(a["error_m"][k:]) if k >= 0 else float("nan")
    tl = g["t"][k] - g["t"][0] if k >= 0 else float("nan")
    print(f"| {r} | {ta:.4f} | {tb:.4f} | {frac(r):.3f} | {tl:.1f} | {ga:.4f} | {tk:.4f} | {ga/tk:.3f} |")
print(f"| mean | {np.mean(tr):.4f} (worst {max(tr):.4f}) | {np.mean(idr):.4f} | | | | | |")
PY
