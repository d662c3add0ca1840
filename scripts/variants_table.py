#!/usr/bin/env python3
"""Markdown tables from a scripts/run_variants.sh output folder (standard library only).

Per sequence and case: median over seeds of the Sim(3) ATE RMSE (X: a run without an estimate
or with ATE above 10 % of the ground-truth path; X counts as infinite in the median), the change
against the baseline in % (negative = better), the median final Sim(3) scale, and the median
backend ms per frame. The average row leaves out sequences where any case is X, as the paper's
tables do.
"""
import argparse, json, math, os, re, statistics


def path_length(gt):
    d, prev = 0.0, None
    with open(gt) as f:
        for line in f:
            if line.startswith('#') or not line.strip():
                continue
            p = [float(x) for x in line.split()[1:4]]
            if prev:
                d += math.dist(p, prev)
            prev = p
    return d


def run(dirname):
    r = {'ate': math.inf, 'scale': math.nan, 'backend': math.nan, 'reinit': None}
    if not os.path.isdir(dirname):  # not run (yet): no entry, not a divergence
        r['ate'] = math.nan
        return r
    ev = os.path.join(dirname, 'eval.json')
    log = os.path.join(dirname, 'vio.log')
    if os.path.exists(log):
        txt = open(log).read()
        m = re.search(r'backend ms per frame: median ([0-9.]+)', txt)
        if m: r['backend'] = float(m.group(1))
        m = re.search(r're-initializations: ([0-9]+)', txt)
        if m: r['reinit'] = int(m.group(1))
    if os.path.exists(ev):
        j = json.load(open(ev))
        ate = j['ate_translation_m']['rmse']
        if ate <= 0.1 * path_length(os.path.join(dirname, 'gt.txt')):
            r['ate'] = ate
        r['scale'] = j['alignment']['scale']
    return r


def med(v):
    v = [x for x in v if x is not None and not (isinstance(x, float) and math.isnan(x))]
    return statistics.median(v) if v else math.nan


def fmt(x, f='%.4f'):
    return 'X' if math.isinf(x) else ('-' if math.isnan(x) else f % x)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('out')
    ap.add_argument('--seeds', default='1')
    ap.add_argument('--only', required=True)
    ap.add_argument('--cases', required=True)
    a = ap.parse_args()
    seeds, seqs, cases = a.seeds.split(), a.only.split(), a.cases.split()
    res = {}
    for s in seqs:
        for c in cases:
            runs = [run(os.path.join(a.out, '%s_s%s' % (s, sd), c.replace(':', '_'))) for sd in seeds]
            res[s, c] = {k: med([r[k] for r in runs]) for k in ('ate', 'scale', 'backend')}
            res[s, c]['n'] = len(runs)
            res[s, c]['reinit'] = sum(r['reinit'] or 0 for r in runs)
    print('## Median ATE RMSE (m, Sim(3)) over seeds %s; in brackets the change against the baseline\n' % ' '.join(seeds))
    print('| case | ' + ' | '.join(seqs) + ' | avg | change |')
    print('|---|' + '---|' * (len(seqs) + 2))
    ok = [s for s in seqs if all(math.isfinite(res[s, c]['ate']) for c in cases)]
    base_avg = statistics.mean(res[s, 'baseline']['ate'] for s in ok) if ok and 'baseline' in cases else math.nan
    for c in cases:
        cells = []
        for s in seqs:
            v, b = res[s, c]['ate'], res[s, 'baseline']['ate'] if 'baseline' in cases else math.nan
            pct = '' if c == 'baseline' or not math.isfinite(v) or not math.isfinite(b) else ' (%+.0f%%)' % (100 * (v - b) / b)
            cells.append(fmt(v) + pct)
        avg = statistics.mean(res[s, c]['ate'] for s in ok) if ok else math.nan
        chg = '' if c == 'baseline' or math.isnan(base_avg) else '%+.1f%%' % (100 * (avg - base_avg) / base_avg)
        print('| %s | %s | %s | %s |' % (c, ' | '.join(cells), fmt(avg), chg))
    print('\nAverages over the sequences where every case ran and none is X: %s. "-": not run.\n'
          % (', '.join(ok) or 'none'))
    print('## Median final Sim(3) scale, re-initializations (sum over seeds), backend ms per frame (median)\n')
    print('| case | ' + ' | '.join(seqs) + ' |')
    print('|---|' + '---|' * len(seqs))
    for c in cases:
        print('| %s | %s |' % (c, ' | '.join('%s / %d / %s' % (fmt(res[s, c]['scale'], '%.3f'), res[s, c]['reinit'], fmt(res[s, c]['backend'], '%.1f')) for s in seqs)))


if __name__ == '__main__':
    main()
