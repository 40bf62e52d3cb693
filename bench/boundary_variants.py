#!/usr/bin/env python3
"""The tables of bench/boundary_variants.sh: each box variant's critical-state figures per shape,
as means (± SD) over the seeds, with its ratio to the periodic cell of the same shape and seed.

    bench/boundary_variants.py OUT --shapes circle hexagon --variants box periodic ... --seeds 1 2 3
        [--window 0.20 0.30]

Each run folder OUT/<shape>_<variant>_s<seed> is a finished `biax simulate`. Columns, means over
the critical-state window unless said:
- q/p: as the variant reports it (history.csv's q_over_p: the box.stress_measure in force);
- q/p LW: from the Love-Weber stress of the whole sample (history.csv's lw_sigma_*);
- /cell: q/p over the periodic cell's q/p, same shape and seed (the study: "slightly" above 1);
- left/right: the left wall's normal force over the right's (1: no friction carried sideways);
- platen mu: |tangential| / normal force on the top and bottom walls (the friction they mobilise);
- eps_v end %, r_m(20 %) deg, rotation ratio (small / big, at CS), Z^m, run s (summary.json).
"""
import argparse
import json
import math
import os
import statistics
import sys

# The history reader and interpolation of the peer comparison (one copy of each).
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "peers"))
from compare import interp, read as read_history  # noqa: E402

NAN = float('nan')


def q_over_p(s1, s3):
    return (s1 - s3) / (0.5 * (s1 + s3)) if s1 + s3 > 0 else NAN


def figures(folder, lo, hi):
    """The run's figures, or None when it has not finished."""
    history, summary = os.path.join(folder, 'history.csv'), os.path.join(folder, 'summary.json')
    if not (os.path.exists(history) and os.path.exists(summary)):
        return None
    rows = read_history(history)
    cs = [r for r in rows if lo - 1e-12 <= r['eps_s'] <= hi + 1e-12]
    if not cs:
        return None

    def mean(f):
        values = [f(r) for r in cs]
        values = [v for v in values if not math.isnan(v)]
        return sum(values) / len(values) if values else NAN

    walls = rows[0]['right_normal_force'] > 0
    return {
        'q/p': mean(lambda r: r['q_over_p']),
        'q/p LW': mean(lambda r: q_over_p(r['lw_sigma_yy'], r['lw_sigma_xx'])),
        'left/right': mean(lambda r: r['left_normal_force'] / r['right_normal_force']) if walls else NAN,
        'platen mu': mean(lambda r: (abs(r['top_tangential_force']) + abs(r['bottom_tangential_force'])) /
                          (r['top_normal_force'] + r['bottom_normal_force'])) if walls else NAN,
        'eps_v end %': 100 * rows[-1]['eps_v'],
        'r_m(20 %) deg': interp(rows, 0.20, 'r_m'),
        'rotation ratio': mean(lambda r: r['rotation_ratio']),
        'Z^m': mean(lambda r: r['z_m']),
        'run s': json.load(open(summary)).get('run_seconds', NAN),
    }


COLUMNS = [('q/p', '%.3f'), ('q/p LW', '%.3f'), ('/cell', '%.3f'), ('left/right', '%.2f'), ('platen mu', '%.3f'),
           ('eps_v end %', '%.2f'), ('r_m(20 %) deg', '%.1f'), ('rotation ratio', '%.2f'), ('Z^m', '%.2f'),
           ('run s', '%.0f')]


def cell(values, fmt):
    values = [v for v in values if not math.isnan(v)]
    if not values:
        return '–'
    if len(values) == 1:
        return fmt % values[0]
    return (fmt % statistics.mean(values)) + ' ± ' + (fmt % statistics.stdev(values))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('out')
    ap.add_argument('--shapes', nargs='+', default=['circle', 'hexagon'])
    ap.add_argument('--variants', nargs='+', required=True)
    ap.add_argument('--seeds', nargs='+', default=['1', '2', '3'])
    ap.add_argument('--window', nargs=2, type=float, default=[0.20, 0.30])
    a = ap.parse_args()
    lo, hi = a.window
    for shape in a.shapes:
        runs = {(v, s): figures(os.path.join(a.out, '%s_%s_s%s' % (shape, v, s)), lo, hi)
                for v in a.variants + ['periodic'] for s in a.seeds}
        print('\n%s, seeds %s, CS window eps_s %g-%g %% (mean ± SD over seeds)\n' %
              (shape, ' '.join(a.seeds), 100 * lo, 100 * hi))
        print('| variant | seeds | ' + ' | '.join(c for c, _ in COLUMNS) + ' |')
        print('|' + ' --- |' * (len(COLUMNS) + 2))
        for v in a.variants:
            done = [(s, runs[(v, s)]) for s in a.seeds if runs[(v, s)]]
            for s, f in done:
                periodic = runs[('periodic', s)]
                f['/cell'] = f['q/p'] / periodic['q/p'] if periodic else NAN
            cells = [cell([f[c] for _, f in done], fmt) for c, fmt in COLUMNS]
            print('| %s | %d | ' % (v, len(done)) + ' | '.join(cells) + ' |')


if __name__ == '__main__':
    main()
