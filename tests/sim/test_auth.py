"""Nobody drives another's player: HMAC-tagged commands, keys only their owner can read, forged and replayed
commands refused by the simulator while the player's own still work."""
import os
import sys
from pathlib import Path

import pytest
from std_msgs.msg import String

from il_cli.processes import python_node
from il_msgs_py import auth, contract
from il_msgs_py.messages import Catch, Command, Dash, Kick, Move, Percept, SimStats, Turn, WorldState
from il_msgs_py.qos import topic_qos

HERE = Path(__file__).resolve().parent.parent


def test_sign_and_check(tmp_path):
    paths = auth.write_keys(tmp_path / 'keys', [('left', 1), ('left', 2)])
    assert oct(os.stat(paths[('left', 1)]).st_mode & 0o777) == '0o600'
    assert oct(os.stat(tmp_path / 'keys').st_mode & 0o777) == '0o700'
    k1, k2 = auth.load_key(paths[('left', 1)]), auth.load_key(paths[('left', 2)])
    cmd = auth.sign(k1, 'left', 1, Command(cycle=7, body=Dash(100.0)))
    assert auth.check(k1, 'left', 1, cmd) is None
    assert auth.check(k1, 'left', 1, Command(cycle=7, body=Dash(100.0))) == 'missing_tag'
    assert auth.check(k2, 'left', 1, cmd) == 'bad_tag'                 # another player's key
    assert auth.check(k1, 'left', 2, cmd) == 'bad_tag'                 # signed for another player
    tampered = Command(cycle=8, body=cmd.body, tag=cmd.tag)            # same tag, another cycle
    assert auth.check(k1, 'left', 1, tampered) == 'bad_tag'
    assert auth.check(k1, 'left', 1, Command.decode(cmd.encode())) is None   # survives the wire


def test_a_key_others_can_read_is_refused(tmp_path):
    path = auth.write_keys(tmp_path, [('right', 3)])[('right', 3)]
    os.chmod(path, 0o644)
    with pytest.raises(auth.KeyFileError, match='readable by others'):
        auth.load_key(path)
    with pytest.raises(auth.KeyFileError, match='No such file'):
        auth.load_key(tmp_path / 'missing.key')


@pytest.mark.node
@pytest.mark.timeout(120)
def test_forged_and_replayed_commands_are_ignored_while_the_owners_work(ros_graph, tmp_path):
    g = ros_graph
    keys = tmp_path / 'keys'
    key = auth.load_key(auth.write_keys(keys, [('left', 1)])[('left', 1)])
    g.start('/sim', python_node('il_sim.node', 'sim', '', {
        'players_left': 1, 'players_right': 0, 'seed': 1, 'command_timeout': 0.1, 'kick_off_wait': 1,
        'noise_motion': False, 'noise_turn': False, 'wait_for_players': 1, 'keys_dir': str(keys),
        'half_time': 100000}))     # no half time while forging: a 1 v 0 runs hundreds of cycles a second
    g.spin_until(lambda: '/sim' in g.node_names(), what='the sim')
    pub = g.node.create_publisher(String, contract.command_topic('left', 1), topic_qos('command'))
    box = {}

    def on_percept(msg):
        p = Percept.decode(msg)
        body = Dash(30.0) if p.play_mode != 'before_kick_off' else None
        pub.publish(auth.sign(key, 'left', 1, Command(cycle=p.cycle, body=body)).encode())
    g.node.create_subscription(String, contract.percept_topic('left', 1), on_percept, topic_qos('percept'))
    g.node.create_subscription(String, contract.WORLD_TOPIC, lambda m: box.__setitem__('w', WorldState.decode(m)),
                               topic_qos('world'))
    g.node.create_subscription(String, contract.SIM_STATS_TOPIC, lambda m: box.__setitem__('s', SimStats.decode(m)),
                               topic_qos('sim_stats'))
    g.spin_until(lambda: 'w' in box and box['w'].cycle > 5, what='the match to start')
    forger = g.start('/forger', [sys.executable, str(HERE / 'forger.py'), 'left', '1', '6'])
    g.spin_until(lambda: forger.popen.poll() is not None, timeout=30, what='the forger to finish')
    assert forger.popen.returncode == 0, ''.join(forger.tail(20))     # it sent all it meant to, and ended cleanly
    start = box['w'].players[0].x
    g.spin_until(lambda: box['w'].players[0].x > start + 2.0, what='the owner to keep moving the player')
    r = box['s'].rejected
    print(f"rejected while forging: {r}")
    assert r.get('auth:bad_tag', 0) > 20 and r.get('auth:missing_tag', 0) > 20 and r.get('auth:replay', 0) > 10
    assert box['w'].players[0].body == pytest.approx(0.0)      # 60+ forged turns of 90 degrees: none took effect


def test_a_key_file_that_is_not_text_is_a_key_file_error_naming_it(tmp_path):
    path = tmp_path / 'left-p1.key'
    path.write_bytes(b'\xff\xfe' + bytes(range(128, 160)))
    os.chmod(path, 0o600)
    with pytest.raises(auth.KeyFileError, match=f'key file {path} does not hold a hex key'):
        auth.load_key(path)


@pytest.mark.parametrize('command', [
    Command(cycle=3, body=Turn(60)),
    Command(cycle=4, body=Move(-10, 0)),
    Command(cycle=5, body=Kick(100.0, 0)),
    Command(cycle=6, body=Dash(80, -30), turn_neck=15, change_view='narrow', say='hi'),
    Command(cycle=7, body=Catch(-45), turn_neck=0.5),
], ids=['turn', 'move', 'kick', 'dash', 'catch'])
def test_a_command_with_integer_numbers_keeps_its_tag_across_the_wire(command):
    """The decoder makes every number a float: the tag must not depend on whether the sender wrote 60 or 60.0."""
    key = bytes(range(32))
    signed = auth.sign(key, 'left', 1, command)
    received = Command.decode(signed.to_json())
    assert auth.check(key, 'left', 1, received) is None
    assert auth.sign(key, 'left', 1, received).tag == signed.tag
    forged = Command.decode(signed.to_json().replace(f'"cycle":{command.cycle}', f'"cycle":{command.cycle + 1}'))
    assert auth.check(key, 'left', 1, forged) == 'bad_tag'
