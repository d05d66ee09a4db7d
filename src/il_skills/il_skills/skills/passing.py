"""Passing, learned by a back-propagation net (the paper's "Passing - BPNN").

The net (weights/pass.npz) was trained on one passer, one teammate and one opponent, both of them running
the learned intercept skill (il_skills.training.passing). It maps what the passer's world model says at the
moment of the kick,

    [teammate distance (m), teammate direction (deg, relative to the passer's BODY),
     opponent distance (m), opponent direction (deg, relative to the direction of the teammate)],

to P(success): the probability that a pass kicked at the teammate reaches it before the opponent gets the
ball. The opponent's direction is measured from the passer-teammate line, so that "on the passing lane" is
0 whatever way the passer faces; the teammate's direction is relative to the body, as the paper has it.
A pass and its left-right mirror image are the same problem, so features come in the mirror form with the
teammate's direction >= 0 (both directions negated when it is negative): the net never has to learn the
symmetry. Inputs are clipped to the ranges seen in training (stored in the weights' meta).

At play time with m known teammates and n known opponents, S[i][j] = net(teammate i, opponent j) and the
receiver is i* = argmax_i min_j S[i][j] (the paper's max-min rule). With no opponent known, each teammate
is scored against one far-away dummy opponent (DUMMY_DISTANCE m away, DUMMY_DIRECTION degrees off the
passing lane), so the choice falls on the teammate the net likes best for its own distance and direction.

Request args: 'target' (optional): the uniform number of the teammate to pass to; without it the max-min
choice among `candidates` (known teammates more than RECEIVER_MIN_DIST m away). 'end_speed' (optional): the
ball's speed on arrival (m/cycle), default the one trained with.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from il_msgs_py.messages import Command

from .. import motion, nets
from .base import SkillError, number, player

FILE = 'pass'
FEATURES = ('teammate_dist', 'teammate_dir_body', 'opponent_dist', 'opponent_dir_from_teammate')
CONF_MIN = 0.3              # a tracked player counts as known above this confidence
DUMMY_DISTANCE = 45.0       # m: the stand-in opponent when none is known
DUMMY_DIRECTION = 90.0      # degrees off the passing lane
END_SPEED = 1.2             # m/cycle on arrival at the receiver (overridden by the weights' meta)
RECEIVER_MIN_DIST = 2.0     # m: teammates nearer than this are not passed to


def features(wm, teammate, opponent) -> np.ndarray:
    """The net's four inputs for a pass to `teammate` with `opponent` around (anything with .x, .y in the
    team frame, e.g. TrackedPlayer; opponent None: the far-away dummy)."""
    d_t, a_t = wm.relative(teammate.x, teammate.y)
    if opponent is None:
        d_o, rel = DUMMY_DISTANCE, DUMMY_DIRECTION
    else:
        d_o, a_o = wm.relative(opponent.x, opponent.y)
        rel = motion.normalize(a_o - a_t)
    if a_t < 0.0:           # the left-right mirror image: the same pass (see the module docstring)
        a_t, rel = -a_t, -rel
    return np.array([d_t, a_t, d_o, rel], np.float32)


def max_min(S: np.ndarray) -> int:
    """The paper's rule: i* = argmax_i min_j S[i][j] (the teammate whose worst opponent is least bad)."""
    S = np.asarray(S, float)
    if S.ndim != 2 or S.shape[0] == 0 or S.shape[1] == 0:
        raise ValueError(f'S must be a non-empty m x n matrix, got shape {S.shape}')
    return int(np.argmax(S.min(axis=1)))


def known(players, conf_min: float = CONF_MIN) -> list:
    return [p for p in players if p.conf >= conf_min]


def candidates(wm) -> list:
    """The teammates a pass may go to: the known ones more than RECEIVER_MIN_DIST m away. A pass without a
    target picks among these, as the individual layer does when it chooses its receiver (il_individual), so
    that the two agree on the receiver when the one chosen has no known uniform number."""
    return [t for t in known(wm.teammates) if math.hypot(t.x - wm.me.x, t.y - wm.me.y) > RECEIVER_MIN_DIST]


def kick_towards(wm, teammate, end_speed: float):
    """The kick that sends the ball at the teammate's believed position, arriving at end_speed."""
    return motion.kick_to(wm, teammate.x, teammate.y, end_speed=end_speed)


# the meta entries the skill reads, checked when the net loads (and the features it computes)
META = {'feature_min': nets.Entry(length='inputs'), 'feature_max': nets.Entry(length='inputs'),
        'end_speed': nets.Entry(gt=0), 'features': nets.Entry(equals=list(FEATURES))}


class Pass:
    """Pick the receiver by the learned P(success) matrix and the max-min rule, and kick the ball to it."""

    name = 'pass'

    def __init__(self, net: nets.MLP):
        # one sigmoid: success() reads its only output as P(success)
        net.check(FILE, inputs=len(FEATURES), outputs=1, output='sigmoid', meta=META)
        self.net = net
        lo = net.meta.get('feature_min')
        hi = net.meta.get('feature_max')
        self.lo = np.asarray(lo, np.float32) if lo is not None else np.full(len(FEATURES), -np.inf, np.float32)
        self.hi = np.asarray(hi, np.float32) if hi is not None else np.full(len(FEATURES), np.inf, np.float32)
        self.end_speed = float(net.meta.get('end_speed', END_SPEED))

    @classmethod
    def load(cls, weights_dir: Path | None = None) -> 'Pass':
        d = nets.WEIGHTS_DIR if weights_dir is None else Path(weights_dir)
        return cls(nets.MLP.load(d / f'{FILE}.npz', FILE))

    def success(self, x: np.ndarray) -> np.ndarray:
        """P(success) for rows of features (clipped to the training ranges)."""
        x = np.clip(np.asarray(x, np.float32).reshape(-1, len(FEATURES)), self.lo, self.hi)
        return self.net(x)[:, 0]

    def matrix(self, wm, teammates: list, opponents: list) -> np.ndarray:
        """S[i][j] = P(success of a pass to teammate i | opponent j); one column (the dummy) without opponents."""
        opps = list(opponents) if opponents else [None]
        x = np.stack([features(wm, t, o) for t in teammates for o in opps])
        return self.success(x).reshape(len(teammates), len(opps))

    def choose_receiver(self, wm, teammates: list, opponents: list):
        """(teammate i*, S): the max-min choice among the given teammates against the given opponents."""
        if not teammates:
            raise SkillError('no teammate to pass to', 'no_teammate')
        S = self.matrix(wm, teammates, opponents)
        return teammates[max_min(S)], S

    def act(self, wm, args: dict) -> Command:
        if wm.ball is None or not wm.kickable():
            raise SkillError('pass needs the ball within kickable distance', 'ball_not_kickable')
        end_speed = number(args, 'end_speed', self.end_speed, 0.0, wm.params.ball_speed_max)
        mates = candidates(wm)
        if not mates:
            raise SkillError('pass: no teammate is known', 'no_teammate')
        target = args.get('target')
        if target is not None:
            unum = player(args, 'target')
            named = [t for t in mates if t.unum == unum]
            if not named:
                raise SkillError(f'pass: teammate {unum} is not known', 'target_unknown')
            receiver = max(named, key=lambda t: t.conf)
        else:
            receiver, _ = self.choose_receiver(wm, mates, known(wm.opponents))
        return Command(cycle=wm.cycle, body=kick_towards(wm, receiver, end_speed))


def load(weights_dir: Path | None = None) -> Pass:
    return Pass.load(weights_dir)
