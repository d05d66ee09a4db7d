"""The analytic skills: marking and clearing (as the paper, after CMUnited), and placing oneself before a
kick-off."""
from __future__ import annotations

import math

from il_msgs_py.messages import Catch, Command, Move

from .. import motion
from .base import SkillError, hold, number, player


class Mark:
    """Stay between an opponent and our goal, `distance` metres from the opponent, facing the ball.
    Args: opponent (unum; default the known opponent closest to our goal), distance (default 2.5)."""

    name = 'mark'

    def act(self, wm, args: dict) -> Command:
        distance = number(args, 'distance', 2.5, 0.5, 20.0)
        target = self.opponent(wm, args)
        if target is None:
            return hold(wm)
        gx, gy = wm.own_goal
        dx, dy = gx - target.x, gy - target.y
        d = math.hypot(dx, dy) or 1.0
        x, y = target.x + distance * dx / d, target.y + distance * dy / d
        body = motion.go_to(wm, x, y, tolerance=0.8)
        return Command(cycle=wm.cycle, body=body) if body is not None else hold(wm)

    @staticmethod
    def opponent(wm, args: dict):
        known = [o for o in wm.opponents if o.conf > 0.1]
        if 'opponent' in args:
            unum = player(args, 'opponent')
            return next((o for o in known if o.unum == unum), None)
        gx, gy = wm.own_goal
        return min(known, key=lambda o: math.hypot(o.x - gx, o.y - gy), default=None)


class Clear:
    """Kick the ball as far as possible away from our goal, avoiding opponents: of the directions across
    the forward half-plane, the one whose nearest opponent (in angle, weighted by closeness) is farthest,
    with a preference for straight upfield. Runs to the ball first if it is not kickable."""

    name = 'clear'
    DIRECTIONS = range(-80, 81, 10)     # team-frame directions, 0 = straight at the opponents' goal line

    def act(self, wm, args: dict) -> Command:
        if wm.ball is None:
            return hold(wm)
        if not wm.kickable():
            x, y, _ = motion.interception_point(wm)
            return Command(cycle=wm.cycle, body=motion.go_to(wm, x, y, tolerance=0.3) or motion.face(wm, x, y))
        b = wm.ball
        best = max(self.DIRECTIONS, key=lambda a: self.score(wm, b.x, b.y, a))
        far = 40.0
        tx, ty = b.x + far * math.cos(math.radians(best)), b.y + far * math.sin(math.radians(best))
        return Command(cycle=wm.cycle, body=motion.kick_to(wm, tx, ty, end_speed=3.0))

    @staticmethod
    def score(wm, bx: float, by: float, direction: float) -> float:
        penalty = 0.0
        for o in wm.opponents:
            if o.conf < 0.1:
                continue
            d = math.hypot(o.x - bx, o.y - by)
            off = abs(motion.normalize(math.degrees(math.atan2(o.y - by, o.x - bx)) - direction))
            penalty = max(penalty, o.conf * max(0.0, 1.0 - off / 45.0) * max(0.0, 1.0 - d / 30.0))
        return -penalty - 0.3 * abs(direction) / 90.0


class MoveTo:
    """Before a kick-off or after a goal (the only times the server obeys `move`): place oneself at
    (x, y) in the team frame. Args: x, y."""

    name = 'move'

    def act(self, wm, args: dict) -> Command:
        f = wm.params.field
        x = number(args, 'x', lo=-f.pitch_length / 2, hi=0.0)
        y = number(args, 'y', lo=-f.pitch_width / 2, hi=f.pitch_width / 2)
        if wm.play_mode not in ('before_kick_off', 'goal_l', 'goal_r'):
            raise SkillError(f'move is only obeyed before a kick-off or after a goal, not in {wm.play_mode}',
                             'play_mode')
        return Command(cycle=wm.cycle, body=Move(x, y))


class CatchBall:
    """The goalie's catch, towards the ball (the referee refuses it outside the goalie's own penalty area)."""

    name = 'catch'

    def act(self, wm, args: dict) -> Command:
        rel = wm.ball_relative()
        if rel is None:
            raise SkillError('catch: the ball is not known', 'no_ball')
        return Command(cycle=wm.cycle, body=Catch(rel[1]))
