"""The skill node as its own process: a scripted 'individual' (this test) asks for each skill in turn and the
commands reach the simulator. Also: the node runs without torch, and bad weights stop it with one clear line."""
import subprocess
import sys

import pytest
from std_msgs.msg import String

from il_cli.processes import python_node
from il_msgs_py import contract
from il_msgs_py.messages import Command, SimStats, SkillRequest, WorldModelSummary, WorldState
from il_msgs_py.qos import topic_qos
from il_skills.node import REQUEST_STALE_CYCLES

pytestmark = [pytest.mark.node, pytest.mark.timeout(180)]


def test_the_skill_node_and_every_skill_it_loads_never_import_torch():
    code = ('import sys, il_skills.node as n; from il_skills.skills import registry; s = registry(); '
            'assert "torch" not in sys.modules, "torch imported"; print(sorted(s))')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    for skill in ('intercept', 'shoot', 'pass', 'dribble', 'anticipate', 'mark', 'clear', 'go_to', 'move', 'hold'):
        assert f"'{skill}'" in out.stdout


def test_corrupt_weights_stop_the_node_naming_the_file(tmp_path):
    from il_skills import nets
    for f in nets.WEIGHTS_DIR.glob('*.npz'):
        (tmp_path / f.name).write_bytes(f.read_bytes())
    (tmp_path / 'dribble.npz').write_bytes(b'not a zip file')
    out = subprocess.run(python_node('il_skills.node', 'skills', '/left/p1', {'weights_dir': str(tmp_path)}),
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 1
    assert 'dribble.npz' in out.stderr and 'il train dribble' in out.stderr
    assert 'Traceback' not in out.stderr


def test_each_requested_skill_drives_the_player(ros_graph):
    g = ros_graph
    g.start('/sim', python_node('il_sim.node', 'sim', '', {
        'players_left': 2, 'players_right': 1, 'seed': 2, 'command_timeout': 0.3, 'kick_off_wait': 100000,
        'wait_for_players': 1, 'half_time': 100000}))
    # this test is the individual-strategy node: a request every cycle, stamped with the next cycle
    skills = g.start('/left/p1/skills', python_node('il_skills.node', 'skills', '/left/p1',
                                                    {'side': 'left', 'unum': 1, 'input_timeout': 0.1}))
    g.spin_until(lambda: {'/sim', '/left/p1/skills'} <= g.node_names(), timeout=60, what='nodes up')
    box = {'commands': [], 'asked': None, 'served': []}
    requests = g.node.create_publisher(String, contract.skill_topic('left', 1), topic_qos('skill'))

    def on_summary(m):
        summary = box['summary'] = WorldModelSummary.decode(m)
        box['served'].append((summary.cycle, summary.skill))
        if box['asked'] is not None:
            box['last_request'] = summary.cycle + 1
            requests.publish(SkillRequest(cycle=summary.cycle + 1, skill=box['asked'][0],
                                          args=box['asked'][1]).encode())
    g.node.create_subscription(String, contract.command_topic('left', 1),
                               lambda m: box['commands'].append(Command.decode(m)), topic_qos('command'))
    g.node.create_subscription(String, contract.world_model_topic('left', 1), on_summary, topic_qos('world_model'))
    g.node.create_subscription(String, contract.WORLD_TOPIC,
                               lambda m: box.__setitem__('world', WorldState.decode(m)), topic_qos('world'))
    g.node.create_subscription(String, contract.SIM_STATS_TOPIC,
                               lambda m: box.__setitem__('stats', SimStats.decode(m)), topic_qos('sim_stats'))
    g.spin_until(lambda: requests.get_subscription_count() > 0, what='the skill node to subscribe')

    def ask(skill, args, expect, cycles=8):
        box['commands'].clear()
        box['asked'] = (skill, args)
        g.spin_until(lambda: len(box['commands']) >= cycles and box.get('summary') is not None
                     and box['summary'].skill == skill, timeout=30, what=f'{skill} commands')
        kinds = {type(c.body).__name__.lower() if c.body else 'none' for c in box['commands'][-cycles + 2:]}
        assert kinds & expect, f'{skill}: sent {kinds}, expected some of {expect}'

    # the whole test runs before the kick-off (the referee waits): `move` is obeyed, and players may run
    ask('move', {'x': -10.0, 'y': 5.0}, {'move'}, cycles=3)
    g.spin_until(lambda: 'world' in box and (box['world'].players[0].x, box['world'].players[0].y) == (-10.0, 5.0),
                 what='the move to take effect')
    ask('go_to', {'x': -20.0, 'y': 5.0}, {'dash', 'turn'}, cycles=20)
    assert box['world'].players[0].x < -10.5            # it ran from the move spot towards -20
    ask('intercept', {}, {'dash', 'turn', 'none'})
    ask('mark', {}, {'dash', 'turn', 'none'})
    ask('anticipate', {}, {'dash', 'turn', 'none'})
    # the requests stop (an individual-strategy node gone): the last one is served for REQUEST_STALE_CYCLES
    # more cycles, then the player holds, and the node says so once
    box['asked'] = None
    g.spin_until(lambda: box['summary'].cycle > box['last_request'] + REQUEST_STALE_CYCLES + 5, timeout=30,
                 what='cycles without requests')
    after = [(c, skill) for c, skill in box['served'] if c > box['last_request']]
    assert {skill for c, skill in after if c <= box['last_request'] + REQUEST_STALE_CYCLES} == {'anticipate'}
    assert {skill for c, skill in after if c > box['last_request'] + REQUEST_STALE_CYCLES} == {'hold'}
    assert skills.log_path.read_text().count(f'no skill request since cycle {box["last_request"]}') == 1
    ask('hold', {}, {'turn', 'none'})
    assert box['stats'].commands_applied > 40
