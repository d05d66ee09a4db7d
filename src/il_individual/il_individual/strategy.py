"""The individual-strategy layer: which basic skill a player runs this cycle, and with what arguments.

The four individual strategies (the paper's): **aggressive** when our player has the ball (it is within
kickable distance in its world model) or **auxiliary** when it has not, times **offensive** when its home area
lies in the opponents' half or **defensive** when it lies in ours.

Aggressive (both kinds), in order:
1. shoot, when the opponents' goal is within SHOOT_RANGE and the shoot net's best aim scores at least
   SHOOT_MIN (learned: the shoot skill's own estimate; a clear reward exists and the net learned it);
2. dribble or pass: the choice this layer learns (`DribbleOrPass`: the learned net, hand-written rules, or
   random); a pass goes to the pass skill's max-min receiver;
3. clear, analytic, only when no other course is possible: no teammate is known to pass to and an
   opponent is within CLEAR_PRESSURE metres while we are in our own half.

Auxiliary, in order (analytic: none of these has a reward as clear as the aggressive choice's):
1. intercept, when the ball is loose and this player is the teammate that reaches it first (the cycles its
   own interception point takes, motion.interception_point, against each known teammate's distance to the
   ball at full speed, one cycle's grace);
2. anticipate a pass, when a teammate has the ball within ANTICIPATE_RANGE of us and we are offensive or
   the ball is in the opponents' half;
3. mark, when an opponent has the ball and we are defensive: the known opponent nearest our home area;
4. return to the home area when outside it (go_to its centre), else hold and face the ball.

Set plays: before a kick-off and after a goal every player `move`s to its home area (pulled into our own
half and out of the centre circle); at our kick-off the player whose home is nearest the centre spot takes it;
at our other set plays the nearest player goes to the ball; at theirs, everyone keeps to its home area.
The goalie (unum 1) catches a ball within its catchable area inside its own penalty area in play on, also one
at its feet: that comes before the aggressive choices.
"""
from __future__ import annotations

import math
import random
from dataclasses import dataclass, field

from il_skills import motion
from il_skills.skills import passing

from . import dribble_pass
from .formations import Formation, HomeArea

SHOOT_RANGE = 24.0          # m from the goal centre
SHOOT_MIN = 0.35            # least P(goal) of the best aim for a shot
CLEAR_PRESSURE = 3.0        # m: an opponent this close counts as pressing
ANTICIPATE_RANGE = 35.0     # m from the ball
CONTROL_DISTANCE = 1.6      # m: a player this close to the ball has it
MOVE_MODES = ('before_kick_off', 'goal_l', 'goal_r')


@dataclass(frozen=True)
class Decision:
    strategy: str                # aggressive_offensive, aggressive_defensive, auxiliary_offensive, ...
    skill: str
    args: dict = field(default_factory=dict)
    scores: dict = field(default_factory=dict)   # what was compared, by name
    reason: str = ''


def _our_set_play(wm) -> bool:
    ours = 'l' if wm.side == 'left' else 'r'
    return wm.play_mode != 'play_on' and wm.play_mode.endswith('_' + ours) and not wm.play_mode.startswith('goal_')


def _their_set_play(wm) -> bool:
    theirs = 'r' if wm.side == 'left' else 'l'
    return wm.play_mode != 'play_on' and wm.play_mode.endswith('_' + theirs) and not wm.play_mode.startswith('goal_')


class Individual:
    """Decides for one player. `choice` picks dribble or pass (learned / scripted / random); `skills` are the
    player's basic skills (il_skills.skills.registry), of which pass and shoot are asked for estimates."""

    def __init__(self, choice, skills: dict, rng: random.Random | None = None, randomize: bool = False):
        self.choice = choice
        self.skills = skills
        self.rng = rng or random.Random(0)
        self.randomize = randomize    # the random team: a random choice at every branch of this layer

    def decide(self, wm, formation: Formation) -> Decision:
        home = formation.home(wm.unum)
        kind = ('aggressive' if wm.ball is not None and wm.kickable() else 'auxiliary') + \
            ('_offensive' if home.offensive else '_defensive')
        if wm.play_mode in MOVE_MODES:
            x, y = kick_off_spot(home)
            return Decision(kind, 'move', {'x': x, 'y': y}, reason='set-up before the kick-off')
        if wm.ball is None or wm.ball.conf < 0.1:
            return Decision(kind, 'hold', reason='ball unknown: looking for it')
        if _their_set_play(wm):
            return self._go_home(kind, wm, home, 'their set play')
        # before the aggressive branch: a ball within kickable distance is within catchable reach too, and held
        # it is safe (a free kick of ours) where a kick under pressure may not be; the shoot skill was trained
        # against a goalie that catches whatever it can
        if wm.unum == wm.params.goalie_unum and self._catchable(wm):
            return Decision(kind, 'catch', reason='goalie: ball in reach inside our area')
        if kind.startswith('aggressive'):
            return self._aggressive(kind, wm)
        return self._auxiliary(kind, wm, home)

    # -- aggressive --------------------------------------------------------------------------------------
    def _aggressive(self, kind: str, wm) -> Decision:
        gx, gy = wm.opponent_goal
        mates = passing.candidates(wm)
        opps = passing.known(wm.opponents)
        scores = {}
        if self.randomize:
            options = ['dribble', 'clear'] + (['pass'] if mates else []) + (
                ['shoot'] if math.hypot(gx - wm.me.x, gy - wm.me.y) < SHOOT_RANGE else [])
            return Decision(kind, self.rng.choice(options), reason='random')
        if math.hypot(gx - wm.me.x, gy - wm.me.y) < SHOOT_RANGE:
            p_goal = float(self.skills['shoot'].probabilities(wm).max())
            scores['shoot'] = round(p_goal, 3)
            if p_goal >= SHOOT_MIN:
                return Decision(kind, 'shoot', scores=scores, reason='in range with a good aim')
        if mates:
            receiver, success = dribble_pass.best_pass(wm, self.skills['pass'], mates, opps)
            scores['pass_success'] = round(success, 3)
            if receiver.unum is not None:
                scores['receiver'] = receiver.unum
        nearest = min((math.hypot(o.x - wm.me.x, o.y - wm.me.y) for o in opps), default=99.0)
        if not mates and nearest < CLEAR_PRESSURE and wm.me.x < 0:
            return Decision(kind, 'clear', scores=scores, reason='pressed in our half with no one to pass to')
        if not mates:
            return Decision(kind, 'dribble', scores=scores, reason='no teammate known')
        choice, p_pass = self.choice.choose(wm, success, receiver)  # unrounded, as training computed it
        scores['p_pass_better'] = round(p_pass, 3)
        args = {'target': receiver.unum} if choice == 'pass' and receiver.unum is not None else {}
        return Decision(kind, choice, args, scores, reason=self.choice.name)

    # -- auxiliary ---------------------------------------------------------------------------------------
    def _auxiliary(self, kind: str, wm, home: HomeArea) -> Decision:
        b = wm.ball
        mates, opps = passing.known(wm.teammates), passing.known(wm.opponents)
        holder_mate = min(mates, key=lambda t: math.hypot(t.x - b.x, t.y - b.y), default=None)
        holder_opp = min(opps, key=lambda o: math.hypot(o.x - b.x, o.y - b.y), default=None)
        mate_has = holder_mate is not None and math.hypot(holder_mate.x - b.x, holder_mate.y - b.y) < CONTROL_DISTANCE
        opp_has = holder_opp is not None and math.hypot(holder_opp.x - b.x, holder_opp.y - b.y) < CONTROL_DISTANCE
        my_cycles = motion.interception_point(wm)[2]
        their_best = min((math.hypot(t.x - b.x, t.y - b.y) / wm.params.player_speed_max for t in mates), default=1e9)
        scores = {'my_cycles': my_cycles, 'mate_cycles': round(min(their_best, 999.0), 1)}
        if self.randomize:
            options = ['intercept', 'go_to'] + (['anticipate'] if mate_has else []) + (['mark'] if opps else [])
            pick = self.rng.choice(options)
            return Decision(kind, pick, {'x': home.x, 'y': home.y} if pick == 'go_to' else {}, reason='random')
        if _our_set_play(wm):
            nearest_to_ball = my_cycles <= their_best
            if nearest_to_ball:
                return Decision(kind, 'intercept', scores=scores, reason='our set play: nearest to the ball')
            return self._go_home(kind, wm, home, 'our set play, someone else takes it')
        if not mate_has and my_cycles <= their_best + 1:
            return Decision(kind, 'intercept', scores=scores, reason='first of the team to the ball')
        if mate_has and math.hypot(b.x - wm.me.x, b.y - wm.me.y) < ANTICIPATE_RANGE and (home.offensive or b.x > 0):
            return Decision(kind, 'anticipate', {'passer': holder_mate.unum} if holder_mate.unum else {},
                            scores, reason='a teammate has the ball: getting open')
        if opp_has and not home.offensive:
            target = min(opps, key=lambda o: math.hypot(o.x - home.x, o.y - home.y))
            if target.unum is not None:
                return Decision(kind, 'mark', {'opponent': target.unum}, scores, reason='they have the ball')
        return self._go_home(kind, wm, home, 'nothing better to do')

    def _go_home(self, kind: str, wm, home: HomeArea, why: str) -> Decision:
        if home.contains(wm.me.x, wm.me.y) and math.hypot(home.x - wm.me.x, home.y - wm.me.y) < home.radius * 0.5:
            return Decision(kind, 'hold', reason=why + ': in my home area')
        return Decision(kind, 'go_to', {'x': home.x, 'y': home.y}, reason=why + ': back to my home area')

    @staticmethod
    def _catchable(wm) -> bool:
        b, p, f = wm.ball, wm.params, wm.params.field
        own_x = -f.pitch_length / 2
        in_area = wm.me.x - own_x <= f.penalty_area_length and abs(wm.me.y) <= f.penalty_area_width / 2
        return in_area and wm.play_mode == 'play_on' and math.hypot(b.x - wm.me.x, b.y - wm.me.y) <= p.catchable_area_l


def kick_off_spot(home: HomeArea) -> tuple[float, float]:
    """Where a player waits for a kick-off: its home area's centre, pulled into our half and out of the
    centre circle (the referee would put it back otherwise)."""
    x, y = min(home.x, -1.0), home.y
    r = 9.5
    if math.hypot(x, y) < r:
        scale = r / max(math.hypot(x, y), 1e-6)
        x, y = x * scale, y * scale
        x = min(x, -1.0)
    return x, y


class ScriptedChoice:
    """Hand-written rules a good RoboCup team would use: pass when the best receiver's max-min success is
    high, or when pressed; dribble into open space otherwise."""

    name = 'scripted'

    def choose(self, wm, pass_success: float, receiver) -> tuple[str, float]:
        near = min((math.hypot(o.x - wm.me.x, o.y - wm.me.y) for o in passing.known(wm.opponents)), default=99.0)
        p = pass_success if near < 5.0 else pass_success - 0.15
        return ('pass' if p >= 0.7 else 'dribble'), p


class RandomChoice:
    name = 'random'

    def __init__(self, rng: random.Random):
        self.rng = rng

    def choose(self, wm, pass_success: float, receiver) -> tuple[str, float]:
        return self.rng.choice(('pass', 'dribble')), 0.5


POLICIES = ('learned', 'scripted', 'random')


def make_choice(policy: str, weights_dir, rng: random.Random, dribble):
    """The dribble-or-pass choice of `policy` (one of POLICIES; weights_dir: where the learned net is, None:
    the shipped one); dribble: the player's dribble skill (the learned net reads where it would go)."""
    if policy == 'learned':
        return dribble_pass.load(weights_dir, dribble)
    if policy == 'scripted':
        return ScriptedChoice()
    if policy == 'random':
        return RandomChoice(rng)
    raise ValueError(f'policy must be one of {POLICIES}, got {policy!r}')
