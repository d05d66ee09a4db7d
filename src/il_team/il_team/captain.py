"""The captain's view of the game and its policies (numpy only: it runs in the captain node).

State, as the paper's Figure 7: the field cut into PARTITIONS = 6 bands along x, each 105 / 6 = 17.5 m wide,
numbered 0 (our goal line) to 5 (theirs) in the team frame. From the captain's world model (itself, the
teammates and opponents it tracks, carried forward with temporal decay of their confidence while out of view,
and the ball):
- for each team, the band of its mean x, and a pseudo-variance: the share of that team's tracked players in
  that band, in 3 levels (under 1/3, under 2/3, the rest): a concentrated team scores high;
- the band of the ball.
State index = (((us_band * 3 + us_spread) * 6 + them_band) * 3 + them_spread) * 6 + ball_band, so
6 * 3 * 6 * 3 * 6 = 1944 states. A team the captain tracks nobody of counts as standing in band 2 (ours) or 3
(theirs) with spread 0.

Reward of a decision: how far the ball advanced towards the opponents' goal over the decision period (100
cycles): x_ball(now) - x_ball(at the decision), metres in the team frame.
"""
from __future__ import annotations

import math
import random

import numpy as np

from il_msgs_py.field import FIELD
from il_skills.nets import Entry, QTable

PARTITIONS = 6
SPREAD_LEVELS = 3
N_STATES = PARTITIONS * SPREAD_LEVELS * PARTITIONS * SPREAD_LEVELS * PARTITIONS   # 1944
CONF_MIN = 0.05
NAME = 'captain'
META = {'formations': Entry(length='actions', kind=str, required=True)}   # the formation of each column


def band(x: float) -> int:
    """The partition of an x position (team frame), 0..5."""
    width = FIELD.pitch_length / PARTITIONS
    return min(PARTITIONS - 1, max(0, int(math.floor((x + FIELD.pitch_length / 2) / width))))


def team_summary(xs: list[float], default_band: int) -> tuple[int, int]:
    """(band of the mean x, spread level 0..2 of the share of players in that band)."""
    if not xs:
        return default_band, 0
    b = band(sum(xs) / len(xs))
    share = sum(1 for x in xs if band(x) == b) / len(xs)
    return b, min(SPREAD_LEVELS - 1, int(share * SPREAD_LEVELS))


def state_parts(us: list[float], them: list[float], ball_x: float) -> dict[str, int]:
    us_band, us_spread = team_summary(us, 2)
    them_band, them_spread = team_summary(them, 3)
    return {'us_band': us_band, 'us_spread': us_spread, 'them_band': them_band, 'them_spread': them_spread,
            'ball_band': band(ball_x)}


def state_index(parts: dict[str, int]) -> int:
    return (((parts['us_band'] * SPREAD_LEVELS + parts['us_spread']) * PARTITIONS + parts['them_band'])
            * SPREAD_LEVELS + parts['them_spread']) * PARTITIONS + parts['ball_band']


def observe(wm) -> dict[str, int]:
    """The captain's state from its world model."""
    us = [wm.me.x] + [t.x for t in wm.teammates if t.conf >= CONF_MIN]
    them = [o.x for o in wm.opponents if o.conf >= CONF_MIN]
    ball_x = wm.ball.x if wm.ball is not None else 0.0
    return state_parts(us, them, ball_x)


class LearnedCaptain:
    """Greedy on a Q-table over (state, formation); meta['formations'] names the columns. A table of
    another shape, or without that list, is a WeightsError naming the file and `il train captain`."""

    name = 'learned'

    def __init__(self, table: QTable, available: list[str]):
        table.check(NAME, states=N_STATES, meta=META)
        self.table = table
        self.columns = list(table.meta['formations'])
        missing = set(self.columns) - set(available)
        if missing:
            raise ValueError(f'the captain Q-table chooses among {self.columns}, but {sorted(missing)} '
                             f'are not among the formations {sorted(available)}')

    def q_values(self, state: int) -> dict[str, float]:
        return {f: float(q) for f, q in zip(self.columns, self.table.q[state])}

    def choose(self, state: int) -> str:
        return self.columns[int(np.argmax(self.table.q[state]))]


class FixedCaptain:
    def __init__(self, formation: str):
        self.formation = formation
        self.name = f'fixed:{formation}'

    def q_values(self, state: int) -> dict[str, float]:
        return {}

    def choose(self, state: int) -> str:
        return self.formation


class ScriptedCaptain:
    """A hand-written rule: defend when the ball is in our third, attack when it is in theirs, else
    half/half (falling back to the first formation known when one of those is missing)."""

    name = 'scripted'
    RULE = {0: 'defensive', 1: 'defensive', 2: 'half_half', 3: 'half_half', 4: 'offensive', 5: 'offensive'}

    def __init__(self, available: list[str]):
        self.available = sorted(available)

    def q_values(self, state: int) -> dict[str, float]:
        return {}

    def choose(self, state: int) -> str:
        want = self.RULE[state % PARTITIONS]          # the ball's band is the last digit of the state
        return want if want in self.available else self.available[0]


class RandomCaptain:
    name = 'random'

    def __init__(self, formations: list[str], rng: random.Random):
        self.formations = sorted(formations)
        self.rng = rng

    def q_values(self, state: int) -> dict[str, float]:
        return {}

    def choose(self, state: int) -> str:
        return self.rng.choice(self.formations)
