#!/usr/bin/env python3
"""Baseline against VINS-Mono on the same sequences and seeds (docs/vins_mono_peer.md).

Reads a batch folder of scripts/batch.py (runs/SEQ/sS/baseline/{traj,gt}.txt) and a suite folder
of scripts/vins_mono_peer.sh (SEQ_sS/{traj,gt}.txt; finished runs only) and writes a Markdown table: per sequence the
median Sim(3) ATE of each over the seeds both have, for the whole run and for the poses from
--skip seconds after the first ground-truth pose on (both trajectories cut at the same time, so
that the seconds after initialization weigh the same for both). X: no evaluable estimate or ATE
above 10 % of the path (the suite's rule); the median counts X as infinite.

  python3 scripts/peer_compare.py --batch OUT --peer PEER_OUT [--skip 5] [--eval build/evaluation/mdevio_eval]
"""
import argparse, json, math, os, statistics, subprocess, sys, tempfile


def read_tum(path):
    rows = []
    with open(path) as f:
        for line in f:
            p = line.split()
            if len(p) == 8 and not line.startswith('#'):
                rows.append((float(p[0]), line))
    return rows


def path_length(gt_rows):
    pts = [tuple(map(float, l.split()[1:4])) for _, l in gt_rows]
    return sum(math.dist(a, b) for a, b in zip(pts, pts[1:]))


def ate(evaluator, gt, est, t_from, tmp):
    """Sim(3) ATE of est against gt on the poses at or after t_from; None when not evaluable."""
    if not (os.path.exists(gt) and os.path.exists(est)):
        return None
    g = [r for r in read_tum(gt) if r[0] >= t_from]
    e = [r for r in read_tum(est) if r[0] >= t_from]
    if len(e) < 10:
        return None
    gp, ep, jp = (os.path.join(tmp, n) for n in ('gt.txt', 'est.txt', 'eval.json'))
    for path, rows in ((gp, g), (ep, e)):
        with open(path, 'w') as f:
            f.writelines(l if l.endswith('\n') else l + '\n' for _, l in rows)
    r = subprocess.run([evaluator, '--gt', gp, '--est', ep, '--align', 'sim3', '--json', jp],
                       capture_output=True, text=True)
    if r.returncode != 0:
        return None
    v = json.load(open(jp))['ate_translation_m']['rmse']
    return v if v <= 0.1 * path_length(g) else None  # above 10 % of the path: X


def med(vals):
    return statistics.median([math.inf if v is None else v for v in vals]) if vals else None


def fmt(v):
    return 'X' if v is None or math.isinf(v) else f'{v:.4f}'


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--batch', required=True, help='scripts/batch.py output folder')
    ap.add_argument('--peer', required=True, help='scripts/vins_mono_peer.sh suite folder')
    ap.add_argument('--skip', type=float, default=5.0, help='seconds left out at the start')
    ap.add_argument('--eval', default='build/evaluation/mdevio_eval')
    ap.add_argument('--sequences', default=None, help='space-separated; default: all in both')
    a = ap.parse_args()
    runs = os.path.join(a.batch, 'runs')
    seqs = a.sequences.split() if a.sequences else sorted(os.listdir(runs))
    print(f'| sequence | seeds | baseline, whole run (m) | VINS-Mono, whole run (m) | '
          f'baseline, from {a.skip:g} s (m) | VINS-Mono, from {a.skip:g} s (m) | per seed, whole run: baseline / VINS-Mono |')
    print('|---|---|---|---|---|---|---|')
    with tempfile.TemporaryDirectory() as tmp:
        for seq in seqs:
            seeds = []
            for d in sorted(os.listdir(os.path.join(runs, seq))):
                s = int(d[1:])
                v = os.path.join(a.peer, f'{seq}_s{s}')
                # Finished runs only: eval.json, or the "done" marker of a failed run.
                if os.path.exists(os.path.join(v, 'eval.json')) or os.path.exists(os.path.join(v, 'done')):
                    seeds.append(s)
            if not seeds:
                continue
            cols = {k: [] for k in ('bw', 'vw', 'bs', 'vs')}
            for s in seeds:
                b = os.path.join(runs, seq, f's{s}', 'baseline')
                v = os.path.join(a.peer, f'{seq}_s{s}')
                gt = read_tum(os.path.join(b, 'gt.txt'))
                t0 = gt[0][0] if gt else 0.0
                cols['bw'].append(ate(a.eval, os.path.join(b, 'gt.txt'), os.path.join(b, 'traj.txt'), -1e18, tmp))
                cols['vw'].append(ate(a.eval, os.path.join(v, 'gt.txt'), os.path.join(v, 'traj.txt'), -1e18, tmp))
                cols['bs'].append(ate(a.eval, os.path.join(b, 'gt.txt'), os.path.join(b, 'traj.txt'), t0 + a.skip, tmp))
                cols['vs'].append(ate(a.eval, os.path.join(v, 'gt.txt'), os.path.join(v, 'traj.txt'), t0 + a.skip, tmp))
            per_seed = ', '.join(f'{s}: {fmt(x)} / {fmt(y)}' for s, x, y in zip(seeds, cols['bw'], cols['vw']))
            print(f"| {seq} | {len(seeds)} | {fmt(med(cols['bw']))} | {fmt(med(cols['vw']))} | "
                  f"{fmt(med(cols['bs']))} | {fmt(med(cols['vs']))} | {per_seed} |")
            sys.stdout.flush()


if __name__ == '__main__':
    main()
