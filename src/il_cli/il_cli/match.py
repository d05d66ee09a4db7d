"""`il match`: a whole match as a ROS 2 process graph, started from one command (it replaces launch files).

It starts, as separate processes, the simulator node and, for each player of each side, its skill node and
its individual-strategy node, and each side's captain node, with namespaces /<side>/p<n> and parameters as
ROS parameters. It waits (by the ROS graph, not by sleeping) until every node is up, shows progress, writes
the match log, and at the end or on Ctrl-C stops every process it started, each by its process group (with
what it started in turn). A node that dies is reported (exit code, last log lines) and the match goes on
without it. Exit code 0 for a match played to the end; 130 when it was interrupted (Ctrl-C / SIGINT), whose
score line then says so (`interrupted: score ...`, and `"interrupted": true` with --json). With --group player
or side the same nodes run in fewer processes, a player's or a side's built-in nodes in one (il_msgs_py.host).

Each layer of each side is an implementation name or `cmd:<command line>`: an external node that speaks the
contract (placeholders {side} {unum} {ns} {captain} {key_file} are filled in), so a user swaps one layer
for their own without editing code. Each player's skill node gets a secret key (a 0600 file in the run's
keys/ folder) to sign its commands with; the simulator refuses commands without the right tag.
"""
from __future__ import annotations

import json
import math
import os
import secrets
import shlex
import time
from collections import Counter
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path

from il_individual import formations
from il_msgs_py import auth, contract

from .main import CliError, DomainTaken, output_folder, render_flag, seed_flag
from .processes import NodeProcess, NodeSpec, ProcessGroup, host_argv, python_node

# Built-in teams: an implementation per layer.
TEAMS = {
    'learned': {'skills': 'learned', 'individual': 'learned', 'captain': 'learned'},
    'scripted': {'skills': 'learned', 'individual': 'scripted', 'captain': 'scripted'},
    'random': {'skills': 'learned', 'individual': 'random', 'captain': 'random'},
    'chase': {'skills': 'chase', 'individual': 'none', 'captain': 'none'},
}
LAYERS = ('skills', 'individual', 'captain')
# after every percept reader is matched, the simulator waits this long before cycle 0 for the players' own
# links (request, command replay, strategy) to match too (sync mode: 0.5 s was not always enough for 26
# processes started at once) and, in real time, for the burst of discovery work of 47 processes finding
# each other to pass, which otherwise makes the first cycles' commands late
START_DELAY_S = 2.0
MAX_RESTARTS = 3        # per node: one that keeps dying (a broken weights file) is not restarted for ever
UNSEEN_QUIET_S = 10.0   # a node whose log is this long quiet after its start-up line, not in the ROS graph: restarted
GROUPS = ('node', 'player', 'side')     # il match --group: which built-in nodes share a process
IMPLEMENTATIONS = {
    'skills': ('learned', 'chase'),
    'individual': ('learned', 'scripted', 'random', 'none'),
    'captain': ('learned', 'scripted', 'random', 'none'),   # and fixed:<formation>
}


def add_parser(sub) -> None:
    p = sub.add_parser('match', help='play a match: the simulator and every player as ROS 2 processes')
    p.add_argument('--players', type=int, default=11, help='players a side, 1..11 (default 11)')
    p.add_argument('--cycles', type=int, default=0, help='stop after this many cycles (default: two halves)')
    p.add_argument('--half-time', type=int, default=3000, help='cycles per half (default 3000)')
    p.add_argument('--mode', choices=('sync', 'realtime'), default='sync',
                   help='sync: a cycle once every command is in, as fast as the players go, reproducible; '
                        'realtime: 10 cycles a second, as the soccer server (default sync)')
    p.add_argument('--seed', type=seed_flag, default=0,
                   help='seed of the match: in sync mode the same seed gives the same match (default 0)')
    p.add_argument('--command-timeout', type=float, default=contract.SYNC_COMMAND_TIMEOUT_S,
                   help="sync mode: the simulator's longest wait for the players' commands, s; "
                        "a skill node waits three quarters of it for its request, the other player nodes half of it "
                        f"for their inputs (default {contract.SYNC_COMMAND_TIMEOUT_S:g})")
    for side, team in (('left', 'learned'), ('right', 'scripted')):
        p.add_argument(f'--{side}', choices=sorted(TEAMS), default=team, help=f'the {side} team (default {team})')
        p.add_argument(f'--{side}-host', default='', metavar='PREFIX',
                       help=f"start the {side} team's processes through this command prefix, on another host: "
                            "'ip netns exec NS', or an ssh command (DDS must reach that host)")
        for layer in LAYERS:
            p.add_argument(f'--{side}-{layer}', default=None, metavar='IMPL',
                           help=f'override the {side} team\'s {layer} layer: {"|".join(IMPLEMENTATIONS[layer])}'
                                + ('|fixed:<formation>' if layer == 'captain' else '') + '|cmd:<command>')
        p.add_argument(f'--{side}-weights', type=Path, default=None, metavar='DIR',
                       help=f"the {side} team's learned layers from this folder instead of the shipped weights "
                            "(a stack retrained with `il train POLICY --out DIR --lower-dir DIR`): it must hold "
                            "the file of every learned layer the team plays")
    p.add_argument('--log', type=Path, default=None,
                   help='match log (JSON lines); default runs/<time>-seed<seed>/match.jsonl')
    p.add_argument('--group', choices=GROUPS, default='node',
                   help="node: every node a process of its own; player: a player's two nodes in one process; "
                        "side: every built-in node of a side in one (the same nodes, topics and match in fewer "
                        "processes: faster on few cores; default node)")
    p.add_argument('--restart-dead', action='store_true',
                   help=f'restart a player node that dies (the simulator excepted; at most {MAX_RESTARTS} times '
                        'each) and report the cycles lost')
    pictures = p.add_mutually_exclusive_group()
    pictures.add_argument('--render', type=render_flag, default=None, metavar='OUT',
                          help='after the match, write OUT.png (the field at six cycles) and OUT.gif (the replay) '
                               'instead of the picture beside the log')
    pictures.add_argument('--no-pictures', action='store_true',
                          help='write no picture: by default a match played to the end is drawn beside its log '
                               '(match.jsonl: match.png, the field at six cycles)')
    p.add_argument('--json', action='store_true', help='print one JSON line with the result at the end')
    p.add_argument('--startup-timeout', type=float, default=120.0,
                   help='seconds to wait for every node to come up (default 120)')
    p.set_defaults(run=run)


@dataclass
class Side:
    name: str
    skills: str
    individual: str
    captain: str
    host: list[str]     # command prefix that starts a process on the side's host ([] = here)
    weights: str = ''   # the folder of its learned layers' weights ('' = the shipped ones)


def sides(args) -> list[Side]:
    out = []
    for side in contract.SIDES:
        impl = dict(TEAMS[getattr(args, side)])
        for layer in LAYERS:
            override = getattr(args, f'{side}_{layer}')
            if override is not None:
                impl[layer] = override
        for layer, value in impl.items():
            ok = value in IMPLEMENTATIONS[layer] or value.startswith('cmd:') or (
                layer == 'captain' and value.startswith('fixed:'))
            if not ok:
                raise CliError(f'--{side}-{layer}: unknown implementation {value!r} '
                               f'(one of {", ".join(IMPLEMENTATIONS[layer])}, cmd:<command>'
                               + (', fixed:<formation>' if layer == 'captain' else '') + ')')
            if layer == 'captain' and value.startswith('fixed:'):
                name, known = value[len('fixed:'):], formations.load_dir()   # what the captain nodes read
                if name not in known:
                    raise CliError(f'--{side}-captain: no formation {name!r} in {value!r} '
                                   f'(one of {", ".join(sorted(known))})')
        if impl['skills'] == 'chase' and impl['individual'] != 'none':
            raise CliError(f'--{side}-individual: the chase player has no individual layer to drive')
        out.append(Side(side, **impl, host=_split(f'--{side}-host', getattr(args, f'{side}_host')),
                        weights=weights_folder(side, impl, getattr(args, f'{side}_weights'))))
    return out


def weights_folder(side: str, impl: dict, folder: Path | None) -> str:
    """--<side>-weights checked before any process starts: a folder holding the file of every learned layer
    the side's built-in nodes load (a node given a folder reads every file from it: a missing one would stop
    every player of the side)."""
    if folder is None:
        return ''
    if not folder.is_dir():
        raise CliError(f'--{side}-weights: no such folder: {folder}')
    from il_skills.skills import LEARNED
    needed = []
    if impl['skills'] == 'learned' or impl['individual'] in ('learned', 'scripted', 'random'):
        needed += [f'{name}.npz' for name in LEARNED]        # both nodes load every learned skill
    if impl['individual'] == 'learned':
        needed.append('dribble_pass.npz')
    if impl['captain'] == 'learned':
        needed.append('captain.npz')
    if not needed:
        raise CliError(f'--{side}-weights: the {side} team plays no learned layer of ours')
    missing = [f for f in needed if not (folder / f).is_file()]
    if missing:
        raise CliError(f'--{side}-weights: {folder} lacks {", ".join(missing)} (copy the shipped file of each '
                       'layer not retrained there)')
    return str(folder.resolve())


def captain_unum(side: Side, players: int) -> int:
    """The uniform number of a side's captain. A learned captain plays from the view of the player its Q-table
    was trained as (its meta's 'captain': `il train captain --captain`, which `il eval team` plays too) where
    the team has that player; every other captain, and a learned one whose player the team lacks, is player 6,
    or the last one of a smaller team."""
    if side.captain == 'learned':
        from il_skills.nets import QTable
        from il_team.node import WEIGHTS_DIR
        trained = QTable.load(Path(side.weights or WEIGHTS_DIR) / 'captain.npz', 'captain').meta.get('captain')
        if type(trained) is int and 1 <= trained <= players:
            return trained
    return min(6, players)


def _check(args) -> None:
    """Every number out of its range, in one line."""
    problems = []
    if not 1 <= args.players <= contract.MAX_PLAYERS:
        problems.append(f'--players must be 1..{contract.MAX_PLAYERS}, got {args.players}')
    if args.cycles < 0:
        problems.append(f'--cycles must be >= 0, got {args.cycles}')
    if not 1 <= args.half_time <= contract.MAX_HALF_TIME:
        problems.append(f'--half-time must be 1..{contract.MAX_HALF_TIME}, got {args.half_time}')
    if not 0 < args.command_timeout <= 60:
        problems.append(f'--command-timeout must be in (0, 60] s, got {args.command_timeout}')
    if not 0 < args.startup_timeout < math.inf:
        problems.append(f'--startup-timeout must be a number of seconds > 0, got {args.startup_timeout}')
    if problems:
        raise CliError('; '.join(problems))


def _split(option: str, text: str) -> list[str]:
    """A command line given on the command line, as argv; a broken one is a clear CLI error."""
    try:
        return shlex.split(text)
    except ValueError as e:
        raise CliError(f'{option}: cannot read {text!r} as a command line: {e}') from None


def _external(command: str, option: str, **fill) -> list[str]:
    try:         # a placeholder unknown ({bogus}, {0}) or that misuses its value ({side:d}, {side.x}, {unum[0]})
        text = command[len('cmd:'):].format(**fill)
    except (KeyError, IndexError, ValueError, AttributeError, TypeError) as e:
        raise CliError(f'{option}: bad placeholder in {command!r} ({e}); known: {{side}} {{unum}} {{ns}} '
                       f'{{captain}} {{key_file}}') from None
    argv = _split(option, text)
    if not argv:
        raise CliError(f'{option}: {command!r} names no program to run')
    return argv


def new_match_id() -> str:
    """A fresh id for the simulator's string parameter `match_id`. A letter first: 16 hex digits are digits alone
    once in some 1800 matches (or digits and one e), which `-p match_id:=...` hands the simulator as a number,
    and the simulator refuses it (a CI run lost a test match to '7342838833909268')."""
    return 'm' + secrets.token_hex(8)


@dataclass(frozen=True)
class Process:
    """A process of the match: one node, or (--group) a host of several (il_msgs_py.host)."""
    name: str                   # the node's fully qualified name; a host's: /<side> or /<side>/p<n>
    argv: list[str]
    nodes: tuple[str, ...]      # the nodes it runs


def group_of(node: str, group: str) -> str:
    """The process that runs a built-in node under --group: its own (node), its player's (player: /left/p3;
    a captain has one of its own) or its side's (side: /left)."""
    parts = node.strip('/').split('/')
    if group == 'side':
        return '/' + parts[0]
    if group == 'player' and len(parts) == 3:
        return '/' + '/'.join(parts[:2])
    return node


def plan(args, keys_dir: Path, match_id: str) -> list[Process]:
    """Every process of the match, by --group; an external node (cmd:...) is always a process of its own.
    Each player's command key is keys_dir/<side>-p<n>.key: the simulator refuses commands not signed with it.
    The simulator stamps match_id on its /game, /world and /sim/stats, so il match takes only its own match's."""
    n = args.players

    def waits(share: float) -> dict:
        """A player node's mode and, in sync mode, its longest wait for a cycle's inputs: its share of the
        command timeout, as the nodes' defaults (il_msgs_py.contract) relate them (in real time: their default)."""
        sync = {'input_timeout': args.command_timeout * share} if args.mode == 'sync' else {}
        return {'mode': args.mode, **sync}

    def external(side: Side, name: str, command: str, option: str, fill: dict) -> Process:
        return Process(name, side.host + _external(command, option, **fill), (name,))

    teams = sides(args)
    # the percept readers the simulator waits for before cycle 0: every built-in node reads its player's
    # (an external node may not)
    readers = sum(n * (int(not s.skills.startswith('cmd:')) + int(s.individual in ('learned', 'scripted', 'random')))
                  + int(s.captain != 'none' and not s.captain.startswith('cmd:')) for s in teams)
    processes = [Process('/sim', python_node('il_sim.node', 'sim', '', {
        'players_left': n, 'players_right': n, 'mode': args.mode, 'seed': args.seed,
        'half_time': args.half_time, 'max_cycles': args.cycles, 'wait_for_players': 2 * n,
        'wait_for_readers': readers, 'wait_for_observers': 1, 'start_delay': START_DELAY_S,
        'command_timeout': args.command_timeout, 'keys_dir': str(keys_dir), 'match_id': match_id}), ('/sim',))]
    for s in teams:
        nodes: list[NodeSpec | Process] = []        # built-in nodes, and the processes of external ones
        captain = captain_unum(s, n)
        weights = {'weights_dir': s.weights} if s.weights else {}     # the nodes' default: the shipped weights
        table = {'policy_path': str(Path(s.weights) / 'captain.npz')} if s.weights else {}
        for unum in range(1, n + 1):
            ns = contract.player_namespace(s.name, unum)
            key_file = str(auth.key_path(keys_dir, s.name, unum))
            fill = dict(side=s.name, unum=unum, ns=ns, captain=captain, key_file=key_file)
            # no use_sim_time: the nodes never read the ROS clock (the cycle is in every message, timers run on
            # wall time), and 47 reliable /clock readers cost a quarter of an 11 v 11 match's speed
            base = {'side': s.name, 'unum': unum}
            if s.skills.startswith('cmd:'):
                nodes.append(external(s, f'{ns}/skills', s.skills, f'--{s.name}-skills', fill))
            elif s.skills == 'chase':
                nodes.append(NodeSpec(f'{ns}/chase', 'il_skills.chase:ChasePlayer', 'chase', ns,
                                      {**base, 'key_file': key_file}))
            else:
                nodes.append(NodeSpec(f'{ns}/skills', 'il_skills.node:SkillNode', 'skills', ns, {
                    **base, 'key_file': key_file, **weights, **waits(contract.SYNC_REQUEST_SHARE)}))
            if s.individual.startswith('cmd:'):
                nodes.append(external(s, f'{ns}/individual', s.individual, f'--{s.name}-individual', fill))
            elif s.individual != 'none':
                nodes.append(NodeSpec(f'{ns}/individual', 'il_individual.node:IndividualNode', 'individual', ns, {
                    **base, 'policy': s.individual, 'seed': args.seed, **weights,
                    **waits(contract.SYNC_INPUT_SHARE)}))
        fill = dict(side=s.name, unum=captain, ns=f'/{s.name}', captain=captain, key_file='')
        if s.captain.startswith('cmd:'):
            nodes.append(external(s, f'/{s.name}/captain', s.captain, f'--{s.name}-captain', fill))
        elif s.captain != 'none':
            nodes.append(NodeSpec(f'/{s.name}/captain', 'il_team.node:CaptainNode', 'captain', f'/{s.name}', {
                'side': s.name, 'captain': captain, 'policy': s.captain, 'seed': args.seed,
                **(table if s.captain == 'learned' else {}),
                **waits(contract.SYNC_INPUT_SHARE)}))
        groups: dict[str, list[NodeSpec]] = {}      # host name -> its nodes, in the order they come
        for node in nodes:
            if isinstance(node, Process):
                processes.append(node)
            else:
                groups.setdefault(group_of(node.name, args.group), []).append(node)
        for name, specs in groups.items():
            if len(specs) == 1:
                processes.append(Process(specs[0].name, s.host + specs[0].argv(), (specs[0].name,)))
            else:
                processes.append(Process(name, s.host + host_argv(specs), tuple(spec.name for spec in specs)))
    return processes


class MatchLog:
    """The match log: one compact JSON line per cycle (ground truth, play mode, score, and every player's
    latest layer decisions), flushed as it is written, so a crash loses at most the line being written."""

    def __init__(self, path: Path):
        self.path = path
        try:
            self.file = open(path, 'w')
        except OSError as e:              # a file of another user, say: before any process starts
            raise CliError(f'--log: cannot write {path}: {e.strerror or e}') from None
        self.failure: str | None = None     # why the log stopped taking lines (a full disk, a lost mount)

    def write(self, record: dict) -> None:
        if self.failure:
            return
        try:
            self.file.write(json.dumps(record, separators=(',', ':')) + '\n')
            self.file.flush()
        except OSError as e:
            self.failure = (f'cannot write the match log {self.path} at cycle {record["cycle"]} (score '
                            f'{record["score_left"]}:{record["score_right"]}): {e.strerror or e}; the match was '
                            f'stopped, and the log keeps the cycles before')

    def close(self) -> None:
        try:
            self.file.close()
        except OSError:       # only after a write that failed and said so: what is left is that line
            pass


def inputs_without_messages(group: ProcessGroup, teams: list[Side]) -> dict[str, list[str]]:
    """node name -> the input topics it took no valid message from in the whole match, by the count each il
    node logs as it exits (external nodes log none and are left out), but for the inputs of a layer run as
    'none' (nobody publishes them). The ROS graph cannot show this: it lists both ends of a topic even when
    DDS never linked them."""
    unpublished = {s.name: {topic for topic, layer in (('skill', s.individual), ('strategy', s.captain))
                            if layer == 'none'} for s in teams}
    out = {}
    for name, process in group.last_processes():
        side = name.strip('/').split('/')[0]
        taken = process.inputs_taken(name) or {}
        missing = sorted(t for t, count in taken.items() if count == 0 and t not in unpublished.get(side, ()))
        if missing:
            out[name] = missing
    return out


def waits_ran_out(group: ProcessGroup, sim_timeouts: int) -> dict[str, dict[str, int]]:
    """node name -> input -> the waits for it that ran out, by the count each il node logs as it exits, and
    '/sim' -> 'command' -> the cycles the simulator stepped without every command; only the non-zero ones. In
    sync mode the match reproduces its seed only if this is empty."""
    out = {'/sim': {'command': sim_timeouts}} if sim_timeouts else {}
    for name, process in group.last_processes():
        ran_out = {topic: count for topic, count in (process.waits_ran_out(name) or {}).items() if count}
        if ran_out:
            out[name] = ran_out
    return out


def render_pictures(log_path: Path, out: Path, png_of_cycles_to: int | None = None) -> None:
    """Once the match is over: OUT.png and OUT.gif from its log, or one line saying why there are none (a log
    without a cycle: the match was stopped before its first; a picture that cannot be written, on a disk full
    since the match began), the result still printed after it. With png_of_cycles_to (the last cycle), OUT.png
    alone, which needs only the records of its six cycles of 0..that one: the log is then read without being
    held whole."""
    from .render import read_log, render, snapshot_cycles
    png_only = png_of_cycles_to is not None
    cycles = snapshot_cycles(0, max(png_of_cycles_to, 0)) if png_only else None
    records = read_log(log_path, set(cycles) if png_only else None)[0]
    if not records:
        print(f'no pictures: {log_path} holds no cycle to draw', flush=True)
        return
    try:
        written = render(records, out, cycles, gif=not png_only)
    except OSError as e:
        print(f'no pictures: cannot write {e.filename or out}: {e.strerror or e}', flush=True)
        return
    for path in written:
        print(f'wrote {path}', flush=True)


def picture_beside(log_path: Path) -> Path:
    """OUT of the picture drawn by default: the log's name less its suffix (match.jsonl: match.png), never the
    log's own name (a log named match.png: match.png.png)."""
    out = log_path.with_suffix('')
    return log_path if out.with_name(out.name + '.png') == log_path else out


def run(args) -> int:
    from rclpy.node import Node
    from std_msgs.msg import String

    from il_msgs_py import node_main
    from il_msgs_py.messages import (CaptainDecision, Command, GameState, IndividualDecision,
                                     SimStats, TeamStrategy, WorldState)
    from il_msgs_py.qos import topic_qos
    from il_msgs_py.rejections import Rejections

    _check(args)
    if args.log is not None and (not args.log.name or args.log.is_dir()):
        raise CliError(f'--log: {args.log} is a folder: name the log file, e.g. {args.log / "match.jsonl"}')
    run_dir = Path('runs') / f'{datetime.now():%Y%m%d-%H%M%S}-seed{args.seed}'
    log_path = args.log or run_dir / 'match.jsonl'
    # keys and node logs beside the match log, in a folder of this match's own (matches may share a folder)
    own = log_path.with_name(log_path.stem + '.run')
    if own == log_path:
        raise CliError(f'--log: {log_path} is named as the folder of its keys and node logs ({own}): name it '
                       f'otherwise, e.g. {log_path.with_suffix(".jsonl")}')
    if own.exists() and not own.is_dir():
        raise CliError(f'--log: {own}, the folder of the keys and node logs beside the log, is a file')
    keys_dir = own / 'keys'
    match_id = new_match_id()
    planned = plan(args, keys_dir, match_id)       # every layer's flag checked before a file is made
    if args.render:
        output_folder(args.render.parent, '--render')      # drawn at the end: checked before the match
    output_folder(log_path.parent, '--log')
    log = MatchLog(log_path)
    auth.write_keys(keys_dir, [(side, u) for side in contract.SIDES for u in range(1, args.players + 1)])
    group = ProcessGroup(log_dir=own / 'logs')
    stop = node_main.init()

    node = Node('match')
    state = {'game': None, 'last_cycle': -1, 'log_missing': 0, 'shared_from': None, 'taken_by': None}

    def between_spins():
        # Ctrl-C sets `stop` (node_main.init): it is turned into KeyboardInterrupt here, between spins
        if stop.is_set():
            raise KeyboardInterrupt
        if state['taken_by'] is not None:
            raise DomainTaken(f'another match is playing on ROS_DOMAIN_ID={node.context.get_domain_id()} '
                              f"({state['taken_by']}, before this match's first cycle): the players of two matches "
                              "on one domain take both simulators' percepts. Start this one with another "
                              'ROS_DOMAIN_ID (./run picks one from its PID when none is set)')
    decisions: dict[str, dict] = {}     # 'left/3' -> {'individual': ..., 'command': ...}
    strategy: dict[str, dict] = {}      # side -> latest TeamStrategy / CaptainDecision

    # Two matches on one domain. What another simulator publishes is not taken. Received before this match's
    # first cycle, it comes from a match that was there first: il match stops at once, before its players
    # disturb that one for long (its simulator would not start beside the other either:
    # contract.SHARED_DOMAIN_WAIT_S). Seen in play, the other joined (or is a simulator started by hand): this
    # match goes on, but its players may have taken the other's messages, so it is not its seed's own.
    foreign = Counter()         # topic -> messages of another match's simulator, not taken

    def shared(what: str):
        if state['last_cycle'] < 0:
            state['taken_by'] = state['taken_by'] or what
        elif state['shared_from'] is None:
            state['shared_from'] = state['last_cycle']
            print(f'another match shares ROS_DOMAIN_ID={node.context.get_domain_id()} from cycle '
                  f'{state["shared_from"]} ({what}): its messages are not taken, but the players of both may '
                  "take each other's, so this match is not its seed's own (said once)", flush=True)

    # a malformed message is counted by reason and logged the first time (a flood of them once filled the pipe
    # to a caller that reads il match's output only at the end: il match blocked writing, its /world reader's
    # last 100 messages moved on without it, and the log lost every cycle of the flood)
    rejections = Rejections(node.get_logger().warning)

    def keep(cls, topic, on):
        def callback(msg):
            value = rejections.decode(cls, msg, topic)
            if value is None:
                return
            if getattr(value, 'match', match_id) != match_id:        # a simulator's message, not this match's
                foreign[topic] += 1
                shared(f"a {topic} message of another match (match id {value.match or 'none'})")
            else:
                on(value)
        return callback

    restarted: dict[str, dict] = {}     # player key -> its restarted node's name, cycle it died, cycle it was up
    restarts: dict[str, int] = {}       # node name -> times it died

    def on_command(key, c):
        decisions.setdefault(key, {}).update(command=c.body.to_dict() if c.body is not None else None)
        r = restarted.get(key)
        if r is not None and r['up'] is not None and c.body is not None:
            del restarted[key]
            print(f'player {key} plays again at cycle {c.cycle}: {c.cycle - r["up"]} cycles after its node was '
                  f'back up, {c.cycle - r["died"]} cycles lost in all', flush=True)

    def note_restarted_up():
        # a restarted node is up once it has logged its first line (every il node does at the end of its
        # start-up); the ROS graph cannot tell, as it lists the dead node until its lease runs out
        for r in restarted.values():
            if r['up'] is None and state['game'] is not None and r['process'].log_path.stat().st_size > r['log_size']:
                r['up'] = state['game'].cycle

    def report_dead(starting: bool = False):
        """Say which nodes died and restart them if asked; before the match's first cycle (`starting`), one that
        died and is not restarted ends il match: while the nodes start the match would wait for it until
        --startup-timeout, and a node can be in the ROS graph before it loads its layer (its weights), which
        may fail once il match has seen every node up."""
        for dead in group.newly_dead():
            if dead is sim_process:
                continue
            print(f'{dead.describe()} exited with code {dead.popen.returncode}; last lines:\n'
                  + ''.join(dead.tail(5)), flush=True)
            restarts[dead.name] = restarts.get(dead.name, 0) + 1
            if starting and not (args.restart_dead and restarts[dead.name] <= MAX_RESTARTS):
                raise CliError(f'{dead.name} exited before the match began (exit code '
                               f'{dead.popen.returncode}): no match was played')
            if args.restart_dead and restarts[dead.name] > MAX_RESTARTS:
                print(f'{dead.name} died {restarts[dead.name]} times: not restarting it again; '
                      f'the match goes on without it', flush=True)
            elif args.restart_dead:
                log_size = dead.log_path.stat().st_size
                process = group.start(dead.name, dead.argv, append=True, nodes=dead.nodes)
                g = state['game']
                for name in dead.nodes:
                    parts = name.strip('/').split('/')
                    if len(parts) == 3:           # /<side>/p<n>/<node>: a player's node
                        restarted[f'{parts[0]}/{parts[1][1:]}'] = {'process': process, 'log_size': log_size,
                                                                   'died': g.cycle if g else 0, 'up': None}
                print(f'restarted {dead.name}', flush=True)
            else:
                print('the match goes on without it', flush=True)

    def restart_unseen(names) -> list[NodeProcess]:
        """Restart the process of each node of `names` whose process runs and whose log has had a line (every il
        node logs its first at the end of its start-up) and then none for UNSEEN_QUIET_S, yet which the ROS graph
        does not list: DDS discovery missed its participant. il match asks from half --startup-timeout on, and
        restarts a node once. Seen once (thirty-first session): a skill node that logged at 6 s was never listed in the
        120 s that il match waited, while the other 46 nodes were up within about 40 s. A node that never
        logged is left to --startup-timeout: it is still starting, or it makes no node. Returns the processes
        started in their place."""
        restarted_now = []
        for process in {p.name: p for p in map(group.latest, sorted(names))}.values():
            try:
                log = process.log_path.stat()
            except OSError:
                continue
            quiet = time.time() - log.st_mtime
            if process.popen.poll() is None and log.st_size > 0 and quiet >= UNSEEN_QUIET_S:
                unseen = sorted(set(process.nodes) & set(names))
                what = 'it' if len(process.nodes) == 1 else 'its process ' + process.describe()
                print(f'{", ".join(unseen)} logged its start-up {quiet:.0f} s ago but is not in the ROS graph: '
                      f'restarting {what}', flush=True)
                restarted_now.append(group.restart(process))
        return restarted_now

    def on_world(world):
        if world.cycle != state['last_cycle']:
            # the simulator publishes every cycle; a reader that fell more than its 100 behind lost some
            state['log_missing'] += max(world.cycle - state['last_cycle'] - 1, 0)
            state['last_cycle'] = world.cycle
            record = world.to_dict()
            del record['match']         # the log is the ground truth of one match: its digest is the match's
            log.write({**record, 'strategy': dict(strategy), 'decisions': dict(decisions)})

    node.create_subscription(String, contract.GAME_TOPIC, keep(GameState, 'game', lambda g: state.update(game=g)),
                             topic_qos('game'))
    node.create_subscription(String, contract.SIM_STATS_TOPIC,
                             keep(SimStats, 'sim_stats', lambda t: state.update(stats=t)), topic_qos('sim_stats'))
    for side in contract.SIDES:
        node.create_subscription(String, contract.strategy_topic(side), keep(
            TeamStrategy, 'strategy', lambda t: strategy.setdefault(t.side, {}).update(formation=t.formation)),
            topic_qos('strategy'))
        node.create_subscription(String, contract.captain_decision_topic(side), keep(
            CaptainDecision, 'captain_decision',
            lambda c: strategy.setdefault(c.side, {}).update(state=c.state, q=c.q_values)),
            topic_qos('captain_decision'))
        for unum in range(1, args.players + 1):
            key = f'{side}/{unum}'
            node.create_subscription(String, contract.decision_topic(side, unum), keep(
                IndividualDecision, 'decision', lambda d, k=key: decisions.setdefault(k, {}).update(
                    strategy=d.strategy, skill=d.skill, args=d.args)), topic_qos('decision'))
            node.create_subscription(String, contract.command_topic(side, unum), keep(
                Command, 'command', lambda c, k=key: on_command(k, c)), topic_qos('command'))
    executor = node_main.executor(node)
    sim_process = None
    was_interrupted = False
    try:     # whatever ends the match, il match tears its own node down (node_main.shut_down)
        try:
            for planned_process in planned:
                try:
                    p = group.start(planned_process.name, planned_process.argv, nodes=planned_process.nodes)
                except OSError as e:          # a missing program in cmd:... or --<side>-host
                    raise CliError(f'cannot start {planned_process.name} ({planned_process.argv[0]}): '
                                   f'{e.strerror}') from None
                sim_process = sim_process or p
            print(f'started {len(planned)} processes (ROS_DOMAIN_ID={os.environ.get("ROS_DOMAIN_ID", "0")}), '
                  f'logs in {group.log_dir}', flush=True)
            expected = {name for planned_process in planned for name in planned_process.nodes}
            deadline = time.monotonic() + args.startup_timeout
            unseen_from = deadline - args.startup_timeout / 2
            unseen_restarted = set()
            last_report = 0.0
            while True:
                up = {(ns.rstrip('/') + '/' + n) for n, ns in node.get_node_names_and_namespaces()}
                if expected <= up:
                    break
                report_dead(starting=True)
                if time.monotonic() > unseen_from:
                    for process in restart_unseen(expected - up - unseen_restarted):
                        unseen_restarted.update(process.nodes)
                        sim_process = process if process.name == sim_process.name else sim_process
                if sim_process.popen.poll() is not None:
                    raise CliError(f'the simulator exited with code {sim_process.popen.returncode} before all nodes '
                                   f'were up (not up: {sorted(expected - up)}); last lines:\n'
                                   + ''.join(sim_process.tail(10)))
                if time.monotonic() > deadline:
                    raise CliError(f'nodes not up after {args.startup_timeout:.0f} s: {sorted(expected - up)}')
                if time.monotonic() - last_report > 5.0:
                    print(f'waiting for nodes: {len(expected & up)}/{len(expected)} up', flush=True)
                    last_report = time.monotonic()
                executor.spin_once(timeout_sec=0.1)
                between_spins()
            print(f'all {len(expected)} nodes up', flush=True)
            # the simulator starts the match once /world has its observer (wait_for_observers): subscribing only
            # now keeps it from playing while a node is not up, which would end in this script's error anyway
            node.create_subscription(String, contract.WORLD_TOPIC, keep(WorldState, 'world', on_world),
                                     topic_qos('world'))
            t0, c0, last_print, last_check, last_graph_check = time.monotonic(), None, 0.0, 0.0, 0.0
            over = False            # the simulator has published its last cycle
            while True:
                executor.spin_once(timeout_sec=0.05)
                between_spins()
                if log.failure:       # a match nobody can replay or score from its log is not worth playing on
                    raise CliError(log.failure)
                now = time.monotonic()
                # a cycle brings ~50 messages, each its own spin_once: look at the processes ten times a second
                if now - last_check < 0.1:
                    continue
                last_check = now
                if sim_process.popen.poll() is not None:
                    break
                g = state['game']
                if not over and g is not None and (g.play_mode == 'time_over' or 0 < args.cycles <= g.cycle):
                    # the last cycle is out: the players have nothing left to act on. Stopped now, not once the
                    # simulator has exited (about a second later), they take no silence for a simulator gone
                    over = True
                    group.interrupt(keep=sim_process)
                if not over:
                    report_dead(starting=state['last_cycle'] < 0)
                    note_restarted_up()
                # in play, a simulator that joined the domain; before, one the graph lists may be a killed one
                # that is still listed (its lease), which this match's simulator waits out
                if state['last_cycle'] >= 0 and now - last_graph_check >= 1.0:
                    last_graph_check = now
                    if node.count_publishers(contract.WORLD_TOPIC) > 1:
                        shared(f'two simulators publish {contract.WORLD_TOPIC}')
                if g is not None and now - last_print >= 2.0:
                    if c0 is None:
                        t0, c0 = now, g.cycle
                    rate = (g.cycle - c0) / max(now - t0, 1e-6)
                    print(f'cycle {g.cycle:5d}  half {g.half}  {g.play_mode:15s}  score {g.score_left}:{g.score_right}'
                          f'  {rate:6.1f} cycles/s', flush=True)
                    last_print = now
            end = time.monotonic() + 0.5          # drain what the simulator published last
            while time.monotonic() < end:
                executor.spin_once(timeout_sec=0.05)
                between_spins()
            if log.failure:
                raise CliError(log.failure)
            if sim_process.popen.returncode == contract.EXIT_DOMAIN_TAKEN:
                raise DomainTaken(f'the simulator did not start the match (exit code {contract.EXIT_DOMAIN_TAKEN}); '
                                  'last lines:\n' + ''.join(sim_process.tail(5)))
            if sim_process.popen.returncode != 0:
                print(f'the simulator exited with code {sim_process.popen.returncode}; last lines:\n'
                      + ''.join(sim_process.tail(10)), flush=True)
        except KeyboardInterrupt:
            was_interrupted = True
            print('interrupted: stopping every process', flush=True)
        finally:
            group.stop_all()
            log.close()
        g = state['game']
        if g is None and was_interrupted:
            print('interrupted before the simulator had sent a game state: no match was played', flush=True)
            return 130
        if g is None:
            raise CliError('no game state was received from the simulator')
        silent = inputs_without_messages(group, sides(args))
        for name, topics in silent.items():
            print(f'{name} took no valid message on {", ".join(topics)} in {g.cycle} cycles (its own count): '
                  f'its publisher never reached it, or sent nothing valid', flush=True)
        # cycles lost between those logged, and after the last one but for a Ctrl-C's (its last /world may not
        # have come before il match stopped taking them)
        missing = state['log_missing'] + (0 if was_interrupted else max(g.cycle - state['last_cycle'], 0))
        if missing:
            print(f'the match log misses {missing} of the {g.cycle + 1} cycles played: il match fell behind the '
                  "simulator's /world (its reader keeps the last 100), and a replay of the log lacks them",
                  flush=True)
        if rejections.counts:
            print(f'il match ignored {sum(rejections.counts.values())} malformed messages (by topic and reason: '
                  f'{dict(rejections.counts)})', flush=True)
        ran_out = waits_ran_out(group, state['stats'].waited_timeouts if 'stats' in state else 0)
        if args.mode == 'sync' and ran_out:
            print(f'not reproducible from seed {args.seed}: waits ran out (a node stalled, hung or died), and a '
                  f'rerun may differ from the first of them on: '
                  + '; '.join(f'{name} {counts}' for name, counts in ran_out.items()), flush=True)
        if state['shared_from'] is not None:
            print(f'not reproducible from seed {args.seed}: another match shared the ROS domain from cycle '
                  f'{state["shared_from"]} on (its messages not taken: {dict(foreign)})', flush=True)
        # an interrupted match's score is not a result: a line and an exit code (130, as a shell's) of its own
        head = 'interrupted: score' if was_interrupted else 'final score'
        print(f'{head} {g.score_left}:{g.score_right} after {g.cycle} cycles ({g.play_mode}); log {log.path}',
              flush=True)
        if args.render:
            render_pictures(log.path, args.render)
        elif not args.no_pictures and not was_interrupted:     # a Ctrl-C is answered at once
            render_pictures(log.path, picture_beside(log.path), png_of_cycles_to=state['last_cycle'])
        if args.json:
            print(json.dumps({'score': [g.score_left, g.score_right], 'cycles': g.cycle, 'log': str(log.path),
                              'interrupted': was_interrupted, 'log_missing_cycles': missing,
                              'shared_domain_from_cycle': state['shared_from'],
                              'inputs_without_messages': silent,
                              'waits_ran_out': ran_out}), flush=True)
        return 130 if was_interrupted else 0
    finally:
        node_main.shut_down([node], executor)

