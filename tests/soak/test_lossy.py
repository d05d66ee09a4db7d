"""Soak: matches over lossy links between hosts (network namespaces, tests/netns.py) with nftables dropping
10 % and 30 % of the UDP packets at random both ways on each team's link. Every match must finish, and most
of the players' commands must still reach the simulator (percepts, commands and the strategy are reliable and
resent). The learned team's results against the random team are printed beside that; 3 short matches a loss
rate say little about them (a cycle with a lost command waits out the command timeout, so every cycle here
costs wall-clock time)."""
import json
import re
import subprocess
import sys

import pytest
from conftest import fresh_domain, played

pytestmark = [pytest.mark.node, pytest.mark.slow, pytest.mark.timeout(900)]
SEEDS = (11, 12, 13)
PLAYERS, HALF = 3, 75      # 900 commands a match: enough to tell the share that reaches the simulator


def test_matches_over_lossy_links_finish_and_the_learned_team_still_plays(tmp_path, hosts):
    for host in ('left', 'right'):
        hosts.lose(host, 10)
    table = {}
    for loss in (10, 30):
        if loss == 30:      # replace the rules: flush and set the higher rate
            for host in ('left', 'right'):
                subprocess.run([*hosts.exec(host), 'nft', 'delete', 'table', 'inet', 'loss'], check=True)
                hosts.lose(host, 30)
        procs = {}
        for seed in SEEDS:
            log = tmp_path / f'loss{loss}-seed{seed}.jsonl'
            procs[seed] = (log, subprocess.Popen(
                [*hosts.exec('sim'), sys.executable, '-m', 'il_cli.main', 'match', '--players', str(PLAYERS),
                 '--half-time', str(HALF), '--seed', str(seed), '--left', 'learned', '--right', 'random',
                 '--command-timeout', '0.1', '--log', str(log), '--json', '--no-pictures',
                 '--left-host', ' '.join(hosts.exec('left')), '--right-host', ' '.join(hosts.exec('right'))],
                text=True, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, env=hosts.env(fresh_domain())))
        w = d = l = gf = ga = 0
        reached = []
        for seed, (log, proc) in procs.items():
            out, _ = proc.communicate(timeout=400)
            result = played(proc.returncode, out)
            assert result['cycles'] == 2 * HALF, result            # the match finished
            left, right = result['score']
            w, d, l = w + (left > right), d + (left == right), l + (left < right)
            gf, ga = gf + left, ga + right
            sim_log = (log.parent / (log.stem + '.run') / 'logs' / 'sim.log').read_text()
            commands = int(re.search(r'; (\d+) commands, (\d+) late', sim_log).group(1))
            reached.append(commands / (2 * HALF * 2 * PLAYERS))
        table[f'{loss}%'] = {'matches': len(SEEDS), 'learned_wins': w, 'draws': d, 'losses': l, 'goals_for': gf,
                             'goals_against': ga, 'win_rate': round(w / len(SEEDS), 2),
                             'commands_reaching_the_sim': round(sum(reached) / len(reached), 3)}
    print(f'\nlearned vs random, {PLAYERS} v {PLAYERS}, 2 x {HALF} cycles, over lossy links:', json.dumps(table))
    # the players keep acting on what reaches them: most of their commands still arrive
    assert table['10%']['commands_reaching_the_sim'] > 0.75 and table['30%']['commands_reaching_the_sim'] > 0.5
