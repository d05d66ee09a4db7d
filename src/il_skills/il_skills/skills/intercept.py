"""Intercept (learned, back-propagation net): where to run to meet a moving ball.

The net looks at the ball as the player's world model has it, in the frame of the line from the player to
the ball (`features`): the ball's distance, its velocity along and across that line, the player's own
velocity along and across it, and the body's direction relative to it. Its output is a softmax over candidate
interception times along the ball's predicted path (meta 'candidates', cycles ahead, by default 0..50): the
player runs to where the model's ball will be after that many cycles (motion.ball_after). The time used is
the probability-weighted mean of the most likely candidate and its two neighbours on each side (smooth, and
immune to a second mode far away).

The situation is mirror symmetric about the player-ball line, so the net only ever sees the half in which the
ball moves to the left of that line (tangential velocity >= 0): `features` mirrors the other half (a time
needs no mirroring back).

Labels came from trying (il_skills.training.intercept): every training situation was played out once per
candidate (run to that point of the predicted path as motion.go_to does, then wait there) and the target is
the candidate that brought the ball within kickable distance first (ground truth).

Each cycle `act` re-decides: motion.go_to the chosen point (turn towards it when more than
motion.TURN_TOLERANCE off, else dash at `power`), facing the ball once there; the neck follows the ball
(turn_neck) so that the model keeps seeing it, unless args['look'] is 0. When the model's ball is kickable,
`act` returns Command(cycle, body=None) and sets `self.reached = True` (False otherwise): the caller (the
skill node, pass, shoot) then sends its kick. Without a ball in the model (or a lost one) it falls back to
`hold` (face the ball, or turn to search for it).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from il_msgs_py.messages import Command, Turn

from .. import nets
from ..motion import ball_after, face, go_to, normalize
from .base import SkillError, hold, number

NAME = 'intercept'
FEATURES = ('ball_dist', 'ball_v_radial', 'ball_v_tangential', 'self_v_radial', 'self_v_tangential',
            'cos_ball_dir', 'sin_ball_dir')
DEFAULT_CANDIDATES = (0, 1, 2, 3, 4, 5, 6, 7, 8, 10, 12, 14, 16, 18, 21, 24, 28, 32, 37, 43, 50)


def features(wm) -> tuple[np.ndarray, float]:
    """The net's inputs from the world model and the mirror sign (+1 or -1) that was applied.

    Frame: e_r from the player to the ball, e_t = e_r turned 90 degrees counter-clockwise. ball_dir is the
    direction of the ball relative to the body. Mirrored (sign -1) when the ball's tangential velocity is
    negative, so that the net sees ball_v_tangential >= 0."""
    b = wm.ball
    if b is None:
        raise SkillError('intercept needs a ball in the world model')
    me = wm.me
    dist, ball_dir = wm.relative(b.x, b.y)
    a = math.atan2(b.y - me.y, b.x - me.x)
    ex, ey = math.cos(a), math.sin(a)
    vbr, vbt = b.vx * ex + b.vy * ey, -b.vx * ey + b.vy * ex
    vsr, vst = me.vx * ex + me.vy * ey, -me.vx * ey + me.vy * ex
    d = math.radians(ball_dir)
    c, s = math.cos(d), math.sin(d)
    sign = 1.0 if vbt >= 0.0 else -1.0
    x = np.array([dist, vbr, sign * vbt, vsr, sign * vst, c, sign * s], np.float32)
    return x, sign


class Intercept:
    """The learned intercept skill (see the module docstring). Args: power (dash power, default 100),
    look (1: the neck follows the ball, 0: leave the neck alone; default 1)."""

    name = NAME

    def __init__(self, net: nets.MLP):
        self.net = net
        self.candidates = np.asarray(net.meta.get('candidates', DEFAULT_CANDIDATES), np.float32)
        if net.n_inputs != len(FEATURES) or net.weights[-1].shape[1] != len(self.candidates):
            raise nets.WeightsError(f'intercept weights have {net.n_inputs} inputs and {net.weights[-1].shape[1]} '
                                    f'outputs, expected {len(FEATURES)} and {len(self.candidates)}; '
                                    f'{nets.recreate_hint(NAME)}')
        self.reached = False

    @classmethod
    def load(cls, weights_dir: Path | None = None) -> 'Intercept':
        d = nets.WEIGHTS_DIR if weights_dir is None else Path(weights_dir)
        return cls(nets.MLP.load(d / f'{NAME}.npz', NAME))

    def probabilities(self, wm) -> np.ndarray:
        """The softmax over the candidate interception times."""
        return self.net(features(wm)[0])

    def interception_time(self, wm) -> float:
        """Cycles ahead along the model's ball path at which the net would meet the ball."""
        p = self.probabilities(wm)
        k = int(np.argmax(p))
        lo, hi = max(0, k - 2), min(len(p), k + 3)
        w = p[lo:hi]
        return float((w * self.candidates[lo:hi]).sum() / max(float(w.sum()), 1e-9))

    def target(self, wm) -> tuple[float, float, float]:
        """(x, y, t): the point of the model's ball path to run to (team frame) and when the ball gets there."""
        b = wm.ball
        t = self.interception_time(wm)
        x, y = ball_after(b.x, b.y, b.vx, b.vy, t, wm.params.ball_decay)
        return x, y, t

    def act(self, wm, args: dict) -> Command:
        power = number(args, 'power', 100.0, 0.0, 100.0)
        look = number(args, 'look', 1.0, 0.0, 1.0) >= 0.5
        self.reached = False
        b = wm.ball
        if b is None or b.conf < 0.2:
            return hold(wm)
        if wm.kickable():
            self.reached = True
            return Command(cycle=wm.cycle, body=None, turn_neck=look_at_ball(wm, None) if look else None)
        x, y, _ = self.target(wm)
        body = go_to(wm, x, y, tolerance=0.3, power=power)
        if body is None:
            body = face(wm, b.x, b.y)
        return Command(cycle=wm.cycle, body=body, turn_neck=look_at_ball(wm, body) if look else None)


def look_at_ball(wm, body) -> float | None:
    """The turn_neck that keeps the face on the model's ball after this cycle's body command (a turn moves
    the face with the body, the neck angle being relative to the body); None when already on it."""
    b = wm.ball
    if b is None:
        return None
    p = wm.params
    _, ball_dir = wm.relative(b.x + b.vx, b.y + b.vy)
    if isinstance(body, Turn):
        speed = math.hypot(wm.me.vx, wm.me.vy)
        ball_dir = normalize(ball_dir - max(p.minmoment, min(p.maxmoment, body.moment)) / (1.0 + p.inertia_moment * speed))
    neck = min(max(ball_dir, p.minneckang), p.maxneckang) - wm.me.neck
    return neck if abs(neck) > 1.0 else None


def load(weights_dir: Path | None = None) -> Intercept:
    return Intercept.load(weights_dir)
