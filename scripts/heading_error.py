#!/usr/bin/env python3
"""Heading error of a run, split into turns and straights.

  /usr/bin/python3 scripts/heading_error.py RUN_DIR... [--build build] [--turn-rate 0.3]
                                             [--plot OUT.png] [--labels "a b ..."]

RUN_DIR holds traj.txt and gt.txt (TUM), as batch.py's run folders do. The estimate is
Sim(3)-aligned to the ground truth over the whole run (mdevio_eval --save-aligned); the heading
error is the yaw (about the world z axis, gravity up) of R_est R_gt^T. A turn is where the ground
truth's direction of travel turns faster than --turn-rate rad/s; the script prints the change of
the heading error across every turn (2 s before it to 3 s after) and across the straights
between them, and the sums of their magnitudes. Why: on a ground robot a Sim(3)-aligned ATE is
mostly heading error times the distance driven since, and where the heading error comes from
(turns or straights) says which part of the estimator to look at (docs/RESULTS.md).
--plot draws every run's heading error over time (turns shaded) into one figure.
"""
import argparse, os, subprocess, sys, tempfile

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def rotations(q):  # TUM's qx qy qz qw -> (N, 3, 3)
    x, y, z, w = q.T
    return np.stack([np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
                     np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
                     np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1)], -2)


def main():
    p = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    p.add_argument('runs', nargs='+')
    p.add_argument('--build', default=os.path.join(ROOT, 'build'))
    p.add_argument('--turn-rate', type=float, default=0.3, help='rad/s (default 0.3)')
    p.add_argument('--plot', help='PNG: the heading error of every run over time')
    p.add_argument('--labels', help='legend labels, one per run, space-separated')
    a = p.parse_args()
    labels = a.labels.split() if a.labels else a.runs
    if len(labels) != len(a.runs):
        sys.exit(f'heading_error.py: --labels gives {len(labels)} labels for {len(a.runs)} runs')
    ev = os.path.join(a.build, 'evaluation/mdevio_eval')
    if not os.access(ev, os.X_OK):
        sys.exit(f'heading_error.py: {ev} not found (build first, or give --build)')
    curves = []  # (t, heading error relative to the start, turns) per run, for --plot
    with tempfile.TemporaryDirectory() as tmp:
        for d in a.runs:
            est, gt = os.path.join(tmp, 'est.txt'), os.path.join(tmp, 'gt.txt')
            for f in ('traj.txt', 'gt.txt'):
                if not os.path.exists(os.path.join(d, f)):
                    sys.exit(f'heading_error.py: {d}: no {f}')
            subprocess.run([ev, '--gt', os.path.join(d, 'gt.txt'), '--est', os.path.join(d, 'traj.txt'),
                            '--save-aligned', est, '--save-gt', gt], stdout=subprocess.DEVNULL, check=True)
            A, G = np.loadtxt(est, ndmin=2), np.loadtxt(gt, ndmin=2)
            if len(A) < 10:
                sys.exit(f'heading_error.py: {d}: fewer than 10 associated poses')
            t = A[:, 0] - A[0, 0]
            E = rotations(A[:, 4:8]) @ np.transpose(rotations(G[:, 4:8]), (0, 2, 1))
            err = np.degrees(np.unwrap(np.arctan2(E[:, 1, 0], E[:, 0, 0])))
            v = np.gradient(G[:, 1:3], t, axis=0)
            rate = np.abs(np.gradient(np.unwrap(np.arctan2(v[:, 1], v[:, 0])), t))
            rate = np.convolve(rate, np.ones(5) / 5, 'same')
            idx = np.where(rate > a.turn_rate)[0]
            turns = [(t[s[0]], t[s[-1]]) for s in np.split(idx, np.where(np.diff(idx) > 5)[0] + 1)
                     if len(s) > 3]
            at = lambda x: err[np.argmin(np.abs(t - x))]
            across = [at(b + 3) - at(a0 - 2) for a0, b in turns]
            edges = [0.0] + [x for a0, b in turns for x in (a0 - 2, b + 3)] + [t[-1]]
            between = [at(edges[2 * i + 1]) - at(edges[2 * i]) for i in range(len(turns) + 1)]
            curves.append((t, err - err[0], turns))
            print(f'{d}: {len(turns)} turns (at ' + ', '.join(f'{a0:.0f}' for a0, _ in turns) +
                  ' s); heading error change, deg: across turns ' +
                  ' '.join(f'{x:+.2f}' for x in across) + f' (sum of magnitudes {np.sum(np.abs(across)):.2f}),'
                  ' straights ' + ' '.join(f'{x:+.2f}' for x in between) +
                  f' (sum {np.sum(np.abs(between)):.2f})')
    if a.plot:
        import matplotlib
        matplotlib.use('Agg')
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(9, 3.2))
        for a0, b in curves[0][2]:
            ax.axvspan(a0, b, color='0.85', lw=0)
        for (t, e, _), label in zip(curves, labels):
            ax.plot(t, e, lw=1.2, label=label)
        ax.set_xlabel('time (s)')
        ax.set_ylabel('heading error (deg)')
        ax.set_title('heading error after Sim(3) alignment (turns shaded), relative to the start')
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(a.plot, dpi=110)
        print(f'plot: {a.plot}')


if __name__ == '__main__':
    main()
