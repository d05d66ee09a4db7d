import os
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import fresh_domain
from rclpy.qos import DurabilityPolicy, HistoryPolicy, ReliabilityPolicy

from il_msgs_py import contract as c
from il_msgs_py.messages import MESSAGES
from il_msgs_py.qos import qos_profile, topic_qos

R, BE = ReliabilityPolicy.RELIABLE, ReliabilityPolicy.BEST_EFFORT
V, TL = DurabilityPolicy.VOLATILE, DurabilityPolicy.TRANSIENT_LOCAL
EXPECTED_QOS = {  # from the contract as specified, independent of the table
    'clock': (R, V, 1), 'game': (R, TL, 1), 'world': (R, TL, 100), 'world_markers': (R, V, 1),
    'sim_stats': (R, TL, 1), 'percept': (R, V, 5), 'command': (R, V, 10), 'skill': (R, V, 5),
    'strategy': (R, TL, 10), 'world_model': (BE, V, 5), 'decision': (BE, V, 5),
    'captain_decision': (BE, V, 5)}


def test_player_namespace_and_topics():
    assert c.player_namespace('left', 3) == '/left/p3'
    assert c.percept_topic('right', 11) == '/right/p11/percept'
    assert c.command_topic('left', 1) == '/left/p1/command'
    assert c.skill_topic('left', 7) == '/left/p7/skill'
    assert c.strategy_topic('right') == '/right/strategy'
    assert c.world_model_topic('left', 2) == '/left/p2/world_model'


@pytest.mark.parametrize('side, unum', [('up', 1), ('left', 0), ('left', 12), ('left', True), ('left', 2.0),
                                        (None, 1)])
def test_player_namespace_rejects(side, unum):
    with pytest.raises(ValueError, match='side|unum'):
        c.player_namespace(side, unum)
    with pytest.raises(ValueError):
        c.strategy_topic('centre')


def test_topic_table():
    assert set(c.TOPICS) == set(EXPECTED_QOS)
    assert c.TOPICS['percept'].name_pattern.format(side='left', unum=3) == c.percept_topic('left', 3)
    assert [t.name_pattern for t in c.TOPICS.values()][:5] == [
        c.CLOCK_TOPIC, c.GAME_TOPIC, c.WORLD_TOPIC, c.WORLD_MARKERS_TOPIC, c.SIM_STATS_TOPIC]
    for spec in c.TOPICS.values():
        assert spec.qos_name in c.QOS
        assert (spec.message in MESSAGES) == (spec.msg_type_name == 'std_msgs/msg/String')


@pytest.mark.parametrize('key', sorted(EXPECTED_QOS))
def test_qos_profiles_follow_the_table(key):
    profile = topic_qos(key)
    assert (profile.reliability, profile.durability, profile.depth) == EXPECTED_QOS[key]
    assert profile.history == HistoryPolicy.KEEP_LAST
    assert qos_profile(c.TOPICS[key].qos_name) == profile


def test_simulator_side_modules_import_no_ros():
    src = Path(__file__).resolve().parents[2] / 'src' / 'il_msgs_py'
    env = dict(os.environ, PYTHONPATH=str(src))
    code = ('import il_msgs_py, il_msgs_py.messages, il_msgs_py.field, il_msgs_py.contract, sys; '
            "assert not any(m.startswith(('rclpy', 'std_msgs')) for m in sys.modules)")
    subprocess.run([sys.executable, '-c', code], env=env, check=True)


@pytest.mark.parametrize('participant', [0, 7, 119])
def test_a_domain_is_in_use_while_a_port_of_its_unicast_block_is_bound(participant):
    import socket
    domain = fresh_domain()                             # no process of this host is on it
    assert not c.domain_in_use(domain)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as holder:
        port = 7400 + 250 * domain + 10 + 2 * participant   # RTPS's well-known unicast discovery port
        assert c.discovery_port(domain, participant) == port
        holder.bind(('127.0.0.1', port))
        assert c.domain_in_use(domain)
    assert not c.domain_in_use(domain)


def test_the_free_domain_is_the_first_from_the_start_that_no_process_is_on_wrapping_round():
    import socket
    free = [d for d in range(1, 101) if not c.domain_in_use(d)]
    start = next(d for d in free if d + 1 in free and d + 2 in free)
    held = {start, start + 1, 100} & set(free)
    holders = [socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in held]
    try:
        for h, d in zip(holders, sorted(held)):
            h.bind(('127.0.0.1', c.discovery_port(d, 0)))
        assert c.free_domain(start) == start + 2
        assert c.free_domain(100) == next(d for d in free if d not in held)      # from 100 on to 1, 2, ...
    finally:
        for h in holders:
            h.close()
