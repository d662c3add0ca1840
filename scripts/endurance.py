#!/usr/bin/python3
"""Endurance check of mdevio_vio (docs/reliability.md): a long simulated run, then the resident
memory and the per-frame time over the run from its timing file, with a plot.

  /usr/bin/python3 scripts/endurance.py --vio build/examples/vio/mdevio_vio --out out/endurance
      [--preset long_ground_10hz] [--duration 1200] [--seed 1] [--max-growth-mb 5]
  /usr/bin/python3 scripts/endurance.py --timing out/endurance/timing.txt --out out/endurance

Memory must stop growing once the window is full: the check fits a line to the resident set
size over the second half of the run and fails when it grows by more than --max-growth-mb over
that half. The per-frame time (frontend + backend, wall clock) is reported per tenth of the run
and plotted; it is not a pass/fail criterion (the machine's load moves it)."""
import argparse
import os
import subprocess
import sys
import time

import numpy as np


def run(args):
    os.makedirs(args.out, exist_ok=True)
    timing = os.path.join(args.out, 'timing.txt')
    cmd = [args.vio, '--sim', args.preset, '--seed', str(args.seed), '--duration',
           str(args.duration), '--config', args.config, '--out', os.path.join(args.out, 'traj.txt'),
           '--gt-out', os.path.join(args.out, 'gt.txt'), '--timing', timing,
           '--progress', str(max(5.0, args.duration / 20))]
    print('endurance: ' + ' '.join(cmd), flush=True)
    t0 = time.time()
    with open(os.path.join(args.out, 'vio.log'), 'w') as log:
        p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        for line in p.stdout:
            log.write(line)
            if line.startswith('[') or line.startswith('summary') or 'error' in line:
                print('  ' + line.rstrip(), flush=True)
        rc = p.wait()
    print(f'endurance: mdevio_vio exit {rc} after {time.time() - t0:.0f} s wall', flush=True)
    if rc != 0:
        sys.exit(f'endurance: mdevio_vio failed (exit {rc}), see {args.out}/vio.log')
    return timing


def analyse(timing, out, max_growth_mb):
    a = np.loadtxt(timing, comments='#', ndmin=2)
    if a.shape[1] < 21:
        sys.exit(f'{timing}: no rss_mb column (an older mdevio_vio?)')
    t = (a[:, 0] - a[0, 0]) * 1e-9
    frame_ms = a[:, 1] + a[:, 4]  # frontend + backend
    rss = a[:, 20]
    half = t >= t[-1] / 2
    slope = np.polyfit(t[half], rss[half], 1)[0]  # MB per s
    growth = slope * (t[-1] - t[half][0])
    tenths = np.array_split(np.arange(len(t)), 10)
    med = [float(np.median(frame_ms[i])) for i in tenths]
    print(f'endurance: {len(t)} frames over {t[-1]:.0f} s')
    print(f'  resident memory: {rss[0]:.1f} MB at the start, {np.max(rss):.1f} MB peak, '
          f'{rss[-1]:.1f} MB at the end; second half: {slope * 60:+.3f} MB/min '
          f'({growth:+.2f} MB over {t[-1] - t[half][0]:.0f} s, bound {max_growth_mb} MB)')
    print('  frame time (frontend + backend) median per tenth of the run, ms: ' +
          ' '.join(f'{m:.1f}' for m in med) + f'; last / first tenth {med[-1] / med[0]:.2f}')
    try:
        import matplotlib
        matplotlib.use('Agg')
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
        ax[0].plot(t / 60, rss, lw=1)
        ax[0].set_ylabel('resident memory, MB')
        ax[0].grid(alpha=0.3)
        k = max(1, len(t) // 200)
        ax[1].plot(t / 60, frame_ms, lw=0.3, alpha=0.35, label='per frame')
        rm = np.array([np.median(frame_ms[max(0, i - 50):i + 50]) for i in range(0, len(t), k)])
        ax[1].plot(t[::k] / 60, rm, lw=1.5, label='running median (100 frames)')
        ax[1].set_ylim(0, np.percentile(frame_ms, 99.5) * 1.1)
        ax[1].set_ylabel('frontend + backend, ms')
        ax[1].set_xlabel('sequence time, min')
        ax[1].legend(loc='upper right')
        ax[1].grid(alpha=0.3)
        fig.suptitle(f'mdevio_vio endurance: {t[-1] / 60:.0f} min simulated')
        fig.tight_layout()
        png = os.path.join(out, 'endurance.png')
        fig.savefig(png, dpi=110)
        print(f'  plot: {png}')
    except ImportError:
        print('  (no matplotlib: no plot)')
    if growth > max_growth_mb:
        sys.exit(f'endurance: memory still grows in the second half ({growth:+.2f} MB > '
                 f'{max_growth_mb} MB)')
    print('endurance: memory stops growing: OK')


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument('--vio', help='mdevio_vio binary (runs the sequence)')
    p.add_argument('--timing', help='analyse an existing timing file instead')
    p.add_argument('--out', required=True)
    p.add_argument('--preset', default='long_ground_10hz')
    p.add_argument('--duration', type=float, default=1200.0)
    p.add_argument('--seed', type=int, default=1)
    p.add_argument('--config', default=os.path.join(here, '..', 'config', 'sim_default.yaml'))
    p.add_argument('--max-growth-mb', type=float, default=5.0)
    args = p.parse_args()
    if not args.vio and not args.timing:
        p.error('give --vio (run) or --timing (analyse)')
    timing = args.timing or run(args)
    os.makedirs(args.out, exist_ok=True)
    analyse(timing, args.out, args.max_growth_mb)


if __name__ == '__main__':
    main()
