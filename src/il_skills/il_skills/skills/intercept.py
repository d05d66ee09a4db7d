"""Intercept (learned, back-propagation net): where to run to meet a moving ball.

Inputs (`features`): the ball as the player's world model has it, in the frame of the line from the player
to the ball: the ball's distance, its velocity along and across that line, the player's own velocity along
and across it, and the direction of the ball relative to the body (cos, sin). The situation is mirror
symmetric about that line, so `features` mirrors the half in which the ball moves to the right of it: the net
only sees tangential ball velocities >= 0.

Outputs: one per candidate interception time t_k (meta 'candidates', cycles ahead along the ball's predicted
path, by default 0..50): the net's estimate of how many cycles the player needs to have the ball within
kickable distance when it plans to meet the ball where the model's ball will be after t_k cycles (a sigmoid,
times meta 'time_scale' cycles; a failure within the training horizon counts as time_scale). Every training
situation was tried once per candidate on forks of the simulator and every output was trained on its trial's
outcome (ground truth), so the net predicts the whole time-versus-plan curve; the skill takes its minimum.

Each cycle `act` re-decides: it keeps the meeting cycle it committed to unless the net now expects another
candidate to be faster by more than args['hysteresis'] cycles (default 3; 0 re-plans from scratch every
cycle), and runs with motion.go_to to where the model's ball will be at that cycle (the ball itself once it
has passed), facing the ball when there. The neck follows the ball (turn_neck) so that the model keeps seeing
it, unless args['look'] is 0.

When the model's ball is kickable, `act` returns Command(cycle, body=None) and sets `self.reached = True`
(it is False after any other call): the caller (the skill node, pass, shoot) sends its kick instead. Without
a ball in the model (or a lost one) it falls back to `hold` (face the ball, or turn to search for it).

One Intercept object per player: it remembers its plan between cycles (a gap of more than one cycle, or a
different world model, starts a new plan).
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
    """The net's inputs from the world model and the mirror sign (+1, or -1 when mirrored).

    Frame: e_r from the player to the ball, e_t = e_r turned 90 degrees counter-clockwise; ball_dir is the
    direction of the ball relative to the body. Mirrored when the ball's tangential velocity is negative."""
    b = wm.ball
    if b is None:
        raise SkillError('intercept needs a ball in the world model', 'no_ball')
    me = wm.me
    dist, ball_dir = wm.relative(b.x, b.y)
    a = math.atan2(b.y - me.y, b.x - me.x)
    ex, ey = math.cos(a), math.sin(a)
    vbr, vbt = b.vx * ex + b.vy * ey, -b.vx * ey + b.vy * ex
    vsr, vst = me.vx * ex + me.vy * ey, -me.vx * ey + me.vy * ex
    d = math.radians(ball_dir)
    sign = 1.0 if vbt >= 0.0 else -1.0
    x = np.array([dist, vbr, sign * vbt, vsr, sign * vst, math.cos(d), sign * math.sin(d)], np.float32)
    return x, sign


# the meta entries the skill reads, checked when the net loads: a meeting time per output (in increasing
# order, as np.interp reads them between candidates), a time scale; and the features it computes
META = {'candidates': nets.Entry(length='outputs', ge=0, rule=('a strictly increasing list',
                                                               lambda v: all(a < b for a, b in zip(v, v[1:])))),
        'time_scale': nets.Entry(gt=0), 'features': nets.Entry(equals=list(FEATURES))}


class Intercept:
    """The learned intercept skill (see the module docstring). Args: power (dash power, 0..100, default
    100), hysteresis (cycles, default 3), look (1: the neck follows the ball, 0: leave it; default 1)."""

    name = NAME

    def __init__(self, net: nets.MLP):
        net.check(NAME, meta=META)
        self.net = net
        self.candidates = np.asarray(net.meta.get('candidates', DEFAULT_CANDIDATES), np.float64)
        self.time_scale = float(net.meta.get('time_scale', 60.0))
        net.check(NAME, inputs=len(FEATURES), outputs=len(self.candidates), output='sigmoid')
        self.reached = False
        self._plan: tuple[int, int, int] | None = None     # (meeting cycle, last cycle used, id of the model)

    @classmethod
    def load(cls, weights_dir: Path | None = None) -> 'Intercept':
        d = nets.WEIGHTS_DIR if weights_dir is None else Path(weights_dir)
        return cls(nets.MLP.load(d / f'{NAME}.npz', NAME))

    def predicted_times(self, wm) -> np.ndarray:
        """The net's expected cycles to the ball for each candidate plan."""
        return self.net(features(wm)[0]).astype(np.float64) * self.time_scale

    def interception_time(self, wm, hysteresis: float = 3.0) -> float:
        """Cycles from now until the planned meeting (0: chase the ball itself)."""
        times = self.predicted_times(wm)
        k = int(np.argmin(times))
        plan = self._plan
        if plan is not None and plan[2] == id(wm) and 0 <= wm.cycle - plan[1] <= 1:
            left = max(plan[0] - wm.cycle, 0)
            if float(np.interp(left, self.candidates, times)) <= float(times[k]) + hysteresis:
                self._plan = (plan[0], wm.cycle, id(wm))
                return float(left)
        t = float(self.candidates[k])
        self._plan = (wm.cycle + int(round(t)), wm.cycle, id(wm))
        return t

    def target(self, wm, hysteresis: float = 3.0) -> tuple[float, float, float]:
        """(x, y, t): the point of the model's ball path to run to (team frame) and in how many cycles the
        ball gets there."""
        b = wm.ball
        t = self.interception_time(wm, hysteresis)
        x, y = ball_after(b.x, b.y, b.vx, b.vy, int(round(t)), wm.params.ball_decay)
        return x, y, t

    def act(self, wm, args: dict) -> Command:
        power = number(args, 'power', 100.0, 0.0, 100.0)
        hysteresis = number(args, 'hysteresis', 3.0, 0.0, 100.0)
        look = number(args, 'look', 1.0, 0.0, 1.0) >= 0.5
        self.reached = False
        b = wm.ball
        if b is None or b.conf < 0.2:
            self._plan = None
            return hold(wm)
        if wm.kickable():
            self.reached = True
            return Command(cycle=wm.cycle, body=None, turn_neck=look_at_ball(wm, None) if look else None)
        x, y, _ = self.target(wm, hysteresis)
        body = go_to(wm, x, y, tolerance=0.3, power=power)
        if body is None:
            body = face(wm, b.x, b.y)
        return Command(cycle=wm.cycle, body=body, turn_neck=look_at_ball(wm, body) if look else None)


def look_at_ball(wm, body) -> float | None:
    """The turn_neck that keeps the face on the model's ball (where it will be next cycle) after this
    cycle's body command (a turn moves the face with the body, the neck angle being relative to the body);
    None when the face is already on it."""
    b = wm.ball
    if b is None:
        return None
    p = wm.params
    _, ball_dir = wm.relative(b.x + b.vx, b.y + b.vy)
    if isinstance(body, Turn):
        speed = math.hypot(wm.me.vx, wm.me.vy)
        moment = max(p.minmoment, min(p.maxmoment, body.moment))
        ball_dir = normalize(ball_dir - moment / (1.0 + p.inertia_moment * speed))
    neck = min(max(ball_dir, p.minneckang), p.maxneckang) - wm.me.neck
    return neck if abs(neck) > 1.0 else None


def load(weights_dir: Path | None = None) -> Intercept:
    return Intercept.load(weights_dir)
