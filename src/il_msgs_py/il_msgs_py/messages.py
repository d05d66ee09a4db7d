"""Typed messages of the il contract, carried as JSON in std_msgs/String.

Units: metres, degrees, cycles. Frame: origin at the centre spot, the left team attacks +x, y up, angles
counter-clockwise. Decoding validates strictly and raises only ContractError; encoding trusts the instance
(the simulator clamps command ranges itself, the decoder only rejects what cannot be a value).
"""
import json
import math
import re
from dataclasses import MISSING, dataclass, fields
from functools import cache
from typing import ClassVar

from .contract import MAX_MESSAGE_CHARS, MAX_PLAYERS, PLAY_MODES, SCHEMA_VERSION, SIDES, VIEW_WIDTHS
from .field import FLAG_NAMES, LINE_NAMES

MAX_STR_CHARS = 64
SAY_MAX_CHARS = 10
# Bounds on every number and integer of every message: far beyond any real value (positions of a few hundred
# metres, a match of some thousands of cycles, counters of millions), near enough that a receiver's arithmetic
# on a value (squares, products, loops over a cycle gap: 1e300 squared is inf, and inf - inf NaN) stays finite.
NUMBER_MAX = 1e9
INT_MAX = 2 ** 53       # integers that JSON readers of every language hold exactly
TAG_MAX_CHARS = 128
SENDERS = ('referee',) + SIDES
COUNT_KEYS = ('kick', 'dash', 'turn', 'catch', 'move', 'turn_neck', 'change_view', 'say')
_PRINTABLE = re.compile(r'[ -~]+')
MATCH_ID = re.compile(r'[0-9A-Za-z_-]{0,32}')      # the simulator's match_id parameter: '' or a token
_SAY = re.compile(r"[ !#-'*-~]+")  # printable ASCII without " ( ), which the server's parser would split on
_HEX = re.compile(r'[0-9a-f]+')


class ContractError(ValueError):
    """A message that breaks the contract; field is the dotted path of the offending value."""

    def __init__(self, field: str, reason: str):
        super().__init__(field, reason)  # args stay (field, reason) so that it pickles
        self.field, self.reason = field, reason

    def __str__(self) -> str:
        return f'{self.field}: {self.reason}'


# ---- validators: (value, path, constraints) -> typed value, or ContractError at path ----

def _show(v) -> str:
    if isinstance(v, (str, int, float, bool, type(None))):
        return repr(v)[:40]
    return {dict: 'an object', list: 'an array'}.get(type(v), type(v).__name__)


def _join(path: str, key: str) -> str:
    return f'{path}.{key}' if path else key


def _key(k) -> str:
    """An unknown key as it goes into an error's field path: escaped to printable ASCII and cut short, since
    receivers count refusals by that path and publish the counts (SimStats.rejected, whose keys are
    strings of the contract)."""
    return str(k).encode('unicode_escape').decode('ascii')[:40] or "''"


def _unique_keys(pairs: list) -> dict:
    d = dict(pairs)
    if len(d) != len(pairs):
        seen = set()
        twice = next(k for k, _ in pairs if k in seen or seen.add(k))
        raise ValueError(f'duplicate key {_key(twice)}')
    return d


def load_json(text: str):
    """json.loads, refusing an object that names a key twice: json.loads keeps the last one silently, so a
    sender's {"power": 100, "power": 0} would be read as one of the two without a word (costs ~60 us on an
    11 v 11 percept of ~4.6 kB, ~10% of its decode)."""
    return json.loads(text, object_pairs_hook=_unique_keys)


def _obj(v, p) -> dict:
    if not isinstance(v, dict):
        raise ContractError(p or 'data', f'expected an object, got {_show(v)}')
    return v


def _num(v, p, lo=-math.inf) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ContractError(p, f'expected a number, got {_show(v)}')
    try:
        f = float(v)
    except OverflowError:  # a JSON integer too large for a float
        f = math.inf
    if not math.isfinite(f):
        raise ContractError(p, 'not finite')
    if abs(f) > NUMBER_MAX:
        raise ContractError(p, f'beyond +-{NUMBER_MAX:g}')
    if f < lo:
        raise ContractError(p, f'{f} is below {lo}')
    return f


def _plain(v, lo: float = -NUMBER_MAX) -> bool:
    """v is a float that _num(v, p, lo) returns as it is: what a simulator sends. An int, a NaN, an infinity or
    a number out of range is not, and is left to _num (which takes an int as a float, and refuses the rest)."""
    return type(v) is float and lo <= v <= NUMBER_MAX


def _int(v, p, lo=0, hi=INT_MAX) -> int:
    if isinstance(v, bool) or not isinstance(v, int):
        raise ContractError(p, f'expected an integer, got {_show(v)}')
    if v < lo or v > hi:
        raise ContractError(p, f'{_show(v)} is outside {lo}..{hi}')
    return v


def _match_id(v, p) -> str:
    """The simulator's match_id parameter, stamped on what it publishes for loggers: '' when none was given."""
    return _str(v, p, pattern=MATCH_ID)


def _bool(v, p) -> bool:
    if not isinstance(v, bool):
        raise ContractError(p, f'expected true or false, got {_show(v)}')
    return v


def _str(v, p, choices=None, pattern=_PRINTABLE, max_len=MAX_STR_CHARS) -> str:
    if not isinstance(v, str):
        raise ContractError(p, f'expected a string, got {_show(v)}')
    if choices is not None:
        if v not in choices:
            raise ContractError(p, f'unknown value {_show(v)}')
    elif len(v) > max_len:
        raise ContractError(p, f'longer than {max_len} characters')
    elif not pattern.fullmatch(v):
        raise ContractError(p, f'empty or has characters outside {pattern.pattern}')
    return v


def _seq(v, p, item, **kw) -> tuple:
    if not isinstance(v, (list, tuple)):
        raise ContractError(p, f'expected an array, got {_show(v)}')
    return tuple(item(x, f'{p}[{i}]', **kw) for i, x in enumerate(v))


def _map(v, p, value, keys=None) -> dict:
    _obj(v, p)
    wrong = sorted(set(keys) ^ set(v), key=str) if keys is not None else ()
    if wrong:
        raise ContractError(_join(p, _key(wrong[0])), 'missing' if wrong[0] in keys else 'unknown key')
    return {_str(k, p): value(x, f'{p}.{k}') for k, x in v.items()}


def _arg(v, p):
    """A skill argument: string, integer or number, kept as given."""
    if isinstance(v, str):
        return _str(v, p)
    if isinstance(v, int) and not isinstance(v, bool):
        return _int(v, p, lo=-INT_MAX)
    return _num(v, p)


def _unum(v, p) -> int:
    return _int(v, p, lo=1, hi=MAX_PLAYERS)


@cache
def _defaults(cls) -> dict:
    """Field name -> default (MISSING if none) of dataclass cls; cached, as percepts go out every cycle."""
    return {f.name: f.default for f in fields(cls)}


class _Fields:
    """Reads one JSON object as the fields of dataclass cls: unknown keys are errors, keys with a
    dataclass default may be left out."""

    def __init__(self, d, path: str, cls):
        self.d, self.path = _obj(d, path), path
        self.defaults = _defaults(cls)
        for k in self.d:
            if k not in self.defaults:
                raise ContractError(_join(path, _key(k)), 'unknown key')

    def __call__(self, key, check, *args, opt=False, **kw):
        """check(value, path, *args, **kw); opt: null means None."""
        p = _join(self.path, key)
        if key not in self.d:
            if self.defaults[key] is MISSING:
                raise ContractError(p, 'missing')
            return self.defaults[key]
        v = self.d[key]
        return None if opt and v is None else check(v, p, *args, **kw)


def _json(v):
    if isinstance(v, _Message):
        return v.to_dict()
    if isinstance(v, tuple):
        return [_json(x) for x in v]
    if isinstance(v, dict):
        return {k: _json(x) for k, x in v.items()}
    return v


class _Message:
    def to_dict(self) -> dict:
        return {k: _json(getattr(self, k)) for k in _defaults(type(self))}

    @classmethod
    def from_dict(cls, d, path: str = ''):
        """Default for messages whose fields are all plain numbers; the others override it."""
        r = _Fields(d, path, cls)
        return cls(**{k: r(k, _num) for k in _defaults(cls)})

    def to_json(self) -> str:
        return json.dumps({'v': SCHEMA_VERSION, 'type': type(self).__name__, **self.to_dict()},
                          separators=(',', ':'), allow_nan=False)

    def encode(self):
        from std_msgs.msg import String  # lazy: the simulator core imports this module without ROS
        return String(data=self.to_json())

    @classmethod
    def decode(cls, msg):
        """From a std_msgs/String or its data str."""
        data = getattr(msg, 'data', msg)
        if not isinstance(data, str):
            raise ContractError('data', f'expected a str or std_msgs/String, got {type(data).__name__}')
        if len(data) > MAX_MESSAGE_CHARS:
            raise ContractError('data', f'too large: {len(data)} characters, limit {MAX_MESSAGE_CHARS}')
        try:
            d = _obj(load_json(data), 'data')
        except (ValueError, RecursionError) as e:  # ValueError also covers over-long integer literals
            raise ContractError('data', f'invalid JSON: {str(e)[:80]}') from None
        v, t = d.pop('v', None), d.pop('type', None)
        if type(v) is not int or v != SCHEMA_VERSION:
            raise ContractError('v', f'schema version {_show(v)}, expected {SCHEMA_VERSION}')
        if t != cls.__name__:
            raise ContractError('type', f'{_show(t)}, expected {cls.__name__!r}')
        return cls.from_dict(d)


# ---- commands: a player's skill node -> simulator ----

class _BodyCommand(_Message):
    KIND: ClassVar[str]

    def to_dict(self) -> dict:
        return {'kind': self.KIND, **super().to_dict()}

    @classmethod
    def from_dict(cls, d, path: str = ''):
        d = dict(_obj(d, path))
        _str(d.pop('kind', None), _join(path, 'kind'), choices=(cls.KIND,))
        return super().from_dict(d, path)


@dataclass(frozen=True)
class Dash(_BodyCommand):
    KIND: ClassVar[str] = 'dash'
    power: float
    direction: float = 0.0  # relative to the body


@dataclass(frozen=True)
class Turn(_BodyCommand):
    KIND: ClassVar[str] = 'turn'
    moment: float


@dataclass(frozen=True)
class Kick(_BodyCommand):
    KIND: ClassVar[str] = 'kick'
    power: float
    direction: float  # relative to the body


@dataclass(frozen=True)
class Catch(_BodyCommand):
    KIND: ClassVar[str] = 'catch'
    direction: float  # relative to the body


@dataclass(frozen=True)
class Move(_BodyCommand):
    KIND: ClassVar[str] = 'move'
    x: float
    y: float


BodyCommand = Dash | Turn | Kick | Catch | Move
BODY_COMMANDS = {c.KIND: c for c in (Dash, Turn, Kick, Catch, Move)}


def _body(v, p) -> BodyCommand:
    kind = _str(_obj(v, p).get('kind'), _join(p, 'kind'), choices=BODY_COMMANDS)
    return BODY_COMMANDS[kind].from_dict(v, p)


@dataclass(frozen=True)
class Command(_Message):
    cycle: int  # the cycle this command is for
    body: BodyCommand | None = None
    turn_neck: float | None = None  # degrees, relative to the current neck angle
    change_view: str | None = None  # one of VIEW_WIDTHS
    say: str | None = None  # at most SAY_MAX_CHARS printable ASCII characters without " ( )
    tag: str | None = None  # lowercase hex, room for an HMAC

    @classmethod
    def from_dict(cls, d, path: str = ''):
        r = _Fields(d, path, cls)
        return cls(cycle=r('cycle', _int), body=r('body', _body, opt=True),
                   turn_neck=r('turn_neck', _num, opt=True),
                   change_view=r('change_view', _str, opt=True, choices=VIEW_WIDTHS),
                   say=r('say', _str, opt=True, pattern=_SAY, max_len=SAY_MAX_CHARS),
                   tag=r('tag', _str, opt=True, pattern=_HEX, max_len=TAG_MAX_CHARS))


# ---- percept: simulator -> one player ----

@dataclass(frozen=True)
class BodySense(_Message):
    stamina: float
    effort: float
    recovery: float
    capacity: float
    speed: float  # m/cycle
    speed_dir: float  # relative to the neck
    head_angle: float  # neck relative to the body
    view_width: str  # one of VIEW_WIDTHS
    counts: dict[str, int]  # COUNT_KEYS -> commands executed so far

    @classmethod
    def from_dict(cls, d, path: str = ''):
        r = _Fields(d, path, cls)
        return cls(**{k: r(k, _num) for k in ('stamina', 'effort', 'recovery', 'capacity', 'speed',
                                               'speed_dir', 'head_angle')},
                   view_width=r('view_width', _str, choices=VIEW_WIDTHS),
                   counts=r('counts', _map, _int, keys=COUNT_KEYS))


@dataclass(frozen=True)
class SeenBall(_Message):
    dist: float
    dir: float  # relative to the neck
    distchg: float | None
    dirchg: float | None
    in_cone: bool  # False: sensed only by being within visible_distance

    @classmethod
    def from_dict(cls, d, path: str = ''):
        r = _Fields(d, path, cls)
        return cls(dist=r('dist', _num, lo=0.0), dir=r('dir', _num), distchg=r('distchg', _num, opt=True),
                   dirchg=r('dirchg', _num, opt=True), in_cone=r('in_cone', _bool))


@dataclass(frozen=True)
class SeenPlayer(_Message):
    dist: float
    dir: float  # relative to the neck
    side: str | None  # None: too far to tell the team
    unum: int | None  # None: too far to read the number
    distchg: float | None
    dirchg: float | None
    body_dir: float | None  # relative to the observer's neck
    head_dir: float | None
    in_cone: bool

    @classmethod
    def from_dict(cls, d, path: str = ''):
        # the bulk of a percept (up to 21 a visual): what a simulator sends is taken in one test (see _plain);
        # anything else goes the long way, which takes or refuses it the same and words the error
        if type(d) is dict and d.keys() == _SEEN_PLAYER_KEYS:
            side, unum, chg = d['side'], d['unum'], (d['distchg'], d['dirchg'], d['body_dir'], d['head_dir'])
            if (_plain(d['dist'], 0.0) and _plain(d['dir']) and (side is None or type(side) is str and side in SIDES)
                    and (unum is None or type(unum) is int and 1 <= unum <= MAX_PLAYERS)
                    and all(v is None or _plain(v) for v in chg) and type(d['in_cone']) is bool):
                return cls(d['dist'], d['dir'], side, unum, *chg, d['in_cone'])
        return cls.read(d, path)

    @classmethod
    def read(cls, d, path: str = ''):
        """from_dict the long way: every field checked on its own, an error naming it."""
        r = _Fields(d, path, cls)
        return cls(dist=r('dist', _num, lo=0.0), dir=r('dir', _num),
                   side=r('side', _str, opt=True, choices=SIDES), unum=r('unum', _unum, opt=True),
                   **{k: r(k, _num, opt=True) for k in ('distchg', 'dirchg', 'body_dir', 'head_dir')},
                   in_cone=r('in_cone', _bool))


_SEEN_PLAYER_KEYS = frozenset(f.name for f in fields(SeenPlayer))


@dataclass(frozen=True)
class SeenMarker(_Message):
    name: str  # a server flag or line name, see il_msgs_py.field
    dist: float
    dir: float  # relative to the neck

    @classmethod
    def from_dict(cls, d, path: str = '', names=FLAG_NAMES | LINE_NAMES):
        # as SeenPlayer.from_dict: three keys present, and the dict has no others
        if type(d) is dict and len(d) == 3:
            name, dist, direction = d.get('name'), d.get('dist'), d.get('dir')
            if type(name) is str and name in names and _plain(dist, 0.0) and _plain(direction):
                return cls(name, dist, direction)
        return cls.read(d, path, names)

    @classmethod
    def read(cls, d, path: str = '', names=FLAG_NAMES | LINE_NAMES):
        """from_dict the long way: every field checked on its own, an error naming it."""
        r = _Fields(d, path, cls)
        return cls(name=r('name', _str, choices=names), dist=r('dist', _num, lo=0.0), dir=r('dir', _num))


@dataclass(frozen=True)
class Visual(_Message):
    ball: SeenBall | None
    players: tuple[SeenPlayer, ...]
    flags: tuple[SeenMarker, ...]
    lines: tuple[SeenMarker, ...]

    @classmethod
    def from_dict(cls, d, path: str = ''):
        r = _Fields(d, path, cls)
        return cls(ball=r('ball', SeenBall.from_dict, opt=True),
                   players=r('players', _seq, SeenPlayer.from_dict),
                   flags=r('flags', _seq, SeenMarker.from_dict, names=FLAG_NAMES),
                   lines=r('lines', _seq, SeenMarker.from_dict, names=LINE_NAMES))


@dataclass(frozen=True)
class Heard(_Message):
    sender: str  # one of SENDERS
    unum: int | None
    dir: float | None  # relative to the neck; None for the referee
    message: str

    @classmethod
    def from_dict(cls, d, path: str = ''):
        r = _Fields(d, path, cls)
        return cls(sender=r('sender', _str, choices=SENDERS), unum=r('unum', _unum, opt=True),
                   dir=r('dir', _num, opt=True), message=r('message', _str))


@dataclass(frozen=True)
class Percept(_Message):
    cycle: int
    side: str
    unum: int
    play_mode: str
    body: BodySense
    see: Visual | None  # None in cycles without a visual percept
    hear: tuple[Heard, ...]

    @classmethod
    def from_dict(cls, d, path: str = ''):
        r = _Fields(d, path, cls)
        return cls(cycle=r('cycle', _int), side=r('side', _str, choices=SIDES), unum=r('unum', _unum),
                   play_mode=r('play_mode', _str, choices=PLAY_MODES), body=r('body', BodySense.from_dict),
                   see=r('see', Visual.from_dict, opt=True), hear=r('hear', _seq, Heard.from_dict))


# ---- game and ground truth: simulator -> everyone but players (GameState: players too) ----

@dataclass(frozen=True)
class GameState(_Message):
    cycle: int
    play_mode: str
    score_left: int
    score_right: int
    half: int  # 1, 2, then extra halves
    team_size_left: int
    team_size_right: int
    match: str = ''  # the simulator's match_id: a logger tells its own match from another on the domain

    @classmethod
    def from_dict(cls, d, path: str = ''):
        r = _Fields(d, path, cls)
        return cls(cycle=r('cycle', _int), play_mode=r('play_mode', _str, choices=PLAY_MODES),
                   score_left=r('score_left', _int), score_right=r('score_right', _int),
                   half=r('half', _int, lo=1), team_size_left=r('team_size_left', _int, hi=MAX_PLAYERS),
                   team_size_right=r('team_size_right', _int, hi=MAX_PLAYERS), match=r('match', _match_id))


@dataclass(frozen=True)
class BallTruth(_Message):
    x: float
    y: float
    vx: float  # m/cycle
    vy: float


@dataclass(frozen=True)
class PlayerTruth(_Message):
    side: str
    unum: int
    x: float
    y: float
    vx: float
    vy: float
    body: float  # absolute body direction
    neck: float  # neck angle relative to the body
    stamina: float
    effort: float
    recovery: float
    view_width: str

    @classmethod
    def from_dict(cls, d, path: str = ''):
        r = _Fields(d, path, cls)
        return cls(side=r('side', _str, choices=SIDES), unum=r('unum', _unum),
                   **{k: r(k, _num) for k in ('x', 'y', 'vx', 'vy', 'body', 'neck', 'stamina', 'effort',
                                               'recovery')},
                   view_width=r('view_width', _str, choices=VIEW_WIDTHS))


@dataclass(frozen=True)
class WorldState(_Message):
    cycle: int
    play_mode: str
    score_left: int
    score_right: int
    ball: BallTruth
    players: tuple[PlayerTruth, ...]
    match: str = ''  # as GameState's

    @classmethod
    def from_dict(cls, d, path: str = ''):
        r = _Fields(d, path, cls)
        return cls(cycle=r('cycle', _int), play_mode=r('play_mode', _str, choices=PLAY_MODES),
                   score_left=r('score_left', _int), score_right=r('score_right', _int),
                   ball=r('ball', BallTruth.from_dict), players=r('players', _seq, PlayerTruth.from_dict),
                   match=r('match', _match_id))


@dataclass(frozen=True)
class SimStats(_Message):
    cycles: int
    commands_received: int
    commands_applied: int
    late: int  # commands that arrived after their cycle
    rejected: dict[str, int]  # reason -> count
    waited_timeouts: int  # cycles run without every command in, after the wait timed out
    match: str = ''  # as GameState's

    @classmethod
    def from_dict(cls, d, path: str = ''):
        r = _Fields(d, path, cls)
        return cls(**{k: r(k, _int) for k in ('cycles', 'commands_received', 'commands_applied', 'late',
                                               'waited_timeouts')},
                   rejected=r('rejected', _map, _int), match=r('match', _match_id))


# ---- strategy layers ----

@dataclass(frozen=True)
class SkillRequest(_Message):
    """The skill a player's individual-strategy node asks its skill node to run this cycle, and what the
    player says with this cycle's command (a captain's player announces its team's new formation)."""
    cycle: int
    skill: str
    args: dict[str, float | int | str]
    say: str | None = None  # at most SAY_MAX_CHARS printable ASCII characters without " ( )

    @classmethod
    def from_dict(cls, d, path: str = ''):
        r = _Fields(d, path, cls)
        return cls(cycle=r('cycle', _int), skill=r('skill', _str), args=r('args', _map, _arg),
                   say=r('say', _str, opt=True, pattern=_SAY, max_len=SAY_MAX_CHARS))


@dataclass(frozen=True)
class TeamStrategy(_Message):
    """A team's formation, broadcast by its captain every cycle (each player acts on the one of the cycle
    before, see il_msgs_py.node_main.CycleInputs); `decided` is the cycle the captain chose it."""
    cycle: int
    side: str
    formation: str
    captain: int
    decided: int

    @classmethod
    def from_dict(cls, d, path: str = ''):
        r = _Fields(d, path, cls)
        return cls(cycle=r('cycle', _int), side=r('side', _str, choices=SIDES),
                   formation=r('formation', _str), captain=r('captain', _unum), decided=r('decided', _int))


@dataclass(frozen=True)
class WorldModelSummary(_Message):
    """What a player's skill node believes and does this cycle (a debug topic), in its team's frame."""
    cycle: int
    side: str
    unum: int
    skill: str  # the skill it is running ('hold' when it has no valid request)
    command: str  # the body command it sent: dash, turn, kick, catch, move or none
    x: float
    y: float
    body: float
    self_conf: float  # 0..1, decays with the cycles since the last good fix
    ball_x: float | None  # None until the ball was seen once
    ball_y: float | None
    ball_conf: float
    teammates: int  # players it tracks
    opponents: int

    @classmethod
    def from_dict(cls, d, path: str = ''):
        r = _Fields(d, path, cls)
        return cls(cycle=r('cycle', _int), side=r('side', _str, choices=SIDES), unum=r('unum', _unum),
                   skill=r('skill', _str), command=r('command', _str, choices=('none', *BODY_COMMANDS)),
                   **{k: r(k, _num) for k in ('x', 'y', 'body', 'self_conf', 'ball_conf')},
                   ball_x=r('ball_x', _num, opt=True), ball_y=r('ball_y', _num, opt=True),
                   teammates=r('teammates', _int), opponents=r('opponents', _int))


@dataclass(frozen=True)
class IndividualDecision(_Message):
    """What a player's individual-strategy layer decided this cycle and why (a debug topic)."""
    cycle: int
    side: str
    unum: int
    strategy: str  # aggressive_offensive, aggressive_defensive, auxiliary_offensive, auxiliary_defensive
    formation: str  # the team strategy it plays in
    skill: str  # the skill it asked for
    args: dict[str, float | int | str]
    scores: dict[str, float | int | str]  # what it compared, by name
    reason: str

    @classmethod
    def from_dict(cls, d, path: str = ''):
        r = _Fields(d, path, cls)
        return cls(cycle=r('cycle', _int), side=r('side', _str, choices=SIDES), unum=r('unum', _unum),
                   strategy=r('strategy', _str), formation=r('formation', _str), skill=r('skill', _str),
                   args=r('args', _map, _arg), scores=r('scores', _map, _arg), reason=r('reason', _str))


@dataclass(frozen=True)
class CaptainDecision(_Message):
    """A captain's decision (a debug topic): the discretised state it saw, its Q-values, its choice."""
    cycle: int
    side: str
    captain: int
    policy: str
    state: int
    state_parts: dict[str, float | int | str]  # the discretisation, readable
    q_values: dict[str, float]  # formation -> Q (empty for fixed and random captains)
    formation: str
    ball_advance: float  # over the last decision period, metres towards the opponents' goal

    @classmethod
    def from_dict(cls, d, path: str = ''):
        r = _Fields(d, path, cls)
        return cls(cycle=r('cycle', _int), side=r('side', _str, choices=SIDES), captain=r('captain', _unum),
                   policy=r('policy', _str), state=r('state', _int), state_parts=r('state_parts', _map, _arg),
                   q_values=r('q_values', _map, _num), formation=r('formation', _str),
                   ball_advance=r('ball_advance', _num))


MESSAGES = {c.__name__: c for c in (Command, Percept, GameState, WorldState, SimStats, SkillRequest,
                                    TeamStrategy, WorldModelSummary, IndividualDecision, CaptainDecision)}
