"""What every skill shares: the request arguments and the safe fallback behaviour."""
from __future__ import annotations

from il_msgs_py.contract import MAX_PLAYERS
from il_msgs_py.messages import Command, Turn

from .. import motion


class SkillError(ValueError):
    """A request this skill cannot serve (missing or bad argument); the node falls back to `hold`. reason: the
    kind of refusal without its values (the argument's name, or e.g. 'no_ball'), by which the node counts
    refusals and logs the first of each kind: the message may hold any value a request sends."""

    def __init__(self, message: str, reason: str):
        super().__init__(message)
        self.reason = reason


def number(args: dict, key: str, default: float | None = None, lo: float = -1e9, hi: float = 1e9) -> float:
    """A numeric argument of a skill request, checked."""
    v = args.get(key, default)
    if v is None or isinstance(v, bool) or not isinstance(v, (int, float)) or not lo <= v <= hi:
        raise SkillError(f'argument {key!r} must be a number in [{lo:g}, {hi:g}], got {v!r}', key)
    return float(v)


def player(args: dict, key: str) -> int:
    """A uniform-number argument of a skill request: a whole number 1..MAX_PLAYERS (5.9 is no player, not 5)."""
    v = number(args, key, lo=1, hi=MAX_PLAYERS)
    if v != int(v):
        raise SkillError(f'argument {key!r} must be a uniform number, got {args[key]!r}', key)
    return int(v)


def hold(wm) -> Command:
    """The safe behaviour: stay put and face the ball (search for it by turning when it is lost)."""
    if wm.ball is None or wm.ball.conf < 0.2:
        return Command(cycle=wm.cycle, body=Turn(60.0))
    return Command(cycle=wm.cycle, body=motion.face(wm, wm.ball.x, wm.ball.y))


class Hold:
    name = 'hold'

    def act(self, wm, args: dict) -> Command:
        return hold(wm)


class GoTo:
    """Run to a point (e.g. the home area's centre), then face the ball. Args: x, y (team frame)."""

    name = 'go_to'

    def act(self, wm, args: dict) -> Command:
        f = wm.params.field
        x = number(args, 'x', lo=-f.pitch_length / 2 - 5, hi=f.pitch_length / 2 + 5)
        y = number(args, 'y', lo=-f.pitch_width / 2 - 5, hi=f.pitch_width / 2 + 5)
        body = motion.go_to(wm, x, y, tolerance=number(args, 'tolerance', 1.0, 0.1, 20.0))
        return Command(cycle=wm.cycle, body=body) if body is not None else hold(wm)
