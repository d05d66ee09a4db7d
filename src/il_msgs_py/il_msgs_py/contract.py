"""Topic names, QoS settings and the constants every il node agrees on.

No ROS imports here (the simulator core uses this); il_msgs_py.qos turns QOS into rclpy profiles.
"""
import socket
from dataclasses import dataclass
from pathlib import Path

SCHEMA_VERSION = 1
SIDES = ('left', 'right')
MAX_PLAYERS = 11
MAX_MESSAGE_CHARS = 65536
MAX_HALF_TIME = 10 ** 8     # cycles of a half (115 days of game time): the simulator counts cycles in int32
MAX_SEED = 2 ** 63 - 1      # seeds are ROS integer parameters (int64)
VIEW_WIDTHS = ('narrow', 'normal', 'wide')
PLAY_MODES = (
    'before_kick_off', 'kick_off_l', 'kick_off_r', 'play_on', 'kick_in_l', 'kick_in_r',
    'corner_kick_l', 'corner_kick_r', 'goal_kick_l', 'goal_kick_r', 'free_kick_l', 'free_kick_r',
    'goal_l', 'goal_r', 'time_over')

CLOCK_TOPIC = '/clock'
GAME_TOPIC = '/game'
WORLD_TOPIC = '/world'
WORLD_MARKERS_TOPIC = '/world_markers'
SIM_STATS_TOPIC = '/sim/stats'

# Fast DDS discovery timing for every il process (see the file): the launcher sets
# FASTRTPS_DEFAULT_PROFILES_FILE to it unless the user set their own.
FASTDDS_PROFILE = Path(__file__).with_name('fastdds_profile.xml')

# ROS_DOMAIN_IDs whose DDS ports stay out of Linux's ephemeral range (32768-60999), where the kernel binds
# outgoing sockets, other participants' among them, and so can take a port a participant needs: a
# participant's ports are 7400 + 250 x domain + 10..137 (up to 64 participants a host with
# fastdds_profile.xml), so 1..100 and 215..231, as the ROS 2 docs' "About Domain ID" advise (0 is everyone's
# default; 232 overflows port 65535 at 64 participants). Tests and `il tournament` take their domains from it.
SAFE_DOMAINS = (*range(1, 101), *range(215, 232))


def discovery_port(domain: int, participant: int) -> int:
    """The unicast discovery port that participant id `participant` of `domain` binds (RTPS's well-known
    ports: 7400 + 250 x domain + 10 + 2 x id; ids 0..119 fill the domain's block)."""
    return 7400 + 250 * int(domain) + 10 + 2 * int(participant)


def domain_in_use(domain: int) -> bool:
    """Whether a DDS participant of this host (this network namespace) is on `domain`: one holds a port of the
    domain's unicast block (discovery_port). A bind probe: it sends nothing and sees no participant of another
    host. Tests and `il tournament` pick only domains that no process here holds, so that a test run beside a
    tournament, or two tournaments, do not share one."""
    for participant in range(120):
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
            try:
                probe.bind(('0.0.0.0', discovery_port(domain, participant)))
            except OSError:
                return True
    return False


def free_domain(start: int) -> int:
    """The first of 1..100, from `start` on (wrapping round), that no process of this host is on (`start` when
    every one is): the domain `./run` and `il` take when ROS_DOMAIN_ID is not set, from one picked by PID, so
    that two commands at once do not share one (0 is everyone's default: avoided)."""
    order = (*range(start, 101), *range(1, start))
    return next((d for d in order if not domain_in_use(d)), start)


# Waits, s of wall time. In sync mode each wait is long enough that only a node dead or hung makes it run out (a
# match reproduces its seed only while none does), and a layer waits longer than the layer above it, which
# waits too: the simulator for the players' commands SYNC_COMMAND_TIMEOUT_S, a skill node for its skill request
# three quarters of that (its individual-strategy node may itself be waiting out a stalled captain), the
# individual-strategy and captain nodes for their inputs half of it. 4 s covers a stall of a second or two and
# the catch-up after it (up to a second on a loaded machine: with 2 s, a captain stopped for 1.2 s made its
# players' waits run out). In real time a node waits well inside a cycle (il match sets it there).
SYNC_COMMAND_TIMEOUT_S = 8.0
SYNC_REQUEST_SHARE = 0.75           # a skill node's wait, of the command timeout
SYNC_INPUT_SHARE = 0.5              # an individual-strategy or captain node's wait, of the command timeout
SYNC_REQUEST_TIMEOUT_S = SYNC_COMMAND_TIMEOUT_S * SYNC_REQUEST_SHARE
SYNC_INPUT_TIMEOUT_S = SYNC_COMMAND_TIMEOUT_S * SYNC_INPUT_SHARE
REALTIME_INPUT_TIMEOUT_S = 0.04

# One match a ROS domain: a second simulator on it would send its percepts to the same player topics and take the
# same players' commands. The simulator waits SHARED_DOMAIN_WAIT_S before its first cycle for another one that
# publishes /game to go (a killed process stays in the graph until its lease in fastdds_profile.xml, 10 s, runs
# out), and else exits with EXIT_DOMAIN_TAKEN, as il match does when another match holds its domain.
SHARED_DOMAIN_WAIT_S = 12.0
EXIT_DOMAIN_TAKEN = 3

# the simulator's modes, which its player nodes are told too: sync (a cycle when every command is in) | realtime
MODES = ('sync', 'realtime')


def check_mode(mode) -> str:
    """The mode, or a ValueError naming the modes (the simulator's and each player node's `mode` parameter)."""
    if mode not in MODES:
        raise ValueError(f'mode must be one of {", ".join(MODES)}, got {mode!r}')
    return mode


def _check_side(side) -> str:
    if side not in SIDES:
        raise ValueError(f'side must be one of {SIDES}, got {side!r}')
    return side


def player_namespace(side: str, unum: int) -> str:
    """'/left/p3' for side 'left', uniform number 3."""
    _check_side(side)
    if isinstance(unum, bool) or not isinstance(unum, int) or not 1 <= unum <= MAX_PLAYERS:
        raise ValueError(f'unum must be an int in 1..{MAX_PLAYERS}, got {unum!r}')
    return f'/{side}/p{unum}'


def percept_topic(side: str, unum: int) -> str:
    return player_namespace(side, unum) + '/percept'


def command_topic(side: str, unum: int) -> str:
    return player_namespace(side, unum) + '/command'


def skill_topic(side: str, unum: int) -> str:
    return player_namespace(side, unum) + '/skill'


def world_model_topic(side: str, unum: int) -> str:
    return player_namespace(side, unum) + '/world_model'


def decision_topic(side: str, unum: int) -> str:
    return player_namespace(side, unum) + '/decision'


def captain_decision_topic(side: str) -> str:
    return f'/{_check_side(side)}/captain/decision'


def strategy_topic(side: str) -> str:
    return f'/{_check_side(side)}/strategy'


@dataclass(frozen=True)
class QosSpec:
    reliability: str  # 'reliable' | 'best_effort'
    durability: str  # 'volatile' | 'transient_local'
    depth: int  # history is always keep_last


QOS = {
    # reliable so that both reliable and best-effort (rclpy's own time source) subscribers match
    'clock': QosSpec('reliable', 'volatile', 1),
    # latest value kept for late joiners
    'latched': QosSpec('reliable', 'transient_local', 1),
    # the last 10 s of play kept for late joiners: a logger that starts with the match misses nothing while
    # its reader is still being matched (a reliable writer only resends what is still in its history)
    'world': QosSpec('reliable', 'transient_local', 100),
    'markers': QosSpec('reliable', 'volatile', 1),
    # reliable: in sync mode a lost percept makes the player miss its cycle, the simulator wait out its command
    # timeout and the match differ from its seed's (seen with best effort: a node stalled for 1.5 s, on a loaded
    # machine, lost the percept sent meanwhile); a best-effort reader (sensor-data QoS) still matches
    'percept': QosSpec('reliable', 'volatile', 5),
    'command': QosSpec('reliable', 'volatile', 10),
    'skill': QosSpec('reliable', 'volatile', 5),
    # sent every cycle and acted on the cycle after: with depth 1 a reliable writer overwrites a sample a slow
    # reader has not taken yet, and that player would switch a cycle late; late joiners still get the latest
    'strategy': QosSpec('reliable', 'transient_local', 10),
    # for people and loggers: losing one is harmless
    'debug': QosSpec('best_effort', 'volatile', 5),
}


@dataclass(frozen=True)
class TopicSpec:
    name_pattern: str  # {side} in SIDES, {unum} in 1..MAX_PLAYERS
    msg_type_name: str
    qos_name: str  # key of QOS
    publisher: str
    subscribers: tuple[str, ...]
    message: str | None  # class in il_msgs_py.messages carried as JSON, None for non-JSON types
    doc: str


_STRING = 'std_msgs/msg/String'
TOPICS = {
    'clock': TopicSpec(
        CLOCK_TOPIC, 'rosgraph_msgs/msg/Clock', 'clock', 'sim', ('tools, nodes run with use_sim_time',), None,
        'Simulated time: cycle * cycle period (100 ms).'),
    'game': TopicSpec(
        GAME_TOPIC, _STRING, 'latched', 'sim', ('loggers', 'tools'), 'GameState',
        'Referee state: play mode, score, half, team sizes.'),
    'world': TopicSpec(
        WORLD_TOPIC, _STRING, 'world', 'sim', ('loggers', 'renderers', 'tests'), 'WorldState',
        'Ground truth of every object. Never for players.'),
    'world_markers': TopicSpec(
        WORLD_MARKERS_TOPIC, 'visualization_msgs/msg/MarkerArray', 'markers', 'sim', ('rviz',), None,
        'The world drawn for RViz in frame "field".'),
    'sim_stats': TopicSpec(
        SIM_STATS_TOPIC, _STRING, 'latched', 'sim', ('monitors', 'tests'), 'SimStats',
        'Running command counters of the simulator.'),
    'percept': TopicSpec(
        '/{side}/p{unum}/percept', _STRING, 'percept', 'sim',
        ("that player's skill node", "that player's individual-strategy node",
         "its side's captain node (for the captain)"), 'Percept',
        'What one player senses this cycle: body, visual (every 1-3 cycles), aural.'),
    'command': TopicSpec(
        '/{side}/p{unum}/command', _STRING, 'command', "that player's skill node",
        ('sim', "that player's individual-strategy node", "its side's captain node (for the captain)"), 'Command',
        "One player's commands for one cycle (the player nodes replay it in their world models)."),
    'skill': TopicSpec(
        '/{side}/p{unum}/skill', _STRING, 'skill', "that player's individual-strategy node",
        ("that player's skill node",), 'SkillRequest',
        'Which skill the player runs this cycle, with arguments, and what it says (a captain announcing).'),
    'world_model': TopicSpec(
        '/{side}/p{unum}/world_model', _STRING, 'debug', "that player's skill node", ('people', 'loggers'),
        'WorldModelSummary', 'What the player believes (self, ball, players tracked) and the skill it runs.'),
    'decision': TopicSpec(
        '/{side}/p{unum}/decision', _STRING, 'debug', "that player's individual-strategy node", ('people', 'loggers'),
        'IndividualDecision', 'The individual strategy, the skill chosen, the scores compared, why.'),
    'captain_decision': TopicSpec(
        '/{side}/captain/decision', _STRING, 'debug', "the side's captain node", ('people', 'loggers'),
        'CaptainDecision', 'The state the captain saw, its Q-values and the formation it chose.'),
    'strategy': TopicSpec(
        '/{side}/strategy', _STRING, 'strategy', "the side's captain", ("that side's individual-strategy nodes",),
        'TeamStrategy', 'Team formation, who is captain and when it chose; sent every cycle.'),
}
