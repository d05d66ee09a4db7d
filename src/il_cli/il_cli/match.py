"""`il match`: a whole match as a ROS 2 process graph, started from one command.

It starts the simulator node and every player's nodes as separate processes, waits (by the ROS graph)
until they are all up, shows progress, writes the match log, and at the end or on Ctrl-C stops every
process it started.
"""
from __future__ import annotations

import json
import os
import time
from datetime import datetime
from pathlib import Path

from il_msgs_py import contract

from .processes import ProcessGroup, python_node


def add_parser(sub) -> None:
    p = sub.add_parser('match', help='play a match: the simulator and every player as ROS 2 processes')
    p.add_argument('--players', type=int, default=1, help='players a side, 1..11 (default 1)')
    p.add_argument('--cycles', type=int, default=0, help='stop after this many cycles (default: two halves)')
    p.add_argument('--half-time', type=int, default=3000, help='cycles per half (default 3000)')
    p.add_argument('--mode', choices=('sync', 'realtime'), default='sync')
    p.add_argument('--seed', type=int, default=0)
    p.add_argument('--log', type=Path, default=None, help='match log (JSON lines); default runs/<time>/match.jsonl')
    p.add_argument('--json', action='store_true', help='print one JSON line with the result at the end')
    p.add_argument('--startup-timeout', type=float, default=60.0, help='seconds to wait for all nodes')
    p.set_defaults(run=run)


def _check(args) -> None:
    from .main import CliError
    if not 1 <= args.players <= contract.MAX_PLAYERS:
        raise CliError(f'--players must be 1..{contract.MAX_PLAYERS}, got {args.players}')
    if args.cycles < 0 or args.half_time < 1:
        raise CliError('--cycles must be >= 0 and --half-time >= 1')


def plan(args) -> list[tuple[str, list[str]]]:
    """(fully qualified node name, argv) of every process of the match."""
    n = args.players
    nodes = [('/sim', python_node('il_sim.node', 'sim', '', {
        'players_left': n, 'players_right': n, 'mode': args.mode, 'seed': args.seed,
        'half_time': args.half_time, 'max_cycles': args.cycles, 'wait_for_players': 2 * n,
        'wait_for_observers': 1}))]
    for side in contract.SIDES:
        for unum in range(1, n + 1):
            ns = contract.player_namespace(side, unum)
            nodes.append((f'{ns}/chase', python_node('il_skills.chase', 'chase', ns, {
                'side': side, 'unum': unum, 'use_sim_time': True})))
    return nodes


class MatchLog:
    """The match log: one compact JSON line per cycle of ground truth, flushed as it is written, so a crash
    loses at most the line being written."""

    def __init__(self, path: Path):
        path.parent.mkdir(parents=True, exist_ok=True)
        self.path = path
        self.file = open(path, 'w')

    def write(self, record: dict) -> None:
        self.file.write(json.dumps(record, separators=(',', ':')) + '\n')
        self.file.flush()

    def close(self) -> None:
        self.file.close()


def run(args) -> int:
    import rclpy
    from rclpy.node import Node
    from std_msgs.msg import String

    from il_msgs_py.messages import ContractError, GameState, WorldState
    from il_msgs_py.qos import topic_qos

    from .main import CliError

    _check(args)
    run_dir = Path('runs') / f'{datetime.now():%Y%m%d-%H%M%S}-seed{args.seed}'
    log = MatchLog(args.log or run_dir / 'match.jsonl')
    group = ProcessGroup(log_dir=(args.log.parent if args.log else run_dir) / 'logs')
    planned = plan(args)
    rclpy.init()
    node = Node('match')
    state = {'game': None, 'last_cycle': -1}

    def on_game(msg):
        try:
            state['game'] = GameState.decode(msg)
        except ContractError as e:
            node.get_logger().warning(f'bad /game message: {e}')

    def on_world(msg):
        try:
            world = WorldState.decode(msg)
        except ContractError as e:
            node.get_logger().warning(f'bad /world message: {e}')
            return
        if world.cycle != state['last_cycle']:
            state['last_cycle'] = world.cycle
            log.write(world.to_dict())

    node.create_subscription(String, contract.GAME_TOPIC, on_game, topic_qos('game'))
    node.create_subscription(String, contract.WORLD_TOPIC, on_world, topic_qos('world'))
    sim_process = None
    try:
        for name, argv in planned:
            p = group.start(name, argv)
            sim_process = sim_process or p
        print(f'started {len(planned)} processes (ROS_DOMAIN_ID={os.environ.get("ROS_DOMAIN_ID", "0")}), logs in {group.log_dir}', flush=True)
        expected = {name for name, _ in planned}
        deadline = time.monotonic() + args.startup_timeout
        while True:
            up = {(ns.rstrip('/') + '/' + n) for n, ns in node.get_node_names_and_namespaces()}
            if expected <= up:
                break
            _report_dead(group, skip=sim_process)
            if sim_process.popen.poll() is not None:
                raise CliError(f'the simulator exited with code {sim_process.popen.returncode} before all nodes '
                               f'were up; last lines:\n' + ''.join(sim_process.tail(10)))
            if time.monotonic() > deadline:
                raise CliError(f'nodes not up after {args.startup_timeout:.0f} s: {sorted(expected - up)}')
            rclpy.spin_once(node, timeout_sec=0.1)
        print(f'all {len(expected)} nodes up', flush=True)
        t0, c0, last_print = time.monotonic(), None, 0.0
        while sim_process.popen.poll() is None:
            rclpy.spin_once(node, timeout_sec=0.05)
            _report_dead(group, skip=sim_process)
            g = state['game']
            now = time.monotonic()
            if g is not None and now - last_print >= 1.0:
                c0 = g.cycle if c0 is None else c0
                rate = (g.cycle - c0) / max(now - t0, 1e-6)
                print(f'cycle {g.cycle:5d}  half {g.half}  {g.play_mode:15s}  score {g.score_left}:{g.score_right}'
                      f'  {rate:6.0f} cycles/s', flush=True)
                last_print = now
        # drain what the simulator published last
        end = time.monotonic() + 0.5
        while time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.05)
        code = sim_process.popen.returncode
        if code != 0:
            print(f'the simulator exited with code {code}; last lines:\n' + ''.join(sim_process.tail(10)), flush=True)
    except KeyboardInterrupt:
        print('interrupted: stopping every process', flush=True)
    finally:
        group.stop_all()
        log.close()
        node.destroy_node()
        rclpy.try_shutdown()
    g = state['game']
    if g is None:
        raise CliError('no game state was received from the simulator')
    print(f'final score {g.score_left}:{g.score_right} after {g.cycle} cycles ({g.play_mode}); log {log.path}',
          flush=True)
    if args.json:
        print(json.dumps({'score': [g.score_left, g.score_right], 'cycles': g.cycle, 'log': str(log.path)}))
    return 0


def _report_dead(group: ProcessGroup, skip=None) -> None:
    for dead in group.newly_dead():
        if dead is skip:
            continue
        print(f'node {dead.name} exited with code {dead.popen.returncode}; the match goes on without it. '
              f'Last lines:\n' + ''.join(dead.tail(5)), flush=True)
