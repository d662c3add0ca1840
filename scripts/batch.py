#!/usr/bin/env python3
"""Batch runner: sequences x cases (variant, network, gate) x seeds -> one CSV row per run.

  scripts/batch.py run OUT [--sequences ...] [--cases ...] [--seeds 1-5] [-j 2] [--duration S]
                           [--set key=value ...] [--keep-renders]
  scripts/batch.py jobs OUT [same selection]     # the job list, one `one` command per line
  scripts/batch.py one OUT SEQUENCE SEED CASE    # one run (what a cluster job array calls)
  scripts/batch.py merge OUT                     # OUT/results.csv from the run folders

Sequences are simulator presets (rich_handheld, ...; `mdevio_simulate --list`) or dataset
folders as READER:PATH (euroc:/data/V1_01_easy, tartan:/data/P0001, m3ed:/data/x.h5). A case is
VARIANT[:NETWORK[:GATE]]: baseline, mdi:sim_stable, dr_mdi:sim_flicker:nogate (the variance
gate off, on r_D and on MDI), dr_mdi:sim_flicker:papergate (the paper's gate: on r_D only,
`mdi_gate: 0`), dr_mdi:files=mav0/depth_dav2 (precomputed maps in a folder relative to the
sequence).
sim_stable / sim_flicker on a preset use the maps the simulator rendered with it, delivered
with the network's latency in dataset time (44 / 12 ms, docs/simulated_depth_networks.md).

Each preset and seed is rendered once (EuRoC layout, with both simulated networks) into
OUT/_render/, its runs read it, and it is deleted when its runs are done (--keep-renders keeps
it). Every run is an independent mdevio_vio process in OUT/runs/SEQUENCE/sSEED/CASE/ (config,
trajectory, ground truth, timing, logs, evaluations, result.json). A run whose result.json
exists is not redone, so an interrupted batch resumes where it stopped. results.csv is rebuilt
from the result.json files (`merge`), so jobs run elsewhere (docs/evaluation.md: a Slurm job
array over the `jobs` list) merge by copying their run folders into OUT/runs.

Standard library only. docs/evaluation.md describes the columns.
"""
import argparse, concurrent.futures as cf, csv, fcntl, json, math, os, re, shutil
import subprocess, sys, threading, time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PRESETS = {  # preset -> duration (s), as `mdevio_simulate --list` gives them
    'rich_handheld': 25, 'lowtex_corridor': 25, 'ground_street': 25, 'fast_stairwell': 20,
    'long_ground_10hz': 300, 'blank_walls': 28, 'gentle_start': 25, 'dim_fast_blur': 15,
    'euroc_mav': 60}
VARIANTS = ['baseline', 'mdi', 'dr_mdi', 'orc_mdi', 'dr_orc_mdi', 'inverse_dift', 'metric_dift']
SIM_LATENCY = {'sim_stable': 0.044, 'sim_flicker': 0.012}  # the simulated networks' defaults
DEFAULT_CASES = ('baseline mdi:sim_stable dr_mdi:sim_stable orc_mdi:sim_stable '
                 'dr_orc_mdi:sim_stable inverse_dift:sim_stable metric_dift:sim_stable '
                 'mdi:sim_flicker dr_mdi:sim_flicker orc_mdi:sim_flicker dr_orc_mdi:sim_flicker '
                 'dr_mdi:sim_flicker:nogate dr_orc_mdi:sim_flicker:nogate '
                 'mdi:sim_stable:papergate dr_mdi:sim_stable:papergate '
                 'orc_mdi:sim_stable:papergate dr_orc_mdi:sim_stable:papergate '
                 'mdi:sim_flicker:papergate dr_mdi:sim_flicker:papergate '
                 'orc_mdi:sim_flicker:papergate dr_orc_mdi:sim_flicker:papergate')
# The third field of a case: the variance gate as configured (on r_D and on MDI), off, or only
# on r_D as in the paper.
GATES = {'gate': [], 'nogate': ['variance_gate: 0', 'mdi_gate: 0'],
         'papergate': ['variance_gate: 1', 'mdi_gate: 0']}
SCALE_WINDOW_S = 3.0  # the scale at initialization / at the end: Sim(3) over this much estimate
COLUMNS = ['sequence', 'variant', 'network', 'gate', 'seed', 'status', 'diverged', 'ate_sim3_m',
           'ate_se3_m', 'rpe_10m_m', 'scale_sim3', 'scale_err_init', 'scale_err_end', 'path_m',
           'coverage', 'frames', 'first_pose_s', 'reinitializations', 'frontend_ms_median',
           'frontend_ms_p95', 'backend_ms_median', 'backend_ms_p95', 'realtime_factor',
           'worker_ms_mean', 'worker_ms_p95', 'worker_dropped', 'usable_map_share',
           'depth_priors_per_frame', 'ordinal_priors_per_frame', 'mdi_features', 'wall_s',
           'run_dir']


def die(msg):
    sys.exit('batch.py: ' + msg)


def parse_seeds(text):
    seeds = []
    for part in text.replace(',', ' ').split():
        if '-' in part:
            a, b = part.split('-', 1)
            seeds += list(range(int(a), int(b) + 1))
        else:
            seeds.append(int(part))
    if not seeds or any(s < 0 for s in seeds):
        die(f'--seeds {text!r}: give seeds as "1 2 3" or "1-5"')
    return seeds


def parse_case(case):
    parts = case.split(':')
    variant = parts[0]
    network = parts[1] if len(parts) > 1 else 'none'
    gate = parts[2] if len(parts) > 2 else 'gate'
    if variant not in VARIANTS:
        die(f'case {case!r}: unknown variant {variant!r} (one of {", ".join(VARIANTS)})')
    if variant == 'baseline' and network != 'none':
        die(f'case {case!r}: the baseline takes no network')
    if variant != 'baseline' and network == 'none':
        die(f'case {case!r}: a depth variant needs a network (sim_stable, sim_flicker, '
            'files=FOLDER)')
    if network not in ('none', 'sim_stable', 'sim_flicker') and not network.startswith('files='):
        die(f'case {case!r}: unknown network {network!r}')
    if gate not in GATES or len(parts) > 3:
        die(f'case {case!r}: the third field can only be "nogate" or "papergate"')
    if gate != 'gate' and variant == 'baseline':
        die(f'case {case!r}: the baseline has no gate')
    return variant, network, gate


def case_dir(case):
    return re.sub(r'[^A-Za-z0-9_.-]', '_', case)


def parse_sequence(seq):
    """-> (name, reader, path); reader 'sim' for presets."""
    if seq in PRESETS:
        return seq, 'sim', None
    if ':' in seq:
        reader, path = seq.split(':', 1)
        if reader not in ('euroc', 'tartan', 'm3ed'):
            die(f'sequence {seq!r}: reader must be euroc, tartan or m3ed')
        if not os.path.exists(path):
            die(f'sequence {seq!r}: {path} does not exist')
        name = os.path.basename(os.path.normpath(path))
        name = os.path.splitext(name)[0] if reader == 'm3ed' else name
        return name, reader, os.path.abspath(path)
    die(f'sequence {seq!r}: neither a preset ({", ".join(PRESETS)}) nor READER:PATH')


def sequence_weight(seq, duration):
    name, reader, _ = parse_sequence(seq)
    if reader != 'sim':
        return 60.0
    return duration if duration > 0 else PRESETS[name]


class Batch:
    def __init__(self, out, args):
        self.out = os.path.abspath(out)
        self.build = os.path.abspath(args.build)
        self.vio = os.path.join(self.build, 'examples/vio/mdevio_vio')
        self.eval = os.path.join(self.build, 'evaluation/mdevio_eval')
        self.sim = os.path.join(self.build, 'datasets/simulator/mdevio_simulate')
        for exe in (self.vio, self.eval, self.sim):
            if not os.access(exe, os.X_OK):
                die(f'{exe} not found: build first (bash scripts/build.sh) or pass --build')
        self.config = os.path.abspath(args.config)
        if not os.path.isfile(self.config):
            die(f'--config {args.config}: no such file')
        self.shared = os.path.abspath(args.shared_data)
        self.duration = args.duration
        self.sets = args.set or []
        for kv in self.sets:
            if '=' not in kv:
                die(f'--set {kv!r}: expected key=value')
        self.keep_renders = getattr(args, 'keep_renders', False)
        self.renders = os.path.abspath(args.render_dir) if getattr(args, 'render_dir', None) \
            else os.path.join(self.out, '_render')

    # --- rendering (once per preset and seed, shared by its runs) ---------------------------
    def render_dir(self, name, seed):
        suffix = f'_d{self.duration:g}' if self.duration > 0 else ''
        return os.path.join(self.renders, f'{name}_s{seed}{suffix}')

    def ensure_render(self, name, seed):
        d = self.render_dir(name, seed)
        os.makedirs(os.path.dirname(d), exist_ok=True)
        with open(d + '.lock', 'w') as lock:
            fcntl.flock(lock, fcntl.LOCK_EX)  # one renderer per folder, also across processes
            if os.path.exists(os.path.join(d, 'done')):
                return d
            shutil.rmtree(d, ignore_errors=True)
            cmd = [self.sim, '--sequence', name, '--seed', str(seed), '--out', d, '--threads', '1',
                   '--no-depth']
            if self.duration > 0:
                cmd += ['--duration', str(self.duration)]
            if name == 'euroc_mav':
                cmd += ['--shared-data', self.shared]
            with open(d + '.log', 'w') as log:
                rc = subprocess.call(cmd, stdout=log, stderr=subprocess.STDOUT)
            if rc != 0:
                raise RuntimeError(f'rendering {name} seed {seed} failed (exit {rc}), see {d}.log')
            open(os.path.join(d, 'done'), 'w').close()
        return d

    def remove_render(self, name, seed):
        if not self.keep_renders:
            shutil.rmtree(self.render_dir(name, seed), ignore_errors=True)

    # --- one run ----------------------------------------------------------------------------
    def run_dir(self, name, seed, case):
        return os.path.join(self.out, 'runs', name, f's{seed}', case_dir(case))

    def run_one(self, seq, seed, case):
        name, reader, path = parse_sequence(seq)
        variant, network, gate = parse_case(case)
        d = self.run_dir(name, seed, case)
        result = os.path.join(d, 'result.json')
        if os.path.exists(result):
            return json.load(open(result))
        os.makedirs(d, exist_ok=True)
        if reader == 'sim':
            src = ['--euroc', self.ensure_render(name, seed)]
        else:
            src = ['--' + reader, path]
        keys = [f'variant: {variant}']
        if network in SIM_LATENCY:
            if reader not in ('sim', 'euroc'):
                raise RuntimeError(f'{case}: {network} needs a preset or a simulator EuRoC folder')
            keys += ['depth_source: files', f'depth_folder: mav0/depth_{network[4:]}',
                     f'depth_latency: {SIM_LATENCY[network]}']
        elif network.startswith('files='):
            keys += ['depth_source: files', f'depth_folder: {network[6:]}']
        else:
            keys += ['depth_source: none']
        keys += GATES[gate]
        keys += [kv.replace('=', ': ', 1) for kv in self.sets]
        with open(self.config) as f:
            base = f.read()
        with open(os.path.join(d, 'config.yaml'), 'w') as f:
            f.write(base.rstrip('\n') + '\n# batch.py\n' + '\n'.join(keys) + '\n')
        cmd = [self.vio, *src, '--config', os.path.join(d, 'config.yaml'), '--out',
               os.path.join(d, 'traj.txt'), '--gt-out', os.path.join(d, 'gt.txt'), '--timing',
               os.path.join(d, 'timing.txt'), '--quiet']
        with open(os.path.join(d, 'command.txt'), 'w') as f:
            f.write(' '.join(cmd) + '\n')
        t0 = time.time()
        with open(os.path.join(d, 'vio.log'), 'w') as log:
            rc = subprocess.call(cmd, stdout=log, stderr=subprocess.STDOUT)
        wall = time.time() - t0
        row = {'sequence': name, 'variant': variant, 'network': network, 'gate': gate,
               'seed': seed, 'wall_s': round(wall, 1), 'run_dir': os.path.relpath(d, self.out)}
        row.update(self.evaluate(d, rc))
        with open(result + '.tmp', 'w') as f:
            json.dump(row, f, indent=1)
        os.replace(result + '.tmp', result)
        return row

    def eval_json(self, d, tag, est, extra):
        out = os.path.join(d, f'eval_{tag}.json')
        rc = subprocess.call([self.eval, '--gt', os.path.join(d, 'gt.txt'), '--est', est,
                              '--json', out, *extra], stdout=subprocess.DEVNULL,
                             stderr=open(os.path.join(d, f'eval_{tag}.log'), 'w'))
        return json.load(open(out)) if rc == 0 and os.path.exists(out) else None

    def evaluate(self, d, rc):
        r = {c: '' for c in COLUMNS[5:-2]}
        log = open(os.path.join(d, 'vio.log'), errors='replace').read()
        parse_log(log, r)
        traj = os.path.join(d, 'traj.txt')
        poses = read_tum(traj) if os.path.exists(traj) else []
        gt = read_tum(os.path.join(d, 'gt.txt')) if os.path.exists(os.path.join(d, 'gt.txt')) else []
        r['path_m'] = round(path_length(gt), 3) if gt else ''
        if rc != 0:
            r['status'] = f'error (exit {rc})'
            r['diverged'] = 1
            return r
        if not gt:
            r['status'] = 'no ground truth'
            return r
        if len(poses) < 3:
            r['status'] = 'no estimate'
            r['diverged'] = 1
            return r
        sim3 = self.eval_json(d, 'sim3', traj, ['--align', 'sim3'])
        se3 = self.eval_json(d, 'se3', traj, ['--align', 'se3'])
        if sim3 is None:
            r['status'] = 'evaluation failed'
            r['diverged'] = 1
            return r
        ate = sim3['ate_translation_m']['rmse']
        r['ate_sim3_m'] = ate
        r['ate_se3_m'] = se3['ate_translation_m']['rmse'] if se3 else ''
        rpe = sim3.get('rpe', {}).get('translation_m', {})
        r['rpe_10m_m'] = rpe.get('rmse', '') if rpe.get('count', 0) else ''
        r['scale_sim3'] = sim3['alignment']['scale']
        r['coverage'] = sim3.get('coverage', '')
        r['first_pose_s'] = round(poses[0][0] - gt[0][0], 3)
        # Scale at initialization: Sim(3) on the first SCALE_WINDOW_S of the estimate alone.
        n_init = sum(1 for p in poses if p[0] <= poses[0][0] + SCALE_WINDOW_S)
        if n_init >= 5:
            j = self.eval_json(d, 'init', traj, ['--align', 'sim3', '--n-align', str(n_init)])
            if j:
                r['scale_err_init'] = j['alignment']['scale'] - 1.0
        tail = [p for p in poses if p[0] >= poses[-1][0] - SCALE_WINDOW_S]
        if len(tail) >= 5:
            tail_file = os.path.join(d, 'traj_tail.txt')
            with open(tail_file, 'w') as f:
                f.writelines(' '.join(repr(x) for x in p) + '\n' for p in tail)
            j = self.eval_json(d, 'end', tail_file, ['--align', 'sim3'])
            if j:
                r['scale_err_end'] = j['alignment']['scale'] - 1.0
        # X as in the paper's tables and scripts/run_suite.sh: ATE above 10 % of the path.
        r['diverged'] = int(ate > 0.1 * r['path_m'])
        r['status'] = 'ok'
        return r


def read_tum(path):
    rows = []
    with open(path) as f:
        for line in f:
            if line.startswith('#') or not line.strip():
                continue
            rows.append([float(x) for x in line.split()])
    return rows


def path_length(rows):
    return sum(math.dist(a[1:4], b[1:4]) for a, b in zip(rows, rows[1:]))


def parse_log(log, r):
    def num(pattern, key, conv=float, group=1):
        m = re.search(pattern, log)
        if m:
            r[key] = conv(m.group(group))
    num(r'summary: sequence .*?, ([0-9]+) frames', 'frames', int)
    num(r're-initializations: ([0-9]+)', 'reinitializations', int)
    num(r'frontend ms per frame: median ([0-9.]+)', 'frontend_ms_median')
    num(r'frontend ms per frame: median [0-9.]+, 95% ([0-9.]+)', 'frontend_ms_p95')
    num(r'backend ms per frame: median ([0-9.]+)', 'backend_ms_median')
    num(r'backend ms per frame: median [0-9.]+, 95% ([0-9.]+)', 'backend_ms_p95')
    num(r'frontend \+ backend CPU [0-9.]+ s = ([0-9.]+)x', 'realtime_factor')
    num(r'depth worker .*?; compute ([0-9.]+) ms mean', 'worker_ms_mean')
    num(r'depth worker .*?; compute [0-9.]+ ms mean, ([0-9.]+) ms 95%', 'worker_ms_p95')
    num(r'depth worker .*?: [0-9]+ submitted, ([0-9]+) dropped', 'worker_dropped', int)
    num(r'frames with a usable map ([0-9.]+)%', 'usable_map_share', lambda s: float(s) / 100)
    num(r'depth priors per tracked frame: r_D ([0-9.]+)', 'depth_priors_per_frame')
    num(r'depth priors per tracked frame: r_D [0-9.]+, r_O ([0-9.]+)', 'ordinal_priors_per_frame')
    num(r'MDI initialized ([0-9]+) features', 'mdi_features', int)


def selection(args):
    seqs = args.sequences.split()
    for s in seqs:
        parse_sequence(s)
    cases = args.cases.split()
    for c in cases:
        parse_case(c)
    return seqs, parse_seeds(args.seeds), cases


def merge(out):
    rows = []
    for dirpath, _, files in sorted(os.walk(os.path.join(out, 'runs'))):
        if 'result.json' in files:
            with open(os.path.join(dirpath, 'result.json')) as f:
                rows.append(json.load(f))
    rows.sort(key=lambda r: (r['sequence'], r['variant'], r['network'], r['gate'], r['seed']))
    with open(os.path.join(out, 'results.csv.tmp'), 'w', newline='') as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS, extrasaction='ignore')
        w.writeheader()
        for r in rows:
            w.writerow({k: r.get(k, '') for k in COLUMNS})
    os.replace(os.path.join(out, 'results.csv.tmp'), os.path.join(out, 'results.csv'))
    return len(rows)


class Progress:
    def __init__(self, total_weight, n):
        self.total, self.n, self.done_w, self.done_n, self.t0 = total_weight, n, 0.0, 0, time.time()
        self.lock = threading.Lock()
        self.tty = sys.stderr.isatty()

    def advance(self, weight, label):
        with self.lock:
            self.done_w += weight
            self.done_n += 1
            el = time.time() - self.t0
            frac = self.done_w / self.total if self.total else 1.0
            eta = el * (1 - frac) / frac if frac > 0 else 0
            bar = '#' * int(30 * frac) + '.' * (30 - int(30 * frac))
            msg = (f'[{bar}] {self.done_n}/{self.n} runs {100 * frac:5.1f} %  elapsed '
                   f'{hms(el)}  ETA {hms(eta)}  {label}')
            print(('\r' if self.tty else '') + msg, end='' if self.tty else '\n', file=sys.stderr,
                  flush=True)


def hms(s):
    s = int(s)
    return f'{s // 3600}h{s % 3600 // 60:02d}m' if s >= 3600 else f'{s // 60}m{s % 60:02d}s'


def cmd_run(args):
    b = Batch(args.out, args)
    seqs, seeds, cases = selection(args)
    os.makedirs(b.out, exist_ok=True)
    write_jobs(args, seqs, seeds, cases)
    # Runs in groups of one (sequence, seed), longest first so that the batch ends evenly; a
    # group's first run renders it (the others wait on its lock), its last run removes it, and
    # -j runs go in parallel whatever group they are in.
    groups = sorted(((s, seed) for seed in seeds for s in seqs),
                    key=lambda g: -sequence_weight(g[0], args.duration))
    todo = {g: [c for c in cases if not os.path.exists(os.path.join(
        b.run_dir(parse_sequence(g[0])[0], g[1], c), 'result.json'))] for g in groups}
    runs = [(g, c) for g in groups for c in todo[g]]
    left = {g: len(todo[g]) for g in groups}
    left_lock = threading.Lock()
    total_w = sum(sequence_weight(g[0], args.duration) for g, _ in runs)
    print(f'batch.py: {len(groups) * len(cases)} runs ({len(runs)} to do), {args.jobs} at a time, '
          f'into {b.out}', file=sys.stderr)
    prog = Progress(total_w, len(runs))
    failures = []

    def one(run):
        (seq, seed), c = run
        try:
            row = b.run_one(seq, seed, c)
            label = (f'{row["sequence"]} s{seed} {c}: ' +
                     (f'ATE {row["ate_sim3_m"]:.4f} m' if row.get('status') == 'ok'
                      else row.get('status', '?')))
        except Exception as e:  # a broken run must not stop the batch
            failures.append(f'{seq} s{seed} {c}: {e}')
            label = f'{seq} s{seed} {c}: FAILED ({e})'
        with left_lock:
            left[(seq, seed)] -= 1
            last = left[(seq, seed)] == 0
        if last and parse_sequence(seq)[1] == 'sim':
            b.remove_render(seq, seed)
        prog.advance(sequence_weight(seq, args.duration), label)

    with cf.ThreadPoolExecutor(max_workers=args.jobs) as ex:
        list(ex.map(one, runs))
    if prog.tty:
        print(file=sys.stderr)
    rows = merge(b.out)
    print(f'batch.py: {rows} rows in {os.path.join(b.out, "results.csv")}', file=sys.stderr)
    for f in failures:
        print('batch.py: FAILED ' + f, file=sys.stderr)
    return 1 if failures else 0


def write_jobs(args, seqs, seeds, cases):
    me = os.path.abspath(__file__)
    extra = [f'--build {args.build}', f'--config {args.config}', f'--duration {args.duration}',
             f'--shared-data {args.shared_data}'] + [f'--set {kv}' for kv in (args.set or [])]
    lines = [f'{me} one {os.path.abspath(args.out)} {s} {seed} {c} {" ".join(extra)}'
             for seed in seeds for s in seqs for c in cases]
    with open(os.path.join(args.out, 'jobs.txt'), 'w') as f:
        f.write('\n'.join(lines) + '\n')
    return lines


def cmd_jobs(args):
    seqs, seeds, cases = selection(args)
    os.makedirs(args.out, exist_ok=True)
    print('\n'.join(write_jobs(args, seqs, seeds, cases)))


def cmd_one(args):
    args.keep_renders = True  # other jobs may still need it; `batch.py clean OUT` removes them
    b = Batch(args.out, args)
    row = b.run_one(args.sequence, args.seed, args.case)
    print(json.dumps(row))
    return 0 if row.get('status') == 'ok' else 1


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    sub = ap.add_subparsers(dest='cmd', required=True)

    def common(p, selection_args=True):
        p.add_argument('out')
        p.add_argument('--build', default=os.environ.get('MDEVIO_BUILD_DIR', os.path.join(ROOT, 'build')))
        p.add_argument('--config', default=os.path.join(ROOT, 'config/sim_default.yaml'))
        p.add_argument('--shared-data', default=os.environ.get(
            'MDEVIO_SHARED_DATA', os.path.join(os.path.dirname(ROOT), 'shared/data')))
        p.add_argument('--duration', type=float, default=0.0, help='shorten every preset (s)')
        p.add_argument('--set', action='append', metavar='KEY=VALUE',
                       help='configuration key for every run (repeatable)')
        if selection_args:
            p.add_argument('--sequences', default=' '.join(PRESETS))
            p.add_argument('--cases', default=DEFAULT_CASES)
            p.add_argument('--seeds', default='1')

    p = sub.add_parser('run', help='run a batch here')
    common(p)
    p.add_argument('-j', '--jobs', type=int, default=2)
    p.add_argument('--keep-renders', action='store_true')
    p.add_argument('--render-dir', help='where presets are rendered (default OUT/_render); '
                   'with --keep-renders, batches that share it render each preset once')
    p = sub.add_parser('jobs', help='print the job list (one command per run)')
    common(p)
    p = sub.add_parser('one', help='one run')
    common(p, selection_args=False)
    p.add_argument('sequence')
    p.add_argument('seed', type=int)
    p.add_argument('case')
    p = sub.add_parser('merge', help='rebuild OUT/results.csv from the run folders')
    p.add_argument('out')
    p = sub.add_parser('clean', help='remove the rendered sequences of OUT')
    p.add_argument('out')
    args = ap.parse_args()
    if args.cmd == 'run':
        if args.jobs < 1:
            die('-j must be >= 1')
        return cmd_run(args)
    if args.cmd == 'jobs':
        return cmd_jobs(args)
    if args.cmd == 'one':
        return cmd_one(args)
    if args.cmd == 'merge':
        print(f'{merge(os.path.abspath(args.out))} rows')
        return 0
    if args.cmd == 'clean':
        shutil.rmtree(os.path.join(args.out, '_render'), ignore_errors=True)
        return 0


if __name__ == '__main__':
    sys.exit(main())
