"""Dribble (the paper's "Dribbling - Q-TD"): run with the ball towards the opponents' goal around the
closest opponent, by a Q-table learned against an opponent that has learned to intercept.

State (from the dribbler's own world model, three discretised variables; 5 x 7 x 8 = 280 states):

- goal direction: the team-frame direction from the player to the centre of the opponents' goal (0 = straight
  up the field; it tells how far off-centre the player is, whatever its body faces), bins GOAL_EDGES
  (-30, -10, 10, 30 degrees) -> 5 bins;
- opponent distance: from the player to the opponent, bins DIST_EDGES (2, 4, 7, 11, 16, 25 m) -> 7 bins, the
  last also meaning "no opponent known";
- opponent direction: relative to the goal direction (not to the body, which a dribble keeps turning: the
  state so means the same whichever way the player faces), bins DIR_EDGES (-135, -90, -50, -20, 20, 50, 90,
  135 degrees) -> 8 bins, "behind" (beyond +-135) being one bin; ahead (bin 4) when no opponent is known.

The opponent is the closest one the world model tracks (seen now or remembered), else wm.last_opponent.

Actions: five dribble directions relative to the goal direction, ACTIONS = (-90, -45, 0, 45, 90) degrees. One
dribble step is a soft kick in that direction (motion.kick_to a point KICK_DIST ahead of the ball arriving at
about KICK_END_SPEED, i.e. at about the speed the player runs) and then dashes after the ball (to its
interception point) until it is kickable again. At play time there are no Q updates: whenever the ball is
at the feet (`controlled`: kickable with a margin for the model's error), act() picks argmax Q of the current
state and kicks; otherwise it chases the ball.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from il_msgs_py.messages import Command, Dash

from .. import motion, nets
from .base import SkillError, hold

NAME = 'dribble'
GOAL_EDGES = (-30.0, -10.0, 10.0, 30.0)
DIST_EDGES = (2.0, 4.0, 7.0, 11.0, 16.0, 25.0)
DIR_EDGES = (-135.0, -90.0, -50.0, -20.0, 20.0, 50.0, 90.0, 135.0)
N_GOAL, N_DIST, N_DIR = len(GOAL_EDGES) + 1, len(DIST_EDGES) + 1, len(DIR_EDGES)
N_STATES = N_GOAL * N_DIST * N_DIR
ACTIONS = (-90.0, -45.0, 0.0, 45.0, 90.0)
KICK_DIST = 4.0          # m ahead of the ball the soft kick aims at
KICK_END_SPEED = 0.7     # m/cycle the ball should still have there (about a running player's speed)
KICK_MARGIN = 0.15       # m: kick only when the model's ball is this well inside the kickable distance

META = {
    'state': 'goal_bin * N_DIST * N_DIR + dist_bin * N_DIR + dir_bin',
    'goal_direction': 'team-frame direction player -> opponent goal centre, degrees; bins split at GOAL_EDGES',
    'goal_edges': list(GOAL_EDGES),
    'opponent_distance': 'metres player -> closest tracked opponent (else last_opponent); last bin also = none',
    'dist_edges': list(DIST_EDGES),
    'opponent_direction': 'degrees relative to the goal direction; bins split at DIR_EDGES, beyond +-135 = bin 0',
    'dir_edges': list(DIR_EDGES),
    'action_directions': list(ACTIONS),
    'action_meaning': 'dribble direction relative to the goal direction, degrees',
    'kick_dist': KICK_DIST,
    'kick_end_speed': KICK_END_SPEED,
}
# the entries of META that record what this code computes with, checked when the table loads: a table learned
# with other bins, actions or kicks would be read with this code's and mean something else
CHECKED = {k: nets.Entry(equals=META[k]) for k in ('goal_edges', 'dist_edges', 'dir_edges', 'action_directions',
                                                    'kick_dist', 'kick_end_speed')}


def goal_direction(wm) -> float:
    gx, gy = wm.opponent_goal
    return math.degrees(math.atan2(gy - wm.me.y, gx - wm.me.x))


def opponent(wm):
    """The opponent the dribble avoids: the closest tracked one, else the last one seen, else None."""
    opps = wm.opponents
    if opps:
        return min(opps, key=lambda o: (o.x - wm.me.x) ** 2 + (o.y - wm.me.y) ** 2)
    return wm.last_opponent


def features(wm) -> np.ndarray:
    """The state's three variables, undiscretised: (goal direction, opponent distance, opponent direction
    relative to the goal direction); distance inf and direction 0 when no opponent is known."""
    g = goal_direction(wm)
    o = opponent(wm)
    if o is None:
        return np.array([g, np.inf, 0.0], np.float32)
    dx, dy = o.x - wm.me.x, o.y - wm.me.y
    return np.array([g, math.hypot(dx, dy), motion.normalize(math.degrees(math.atan2(dy, dx)) - g)], np.float32)


def discretise(goal_dir: float, dist: float, direction: float) -> int:
    gb = int(np.searchsorted(GOAL_EDGES, goal_dir, side='right'))
    db = int(np.searchsorted(DIST_EDGES, dist, side='right')) if math.isfinite(dist) else N_DIST - 1
    if not math.isfinite(dist):
        rb = N_DIR // 2
    else:
        d = motion.normalize(direction)
        rb = int(np.searchsorted(DIR_EDGES, d, side='right')) % N_DIR   # > 135 wraps to bin 0 with < -135
    return (gb * N_DIST + db) * N_DIR + rb


def state(wm) -> int:
    return discretise(*(float(v) for v in features(wm)))


def controlled(wm) -> bool:
    """The ball is at the feet (by the world model, with a margin for its error): time for a decision."""
    r = wm.ball_relative()
    return r is not None and r[0] <= wm.params.kickable_distance - KICK_MARGIN


def heading(wm, action: int) -> float:
    """Team-frame direction (degrees) of dribble step `action`: ACTIONS[action] off the goal direction."""
    return goal_direction(wm) + ACTIONS[action]


def kick(wm, action: int) -> Command:
    """The soft kick of a dribble step in direction heading(wm, action)."""
    a = math.radians(heading(wm, action))
    b = wm.ball
    tx, ty = b.x + KICK_DIST * math.cos(a), b.y + KICK_DIST * math.sin(a)
    return Command(cycle=wm.cycle, body=motion.kick_to(wm, tx, ty, end_speed=KICK_END_SPEED))


def chase(wm) -> Command:
    """The dashes of a dribble step: after the ball, to where it can be reached."""
    x, y, _ = motion.interception_point(wm)
    body = motion.go_to(wm, x, y, tolerance=0.0)
    return Command(cycle=wm.cycle, body=body if body is not None else Dash(60.0))


class Dribble:
    name = NAME

    def __init__(self, table: nets.QTable):
        table.check(NAME, states=N_STATES, actions=len(ACTIONS), meta=CHECKED)
        self.table = table

    @classmethod
    def load(cls, weights_dir: Path | None = None) -> 'Dribble':
        path = Path(weights_dir or nets.WEIGHTS_DIR) / f'{NAME}.npz'
        return cls(nets.QTable.load(path, NAME))

    def choose(self, wm) -> int:
        return self.table.best(state(wm))

    def next_heading(self, wm) -> float:
        """Team-frame direction (degrees) of the step this dribble would take from here."""
        return heading(wm, self.choose(wm))

    def act(self, wm, args: dict) -> Command:
        if not isinstance(args, dict):
            raise SkillError(f'dribble arguments must be a dict, got {type(args).__name__}', 'args')
        if wm.ball is None or wm.ball.conf < 0.2:
            return hold(wm)
        if controlled(wm):
            return kick(wm, self.choose(wm))
        return chase(wm)


def load(weights_dir: Path | None = None) -> Dribble:
    return Dribble.load(weights_dir)
