"""`il replay FILE`: a summary of a match log, and its pictures again (PNG and GIF)."""
from __future__ import annotations

import json
from pathlib import Path

from .main import CliError


def add_parser(sub) -> None:
    p = sub.add_parser('replay', help='summarise a match log and render it again')
    p.add_argument('log', type=Path)
    p.add_argument('--render', type=Path, default=None, help='write OUT.png (snapshots) and OUT.gif (replay)')
    p.add_argument('--cycles', type=lambda v: [int(c) for c in v.split(',')], default=None,
                   help='comma-separated cycles for the PNG (default: six spread over the match)')
    p.add_argument('--view', default='left/1', help='whose view cone to draw, side/unum (default left/1)')
    p.add_argument('--json', action='store_true', help='print the summary as one JSON line')
    p.set_defaults(run=run)


def run(args) -> int:
    from .render import read_log, render, summary
    if not args.log.is_file():
        raise CliError(f'no match log at {args.log}')
    records = read_log(args.log)
    if not records:
        raise CliError(f'{args.log} holds no readable cycle')
    s = summary(records)
    if args.json:
        print(json.dumps(s, sort_keys=True))
    else:
        print(f"{args.log}: {s['cycles']} cycles, final score {s['score'][0]}:{s['score'][1]} ({s['final_play_mode']})")
        for g in s['goals']:
            print(f"  goal for {g['side']} at cycle {g['cycle']} -> {g['score']}")
        for side, counts in s['skills'].items():
            if counts:
                top = ', '.join(f'{k} {v}' for k, v in sorted(counts.items(), key=lambda kv: -kv[1]))
                print(f'  {side} skills chosen (player-cycles): {top}')
    if args.render:
        for path in render(records, args.render, args.cycles, args.view):
            print(f'wrote {path}')
    return 0
