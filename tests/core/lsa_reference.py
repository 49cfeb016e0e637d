"""Reference solutions for test_assignment: scipy.optimize.linear_sum_assignment.

Usage: /usr/bin/python3 lsa_reference.py IN OUT
IN holds matrices, each as a line "rows cols" followed by rows lines of numbers ("inf" =
forbidden). For each, OUT gets one line "matched total_cost".

scipy rejects infeasible matrices, so +inf is replaced by a big constant M larger than any
difference of finite totals: scipy then maximises the number of allowed pairs first and minimises
their cost second (the semantics of monoscope::solveAssignment with no unmatched costs);
pairs on M are dropped afterwards.
"""
import sys

import numpy as np
from scipy.optimize import linear_sum_assignment


def main():
    src, dst = sys.argv[1], sys.argv[2]
    out = []
    with open(src) as f:
        tokens = f.read().split()
    pos = 0
    while pos < len(tokens):
        n, m = int(tokens[pos]), int(tokens[pos + 1])
        pos += 2
        c = np.array([float(t) for t in tokens[pos:pos + n * m]], dtype=float).reshape(n, m)
        pos += n * m
        finite = np.isfinite(c)
        # Any matching's finite part lies in [-k*a, k*a], a = max |c|, k = min(n, m).
        a = float(np.abs(c[finite]).max()) if finite.any() else 0.0
        big = 4.0 * (a * min(n, m) + 1.0)
        work = np.where(finite, c, big)
        r, k = linear_sum_assignment(work)
        keep = finite[r, k]
        out.append("%d %.17g" % (int(keep.sum()), float(c[r[keep], k[keep]].sum())))
    with open(dst, "w") as f:
        f.write("\n".join(out) + "\n")


if __name__ == "__main__":
    main()
