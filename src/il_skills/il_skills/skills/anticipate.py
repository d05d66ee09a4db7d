"""Anticipate a pass (the paper's "Anticipating a Pass - Q-TD"): get open for the teammate with the ball, by
a Q-table over the viewcone (il_skills.viewcone) learned with Q-TD.

State: the learner's world model (team frame) is turned into the passer's view (viewcone.viewcone): the
passer is args['passer'] (a teammate's unum) when given and tracked, else the tracked teammate closest to
the model's ball (within PASSER_RADIUS of it). The cone is centred on the passer's body direction as last
seen (TrackedPlayer.body); when it was never seen with identity, on the direction from the passer to the
opponents' goal (a passer looks upfield). Teammates are the model's 'us' tracks other than the passer;
opponents its 'them' tracks and, to be safe, those whose team it could not tell. The state is the viewcone's
index: six arc weights and the learner's place, 3**6 * 7 = 5103 states, read in the canonical side
(`situation`): the paper's single place "outside the cone" does not say on which side of the cone the learner
is, and so not which of turn-right / turn-left leads into it (a table over it learns a coin toss there:
measured, its choice outside the cone was appropriate 24% of the time, the turn towards the cone 45%). The field
is left-right symmetric, so a learner outside the cone on the passer's left is given the state of the mirror
image (arcs reversed, the learner on the right: viewcone.mirror) and its action is mirrored back
(MIRROR_ACTION) to be carried out: outside the cone the table's right and left mean away from and into the
cone. Inside the cone the learner's arc already says the side, and nothing is mirrored.

Actions (ACTIONS), relative to the direction from the learner to the passer (so that the action means the
same whatever the body faces, as the state does):
  0 stay: no dash (turn to face the passer when more than STAY_TURN degrees off it);
  1 dash toward the passer;
  2 turn right and dash: run 90 degrees clockwise of the passer direction;
  3 turn left and dash: run 90 degrees counter-clockwise of it.
Every command asks for the wide view (VIEW) and turns the neck so that the face is on the passer most of
the time and, in turn, over either shoulder (scan_offset: SCAN_PATTERN, SCAN_PERIOD cycles per look): the
model so keeps seeing the passer and also the players beside and behind the learner, which decide the arcs
next to its own. Each cycle act() re-decides argmax Q (no learning at play time). The Q used at play time is
each state's own shrunk towards a coarser table by its visit count n: (n Q + k Qc) / (n + k), k =
PRIOR_VISITS, Qc the visit-weighted mean Q of the trained states with the same learner place and the same
two neighbouring arc weights (fallback_table); a state never met in training so gets Qc.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from il_msgs_py.messages import Command, Turn

from .. import motion, nets, viewcone
from .base import SkillError, hold, player

NAME = 'anticipate'
ACTIONS = ('stay', 'dash_to_passer', 'turn_right_dash', 'turn_left_dash')
HEADINGS = (None, 0.0, -90.0, 90.0)     # run direction relative to the learner -> passer direction
MIRROR_ACTION = (0, 1, 3, 2)            # the same action seen in a mirror (right and left swapped)
PASSER_RADIUS = 3.0                     # m: the passer is the teammate this close to the ball, if any
STAY_TURN = 20.0
VIEW = 'wide'                           # the view width the skill asks for (sees the arcs beside it)
PRIOR_VISITS = 10.0                     # weight (in visits) of the coarse table's Q in a state's play-time Q
SCAN_PERIOD = 3                         # cycles per look (a wide view gives a visual every 3 cycles)
SCAN_PATTERN = (0.0, 90.0, 0.0, -90.0)  # face directions relative to the passer's, in turn

META = {
    'state': 'viewcone.state_index(arcs, learner_arc): arcs in base 3 (arc 0 = passer\'s rightmost 15 degrees '
             'least significant) * 7 + learner place (0..5 arc, 6 outside the cone)',
    'arcs': '6 arcs of 15 degrees over the passer\'s 90-degree field, centred on its body direction; weight of '
            'the closest player to the passer: 0 empty, 1 teammate (the learner included), 2 opponent',
    'action_names': list(ACTIONS),
    'action_meaning': 'stay / dash toward the passer / run 90 deg right of it / run 90 deg left of it',
}
# the meta entries the skill reads or computes with, checked when the table loads: the coarse table's weight,
# and the actions in their order (a table learned with other ones would be read as these)
CHECKED = {'prior_visits': nets.Entry(ge=0), 'action_names': nets.Entry(equals=META['action_names'])}


def find_passer(wm, unum: int | None = None):
    """The teammate with the ball (see the module docstring), or None."""
    mates = wm.teammates
    if unum is not None:
        p = next((t for t in mates if t.unum == unum), None)
        if p is not None:
            return p
    b = wm.ball
    if b is None or not mates:
        return None
    p = min(mates, key=lambda t: math.hypot(t.x - b.x, t.y - b.y))
    return p if math.hypot(p.x - b.x, p.y - b.y) <= PASSER_RADIUS else None


def facing(wm, passer) -> float:
    if passer.body is not None:
        return float(passer.body)
    gx, gy = wm.opponent_goal
    return math.degrees(math.atan2(gy - passer.y, gx - passer.x))


def cone(wm, passer) -> viewcone.Viewcone:
    """The viewcone of `passer` (a TrackedPlayer of wm) as the learner's world model has it."""
    mates = [(t.x, t.y) for t in wm.teammates if t is not passer]
    opps = [(t.x, t.y) for t in wm.players if t.side != 'us']
    return viewcone.viewcone((passer.x, passer.y), facing(wm, passer), (wm.me.x, wm.me.y), mates, opps)


def features(wm, passer_unum: int | None = None) -> np.ndarray:
    """The variables of the state the skill acts on (`situation`, so read on the canonical side): the six arc
    weights, the learner's place (0..6) and whether the passer sees it unobstructed (0 / 1); all -1 when no
    passer is known."""
    p = find_passer(wm, passer_unum)
    if p is None:
        return np.full(viewcone.N_ARCS + 2, -1.0, np.float32)
    s, _ = situation(wm, p)
    return np.array([*viewcone.index_features(s), float(cone(wm, p).unobstructed)], np.float32)


def situation(wm, passer) -> tuple[int, bool]:
    """(state, mirrored) with `passer` (a TrackedPlayer of wm): the viewcone's index in the canonical side
    (see the module docstring); mirrored: the state is the mirror image's, so an action chosen on it is
    carried out as world_action(action, True)."""
    vc = cone(wm, passer)
    if vc.learner_arc == viewcone.OUTSIDE and vc.learner_dir > 0.0:
        return viewcone.mirror(vc.index), True
    return vc.index, False


def world_action(action: int, mirrored: bool) -> int:
    """The action to carry out for `action` chosen on a (possibly mirrored) state."""
    return MIRROR_ACTION[action] if mirrored else action


def _neck(wm, body, target_dir_body: float) -> float | None:
    """The turn_neck that puts the face on a direction (relative to the current body) after `body`."""
    p = wm.params
    d = target_dir_body
    if isinstance(body, Turn):
        speed = math.hypot(wm.me.vx, wm.me.vy)
        d = motion.normalize(d - max(p.minmoment, min(p.maxmoment, body.moment)) / (1.0 + p.inertia_moment * speed))
    neck = min(max(d, p.minneckang), p.maxneckang) - wm.me.neck
    return neck if abs(neck) > 1.0 else None


def command(wm, action: int, passer, view: str | None = VIEW) -> Command:
    """One cycle of action `action` (index into ACTIONS) with the passer at the TrackedPlayer `passer`."""
    dist, pdir = wm.relative(passer.x, passer.y)
    heading = HEADINGS[action]
    if heading is None:
        body = Turn(motion._turn_moment(wm, pdir)) if abs(pdir) > STAY_TURN else None
    else:
        a = math.radians(wm.me.body + pdir + heading)
        body = motion.go_to(wm, wm.me.x + 10.0 * math.cos(a), wm.me.y + 10.0 * math.sin(a), tolerance=0.0)
        if heading == 0.0 and dist < 2.0:
            body = None          # at the passer already: no running into it
    return Command(cycle=wm.cycle, body=body, turn_neck=_neck(wm, body, pdir + scan_offset(wm.cycle)),
                   change_view=view)


def scan_offset(cycle: int) -> float:
    """Where the face looks, relative to the passer's direction: at the passer most of the time, and in
    turn over the left and the right shoulder (SCAN_PERIOD cycles each), so that the model also knows the
    players beside and behind the learner."""
    return SCAN_PATTERN[(cycle // SCAN_PERIOD) % len(SCAN_PATTERN)]


def fallback_table(q: np.ndarray, visits: np.ndarray) -> np.ndarray:
    """(7 * 3 * 3, actions): the visit-weighted mean Q over trained states per (learner place, right
    neighbour weight, left neighbour weight) (neighbours EMPTY beyond the cone's edge and when outside)."""
    keys = np.array([coarse_key(s) for s in range(viewcone.N_STATES)])
    n = visits.sum(axis=1).astype(np.float64)
    out = np.zeros((viewcone.N_PLACES * 9, q.shape[1]))
    np.add.at(out, keys, q * n[:, None])
    tot = np.zeros(viewcone.N_PLACES * 9)
    np.add.at(tot, keys, n)
    return np.where(tot[:, None] > 0, out / np.maximum(tot[:, None], 1.0), 0.0)


def coarse_key(s: int) -> int:
    arcs, place = viewcone.decode(s)
    if place == viewcone.OUTSIDE:
        return place * 9
    right = arcs[place - 1] if place > 0 else viewcone.EMPTY
    left = arcs[place + 1] if place < viewcone.N_ARCS - 1 else viewcone.EMPTY
    return place * 9 + right * 3 + left


class Anticipate:
    """Args: passer (optional: the unum of the teammate with the ball; default the one nearest the ball)."""

    name = NAME

    def __init__(self, table: nets.QTable):
        table.check(NAME, states=viewcone.N_STATES, actions=len(ACTIONS), meta=CHECKED)
        self.table = table
        coarse = fallback_table(table.q, table.visits)
        keys = np.array([coarse_key(s) for s in range(viewcone.N_STATES)])
        k = float(table.meta.get('prior_visits', PRIOR_VISITS))
        n = table.visits.astype(np.float64)
        # the Q used at play time: each state's own, shrunk towards the coarse table's by its visit count
        self.q = ((n * table.q + k * coarse[keys]) / np.maximum(n + k, 1e-9)).astype(np.float32)

    @classmethod
    def load(cls, weights_dir: Path | None = None) -> 'Anticipate':
        path = Path(weights_dir or nets.WEIGHTS_DIR) / f'{NAME}.npz'
        return cls(nets.QTable.load(path, NAME))

    def best(self, s: int) -> int:
        return int(np.argmax(self.q[s]))

    def act(self, wm, args: dict) -> Command:
        if not isinstance(args, dict):
            raise SkillError(f'anticipate arguments must be a dict, got {type(args).__name__}', 'args')
        unum = player(args, 'passer') if 'passer' in args else None
        p = find_passer(wm, unum)
        if p is None:
            return hold(wm)
        s, mirrored = situation(wm, p)
        return command(wm, world_action(self.best(s), mirrored), p)


def load(weights_dir: Path | None = None) -> Anticipate:
    return Anticipate.load(weights_dir)
