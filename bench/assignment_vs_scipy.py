#!/usr/bin/python3
"""Assignment solver vs scipy.optimize.linear_sum_assignment, in one run, on the same matrices.

Usage: /usr/bin/python3 bench/assignment_vs_scipy.py [BUILD_DIR]   (default: build)

The matrices come from bench_assignment --write-matrices (our deterministic Rng). For each
matrix, scipy (timed here) and ours (the C++ benchmark binary) alternate ROUNDS times; each
side's time is its best CPU time per call over batches of ~20 ms (thread CPU time in Python,
Google Benchmark's cpu_time in C++), so the load of other processes on a shared machine does
not decide the ratio. The table gives both, the ratio scipy / ours (> 1: ours is faster) and
checks that both found the same optimal total cost.
Run it on an otherwise idle machine: the ratio is what counts, the absolute times drift.
"""
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
from scipy.optimize import linear_sum_assignment

CASES = [("dense", 100, "BM_Dense/100"), ("dense", 300, "BM_Dense/300"),
         ("dense", 500, "BM_Dense/500"), ("dense", 1000, "BM_Dense/1000"),
         ("gated", 300, "BM_Gated/300")]
ROUNDS = 3  # scipy and ours alternate this many times per matrix; the best of each is kept
BATCH_S = 0.02  # one timed batch: this much work, then divided by its number of calls


def time_scipy(c, budget_s=0.4):
    """Best CPU time per call over batches of ~BATCH_S (thread CPU time: others' load and
    preemption do not count, as for the C++ side's cpu_time)."""
    r, k = linear_sum_assignment(c)  # warm-up, and the reference cost
    cost = float(c[r, k].sum())
    t0 = time.thread_time()
    linear_sum_assignment(c)
    per = max(time.thread_time() - t0, 1e-6)
    calls = max(1, int(BATCH_S / per))
    best = float("inf")
    deadline = time.perf_counter() + budget_s
    batches = 0
    while batches < 3 or (time.perf_counter() < deadline and batches < 100):
        t0 = time.thread_time()
        for _ in range(calls):
            linear_sum_assignment(c)
        best = min(best, (time.thread_time() - t0) / calls)
        batches += 1
    return best * 1e3, cost


def time_ours(exe, name):
    """Best CPU time per call over Google Benchmark repetitions of ~BATCH_S each."""
    out = subprocess.run([exe, "--benchmark_filter=^%s$" % name, "--benchmark_format=json",
                          "--benchmark_min_time=%g" % BATCH_S, "--benchmark_repetitions=20"],
                         check=True, capture_output=True, text=True).stdout
    best, cost, comps = float("inf"), None, 0
    for b in json.loads(out)["benchmarks"]:
        if b.get("run_type") == "aggregate":
            continue
        ms = b["cpu_time"] * {"ms": 1.0, "us": 1e-3, "ns": 1e-6, "s": 1e3}[b["time_unit"]]
        best = min(best, ms)
        cost, comps = b["total_cost"], int(b.get("components", 0))
    return best, cost, comps


def main():
    build = sys.argv[1] if len(sys.argv) > 1 else "build"
    exe = os.path.join(build, "bench", "bench_assignment")
    if not os.path.exists(exe):
        sys.exit("%s not found: build the benchmarks first (cmake --build %s -j2)" % (exe, build))
    rows = []
    with tempfile.TemporaryDirectory() as d:
        subprocess.run([exe, "--write-matrices", d], check=True)
        for kind, n, name in CASES:
            c = np.fromfile(os.path.join(d, "%s_%d.f64" % (kind, n)), dtype=np.float64).reshape(n, n)
            s_best = o_best = float("inf")
            for _ in range(ROUNDS):
                s_ms, s_cost = time_scipy(c)
                o_ms, o_cost, comps = time_ours(exe, name)
                s_best, o_best = min(s_best, s_ms), min(o_best, o_ms)
            rows.append(("%s %dx%d" % (kind, n, n), o_best, s_best, comps, o_cost, s_cost))
    print("%-16s %10s %11s %11s %11s  %s" % ("matrix", "ours [ms]", "scipy [ms]", "scipy/ours",
                                            "components", "same optimal cost"))
    worst = None
    for label, o_ms, s_ms, comps, o_cost, s_cost in rows:
        ratio = s_ms / o_ms
        worst = ratio if worst is None else min(worst, ratio)
        same = abs(o_cost - s_cost) <= 1e-9 * max(1.0, abs(s_cost))
        print("%-16s %10.3f %11.3f %11.2f %11d  %s" % (label, o_ms, s_ms, ratio, comps,
              "yes" if same else "NO (%.12g vs %.12g)" % (o_cost, s_cost)))
    print("slowest ratio scipy/ours: %.2f (goal: >= 1 at every size); CPU ms per call, best "
          "batch of %d alternating rounds" % (worst, ROUNDS))


if __name__ == "__main__":
    main()
