"""Dribble or pass, learned by a back-propagation net (the paper's "Dribble/Pass", individual strategy layer).

The player with the ball looks at the field through the viewcone of the anticipate skill
(il_skills.viewcone) with ITSELF as the passer: the 90-degree cone centred on its own body direction (a player
with the ball at its feet faces where it may play it: a dribbler keeps its body on its run, a passer on its
target) is split into six 15-degree arcs, arc 0 the rightmost, and each arc is weighted by the player in it
closest to the learner: 0 empty, 1 teammate, 2 opponent (viewcone.EMPTY / TEAMMATE / OPPONENT). The learner
itself does not count (it is the passer). Players come from the learner's own world model (its visual data):
the teammates and opponents the pass skill counts as known (il_skills.skills.passing.known: conf >= 0.3) and,
to be safe, tracked players whose team it could not tell (as the anticipate skill counts them).

The net's inputs (FEATURES, 19), all from the learner's own world model, in the mirror form: a situation and its
left-right mirror image (y -> -y: the field and the goal are symmetric about the x axis) are the same problem,
so when the goal lies to the right of the body (direction < 0) the arcs are read in reverse order (arc k <->
arc 5 - k), the direction negated and every signed sideways quantity below negated; the net always sees
goal_sin >= 0 and never has to learn the symmetry.

- the paper's inputs (8): the six arc weights and the direction of the opponents' goal centre relative to the
  body as (sin, cos);
- added (11), because the paper's inputs cannot carry the decision in this simulator: the viewcone tells in
  which 15-degree arc the closest player is and of which team, but not how far away it is, and the play-outs
  are decided by distances (how far up the field the receiver stands, how near the closest opponent is). With
  the arcs and the goal direction alone the held-out error stays near 20% however clean the labels are (see
  src/il_individual/README.md); these features, each from the learner's own model, bring it down:
  pass_success (the pass skill's max-min P(success) of the best pass: what il_individual.strategy passes to
  `choose`), the max-min receiver's advance towards the goal (rec_adv: the receiver's x minus the learner's,
  team frame), its sideways offset (rec_side, mirror-signed) and the distance from it to the opponent nearest
  to it (rec_opp); the closest opponent's distance (opp_dist) and direction relative to the goal direction
  (opp_sin mirror-signed, opp_cos: the dribble skill's own state variables), the distance of the closest
  opponent within 45 degrees of the goal direction (ahead_dist), the distance to the goal centre
  (goal_dist), and where the dribble would go: the team-frame direction of the dribble skill's next step
  from here (il_skills.skills.dribble: its Q-table's greedy action, up to 90 degrees either side of the goal
  direction) as drib_cos (how much of it is advance) and drib_sin (mirror-signed). Distances in m, capped at
  FAR (40 m: farther, the goal line does not limit a play-out of the training's horizon, and an opponent that
  far does not take part). The dribble's direction is what decides its reward most (eleventh session, on the
  shipped training's 3000 configurations: boosted trees explain R^2 0.38 of the dribble's reward without it,
  0.72 with it; at a 10-cycle horizon 0.22 against 0.97), and it is not a function of where the others stand
  that a net could learn from a few thousand examples: it is a learned table's argmax. So the choice reads it
  from the dribble skill it would hand the ball to (LearnedChoice holds that skill).

The max-min receiver is the pass skill's (il_skills.skills.passing) among its `candidates` (the known
teammates more than RECEIVER_MIN_DIST m away, those a pass without a target picks among too):
il_individual.strategy finds it and its P(success) with `best_pass` and hands both to `LearnedChoice.choose`;
the training does the same among those of them whose uniform number is known, as its play-out of the pass
needs to know who receives (il_individual.training.dribble_pass.receiver_of).

Its output (sigmoid): P(pass is better), the probability that passing to the pass skill's max-min receiver
gains more reward than dribbling, where reward = distance gained - 0.01 x time consumed (the labels:
il_individual.training.dribble_pass). `LearnedChoice.choose` passes when it is at least 0.5.

Runtime code: numpy, il_skills (viewcone, nets, the dribble skill) only; no torch.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from il_skills import motion, nets, viewcone
from il_skills.skills import dribble as dribble_skill
from il_skills.skills.passing import known

NAME = 'dribble-pass'                    # the policy's name (il train / il eval dribble-pass)
FILE = 'dribble_pass'                    # weights/<FILE>.npz
WEIGHTS_DIR = Path(__file__).resolve().parent / 'weights'
PAPER_FEATURES = tuple(f'arc{k}' for k in range(viewcone.N_ARCS)) + ('goal_sin', 'goal_cos')
ADDED_FEATURES = ('pass_success', 'rec_adv', 'rec_side', 'rec_opp', 'opp_dist', 'opp_sin', 'opp_cos', 'ahead_dist',
                  'goal_dist', 'drib_cos', 'drib_sin')
FEATURES = PAPER_FEATURES + ADDED_FEATURES
THRESHOLD = 0.5
FAR = 40.0                               # m: distances are capped here (also: nobody known)
AHEAD = 45.0                             # degrees either side of the goal direction for ahead_dist

META = {
    'features': list(FEATURES),
    'arcs': "the learner's own viewcone (il_skills.viewcone, the learner as the passer, centred on its body "
            "direction): six 15-degree arcs, arc 0 the rightmost; weight of the closest player: 0 empty, "
            "1 teammate, 2 opponent",
    'goal': 'direction of the opponents\' goal centre relative to the body, as sin and cos',
    'mirror': 'goal direction < 0: arcs reversed, the direction and the sideways quantities negated '
              '(goal_sin >= 0 always)',
    'added': 'pass_success (max-min P(success) of the best pass), rec_adv / rec_side (the max-min receiver\'s '
             'offset towards the goal / sideways, m), rec_opp (receiver to its nearest opponent, m), opp_dist / '
             'opp_sin / opp_cos (the closest opponent, direction relative to the goal direction), ahead_dist '
             '(closest opponent within 45 deg of the goal direction, m), goal_dist (m), drib_cos / drib_sin (the '
             'team-frame direction of the dribble skill\'s next step, its greedy action); distances capped at 40; '
             'all from the learner\'s own world model',
    'output': 'sigmoid: P(passing to the max-min receiver gives a higher reward than dribbling)',
}


def cone(wm) -> viewcone.Viewcone:
    """The learner's own viewcone (see the module docstring)."""
    me = (wm.me.x, wm.me.y)
    mates = [(t.x, t.y) for t in known(wm.teammates)]
    opps = [(t.x, t.y) for t in _opponents(wm)]
    # the learner as the passer: its own point is closer than min_dist, so it is OUTSIDE and does not count
    return viewcone.viewcone(me, wm.me.body, me, mates, opps)


def goal_direction(wm) -> float:
    """The opponents' goal centre relative to the body, degrees."""
    gx, gy = wm.opponent_goal
    return wm.relative(gx, gy)[1]


def _opponents(wm) -> list:
    """The opponents the learner knows, as the viewcone counts them (passing.known, and tracked players
    whose team it could not tell)."""
    return known(wm.opponents) + [t for t in known(getattr(wm, 'players', ())) if getattr(t, 'side', 'us') is None]


def best_pass(wm, pass_skill, mates: list, opponents: list) -> tuple:
    """(the pass skill's max-min receiver among mates against opponents, its max-min P(success))."""
    receiver, S = pass_skill.choose_receiver(wm, mates, opponents)
    return receiver, float(S.min(axis=1).max())


def features(wm, dribble, pass_success: float = 0.0, receiver=None) -> np.ndarray:
    """The net's 19 inputs (FEATURES; see the module docstring): arc weights 0..5, (sin, cos) of the goal
    direction relative to the body, then the added ones; dribble: the dribble skill the ball would be dribbled
    with (il_skills.skills.dribble.Dribble: its next_heading); receiver: the pass skill's max-min receiver (a
    tracked teammate, or None: no pass possible), all in the mirror form."""
    arcs, g = list(cone(wm).arcs), goal_direction(wm)
    side = 1.0
    if g < 0.0:
        arcs, g, side = arcs[::-1], -g, -1.0
    a = math.radians(g)
    mx, my = wm.me.x, wm.me.y
    gx, gy = wm.opponent_goal
    goal_abs = dribble_skill.goal_direction(wm)                   # team-frame direction to the goal
    opps = [(t.x, t.y) for t in _opponents(wm)]
    if receiver is not None:
        rec_adv, rec_side = receiver.x - mx, side * (receiver.y - my)
        rec_opp = min((math.hypot(ox - receiver.x, oy - receiver.y) for ox, oy in opps), default=FAR)
    else:
        rec_adv, rec_side, rec_opp = 0.0, 0.0, FAR
    opp_dist, opp_dir, ahead = FAR, 0.0, FAR
    for ox, oy in opps:
        d = math.hypot(ox - mx, oy - my)
        rel = motion.normalize(math.degrees(math.atan2(oy - my, ox - mx)) - goal_abs)
        if d < opp_dist:
            opp_dist, opp_dir = d, rel
        if abs(rel) <= AHEAD:
            ahead = min(ahead, d)
    o = math.radians(side * opp_dir)
    h = math.radians(dribble.next_heading(wm))
    cap = lambda v: min(float(v), FAR)  # noqa: E731
    return np.array([*arcs, math.sin(a), math.cos(a),
                     float(pass_success), rec_adv, rec_side, cap(rec_opp),
                     cap(opp_dist), math.sin(o), math.cos(o), cap(ahead), cap(math.hypot(gx - mx, gy - my)),
                     math.cos(h), side * math.sin(h)],
                    np.float32)



class LearnedChoice:
    """The individual-strategy layer's dribble-or-pass choice by the learned net; dribble: the dribble skill
    the player dribbles with (its next step is one of the net's inputs)."""

    name = 'learned'

    def __init__(self, net: nets.MLP, dribble):
        # a net made for other features (another order, another set) would be fed these
        net.check(NAME, inputs=len(FEATURES), outputs=1, output='sigmoid',
                  meta={'features': nets.Entry(equals=META['features'])})
        self.net, self.dribble = net, dribble

    def p_pass_better(self, x: np.ndarray) -> np.ndarray:
        """P(pass is better) for rows of features."""
        return self.net(np.asarray(x, np.float32).reshape(-1, len(FEATURES)))[:, 0]

    def choose(self, wm, pass_success: float, receiver) -> tuple[str, float]:
        """('pass' or 'dribble', P(pass is better)); pass_success and receiver: the max-min P(success) of the
        best pass and its receiver, as il_individual.strategy found them with the pass skill."""
        p = float(self.p_pass_better(features(wm, self.dribble, pass_success, receiver))[0])
        return ('pass' if p >= THRESHOLD else 'dribble'), p


def load(weights_dir: Path | None = None, dribble=None) -> LearnedChoice:
    """The learned choice from <weights_dir or il_individual/weights>/dribble_pass.npz (WeightsError naming the
    file and `il train dribble-pass` when it is missing or corrupt); dribble: the player's dribble skill (default:
    il_skills' shipped one, the skill the shipped net was trained with)."""
    d = WEIGHTS_DIR if weights_dir is None else Path(weights_dir)
    net = nets.MLP.load(d / f'{FILE}.npz', NAME)
    return LearnedChoice(net, dribble_skill.load() if dribble is None else dribble)
