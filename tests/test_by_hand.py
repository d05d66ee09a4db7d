"""The README's "Running nodes by hand": its `ros2 run` commands, as they stand there, give the same match as
`il match --players 1`, cycle for cycle."""
import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import fresh_domain, played
from match_logs import first_difference, ground_truth
from std_msgs.msg import String

from il_msgs_py import contract
from il_msgs_py.messages import WorldState
from il_msgs_py.qos import topic_qos

pytestmark = pytest.mark.node
README = Path(__file__).resolve().parents[1] / 'README.md'
CYCLES = 150


def by_hand_commands() -> list[list[str]]:
    """argv of every `ros2 run PACKAGE EXECUTABLE ...` line of the README's by-hand section, continuation lines
    joined, each EXECUTABLE being the console script that `ros2 run` would start (here: in this venv)."""
    section = README.read_text().split('## Running nodes by hand', 1)[1]
    block = re.search(r'```bash\n(.*?)```', section, re.S).group(1).replace('\\\n', ' ')
    commands = []
    for line in block.splitlines():
        if line.startswith('ros2 run '):
            _ros2, _run, _package, executable, *args = shlex.split(line, comments=True)
            commands.append([str(Path(sys.executable).parent / executable), *args])
    return commands


def test_the_readmes_commands_started_one_by_one_play_il_matchs_match(ros_graph, tmp_path):
    commands = by_hand_commands()
    assert len(commands) == 7, commands         # the simulator and, on each side, three nodes
    log = tmp_path / 'il_match.jsonl'
    env = dict(os.environ, ROS_DOMAIN_ID=str(fresh_domain()), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    reference = subprocess.Popen([sys.executable, '-m', 'il_cli.main', 'match', '--players', '1', '--cycles',
                                  str(CYCLES), '--log', str(log), '--json', '--no-pictures'], env=env, text=True,
                                 stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    try:
        worlds = {}

        def on_world(m):
            world = WorldState.decode(m).to_dict()
            del world['match']          # the simulator's match_id ('' by hand), which il match's log leaves out
            worlds.setdefault(world['cycle'], world)
        ros_graph.node.create_subscription(String, contract.WORLD_TOPIC, on_world, topic_qos('world'))
        started = [ros_graph.start(f'by_hand_{i}_{Path(argv[0]).name}', argv)   # in the README's order
                   for i, argv in enumerate(commands)]
        ros_graph.spin_until(lambda: CYCLES in worlds or any(p.popen.poll() is not None for p in started),
                             timeout=180, what=f'{CYCLES} cycles of the by-hand match')
        assert CYCLES in worlds, [(p.name, p.popen.returncode, ''.join(p.tail(5))) for p in started]
        ros_graph.processes.stop_all()
        out, _ = reference.communicate(timeout=180)
    finally:
        if reference.poll() is None:
            reference.kill()
    played(reference.returncode, out)
    assert sorted(worlds)[:CYCLES + 1] == list(range(CYCLES + 1)), 'the observer saw every cycle from 0'
    by_hand = [worlds[c] for c in range(CYCLES + 1)]
    truth = ground_truth(log)
    assert len(truth) == CYCLES + 1
    assert first_difference(by_hand, truth) is None, first_difference(by_hand, truth)
    assert 'play_on' in {t['play_mode'] for t in truth}
    assert {(p['x'], p['y']) for p in truth[-1]['players']} != {(p['x'], p['y']) for p in truth[0]['players']}
