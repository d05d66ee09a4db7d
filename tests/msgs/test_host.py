"""il_msgs_py.host: several nodes in one process, each with its own name, namespace and parameters (what
`il match --group` starts), and clear errors for a bad argument or a node that cannot start."""
import os
import signal
import subprocess

import pytest
from rclpy.parameter import parameter_value_to_python
from rclpy.parameter_client import AsyncParameterClient

from il_cli.processes import NodeSpec, host_argv
from il_msgs_py import host


def test_the_arguments_name_each_node_and_its_own_ros_arguments():
    assert host.parse(['a.b:C', '--ros-args', '-p', 'x:=1', '--', 'a.b:D', 'e:F', '--ros-args', '-r', '__ns:=/n']) == [
        ('a.b:C', ['--ros-args', '-p', 'x:=1']), ('a.b:D', []), ('e:F', ['--ros-args', '-r', '__ns:=/n'])]
    for bad, said in (([], 'names no node'), (['il_skills.node'], "expected MODULE:CLASS, got 'il_skills.node'"),
                      (['--ros-args', '-p', 'x:=1'], "got '--ros-args'"), (['a:B', '-p'], "got '-p'")):
        with pytest.raises(host.HostArgumentError, match=said):
            host.parse(bad)


def test_a_class_that_is_not_there_or_not_a_node_is_one_line_and_exit_code_2(capsys):
    for target, said in (('il_no_such_module:X', 'cannot import il_no_such_module'),
                         ('il_skills.node:NoSuchNode', 'il_skills.node has no NoSuchNode'),
                         ('il_skills.node:REQUEST_STALE_CYCLES', 'not an rclpy Node class')):
        assert host.main([target]) == 2
        err = capsys.readouterr().err
        assert err.startswith(f'il_msgs_py host: {target}: {said}') and err.count('\n') == 1, err


def test_a_node_that_cannot_start_is_one_line_naming_it_and_exit_code_1(ros_domain, tmp_path):
    """As its own process would say it (il_msgs_py.node_main.host): the node built before it is torn down."""
    argv = host_argv([NodeSpec('/left/p1/individual', 'il_individual.node:IndividualNode', 'individual', '/left/p1',
                               {'side': 'left', 'unum': 1}),
                      NodeSpec('/left/p2/skills', 'il_skills.node:SkillNode', 'skills', '/left/p2',
                               {'side': 'left', 'unum': 2, 'weights_dir': str(tmp_path / 'none')})])
    done = subprocess.run(argv, capture_output=True, text=True, timeout=60,
                          env=dict(os.environ, ROS_DOMAIN_ID=str(ros_domain)))
    assert done.returncode == 1, done.stderr
    said = [line for line in done.stderr.splitlines() if not line.startswith('[')]     # but the nodes' logging
    assert len(said) == 1 and said[0].startswith('il_skills.node:SkillNode: '), done.stderr
    assert str(tmp_path / 'none') in said[0]
    bad = host_argv([NodeSpec('/left/p1/skills', 'il_skills.node:SkillNode', 'skills', '/left/p1', {'unum': 0})])
    done = subprocess.run(bad, capture_output=True, text=True, timeout=60,
                          env=dict(os.environ, ROS_DOMAIN_ID=str(ros_domain)))
    assert done.returncode == 2 and done.stderr.startswith('il_skills.node:SkillNode: bad parameter: '), done.stderr
    assert done.stderr.count('\n') == 1


@pytest.mark.node
def test_hosted_nodes_are_each_in_the_ros_graph_with_their_own_parameters(ros_graph):
    """`ros2 node list` and `ros2 param get` see the nodes of one host as they would see a process each; on
    Ctrl-C the host exits cleanly and each node logs its own counts."""
    specs = [NodeSpec(f'/right/p{u}/skills', 'il_skills.node:SkillNode', 'skills', f'/right/p{u}',
                      {'side': 'right', 'unum': u}) for u in (1, 2)]
    specs.append(NodeSpec('/right/captain', 'il_team.node:CaptainNode', 'captain', '/right',
                          {'side': 'right', 'captain': 2, 'policy': 'fixed:defensive'}))
    process = ros_graph.start('/right', host_argv(specs))
    ros_graph.spin_until(lambda: {s.name for s in specs} <= ros_graph.node_names(), timeout=60, what='the nodes')
    for spec in specs:
        client = AsyncParameterClient(ros_graph.node, spec.name)
        ros_graph.spin_until(client.services_are_ready, timeout=60, what=f'the parameter services of {spec.name}')
        answer = ros_graph.answer(lambda: client.get_parameters(list(spec.params)), f'the parameters of {spec.name}')
        got = [parameter_value_to_python(v) for v in answer.values]
        assert got == list(spec.params.values()), spec.name
    process.popen.send_signal(signal.SIGINT)
    assert process.popen.wait(timeout=30) == 0
    log = process.log_path.read_text()
    for logger in ('right.p1.skills', 'right.p2.skills', 'right.captain'):
        assert f'[{logger}]: accepted {{' in log, log[-2000:]
