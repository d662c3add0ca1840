#!/usr/bin/env python3
"""The batch runner's CSV and table code (scripts/batch.py, scripts/batch_report.py) on made-up
runs whose medians, changes and averages are known by hand: X handling, the paper's averages
without diverged sequences, run counts, the change in %, case labels and order, merge of run
folders, case parsing. Resume is exercised end to end by batch_e2e.sh."""
import csv, json, math, os, sys, tempfile, unittest

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', '..', 'scripts'))
import batch  # noqa: E402
import batch_report  # noqa: E402


def run(seq, variant, network, seed, ate, gate='gate', status='ok', diverged='0'):
    r = {k: '' for k in batch.COLUMNS}
    r.update(sequence=seq, variant=variant, network=network, gate=gate, seed=str(seed),
             status=status, diverged=diverged, ate_sim3_m=str(ate), scale_err_init='0.01',
             scale_err_end='-0.02', reinitializations='0', first_pose_s='0.5',
             frontend_ms_median='8', frontend_ms_p95='12', backend_ms_median='15',
             backend_ms_p95='30', realtime_factor='0.3')
    return r


def rows_of(text, case):
    """The cells of `case`'s row in the first (ATE) table."""
    for line in text.splitlines():
        if line.startswith(f'| {case} |'):
            return [c.strip() for c in line.strip('|').split('|')][1:]
    raise AssertionError(f'no row for {case} in\n{text}')


class Tables(unittest.TestCase):
    def setUp(self):
        b, d = ('baseline', 'none'), ('dr_mdi', 'sim_stable')
        self.rows = []
        # seqA: baseline 0.10/0.20/0.30 (median 0.20); DR+MDI 0.10/0.15/0.40 (median 0.15, -25 %).
        for seed, (vb, vd) in enumerate([(0.10, 0.10), (0.20, 0.15), (0.30, 0.40)], 1):
            self.rows += [run('seqA', *b, seed, vb), run('seqA', *d, seed, vd)]
        # seqB: DR+MDI diverges in two of three seeds: its median is X, and seqB leaves the
        # averages; one X in three keeps a number.
        for seed in (1, 2, 3):
            self.rows.append(run('seqB', *b, seed, 0.05))
        self.rows.append(run('seqB', *d, 1, 0.04))
        self.rows.append(run('seqB', *d, 2, 9.0, diverged='1'))
        self.rows.append(run('seqB', *d, 3, '', status='error (exit 1)', diverged='1'))
        # seqC: one X in three (a failed status) keeps the median of the other two and inf.
        for seed, vd in ((1, 0.02), (2, 0.03)):
            self.rows += [run('seqC', *b, seed, 0.04), run('seqC', *d, seed, vd)]
        self.rows += [run('seqC', *b, 3, 0.04), run('seqC', *d, 3, '', status='no estimate',
                                                    diverged='1')]

    def test_cells_medians_changes_counts_and_x(self):
        text, seqs, cases = batch_report.tables(self.rows, 'baseline')
        self.assertEqual(seqs, ['seqA', 'seqB', 'seqC'])
        base = rows_of(text, 'baseline')
        self.assertEqual(base[0], '0.2000 <sub>3/0</sub>')
        dr = rows_of(text, 'dr_mdi:sim_stable')
        self.assertEqual(dr[0], '0.1500 (-25%) <sub>3/0</sub>')
        self.assertEqual(dr[1], 'X <sub>3/2</sub>')  # median of 0.04, inf, inf
        # seqC: median of 0.02, 0.03, inf is 0.03 (-25 % against 0.04), one X.
        self.assertEqual(dr[2], '0.0300 (-25%) <sub>3/1</sub>')

    def test_paired_changes_compare_the_same_seeds(self):
        text, _, _ = batch_report.tables(self.rows, 'baseline')
        paired = text[text.index('seed by seed'):]
        dr = rows_of(paired, 'dr_mdi:sim_stable')
        # seqA ratios 0.10/0.10, 0.15/0.20, 0.40/0.30: median 1, one better of three (the
        # medians' ratio, 0.15/0.20, says -25 %).
        self.assertEqual(dr[0], '+0% [-25%, +33%] 1/3')
        # seqB: 0.04/0.05 and two divergences: the median is X.
        self.assertEqual(dr[1], 'X [-20%, X] 1/3')
        # seqC: 0.02/0.04, 0.03/0.04 and a divergence.
        self.assertEqual(dr[2], '-25% [-50%, X] 2/3')
        self.assertNotIn('| baseline |', paired.split('\n## ')[0])

    def test_averages_leave_out_sequences_where_a_case_diverged(self):
        text, _, _ = batch_report.tables(self.rows, 'baseline')
        self.assertIn('Average: over seqA, seqC (sequences where no case diverged)', text)
        base, dr = rows_of(text, 'baseline'), rows_of(text, 'dr_mdi:sim_stable')
        self.assertEqual(base[3], f'{(0.20 + 0.04) / 2:.4f}')
        self.assertEqual(dr[3], f'{(0.15 + 0.03) / 2:.4f}')
        self.assertEqual(dr[4], f'{100 * (0.09 / 0.12 - 1):+.1f}%')  # -25.0 %
        self.assertEqual(base[4], '')

    def test_gate_fields_label_and_order_the_cases(self):
        rows = self.rows + [run(q, 'dr_mdi', 'sim_flicker', s, 0.2, gate=g) for q in ('seqA', 'seqC')
                            for s in (1, 2, 3) for g in ('nogate', 'papergate', 'gate')]
        text, _, cases = batch_report.tables(rows, 'baseline')
        self.assertEqual(cases, ['baseline', 'dr_mdi:sim_stable', 'dr_mdi:sim_flicker',
                                 'dr_mdi:sim_flicker:papergate', 'dr_mdi:sim_flicker:nogate'])
        self.assertEqual(rows_of(text, 'dr_mdi:sim_flicker:papergate')[0],
                         '0.2000 (+0%) <sub>3/0</sub>')

    def test_a_case_missing_on_a_sequence_takes_it_out_of_the_averages(self):
        rows = self.rows + [run('seqA', 'mdi', 'sim_stable', s, 0.1) for s in (1, 2, 3)]
        text, _, _ = batch_report.tables(rows, 'baseline')
        self.assertIn('Average: over seqA (sequences', text)
        self.assertEqual(rows_of(text, 'mdi:sim_stable')[1], '-')

    def test_a_sequence_without_divergence_has_no_x(self):
        only_a = [r for r in self.rows if r['sequence'] == 'seqA']
        text, _, _ = batch_report.tables(only_a, 'baseline')
        self.assertNotIn('X <sub>', text)
        self.assertIn('Average: over seqA ', text)


class Merge(unittest.TestCase):
    def test_merge_collects_every_result_json_sorted(self):
        with tempfile.TemporaryDirectory() as out:
            made = [run('seqB', 'baseline', 'none', 2, 0.05), run('seqA', 'mdi', 'sim_stable', 1, 0.1),
                    run('seqA', 'baseline', 'none', 1, 0.2)]
            for i, r in enumerate(made):
                d = os.path.join(out, 'runs', r['sequence'], f"s{r['seed']}", f'case{i}')
                os.makedirs(d)
                with open(os.path.join(d, 'result.json'), 'w') as f:
                    json.dump(r, f)
            os.makedirs(os.path.join(out, 'runs', 'seqA', 's9', 'unfinished'))  # no result.json
            self.assertEqual(batch.merge(out), 3)
            with open(os.path.join(out, 'results.csv'), newline='') as f:
                rows = list(csv.DictReader(f))
            self.assertEqual(list(rows[0].keys()), batch.COLUMNS)
            self.assertEqual([(r['sequence'], r['variant']) for r in rows],
                             [('seqA', 'baseline'), ('seqA', 'mdi'), ('seqB', 'baseline')])
            self.assertTrue(math.isclose(float(rows[1]['ate_sim3_m']), 0.1))


class Cases(unittest.TestCase):
    def test_parse_case(self):
        self.assertEqual(batch.parse_case('baseline'), ('baseline', 'none', 'gate'))
        self.assertEqual(batch.parse_case('dr_mdi:sim_flicker:papergate'),
                         ('dr_mdi', 'sim_flicker', 'papergate'))
        self.assertEqual(batch.GATES['gate'], [])  # the estimator's defaults: both gates on
        self.assertIn('mdi_gate: 0', batch.GATES['papergate'])
        self.assertIn('variance_gate: 1', batch.GATES['papergate'])
        self.assertIn('variance_gate: 0', batch.GATES['nogate'])
        self.assertIn('mdi_gate: 0', batch.GATES['nogate'])
        for bad in ('dr_mdi', 'baseline:sim_stable', 'mdi:sim_flicker:foo',
                    'mdi:sim_flicker:mdigate', 'foo:sim_stable',
                    'dr_mdi:sim_flicker:nogate:x'):
            with self.assertRaises(SystemExit, msg=bad):
                batch.parse_case(bad)


if __name__ == '__main__':
    unittest.main()
