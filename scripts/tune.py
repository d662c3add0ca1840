#!/usr/bin/python3
"""Tune the depth-prior weights with NLopt (BOBYQA or COBYLA) on training sequences, then report
the result on held-out sequences and seeds against the paper's defaults.

  /usr/bin/python3 scripts/tune.py OUT [--variant dr_orc_mdi] [--network sim_stable]
      [--train "lowtex_corridor ground_street"] [--train-seeds 1-2]
      [--test "rich_handheld blank_walls"] [--test-seeds 3-5]
      [--params w_D,w_O,gamma,sigma2_thresh,tau] [--max-evals 30] [--algorithm bobyqa] [-j 2]
      [--duration S]

Objective: the mean over the training sequences of log(median ATE of the variant / median ATE
of the baseline), medians over the training seeds (a divergence counts as 10x the baseline).
The log ratio puts a 2 cm corridor and a 50 cm street on one footing. The search runs in the
log of every parameter, inside the bounds below, from the paper's values. Every evaluation is
one scripts/batch.py batch in OUT/evals/<point>/ (parallel over -j, resumable: NLopt's
derivative-free methods are deterministic, so a resumed tuning walks the same points and finds
them done). Presets are rendered once into OUT/_render/ and kept until the end. Results:
OUT/evaluations.csv (every point and its objective) and OUT/tuning.md (best point; train and
test tables: baseline, paper defaults, tuned). Needs Debian's python3-nlopt.
"""
import argparse, csv, hashlib, math, os, statistics, subprocess, sys

try:
    import nlopt
except ImportError:
    sys.exit('tune.py: needs NLopt for Python: apt-get install python3-nlopt (run with '
             '/usr/bin/python3, Debian\'s interpreter)')

HERE = os.path.dirname(os.path.abspath(__file__))
# name -> (configuration key, lower, upper, the paper's value (or the project default), symbol)
PARAMS = {
    'w_D': ('depth_weight', 10.0, 3000.0, 300.0, 'w_D'),
    'w_O': ('ordinal_weight', 1.0, 100.0, 10.0, 'w_O'),
    'gamma': ('gate_gamma', 1e3, 1e5, 1e4, 'gamma'),
    'sigma2_thresh': ('sigma2_thresh', 1e-5, 1e-2, 4e-4, 'sigma2_thresh'),
    'tau': ('mdi_tau', 0.5, 10.0, 3.0, 'tau (MDI, px)'),
}
DIVERGED_RATIO = 10.0


def batch(out, args, sequences, seeds, cases, sets):
    cmd = [sys.executable, os.path.join(HERE, 'batch.py'), 'run', out, '--sequences', sequences,
           '--seeds', seeds, '--cases', cases, '-j', str(args.jobs), '--duration',
           str(args.duration), '--keep-renders', '--render-dir', os.path.join(args.out, '_render')]
    if args.build:
        cmd += ['--build', args.build]
    if args.config:
        cmd += ['--config', args.config]
    for kv in sets:
        cmd += ['--set', kv]
    log = open(os.path.join(out + '.log'), 'a')
    rc = subprocess.call(cmd, stdout=log, stderr=log)
    if rc != 0:
        print(f'tune.py: batch {out} had failed runs (see {out}.log); they count as divergences',
              file=sys.stderr)
    with open(os.path.join(out, 'results.csv'), newline='') as f:
        return list(csv.DictReader(f))


def medians(rows, variant):
    """sequence -> median ATE over seeds (inf when a run diverged and it is the median)."""
    per = {}
    for r in rows:
        if r['variant'] != variant:
            continue
        ok = r['status'] == 'ok' and r['diverged'] == '0'
        per.setdefault(r['sequence'], []).append(float(r['ate_sim3_m']) if ok else math.inf)
    return {s: statistics.median(v) for s, v in per.items()}


def objective_of(var, base):
    terms = []
    for s, b in base.items():
        v = var.get(s, math.inf)
        ratio = DIVERGED_RATIO if math.isinf(v) else v / b
        terms.append(math.log(ratio))
    return sum(terms) / len(terms)


def point_name(values):
    text = ','.join(f'{k}={v:.6g}' for k, v in sorted(values.items()))
    return hashlib.sha1(text.encode()).hexdigest()[:10]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('out')
    ap.add_argument('--variant', default='dr_orc_mdi')
    ap.add_argument('--network', default='sim_stable')
    ap.add_argument('--train', default='lowtex_corridor ground_street long_ground_10hz')
    ap.add_argument('--train-seeds', default='1-2')
    ap.add_argument('--test', default='rich_handheld blank_walls gentle_start euroc_mav')
    ap.add_argument('--test-seeds', default='3-5')
    ap.add_argument('--params', default=','.join(PARAMS))
    ap.add_argument('--max-evals', type=int, default=30)
    ap.add_argument('--algorithm', choices=['bobyqa', 'cobyla'], default='bobyqa')
    ap.add_argument('-j', '--jobs', type=int, default=2)
    ap.add_argument('--duration', type=float, default=0.0, help='shorten every preset (s)')
    ap.add_argument('--build', default=None)
    ap.add_argument('--config', default=None)
    args = ap.parse_args()
    names = [p.strip() for p in args.params.split(',') if p.strip()]
    for n in names:
        if n not in PARAMS:
            sys.exit(f'tune.py: --params: unknown {n!r} (known: {", ".join(PARAMS)})')
    if args.max_evals < 1:
        sys.exit('tune.py: --max-evals must be >= 1')
    case = f'{args.variant}:{args.network}'
    os.makedirs(os.path.join(args.out, 'evals'), exist_ok=True)

    def sets_of(values):
        return [f'{PARAMS[n][0]}={v:.6g}' for n, v in values.items()]

    train_base = medians(batch(os.path.join(args.out, 'train_baseline'), args, args.train,
                               args.train_seeds, 'baseline', []), 'baseline')
    print('tune.py: baseline on the training set: ' +
          ', '.join(f'{s} {v:.4f} m' for s, v in train_base.items()), file=sys.stderr)
    history = []

    def f(x, grad):
        values = {n: math.exp(xi) for n, xi in zip(names, x)}
        d = os.path.join(args.out, 'evals', point_name(values))
        var = medians(batch(d, args, args.train, args.train_seeds, case, sets_of(values)),
                      args.variant)
        obj = objective_of(var, train_base)
        history.append((values, obj, var, d))
        print(f'tune.py: eval {len(history)}/{args.max_evals}: ' +
              ', '.join(f'{n} {v:.4g}' for n, v in values.items()) +
              f' -> mean log ratio {obj:+.4f} ({100 * (math.exp(obj) - 1):+.1f} %)',
              file=sys.stderr, flush=True)
        return obj

    algo = nlopt.LN_BOBYQA if args.algorithm == 'bobyqa' else nlopt.LN_COBYLA
    opt = nlopt.opt(algo, len(names))
    lo = [math.log(PARAMS[n][1]) for n in names]
    hi = [math.log(PARAMS[n][2]) for n in names]
    x0 = [math.log(PARAMS[n][3]) for n in names]
    opt.set_lower_bounds(lo)
    opt.set_upper_bounds(hi)
    opt.set_min_objective(f)
    opt.set_maxeval(args.max_evals)
    opt.set_xtol_rel(1e-3)
    # First steps of about a quarter of each log range (a factor 2-5).
    opt.set_initial_step([0.25 * (h - l) for l, h in zip(lo, hi)])
    try:
        opt.optimize(x0)
    except nlopt.RoundoffLimited:
        pass
    best_values, best_obj, _, _ = min(history, key=lambda h: h[1])
    paper_values = {n: PARAMS[n][3] for n in names}

    with open(os.path.join(args.out, 'evaluations.csv'), 'w', newline='') as fcsv:
        w = csv.writer(fcsv)
        w.writerow(['eval', *names, 'objective_mean_log_ratio', 'folder'])
        for i, (values, obj, _, d) in enumerate(history, 1):
            w.writerow([i, *[f'{values[n]:.6g}' for n in names], f'{obj:.6f}',
                        os.path.relpath(d, args.out)])

    # Held-out check: test sequences and seeds, baseline vs the paper's values vs the tuned ones.
    def table(sequences, seeds, tag):
        # On the training set the points were evaluated already: their folders are reused.
        where = (lambda v, name: os.path.join(args.out, 'evals', point_name(v))) \
            if tag == 'train' else (lambda v, name: os.path.join(args.out, f'test_{name}'))
        base = medians(batch(os.path.join(args.out, f'{tag}_baseline'), args, sequences, seeds,
                             'baseline', []), 'baseline')
        paper = medians(batch(where(paper_values, 'paper'), args, sequences, seeds, case,
                              sets_of(paper_values)), args.variant)
        tuned = medians(batch(where(best_values, 'tuned'), args, sequences, seeds, case,
                              sets_of(best_values)), args.variant)
        lines = [f'| sequence | baseline | {case}, paper values | {case}, tuned |',
                 '|---|---|---|---|']
        for s in base:
            def cell(v):
                return 'X' if math.isinf(v) else f'{v:.4f} ({100 * (v / base[s] - 1):+.0f}%)'
            lines.append(f'| {s} | {base[s]:.4f} | {cell(paper.get(s, math.inf))} | '
                         f'{cell(tuned.get(s, math.inf))} |')
        lines.append(f'| mean log ratio | | {objective_of(paper, base):+.4f} | '
                     f'{objective_of(tuned, base):+.4f} |')
        return '\n'.join(lines)

    train_table = table(args.train, args.train_seeds, 'train')
    test_table = table(args.test, args.test_seeds, 'test')
    md = [f'# Tuning {case} ({args.algorithm}, {len(history)} evaluations)', '',
          f'Training: {args.train}, seeds {args.train_seeds}. Held out: {args.test}, seeds '
          f'{args.test_seeds}.' + (f' Presets shortened to {args.duration:g} s.'
                                   if args.duration > 0 else ''), '',
          '| parameter | key | bounds | paper | tuned |', '|---|---|---|---|---|']
    for n in names:
        key, lo_, hi_, paper, sym = PARAMS[n]
        md.append(f'| {sym} | `{key}` | {lo_:g} - {hi_:g} | {paper:g} | {best_values[n]:.4g} |')
    md += ['', f'Best training objective (mean log ATE ratio to the baseline): {best_obj:+.4f} '
           f'({100 * (math.exp(best_obj) - 1):+.1f} %).', '', '## Training set (median ATE, m)',
           '', train_table, '', '## Held-out set (median ATE, m)', '', test_table, '',
           'Every point: evaluations.csv.']
    with open(os.path.join(args.out, 'tuning.md'), 'w') as fmd:
        fmd.write('\n'.join(md) + '\n')
    print('\n'.join(md))
    subprocess.call([sys.executable, os.path.join(HERE, 'batch.py'), 'clean', args.out])


if __name__ == '__main__':
    main()
