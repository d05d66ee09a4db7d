"""`il tournament`: many matches between team configurations, several at once, with a results table.

Each match is an `il match` of its own (its own processes and its own ROS_DOMAIN_ID, one that no other match
running at the same time has, nor the tournament's own, nor one that another process of this host holds, from --domains:
by default contract.SAFE_DOMAINS), with seeds seed, seed + 1, ...
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from il_msgs_py import contract

from .main import CliError, output_folder, seed_flag
from .match import GROUPS, TEAMS, weights_folder


def add_parser(sub) -> None:
    p = sub.add_parser('tournament', help='N matches per pairing of teams, with a results table')
    p.add_argument('--pairings', default='learned:random,learned:scripted',
                   help='comma-separated LEFT:RIGHT team pairs (teams: ' + ', '.join(sorted(TEAMS)) + ')')
    p.add_argument('--matches', type=int, default=20, help='matches per pairing (default 20)')
    p.add_argument('--players', type=int, default=11, help='players a side, 1..11 (default 11)')
    p.add_argument('--half-time', type=int, default=3000, help='cycles per half (default 3000)')
    p.add_argument('--seed', type=seed_flag, default=0,
                   help="a pairing's matches have seeds SEED, SEED+1, ... (default 0)")
    p.add_argument('--jobs', type=int, default=max(1, (os.cpu_count() or 2) // 2),
                   help='matches at once (default: half the cores)')
    p.add_argument('--domains', type=domains_flag, default=contract.SAFE_DOMAINS, metavar='LIST',
                   help='ROS_DOMAIN_IDs the matches may take, e.g. 20-40,215 (default 1-100,215-231); one that '
                        'another match or process of this host holds is left for the next')
    p.add_argument('--out', type=Path, default=Path('runs/tournament'),
                   help='match logs go here (default runs/tournament)')
    for side in contract.SIDES:
        p.add_argument(f'--{side}-weights', type=Path, default=None, metavar='DIR',
                       help=f"every {side} team's learned layers from this folder (il match --{side}-weights)")
    p.add_argument('--group', choices=GROUPS, default='node',
                   help="il match --group of every match: node, a process a node; player or side, the same matches "
                        "in fewer processes (default node)")
    p.add_argument('--json', action='store_true', help='print the table as one JSON line')
    p.set_defaults(run=run)


def domains_flag(text: str) -> tuple[int, ...]:
    """argparse type of --domains: comma-separated ROS_DOMAIN_IDs and ranges A-B, each one of
    contract.SAFE_DOMAINS (the domains whose DDS ports stay out of the ephemeral range)."""
    domains: list[int] = []
    for item in text.split(','):
        low, dash, high = item.strip().partition('-')
        try:
            ids = range(int(low), int(high) + 1) if dash else (int(low),)
        except ValueError:
            raise argparse.ArgumentTypeError(f'not a ROS_DOMAIN_ID or a range A-B: {item!r}') from None
        for d in ids:
            if d not in contract.SAFE_DOMAINS:
                raise argparse.ArgumentTypeError(f'{d} is not one of 1-100, 215-231 (the domains whose DDS ports '
                                                 'stay out of the ephemeral range)')
            if d not in domains:
                domains.append(d)
    if not domains:
        raise argparse.ArgumentTypeError(f'no domain in {text!r}')
    return tuple(domains)


def pairings(text: str) -> list[tuple[str, str]]:
    out = []
    for item in text.split(','):
        left, sep, right = item.partition(':')
        if not sep or left not in TEAMS or right not in TEAMS:
            raise CliError(f'--pairings: {item!r} is not LEFT:RIGHT of known teams ({", ".join(sorted(TEAMS))})')
        if (left, right) in out:         # its matches would share seeds, logs and output files with the first's
            raise CliError(f'--pairings: {item!r} is given twice')
        out.append((left, right))
    return out


def match_result(output: str) -> dict | None:
    """The result from the output of `il match --json`: its last JSON line, printed once the match is over
    (before ROS's teardown, which on rare occasions hangs in rclpy's logging shutdown and is then ended by
    il match's watchdog, exit code 1, its traceback after that line); None when the match did not finish
    (also when it was interrupted: its line says so) or the line holds no valid score."""
    for line in reversed(output.splitlines()):
        try:
            result = json.loads(line)
            score = result['score']
        except (ValueError, KeyError, TypeError):
            continue
        if result.get('interrupted'):
            return None
        if isinstance(score, list) and len(score) == 2 and all(isinstance(g, int) and g >= 0 for g in score):
            return result
    return None


def table(results: list[dict]) -> dict:
    """Per pairing: wins, draws, losses (of the left team), goals for and against, mean goal difference with
    a 95% interval (Student's t), how many of the matches played are not their seed's own (a wait for a
    command or an input ran out, or another match shared the domain: a rerun of the tournament may differ
    there), and the folder each side's learned layers came from (left_weights, right_weights: None for the
    shipped ones)."""
    from il_skills.training.common import mean_interval     # here: numpy and tqdm, not for every il command
    rows = {}
    for r in results:
        key = f"{r['left']}:{r['right']}"
        rows.setdefault(key, []).append(r)
    out = {}
    for key, rs in rows.items():
        diffs = [r['score'][0] - r['score'][1] for r in rs if r['score'] is not None]
        n = len(diffs)
        mean, interval = mean_interval(diffs) if n else (0.0, [0.0, 0.0])
        out[key] = {'matches': len(rs), 'played': n, 'wins': sum(d > 0 for d in diffs),
                    'draws': sum(d == 0 for d in diffs), 'losses': sum(d < 0 for d in diffs),
                    'goals_for': sum(r['score'][0] for r in rs if r['score']),
                    'goals_against': sum(r['score'][1] for r in rs if r['score']),
                    'goal_diff_mean': round(mean, 3),
                    'goal_diff_interval': [round(x, 3) for x in interval],
                    'failed': len(rs) - n, 'not_reproducible': sum(r['score'] is not None and not r['reproducible']
                                                                   for r in rs),
                    **{f'{side}_weights': rs[0].get(f'{side}_weights') for side in contract.SIDES}}
    return out


def matches(args) -> list[dict]:
    """Every match of the tournament: its pairing, seed, `il match` command line, log, output file and the
    folder of each side's learned layers (None: the shipped ones). A --<side>-weights folder is checked for
    every team it is given to (il match's own check) before any match starts."""
    teams = pairings(args.pairings)
    weights = {side: getattr(args, f'{side}_weights') for side in contract.SIDES}
    for pair in teams:
        for side, team in zip(contract.SIDES, pair):
            if weights[side] is not None:
                weights_folder(side, TEAMS[team], weights[side])
    extra = [a for side, folder in weights.items() if folder is not None
             for a in (f'--{side}-weights', str(folder.resolve()))]
    jobs = []
    for left, right in teams:
        for i in range(args.matches):
            seed = args.seed + i
            log = args.out / f'{left}-vs-{right}' / f'seed{seed}.jsonl'
            argv = [sys.executable, '-m', 'il_cli.main', 'match', '--json', '--left', left, '--right', right,
                    '--seed', str(seed), '--players', str(args.players), '--half-time', str(args.half_time),
                    '--group', args.group, '--log', str(log), '--no-pictures', *extra]
            jobs.append({'left': left, 'right': right, 'seed': seed, 'argv': argv, 'log': log,
                         'out': log.with_suffix('.out'),
                         **{f'{side}_weights': None if folder is None else str(folder)
                            for side, folder in weights.items()}})
    return jobs


def run(args) -> int:
    domains = [str(d) for d in args.domains if str(d) != os.environ.get('ROS_DOMAIN_ID')]   # not the tournament's
    if not 1 <= args.jobs <= len(domains):
        raise CliError(f'--jobs must be 1..{len(domains)} (a domain of --domains for each match at once, less the '
                       f'tournament\'s own), got {args.jobs}')
    problems = []
    if args.matches < 1:
        problems.append(f'--matches must be at least 1, got {args.matches}')
    if not 1 <= args.players <= contract.MAX_PLAYERS:
        problems.append(f'--players must be 1..{contract.MAX_PLAYERS}, got {args.players}')
    if not 1 <= args.half_time <= contract.MAX_HALF_TIME:
        problems.append(f'--half-time must be 1..{contract.MAX_HALF_TIME}, got {args.half_time}')
    if problems:
        raise CliError('; '.join(problems))
    if args.seed + args.matches - 1 > contract.MAX_SEED:
        raise CliError(f'--seed {args.seed} with --matches {args.matches}: the last match\'s seed would be above '
                       'the largest, 2^63 - 1')
    jobs = matches(args)
    output_folder(args.out, '--out')
    progress = sys.stderr if args.json else sys.stdout
    results, running = [], []
    try:
        play(list(jobs), running, results, args.jobs, domains, progress)
    except KeyboardInterrupt:          # Ctrl-C, or SIGTERM (il_cli.main)
        # each match runs in a session of its own, so a terminal's Ctrl-C reaches this process alone: pass it on
        # once to each running match (il match then stops every node it started; a second SIGINT while it does
        # could cut that short) and wait for them; the finished matches still make the table
        for job in running:
            job['proc'].send_signal(signal.SIGINT)
        for job in running:
            job['proc'].wait()
        print(f'interrupted: stopped {len(running)} running match(es); {len(results)} of {len(jobs)} had finished',
              file=progress, flush=True)
        interrupted = True
    else:
        interrupted = False
    t = table(results)
    if args.json:
        print(json.dumps(t, sort_keys=True))
    else:
        print(f"{'pairing':24s} {'W':>3s} {'D':>3s} {'L':>3s} {'GF':>4s} {'GA':>4s}  goal diff (95% interval)")
        for key, r in t.items():
            lo, hi = r['goal_diff_interval']
            print(f"{key:24s} {r['wins']:3d} {r['draws']:3d} {r['losses']:3d} {r['goals_for']:4d} "
                  f"{r['goals_against']:4d}  {r['goal_diff_mean']:+.2f} [{lo:+.2f}, {hi:+.2f}]"
                  + (f"  ({r['failed']} failed)" if r['failed'] else '')
                  + (f"  ({r['not_reproducible']} not reproducible)" if r['not_reproducible'] else ''))
        for side in contract.SIDES:
            if getattr(args, f'{side}_weights') is not None:
                print(f"{side} teams' learned layers from {getattr(args, f'{side}_weights')} (--{side}-weights)")
    return 130 if interrupted else 0


def play(pending: list, running: list, results: list, at_once: int, domains: list[str], progress) -> None:
    """Start the pending matches, at most `at_once` at a time, each in a domain of its own from `domains`, until
    all have finished; `running` and `results` are kept up to date (the caller stops what is running on
    Ctrl-C). A match that finds its domain held by another match (il match's exit code EXIT_DOMAIN_TAKEN: it
    played nothing) is started again on another, and that domain is not taken again. Nor is one that a process
    of this host is found on before a match would start there (contract.domain_in_use: a test run, a `ros2`
    command, another tournament)."""
    total, start = len(pending), time.monotonic()
    held = set()                # domains another match or process was found on

    def free() -> str | None:
        for d in domains:
            if d in held or any(j['domain'] == d for j in running):
                continue
            if not contract.domain_in_use(int(d)):
                return d
            held.add(d)
            print(f'ROS_DOMAIN_ID={d} has DDS participants on this host: not taken', file=progress, flush=True)
        return None

    while pending or running:
        while pending and len(running) < at_once and (domain := free()) is not None:
            job = pending.pop(0)
            job['log'].parent.mkdir(parents=True, exist_ok=True)
            job['domain'] = domain
            # its output to a file, not a pipe read at the end: a long match's progress lines would fill a pipe
            with open(job['out'], 'w') as out:
                job['proc'] = subprocess.Popen(job['argv'], env=dict(os.environ, ROS_DOMAIN_ID=job['domain']),
                                               stdout=out, stderr=subprocess.STDOUT, start_new_session=True)
            running.append(job)
            print(f"started {job['left']} v {job['right']} seed {job['seed']} on ROS_DOMAIN_ID={job['domain']}",
                  file=progress, flush=True)
        if pending and not running:         # the loop above started none: no domain was free
            raise CliError('every domain of --domains is held by another match or process '
                           f'({", ".join(sorted(held, key=int))}): '
                           f'{len(pending)} match(es) not played')
        for job in list(running):
            if job['proc'].poll() is None:
                continue
            running.remove(job)
            code = job['proc'].returncode
            if code == contract.EXIT_DOMAIN_TAKEN:
                held.add(job['domain'])
                pending.insert(0, job)
                print(f"ROS_DOMAIN_ID={job['domain']} is held by another match: {job['left']} v {job['right']} seed "
                      f"{job['seed']} again on another domain", file=progress, flush=True)
                continue
            result = match_result(job['out'].read_text(errors='replace'))
            score = result['score'] if result is not None else None
            reproducible = result is not None and not result.get('waits_ran_out') and \
                result.get('shared_domain_from_cycle') is None
            results.append({'left': job['left'], 'right': job['right'], 'seed': job['seed'], 'score': score,
                            'reproducible': reproducible,
                            **{f'{side}_weights': job[f'{side}_weights'] for side in contract.SIDES}})
            see = f"(see {job['out']})"
            if score is None:
                outcome = f'FAILED {see}'
            else:
                outcome = '%d:%d' % tuple(score)
                if not reproducible:
                    outcome += f'  (not reproducible from its seed: waits ran out {see})'
                if code:        # played to the end all the same: ROS's teardown after the result failed
                    outcome += f'  (il match exited with code {code} after the match {see})'
            print(f"[{len(results)}/{total}] {job['left']} v {job['right']} seed {job['seed']}: {outcome}"
                  f"  ({time.monotonic() - start:.0f} s)", file=progress, flush=True)
        time.sleep(0.2)
