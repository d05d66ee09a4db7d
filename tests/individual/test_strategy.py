"""The individual strategies' choices on hand-made situations (team frame, we attack +x)."""
import random

import numpy as np
import pytest
from fake_world import FakeWorld, Me, Thing

from il_individual import formations
from il_individual.strategy import Individual, ScriptedChoice, kick_off_spot

HALF = formations.load_dir()['half_half']


class FakePass:
    def __init__(self, success):
        self.success = success

    def choose_receiver(self, wm, mates, opps):
        return mates[0], np.full((len(mates), max(len(opps), 1)), self.success)


class FakeShoot:
    def __init__(self, p):
        self.p = p

    def probabilities(self, wm):
        return np.array([self.p / 2, self.p, self.p / 3])


def individual(pass_success=0.9, p_goal=0.8):
    return Individual(ScriptedChoice(), {'pass': FakePass(pass_success), 'shoot': FakeShoot(p_goal)},
                      random.Random(0))


def test_kinds_follow_ball_possession_and_home_area():
    ind = individual()
    wm = FakeWorld(unum=3, me=Me(x=5.0), ball=Thing(5.5, 0.0))          # unum 3: centre forward, home x > 0
    assert ind.decide(wm, HALF).strategy == 'aggressive_offensive'
    wm = FakeWorld(unum=2, me=Me(x=-30.0), ball=Thing(0.0, 0.0))         # unum 2: centre back
    assert ind.decide(wm, HALF).strategy == 'auxiliary_defensive'


def test_shoot_in_range_with_a_good_aim_else_pass_or_dribble():
    wm = FakeWorld(unum=3, me=Me(x=35.0), ball=Thing(35.5, 0.0), teammates=[Thing(30.0, 10.0, unum=9)])
    assert individual(p_goal=0.8).decide(wm, HALF).skill == 'shoot'
    d = individual(p_goal=0.1, pass_success=0.95).decide(wm, HALF)
    assert d.skill == 'pass' and d.args == {'target': 9} and d.scores['shoot'] == 0.1


def test_dribble_when_passing_is_risky_and_clear_only_when_nothing_else_is_possible():
    wm = FakeWorld(unum=2, me=Me(x=-40.0), ball=Thing(-39.5, 0.0), teammates=[Thing(-20.0, 5.0, unum=4)])
    assert individual(pass_success=0.3).decide(wm, HALF).skill == 'dribble'
    pressed = FakeWorld(unum=2, me=Me(x=-40.0), ball=Thing(-39.5, 0.0), opponents=[Thing(-38.0, 0.5, unum=9)])
    assert individual().decide(pressed, HALF).skill == 'clear'
    free = FakeWorld(unum=2, me=Me(x=-40.0), ball=Thing(-39.5, 0.0), opponents=[Thing(-20.0, 0.5, unum=9)])
    assert individual().decide(free, HALF).skill == 'dribble'


def test_the_dribble_or_pass_choice_gets_the_pass_skills_own_figures():
    """The learned net was trained on the pass skill's unrounded P(success): the strategy hands it that, not the
    rounded score it publishes on the decision topic."""
    seen = {}

    class Recording(ScriptedChoice):
        def choose(self, wm, pass_success, receiver):
            seen.update(pass_success=pass_success, receiver=receiver)
            return super().choose(wm, pass_success, receiver)

    mate = Thing(-20.0, 5.0, unum=4)
    wm = FakeWorld(unum=2, me=Me(x=-40.0), ball=Thing(-39.5, 0.0), teammates=[mate])
    skills = {'pass': FakePass(0.123456), 'shoot': FakeShoot(0.0)}
    d = Individual(Recording(), skills, random.Random(0)).decide(wm, HALF)
    assert seen == {'pass_success': 0.123456, 'receiver': mate}
    assert d.scores['pass_success'] == 0.123

def test_auxiliary_intercept_only_for_the_first_teammate_to_the_ball():
    ball = Thing(-10.0, 0.0)
    near = FakeWorld(unum=6, me=Me(x=-12.0), ball=ball, teammates=[Thing(-30.0, 0.0, unum=2)])
    assert individual().decide(near, HALF).skill == 'intercept'
    far = FakeWorld(unum=6, me=Me(x=-40.0, y=20.0), ball=ball, teammates=[Thing(-11.0, 0.0, unum=2)])
    assert individual().decide(far, HALF).skill != 'intercept'


def test_auxiliary_anticipate_when_a_teammate_has_the_ball():
    wm = FakeWorld(unum=3, me=Me(x=20.0, y=5.0), ball=Thing(5.0, 0.0),
                   teammates=[Thing(4.5, 0.0, unum=6)])
    d = individual().decide(wm, HALF)
    assert d.skill == 'anticipate' and d.args == {'passer': 6}


def test_auxiliary_mark_when_they_have_the_ball_and_we_defend():
    wm = FakeWorld(unum=2, me=Me(x=-34.0, y=6.0), ball=Thing(-20.0, 0.0),
                   teammates=[Thing(-21.0, 8.0, unum=6)],
                   opponents=[Thing(-20.5, 0.0, unum=9), Thing(-38.0, 8.0, unum=10)])
    d = individual().decide(wm, HALF)
    assert d.skill == 'mark' and d.args == {'opponent': 10}       # the one nearest my home area


def test_return_home_or_hold():
    away = FakeWorld(unum=2, me=Me(x=10.0, y=-20.0), ball=Thing(30.0, 20.0),
                     teammates=[Thing(29.0, 19.0, unum=3)])
    d = individual().decide(away, HALF)
    assert d.skill == 'go_to' and (d.args['x'], d.args['y']) == (HALF.home(2).x, HALF.home(2).y)
    home = FakeWorld(unum=2, me=Me(x=HALF.home(2).x, y=HALF.home(2).y), ball=Thing(30.0, 20.0),
                     teammates=[Thing(29.0, 19.0, unum=3)])
    assert individual().decide(home, HALF).skill == 'hold'


def test_goalie_catches_a_ball_in_reach_in_its_area_even_at_its_feet():
    mate = [Thing(-30.0, 10.0, unum=2)]
    for d in (0.8, 1.15):                             # kickable (<= 1.085 m) and just beyond, within 1.2 m
        wm = FakeWorld(unum=1, me=Me(x=-50.0), ball=Thing(-50.0 + d, 0.0), teammates=mate)
        assert individual().decide(wm, HALF).skill == 'catch'
    outside = FakeWorld(unum=1, me=Me(x=-30.0), ball=Thing(-29.5, 0.0), teammates=mate)     # out of its area
    assert individual().decide(outside, HALF).skill in ('pass', 'dribble')
    field_player = FakeWorld(unum=2, me=Me(x=-50.0), ball=Thing(-49.5, 0.0), teammates=[Thing(-30.0, 10.0, unum=3)])
    assert individual().decide(field_player, HALF).skill in ('pass', 'dribble')


def test_set_up_before_kick_off_and_their_set_plays():
    wm = FakeWorld(unum=3, play_mode='before_kick_off', me=Me(x=-30.0), ball=Thing(0.0, 0.0))
    d = individual().decide(wm, HALF)
    assert d.skill == 'move' and d.args['x'] < 0 and np.hypot(d.args['x'], d.args['y']) >= 9.15
    theirs = FakeWorld(unum=3, play_mode='kick_in_r', me=Me(x=0.0, y=30.0), ball=Thing(1.0, 34.0))
    assert individual().decide(theirs, HALF).skill in ('go_to', 'hold')


@pytest.mark.parametrize('x, y', [(8.0, 0.0), (-3.0, 2.0), (-40.0, 10.0)])
def test_kick_off_spots_are_legal(x, y):
    kx, ky = kick_off_spot(formations.HomeArea(x, y, 10.0))
    assert kx < 0 and np.hypot(kx, ky) >= 9.15 - 1e-6
