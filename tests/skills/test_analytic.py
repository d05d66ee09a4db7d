"""The analytic skills' geometry on hand-made world models: marking, clearing, catching, moving."""
import math

import pytest
from fake_world import FakeWorld, Me, Thing

from il_msgs_py.messages import Catch, Dash, Kick, Move, Turn
from il_skills.skills.analytic import CatchBall, Clear, Mark, MoveTo
from il_skills.skills.base import SkillError


def test_mark_runs_to_the_point_between_the_opponent_and_our_goal():
    opp = Thing(-20.0, 10.0, unum=9)
    gx, gy = -52.5, 0.0
    d = math.hypot(gx - opp.x, gy - opp.y)
    want = (opp.x + 2.5 * (gx - opp.x) / d, opp.y + 2.5 * (gy - opp.y) / d)
    wm = FakeWorld(me=Me(x=-40.0, y=0.0, body=0.0), ball=Thing(0.0, 0.0), opponents=[opp, Thing(10.0, 0.0, unum=4)])
    cmd = Mark().act(wm, {'opponent': 9})
    _, direction = wm.relative(*want)
    assert isinstance(cmd.body, Turn) and cmd.body.moment == pytest.approx(direction, abs=1e-6)
    wm.me.body = direction                                    # facing it: it dashes
    assert isinstance(Mark().act(wm, {'opponent': 9}).body, Dash)
    wm.me.x, wm.me.y = want                                   # there: it holds and faces the ball
    assert not isinstance(Mark().act(wm, {'opponent': 9}).body, Dash)
    # without an argument it marks the known opponent closest to our goal
    assert Mark.opponent(wm, {}).unum == 9
    # a uniform number is a whole number: 9.0 is player 9, 9.5 none (not 9), nor 12
    assert Mark.opponent(wm, {'opponent': 9.0}).unum == 9
    for bad in (9.5, 12, True, 'nine'):
        with pytest.raises(SkillError, match="'opponent'"):
            Mark().act(wm, {'opponent': bad})


def test_clear_kicks_forward_and_away_from_opponents():
    ball = Thing(-40.5, 0.0)
    wm = FakeWorld(me=Me(x=-41.0, y=0.0, body=0.0), ball=ball, opponents=[Thing(-30.0, 0.0, unum=9)])
    cmd = Clear().act(wm, {})
    assert isinstance(cmd.body, Kick) and cmd.body.power > 50
    assert 20.0 <= abs(cmd.body.direction) <= 90.0            # not straight at the opponent, never backwards
    free = FakeWorld(me=Me(x=-41.0, y=0.0, body=0.0), ball=ball)
    assert abs(Clear().act(free, {}).body.direction) < 5.0    # nobody in the way: straight upfield
    far = FakeWorld(me=Me(x=-41.0, y=0.0, body=0.0), ball=Thing(-30.0, 5.0))
    assert not isinstance(Clear().act(far, {}).body, Kick)   # not kickable: it goes to the ball first


def test_catch_towards_the_ball_and_move_only_when_allowed():
    wm = FakeWorld(unum=1, me=Me(x=-50.0, y=0.0, body=0.0), ball=Thing(-49.0, 0.5))
    cmd = CatchBall().act(wm, {})
    assert isinstance(cmd.body, Catch) and cmd.body.direction == pytest.approx(math.degrees(math.atan2(0.5, 1.0)))
    before = FakeWorld(play_mode='before_kick_off')
    assert MoveTo().act(before, {'x': -10.0, 'y': 3.0}).body == Move(-10.0, 3.0)
    with pytest.raises(SkillError, match='only obeyed'):
        MoveTo().act(FakeWorld(play_mode='play_on'), {'x': -10.0, 'y': 3.0})
    with pytest.raises(SkillError):
        MoveTo().act(before, {'x': 10.0, 'y': 3.0})           # not in our own half
