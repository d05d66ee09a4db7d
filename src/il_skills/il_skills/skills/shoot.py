"""Shoot (learned, back-propagation net): where in the goal mouth to aim a full-power shot past the goalie.

Candidates: K aim points across the opponents' goal mouth (meta 'aims', team-frame y on the goal line
x = 52.5, by default 9 points from -6.5 to 6.5 m). The net has one sigmoid per aim: P(goal | aim k) against a
goalie that intercepts with the learned intercept skill and catches what it can.

Inputs (`features`, from the shooter's world model, team frame): the goal centre's distance and direction;
the directions of the two posts and the goalie's distance and direction, each relative to the goal centre's
direction (so that the body's direction, which does not change where a kick can go, is not an input); whether
the goalie is in the model (its confidence); and the fastest shot the ball's place relative to the body allows
(the kick's efficiency). The situation is mirror symmetric about the x axis: for a shooter below it (y < 0)
`features` mirrors everything and the aims are read back in reverse order.

The goalie is the opponent with the goalie's number, else the opponent nearest the goal, else the last
opponent seen; without one it is assumed on the goal line's centre with confidence 0.

`act(wm, args)` kicks at full power (args 'power', default 100) with motion.kick_to towards the aim of highest
P(goal); `self.aim` holds the aim (x, y) of the last call and `self.p_goal` the K probabilities (in aim order).
When the model's ball is not kickable it does not kick: it falls back to `hold` (the caller should intercept
first).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from il_msgs_py.messages import Command

from .. import nets
from ..motion import kick_to, normalize
from .base import hold, number

NAME = 'shoot'
FEATURES = ('goal_dist', 'goal_dir', 'near_post_dir', 'far_post_dir', 'goalie_dist', 'goalie_dir',
            'goalie_conf', 'shot_speed')
DEFAULT_AIMS = tuple(float(y) for y in np.linspace(-6.5, 6.5, 9))


def goalie_of(wm):
    """(x, y, conf) of the opponents' goalie as the model has it (see the module docstring)."""
    gx, gy = wm.opponent_goal
    opp = wm.opponents
    keeper = next((t for t in opp if t.unum == wm.params.goalie_unum), None)
    if keeper is None:
        cands = opp or [t for t in wm.players if t.side is None]
        if cands:
            keeper = min(cands, key=lambda t: math.hypot(t.x - gx, t.y - gy))
        else:
            keeper = wm.last_opponent
    if keeper is None:
        return gx - 0.5, gy, 0.0
    return keeper.x, keeper.y, keeper.conf


def shot_speed(wm) -> float:
    """The fastest ball speed (m/cycle) a full-power kick gives from the ball's place relative to the body
    (the kick equation's efficiency)."""
    p = wm.params
    dist, direction = wm.ball_relative()
    eff = 1.0 - 0.25 * abs(direction) / 180.0 - 0.25 * max(dist - p.player_size - p.ball_size, 0.0) / p.kickable_margin
    return min(p.maxpower * p.kick_power_rate * max(eff, 0.0), p.ball_speed_max)


def features(wm) -> tuple[np.ndarray, float]:
    """The net's inputs and the mirror sign (+1, or -1 when the shooter is below the x axis and all y were
    mirrored). Directions in degrees, distances in metres."""
    me = wm.me
    sign = 1.0 if me.y >= 0.0 else -1.0
    gx, gy = wm.opponent_goal
    half = wm.params.field.goal_width / 2

    def polar(x, y):
        dx, dy = x - me.x, sign * (y - me.y)
        return math.hypot(dx, dy), math.degrees(math.atan2(dy, dx))

    goal_dist, goal_dir = polar(gx, gy)
    # with the shooter above the axis (after mirroring), the near post is the upper one
    _, near = polar(gx, gy + sign * half)
    _, far = polar(gx, gy - sign * half)
    kx, ky, kconf = goalie_of(wm)
    k_dist, k_dir = polar(kx, ky)
    x = np.array([goal_dist, goal_dir, normalize(near - goal_dir), normalize(far - goal_dir), k_dist,
                  normalize(k_dir - goal_dir), kconf, shot_speed(wm)], np.float32)
    return x, sign


# the meta entries the skill reads, checked when the net loads: an aim point per output, symmetric about the
# x axis as a shooter below it reads the probabilities in reverse order (to a micrometre, which rounding in
# evenly spaced aims may leave); and the features it computes
META = {'aims': nets.Entry(length='outputs', rule=('a list symmetric about 0 (aims[k] = -aims[-1 - k])',
                                                   lambda v: all(abs(a + b) <= 1e-6 for a, b in zip(v, v[::-1])))),
        'features': nets.Entry(equals=list(FEATURES))}


class Shoot:
    """The learned shoot skill (see the module docstring). Args: power (kick power, 0..100, default 100)."""

    name = NAME

    def __init__(self, net: nets.MLP):
        net.check(NAME, meta=META)
        self.net = net
        self.aims = np.asarray(net.meta.get('aims', DEFAULT_AIMS), np.float64)
        net.check(NAME, inputs=len(FEATURES), outputs=len(self.aims), output='sigmoid')
        self.aim: tuple[float, float] | None = None
        self.p_goal: np.ndarray | None = None

    @classmethod
    def load(cls, weights_dir: Path | None = None) -> 'Shoot':
        d = nets.WEIGHTS_DIR if weights_dir is None else Path(weights_dir)
        return cls(nets.MLP.load(d / f'{NAME}.npz', NAME))

    def probabilities(self, wm) -> np.ndarray:
        """P(goal | aim k) for the aims in their order (-y to +y, team frame)."""
        x, sign = features(wm)
        p = self.net(x).astype(np.float64)
        return p if sign > 0 else p[::-1].copy()

    def choose(self, wm) -> tuple[float, float]:
        """The aim point (team frame) of highest P(goal)."""
        self.p_goal = self.probabilities(wm)
        return wm.opponent_goal[0], float(self.aims[int(np.argmax(self.p_goal))])

    def act(self, wm, args: dict) -> Command:
        power = number(args, 'power', 100.0, 0.0, 100.0)
        if wm.ball is None or not wm.kickable():
            self.aim = None
            return hold(wm)
        self.aim = self.choose(wm)
        return Command(cycle=wm.cycle, body=kick_to(wm, *self.aim, end_speed=wm.params.ball_speed_max,
                                                    max_power=power))


def load(weights_dir: Path | None = None) -> Shoot:
    return Shoot.load(weights_dir)
