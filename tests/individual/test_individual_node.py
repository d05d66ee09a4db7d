"""The individual-strategy node in a running match: the learned one keeps the ball longer than the random one,
and a new team strategy on the topic changes every player's home area within one decision period."""
import json
import math
import os
import re
import subprocess
import sys

import pytest
from conftest import fresh_domain
from std_msgs.msg import String

from il_cli.processes import python_node
from il_msgs_py import contract
from il_msgs_py.messages import IndividualDecision, TeamStrategy
from il_msgs_py.qos import topic_qos

pytestmark = [pytest.mark.node, pytest.mark.slow, pytest.mark.timeout(400)]


def possession(log_path) -> float:
    """Share of play_on cycles in which a left player is the one at the ball (within 1.5 m, nearest)."""
    ours = total = 0
    for line in open(log_path):
        r = json.loads(line)
        if r['play_mode'] != 'play_on':
            continue
        b = r['ball']
        near = min(r['players'], key=lambda p: math.hypot(p['x'] - b['x'], p['y'] - b['y']))
        if math.hypot(near['x'] - b['x'], near['y'] - b['y']) < 1.5:
            total += 1
            ours += near['side'] == 'left'
    return ours / max(total, 1)


def test_learned_individual_keeps_the_ball_longer_than_random(tmp_path):
    # both matches at once: sync mode plays each the same however the two are scheduled
    procs = {}
    for policy in ('learned', 'random'):
        log = tmp_path / f'{policy}.jsonl'
        env = dict(os.environ, ROS_DOMAIN_ID=str(fresh_domain()), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
        procs[policy] = log, subprocess.Popen(
            [sys.executable, '-m', 'il_cli.main', 'match', '--players', '3', '--half-time', '150', '--seed', '1',
             '--left', 'learned', '--left-individual', policy, '--left-captain', 'fixed:half_half',
             '--right', 'scripted', '--right-captain', 'fixed:half_half', '--log', str(log), '--no-pictures'],
            env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    shares = {}
    for policy, (log, proc) in procs.items():
        out, _ = proc.communicate(timeout=380)
        assert proc.returncode == 0, out[-3000:]
        shares[policy] = possession(log)
    print(f'\nshare of the contested ball held by the left team: {shares}')
    assert shares['learned'] > shares['random'] + 0.05


def test_a_new_strategy_switches_every_players_home_area(ros_graph):
    g = ros_graph
    n = 2
    g.start('/sim', python_node('il_sim.node', 'sim', '', {
        'players_left': n, 'players_right': 0, 'seed': 1, 'command_timeout': 0.3, 'half_time': 100000,
        'wait_for_players': n, 'kick_off_wait': 100000}))
    players = g.start_players('left', n, policy='scripted', formation='defensive')
    seen = {}
    first = {}       # unum -> its first decision's cycle: a node that starts late counts a missing strategy from there

    def on_decision(msg):
        d = IndividualDecision.decode(msg)
        seen[d.unum] = (d.cycle, d.formation, d.args)
        first.setdefault(d.unum, d.cycle)
    for unum in range(1, n + 1):
        g.node.create_subscription(String, contract.decision_topic('left', unum), on_decision, topic_qos('decision'))
    from il_individual.node import STRATEGY_STALE_CYCLES
    g.spin_until(lambda: len(seen) == n and all(f == 'defensive' and c - first[u] > STRATEGY_STALE_CYCLES + 10
                                                for u, (c, f, _) in seen.items()), timeout=120,
                 what='every player in the defensive formation, past the cycles a strategy may be missing')
    for p in players:              # no captain yet: each individual node has said it plays its parameter's
        if p.name.endswith('/individual'):
            assert re.search(rb'no team strategy on /left/strategy in \d+ cycles: playing formation defensive',
                             p.log_path.read_bytes()), p.name
    strategy = g.node.create_publisher(String, contract.strategy_topic('left'), topic_qos('strategy'))
    at = max(c for c, _, _ in seen.values())
    strategy.publish(TeamStrategy(cycle=at, side='left', formation='offensive', captain=1, decided=at).encode())
    g.spin_until(lambda: all(f == 'offensive' for _, f, _ in seen.values()), timeout=30,
                 what='every player to switch to offensive')
    switched = max(c for c, _, _ in seen.values())
    print(f'switched within {switched - at} cycles')
    assert switched - at <= 100
    from il_individual import formations
    off = formations.load_dir()['offensive']
    for unum, (_, _, args) in seen.items():
        if 'x' in args:              # before the kick-off each moves to its home area of the new formation
            assert args['x'] == pytest.approx(min(off.home(unum).x, -1.0), abs=10.0)
