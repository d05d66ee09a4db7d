"""Faults survived: the simulator killed and resumed from its checkpoint; players notice and hold still."""
import signal
import time

import pytest
from std_msgs.msg import String

from il_cli.processes import python_node
from il_msgs_py import contract
from il_msgs_py.messages import WorldState
from il_msgs_py.node_main import STALE_S
from il_msgs_py.qos import topic_qos
from il_sim.core.sim import Simulator

pytestmark = [pytest.mark.node, pytest.mark.timeout(240)]


def test_checkpoint_round_trip_keeps_everything(tmp_path):
    sim = Simulator(batch=1, n_left=2, n_right=2, seed=4)
    sim.world.score[0] = (2, 1)
    sim.world.cycle[0] = 1234
    sim.save(tmp_path / 'game.ckpt')
    back = Simulator.load(tmp_path / 'game.ckpt')
    assert back.world.score[0].tolist() == [2, 1] and int(back.world.cycle[0]) == 1234
    assert back.rng.random() == sim.rng.random()                  # the same future
    (tmp_path / 'bad.ckpt').write_bytes(b'garbage')
    with pytest.raises(ValueError, match='cannot read it'):
        Simulator.load(tmp_path / 'bad.ckpt')


def test_sim_killed_players_notice_and_a_new_sim_resumes(ros_graph, tmp_path):
    g = ros_graph
    ckpt = tmp_path / 'game.ckpt'
    # all four percept readers matched before cycle 0, as il match has it
    sim_params = {'players_left': 1, 'players_right': 1, 'seed': 5, 'command_timeout': 0.3, 'half_time': 100000,
                  'wait_for_players': 2, 'wait_for_readers': 4, 'checkpoint': str(ckpt), 'checkpoint_period': 20,
                  'resume': True}
    sim = g.start('/sim', python_node('il_sim.node', 'sim', '', sim_params))
    players = [p for side in contract.SIDES for p in g.start_players(side, 1, policy='scripted')]
    worlds = {}
    after_kill = []

    def on_world(m):
        worlds['w'] = WorldState.decode(m)
        if 'killed' in worlds:
            after_kill.append(worlds['w'].cycle)
    g.node.create_subscription(String, contract.WORLD_TOPIC, on_world, topic_qos('world'))
    # a node that never had a percept has nothing to go stale: every node must have acted on one (a skill node
    # sends a command, an individual node a decision) before the kill. The sim's writer matching a reader is
    # not enough: on a loaded machine a skill node once had no percept in the whole 70 cycles (under a second)
    acted = set()
    for side in contract.SIDES:
        for key, topic in (('command', contract.command_topic(side, 1)),
                           ('decision', contract.decision_topic(side, 1))):
            g.node.create_subscription(String, topic, lambda _m, k=(side, key): acted.add(k), topic_qos(key))
    g.spin_until(lambda: len(acted) == 4 and 'w' in worlds and worlds['w'].cycle > 70, timeout=120,
                 what='70 cycles with every skill and individual node acting')
    sim.popen.send_signal(signal.SIGKILL)
    sim.popen.wait()
    killed_at = worlds['w'].cycle
    g.executor.spin_once(timeout_sec=0.2)
    worlds['killed'] = True
    t0 = time.monotonic()
    noticed = {}

    def all_noticed() -> bool:
        for p in players:
            text = p.log_path.read_bytes()
            if p.name not in noticed and (b'is the simulator gone' in text or b'world model is stale' in text):
                noticed[p.name] = time.monotonic() - t0
        return len(noticed) == len(players)
    g.spin_until(all_noticed, timeout=10, what='players to notice')
    print('players noticed the simulator gone after ' + ', '.join(f'{n} {s:.2f} s' for n, s in noticed.items()))
    # each node's timer (every STALE_S / 4) says it once STALE_S has passed with no percept: about 0.9 s here,
    # once 2.1 s on a loaded CI machine; the slack keeps this a check of the rule, not of the machine's speed
    assert max(noticed.values()) < STALE_S + 3.0, noticed
    time.sleep(1.5)
    for p in players:
        text = p.log_path.read_bytes()
        assert text.count(b'is the simulator gone') + text.count(b'world model is stale') == 1   # said once
        assert p.popen.poll() is None
    end = time.monotonic() + 1.0                      # drain what the old sim had sent
    while time.monotonic() < end:
        g.executor.spin_once(timeout_sec=0.05)
    killed_at = max([killed_at] + after_kill)     # the last cycle seen; the sim may have gone further
    saved = int(Simulator.load(ckpt).world.cycle[0])
    assert saved % 20 == 0 and saved >= killed_at - 20   # no older than one checkpoint period
    after_kill.clear()
    new_sim = g.start('/sim', python_node('il_sim.node', 'sim', '', sim_params))
    g.spin_until(lambda: after_kill, timeout=60, what='the new sim')
    print(f'last seen cycle {killed_at}, checkpoint at cycle {saved}, first seen from the new sim {after_kill[0]}')
    assert f'at cycle {saved},'.encode() in new_sim.log_path.read_bytes()     # the sim says where it resumed
    assert min(after_kill) >= saved                       # worlds go on from the checkpoint, not from kick-off
    g.spin_until(lambda: worlds['w'].cycle > saved + 30, timeout=60, what='play to go on after the resume')


def test_captain_killed_players_keep_the_strategy_and_take_a_new_captains(ros_graph):
    from il_msgs_py.messages import IndividualDecision
    g = ros_graph
    n = 2
    g.start('/sim', python_node('il_sim.node', 'sim', '', {
        'players_left': n, 'players_right': 0, 'seed': 1, 'command_timeout': 0.3, 'half_time': 100000,
        'wait_for_players': n}))
    players = g.start_players('left', n, policy='scripted', formation='half_half')
    captain_params = {'side': 'left', 'captain': 1, 'decision_period': 20}
    cap = g.start('/left/captain', python_node('il_team.node', 'captain', '/left',
                                               {**captain_params, 'policy': 'fixed:offensive'}))
    seen = {}
    for unum in range(1, n + 1):
        g.node.create_subscription(String, contract.decision_topic('left', unum), lambda m: seen.__setitem__(
            IndividualDecision.decode(m).unum, IndividualDecision.decode(m)), topic_qos('decision'))
    g.spin_until(lambda: len(seen) == n and all(d.formation == 'offensive' for d in seen.values()), timeout=120,
                 what='the captain\'s offensive formation')
    # a player may have it from the captain's say before DDS has linked it to the latched topic (each reader is
    # matched on its own): 100 cycles more, so that every player has taken the strategy from the topic too
    at = max(d.cycle for d in seen.values())
    g.spin_until(lambda: min(d.cycle for d in seen.values()) > at + 100, timeout=60, what='100 cycles with captain')
    cap.popen.send_signal(signal.SIGKILL)
    cap.popen.wait()
    at = max(d.cycle for d in seen.values())
    g.spin_until(lambda: min(d.cycle for d in seen.values()) > at + 60, timeout=60, what='60 cycles without captain')
    assert all(d.formation == 'offensive' for d in seen.values())      # the last strategy is kept
    for p in players:                                                   # and each individual node says so
        if p.name.endswith('/individual'):
            assert b'no team strategy on /left/strategy since cycle' in p.log_path.read_bytes(), p.name
    g.start('/left/captain', python_node('il_team.node', 'captain', '/left',
                                         {**captain_params, 'policy': 'fixed:defensive'}))
    g.spin_until(lambda: all(d.formation == 'defensive' for d in seen.values()), timeout=60,
                 what='the new captain\'s first broadcast to be taken')
