#!/usr/bin/python3
"""Gated and ungated baselines at one fixed operating point (docs/matching.md).

Each matcher's one free parameter (the Hungarian's and hungarian-desc's non-match cost, the
ratio test's threshold; nn and mutual have none) is chosen on the Oxford 1->3 pairs (graf, boat,
bikes) as the value with the highest mean F1 over the three pairs, per extractor (OpenCV's SIFT,
the project's SURF) and per gate setting, so every baseline gets the same tuning effort as the
Hungarian. The chosen points are then scored on the 1->2 pairs. Prediction noise sigma 5 px,
seed 42, truth 3 px; SURF with match_w_space 0.01 (chosen on the 1->3 pairs earlier,
docs/matching.md). Baselines without (ungated) and with (gated) the Hungarian matcher's gate
and sign test (match_gate_baselines). Usage: eval/eval_matchers_fixed_point.py [BUILD_DIR]
(about 5 minutes on two cores).
"""
import os, re, subprocess, sys
from concurrent.futures import ThreadPoolExecutor

here = os.path.dirname(os.path.abspath(__file__))
build = sys.argv[1] if len(sys.argv) > 1 else os.path.join(here, "..", "build")
cli = os.path.join(build, "app", "cli", "monoscope-cli")
data = os.path.join(os.environ.get("MONOSCOPE_DATA", os.path.join(here, "..", "..", "shared", "data")), "oxford")
seqs = [("graf", "ppm"), ("boat", "pgm"), ("bikes", "ppm")]
grid = {"hungarian": ("match_nonmatch_cost", [0.2, 0.3, 0.4, 0.5, 0.6, 0.8, 1.0, 1.2, 1.4]),
        "hungarian-desc": ("match_nonmatch_cost", [0.2, 0.3, 0.4, 0.5, 0.6, 0.8, 1.0, 1.2, 1.4]),
        "ratio": ("match_ratio", [0.5, 0.6, 0.7, 0.8, 0.9]),
        "nn": (None, [None]), "mutual": (None, [None])}


def score(seq, ext, target, ex, matcher, gated, name, value):
    cmd = [cli, "match", "--matcher", matcher, "--extractor", ex, "--summary", "--set", "seed=42",
           "--set", "match_gate_baselines=%s" % ("true" if gated else "false"),
           "--homography", os.path.join(data, seq, "H1to%dp" % target),
           os.path.join(data, seq, "img1." + ext), os.path.join(data, seq, "img%d.%s" % (target, ext))]
    if ex == "surf":
        cmd += ["--set", "match_w_space=0.01"]
    if name:
        cmd += ["--set", "%s=%g" % (name, value)]
    out = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout.strip().splitlines()[-1]
    m = re.search(r"precision ([0-9.]+) recall ([0-9.]+) \(correct \d+, returned (\d+)", out)
    return float(m.group(1)), float(m.group(2)), int(m.group(3))


def f1(p, r):
    return 2 * p * r / (p + r) if p + r > 0 else 0.0


configs = [(m, g) for m in grid for g in ((True,) if m == "hungarian" else (False, True))]
jobs = {}
with ThreadPoolExecutor(max_workers=2) as pool:
    for ex in ("sift", "surf"):
        for m, g in configs:
            name, values = grid[m]
            for v in values:
                for target in (3, 2):
                    for seq, ext in seqs:
                        jobs[(ex, m, g, v, target, seq)] = pool.submit(score, seq, ext, target, ex, m, g, name, v)
res = {k: f.result() for k, f in jobs.items()}

print("| extractor | matcher | gate | chosen on 1->3 | " +
      " | ".join("%s 1->2 P / R / F1" % s for s, _ in seqs) + " |")
print("|---|---|---|---|" + "---|" * len(seqs))
for ex in ("sift", "surf"):
    for m, g in configs:
        name, values = grid[m]
        best = max(values, key=lambda v: sum(f1(*res[(ex, m, g, v, 3, s)][:2]) for s, _ in seqs))
        chosen = "-" if name is None else "%s %g" % (name[len("match_"):], best)
        cells = ["%.3f / %.3f / %.3f" % (res[(ex, m, g, best, 2, s)][:2] + (f1(*res[(ex, m, g, best, 2, s)][:2]),))
                 for s, _ in seqs]
        gate = "yes" if g else "no"
        print("| %s | %s | %s | %s | %s |" % (ex, m, gate, chosen, " | ".join(cells)))
