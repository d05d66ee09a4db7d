"""The simulator node: a thin ROS 2 shell around the core with one world (B = 1).

Every cycle it publishes /clock, each player's percept, /game and the ground truth, then gathers the
players' commands for the next step. In `sync` mode the next cycle starts as soon as every connected player
(one whose command topic has a publisher) has sent its command for this cycle, or at the command timeout; in
`realtime` mode one cycle runs per period and a command that arrives late applies to the next cycle; as in the
soccer server, a cycle that steps late (a loaded machine) is followed by a whole period, not by catch-up cycles.
"""
from __future__ import annotations

import math
import sys
import tempfile
import time
from collections import Counter
from dataclasses import replace
from pathlib import Path

import numpy as np
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String
from visualization_msgs.msg import MarkerArray

from il_msgs_py import auth, contract, node_main
from il_msgs_py.markers import clock_message, world_markers
from il_msgs_py.messages import MATCH_ID, MAX_STR_CHARS, Command, ContractError, SimStats
from il_msgs_py.qos import topic_qos
from il_msgs_py.rejections import Rejections

from .core import physics
from .core.commands import set_command
from .core.params import NoiseConfig, ServerParams
from .core.sim import Simulator
from .core.state import LEFT, RIGHT, SIDE_NAMES

TICK_SLACK_S = 0.01         # realtime: a step this late after its tick restarts the clock (the server's timer step)
READERS_WAIT_S = 10.0       # longest wait for the percept readers named by wait_for_readers, wall seconds
# the numeric parameters and their least values, checked before anything starts (every problem named at once)
ABOVE_ZERO = ('cycle_period', 'command_timeout')
AT_LEAST = {'seed': 0, 'half_time': 1, 'kick_off_wait': 0, 'max_cycles': 0, 'wait_for_players': 0,
            'wait_for_readers': 0, 'wait_for_observers': 0, 'start_delay': 0, 'world_period': 1, 'markers_period': 1,
            'checkpoint_period': 1}
# /sim/stats counts rejections by reason, and a malformed command's reason names the field it broke, which may
# hold a key the sender made up (escaped to printable ASCII by the decoder): as a node's Rejections do, only so
# many distinct fields get a reason of their own, the others share one
MAX_MALFORMED_REASONS = Rejections.MAX_REASONS
MALFORMED_OTHER = 'malformed:other'


class SharedDomainError(RuntimeError):
    """Another simulator publishes /game on this ROS domain: this one does not start its match."""


def malformed_reason(field: str) -> str:
    """The rejection reason of a command malformed at `field`, no longer than a SimStats key may be."""
    return f'malformed:{field}'[:MAX_STR_CHARS]


def checkpoint_problem(path: str) -> str | None:
    """Why checkpoints could not be written to path, found at start-up rather than at the first save."""
    p = Path(path)
    if p.is_dir():
        return f'checkpoint {path} is a folder, not a file'
    if not p.parent.is_dir():
        return f'checkpoint {path}: its folder {p.parent} does not exist'
    try:
        with tempfile.TemporaryFile(dir=p.parent):
            pass
    except OSError as e:
        return f'checkpoint {path}: cannot write in its folder {p.parent} ({e.strerror})'
    return None


class SimNode(Node):
    def __init__(self):
        super().__init__('sim')
        p = ServerParams()
        self.declare_parameter('players_left', 11)
        self.declare_parameter('players_right', 11)
        self.declare_parameter('mode', 'sync')              # sync | realtime
        self.declare_parameter('cycle_period', 0.1)         # seconds of wall time per cycle in realtime mode
        self.declare_parameter('command_timeout', contract.SYNC_COMMAND_TIMEOUT_S)   # sync: longest wait for players, s
        self.declare_parameter('seed', 0)
        self.declare_parameter('noise_motion', True)
        self.declare_parameter('noise_kick', True)
        self.declare_parameter('noise_turn', True)
        self.declare_parameter('noise_vision', True)
        self.declare_parameter('half_time', p.half_time)    # cycles per half
        self.declare_parameter('kick_off_wait', 20)         # cycles before kick-off, for the players' moves
        self.declare_parameter('max_cycles', 0)             # stop after this many cycles; 0: at time_over
        self.declare_parameter('wait_for_players', 0)       # start once this many players are connected
        self.declare_parameter('wait_for_readers', 0)       # ... then the percepts this many readers (<= 10 s)
        self.declare_parameter('wait_for_observers', 0)     # ... and /world has this many subscribers (a logger)
        self.declare_parameter('start_delay', 0.0)          # then this long (wall s) for the players' own links
        self.declare_parameter('world_period', 1)           # publish /world every this many cycles
        self.declare_parameter('markers_period', 5)         # publish /world_markers every this many cycles
        self.declare_parameter('keys_dir', '')              # players' command keys (il_msgs_py.auth); '' = off
        self.declare_parameter('checkpoint', '')            # save the game here every checkpoint_period cycles
        self.declare_parameter('checkpoint_period', 100)
        self.declare_parameter('resume', False)             # start from the checkpoint file if there is one
        self.declare_parameter('match_id', '')              # stamped on /game, /world, /sim/stats (il match's)
        g = lambda name: self.get_parameter(name).value  # noqa: E731
        n_left, n_right = int(g('players_left')), int(g('players_right'))
        if not (0 <= n_left <= 11 and 0 <= n_right <= 11 and n_left + n_right > 0):
            raise ValueError(f'players_left/players_right must be 0..11 with at least one player, '
                             f'got {n_left}/{n_right}')
        self.mode = contract.check_mode(g('mode'))
        value = {name: g(name) for name in (*ABOVE_ZERO, *AT_LEAST)}
        problems = [f'{n} must be above 0, got {value[n]}' for n in ABOVE_ZERO if not value[n] > 0]
        problems += [f'{n} must be at least {low}, got {value[n]}' for n, low in AT_LEAST.items()
                     if not value[n] >= low]            # (a NaN fails both tests)
        problems += [f'{n} must be finite, got {value[n]}' for n in value if value[n] == math.inf]
        if value['half_time'] > contract.MAX_HALF_TIME:
            problems.append(f'half_time must be at most {contract.MAX_HALF_TIME}, got {value["half_time"]}')
        self.match_id = g('match_id')
        if not MATCH_ID.fullmatch(self.match_id):
            problems.append(f'match_id must be up to 32 letters, digits, - or _, got {self.match_id!r}')
        self.checkpoint = g('checkpoint')
        if self.checkpoint and (why := checkpoint_problem(self.checkpoint)):
            problems.append(why)
        if g('resume') and not self.checkpoint:
            problems.append('resume is true but checkpoint is empty: there is no file to resume from')
        if problems:
            raise ValueError('; '.join(problems))
        self.period, self.timeout = float(value['cycle_period']), float(value['command_timeout'])
        self.max_cycles = value['max_cycles']
        self.wait_for_players, self.wait_for_readers = value['wait_for_players'], value['wait_for_readers']
        self.wait_for_observers, self.start_delay = value['wait_for_observers'], float(value['start_delay'])
        self.world_period, self.markers_period = value['world_period'], value['markers_period']
        self.params = ServerParams(half_time=value['half_time'], kick_off_wait=value['kick_off_wait'])
        noise = NoiseConfig(motion=g('noise_motion'), kick=g('noise_kick'), turn=g('noise_turn'),
                            vision=g('noise_vision'))
        self.checkpoint_period = value['checkpoint_period']
        if g('resume') and Path(self.checkpoint).is_file():
            self.sim = Simulator.load(self.checkpoint)
            w = self.sim.world
            if (w.n_left, w.n_right) != (n_left, n_right):
                raise ValueError(f'checkpoint {self.checkpoint} is of a {w.n_left} v {w.n_right} game, '
                                 f'not {n_left} v {n_right}')
            self.params = self.sim.params
            self.get_logger().info(f'resumed from {self.checkpoint} at cycle {int(w.cycle[0])}, '
                                   f'score {int(w.score[0, 0])}:{int(w.score[0, 1])}')
        else:
            if g('resume'):         # the first start of a match that may be resumed later: said, not silent
                self.get_logger().info(f'resume: no checkpoint {self.checkpoint} yet, starting a new match')
            self.sim = Simulator(batch=1, n_left=n_left, n_right=n_right, params=self.params, noise=noise,
                                 seed=value['seed'])

        self.clock_pub = self.create_publisher(Clock, contract.CLOCK_TOPIC, topic_qos('clock'))
        self.game_pub = self.create_publisher(String, contract.GAME_TOPIC, topic_qos('game'))
        self.world_pub = self.create_publisher(String, contract.WORLD_TOPIC, topic_qos('world'))
        self.markers_pub = self.create_publisher(MarkerArray, contract.WORLD_MARKERS_TOPIC, topic_qos('world_markers'))
        self.stats_pub = self.create_publisher(String, contract.SIM_STATS_TOPIC, topic_qos('sim_stats'))
        w = self.sim.world
        self.players = [(SIDE_NAMES[s], int(u)) for s, u in zip(w.side, w.unum)]
        self.percept_pubs = [self.create_publisher(String, contract.percept_topic(s, u), topic_qos('percept'))
                             for s, u in self.players]
        self.command_topics = [contract.command_topic(s, u) for s, u in self.players]
        # Commands are taken on every possible player's topic, so that one for a player who is not on the
        # field is counted rather than silently lost.
        for side in contract.SIDES:
            for unum in range(1, contract.MAX_PLAYERS + 1):
                self.create_subscription(String, contract.command_topic(side, unum),
                                         lambda msg, s=side, u=unum: self.on_command(s, u, msg),
                                         topic_qos('command'))

        self.pending: dict[int, Command] = {}      # player index -> command for the next step
        keys_dir = g('keys_dir')
        self.keys = {p: auth.load_key(auth.key_path(keys_dir, s, u)) for p, (s, u) in enumerate(self.players)} \
            if keys_dir else None
        # cycle of each player's last authenticated command; after a resume, every command made before the
        # checkpoint counts as one, so that a signed command captured before it is refused as a replay
        self.last_accepted = [int(w.cycle[0]) - 1] * len(self.players)
        self.published_at = time.monotonic()        # when this cycle's percepts went out
        self.latencies: list[float] = []            # percept out -> that cycle's command in, seconds
        self.late_at = Counter()                    # cycle -> commands that came in during it, made for one before
        self.behind: list[float] = []               # realtime: how long after its tick each cycle stepped, s
        self.stats = Counter()
        self.rejected = Counter()
        self.logged = set()                         # (player, reason) already logged once
        self.connected: list[int] = []
        self.missing: set[int] = set()              # sync mode: players not waited for until they send again
        self.another_seen = False                   # another simulator seen in play (warned once)
        self.get_logger().info(
            f'{n_left} v {n_right}, {self.mode} mode, seed {g("seed")}, half_time {self.params.half_time}')

    # -- commands ------------------------------------------------------------------------------------
    def reject(self, who: str, reason: str, detail: str = '') -> None:
        if reason.startswith('malformed:') and reason not in self.rejected and \
                sum(r.startswith('malformed:') for r in self.rejected) >= MAX_MALFORMED_REASONS:
            reason = MALFORMED_OTHER
        self.rejected[reason] += 1
        if (who, reason) not in self.logged:
            self.logged.add((who, reason))
            self.get_logger().warning(f'{who}: {reason} {detail} (further ones are counted, not logged)')

    def on_command(self, side: str, unum: int, msg: String) -> None:
        self.stats['commands_received'] += 1
        who = f'{side} {unum}'
        w = self.sim.world
        try:
            p = w.index(LEFT if side == 'left' else RIGHT, unum)
        except ValueError:
            self.reject(who, 'no_such_player')
            return
        try:
            cmd = Command.decode(msg)
        except ContractError as e:
            self.reject(who, malformed_reason(e.field), e.reason)
            return
        now = int(w.cycle[0])
        if self.keys is not None:
            why = auth.check(self.keys[p], side, unum, cmd)
            if why is None and cmd.cycle <= self.last_accepted[p]:
                why = 'replay'
            if why is not None:
                self.reject(who, f'auth:{why}', f'command for cycle {cmd.cycle}')
                return
        if cmd.cycle > now:
            self.reject(who, 'future_cycle', f'command for cycle {cmd.cycle} at cycle {now}')
            return
        if cmd.cycle < now:
            self.stats['late'] += 1
            self.late_at[now] += 1
        elif cmd.body is not None:
            self.latencies.append(time.monotonic() - self.published_at)
        if p in self.pending:
            before = self.pending[p]
            if before.body is not None and cmd.body is not None:
                if cmd.cycle <= before.cycle:
                    self.reject(who, 'second_body_command', f'for cycle {cmd.cycle} at cycle {now}')
                    return
                # a late command (made for a cycle before) gives way to the one made for this cycle
                self.reject(who, 'late_body_superseded', f'for cycle {before.cycle} at cycle {now}')
                before = Command(cycle=before.cycle, turn_neck=before.turn_neck, change_view=before.change_view,
                                 say=before.say)
            # an external node may send a player's commands in parts (say, a body command and a turn_neck)
            cmd = Command(cycle=max(before.cycle, cmd.cycle), body=before.body or cmd.body,
                          turn_neck=cmd.turn_neck if cmd.turn_neck is not None else before.turn_neck,
                          change_view=cmd.change_view or before.change_view, say=cmd.say or before.say)
        if cmd.say is not None and len(cmd.say) > self.params.say_msg_size:
            self.reject(who, 'say_too_long')
            cmd = Command(cycle=cmd.cycle, body=cmd.body, turn_neck=cmd.turn_neck, change_view=cmd.change_view)
        self.pending[p] = cmd
        self.last_accepted[p] = max(self.last_accepted[p], cmd.cycle)
        self.missing.discard(p)

    def actions(self) -> tuple[physics.Actions, dict]:
        """This cycle's pending commands as the core's arrays."""
        w = self.sim.world
        a = physics.Actions.idle(1, w.n_players)
        says = {}
        for p, cmd in self.pending.items():
            who = '%s %d' % self.players[p]
            for name in set_command(a, 0, p, cmd, self.params):
                self.reject(who, f'clamped:{name}')
            if cmd.say is not None:
                says[(0, p)] = cmd.say
        self.stats['commands_applied'] += len(self.pending)
        self.pending = {}
        return a, says

    # -- the cycle -----------------------------------------------------------------------------------
    def publish(self) -> None:
        sim, w = self.sim, self.sim.world
        cycle = int(w.cycle[0])
        self.clock_pub.publish(clock_message(cycle))
        for pub, percept in zip(self.percept_pubs, sim.percept_messages(0)):
            pub.publish(percept.encode())
        self.published_at = time.monotonic()
        self.game_pub.publish(replace(sim.game_state(0), match=self.match_id).encode())
        world_due, markers_due = cycle % self.world_period == 0, cycle % self.markers_period == 0
        if world_due or markers_due:
            world = sim.world_state(0)          # built once for both
            if world_due:
                self.world_pub.publish(replace(world, match=self.match_id).encode())
            if markers_due:
                self.markers_pub.publish(world_markers(world))

    def late_summary(self) -> str:
        """Where the late commands came: spread over the match (slow players) or bunched in a few cycles
        (a pause that held every player up at once)."""
        if not self.late_at:
            return ''
        cycle, most = self.late_at.most_common(1)[0]
        return f' (in {len(self.late_at)} cycles; most in cycle {cycle}: {most})'

    def publish_stats(self) -> None:
        s = self.stats
        self.stats_pub.publish(SimStats(
            cycles=s['cycles'], commands_received=s['commands_received'], commands_applied=s['commands_applied'],
            late=s['late'], rejected=dict(self.rejected), waited_timeouts=s['timeouts'],
            match=self.match_id).encode())

    def save_checkpoint(self, cycle: int) -> None:
        """A checkpoint that cannot be written (a full disk, its folder removed) is a warning, counted: the
        match goes on, and the next period tries again."""
        try:
            self.sim.save(self.checkpoint)
        except OSError as e:
            self.stats['checkpoints_failed'] += 1
            self.get_logger().warning(f'checkpoint of cycle {cycle} not saved ({e}); '
                                      f'{self.stats["checkpoints_failed"]} failed so far, the match goes on')

    def refresh_connected(self) -> None:
        """The players whose command topic has a publisher; a change is logged (a node gone or back)."""
        connected = [p for p, t in enumerate(self.command_topics) if self.count_publishers(t) > 0]
        cycle = int(self.sim.world.cycle[0])
        if self.stats['cycles']:
            for p in sorted(set(connected) ^ set(self.connected)):
                how = 'connected' if p in connected else 'gone (no command publisher)'
                self.get_logger().info(f'{"%s %d" % self.players[p]}: {how} at cycle {cycle}')
        self.connected = connected

    def ready(self) -> bool:
        """Enough players connected both ways (command publisher and percept subscriber) and observers."""
        self.refresh_connected()
        both = [p for p in self.connected if self.percept_pubs[p].get_subscription_count() > 0]
        return len(both) >= self.wait_for_players and \
            self.world_pub.get_subscription_count() >= self.wait_for_observers

    def other_simulators(self) -> int:
        """How many other simulators publish /game on this ROS domain: another match's, whose players would
        take this one's percepts and send it their commands, or a killed one the graph still lists."""
        return self.count_publishers(contract.GAME_TOPIC) - 1

    def another_simulator(self) -> str:
        """The start of every line that says another simulator is on the domain."""
        return f'another simulator publishes {contract.GAME_TOPIC} on ROS_DOMAIN_ID={self.context.get_domain_id()}'

    def wait_for_a_domain_of_its_own(self, executor, live) -> None:
        """Before the first cycle: wait up to SHARED_DOMAIN_WAIT_S for every other simulator on the domain to go
        (a killed one is listed until its lease runs out), else SharedDomainError."""
        if not self.other_simulators():
            return
        self.get_logger().warning(f'{self.another_simulator()}: waiting up to {contract.SHARED_DOMAIN_WAIT_S:.0f} s '
                                  'for it to go')
        end = time.monotonic() + contract.SHARED_DOMAIN_WAIT_S
        while live() and self.other_simulators() and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.1)
        if live() and self.other_simulators():
            raise SharedDomainError(
                f'{self.another_simulator()}: another match is playing there, and the players of two matches on '
                "one domain take both simulators' percepts. Start this one with another ROS_DOMAIN_ID")

    def percept_readers(self) -> int:
        return sum(pub.get_subscription_count() for pub in self.percept_pubs)

    def waited_for(self) -> list[int]:
        """Sync mode: the connected players whose command for this cycle is not in yet. A player that
        missed the timeout once is not waited for again until it sends: a dead node (which the ROS graph
        lists until its lease runs out) costs one timeout, not one per cycle."""
        cycle = int(self.sim.world.cycle[0])
        return [p for p in self.connected if p not in self.missing
                and not (p in self.pending and self.pending[p].cycle == cycle)]

    def all_in(self) -> bool:
        return not self.waited_for()

    def finished(self) -> bool:
        w = self.sim.world
        return (self.max_cycles and int(w.cycle[0]) >= self.max_cycles) or \
            contract.PLAY_MODES[w.play_mode[0]] == 'time_over'

    def take_arrived(self, executor) -> None:
        """Take in the messages that have arrived, without waiting: as the soccer server reads its clients'
        messages before each step."""
        for _ in range(len(self.connected) + 1):
            executor.spin_once(timeout_sec=0.0)

    def run(self, executor, stop) -> None:
        """The main loop: publish, gather commands (sync: until all in or timeout; realtime: one period),
        step, until time is over or `stop` (Ctrl-C) is set."""
        live = lambda: rclpy.ok() and not stop.is_set()  # noqa: E731
        if self.wait_for_players or self.wait_for_observers:
            self.get_logger().info(f'waiting for {self.wait_for_players} players and '
                                   f'{self.wait_for_observers} observers to connect')
            while live() and not self.ready():
                executor.spin_once(timeout_sec=0.05)
        # every percept reader (the players' other nodes), for at most READERS_WAIT_S: one that died before
        # it was matched must not hold the match for ever
        end = time.monotonic() + READERS_WAIT_S
        while live() and self.percept_readers() < self.wait_for_readers and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        if live() and self.percept_readers() < self.wait_for_readers:
            self.get_logger().warning(f'starting with {self.percept_readers()} of {self.wait_for_readers} '
                                      f'percept readers after {READERS_WAIT_S:.0f} s')
        # the players' nodes also find each other (skill requests, commands replayed, the strategy): in sync
        # mode a match is only reproducible if every link is up at cycle 0
        end = time.monotonic() + self.start_delay
        while live() and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        self.wait_for_a_domain_of_its_own(executor, live)
        if not live():
            self.get_logger().info('stopped before the match started')
            return
        self.refresh_connected()
        self.publish()
        started = time.monotonic()
        next_tick = started + self.period
        while live() and not self.finished():
            if self.mode == 'sync':
                deadline = time.monotonic() + self.timeout
                # even when nobody is waited for: a missing player's commands say it is back
                self.take_arrived(executor)
                while not self.all_in() and time.monotonic() < deadline:
                    executor.spin_once(timeout_sec=min(0.01, max(0.0, deadline - time.monotonic())))
                late = self.waited_for()
                if late:
                    self.stats['timeouts'] += 1
                    for p in late:
                        who = '%s %d' % self.players[p]
                        if (who, 'timeout') not in self.logged:
                            self.logged.add((who, 'timeout'))
                            self.get_logger().warning(
                                f'{who}: no command within {self.timeout} s at cycle {int(self.sim.world.cycle[0])}; '
                                f'not waiting for it until it sends again (further ones are counted, not logged)')
                    self.missing.update(late)
            else:
                while time.monotonic() < next_tick:
                    executor.spin_once(timeout_sec=max(0.0, next_tick - time.monotonic()))
                now = time.monotonic()
                self.behind.append(now - next_tick)
                if now - next_tick < TICK_SLACK_S:
                    next_tick += self.period
                else:
                    # as the soccer server's timer: a cycle that steps late is followed by a whole one, not by
                    # short catch-up cycles that no player could answer in time; the match runs behind the clock
                    next_tick = now + self.period
                    self.take_arrived(executor)     # the late tick left no time to spin above
            actions, says = self.actions()
            report = self.sim.step(actions, says)
            self.stats['cycles'] += 1
            for p in np.nonzero(report.refused[0])[0]:
                self.reject('%s %d' % self.players[p], physics.REFUSED_REASONS[report.refused[0, p]])
            if report.goals.any():
                g = self.sim.game_state(0)
                self.get_logger().info(f'goal at cycle {g.cycle}: {g.score_left}:{g.score_right}')
            cycle = int(self.sim.world.cycle[0])
            if cycle % 10 == 0:
                self.refresh_connected()
                self.publish_stats()
                if not self.another_seen and self.other_simulators():
                    self.another_seen = True
                    self.get_logger().warning(
                        f"{self.another_simulator()} at cycle {cycle}: its players and this match's may take each "
                        "other's percepts and skill requests (said once)")
            if self.checkpoint and cycle % self.checkpoint_period == 0:
                self.save_checkpoint(cycle)
            self.publish()
        self.publish_stats()
        g = self.sim.game_state(0)
        wall = time.monotonic() - started
        lat = sorted(self.latencies) or [float('nan')]
        self.get_logger().info(
            f'ran {self.stats["cycles"]} cycles in {wall:.1f} s: '
            f'{self.stats["cycles"] / max(wall, 1e-9):.1f} cycles/s; '
            f'percept-to-command latency median {1e3 * lat[len(lat) // 2]:.2f} ms, '
            f'p99 {1e3 * lat[min(len(lat) - 1, int(len(lat) * 0.99))]:.2f} ms'
            + (f'; {sum(b >= TICK_SLACK_S for b in self.behind)} cycles stepped late (the clock restarted), '
               f'by up to {1e3 * max(self.behind):.0f} ms' if self.behind else ''))
        self.get_logger().info(
            f'finished at cycle {g.cycle} ({g.play_mode}), score {g.score_left}:{g.score_right}; '
            f'{self.stats["commands_received"]} commands, {self.stats["late"]} late{self.late_summary()}, '
            f'{sum(self.rejected.values())} rejected {dict(self.rejected)}, {self.stats["timeouts"]} timeouts'
            + (f'; {self.stats["checkpoints_failed"]} checkpoints not saved' if self.stats['checkpoints_failed']
               else ''))


def main(args=None) -> int:
    stop = node_main.init_node_process(args, 'sim')
    node = executor = None
    try:
        node = SimNode()
        node_main.settle()
        executor = node_main.executor(node)
        node.run(executor, stop)
        # let the last messages (final /game, stats) reach late subscribers before the process ends
        end = time.monotonic() + 0.5
        while time.monotonic() < end and not stop.is_set():
            executor.spin_once(timeout_sec=0.05)
    except node_main.BAD_PARAMETER as e:
        if node is not None:                # a bad parameter is found while the node is made; later, a bug
            raise
        print(f'sim: bad parameter: {e}', file=sys.stderr)
        return 2
    except SharedDomainError as e:
        print(f'sim: {e}', file=sys.stderr)
        return contract.EXIT_DOMAIN_TAKEN
    except ExternalShutdownException:
        pass
    finally:
        node_main.shut_down([node] if node is not None else [], executor)
    return 0


if __name__ == '__main__':
    sys.exit(main())
