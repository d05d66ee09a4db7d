"""The captain's discretisation of the game, on hand-made positions, and the Q-tables it takes."""
import random
import re

import numpy as np
import pytest

from il_skills import nets
from il_skills.nets import QTable
from il_team import captain
from il_team.node import make_policy


def test_bands_cut_the_field_in_six():
    assert [captain.band(x) for x in (-52.5, -35.1, -34.9, -0.1, 0.0, 17.6, 52.5, 60)] == [0, 0, 1, 2, 3, 4, 5, 5]


def test_state_parts_on_hand_made_positions():
    us = [-50, -30, -30, -31, -10]           # mean -30.2 -> band 1; 3 of 5 in band 1 -> share 0.6 -> level 1
    them = [30, 31, 32, 40]                  # mean 33.25 -> band 4; 3 of 4 -> 0.75 -> level 2
    parts = captain.state_parts(us, them, ball_x=-20.0)
    assert parts == {'us_band': 1, 'us_spread': 1, 'them_band': 4, 'them_spread': 2, 'ball_band': 1}
    assert captain.state_index(parts) == (((1 * 3 + 1) * 6 + 4) * 3 + 2) * 6 + 1


def test_state_space_is_1944_and_every_index_is_reached_once():
    seen = set()
    for ub in range(6):
        for us in range(3):
            for tb in range(6):
                for ts in range(3):
                    for bb in range(6):
                        seen.add(captain.state_index({'us_band': ub, 'us_spread': us, 'them_band': tb,
                                                      'them_spread': ts, 'ball_band': bb}))
    assert seen == set(range(captain.N_STATES)) and captain.N_STATES == 1944


def test_nobody_tracked_counts_as_the_default_bands():
    assert captain.state_parts([], [], 0.0) == {'us_band': 2, 'us_spread': 0, 'them_band': 3, 'them_spread': 0,
                                                'ball_band': 3}


def test_policies():
    q = np.zeros((captain.N_STATES, 3), np.float32)
    q[7, 2] = 1.0
    learned = captain.LearnedCaptain(QTable(q, np.zeros_like(q, np.int64), {'formations': ['a', 'b', 'c']}),
                                     ['a', 'b', 'c'])
    assert learned.choose(7) == 'c' and learned.q_values(7)['c'] == 1.0
    with pytest.raises(ValueError, match='not among the formations'):
        captain.LearnedCaptain(QTable(q, np.zeros_like(q, np.int64), {'formations': ['a', 'b', 'zz']}), ['a', 'b'])
    assert captain.FixedCaptain('b').choose(3) == 'b'
    r = captain.RandomCaptain(['a', 'b', 'c'], random.Random(1))
    assert {r.choose(0) for _ in range(50)} == {'a', 'b', 'c'}


def test_scripted_captain_follows_the_ball():
    s = captain.ScriptedCaptain(['defensive', 'half_half', 'offensive'])
    for ball_band, want in ((0, 'defensive'), (2, 'half_half'), (5, 'offensive')):
        parts = {'us_band': 2, 'us_spread': 1, 'them_band': 3, 'them_spread': 1, 'ball_band': ball_band}
        assert s.choose(captain.state_index(parts)) == want


@pytest.mark.parametrize('rows, meta, why', [
    (100, {'formations': ['a', 'b', 'c']}, r'shape \(100, 3\), expected \(1944, any\)'),     # no `states` to say
    (captain.N_STATES, {'formations': ['a', 'b']}, r"'formations' = \['a', 'b'\], expected a list of 3 items"),
    (captain.N_STATES, {}, "lacks meta 'formations'"),
    (captain.N_STATES, {'formations': [1, 2, 3]}, r"'formations'\[0\] = 1, expected a string"),
])
def test_a_q_table_that_does_not_fit_the_captain_stops_the_node_naming_the_file(tmp_path, rows, meta, why):
    path = tmp_path / 'captain.npz'
    q = np.zeros((rows, 3), np.float32)
    nets.save_arrays(path, 'qtable', {'q': q, 'visits': np.zeros_like(q, np.int32)}, meta)
    with pytest.raises(nets.WeightsError, match=f'{re.escape(str(path))}.*{why}.*il train captain'):
        make_policy('learned', path, ['a', 'b', 'c'], random.Random(0))     # WeightsError: fatal to the node
