#!/usr/bin/python3
"""Batch (full-SLAM) reference for one MRCLAM robot: how far a FastSLAM run is from the
best a bearing-only estimator can do with this odometry.

usage: eval/mrclam_batch_reference.py [--estimate-only] SLAM_OUT_DIR ROBOT [DATASET_DIR]

SLAM_OUT_DIR is `monoscope-cli slam --dataset DATASET_DIR --robot ROBOT ... --out SLAM_OUT_DIR`
(best.tum and map.txt are read). DATASET_DIR defaults to ../shared/data/mrclam/MRCLAM_Dataset6.

The objective: poses at every sighting time and every second, 2-D landmarks, and
- odometry factors between consecutive poses: the logged (v, w) held until the next sample,
  0.2 s late, translation x 0.97 and rotation x 0.95 (the ground-truth fits of
  docs/odometry.md), with sigma 0.018 m / sqrt(s) on x and y and 0.0255 rad / sqrt(s) on the
  heading (the odometry's errors over 5 s windows against Vicon: 0.04 m and 0.057 rad);
- bearing factors, sigma 0.02 rad, Huber loss at 3 sigma;
- the first pose held at the run's start.
Printed: the objective (the Huber cost of the whitened residuals, what the solve minimises) at
the FastSLAM estimate, after a trust-region solve started there, and after a solve started from the
ground truth; each with the ATE (rigid alignment) and the median landmark error under that
alignment, as test_slam_mrclam measures them. --estimate-only prints the first line alone (the
objective uses no ground truth). A diagnostic: uses python3-scipy; not a test.
"""
import os
import sys

import numpy as np
import scipy.sparse as sp
from scipy.optimize import least_squares

SIGMA_BEARING = 0.02
SCALE_FOR, SCALE_ROT, DELAY_S = 0.97, 0.95, 0.2
Q_XY, Q_BETA, FLOOR = 0.018, 0.0255, 0.002


def wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


def relative(ax, ay, ah, bx, by, bh):
    c, s = np.cos(ah), np.sin(ah)
    dx, dy = bx - ax, by - ay
    return c * dx + s * dy, -s * dx + c * dy, bh - ah


def main():
    args = [a for a in sys.argv[1:] if a != '--estimate-only']
    if len(args) < 2:
        sys.exit(__doc__)
    out, robot = args[0], int(args[1])
    data = args[2] if len(args) > 2 else os.path.join(
        os.path.dirname(__file__), '..', '..', 'shared', 'data', 'mrclam', 'MRCLAM_Dataset6')
    load = lambda name: np.loadtxt(os.path.join(data, name), comments='#')
    subject = {int(b): int(s) for s, b in load('Barcodes.dat')}
    truth = {int(r[0]): r[1:3] for r in load('Landmark_Groundtruth.dat')}
    odo = load(f'Robot{robot}_Odometry.dat')
    gt = load(f'Robot{robot}_Groundtruth.dat')
    est = np.loadtxt(os.path.join(out, 'best.tum'), comments='#')
    est_map = np.loadtxt(os.path.join(out, 'map.txt'), comments='#', ndmin=2)

    ids = sorted(int(r[0]) for r in est_map)
    index = {i: k for k, i in enumerate(ids)}
    sightings = [(t, subject.get(int(b)), be)
                 for t, b, _, be in load(f'Robot{robot}_Measurement.dat')]
    sightings = [(t, s, be) for t, s, be in sightings
                 if s in index and est[0, 0] <= t <= est[-1, 0]]
    times = np.unique(np.r_[[t for t, _, _ in sightings], np.arange(est[0, 0], est[-1, 0], 1.0)])
    n, m = len(times), len(ids)

    # Odometry integrated (exact for small steps), then sampled at the pose times.
    x, y, h = [0.0], [0.0], [0.0]
    for i in range(len(odo) - 1):
        dt = odo[i + 1, 0] - odo[i, 0]
        v, w = odo[i, 1] * SCALE_FOR, odo[i, 2] * SCALE_ROT
        hm = h[-1] + 0.5 * w * dt
        x.append(x[-1] + v * dt * np.cos(hm))
        y.append(y[-1] + v * dt * np.sin(hm))
        h.append(h[-1] + w * dt)
    ot = odo[:, 0] + DELAY_S
    ox, oy, oh = (np.interp(times, ot, np.array(a)) for a in (x, y, h))
    odx, ody, odh = relative(ox[:-1], oy[:-1], oh[:-1], ox[1:], oy[1:], oh[1:])
    dts = np.diff(times)
    s_xy, s_h = Q_XY * np.sqrt(dts) + FLOOR, Q_BETA * np.sqrt(dts) + FLOOR

    pose_of = np.array([np.searchsorted(times, t) for t, _, _ in sightings])
    lm_of = np.array([index[s] for _, s, _ in sightings])
    bearing = np.array([be for _, _, be in sightings])

    yaw = np.unwrap(2 * np.arctan2(est[:, 6], est[:, 7]))
    est_lm = {int(r[0]): r[1:3] for r in est_map}
    fast = np.r_[np.interp(times, est[:, 0], est[:, 1]), np.interp(times, est[:, 0], est[:, 2]),
                 np.interp(times, est[:, 0], yaw), np.array([est_lm[i] for i in ids]).ravel()]
    gyaw = np.interp(times, gt[:, 0], np.unwrap(gt[:, 3]))
    gyaw += np.round((yaw[0] - gyaw[0]) / (2 * np.pi)) * 2 * np.pi
    ground = np.r_[np.interp(times, gt[:, 0], gt[:, 1]), np.interp(times, gt[:, 0], gt[:, 2]), gyaw,
                   np.array([truth[i] for i in ids]).ravel()]
    anchor = fast[[0, n, 2 * n]]

    def split(p):
        return p[:n], p[n:2 * n], p[2 * n:3 * n], p[3 * n:].reshape(m, 2)

    def residuals(p):
        px, py, ph, lm = split(p)
        dx, dy, dh = relative(px[:-1], py[:-1], ph[:-1], px[1:], py[1:], ph[1:])
        pred = np.arctan2(lm[lm_of, 1] - py[pose_of], lm[lm_of, 0] - px[pose_of]) - ph[pose_of]
        return np.r_[(dx - odx) / s_xy, (dy - ody) / s_xy, wrap(dh - odh) / s_h,
                     wrap(bearing - pred) / SIGMA_BEARING, (p[[0, n, 2 * n]] - anchor) / 1e-3]

    rows = 3 * (n - 1) + len(sightings) + 3
    jac = sp.lil_matrix((rows, 3 * n + 2 * m), dtype=int)
    for k in range(n - 1):
        for q in range(3):
            for c in range(3):
                jac[q * (n - 1) + k, c * n + k] = jac[q * (n - 1) + k, c * n + k + 1] = 1
    for j in range(len(sightings)):
        r = 3 * (n - 1) + j
        for c in range(3):
            jac[r, c * n + pose_of[j]] = 1
        jac[r, 3 * n + 2 * lm_of[j]] = jac[r, 3 * n + 2 * lm_of[j] + 1] = 1
    for q in range(3):
        jac[rows - 3 + q, q * n] = 1

    def huber(r):
        a = np.abs(r)
        return np.where(a <= 3.0, a * a, 6.0 * a - 9.0)

    def report(label, p):
        r = residuals(p)
        no, nb = 3 * (n - 1), len(sightings)
        rb = r[no:no + nb]
        inl = np.abs(rb) <= 3.0
        px, py, _, lm = split(p)
        Q = np.c_[np.interp(times, gt[:, 0], gt[:, 1]), np.interp(times, gt[:, 0], gt[:, 2])]
        P = np.c_[px, py]
        mp, mq = P.mean(0), Q.mean(0)
        U, _, Vt = np.linalg.svd((Q - mq).T @ (P - mp))
        R = U @ np.diag([1, np.sign(np.linalg.det(U @ Vt))]) @ Vt
        t = mq - R @ mp
        ate = np.sqrt((((R @ P.T).T + t - Q) ** 2).sum(1).mean())
        err = [np.linalg.norm(R @ lm[k] + t - truth[i]) for i, k in index.items()]
        rms = np.sqrt(np.mean(rb[inl] ** 2)) * SIGMA_BEARING
        print(f'{label:30s} objective {np.sum(huber(r)):8.0f} '
              f'(odometry {np.sum(huber(r[:no])):7.0f}, bearings {np.sum(huber(rb)):7.0f}; '
              f'bearing rms {rms:.4f} rad over {inl.sum()}, {nb - inl.sum()} beyond 3 sigma)  '
              f'ATE {ate:.3f} m  landmark median {np.median(err):.3f} m')

    print(f'robot {robot}: {n} poses, {m} landmarks, {len(sightings)} bearings')
    report('FastSLAM estimate', fast)
    if '--estimate-only' in sys.argv:
        return
    solve = lambda p0: least_squares(residuals, p0, jac_sparsity=jac, loss='huber', f_scale=3.0,
                                     x_scale='jac', max_nfev=100).x
    report('batch solve from FastSLAM', solve(fast))
    report('ground truth (Vicon)', ground)
    anchor = ground[[0, n, 2 * n]]
    report('batch solve from ground truth', solve(ground))


if __name__ == '__main__':
    main()
