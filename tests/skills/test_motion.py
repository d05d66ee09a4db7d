"""The analytic motion helpers against their definitions, on hand-made world models."""
from hypothesis import given, settings
from hypothesis import strategies as st

from il_skills import motion

from fake_world import FakeWorld, Me, Thing

coord = st.floats(-50.0, 50.0)
speed = st.floats(-2.7, 2.7)
situations = st.tuples(coord, coord, st.floats(-180.0, 180.0), st.floats(0.6, 1.0),
                       coord, coord, speed, speed, st.floats(0.0, 2.0))


def world(mx, my, body, effort, bx, by, bvx, bvy):
    return FakeWorld(me=Me(x=mx, y=my, body=body, effort=effort), ball=Thing(bx, by, bvx, bvy))


@settings(max_examples=300, deadline=None)
@given(situations)
def test_cycles_to_reach_is_the_first_cycle_the_dashes_cover_the_distance(s):
    mx, my, body, effort, bx, by, _, _, margin = s
    wm = world(mx, my, body, effort, bx, by, 0.0, 0.0)
    dist, direction = wm.relative(bx, by)
    need = dist - margin
    reach = motion._dash_reach(wm.params, round(effort, 2))
    turn = 1 if abs(direction) > motion.TURN_TOLERANCE else 0
    expected = 0 if need <= 0 else next((t + turn for t, r in enumerate(reach) if r >= need), len(reach) + turn)
    assert motion.cycles_to_reach(wm, bx, by, margin) == expected


@settings(max_examples=300, deadline=None)
@given(situations)
def test_interception_point_is_the_first_ball_position_reached_in_time(s):
    mx, my, body, effort, bx, by, bvx, bvy, _ = s
    wm = world(mx, my, body, effort, bx, by, bvx, bvy)
    margin = wm.params.kickable_distance * 0.8
    expected = None
    for t in range(1, 61):
        x, y = motion.ball_after(bx, by, bvx, bvy, t, wm.params.ball_decay)
        if motion.cycles_to_reach(wm, x, y, margin) <= t:
            expected = (x, y, t)
            break
    if expected is None:
        expected = (*motion.ball_after(bx, by, bvx, bvy, 60, wm.params.ball_decay), 60)
    assert motion.interception_point(wm) == expected
