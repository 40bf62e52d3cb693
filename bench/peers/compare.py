#!/usr/bin/env python3
"""Critical-state figures of biax and peer runs side by side (bench/peers/README.md).

    bench/peers/compare.py LABEL=DIR [LABEL=DIR ...] [--window 0.20 0.30]

Each DIR holds a history.csv: a `biax simulate` run or a peer's (bench/peers/yade_biaxial.py).
Prints one Markdown row per run, means over the critical-state window: q/p from the loading
walls (top, right) and from the Love-Weber interior stress, the left/right wall force ratio,
the unbalanced-force ratio, the damping's net force against the top wall's (biax only), the
tangential over the normal force on the top and on the right wall (the wall friction mobilised
over the whole wall, signed: the force on the wall along +x, +y), eps_v at the end, r_m at
eps_s = 20 %, Z^m, and the run's wall-clock time (from summary.json).
"""
import csv
import json
import math
import os
import sys

NAN = float('nan')


def read(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return [{k: float(v) for k, v in r.items()} for r in rows]


def interp(rows, eps, key):
    if key not in rows[0]:
        return NAN
    for a, b in zip(rows, rows[1:]):
        if b['eps_s'] >= eps:
            s = (eps - a['eps_s']) / (b['eps_s'] - a['eps_s']) if b['eps_s'] > a['eps_s'] else 1
            return a[key] + s * (b[key] - a[key])
    return NAN


def lw_q_over_p(r):
    if 'lw_q_over_p' in r:
        return r['lw_q_over_p']
    return (r['lw_sigma_yy'] - r['lw_sigma_xx']) / (0.5 * (r['lw_sigma_yy'] + r['lw_sigma_xx']))


def left_right(r):
    if 'sigma_left' in r:
        return r['sigma_left'] / r['sigma_3']
    if r.get('right_normal_force', 0) > 0:
        return r['left_normal_force'] / r['right_normal_force']
    return NAN


def wall_shear(r, wall):
    # tangential over normal force of a wall: biax writes both forces, yade_biaxial.py the ratio
    if 'shear_' + wall in r:
        return r['shear_' + wall]
    n = r.get(wall + '_normal_force', 0)
    return r[wall + '_tangential_force'] / n if n > 0 and wall + '_tangential_force' in r else NAN


def damping_share(cs):
    # The damping's drag on the sample: its net force (x, y), averaged over the window so that
    # what remains is systematic, against the mean top wall force.
    if not cs or 'damping_force_x' not in cs[0]:
        return NAN
    n = len(cs)
    dx = sum(r['damping_force_x'] for r in cs) / n
    dy = sum(r['damping_force_y'] for r in cs) / n
    top = sum(r['top_normal_force'] for r in cs) / n
    return math.hypot(dx, dy) / top if top > 0 else NAN


def figures(folder, lo, hi):
    rows = read(os.path.join(folder, 'history.csv'))
    cs = [r for r in rows if lo - 1e-12 <= r['eps_s'] <= hi + 1e-12]
    mean = lambda f: sum(f(r) for r in cs) / len(cs) if cs else NAN
    seconds = NAN
    summary = os.path.join(folder, 'summary.json')
    if os.path.exists(summary):
        s = json.load(open(summary))
        seconds = s.get('run_seconds', s.get('seconds', NAN))
    return {'q/p walls': mean(lambda r: r['q_over_p']), 'q/p LW': mean(lw_q_over_p), 'left/right': mean(left_right),
            'unbalanced': mean(lambda r: r['unbalanced_force']), 'damping/top': damping_share(cs),
            'F_t/F_n top': mean(lambda r: wall_shear(r, 'top')), 'F_t/F_n right': mean(lambda r: wall_shear(r, 'right')),
            'eps_v end %': 100 * rows[-1]['eps_v'], 'r_m(20 %) deg': interp(rows, 0.20, 'r_m'),
            'Z^m': mean(lambda r: r.get('z_m', NAN)), 'run s': seconds}


FORMATS = {'q/p walls': '%.3f', 'q/p LW': '%.3f', 'left/right': '%.2f', 'unbalanced': '%.4f',
           'damping/top': '%.4f', 'F_t/F_n top': '%+.3f', 'F_t/F_n right': '%+.3f', 'eps_v end %': '%.2f', 'r_m(20 %) deg': '%.1f', 'Z^m': '%.2f', 'run s': '%.0f'}


def main(argv):
    lo, hi = 0.20, 0.30
    runs = []
    i = 0
    while i < len(argv):
        if argv[i] == '--window':
            lo, hi = float(argv[i + 1]), float(argv[i + 2])
            i += 3
            continue
        label, _, folder = argv[i].partition('=')
        runs.append((label, folder))
        i += 1
    if not runs:
        sys.exit(__doc__)
    keys = list(FORMATS)
    print('| run | ' + ' | '.join(keys) + ' |')
    print('|' + ' --- |' * (len(keys) + 1))
    for label, folder in runs:
        f = figures(folder, lo, hi)
        cells = ['–' if math.isnan(f[k]) else FORMATS[k] % f[k] for k in keys]
        print('| %s | ' % label + ' | '.join(cells) + ' |')


if __name__ == '__main__':
    main(sys.argv[1:])
