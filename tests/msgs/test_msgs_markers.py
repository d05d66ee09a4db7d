import math

from visualization_msgs.msg import Marker

from il_msgs_py.markers import clock_message, world_markers
from il_msgs_py.messages import BallTruth, PlayerTruth, WorldState


def _player(side, unum, body):
    return PlayerTruth(side, unum, -10.0, 5.0, 0.0, 0.0, body, 0.0, 8000.0, 1.0, 1.0, 'normal')


def test_world_markers():
    world = WorldState(15, 'play_on', 0, 1, BallTruth(1.0, 2.0, 0.0, 0.0),
                       (_player('left', 3, 90.0), _player('right', 3, 0.0)))
    markers = world_markers(world).markers
    assert markers[0].action == Marker.DELETEALL
    drawn = markers[1:]
    assert len(drawn) == 1 + 2 + 1 + 3 * 2
    assert len({(mk.ns, mk.id) for mk in drawn}) == len(drawn)
    assert all(mk.header.frame_id == 'field' and mk.header.stamp.sec == 1 for mk in drawn)
    assert sorted(mk.text for mk in drawn if mk.type == Marker.TEXT_VIEW_FACING) == ['3', '3']
    ball = next(mk for mk in drawn if mk.ns == 'ball')
    assert (ball.type, ball.pose.position.x, ball.pose.position.y) == (Marker.SPHERE, 1.0, 2.0)
    arrow = next(mk for mk in drawn if mk.ns == 'body')
    assert math.isclose(arrow.pose.orientation.z, math.sin(math.radians(45)))
    outline = next(mk for mk in drawn if mk.ns == 'field')
    assert outline.type == Marker.LINE_LIST and len(outline.points) % 2 == 0


def test_clock_message():
    clock = clock_message(15)
    assert (clock.clock.sec, clock.clock.nanosec) == (1, 500_000_000)
    assert clock_message(3, cycle_period_s=0.02).clock.nanosec == 60_000_000
