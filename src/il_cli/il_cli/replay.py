"""`il replay FILE`: a summary of a match log, and its pictures again (PNG and GIF)."""
from __future__ import annotations

import json
import sys
from pathlib import Path

from .main import CliError, int_list_flag, output_folder, render_flag


def add_parser(sub) -> None:
    p = sub.add_parser('replay', help='summarise a match log and render it again')
    p.add_argument('log', type=Path)
    p.add_argument('--render', type=render_flag, default=None, metavar='OUT',
                   help='write OUT.png (snapshots) and OUT.gif (replay)')
    p.add_argument('--cycles', type=int_list_flag, default=None,
                   help='comma-separated cycles for the PNG (default: six spread over the match)')
    p.add_argument('--view', default='left/1', help='whose view cone to draw, side/unum (default left/1)')
    p.add_argument('--json', action='store_true', help='print the summary as one JSON line')
    p.set_defaults(run=run)


def run(args) -> int:
    from .render import read_log, render, summary
    if not args.log.is_file():
        raise CliError(f'no match log at {args.log}')
    records, skipped = read_log(args.log)
    if not records:
        raise CliError(f'{args.log} holds no readable cycle')
    if skipped:
        print(f'{args.log}: skipped {skipped} line(s) that are not a cycle\'s record', file=sys.stderr)
    if args.render:
        _check_render_flags(args, records)
        output_folder(args.render.parent, '--render')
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
        print(f"  ground truth sha256 (every cycle's state, score and play mode): {s['ground_truth_sha256']}")
    if args.render:
        try:
            written = render(records, args.render, args.cycles, args.view)
        except OSError as e:     # past the folder's check: a folder in the way of a file, a disk full meanwhile
            raise CliError(f'--render: cannot write {e.filename or args.render}: {e.strerror or e}') from None
        for path in written:
            print(f'wrote {path}')
    return 0


def _check_render_flags(args, records: list[dict]) -> None:
    """--cycles must be cycles the log holds and --view one of its players (else nothing would be drawn)."""
    held = {r['cycle'] for r in records}
    missing = [c for c in args.cycles or [] if c not in held]
    if missing:
        raise CliError(f"--cycles: the log holds cycles {min(held)}..{max(held)}, not {missing}")
    players = [f'{side}/{unum}' for side, unum in sorted({(p['side'], p['unum']) for p in records[0]['players']})]
    if args.view not in players:
        raise CliError(f'--view: {args.view!r} is not a player of this match (side/unum, e.g. left/1: '
                       f'{", ".join(players)})')
