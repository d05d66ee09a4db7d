"""Dribble or pass, learned by a back-propagation net (the paper's "Dribble/Pass", individual strategy layer).

The player with the ball looks at the field through the viewcone of the anticipate skill
(il_skills.viewcone) with ITSELF as the passer: the 90-degree cone centred on its own body direction (a player
with the ball at its feet faces where it may play it: a dribbler keeps its body on its run, a passer on its
target) is split into six 15-degree arcs, arc 0 the rightmost, and each arc is weighted by the player in it
closest to the learner: 0 empty, 1 teammate, 2 opponent (viewcone.EMPTY / TEAMMATE / OPPONENT). The learner
itself does not count (it is the passer). Players come from the learner's own world model (its visual data):
teammates with conf >= CONF_MIN; opponents with conf >= CONF_MIN, and, to be safe, tracked players whose team
it could not tell (as the anticipate skill counts them).

The net's inputs (FEATURES, 8): the six arc weights and the direction of the opponents' goal centre relative
to the body as (sin, cos), in the mirror form: a situation and its left-right mirror image (y -> -y: the field
and the goal are symmetric about the x axis) are the same problem, so when the goal lies to the right of the
body (direction < 0) the arcs are read in reverse order (arc k <-> arc 5 - k) and the direction negated; the
net always sees goal_sin >= 0 and never has to learn the symmetry.

Its output (sigmoid): P(pass is better), the probability that passing to the pass skill's max-min receiver
gains more reward than dribbling, where reward = distance gained - 0.01 x time consumed (the labels:
il_individual.training.dribble_pass). `LearnedChoice.choose` passes when it is at least 0.5.

The pass skill's own estimate (`pass_success`, the max-min receiver's P(success)) is not an input: the paper
feeds the net the viewcone and the goal direction only.

Runtime code: numpy, il_skills (viewcone, nets) only; no torch.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from il_skills import nets, viewcone

NAME = 'dribble-pass'                    # the policy's name (il train / il eval dribble-pass)
FILE = 'dribble_pass'                    # weights/<FILE>.npz
WEIGHTS_DIR = Path(__file__).resolve().parent / 'weights'
FEATURES = tuple(f'arc{k}' for k in range(viewcone.N_ARCS)) + ('goal_sin', 'goal_cos')
CONF_MIN = 0.3
THRESHOLD = 0.5

META = {
    'features': list(FEATURES),
    'arcs': "the learner's own viewcone (il_skills.viewcone, the learner as the passer, centred on its body "
            "direction): six 15-degree arcs, arc 0 the rightmost; weight of the closest player: 0 empty, "
            "1 teammate, 2 opponent",
    'goal': 'direction of the opponents\' goal centre relative to the body, as sin and cos',
    'mirror': 'goal direction < 0: arcs reversed and the direction negated (goal_sin >= 0 always)',
    'output': 'sigmoid: P(passing to the max-min receiver gives a higher reward than dribbling)',
}


def _known(players) -> list:
    return [p for p in players if p.conf >= CONF_MIN]


def cone(wm) -> viewcone.Viewcone:
    """The learner's own viewcone (see the module docstring)."""
    me = (wm.me.x, wm.me.y)
    mates = [(t.x, t.y) for t in _known(wm.teammates)]
    opps = [(t.x, t.y) for t in _known(wm.opponents)]
    opps += [(t.x, t.y) for t in _known(getattr(wm, 'players', ())) if getattr(t, 'side', 'us') is None]
    # the learner as the passer: its own point is closer than min_dist, so it is OUTSIDE and does not count
    return viewcone.viewcone(me, wm.me.body, me, mates, opps)


def goal_direction(wm) -> float:
    """The opponents' goal centre relative to the body, degrees."""
    gx, gy = wm.opponent_goal
    return wm.relative(gx, gy)[1]


def features(wm) -> np.ndarray:
    """The net's 8 inputs: arc weights 0..5 and (sin, cos) of the goal direction relative to the body, in the
    mirror form (see the module docstring)."""
    arcs, g = list(cone(wm).arcs), goal_direction(wm)
    if g < 0.0:
        arcs, g = arcs[::-1], -g
    a = math.radians(g)
    return np.array([*arcs, math.sin(a), math.cos(a)], np.float32)


class LearnedChoice:
    """The individual-strategy layer's dribble-or-pass choice by the learned net."""

    name = 'learned'

    def __init__(self, net: nets.MLP):
        if net.n_inputs != len(FEATURES) or net.weights[-1].shape[1] != 1 or net.output != 'sigmoid':
            raise nets.WeightsError(f'dribble-pass net takes {net.n_inputs} inputs with {net.weights[-1].shape[1]} '
                                    f'{net.output} outputs, expected {len(FEATURES)} and 1 sigmoid; '
                                    f'{nets.recreate_hint(NAME)}')
        self.net = net

    def p_pass_better(self, x: np.ndarray) -> np.ndarray:
        """P(pass is better) for rows of features."""
        return self.net(np.asarray(x, np.float32).reshape(-1, len(FEATURES)))[:, 0]

    def choose(self, wm, pass_success: float = 0.0) -> tuple[str, float]:
        p = float(self.p_pass_better(features(wm))[0])
        return ('pass' if p >= THRESHOLD else 'dribble'), p


def load(weights_dir: Path | None = None) -> LearnedChoice:
    """The learned choice from <weights_dir or il_individual/weights>/dribble_pass.npz (WeightsError naming the
    file and `il train dribble-pass` when it is missing or corrupt)."""
    d = WEIGHTS_DIR if weights_dir is None else Path(weights_dir)
    return LearnedChoice(nets.MLP.load(d / f'{FILE}.npz', NAME))
