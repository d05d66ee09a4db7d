"""The simulator node and one scripted player per side, as separate processes, seen through the ROS graph;
the node's start-up (resume, replay protection) also built in the test's own process."""
import json
import re
import shutil
import signal
import time

import pytest
import rclpy
from std_msgs.msg import String

from il_cli.processes import python_node
from il_msgs_py import auth, contract
from il_msgs_py.messages import Command, Dash, Percept, SimStats, Turn, WorldState
from il_msgs_py.qos import topic_qos
from il_sim.core.physics import Actions
from il_sim.core.sim import Simulator
from il_sim.node import MALFORMED_OTHER, MAX_MALFORMED_REASONS, SimNode

pytestmark = [pytest.mark.node, pytest.mark.timeout(120)]


def start_match(graph, players=1, extra=None):
    params = {'players_left': players, 'players_right': players, 'seed': 1, 'half_time': 100000,
              'command_timeout': 0.2, 'wait_for_players': 2 * players, **(extra or {})}
    graph.start('/sim', python_node('il_sim.node', 'sim', '', params))
    for side in contract.SIDES:
        for unum in range(1, players + 1):
            ns = contract.player_namespace(side, unum)
            graph.start(f'{ns}/chase', python_node('il_skills.chase', 'chase', ns,
                                                   {'side': side, 'unum': unum}))


def latest(graph, topic, cls, key):
    box = {}
    graph.node.create_subscription(String, topic, lambda m: box.__setitem__(key, cls.decode(m)), topic_qos(key))
    return box


def drive_left_1(graph, **extra):
    """A 1 v 0 simulator whose one player, left 1, the test drives: the publisher on its command topic."""
    graph.start('/sim', python_node('il_sim.node', 'sim', '', {
        'players_left': 1, 'players_right': 0, 'seed': 1, 'command_timeout': 0.2, 'kick_off_wait': 1,
        'noise_motion': False, 'wait_for_players': 1, **extra}))
    graph.spin_until(lambda: '/sim' in graph.node_names(), what='the sim')
    return graph.node.create_publisher(String, contract.command_topic('left', 1), topic_qos('command'))


def test_contracted_topics_percepts_commands_and_garbage(ros_graph):
    g = ros_graph
    start_match(g)
    expected_nodes = {'/sim', '/left/p1/chase', '/right/p1/chase'}
    g.spin_until(lambda: expected_nodes <= g.node_names(), what='all nodes up')

    # every contracted topic exists with its contracted type
    types = {
        contract.CLOCK_TOPIC: 'rosgraph_msgs/msg/Clock', contract.GAME_TOPIC: 'std_msgs/msg/String',
        contract.WORLD_TOPIC: 'std_msgs/msg/String', contract.WORLD_MARKERS_TOPIC: 'visualization_msgs/msg/MarkerArray',
        contract.SIM_STATS_TOPIC: 'std_msgs/msg/String',
        contract.percept_topic('left', 1): 'std_msgs/msg/String',
        contract.percept_topic('right', 1): 'std_msgs/msg/String',
        contract.command_topic('left', 1): 'std_msgs/msg/String',
        contract.command_topic('right', 1): 'std_msgs/msg/String',
    }

    def all_topics():
        found = dict(g.node.get_topic_names_and_types())
        return all(t in found and want in found[t] for t, want in types.items())
    g.spin_until(all_topics, what='every contracted topic with its type')
    for spec in contract.TOPICS.values():
        assert spec.msg_type_name in set(types.values()) | {'std_msgs/msg/String'}

    # percepts arrive, decode, and name the player they are for
    percepts = latest(g, contract.percept_topic('left', 1), Percept, 'percept')
    worlds = latest(g, contract.WORLD_TOPIC, WorldState, 'world')
    stats = latest(g, contract.SIM_STATS_TOPIC, SimStats, 'sim_stats')
    g.spin_until(lambda: 'percept' in percepts and percepts['percept'].see is not None, what='a visual percept')
    p = percepts['percept']
    assert (p.side, p.unum) == ('left', 1)
    assert p.see.flags, 'a player on the field sees field markers'

    # the chase players play: after a while the game has moved on and commands were applied
    g.spin_until(lambda: 'world' in worlds and worlds['world'].cycle > 60, what='60 cycles')
    start_cycle = worlds['world'].cycle

    # garbage on a command topic is counted, and the sim keeps running
    garbage = g.node.create_publisher(String, contract.command_topic('left', 1), topic_qos('command'))
    unknown = g.node.create_publisher(String, contract.command_topic('left', 7), topic_qos('command'))
    g.spin_until(lambda: garbage.get_subscription_count() > 0 and unknown.get_subscription_count() > 0,
                 what='the sim to subscribe')
    for junk in ('not json', json.dumps({'v': 1, 'type': 'Command', 'cycle': 'x'}),
                 json.dumps({'v': 99, 'type': 'Command', 'cycle': 1})):
        garbage.publish(String(data=junk))
    unknown.publish(Command(cycle=0, body=Dash(100.0)).encode())

    def rejected():
        r = stats.get('sim_stats')
        return r is not None and r.rejected.get('malformed:data', 0) >= 1 and r.rejected.get(
            'malformed:cycle', 0) >= 1 and r.rejected.get('malformed:v', 0) >= 1 and r.rejected.get(
            'no_such_player', 0) >= 1
    g.spin_until(rejected, what='rejections counted by reason')
    g.spin_until(lambda: worlds['world'].cycle > start_cycle + 30, what='the sim to keep stepping')
    assert g.processes.nodes[0].popen.poll() is None
    s = stats['sim_stats']
    assert s.commands_applied > 1.5 * s.cycles            # both players answer nearly every cycle


def test_commands_move_the_player(ros_graph):
    """Our own command publisher drives left 1 (no chase player for it): dashing moves it along +x."""
    g = ros_graph
    pub = drive_left_1(g)
    box = {}

    def on_percept(msg):
        p = Percept.decode(msg)
        box['first'] = box.get('first', p)
        box['last'] = p
        body = Dash(100.0) if p.play_mode == 'play_on' or p.play_mode.startswith('kick_off') else None
        pub.publish(Command(cycle=p.cycle, body=body).encode())
    g.node.create_subscription(String, contract.percept_topic('left', 1), on_percept, topic_qos('percept'))
    worlds = latest(g, contract.WORLD_TOPIC, WorldState, 'world')
    g.spin_until(lambda: 'world' in worlds and worlds['world'].cycle >= 40, what='40 cycles')
    me = worlds['world'].players[0]
    # from its bench spot, 39 full dashes take it far along +x at close to top speed
    assert me.vx == pytest.approx(0.4, abs=0.05)
    assert box['last'].body.counts['dash'] >= 35
    assert box['last'].body.stamina < box['first'].body.stamina


def test_a_late_body_command_gives_way_to_the_one_made_for_the_cycle(ros_graph):
    """Our own publisher drives left 1 and, at every percept, first sends a late turn (stamped with the cycle
    before, as a node that fell behind would) and then the dash made for this cycle: the dash is what the
    player does, and each late turn it replaced is counted."""
    g = ros_graph
    pub = drive_left_1(g, noise_turn=False, max_cycles=60)

    def on_percept(msg):
        p = Percept.decode(msg)
        if p.play_mode == 'play_on' or p.play_mode.startswith('kick_off'):
            pub.publish(Command(cycle=p.cycle - 1, body=Turn(90.0)).encode())
            pub.publish(Command(cycle=p.cycle, body=Dash(100.0)).encode())
        else:
            pub.publish(Command(cycle=p.cycle).encode())
    g.node.create_subscription(String, contract.percept_topic('left', 1), on_percept, topic_qos('percept'))
    worlds = latest(g, contract.WORLD_TOPIC, WorldState, 'world')
    stats = latest(g, contract.SIM_STATS_TOPIC, SimStats, 'sim_stats')
    g.spin_until(lambda: 'world' in worlds and worlds['world'].cycle >= 40 and 'sim_stats' in stats
                 and stats['sim_stats'].cycles >= 40, what='40 cycles')
    me = worlds['world'].players[0]
    assert me.vx == pytest.approx(0.4, abs=0.05) and abs(me.vy) < 0.05      # dashing along +x, never turned
    s = stats['sim_stats']
    assert s.rejected.get('late_body_superseded', 0) >= 30 and 'second_body_command' not in s.rejected
    # the sim's last line says where the late commands came: one a cycle, not bunched
    sim = next(n for n in g.processes.nodes if n.name == '/sim')
    assert sim.popen.wait(timeout=30) == 0
    late = re.search(rb'(\d+) late \(in (\d+) cycles; most in cycle \d+: (\d+)\)', sim.log_path.read_bytes())
    assert late and int(late[1]) == int(late[2]) >= 30 and int(late[3]) == 1, late


def test_realtime_a_late_cycle_is_followed_by_a_whole_one_not_by_catch_up_cycles(ros_graph):
    """The simulator stopped for 0.6 s in real time (a loaded machine): as the soccer server's timer, it then
    steps once and gives the next cycle a whole period, instead of stepping the six cycles it missed at once
    (in which no player could have answered); its last line says how late it stepped."""
    g = ros_graph
    sim = g.start('/sim', python_node('il_sim.node', 'sim', '', {
        'players_left': 1, 'players_right': 0, 'seed': 1, 'mode': 'realtime', 'max_cycles': 60}))
    times = []                                                          # wall time of each /game
    g.node.create_subscription(String, contract.GAME_TOPIC, lambda _m: times.append(time.monotonic()),
                               topic_qos('game'))
    g.spin_until(lambda: len(times) >= 10, what='10 cycles')
    sim.popen.send_signal(signal.SIGSTOP)
    time.sleep(0.6)
    sim.popen.send_signal(signal.SIGCONT)
    g.spin_until(lambda: sim.popen.poll() is not None, what='the sim to finish its 60 cycles')
    g.executor.spin_once(timeout_sec=0.2)
    gap = max(range(1, len(times)), key=lambda i: times[i] - times[i - 1])
    assert times[gap] - times[gap - 1] > 0.5                           # the stop
    after = [t - times[gap] for t in times[gap:]]
    # no burst of the cycles missed (catching up, 7 came in 0.15 s), and about 10 cycles a second again (with
    # room for a loaded machine: catching up, 16 came in the second)
    assert sum(a < 0.15 for a in after) <= 3, after[:8]
    assert 6 <= sum(a < 1.0 for a in after) <= 11, after[:12]
    late = re.search(rb'(\d+) cycles stepped late \(the clock restarted\), by up to (\d+) ms',
                     sim.log_path.read_bytes())
    assert late and int(late[1]) >= 1 and int(late[2]) >= 400, late      # stopped 0.6 s, its tick <= 0.1 s away


def test_a_checkpoint_that_cannot_be_saved_is_a_warning_and_the_match_goes_on(ros_graph, tmp_path):
    g = ros_graph
    folder = tmp_path / 'ckpt'
    folder.mkdir()
    sim = g.start('/sim', python_node('il_sim.node', 'sim', '', {
        'players_left': 1, 'players_right': 0, 'mode': 'realtime', 'cycle_period': 0.05, 'max_cycles': 60,
        'checkpoint': str(folder / 'game.ckpt'), 'checkpoint_period': 10}))
    g.spin_until(lambda: (folder / 'game.ckpt').exists(), what='the first checkpoint')
    shutil.rmtree(folder)                                   # the folder goes away under the running match
    assert sim.popen.wait(timeout=30) == 0                  # it plays on to max_cycles
    log = sim.log_path.read_text()
    assert 'not saved' in log and re.search(r'finished at cycle 60 .*; [1-5] checkpoints not saved', log), log


def test_malformed_commands_with_odd_keys_leave_sim_stats_decodable(ros_graph):
    """A command with a non-ASCII key, and commands with 100 distinct long keys: their reasons on /sim/stats
    stay keys that SimStats allows (printable ASCII), few enough to keep the message small."""
    g = ros_graph
    pub = drive_left_1(g)
    junk = [{'v': 1, 'type': 'Command', 'cycle': 0, '\u00e9': 1}]
    junk += [{'v': 1, 'type': 'Command', 'cycle': 0, f'{i:03d}' + 'k' * 60: 1} for i in range(100)]
    to_send = list(junk)

    def on_percept(msg):
        pub.publish(Command(cycle=Percept.decode(msg).cycle).encode())
        for doc in to_send[:3]:                              # a few a cycle: the command topic keeps 10
            pub.publish(String(data=json.dumps(doc)))
        del to_send[:3]
    g.node.create_subscription(String, contract.percept_topic('left', 1), on_percept, topic_qos('percept'))
    raw = []
    g.node.create_subscription(String, contract.SIM_STATS_TOPIC, lambda m: raw.append(m.data), topic_qos('sim_stats'))

    def malformed(data):
        return sum(n for k, n in json.loads(data)['rejected'].items() if k.startswith('malformed:'))
    g.spin_until(lambda: raw and malformed(raw[-1]) == len(junk), what='every malformed command counted')
    stats = SimStats.decode(raw[-1])                        # refused by every receiver when a key is not ASCII
    keys = [k for k in stats.rejected if k.startswith('malformed:')]
    assert len(keys) == MAX_MALFORMED_REASONS + 1
    assert stats.rejected[MALFORMED_OTHER] == len(junk) - MAX_MALFORMED_REASONS
    assert len(raw[-1]) < 8192


@pytest.mark.timeout(90)
def test_a_simulator_does_not_start_beside_another_and_the_one_in_play_says_it_once(ros_graph):
    """Two simulators on one domain (e.g. one started by hand beside a match): the second, once its waits are
    over, waits contract.SHARED_DOMAIN_WAIT_S for the first to go, then exits with EXIT_DOMAIN_TAKEN having
    played no cycle; the first, in play, logs a warning once and plays on."""
    g = ros_graph
    first = g.start('/sim', python_node('il_sim.node', 'sim', '', {
        'players_left': 1, 'players_right': 0, 'mode': 'realtime', 'cycle_period': 0.05, 'max_cycles': 100000}))
    stats = latest(g, contract.SIM_STATS_TOPIC, SimStats, 'sim_stats')
    g.spin_until(lambda: 'sim_stats' in stats, what='the first simulator in play')
    second = g.start('/sim_two', python_node('il_sim.node', 'sim', '', {
        'players_left': 1, 'players_right': 0, 'start_delay': 2.0}))       # 2 s: time to discover the first
    started = time.monotonic()
    assert second.popen.wait(timeout=60) == contract.EXIT_DOMAIN_TAKEN
    assert time.monotonic() - started >= contract.SHARED_DOMAIN_WAIT_S
    log = second.log_path.read_text()
    assert f'sim: another simulator publishes /game on ROS_DOMAIN_ID={g.domain}: another match is playing' in log
    assert 'Traceback' not in log and not re.search(r'ran \d+ cycles', log)     # no cycle played
    assert first.popen.poll() is None
    first.popen.send_signal(signal.SIGINT)
    first.popen.wait(timeout=30)
    assert first.log_path.read_text().count('another simulator publishes /game') == 1


@pytest.fixture
def sim_node(ros_domain):
    """make(**parameters): the simulator node built in this process on the test's own domain, as far as its
    start-up (parameters, resume, keys), without running it; once a test."""
    made = []

    def make(**params):
        rclpy.init(args=['--ros-args', *(a for k, v in params.items() for a in ('-p', f'{k}:={v}'))],
                   domain_id=ros_domain)
        made.append(SimNode())
        return made[-1]
    yield make
    for node in made:
        node.destroy_node()
    rclpy.try_shutdown()


def test_after_a_resume_a_signed_command_made_before_the_checkpoint_is_a_replay(sim_node, tmp_path):
    """A command captured before the checkpoint and sent again after the resume is refused, even before the
    player's first command since; the player's own command for the resumed cycle is taken."""
    key = auth.load_key(auth.write_keys(tmp_path / 'keys', [('left', 1)])[('left', 1)])
    saved = Simulator(batch=1, n_left=1, n_right=0)
    for _ in range(30):
        saved.step(Actions.idle(1, 1))
    saved.save(tmp_path / 'game.ckpt')
    node = sim_node(players_left=1, players_right=0, keys_dir=tmp_path / 'keys', checkpoint=tmp_path / 'game.ckpt',
                    resume=True)
    assert int(node.sim.world.cycle[0]) == 30
    node.on_command('left', 1, auth.sign(key, 'left', 1, Command(cycle=29, body=Turn(90.0))).encode())
    assert node.rejected == {'auth:replay': 1} and not node.pending
    node.on_command('left', 1, auth.sign(key, 'left', 1, Command(cycle=30, body=Dash(50.0))).encode())
    assert node.rejected == {'auth:replay': 1} and node.pending[0].body == Dash(50.0)


def test_resume_without_a_checkpoint_is_a_bad_parameter(sim_node):
    with pytest.raises(ValueError, match='resume is true but checkpoint is empty'):
        sim_node(players_left=1, players_right=0, resume=True)


def test_resume_before_the_first_checkpoint_says_it_starts_a_new_match(sim_node, tmp_path, capfd):
    node = sim_node(players_left=1, players_right=0, checkpoint=tmp_path / 'game.ckpt', resume=True)
    assert int(node.sim.world.cycle[0]) == 0
    assert f'resume: no checkpoint {tmp_path / "game.ckpt"} yet, starting a new match' in capfd.readouterr().err
