"""The viewcone (the paper's Figure 4): the field as the passer sees it, reduced to six arcs.

Every position is in one team frame (the learner's world model's, or ground truth converted to it). The
positions are converted to the passer's frame (polar: distance from the passer and direction relative to
the cone's centre) and the passer's 90-degree visual field is split into six 15-degree arcs:

    arc 0: [-45, -30)  arc 1: [-30, -15)  arc 2: [-15, 0)  arc 3: [0, 15)  arc 4: [15, 30)  arc 5: [30, 45]

degrees relative to the centre, counter-clockwise (arc 0 is the passer's rightmost, arc 5 its leftmost).
The centre is the passer's facing direction (its body direction: a passer holding the ball looks where it
may pass; a caller that does not know it passes a fallback, see skills/anticipate.py).

Each arc is weighted by the player in it closest to the passer: 0 (EMPTY) nothing in it, 1 (TEAMMATE), 2
(OPPONENT); a teammate and an opponent in one arc -> the closer of the two to the passer decides. The
learner counts as a teammate in its own arc (the passer sees it as one). Players beyond the cone, and the
passer itself, do not count. The learner's own place is `learner_arc`: its arc 0..5, or OUTSIDE (6) when it
is not in the cone. The state index is the six weights in base 3 (arc 0 least significant) times 7 plus the
learner's place: 3**6 * 7 = 5103 states (the paper's count).

`unobstructed`: the learner is in the cone and no other player of its arc is closer to the passer (its arc
weight is then the learner's own 1). It is not part of the state index (the paper's 5103 states leave it
out); the reward uses it.

The reward (the paper's): highest, R_MAX = 1, when the passer sees the learner unobstructed with empty arcs
on both sides (0, +1, 0); each teammate beside it costs TEAMMATE_BESIDE (0.25); each opponent beside it costs
OPPONENT_BESIDE (1.25, so that one opponent beside is already negative); behind another player (in the cone
but obstructed) BEHIND_TEAMMATE / BEHIND_OPPONENT; outside the cone OUTSIDE_REWARD. A neighbour arc beyond
the cone's edge counts as empty.

Pure numpy / math: it runs in player nodes and in training, and the individual-strategy layer reuses it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable

import numpy as np

from .motion import normalize

N_ARCS = 6
ARC_WIDTH = 15.0
HALF_WIDTH = N_ARCS * ARC_WIDTH / 2.0       # 45 degrees each side of the centre
EMPTY, TEAMMATE, OPPONENT = 0, 1, 2
OUTSIDE = N_ARCS                            # the learner's place when it is not in the cone
N_PLACES = N_ARCS + 1                       # 7
N_STATES = 3 ** N_ARCS * N_PLACES           # 5103

R_MAX = 1.0
TEAMMATE_BESIDE = 0.25
OPPONENT_BESIDE = 1.25
BEHIND_TEAMMATE = -0.75
BEHIND_OPPONENT = -1.0
OUTSIDE_REWARD = -1.0

Point = tuple[float, float]


def arc_of(direction: float) -> int:
    """The arc (0..5) of a direction relative to the cone's centre (degrees), OUTSIDE beyond +-45."""
    d = normalize(direction)
    if d < -HALF_WIDTH or d > HALF_WIDTH:
        return OUTSIDE
    return min(int((d + HALF_WIDTH) // ARC_WIDTH), N_ARCS - 1)


def to_passer(passer: Point, facing: float, point: Point) -> tuple[float, float]:
    """(distance from the passer, direction relative to the cone's centre) of a team-frame point."""
    dx, dy = point[0] - passer[0], point[1] - passer[1]
    return math.hypot(dx, dy), normalize(math.degrees(math.atan2(dy, dx)) - facing)


@dataclass(frozen=True)
class Viewcone:
    arcs: tuple[int, ...]       # N_ARCS weights (EMPTY / TEAMMATE / OPPONENT), arc 0 first
    learner_arc: int            # 0..5, or OUTSIDE
    unobstructed: bool          # the learner is the closest player of its arc (and in the cone)
    blocker: int = EMPTY        # when obstructed in the cone: TEAMMATE or OPPONENT, the kind in front of it
    learner_dir: float = 0.0    # the learner's direction relative to the cone's centre, degrees (+ = left)

    @property
    def index(self) -> int:
        return state_index(self.arcs, self.learner_arc)

    def neighbours(self) -> tuple[int, int]:
        """The weights of the arcs right and left of the learner's (EMPTY beyond the cone's edge)."""
        i = self.learner_arc
        if i == OUTSIDE:
            return EMPTY, EMPTY
        right = self.arcs[i - 1] if i > 0 else EMPTY
        left = self.arcs[i + 1] if i < N_ARCS - 1 else EMPTY
        return right, left

    @property
    def reward(self) -> float:
        return reward(self)


def viewcone(passer: Point, facing: float, learner: Point, teammates: Iterable[Point] = (),
             opponents: Iterable[Point] = (), min_dist: float = 0.2) -> Viewcone:
    """The viewcone of a passer at `passer` facing `facing` (team-frame degrees) for a learner at `learner`.
    teammates / opponents: the other players (without the passer and the learner); points closer than
    min_dist to the passer are taken to be the passer itself and ignored."""
    closest = [(math.inf, EMPTY)] * N_ARCS
    ld, ldir = to_passer(passer, facing, learner)
    learner_arc = arc_of(ldir) if ld >= min_dist else OUTSIDE
    others = [(p, TEAMMATE) for p in teammates] + [(p, OPPONENT) for p in opponents]
    blocker = (math.inf, EMPTY)
    for point, kind in others:
        d, a = to_passer(passer, facing, point)
        if d < min_dist:
            continue
        k = arc_of(a)
        if k == OUTSIDE:
            continue
        if d < closest[k][0]:
            closest[k] = (d, kind)
        if k == learner_arc and d < ld and d < blocker[0]:
            blocker = (d, kind)
    if learner_arc != OUTSIDE and ld < closest[learner_arc][0]:
        closest[learner_arc] = (ld, TEAMMATE)
    unobstructed = learner_arc != OUTSIDE and blocker[1] == EMPTY
    return Viewcone(arcs=tuple(kind for _, kind in closest), learner_arc=learner_arc,
                    unobstructed=unobstructed, blocker=EMPTY if unobstructed else blocker[1], learner_dir=ldir)


def state_index(arcs: Iterable[int], learner_arc: int) -> int:
    """The state number (0 .. N_STATES - 1) of six arc weights and the learner's place."""
    arcs = tuple(arcs)
    if (len(arcs) != N_ARCS or any(w not in (EMPTY, TEAMMATE, OPPONENT) for w in arcs)
            or not 0 <= learner_arc < N_PLACES):
        raise ValueError(f'bad viewcone: arcs {arcs}, learner_arc {learner_arc}')
    code = 0
    for w in reversed(arcs):
        code = code * 3 + w
    return code * N_PLACES + learner_arc


def decode(index: int) -> tuple[tuple[int, ...], int]:
    """The inverse of state_index: (arcs, learner_arc)."""
    if not 0 <= index < N_STATES:
        raise ValueError(f'state {index} out of range 0..{N_STATES - 1}')
    code, place = divmod(int(index), N_PLACES)
    arcs = []
    for _ in range(N_ARCS):
        code, w = divmod(code, 3)
        arcs.append(w)
    return tuple(arcs), place


def reward(vc: Viewcone) -> float:
    """The paper's reward of a viewcone (see the module docstring): R_MAX for (0, +1, 0), less for each
    teammate beside, negative beside an opponent, behind another player, or outside the cone."""
    if vc.learner_arc == OUTSIDE:
        return OUTSIDE_REWARD
    if not vc.unobstructed:
        return BEHIND_OPPONENT if vc.blocker == OPPONENT else BEHIND_TEAMMATE
    r = R_MAX
    for w in vc.neighbours():
        if w == TEAMMATE:
            r -= TEAMMATE_BESIDE
        elif w == OPPONENT:
            r -= OPPONENT_BESIDE
    return r


def mirror(index: int) -> int:
    """The state seen in a mirror (left and right swapped): arcs reversed, the learner's arc i -> 5 - i."""
    arcs, place = decode(index)
    return state_index(tuple(reversed(arcs)), place if place == OUTSIDE else N_ARCS - 1 - place)


def index_features(index: int) -> np.ndarray:
    """A state number as 6 arc weights and the learner's place (float32, for inspection and plots)."""
    arcs, place = decode(index)
    return np.array([*arcs, place], np.float32)
