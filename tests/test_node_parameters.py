"""What `ros2 param list` and `ros2 param get` show of each node started by hand with its defaults: the
parameters the READMEs document, and waits that tolerate what `il match` tolerates (a match started node by
node, as the README's "Running nodes by hand", reproduces its seed through the same stalls)."""
from rclpy.parameter import parameter_value_to_python
from rclpy.parameter_client import AsyncParameterClient

from il_cli.main import build_parser
from il_cli.processes import python_node

# (fully qualified node name, module, node name, namespace, parameters given): one player's nodes and the
# simulator, given only what the README's commands give; the simulator waits for the right's player, which is
# not started, so that it answers for as long as the test asks (a match would end, and the simulator with it)
NODES = (
    ('/sim', 'il_sim.node', 'sim', '', {'players_left': 1, 'players_right': 1, 'wait_for_players': 2}),
    ('/left/p1/skills', 'il_skills.node', 'skills', '/left/p1', {'side': 'left', 'unum': 1}),
    ('/left/p1/individual', 'il_individual.node', 'individual', '/left/p1', {'side': 'left', 'unum': 1}),
    ('/left/captain', 'il_team.node', 'captain', '/left', {'side': 'left', 'captain': 1}),
)
DOCUMENTED = {
    '/sim': {'players_left', 'players_right', 'mode', 'cycle_period', 'command_timeout', 'seed', 'half_time',
             'wait_for_players', 'wait_for_readers', 'keys_dir'},
    '/left/p1/skills': {'side', 'unum', 'weights_dir', 'key_file', 'mode', 'input_timeout'},
    '/left/p1/individual': {'side', 'unum', 'policy', 'formation', 'formations_dir', 'weights_dir', 'seed', 'mode',
                            'input_timeout'},
    '/left/captain': {'side', 'captain', 'policy', 'policy_path', 'decision_period', 'formations_dir', 'seed', 'mode',
                      'input_timeout'},
}


def test_nodes_started_by_hand_list_their_parameters_and_wait_as_long_as_il_match(ros_graph):
    for name, module, node_name, namespace, params in NODES:
        ros_graph.start(name, python_node(module, node_name, namespace, params))
    match_defaults = build_parser().parse_args(['match'])
    for name, *_ in NODES:
        client = AsyncParameterClient(ros_graph.node, name)
        ros_graph.spin_until(client.services_are_ready, timeout=60, what=f'the parameter services of {name}')
        listed = set(ros_graph.answer(client.list_parameters, f'{name} parameter list').result.names)
        assert DOCUMENTED[name] <= listed, (name, DOCUMENTED[name] - listed)
        timeout = 'command_timeout' if name == '/sim' else 'input_timeout'
        (value,) = ros_graph.answer(lambda: client.get_parameters([timeout]), f'{name} {timeout}').values
        seconds = parameter_value_to_python(value)
        if name == '/sim':
            assert seconds == match_defaults.command_timeout, 'a by-hand simulator waits as long as il match'
        elif name.endswith('/skills'):      # il match's skill nodes wait three quarters of it, in sync mode
            assert seconds == match_defaults.command_timeout * 3 / 4, name
        else:                               # and its other player nodes half of it
            assert seconds == match_defaults.command_timeout / 2, name
