"""`il bench ...`: speed benchmarks, each printed as a ratio against a baseline measured in the same run."""
from __future__ import annotations

import json
import sys


def add_parser(sub) -> None:
    p = sub.add_parser('bench', help='benchmarks (speed against a baseline measured in the same run)')
    which = p.add_subparsers(dest='bench', required=True, metavar='BENCH')
    s = which.add_parser('sim', help='world-steps/s of the vectorised core against a naive per-world loop')
    s.add_argument('--seconds', type=float, default=1.0, help='measuring time per configuration')
    s.add_argument('--batches', type=lambda v: [int(x) for x in v.split(',')], default=None,
                   help='comma-separated batch sizes (default 1,64,1024,4096)')
    s.add_argument('--json', action='store_true', help='print one JSON line {"results": [...]}')
    s.set_defaults(run=run_sim)


TARGETS = {(1, False): 2_000_000, (11, False): 100_000, (1, True): 200_000, (11, True): 20_000}


def run_sim(args) -> int:
    from il_sim import bench

    def show(row):
        target = TARGETS.get((row['players_per_side'], row['percepts'])) if row['batch'] == 4096 else None
        print(f"{row['players_per_side']:2d} v {row['players_per_side']:<2d} B={row['batch']:5d} "
              f"{'physics+percepts' if row['percepts'] else 'physics only    '} "
              f"{row['world_steps_per_s']:>13,.0f} world-steps/s  naive {row['naive_world_steps_per_s']:>9,.0f}"
              f"  x{row['ratio']:<8.1f}" + (f"  target {target:,}" if target else ''),
              file=sys.stderr if args.json else sys.stdout, flush=True)

    results = bench.run(batches=args.batches or bench.BATCHES, seconds=args.seconds, progress=show)
    if args.json:
        print(json.dumps({'results': results}))
    return 0
