"""What `il match` says of a node's inputs: the count every il node logs as it exits, read back from its
log, and the inputs a node took no message on (a publisher DDS never linked to it, a third-party node
publishing on the wrong topic) named at the end of the match."""
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import played
from il_cli.match import Side, inputs_without_messages
from il_cli.processes import NodeProcess, ProcessGroup
from il_msgs_py.messages import SkillRequest
from il_msgs_py.rejections import Rejections
from std_msgs.msg import String

HERE = Path(__file__).resolve().parent


def test_declared_inputs_are_counted_from_zero_and_bad_ones_by_reason():
    logged = []
    r = Rejections(logged.append, inputs=('percept', 'skill'))
    assert r.summary() == "accepted {'percept': 0, 'skill': 0}; rejected 0 by reason {}"
    good = SkillRequest(cycle=3, skill='hold', args={}).encode()
    assert r.decode(SkillRequest, good, 'skill') == SkillRequest(cycle=3, skill='hold', args={})
    assert r.decode(SkillRequest, String(data='{"v": 1, "type": "SkillRequest"}'), 'skill') is None
    assert r.summary().startswith("accepted {'percept': 0, 'skill': 1}; rejected 1 by reason {'skill:")
    assert len(logged) == 1 and logged[0].startswith('ignoring a message on skill')


def test_made_up_keys_beyond_the_cap_of_reasons_are_counted_together():
    """A sender can make up any number of unknown keys, each a reason of its own: past MAX_REASONS the new
    ones are counted as 'other', so that the counts a node keeps (and the simulator publishes) stay small."""
    r = Rejections(lambda _: None)
    for k in range(1000):
        r.decode(SkillRequest, String(data=f'{{"v":1,"type":"SkillRequest","key{k}":1}}'), 'skill')
    assert len(r.counts) == Rejections.MAX_REASONS + 1 and sum(r.counts.values()) == 1000
    assert r.counts['skill:other'] == 1000 - Rejections.MAX_REASONS and r.counts['skill:key0'] == 1


def _node(tmp_path, name, text):
    log = tmp_path / (name.strip('/').replace('/', '.') + '.log')
    log.write_text(text)
    return NodeProcess(name=name, argv=[], log_path=log)


def test_the_last_summary_in_a_log_is_read_back_and_a_log_without_one_gives_none(tmp_path):
    restarted = _node(tmp_path, '/left/p1/skills',
                      "[INFO] [1.0] [left.p1.skills]: left 1: skills ['hold']\n"
                      "[INFO] [2.0] [left.p1.skills]: accepted {'percept': 40, 'skill': 0}; rejected 0 by reason {}\n"
                      "[INFO] [3.0] [left.p1.skills]: left 1: skills ['hold']\n"
                      "[INFO] [4.0] [left.p1.skills]: accepted {'percept': 300, 'skill': 298}; rejected 1 by "
                      "reason {'skill:cycle': 1}\n")
    assert restarted.inputs_taken('/left/p1/skills') == {'percept': 300, 'skill': 298}
    killed = _node(tmp_path, '/left/p2/skills', '[WARN] [1.0] [left.p2.skills]: killed before it could say\n')
    assert killed.inputs_taken('/left/p2/skills') is None
    garbled = _node(tmp_path, '/left/p3/skills', "[INFO] [1.0] [left.p3.skills]: accepted {'percept': 3,; rejected\n")
    assert garbled.inputs_taken('/left/p3/skills') is None
    assert NodeProcess(name='/x', argv=[], log_path=tmp_path / 'absent.log').inputs_taken('/x') is None


def test_a_host_of_several_nodes_gives_each_node_its_own_summary_from_their_one_log(tmp_path):
    """il match --group: one log for a player's two nodes (il_msgs_py.host), each node's lines in its logger's name.
    A node whose name another one's begins with (p1 and p11) takes only its own."""
    log = tmp_path / 'left.log'
    log.write_text("[INFO] [1.0] [left.p1.skills]: accepted {'percept': 10, 'skill': 9}; rejected 0 by reason {}\n"
                   "[INFO] [1.0] [left.p11.skills]: accepted {'percept': 7, 'skill': 7}; rejected 0 by reason {}\n"
                   "[INFO] [1.0] [left.p1.individual]: accepted {'percept': 10}; rejected 0 by reason {}\n"
                   "[INFO] [1.0] [left.p1.individual]: waits for inputs that ran out: {'command': 2}\n")
    host = NodeProcess(name='/left', argv=[], log_path=log,
                       nodes=('/left/p1/skills', '/left/p1/individual', '/left/p11/skills'))
    assert host.describe() == '/left (3 nodes)' and NodeProcess('/sim', [], log).describe() == 'node /sim'
    assert host.inputs_taken('/left/p1/skills') == {'percept': 10, 'skill': 9}
    assert host.inputs_taken('/left/p11/skills') == {'percept': 7, 'skill': 7}
    assert host.inputs_taken('/left/p1/individual') == {'percept': 10}
    assert host.waits_ran_out('/left/p1/individual') == {'command': 2}
    assert host.waits_ran_out('/left/p1/skills') is None
    restarted = NodeProcess(name='/left', argv=[], log_path=log, nodes=host.nodes)
    group = ProcessGroup(log_dir=tmp_path, nodes=[host, NodeProcess('/sim', [], log), restarted])
    assert group.last_processes() == [(name, restarted) for name in host.nodes] + [('/sim', group.nodes[1])]


def test_inputs_without_messages_names_them_but_not_those_of_a_layer_run_as_none(tmp_path):
    nodes = [_node(tmp_path, '/left/p1/skills',
                   "[INFO] [1] [left.p1.skills]: accepted {'percept': 9, 'skill': 0}; rejected 0\n"),
             _node(tmp_path, '/left/p1/individual',
                   "[INFO] [1] [left.p1.individual]: accepted {'percept': 9, 'strategy': 9, 'command': 9}; "
                   "rejected 0\n"),
             _node(tmp_path, '/right/p1/skills',
                   "[INFO] [1] [right.p1.skills]: accepted {'percept': 9, 'skill': 0}; rejected 0\n"),
             _node(tmp_path, '/right/p1/individual',
                   "[INFO] [1] [right.p1.individual]: accepted {'percept': 0, 'strategy': 0, 'command': 9}; "
                   "rejected 0\n"),
             _node(tmp_path, '/right/p1/external', 'an external node logs what it likes\n')]
    group = ProcessGroup(log_dir=tmp_path, nodes=nodes)
    teams = [Side('left', 'learned', 'learned', 'learned', []), Side('right', 'learned', 'none', 'none', [])]
    # right runs no individual layer and no captain: nobody publishes its requests and strategy
    assert inputs_without_messages(group, teams) == {'/left/p1/skills': ['skill'], '/right/p1/individual': ['percept']}


@pytest.mark.node
@pytest.mark.slow
@pytest.mark.timeout(200)
def test_a_third_party_layer_publishing_on_the_wrong_topic_is_named_at_the_end(ros_domain, tmp_path):
    """The right side's individual layer is a third-party node with a bug: it publishes its requests on
    /right/p<n>/skil. The ROS graph is complete (every node is up), the match runs, and at the end il match
    names each right skill node that never received a request; the left side is not named."""
    wrong = f'cmd:{sys.executable} {HERE / "external_individual.py"} {{side}} {{unum}} skil'
    env = dict(os.environ, ROS_DOMAIN_ID=str(ros_domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    proc = subprocess.Popen([sys.executable, '-m', 'il_cli.main', 'match', '--players', '2', '--cycles', '60',
                             '--log', str(tmp_path / 'm.jsonl'), '--json', '--no-pictures',
                             '--right-individual', wrong],
                            env=env, text=True, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            start_new_session=True)
    try:
        out, _ = proc.communicate(timeout=180)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGINT)
            proc.communicate(timeout=30)
    result = played(proc.returncode, out)
    assert '/right/p1/skills took no valid message on skill in 60 cycles' in out
    assert '/right/p2/skills took no valid message on skill in 60 cycles' in out
    assert result['inputs_without_messages'] == {'/right/p1/skills': ['skill'], '/right/p2/skills': ['skill']}
    # a match cut short by --cycles ends in play_on; its nodes are stopped as its last cycle comes out, before
    # they could take the silence after it for a simulator gone
    for node_log in (tmp_path / 'm.run' / 'logs').glob('*.log'):
        assert 'no percept for over' not in node_log.read_text(), node_log.name
