#!/usr/bin/env python3
"""Tables and plots of a scripts/batch.py folder: OUT/report.md (+ OUT/plots/*.png).

  scripts/batch_report.py OUT [--baseline baseline] [--no-plots] [--plot-seed 1]

The tables come from OUT/results.csv alone (standard library): per sequence and case the median
Sim(3) ATE over seeds (X counts as infinite; a cell whose median is X shows X), the change
against the baseline in %, the number of runs and of X; the average over the sequences where
no case diverged (the paper's rule); the scale error at initialization and at the end; the
re-initializations; and per case the timing (per stage median and 95th percentile, real-time
factor, depth worker). The plots (python3-matplotlib and numpy, Debian's) read the run folders:
top view of every case's trajectory against the ground truth, ATE over time, and tracked
features and depth priors per frame, for one seed.
"""
import argparse, csv, math, os, statistics, sys
from collections import defaultdict

GATE_ORDER = ['gate', 'papergate', 'nogate']  # batch.py's third case field, in table order


def num(x):
    try:
        return float(x)
    except (TypeError, ValueError):
        return math.nan


def median(vals):
    vals = [v for v in vals if not math.isnan(v)]
    return statistics.median(vals) if vals else math.nan


def case_name(r):
    if r['variant'] == 'baseline':
        return 'baseline'
    c = f"{r['variant']}:{r['network']}"
    return c + ('' if r['gate'] == 'gate' else ':' + r['gate'])


def load(out):
    path = os.path.join(out, 'results.csv')
    if not os.path.exists(path):
        sys.exit(f'batch_report.py: {path} not found (scripts/batch.py merge {out})')
    with open(path, newline='') as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit(f'batch_report.py: {path} has no runs')
    return rows


def fmt(v, spec='.4f'):
    if math.isinf(v):
        return 'X'
    return '-' if math.isnan(v) else format(v, spec)


def tables(rows, baseline):
    suite = ['rich_handheld', 'lowtex_corridor', 'ground_street', 'fast_stairwell',
             'long_ground_10hz', 'blank_walls', 'gentle_start', 'dim_fast_blur', 'euroc_mav']
    seqs = sorted(dict.fromkeys(r['sequence'] for r in rows),
                  key=lambda s: (suite.index(s) if s in suite else len(suite), s))
    # The paper's order: the baseline, then per network the variants in Table 2's order.
    variants = ['baseline', 'mdi', 'dr_mdi', 'orc_mdi', 'dr_orc_mdi', 'inverse_dift', 'metric_dift']
    nets = ['none', 'sim_stable', 'sim_flicker']
    order = {}
    for r in rows:
        order.setdefault(case_name(r), (
            case_name(r) != baseline,
            nets.index(r['network']) if r['network'] in nets else len(nets), r['network'],
            GATE_ORDER.index(r['gate']) if r['gate'] in GATE_ORDER else len(GATE_ORDER),
            variants.index(r['variant']) if r['variant'] in variants else len(variants)))
    cases = sorted(order, key=lambda c: order[c])
    cell = defaultdict(list)
    for r in rows:
        cell[(case_name(r), r['sequence'])].append(r)

    def run_values(runs):  # a diverged run counts as infinite
        return [math.inf if r['diverged'] == '1' or r['status'] != 'ok' else num(r['ate_sim3_m'])
                for r in runs]

    def ate(c, s):
        runs = cell.get((c, s), [])
        vals = run_values(runs)
        return (statistics.median(vals) if vals else math.nan), len(runs), \
            sum(1 for v in vals if math.isinf(v))

    # The paper's averages leave out sequences where any case diverged.
    clean = [s for s in seqs if all(not math.isinf(ate(c, s)[0]) and not math.isnan(ate(c, s)[0])
                                    for c in cases)]
    lines = []
    seeds = sorted({int(r['seed']) for r in rows})
    lines.append(f'## ATE RMSE (m, Sim(3)), median over seeds {", ".join(map(str, seeds))}\n')
    lines.append('Per cell: median, in brackets the change against the baseline (negative: '
                 'better), then runs / X. X: a divergence (no estimate, an error, or ATE above '
                 f'10 % of the path). Average: over {", ".join(clean) or "no sequence"} '
                 '(sequences where no case diverged).\n')
    lines.append('| case | ' + ' | '.join(seqs) + ' | average | change |')
    lines.append('|---' * (len(seqs) + 3) + '|')
    base_avg = None
    for c in cases:
        cells = []
        for s in seqs:
            m, n, x = ate(c, s)
            b = ate(baseline, s)[0]
            change = '' if c == baseline or math.isnan(m) or math.isinf(m) or math.isinf(b) \
                or math.isnan(b) else f' ({100 * (m / b - 1):+.0f}%)'
            cells.append(f'{fmt(m)}{change} <sub>{n}/{x}</sub>' if n else '-')
        avg = statistics.mean(ate(c, s)[0] for s in clean) if clean else math.nan
        if c == baseline:
            base_avg = avg
        ch = '' if c == baseline or base_avg is None or math.isnan(avg) or not base_avg \
            else f'{100 * (avg / base_avg - 1):+.1f}%'
        lines.append(f'| {c} | ' + ' | '.join(cells) + f' | {fmt(avg)} | {ch} |')

    # The same seeds paired: run-to-run spread is large (one changed feature track changes the
    # whole trajectory), and pairing a case's run with the baseline's on the same sequence and
    # seed removes the part the sequence itself causes.
    def paired(c, s):
        base = {r['seed']: v for r, v in zip(cell.get((baseline, s), []),
                                              run_values(cell.get((baseline, s), [])))}
        ratios = [v / base[r['seed']] for r, v in zip(cell.get((c, s), []),
                                                      run_values(cell.get((c, s), [])))
                  if r['seed'] in base and math.isfinite(base[r['seed']]) and base[r['seed']] > 0]
        if not ratios:
            return '-'
        better = sum(1 for q in ratios if q < 1.0)
        pct = lambda q: 'X' if math.isinf(q) else f'{100 * (q - 1):+.0f}%'
        return (f'{pct(statistics.median(ratios))} [{pct(min(ratios))}, {pct(max(ratios))}] '
                f'{better}/{len(ratios)}')

    lines.append('\n## Change against the baseline, seed by seed\n')
    lines.append('Per cell: the median over seeds of ATE(case) / ATE(baseline) - 1 on the same '
                 'sequence and seed, [smallest, largest], then the seeds where the case was '
                 'better / the seeds compared (X: the case diverged where the baseline did not).\n')
    lines.append('| case | ' + ' | '.join(seqs) + ' |')
    lines.append('|---' * (len(seqs) + 1) + '|')
    for c in cases:
        if c != baseline:
            lines.append(f'| {c} | ' + ' | '.join(paired(c, s) for s in seqs) + ' |')

    def per_cell_table(title, key, spec, note):
        lines.append(f'\n## {title}\n')
        lines.append(note + '\n')
        lines.append('| case | ' + ' | '.join(seqs) + ' |')
        lines.append('|---' * (len(seqs) + 1) + '|')
        for c in cases:
            out = []
            for s in seqs:
                runs = [r for r in cell.get((c, s), []) if r['status'] == 'ok']
                out.append(key(runs, spec) if runs else '-')
            lines.append(f'| {c} | ' + ' | '.join(out) + ' |')

    per_cell_table(
        'Scale error at initialization / at the end (%)',
        lambda runs, spec: (fmt(100 * median([num(r['scale_err_init']) for r in runs]), spec) +
                            ' / ' + fmt(100 * median([num(r['scale_err_end']) for r in runs]), spec)),
        '+.1f', 'Median over seeds of s - 1, s the Sim(3) scale that aligns the first (last) 3 s '
        'of the estimate with the ground truth; the whole-run Sim(3) scale is in results.csv.')
    per_cell_table(
        'Re-initializations and first pose',
        lambda runs, spec: (str(sum(int(num(r['reinitializations']) or 0) for r in runs
                                    if not math.isnan(num(r['reinitializations'])))) + ' / ' +
                            fmt(median([num(r['first_pose_s']) for r in runs]), spec) + ' s'),
        '.2f', 'Sum over seeds of the re-initializations / median time of the first pose after '
        'the first frame.')

    lines.append('\n## Timing per case (median over all its runs)\n')
    lines.append('Per frame, ms: each run\'s median and 95th percentile, then the median over '
                 'runs. Real-time factor: frontend + backend CPU over the sequence duration (one '
                 'thread; below 1 is faster than real time). Worker: the depth provider\'s '
                 'compute per map (maps from files: reading them; not a network\'s inference), '
                 'maps dropped by the queue, share of frames with a usable map.\n')
    lines.append('| case | runs | frontend median / p95 | backend median / p95 | real-time factor '
                 '| worker mean / p95 | dropped | usable maps | r_D / r_O per frame |')
    lines.append('|---' * 9 + '|')
    for c in cases:
        runs = [r for s in seqs for r in cell.get((c, s), []) if r['status'] == 'ok']
        if not runs:
            continue
        m = lambda k: median([num(r[k]) for r in runs])
        lines.append(
            f"| {c} | {len(runs)} | {fmt(m('frontend_ms_median'), '.1f')} / "
            f"{fmt(m('frontend_ms_p95'), '.1f')} | {fmt(m('backend_ms_median'), '.1f')} / "
            f"{fmt(m('backend_ms_p95'), '.1f')} | {fmt(m('realtime_factor'), '.2f')} | "
            f"{fmt(m('worker_ms_mean'), '.1f')} / {fmt(m('worker_ms_p95'), '.1f')} | "
            f"{fmt(m('worker_dropped'), '.0f')} | {fmt(m('usable_map_share'), '.2f')} | "
            f"{fmt(m('depth_priors_per_frame'), '.1f')} / {fmt(m('ordinal_priors_per_frame'), '.1f')} |")
    return '\n'.join(lines) + '\n', seqs, cases


def plots(out, rows, seqs, cases, seed):
    try:
        import numpy as np
        import matplotlib
        matplotlib.use('Agg')
        import matplotlib.pyplot as plt
    except ImportError as e:
        print(f'batch_report.py: no plots ({e}); Debian: apt-get install python3-matplotlib',
              file=sys.stderr)
        return []

    def tum(path):
        a = np.loadtxt(path, comments='#', ndmin=2)
        return a if a.size else None

    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    from plot_trajectory import associate, umeyama  # the trajectory plot's alignment

    def aligned(gt, est):
        g_idx, e_idx = associate(gt[:, 0], est[:, 0], 0.01)
        if len(e_idx) < 3:
            return None
        g, e = gt[g_idx, 1:4], est[e_idx, 1:4]
        s, R, t = umeyama(e, g, with_scale=True)  # Sim(3): g ~ s R e + t
        return est[e_idx, 0], (s * (R @ e.T)).T + t, g

    made = []
    os.makedirs(os.path.join(out, 'plots'), exist_ok=True)
    for s in seqs:
        runs = {case_name(r): r for r in rows
                if r['sequence'] == s and int(r['seed']) == seed and r['status'] == 'ok'}
        if not runs:
            continue
        fig, ax = plt.subplots(1, 3, figsize=(18, 5.5))
        gt_drawn = False
        for ci, c in enumerate(cases):
            r = runs.get(c)
            if not r:
                continue
            col = f'C{ci % 10}'  # one colour per case in all three panels
            d = os.path.join(out, r['run_dir'])
            try:
                gt, est = tum(os.path.join(d, 'gt.txt')), tum(os.path.join(d, 'traj.txt'))
                timing = np.loadtxt(os.path.join(d, 'timing.txt'), comments='#', ndmin=2)
            except (OSError, ValueError):
                continue
            if gt is None or est is None:
                continue
            al = aligned(gt, est)
            if al is None:
                continue
            t, p, g = al
            if not gt_drawn:
                ax[0].plot(gt[:, 1], gt[:, 2], 'k-', lw=2.5, alpha=0.35, label='ground truth')
                gt_drawn = True
            lw = 1.6 if c == 'baseline' else 1.0
            ax[0].plot(p[:, 0], p[:, 1], lw=lw, color=col, label=c)
            ax[1].plot(t - gt[0, 0], np.linalg.norm(p - g, axis=1), lw=lw, color=col, label=c)
            tracked = timing[:, 7] == 1
            tt = (timing[:, 0] - timing[0, 0]) * 1e-9
            if c == 'baseline':
                ax[2].plot(tt[tracked], timing[tracked, 5], 'k-', lw=1, label='tracked features')
            elif timing.shape[1] > 11:
                ax[2].plot(tt[tracked], timing[tracked, 11], lw=0.8, color=col, label=f'r_D {c}')
        ax[0].set_title(f'{s}, seed {seed}: top view (Sim(3)-aligned)')
        ax[0].set_xlabel('x (m)'), ax[0].set_ylabel('y (m)'), ax[0].axis('equal')
        ax[1].set_title('position error over time'), ax[1].set_xlabel('t (s)')
        ax[1].set_ylabel('|p - p_gt| (m)')
        ax[2].set_title('tracked features and depth priors per frame'), ax[2].set_xlabel('t (s)')
        for a in ax:
            a.grid(alpha=0.3)
            a.legend(fontsize=7)
        fig.tight_layout()
        name = os.path.join('plots', f'{s}_s{seed}.png')
        fig.savefig(os.path.join(out, name), dpi=75)
        plt.close(fig)
        made.append((s, name))
    return made


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('out')
    ap.add_argument('--baseline', default='baseline', help='the case the changes are against')
    ap.add_argument('--no-plots', action='store_true')
    ap.add_argument('--plot-seed', type=int, default=None, help='default: the smallest seed')
    args = ap.parse_args()
    rows = load(args.out)
    text, seqs, cases = tables(rows, args.baseline)
    seed = args.plot_seed if args.plot_seed is not None else min(int(r['seed']) for r in rows)
    made = [] if args.no_plots else plots(args.out, rows, seqs, cases, seed)
    report = ['# Batch report', '', f'From `{os.path.join(args.out, "results.csv")}` '
              f'({len(rows)} runs).', '', text]
    if made:
        report.append(f'## Plots (seed {seed})\n')
        report += [f'### {s}\n\n![{s}]({name})\n' for s, name in made]
    with open(os.path.join(args.out, 'report.md'), 'w') as f:
        f.write('\n'.join(report))
    print(text)
    print(f'batch_report.py: wrote {os.path.join(args.out, "report.md")}'
          + (f' and {len(made)} plots' if made else ''), file=sys.stderr)


if __name__ == '__main__':
    main()
